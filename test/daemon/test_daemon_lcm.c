/* test_daemon_lcm — the real build/bin/handeyed over real LCM (udpm, ttl=0, ports 7761-7772),
 * with scripted feature and arm-state publishers and a small integrator robot in the test:
 * staleness and loss stop the arm in time (frame and timer trigger), a cycle runs at once on
 * every second frame at 20/10 Hz, SIGTERM leaves a zero twist last, garbage is counted, and
 * the closed loop converges (exact and wrong calibration). */
#include "check_main.h"
#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "dmn_scene.h"
#include "he/proc.h"
#include "he/time.h"
#include "he/validate.h"
#include "lcmtypes/handeye_heartbeat_t.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_status_t.h"
#include "lcmtypes/handeye_tracker_command_t.h"

#define ST(x) HANDEYE_STATUS_T_STATE_##x
#define FT(x) HANDEYE_STATUS_T_FAULT_##x
#define RQ(x) HANDEYE_SKILL_REQUEST_T_##x

static lcm_t *lcm;
static pid_t daemon_pid;
static char url[128];
static sc_scene_t sc;

typedef struct {
  int64_t rx_utime;              /* wall clock at reception, us */
  handeye_twist_t tw;
} twist_rx_t;

static twist_rx_t twists[20000];
static int ntwists;
static handeye_status_t status;  /* last one (scalars only) */
static char status_missing[256];
static char status_msg[256];
static int nstatus;

static int ninvalid;
static char invalid_why[256];

static void on_twist(const lcm_recv_buf_t *rb, const char *ch, const handeye_twist_t *m, void *u)
{
  (void)rb; (void)ch; (void)u;
  if (he_validate_twist(m, invalid_why, sizeof invalid_why) != 0) ninvalid++;
  if (ntwists < (int)(sizeof twists / sizeof twists[0])) {
    twists[ntwists].rx_utime = he_utime_now();
    twists[ntwists].tw = *m;
    ntwists++;
  }
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const handeye_status_t *m, void *u)
{
  (void)rb; (void)ch; (void)u;
  if (he_validate_status(m, invalid_why, sizeof invalid_why) != 0) ninvalid++;
  status = *m;
  snprintf(status_msg, sizeof status_msg, "%s", m->message);
  status.message = status_msg;
  snprintf(status_missing, sizeof status_missing, "%s", m->missing);
  status.missing = status_missing;
  status.error = NULL;
  status.point_names = status.line_names = NULL;
  status.points_mm = status.line_dirs = NULL;
  nstatus++;
}

static int nheartbeats;
static char hb_process[32], hb_detail[256];
static void on_heartbeat(const lcm_recv_buf_t *rb, const char *ch, const handeye_heartbeat_t *m,
                         void *u)
{
  (void)rb; (void)ch; (void)u;
  nheartbeats++;
  snprintf(hb_process, sizeof hb_process, "%s", m->process);
  snprintf(hb_detail, sizeof hb_detail, "%s", m->detail);
}

static handeye_twist_t_subscription_t *sub_twist;
static handeye_status_t_subscription_t *sub_status;
static handeye_heartbeat_t_subscription_t *sub_hb;

static void start_daemon(int port, const char *const *extra, int nextra)
{
  snprintf(url, sizeof url, "udpm://239.255.76.67:%d?ttl=0", port);
  lcm = lcm_create(url);
  ck_assert_ptr_nonnull(lcm);
  sub_twist = handeye_twist_t_subscribe(lcm, "HANDEYE_TWIST", on_twist, NULL);
  sub_status = handeye_status_t_subscribe(lcm, "HANDEYE_STATUS", on_status, NULL);
  sub_hb = handeye_heartbeat_t_subscribe(lcm, "HANDEYE_HEARTBEAT", on_heartbeat, NULL);
  ntwists = nstatus = nheartbeats = ninvalid = 0;
  const char *build = getenv("HANDEYE_BUILD");
  char exe[512];
  snprintf(exe, sizeof exe, "%s/bin/handeyed", build ? build : "build");
  const char *argv[40] = {exe, "--config", "config/handeyed.ini", "--lcm-url", url};
  int n = 5;
  for (int i = 0; i < nextra && n < 38; i++) {
    argv[n++] = "--set";
    argv[n++] = extra[i];
  }
  argv[n] = NULL;
  daemon_pid = fork();
  ck_assert_int_ge(daemon_pid, 0);
  if (daemon_pid == 0) {
    execv(exe, (char *const *)argv);
    fprintf(stderr, "exec %s: %s\n", exe, strerror(errno));
    _exit(127);
  }
  /* until it publishes STATUS it is not listening yet */
  int64_t t_end = he_mono_us() + 3000000;
  while (nstatus == 0 && he_mono_us() < t_end) he_lcm_handle_timeout(lcm, -1, 50);
  ck_assert_msg(nstatus > 0, "handeyed did not start");
}

