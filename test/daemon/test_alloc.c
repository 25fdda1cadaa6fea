/* test_alloc — nothing allocates in a control cycle: the heap allocations made inside
 * vs_skill_step (every skill kind, every row observed and rows lost, after a warm-up cycle),
 * vs_error_split and the daemon's dmn_ctl_cycle running a skill are counted and must be zero.
 *
 * The count: in the normal build this runner defines malloc, calloc, realloc, the aligned
 * allocators and free, which forward to glibc's __libc_* functions and count while a flag is set
 * (operator new of the C++ inside libvs allocates through malloc). Under AddressSanitizer, which
 * owns malloc, the sanitizer's allocation hook counts instead. A first test makes sure the count
 * sees a malloc and the operator new of vs_skill_create, so neither way can pass by not counting.
 * Counting brackets the code under test only, never a Check assertion (those allocate). */
#include "check_main.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "dmn_config.h"
#include "dmn_ctl.h"
#include "dmn_scene.h"
#include "he/log.h"
#include "vs.h"

static volatile int counting;
static volatile long nalloc;

#if defined(__SANITIZE_ADDRESS__)
/* The sanitizer runtime's hook (declared in sanitizer/allocator_interface.h, which GCC does not
 * install): called on every allocation and free while installed. */
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void *, size_t),
                                              void (*free_hook)(const volatile void *));

static void on_malloc(const volatile void *p, size_t n)
{
  (void)p;
  (void)n;
  if (counting) nalloc++;
}

static void on_free(const volatile void *p) { (void)p; }

static void count_install(void) { __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free); }

#else
extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t n);
extern void *__libc_memalign(size_t align, size_t n);
extern void __libc_free(void *p);

void *malloc(size_t n)
{
  if (counting) nalloc++;
  return __libc_malloc(n);
}

void *calloc(size_t n, size_t size)
{
  if (counting) nalloc++;
  return __libc_calloc(n, size);
}

void *realloc(void *p, size_t n)
{
  if (counting) nalloc++;
  return __libc_realloc(p, n);
}

void *memalign(size_t align, size_t n)
{
  if (counting) nalloc++;
  return __libc_memalign(align, n);
}

void *aligned_alloc(size_t align, size_t n) { return memalign(align, n); }

int posix_memalign(void **out, size_t align, size_t n)
{
  void *p = memalign(align, n);
  if (!p) return 12; /* ENOMEM */
  *out = p;
  return 0;
}

void free(void *p) { __libc_free(p); }

static void count_install(void) {}
#endif

void he_check_setup(void)
{
  count_install();
  he_log_init("test_alloc", HE_LOG_WARN);
}

static void count_start(void)
{
  nalloc = 0;
  counting = 1;
}

static long count_stop(void)
{
  counting = 0;
  return nalloc;
}

/* ---- the counter itself ---------------------------------------------------------------- */

START_TEST(test_alloc__counter_counts)
{
  void *(*volatile alloc)(size_t) = malloc;   /* not elided by the compiler */
  count_start();
  void *p = alloc(64);
  long n_malloc = count_stop();
  free(p);
  ck_assert_ptr_nonnull(p);
  ck_assert_int_eq(n_malloc, 1);
  vs_rig_t rig;
  ck_assert_int_eq(sc_rig_load(&rig, "config/cameras.ini", 0, 0), 0);
  vs_skill_params_t prm;
  vs_skill_params_default(&prm);
  count_start();
  vs_skill_t *s = vs_skill_create(VS_SKILL_POSE, &rig, &prm, NULL);   /* operator new */
  long n_new = count_stop();
  ck_assert_ptr_nonnull(s);
  vs_skill_destroy(s);
  ck_assert_int_ge(n_new, 1);
}
END_TEST

/* ---- libvs ----------------------------------------------------------------------------- */

/* The lab geometry of bench_libvs: targets P, S (on L), T (on M), the lines through a point near
 * P, the tool point 5 mm off P on every axis. */
