/* check_main.h: the one main() of every Check runner (test/lib/check_main.c).
 *
 * A runner defines he_check_suites(): any set-up the whole runner needs (logging, buffering),
 * then a table of cases, one line each, handed to he_check_add():
 *
 *   void he_check_suites(SRunner *sr)
 *   {
 *     const he_check_case_t cases[] = {
 *         HE_CASE("arm", "fk_matches_ode_bodies", test_arm__fk_matches_ode_bodies, 60),
 *         HE_CASE_F("ctl", "stale", test_ctl__stale, 30, ctl_setup, ctl_teardown),
 *     };
 *     he_check_add(sr, cases, HE_NCASES(cases));
 *   }
 *
 * Consecutive cases with the same suite share a Suite; consecutive cases with the same suite and
 * name share a TCase (its fixture and timeout are the first case's). main() runs every suite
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

typedef struct he_check_case {
  const char *suite;      /* Suite name */
  const char *name;       /* TCase name (the behaviour) */
  const TTest *test;      /* START_TEST's name */
  int timeout_s;          /* > 0: the TCase's timeout in s; 0: Check's default */
  SFun setup, teardown;   /* checked fixture (run in the forked child); either may be NULL */
  int loop_end;           /* > 0: a loop test over _i = 0 .. loop_end - 1 */
} he_check_case_t;

#define HE_CASE(suite, name, test, timeout_s) {suite, name, test, timeout_s, NULL, NULL, 0}
#define HE_CASE_F(suite, name, test, timeout_s, setup, teardown) \
  {suite, name, test, timeout_s, setup, teardown, 0}
#define HE_CASE_LOOP(suite, name, test, timeout_s, loop_end) \
  {suite, name, test, timeout_s, NULL, NULL, loop_end}
#define HE_CASE_LOOP_F(suite, name, test, timeout_s, loop_end, setup, teardown) \
  {suite, name, test, timeout_s, setup, teardown, loop_end}
#define HE_NCASES(cases) (sizeof(cases) / sizeof((cases)[0]))

/* Adds n cases to sr (see above). Names are not copied: use string literals. */
void he_check_add(SRunner *sr, const he_check_case_t *cases, size_t n);

/* Defined by each runner: its set-up and its he_check_add() calls. */
void he_check_suites(SRunner *sr);

#ifdef __cplusplus
}
#endif

#endif