static int stop_daemon(void)
{
  int st = -1;
  ck_assert_msg(ninvalid == 0, "%d published messages fail validation: %s", ninvalid,
                invalid_why);
  if (daemon_pid > 0) {
    kill(daemon_pid, SIGTERM);
    for (int i = 0; i < 100; i++) {
      if (waitpid(daemon_pid, &st, WNOHANG) == daemon_pid) break;
      he_lcm_handle_timeout(lcm, -1, 20);
    }
    daemon_pid = 0;
  }
  return st;
}

static void teardown(void)
{
  if (daemon_pid > 0) {
    kill(daemon_pid, SIGKILL);
    waitpid(daemon_pid, NULL, 0);
  }
  daemon_pid = 0;
  if (lcm) {
    handeye_twist_t_unsubscribe(lcm, sub_twist);
    handeye_status_t_unsubscribe(lcm, sub_status);
    handeye_heartbeat_t_unsubscribe(lcm, sub_hb);
    lcm_destroy(lcm);
  }
  lcm = NULL;
}

static const he_check_opts_t teardown_opts = {NULL, teardown, 0};
#define TEARDOWN (&teardown_opts)

/* The world for period_us: publishes features (if feats) and the arm state at the start,
 * handles what arrives, moves the robot by the newest twist for the time that passed. */
static int64_t fseq, aseq, last_feature_utime;
static int64_t world_last_mono;
static int64_t last_pub_mono, max_pub_gap_us;   /* the test's own feature publishing gaps */

static void world_tick(int64_t period_us, bool feats)
{
  int64_t now = he_utime_now();
  if (feats) {
    handeye_features_t m;
    ck_assert_int_eq(sc_features(&sc, &m, now, fseq++), 0);
    handeye_features_t_publish(lcm, "HANDEYE_FEATURES", &m);
    last_feature_utime = now;
    int64_t mono = he_mono_us();
    if (last_pub_mono && mono - last_pub_mono > max_pub_gap_us) max_pub_gap_us = mono - last_pub_mono;
    last_pub_mono = mono;
  }
  handeye_arm_state_t a;
  sc_arm_state(&sc, &a, now, aseq++, true, 0);
  handeye_arm_state_t_publish(lcm, "HANDEYE_ARM_STATE", &a);
  int64_t end = he_mono_us() + period_us;
  for (;;) {
    int64_t left = end - he_mono_us();
    if (left <= 0) break;
    he_lcm_handle_timeout(lcm, -1, (int)(left / 1000) + 1);
  }
  int64_t t = he_mono_us();
  double dt = world_last_mono ? (t - world_last_mono) / 1e6 : period_us / 1e6;
  world_last_mono = t;
  if (ntwists > 0 && twists[ntwists - 1].tw.mode == HANDEYE_TWIST_T_MODE_DYNAMIC) {
    const handeye_twist_t *tw = &twists[ntwists - 1].tw;
    sc_robot_step(&sc, tw->v_mmps, tw->w_radps, tw->a_mm, dt);
  }
}

static int64_t req_seq;   /* this test's command seq (sender "test_daemon_lcm") */

static void request(handeye_skill_request_t *r)
{
  r->utime = he_utime_now();
  r->sender = "test_daemon_lcm";
  r->seq = ++req_seq;
  handeye_skill_request_t_publish(lcm, "HANDEYE_SKILL", r);
}

static handeye_skill_request_t skill(int id, int8_t kind)
{
  handeye_skill_request_t r;
  memset(&r, 0, sizeof r);
  r.id = id;
  r.command = RQ(CMD_SKILL);
  r.skill = kind;
  r.p = r.s = r.t = r.l = r.m = r.x = r.task_text = "";
  return r;
}

