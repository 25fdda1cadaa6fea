/* check_main.h: the one main() of every Check runner (test/lib/check_main.c).
 *
 * A runner defines he_check_suites(): a table of cases, one line each (suite, name, test,
 * timeout in s, options), handed to he_check_add():
 *
 *   static const he_check_opts_t ctl_opts = {ctl_setup, ctl_teardown, 0};
 *   #define CTL (&ctl_opts)
 *
 *   void he_check_suites(SRunner *sr)
 *   {
 *     const he_check_case_t cases[] = {
 *         {"arm", "fk_matches_ode_bodies", test_arm__fk_matches_ode_bodies, 60, NULL},
 *         {"ctl", "stale", test_ctl__stale, 30, CTL},
 *     };
 *     he_check_add(sr, cases, HE_NCASES(cases));
 *   }
 *
 * and, if the whole runner needs a set-up before any test forks (logging, buffering), defines
 * he_check_setup(); check_main.c's own is empty and weak.
 *
 * Consecutive cases with the same suite share a Suite; consecutive cases with the same suite and
 * name share a TCase (its timeout and fixture are the first case's). main() runs every suite
 * with CK_ENV (CK_FORK=no for gdb and valgrind) and exits non-zero if any test failed. The
 * table is read during he_check_add only: it may live on the stack (Check's test pointers are
 * not constant expressions in C). */
#ifndef HE_CHECK_MAIN_H
#define HE_CHECK_MAIN_H

#include <check.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* What a case may add to a plain test. */
typedef struct he_check_opts {
  SFun setup, teardown;   /* checked fixture (run in the forked child); either may be NULL */
  int loop_end;           /* > 0: a loop test over _i = 0 .. loop_end - 1 */
} he_check_opts_t;

typedef struct he_check_case {
  const char *suite;            /* Suite name */
  const char *name;             /* TCase name (the behaviour) */
  const TTest *test;            /* START_TEST's name */
  int timeout_s;                /* > 0: the TCase's timeout in s; 0: Check's default */
  const he_check_opts_t *opts;  /* NULL: a plain test */
} he_check_case_t;

#define HE_NCASES(cases) (sizeof(cases) / sizeof((cases)[0]))

/* Adds n cases to sr (see above). Names are not copied: use string literals. */
void he_check_add(SRunner *sr, const he_check_case_t *cases, size_t n);

/* Defined by each runner: its he_check_add() calls. */
void he_check_suites(SRunner *sr);

/* Optional: defined by a runner that needs it; main() calls it first. */
void he_check_setup(void);

#ifdef __cplusplus
}
#endif

#endif