static void lab_geometry(vs_geometry_t *g)
{
  memset(g, 0, sizeof *g);
  const double P[3] = {350, 0, 170}, lv[3] = {0.25, 0.3, 0.92}, mv[3] = {0.3, 0.6, -0.74};
  double nl = sqrt(lv[0] * lv[0] + lv[1] * lv[1] + lv[2] * lv[2]);
  double nm = sqrt(mv[0] * mv[0] + mv[1] * mv[1] + mv[2] * mv[2]);
  for (int i = 0; i < 3; i++) {
    g->target[0][i] = P[i];
    g->target[1][i] = P[i] + 80 * lv[i] / nl;
    g->target[2][i] = P[i] + 70 * mv[i] / nm;
    g->line_d[0][i] = g->line_d[1][i] = P[i] + (i == 1 ? 4 : 2);
    g->line_v[0][i] = lv[i] / nl;
    g->line_v[1][i] = mv[i] / nm;
    g->tool[i] = P[i] + 5;
  }
}

/* Heap allocations in 40 cycles of kind after one warm-up cycle; lose: the camera whose views of
 * the tool point and the first line are lost after the warm-up (with the rows they feed), -1 none.
 * Every counted cycle must succeed (a failing cycle takes another path). */
static long skill_cycles_alloc(vs_skill_kind_t kind, int lose, int *failures)
{
  vs_rig_t rig;
  ck_assert_int_eq(sc_rig_load(&rig, "config/cameras.ini", 0, 0), 0);
  vs_geometry_t g;
  lab_geometry(&g);
  vs_skill_params_t prm;
  vs_skill_params_default(&prm);
  prm.k2 = 0.5;   /* the integrator and derivative paths too */
  prm.kd = 0.1;
  vs_skill_t *s = vs_skill_create(kind, &rig, &prm, NULL);
  ck_assert_ptr_nonnull(s);
  vs_obs_t o0, o;
  ck_assert_int_eq(vs_observe(&o0, &rig, &g, kind), 0);
  vs_twist_t prev = {{0.1, 0, 0}, {0, 0.001, 0}, {350, 0, 170}};
  vs_skill_out_t out;
  double J[VS_MAX_ROWS * 6];
  long n = 0;
  *failures = 0;
  for (int c = 0; c < 41; c++) {
    o = o0;
    o.tool.x[0][0] += 1e-6 * (c % 7);
    o.line_pt[0].x[1][1] -= 1e-6 * (c % 5);
    if (lose >= 0 && c > 0) {   /* the first estimate needs both views */
      o.tool.lost[lose] = true;
      o.line[0].lost[lose] = true;
    }
    if (c > 0) count_start();
    int rc = vs_skill_step(&out, J, s, &o, &prev, 0.1);
    if (c > 0) n += count_stop();
    if (rc && c > 0) (*failures)++;
    if (!rc) prev = out.twist;
  }
  vs_skill_destroy(s);
  return n;
}

static const vs_skill_kind_t kinds[] = {VS_SKILL_POSITION, VS_SKILL_POSE, VS_SKILL_ALIGN,
                                        VS_SKILL_ALIGN_POINT, VS_SKILL_GAMMA, VS_SKILL_HOLD};

START_TEST(test_alloc__skill_step_allocates_nothing)
{
  for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
    int failures;
    long n = skill_cycles_alloc(kinds[k], -1, &failures);
    ck_assert_msg(failures == 0, "kind %d: %d cycles failed", (int)kinds[k], failures);
    ck_assert_msg(n == 0, "kind %d: %ld heap allocations in 40 cycles", (int)kinds[k], n);
  }
}
END_TEST

START_TEST(test_alloc__skill_step_with_rows_lost_allocates_nothing)
{
  /* camera 1's tool point and first line lost: fewer rows than columns (or than before),
   * regulated on the rows observed */
  const vs_skill_kind_t lossy[] = {VS_SKILL_POSITION, VS_SKILL_POSE, VS_SKILL_ALIGN,
                                   VS_SKILL_GAMMA};
  for (size_t k = 0; k < sizeof lossy / sizeof lossy[0]; k++) {
    int failures;
    long n = skill_cycles_alloc(lossy[k], 1, &failures);
    ck_assert_msg(failures == 0, "kind %d: %d cycles failed", (int)lossy[k], failures);
    ck_assert_msg(n == 0, "kind %d: %ld heap allocations in 40 cycles", (int)lossy[k], n);
  }
}
END_TEST