static bool zero(const handeye_twist_t *tw)
{
  return tw->mode == HANDEYE_TWIST_T_MODE_STOP && !tw->v_mmps[0] && !tw->v_mmps[1] &&
         !tw->v_mmps[2] && !tw->w_radps[0] && !tw->w_radps[1] && !tw->w_radps[2];
}

static void position_scene(double shift_mm, double rot_deg)
{
  const double tool[3] = {360, 25, 175}, target[3] = {350, 5, 150};
  ck_assert_int_eq(sc_position_lab(&sc, "config/cameras.ini", shift_mm, rot_deg, tool, target), 0);
  fseq = aseq = 0;
  world_last_mono = 0;
  last_pub_mono = max_pub_gap_us = 0;
}

/* Starts a position skill and lets it move for 6 periods; false if it is not running. */
static bool try_position(void)
{
  for (int i = 0; i < 3; i++) world_tick(50000, true);
  handeye_skill_request_t r = skill(1, RQ(SKILL_POSITION));
  r.p = "target.tr";
  r.s = "tool.bl";
  request(&r);
  for (int i = 0; i < 6; i++) world_tick(50000, true);
  return status.state == ST(RUNNING) && ntwists > 0 && !zero(&twists[ntwists - 1].tw);
}

/* Runs a position skill and waits until it moves. */
static void run_position(void)
{
  bool ok = try_position();
  ck_assert_msg(ok, "state %d: %s", status.state, status.message);
}

/* for the tests that are not about staleness: a loaded machine's scheduling jitter must not
 * stop them */
static const char *ov20wide[] = {"control.rate_hz=20", "control.feature_rate_hz=20",
                                 "safety.feature_stale_frames=20", "safety.arm_stale_ms=1000"};

/* The position scene, the daemon on port (ov20wide), the position skill running. */
static void run_position_on(int port)
{
  position_scene(0, 0);
  start_daemon(port, ov20wide, 4);
  run_position();
}

/* the staleness test: a 3-frame feature bound at 20 Hz (150 ms) and a 20 Hz cycle; the arm
 * bound is wide so that only the features can go stale */
#define STALE_RATE_HZ 20
#define STALE_FRAMES 3
#define STR_(x) #x
#define STR(x) STR_(x)
static const char *ovstale[] = {"control.rate_hz=" STR(STALE_RATE_HZ),
                                "control.feature_rate_hz=" STR(STALE_RATE_HZ),
                                "safety.feature_stale_frames=" STR(STALE_FRAMES),
                                "safety.arm_stale_ms=1000"};
static const double stale_ms = 1000.0 * STALE_FRAMES / STALE_RATE_HZ;
static const double period_ms = 1000.0 / STALE_RATE_HZ;

static void stale_features_stop(int port, const char *const *ov, int nov)
{
  /* With a 150 ms bound, a stall of this test's own publisher before the silence faults the
   * daemon, rightly. That is a failure of the set-up, not of the daemon: it is retried, but
   * only when the test's own gap between two frames did exceed the bound and the fault is
   * STALE_FEATURES. Any other failure to get the skill moving fails the test. */
  bool ok = false;
  for (int attempt = 1; attempt <= 4 && !ok; attempt++) {
    position_scene(0, 0);
    start_daemon(port, ov, nov);
    ok = try_position();
    if (ok) break;
    bool justified = status.state == ST(FAULT) && status.fault == FT(STALE_FEATURES) &&
                     max_pub_gap_us > stale_ms * 1e3 - 5000;
    ck_assert_msg(justified, "attempt %d: state %d fault %d: %s (the test's largest gap "
                  "between frames %.1f ms)", attempt, status.state, status.fault, status.message,
                  max_pub_gap_us / 1e3);
    fprintf(stderr, "stale: attempt %d faulted before the silence, rightly: this test's own "
            "frames were %.1f ms apart (%s); again\n", attempt, max_pub_gap_us / 1e3,
            status.message);
    teardown();
  }
  ck_assert_msg(ok, "the set-up stalled in 4 attempts");
  int first = ntwists;
  int64_t last = last_feature_utime;
  for (int i = 0; i < 10; i++) world_tick(50000, false);   /* the tracker went silent */
  int z = -1;
  for (int i = first; i < ntwists; i++)
    if (zero(&twists[i].tw)) { z = i; break; }
  ck_assert_int_gt(z, first);
  /* Times are the daemon's own cycle times (twist utime), so that the test's reception delay
   * does not count. The property: no moving twist is computed past the bound (stale_ms after
   * the last frame's capture), the zero twist is not premature, and it comes no later than the
   * first control cycle after the bound (the daemon also wakes at the bound itself): within
   * stale_ms + period_ms of the last frame. */
  double after_ms = (twists[z].tw.utime - last) / 1e3;
  double prev_ms = (twists[z - 1].tw.utime - last) / 1e3;
  double rx_ms = (twists[z].rx_utime - last) / 1e3;
  /* A cycle the OS ran late is judged at its scheduled time but stamped when it ran. Its
   * lateness is at least its gap to the cycle before, less one period (both are timer cycles:
   * the early cycle at the deadline commands zero), so that much of a late stamp is the OS's,
   * not the daemon's. z - 2 may be the last twist before the silence. */
  ck_assert_int_ge(z - 2, 0);
  double late_ms = (twists[z - 1].tw.utime - twists[z - 2].tw.utime) / 1e3 - period_ms;
  if (late_ms < 0) late_ms = 0;
  fprintf(stderr, "stale: last moving twist %.1f ms (ran >= %.1f ms late), zero twist computed %.1f ms, "
          "received %.1f ms after the last frame (bound %.0f ms, period %.0f ms)\n", prev_ms,
          late_ms, after_ms, rx_ms, stale_ms, period_ms);
  ck_assert_msg(prev_ms - late_ms <= stale_ms + 10,
                "a moving twist was computed %.1f ms after the last frame (%.1f ms of it late)",
                prev_ms, late_ms);
  ck_assert_msg(after_ms >= stale_ms - 20, "zero twist already %.1f ms after the last frame",
                after_ms);
  ck_assert_msg(after_ms <= stale_ms + period_ms,
                "zero twist %.1f ms after the last frame: later than the first cycle after the "
                "%.0f ms bound", after_ms, stale_ms);
  for (int i = z; i < ntwists; i++) ck_assert(zero(&twists[i].tw));
  ck_assert_int_eq(status.state, ST(FAULT));
  ck_assert_int_eq(status.fault, FT(STALE_FEATURES));
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
}

/* [control] trigger = frame (the default): the timer is the watchdog of the silence */
START_TEST(test_lcm__stale_features_stop_within_one_period)
{
  stale_features_stop(7761, ovstale, 3);
}
END_TEST

/* trigger = timer: the cycle at the rate, as the watchdog's */
START_TEST(test_lcm__stale_features_stop_within_one_period_timer)
{
  static const char *ov[] = {"control.rate_hz=" STR(STALE_RATE_HZ),
                             "control.feature_rate_hz=" STR(STALE_RATE_HZ),
                             "safety.feature_stale_frames=" STR(STALE_FRAMES),
                             "control.trigger=timer"};
  stale_features_stop(7771, ov, 4);
}
END_TEST

/* trigger = frame at 20/10 Hz: a cycle on every second frame, run at once (its STATUS utime
 * under 5 ms after the frame's capture at the median, where the timer's phase would give
 * anything in 0-50 ms). */
static int64_t cycle_gap_us[256];
static int ncycle_gaps;