START_TEST(test_alloc__error_split_allocates_nothing)
{
  double J[4 * 6], e[4] = {0.01, -0.02, 0.005, 0.03};
  for (int r = 0; r < 4; r++)
    for (int c = 0; c < 6; c++) J[r * 6 + c] = (c < 3 ? 1.0 : 0.0) * (r == c ? 2.0 : 0.1 * (r + c + 1));
  vs_error_split_t sp;
  count_start();
  int rc_pos = vs_error_split(&sp, VS_SKILL_POSITION, J, e, 4);
  int rc_pose = vs_error_split(&sp, VS_SKILL_ALIGN, J, e, 4);
  long n = count_stop();
  ck_assert_int_eq(rc_pos, 0);
  ck_assert_int_eq(rc_pose, 0);
  ck_assert_int_eq(n, 0);
}
END_TEST

/* The live margin's sample and estimate (vs_margin_add, vs_margin_estimate: the solves and the
 * eigenvalues) for every kind, on a full window of samples that are all taken. */
START_TEST(test_alloc__margin_allocates_nothing)
{
  for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
    int rows = kinds[k] == VS_SKILL_ALIGN_POINT ? 5 : kinds[k] == VS_SKILL_POSE ||
               kinds[k] == VS_SKILL_GAMMA ? 6 : 4;
    double J[VS_MAX_ROWS * 6];
    for (int r = 0; r < rows; r++)
      for (int c = 0; c < 6; c++) J[r * 6 + c] = 1e-3 * ((r == c % rows ? 3.0 : 0.0) + 0.1 * ((r * 7 + c * 3) % 5));
    vs_margin_t m;
    ck_assert_int_eq(vs_margin_init(&m, kinds[k], 0, NULL), 0);
    vs_margin_out_t o;
    int added = 0, rc = 0;
    long n = 0;
    for (int i = 0; i < 2 * VS_MARGIN_WINDOW_MAX; i++) {
      double dq[6], de[VS_MAX_ROWS];
      for (int c = 0; c < 6; c++) dq[c] = (c < 3 ? 1.0 : 0.01) * (((i + c) % 4) - 1.5);
      for (int r = 0; r < rows; r++) {
        de[r] = 0;
        for (int c = 0; c < 6; c++) de[r] += 0.9 * J[r * 6 + c] * dq[c];
      }
      count_start();
      added += vs_margin_add(&m, J, de, rows, 0x3f, dq);
      rc |= vs_margin_estimate(&o, &m);
      n += count_stop();
    }
    ck_assert_int_eq(rc, 0);
    ck_assert_int_eq(added, 2 * VS_MARGIN_WINDOW_MAX);
    ck_assert_msg(n == 0, "kind %d: %ld heap allocations", (int)kinds[k], n);
  }
}
END_TEST

/* ---- the daemon's cycle ---------------------------------------------------------------- */

static dmn_ctl_t ctl;
static dmn_settings_t set;
static sc_scene_t sc;

/* Heap allocations in 40 control cycles of a running skill (after 2 warm-up cycles), the scene's
 * tool moving a little every cycle; *running: every counted cycle was RUNNING. extras: with the
 * adaptive gain and the orientation hold on (the scene's arm turning the tool by itself). */