static int cmp_i64(const void *a, const void *b)
{
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

START_TEST(test_lcm__frame_trigger_cycles_on_every_second_frame)
{
  position_scene(0, 0);
  start_daemon(7772, NULL, 0);
  for (int i = 0; i < 5; i++) world_tick(50000, true);
  int n0 = nstatus;
  ncycle_gaps = 0;
  for (int i = 0; i < 40; i++) {
    int before = nstatus;
    world_tick(50000, true);
    if (nstatus > before && ncycle_gaps < 256)
      cycle_gap_us[ncycle_gaps++] = status.utime - last_feature_utime;
  }
  int cycles = nstatus - n0;
  ck_assert_int_gt(ncycle_gaps, 0);
  qsort(cycle_gap_us, (size_t)ncycle_gaps, sizeof cycle_gap_us[0], cmp_i64);
  double median_ms = cycle_gap_us[ncycle_gaps / 2] / 1e3;
  fprintf(stderr, "frame trigger: %d cycles on 40 frames at 20 Hz, capture -> cycle median "
          "%.2f ms\n", cycles, median_ms);
  ck_assert_msg(cycles >= 18 && cycles <= 22, "%d cycles on 40 frames (10 Hz of 20 Hz)", cycles);
  ck_assert_msg(median_ms < 5, "cycles %.2f ms after the frame at the median", median_ms);
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
}
END_TEST

START_TEST(test_lcm__lost_feature_stops)
{
  run_position_on(7762);
  sc.f[1].status = HANDEYE_FEATURE_T_STATUS_LOST;
  int first = ntwists;
  world_tick(50000, true);
  world_tick(50000, true);
  world_tick(50000, true);
  ck_assert_int_gt(ntwists, first);
  /* by the second twist after the frame that lost it, zero (it may already be the first) */
  ck_assert(zero(&twists[first + 1].tw));
  ck_assert(zero(&twists[ntwists - 1].tw));
  /* the daemon waits for the tracker (zero twist, RUNNING, the feature named in STATUS) */
  ck_assert_int_eq(status.state, ST(RUNNING));
  ck_assert_msg(strstr(status.message, "waiting for the tracker") &&
                strstr(status.missing, "target.tr@cam0"), "%s / %s", status.message,
                status.missing);
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
}
END_TEST

START_TEST(test_lcm__sigterm_leaves_zero_twist_last)
{
  run_position_on(7763);
  for (int i = 0; i < 14; i++) world_tick(50000, true);   /* past the second heartbeat */
  ck_assert_int_ge(nheartbeats, 2);
  ck_assert_msg(strstr(hb_detail, "RUNNING NONE, features") && strstr(hb_detail, "frames) old"),
                "%s", hb_detail);
  ck_assert(!zero(&twists[ntwists - 1].tw));
  kill(daemon_pid, SIGTERM);
  int st = -1;
  for (int i = 0; i < 100; i++) {
    world_tick(50000, true);
    if (waitpid(daemon_pid, &st, WNOHANG) == daemon_pid) break;
  }
  daemon_pid = 0;
  for (int i = 0; i < 5; i++) world_tick(50000, true);   /* anything still in flight */
  ck_assert(WIFEXITED(st));
  ck_assert_int_eq(WEXITSTATUS(st), 0);
  ck_assert(zero(&twists[ntwists - 1].tw));
  ck_assert_int_eq(status.fault, FT(SHUTDOWN));
  ck_assert_msg(ninvalid == 0, "%d published messages fail validation: %s", ninvalid,
                invalid_why);
  ck_assert_int_ge(nheartbeats, 1);
  ck_assert_str_eq(hb_process, "handeyed");
}
END_TEST

START_TEST(test_lcm__garbage_on_every_channel_counted)
{
  position_scene(0, 0);
  start_daemon(7764, ov20wide, 4);
  unsigned char junk[200];
  for (size_t i = 0; i < sizeof junk; i++) junk[i] = (unsigned char)(i * 131 + 7);
  const char *chans[] = {"HANDEYE_FEATURES", "HANDEYE_ARM_STATE", "HANDEYE_SKILL"};
  for (int k = 0; k < 3; k++)
    for (int n = 0; n < 3; n++) lcm_publish(lcm, chans[k], junk, sizeof junk - (size_t)n * 60);
  /* a well-formed feature message with a non-finite value */
  handeye_features_t m;
  ck_assert_int_eq(sc_features(&sc, &m, he_utime_now(), 1), 0);
  m.features[0].v_px[1] = NAN;
  handeye_features_t_publish(lcm, "HANDEYE_FEATURES", &m);
  int before = nstatus;
  for (int i = 0; i < 6; i++) world_tick(50000, false);
  ck_assert_int_gt(nstatus, before + 2);                  /* still cycling */
  ck_assert_int_eq(status.rejected_features, 4);
  ck_assert_int_eq(status.rejected_arm, 3);
  ck_assert_int_eq(status.rejected_requests, 3);
  ck_assert_int_eq(kill(daemon_pid, 0), 0);
  ck_assert(zero(&twists[ntwists - 1].tw));
  /* and it still works */
  run_position();
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
}
END_TEST

/* safety.stale_hold_ms in the real process: the tracker silent for 300 ms (past the 150 ms
 * bound, within bound + hold): zero twist while RUNNING ("holding"), then its frames resume the
 * skill, which converges; no FAULT on the way. */
static const char *ovhold[] = {"control.rate_hz=20", "control.feature_rate_hz=20",
                               "safety.arm_stale_ms=1000", "safety.stale_hold_ms=600"};

START_TEST(test_lcm__stale_hold_then_fresh_frames_resume)
{
  position_scene(0, 0);
  start_daemon(7770, ovhold, 4);
  run_position();
  int first = ntwists;
  for (int i = 0; i < 6; i++) world_tick(50000, false);     /* the tracker pauses 300 ms */
  ck_assert_msg(status.state == ST(RUNNING) && strstr(status.message, "holding"),
                "state %d: %s", status.state, status.message);
  int z = -1;
  for (int i = first; i < ntwists; i++)
    if (zero(&twists[i].tw)) { z = i; break; }
  ck_assert_msg(z >= first, "no zero twist while the features were stale");
  double after_ms = (twists[z].tw.utime - last_feature_utime) / 1e3;
  fprintf(stderr, "hold: zero twist %.1f ms after the last frame\n", after_ms);
  ck_assert_msg(after_ms >= 150 - 20, "zero twist already %.1f ms after the last frame", after_ms);
  int resumed = ntwists, i;
  for (i = 0; i < 200 && status.state != ST(CONVERGED); i++) {
    world_tick(50000, true);
    ck_assert_msg(status.state == ST(RUNNING) || status.state == ST(CONVERGED), "state %d: %s",
                  status.state, status.message);
  }
  ck_assert_msg(status.state == ST(CONVERGED), "state %d: %s", status.state, status.message);
  int moving = 0;
  for (int k = resumed; k < ntwists; k++) moving += !zero(&twists[k].tw);
  ck_assert_int_gt(moving, 3);
  double d = sc_dist(sc.tool[0], sc.target[0]);
  fprintf(stderr, "hold: resumed and converged, %.4f mm after %.2f s\n", d, i * 0.05);
  ck_assert_double_lt(d, 0.5);
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
}
END_TEST

/* ---- closed loop ----------------------------------------------------------------------- */

/* the convergence runs are not about staleness: a wider bound keeps a loaded machine's
 * scheduling jitter from stopping them */
static const char *ovloop[] = {"control.rate_hz=20", "control.feature_rate_hz=20",
                               "safety.feature_stale_frames=20", "safety.arm_stale_ms=1000"};

/* The daemon started on port (ovloop), three world ticks, then r with k1 2.5, tolerance 0.02 px,
 * dwell 0.3 s: CONVERGED within max_ticks ticks of 50 ms. Returns the ticks it took. */
static int run_to_converged(int port, handeye_skill_request_t *r, int max_ticks)
{
  start_daemon(port, ovloop, 4);
  for (int i = 0; i < 3; i++) world_tick(50000, true);
  r->k1 = 2.5;
  r->tolerance_px = 0.02;
  r->dwell_s = 0.3;
  request(r);
  int i;
  for (i = 0; i < max_ticks && status.state != ST(CONVERGED); i++) world_tick(50000, true);
  ck_assert_msg(status.state == ST(CONVERGED), "state %d after %d ticks: %s (error %.3f px)",
                status.state, i, status.message, status.error_px);
  return i;
}

static double converge_position(int port, double shift_mm, double rot_deg)
{
  position_scene(shift_mm, rot_deg);
  handeye_skill_request_t r = skill(2, RQ(SKILL_POSITION));
  r.p = "target.tr";
  r.s = "tool.bl";
  int i = run_to_converged(port, &r, 200);
  double d = sc_dist(sc.tool[0], sc.target[0]);
  fprintf(stderr, "position (camera 1 off by %.0f mm, %.0f deg): %.4f mm after %.2f s\n",
          shift_mm, rot_deg, d, i * 0.05);
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
  return d;
}

START_TEST(test_loop__position_converges_exact_calibration)
{
  ck_assert_double_lt(converge_position(7765, 0, 0), 0.1);
}
END_TEST

START_TEST(test_loop__position_converges_cameras_off)
{
  ck_assert_double_lt(converge_position(7766, 20, 3), 0.1);
}
END_TEST

static const double dL[3] = {0, 0.6, 0.8}, dM[3] = {0, -0.8, 0.6};
static const double A0[3] = {350, -20, 160};

static void pose_scene(double shift_mm, double rot_deg)
{
  memset(&sc, 0, sizeof sc);
  ck_assert_int_eq(sc_rig_load(&sc.rig, "config/cameras.ini", shift_mm, rot_deg), 0);
  sc.ntool = 3;
  for (int k = 0; k < 3; k++) {
    sc.tool[0][k] = A0[k];
    sc.tool[1][k] = A0[k] + 60 * dL[k];
    sc.tool[2][k] = A0[k] + 60 * dM[k];
    sc.target[0][k] = A0[k] + 15 * dL[k];    /* P, S on L, T on M at the goal */
    sc.target[1][k] = A0[k] + 45 * dL[k];
    sc.target[2][k] = A0[k] + 30 * dM[k];
  }
  sc.ntarget = 3;
  double r[3] = {0.05, -0.04, 0.06}, t[3] = {4, -6, 5};
  sc_tool_move(&sc, r, A0, t);             /* the start: ~5 deg and ~9 mm off */
  sc_add_line(&sc, "tool.l", true, 0, 1);
  sc_add_line(&sc, "tool.m", true, 0, 2);
  sc_add_point(&sc, "target.p", false, 0);
  sc_add_point(&sc, "target.s", false, 1);
  sc_add_point(&sc, "target.t", false, 2);
  fseq = aseq = 0;
  world_last_mono = 0;
  last_pub_mono = max_pub_gap_us = 0;
}

static void converge_pose(int port, double shift_mm, double rot_deg, double *pos_mm,
                          double *ang_deg)
{
  pose_scene(shift_mm, rot_deg);
  handeye_skill_request_t r = skill(3, RQ(SKILL_POSE));
  sc_pose_request(&r);
  int i = run_to_converged(port, &r, 300);
  double B0[3], C0[3];
  for (int k = 0; k < 3; k++) {
    B0[k] = A0[k] + dL[k];
    C0[k] = A0[k] + dM[k];
  }
  *pos_mm = sc_dist(sc.tool[0], A0);
  double a1 = sc_angle_deg(sc.tool[0], sc.tool[1], A0, B0);
  double a2 = sc_angle_deg(sc.tool[0], sc.tool[2], A0, C0);
  *ang_deg = a1 > a2 ? a1 : a2;
  fprintf(stderr, "pose (camera 1 off by %.0f mm, %.0f deg): %.4f mm, %.4f deg after %.2f s\n",
          shift_mm, rot_deg, *pos_mm, *ang_deg, i * 0.05);
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
}

START_TEST(test_loop__pose_converges_exact_calibration)
{
  double p, a;
  converge_pose(7767, 0, 0, &p, &a);
  ck_assert_double_lt(p, 0.1);
  ck_assert_double_lt(a, 0.05);
}
END_TEST

START_TEST(test_loop__pose_converges_cameras_off)
{
  double p, a;
  converge_pose(7768, 20, 3, &p, &a);
  ck_assert_double_lt(p, 0.1);
  ck_assert_double_lt(a, 0.05);
}
END_TEST

/* The shipped point.task through the real daemon: its setpoint change arrives as a
 * TRACKER_COMMAND, which the test's "tracker" applies to its setpoint features. */
static int ncmds;
static void on_tracker(const lcm_recv_buf_t *rb, const char *ch,
                       const handeye_tracker_command_t *m, void *u)
{
  (void)rb; (void)ch; (void)u;
  if (m->command == HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT && m->camera == -1 &&
      sc_set_setpoint(&sc, m->name, m->d1, m->d2, m->sender, m->seq) == 0)
    ncmds++;
}

START_TEST(test_lcm__point_task_with_setpoint_commands)
{
  memset(&sc, 0, sizeof sc);
  ck_assert_int_eq(sc_rig_load(&sc.rig, "config/cameras.ini", 0, 0), 0);
  sc.ntool = 2;
  double tool[2][3] = {{352, 60, 175}, {352, 150, 175}};   /* bl, br: 90 mm bottom edge */
  memcpy(sc.tool, tool, sizeof tool);
  sc.ntarget = 2;
  double tgt[2][3] = {{350, -45, 144}, {350, 45, 144}};     /* tl, tr */
  memcpy(sc.target, tgt, sizeof tgt);
  sc_add_setpoint(&sc, "tool.sp", true, 0, 1, 0.3, 0.7);     /* wherever it was left */
  sc_add_setpoint(&sc, "target.sp", false, 0, 1, 0.0, 0.5);
  fseq = aseq = 0;
  world_last_mono = 0;
  start_daemon(7769, ovloop, 4);
  handeye_tracker_command_t_subscription_t *sub =
      handeye_tracker_command_t_subscribe(lcm, "HANDEYE_TRACKER_COMMAND", on_tracker, NULL);
  ncmds = 0;
  static char text[8192];
  FILE *f = fopen("config/tasks/point.task", "r");
  ck_assert_ptr_nonnull(f);
  text[fread(text, 1, sizeof text - 1, f)] = '\0';
  fclose(f);
  for (int i = 0; i < 3; i++) world_tick(50000, true);
  handeye_skill_request_t r = skill(4, 0);
  r.command = RQ(CMD_TASK);
  r.task_text = text;
  request(&r);
  int i;
  for (i = 0; i < 400 && status.state != ST(DONE); i++) {
    world_tick(50000, true);
    ck_assert_msg(status.state == ST(RUNNING) || status.state == ST(DONE) || i < 2,
                  "state %d: %s", status.state, status.message);
  }
  handeye_tracker_command_t_unsubscribe(lcm, sub);
  ck_assert_msg(status.state == ST(DONE), "%s", status.message);
  ck_assert_int_ge(ncmds, 2);
  /* tool.bl about half a disk width (45 mm) above target.tr: the station is defined in each
   * image (Figure 6), not in 3-D, so it is near, not at, target.tr + 45 mm z */
  double *bl = sc.tool[0], *tr = sc.target[1];
  fprintf(stderr, "point.task: tool.bl - target.tr = (%.2f, %.2f, %.2f) mm after %.2f s\n",
          bl[0] - tr[0], bl[1] - tr[1], bl[2] - tr[2], i * 0.05);
  ck_assert_double_lt(fabs(bl[1] - tr[1]), 2.0);
  ck_assert_double_gt(bl[2] - tr[2], 40.0);
  ck_assert_double_lt(bl[2] - tr[2], 50.0);
  ck_assert_double_lt(fabs(bl[0] - tr[0]), 8.0);
  ck_assert(zero(&twists[ntwists - 1].tw));
  ck_assert_int_eq(WEXITSTATUS(stop_daemon()), 0);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"daemon_lcm", "stale", test_lcm__stale_features_stop_within_one_period, 60, TEARDOWN},
      {"daemon_lcm", "stale_timer", test_lcm__stale_features_stop_within_one_period_timer, 60, TEARDOWN},
      {"daemon_lcm", "frame_trigger", test_lcm__frame_trigger_cycles_on_every_second_frame, 60, TEARDOWN},
      {"daemon_lcm", "lost", test_lcm__lost_feature_stops, 60, TEARDOWN},
      {"daemon_lcm", "sigterm", test_lcm__sigterm_leaves_zero_twist_last, 60, TEARDOWN},
      {"daemon_lcm", "garbage", test_lcm__garbage_on_every_channel_counted, 60, TEARDOWN},
      {"daemon_lcm", "stale_hold", test_lcm__stale_hold_then_fresh_frames_resume, 60, TEARDOWN},
      {"daemon_lcm", "loop_position_exact", test_loop__position_converges_exact_calibration, 60, TEARDOWN},
      {"daemon_lcm", "loop_position_off", test_loop__position_converges_cameras_off, 60, TEARDOWN},
      {"daemon_lcm", "loop_pose_exact", test_loop__pose_converges_exact_calibration, 60, TEARDOWN},
      {"daemon_lcm", "loop_pose_off", test_loop__pose_converges_cameras_off, 60, TEARDOWN},
      {"daemon_lcm", "point_task", test_lcm__point_task_with_setpoint_commands, 60, TEARDOWN},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