static long ctl_cycles_alloc(bool pose, bool extras, bool *running)
{
  char err[768];
  const char *ov[] = {"control.rate_hz=20", "control.feature_rate_hz=20", "control.timeout_s=3600",
                      "control.k1_adaptive=1.5, 0.5, 0.01", "control.secondary_orientation_gain=1"};
  ck_assert_msg(dmn_settings_load(&set, "config/handeyed.ini", ov, extras ? 5 : 3, err,
                                  sizeof err) == 0, "%s", err);
  ck_assert_msg(dmn_ctl_init(&ctl, &set, "handeyed:test", err, sizeof err) == 0, "%s", err);
  memset(&sc, 0, sizeof sc);
  ck_assert_int_eq(sc_rig_load(&sc.rig, "config/cameras.ini", 0, 0), 0);
  double r[3] = {0.05, -0.04, 0.06}, t[3] = {4, -6, 5};
  const double A[3] = {350, -20, 160};
  ck_assert_int_eq(sc_pose_lab(&sc, r, t, "tool.c"), 0);
  if (extras) sc.w_drift[2] = 0.02;
  handeye_skill_request_t q = {.id = 1, .command = HANDEYE_SKILL_REQUEST_T_CMD_SKILL, .seq = 1,
                               .sender = "test", .tolerance_px = 1e-9};   /* never converges */
  q.x = q.task_text = "";
  if (pose) {
    sc_pose_request(&q);
  } else {   /* the tool corner onto target.p */
    q.skill = HANDEYE_SKILL_REQUEST_T_SKILL_POSITION;
    q.p = "target.p";
    q.s = "tool.c";
    q.t = q.l = q.m = "";
  }
  int64_t T = 1000000, U0 = 1700000000000000;
  handeye_features_t m;
  handeye_arm_state_t a;
  dmn_ctl_out_t out;
  sc_features(&sc, &m, U0 + T, 0);
  dmn_ctl_on_features(&ctl, &m, T, U0 + T);
  sc_arm_state(&sc, &a, U0 + T, 0, true, 0);
  dmn_ctl_on_arm(&ctl, &a, T);
  ck_assert_msg(dmn_ctl_on_request(&ctl, &q, T) == 0, "%s", ctl.s.message);
  long n = 0;
  *running = true;
  for (int i = 0; i < 42; i++) {
    sc_features(&sc, &m, U0 + T, i + 1);
    dmn_ctl_on_features(&ctl, &m, T, U0 + T);
    sc_arm_state(&sc, &a, U0 + T, i + 1, true, 0);
    dmn_ctl_on_arm(&ctl, &a, T);
    dmn_tick_t tk = {.mono_us = T, .utime = U0 + T, .credit_us = 0};
    if (i >= 2) count_start();
    dmn_ctl_cycle(&ctl, &tk, &out);
    if (i >= 2) n += count_stop();
    if (i >= 2 && out.status.state != HANDEYE_STATUS_T_STATE_RUNNING) *running = false;
    double dv[3] = {(i % 7) - 3.0, (i % 5) - 2.0, (i % 3) - 1.0}, w0[3] = {0, 0, 0};
    sc_robot_step(&sc, dv, w0, A, 0.001);
    T += 50000;
  }
  dmn_ctl_fini(&ctl);
  return n;
}

START_TEST(test_alloc__daemon_cycle_allocates_nothing)
{
  for (int c = 0; c < 4; c++) {
    bool running, pose = c & 1, extras = c & 2;
    long n = ctl_cycles_alloc(pose, extras, &running);
    const char *what = extras ? (pose ? "pose, adaptive gain and orientation hold"
                                      : "position, adaptive gain and orientation hold")
                              : (pose ? "pose" : "position");
    ck_assert_msg(running, "%s: the skill stopped running: %s", what, ctl.s.message);
    ck_assert_msg(n == 0, "%s: %ld heap allocations in 40 control cycles", what, n);
  }
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"alloc", "counter_counts", test_alloc__counter_counts, 30, NULL},
      {"alloc", "skill_step_allocates_nothing", test_alloc__skill_step_allocates_nothing, 60, NULL},
      {"alloc", "skill_step_with_rows_lost_allocates_nothing",
       test_alloc__skill_step_with_rows_lost_allocates_nothing, 60, NULL},
      {"alloc", "error_split_allocates_nothing", test_alloc__error_split_allocates_nothing, 30, NULL},
      {"alloc", "margin_allocates_nothing", test_alloc__margin_allocates_nothing, 30, NULL},
      {"alloc", "daemon_cycle_allocates_nothing", test_alloc__daemon_cycle_allocates_nothing, 60,
       NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
