/* Integration tests of handeye-plant over real LCM (udpm, ttl=0, private ports 7721-7724): the
 * process is started as it is deployed, its messages are checked as a tracker, a daemon and a
 * supervisor would see them. */
#include "check_main.h"
#include <lcm/lcm.h>
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "he/time.h"
#include "he/validate.h"
#include "lcmtypes/handeye_arm_state_t.h"
#include "lcmtypes/handeye_heartbeat_t.h"
#include "lcmtypes/handeye_sim_control_t.h"
#include "lcmtypes/handeye_sim_truth_t.h"
#include "lcmtypes/handeye_stereo_image_t.h"
#include "lcmtypes/handeye_twist_t.h"
#include "sim_control.h"

#define URL(port) "udpm://239.255.76.67:" #port "?ttl=0"
#define RECV "&recv_buf_size=4194304"

static pid_t spawn(const char *const *args)
{
  const char *build = getenv("HANDEYE_BUILD");
  char exe[1024];
  snprintf(exe, sizeof exe, "%s/bin/handeye-plant", build ? build : "build");
  pid_t pid = fork();
  ck_assert_int_ge(pid, 0);
  if (pid == 0) {
    const char *argv[32] = {exe};
    int n = 1;
    for (int i = 0; args[i] && n < 31; i++) argv[n++] = args[i];
    argv[n] = NULL;
    execv(exe, (char *const *)argv);
    _exit(127);
  }
  return pid;
}

/* Sends sig and waits up to 3 s; returns the exit status (or -1 if it did not exit). */
static int stop(pid_t pid, int sig)
{
  kill(pid, sig);
  for (int k = 0; k < 300; k++) {
    int st;
    if (waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    usleep(10000);
  }
  kill(pid, SIGKILL);
  waitpid(pid, NULL, 0);
  return -1;
}

typedef struct {
  int images, bad_images, truths, states, heartbeats;
  int64_t last_img_utime, last_truth_utime, img_lag;
  int64_t lags[256];   /* img_lag of each image since the last reset (nlags of them) */
  int nlags;
  bool img_utime_increasing;
  handeye_arm_state_t last_state;
  double state_p[3];
  int8_t states_seen[8];
  int64_t rejected;
  int64_t last_state_utime, max_state_gap_us;   /* plant_sim's own ARM_STATE stamps */
  double cam1_c[3];
  int npoints;
  bool hb_has_frames;
  handeye_stereo_image_t_subscription_t *sub_img;
  handeye_sim_truth_t_subscription_t *sub_truth;
  handeye_arm_state_t_subscription_t *sub_state;
  handeye_heartbeat_t_subscription_t *sub_hb;
} seen_t;

static void on_img(const lcm_recv_buf_t *rb, const char *ch, const handeye_stereo_image_t *m, void *u)
{
  (void)rb; (void)ch;
  seen_t *s = u;
  char why[256];
  bool ok = he_validate_stereo_image(m, why, sizeof why) == 0;
  for (int i = 0; i < 2; i++)
    ok = ok && m->images[i].width == 640 && m->images[i].height == 480 &&
         m->images[i].pixelformat == HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8 && m->images[i].camera == i;
  ok = ok && !strcmp(m->source, "plant_sim");
  if (!ok) s->bad_images++;
  if (s->images && m->utime <= s->last_img_utime) s->img_utime_increasing = false;
  s->last_img_utime = m->utime;
  s->img_lag = s->last_truth_utime - m->utime;   /* truth of the previous tick vs this capture */
  if (s->last_truth_utime && s->nlags < (int)(sizeof s->lags / sizeof s->lags[0])) s->lags[s->nlags++] = s->img_lag;
  s->images++;
}

static void on_truth(const lcm_recv_buf_t *rb, const char *ch, const handeye_sim_truth_t *m, void *u)
{
  (void)rb; (void)ch;
  seen_t *s = u;
  s->truths++;
  s->last_truth_utime = m->utime;
  s->npoints = m->npoints;
  memcpy(s->cam1_c, m->cam_c_mm[1], sizeof s->cam1_c);
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, const handeye_arm_state_t *m, void *u)
{
  (void)rb; (void)ch;
  seen_t *s = u;
  s->states++;
  if (s->last_state_utime && m->utime - s->last_state_utime > s->max_state_gap_us)
    s->max_state_gap_us = m->utime - s->last_state_utime;
  s->last_state_utime = m->utime;
  memcpy(s->state_p, m->tool_p_mm, sizeof s->state_p);
  if (m->state >= 0 && m->state < 8) s->states_seen[m->state] = 1;
  s->rejected = m->twists_rejected;
}

static void on_hb(const lcm_recv_buf_t *rb, const char *ch, const handeye_heartbeat_t *m, void *u)
{
  (void)rb; (void)ch;
  seen_t *s = u;
  if (strcmp(m->process, "handeye-plant")) return;
  s->heartbeats++;
  for (int i = 0; i < m->ncounters; i++)
    if (!strcmp(m->counter_names[i], "frames") && m->counter_values[i] > 0) s->hb_has_frames = true;
}

static void leave(lcm_t *lcm, seen_t *s)
{
  handeye_stereo_image_t_unsubscribe(lcm, s->sub_img);
  handeye_sim_truth_t_unsubscribe(lcm, s->sub_truth);
  handeye_arm_state_t_unsubscribe(lcm, s->sub_state);
  handeye_heartbeat_t_unsubscribe(lcm, s->sub_hb);
  lcm_destroy(lcm);
}

static int cmp_i64(const void *a, const void *b)
{
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

/* The median image lag since the last reset: one image held back by a stall of the plant (a VM
 * freeze, "fell behind real time") must not decide what the delay is. */
static int64_t median_lag(seen_t *s)
{
  ck_assert_msg(s->nlags >= 3, "only %d images to measure the lag on", s->nlags);
  int64_t v[256];
  memcpy(v, s->lags, (size_t)s->nlags * sizeof v[0]);
  qsort(v, (size_t)s->nlags, sizeof v[0], cmp_i64);
  return v[s->nlags / 2];
}

static void listen_for(lcm_t *lcm, double secs)
{
  int64_t end = he_mono_us() + (int64_t)(secs * 1e6);
  while (he_mono_us() < end) lcm_handle_timeout(lcm, 20);
}

static lcm_t *join(const char *url, seen_t *s)
{
  lcm_t *lcm = lcm_create(url);
  ck_assert_ptr_nonnull(lcm);
  s->sub_img = handeye_stereo_image_t_subscribe(lcm, "HANDEYE_IMAGES", on_img, s);
  s->sub_truth = handeye_sim_truth_t_subscribe(lcm, "HANDEYE_SIM_TRUTH", on_truth, s);
  s->sub_state = handeye_arm_state_t_subscribe(lcm, "HANDEYE_ARM_STATE", on_state, s);
  s->sub_hb = handeye_heartbeat_t_subscribe(lcm, "HANDEYE_HEARTBEAT", on_hb, s);
  s->img_utime_increasing = true;
  return lcm;
}

START_TEST(test_lcm__publishes_images_truth_state_heartbeat)
{
  seen_t s = {0};
  lcm_t *lcm = join(URL(7721) RECV, &s);
  const char *args[] = {"--lcm-url", URL(7721), NULL};
  pid_t pid = spawn(args);
  listen_for(lcm, 2.2);
  /* 20 Hz each, over ~2 s less start-up */
  ck_assert_msg(s.images >= 25, "%d stereo images", s.images);
  ck_assert_int_eq(s.bad_images, 0);
  ck_assert(s.img_utime_increasing);
  ck_assert_msg(s.truths >= 25 && s.states >= 25, "%d truths, %d states", s.truths, s.states);
  ck_assert_int_eq(s.npoints, 8);
  ck_assert_msg(s.heartbeats >= 1 && s.hb_has_frames, "heartbeats %d", s.heartbeats);

  /* SIM_CONTROL: move camera 1 by 10 mm along y; the truth follows */
  double y0 = s.cam1_c[1];
  handeye_sim_control_t c = tp_sim_control("test_plant_lcm", HANDEYE_SIM_CONTROL_T_CMD_MOVE_CAMERA, 1);
  c.dp_mm[1] = 10;
  handeye_sim_control_t_publish(lcm, "HANDEYE_SIM_CONTROL", &c);
  listen_for(lcm, 0.3);
  ck_assert_double_eq_tol(s.cam1_c[1], y0 + 10, 1e-9);

  /* an extra delay of 2 frames: images arrive stamped 100 ms before the current truth */
  /* at an image's arrival the latest truth is from the tick before (published after the image) */
  int64_t lag0 = median_lag(&s);
  ck_assert_msg(lag0 >= -100000 && lag0 <= 0, "median lag before %lld us", (long long)lag0);
  c.command = HANDEYE_SIM_CONTROL_T_CMD_SET_DELAY;
  c.seq = 2;
  c.value = 2;
  handeye_sim_control_t_publish(lcm, "HANDEYE_SIM_CONTROL", &c);
  listen_for(lcm, 0.3);   /* the delay takes effect */
  s.nlags = 0;
  listen_for(lcm, 0.6);
  int64_t lag = median_lag(&s);
  /* 2 frames = 100 ms more than before, within half a frame: 1 or 3 frames fail */
  ck_assert_msg(llabs(lag - lag0 - 100000) <= 25000, "median lag with 2 frames of delay %lld us "
                "(%lld us before) over %d images", (long long)lag, (long long)lag0, s.nlags);

  ck_assert_int_eq(stop(pid, SIGTERM), 0);
  leave(lcm, &s);
}
END_TEST

static void send_twist(lcm_t *lcm, double vy, double bad)
{
  handeye_twist_t t;
  memset(&t, 0, sizeof t);
  t.utime = he_utime_now();
  t.mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
  t.v_mmps[1] = vy;
  t.v_mmps[2] = bad;
  handeye_twist_t_publish(lcm, "HANDEYE_TWIST", &t);
}

START_TEST(test_lcm__twists_move_arm_deadman_and_rejects)
{
  seen_t s = {0};
  lcm_t *lcm = join(URL(7722), &s);
  const char *args[] = {"--lcm-url", URL(7722), "--set", "sim.headless=true", "--set", "sim.headless_speed=1", NULL};
  pid_t pid = spawn(args);
  listen_for(lcm, 0.5);
  ck_assert_msg(s.states > 3, "no ARM_STATE from a headless plant");
  ck_assert_int_eq(s.images, 0);   /* headless: no rendering */
  /* 1 s of 50 mm/s at the daemon's 10 Hz, then the dead-man stops it. Commanded for the time
   * between the first and the last twist as this test really sent them (a loaded machine may
   * stretch the nominal 0.9 s), then on until the dead-man bound (250 ms) and the
   * deceleration; less the start ramp: nominally 50 .. 63 mm. The low end is wide: after a
   * stall of its own (a VM freeze) plant_sim resumes from the present and loses that motion.
   * A stall of more than 150 ms of this test between two twists, or of plant_sim between two
   * ARM_STATEs, changes the motion itself (the dead-man may cut in): only then is the run
   * repeated, at most 3 times. The exact velocity tracking is test_plant's (in-process,
   * simulated time). */
  double moved = 0, lo = 0, hi = 0, span_s = 0;
  bool ok = false;
  for (int attempt = 1; attempt <= 3 && !ok; attempt++) {
    double p0[3];
    memcpy(p0, s.state_p, sizeof p0);
    memset(s.states_seen, 0, sizeof s.states_seen);
    s.max_state_gap_us = 0;
    int64_t t_first = he_mono_us(), t_last = t_first, max_twist_gap = 0;
    for (int k = 0; k < 10; k++) {
      int64_t t = he_mono_us();
      if (k > 0 && t - t_last > max_twist_gap) max_twist_gap = t - t_last;
      t_last = t;
      send_twist(lcm, 50, 0);
      listen_for(lcm, 0.1);
    }
    bool moving_seen = s.states_seen[HANDEYE_ARM_STATE_T_STATE_MOVING];
    int64_t state_gap = s.max_state_gap_us;
    listen_for(lcm, 0.6);   /* the dead-man stops it */
    ck_assert(s.states_seen[HANDEYE_ARM_STATE_T_STATE_DEADMAN]);
    moved = s.state_p[1] - p0[1];
    span_s = (t_last - t_first) / 1e6;
    lo = 0.75 * 50.0 * span_s;
    hi = 50.0 * (span_s + 0.25) + 6.0;
    ok = moving_seen && moved > lo && moved < hi;
    if (!ok) {
      bool stalled = max_twist_gap > 150000 || state_gap > 150000;
      ck_assert_msg(stalled, "moved %.1f mm along y (MOVING seen %d), expected %.1f .. %.1f for "
                    "twists sent over %.3f s; no stall (twists %.0f ms, ARM_STATE %.0f ms apart "
                    "at most)", moved, moving_seen, lo, hi, span_s, max_twist_gap / 1e3,
                    state_gap / 1e3);
      fprintf(stderr, "deadman: attempt %d moved %.1f mm (expected %.1f .. %.1f) after a stall "
              "(twists %.0f ms, ARM_STATE %.0f ms apart): again\n", attempt, moved, lo, hi,
              max_twist_gap / 1e3, state_gap / 1e3);
      listen_for(lcm, 0.3);
    }
  }
  ck_assert_msg(ok, "moved %.1f mm along y, expected %.1f .. %.1f for twists sent over %.3f s "
                "(stalled in 3 attempts)", moved, lo, hi, span_s);
  double p1 = s.state_p[1];
  listen_for(lcm, 0.3);
  ck_assert_double_eq_tol(s.state_p[1], p1, 0.05);   /* at rest */

  /* garbage and a NaN twist are rejected and counted */
  const char junk[7] = "garbage";
  lcm_publish(lcm, "HANDEYE_TWIST", junk, sizeof junk);
  send_twist(lcm, 50, NAN);
  listen_for(lcm, 0.3);
  ck_assert_msg(s.rejected == 2, "twists_rejected %lld", (long long)s.rejected);
  ck_assert(s.states_seen[HANDEYE_ARM_STATE_T_STATE_REJECTED]);

  ck_assert_int_eq(stop(pid, SIGINT), 0);
  leave(lcm, &s);
}
END_TEST

START_TEST(test_lcm__bad_config_exits_2)
{
  const char *args[] = {"--lcm-url", URL(7723), "--set", "camera.noise_sigma=-1", NULL};
  pid_t pid = spawn(args);
  int st;
  waitpid(pid, &st, 0);
  ck_assert(WIFEXITED(st));
  ck_assert_int_eq(WEXITSTATUS(st), 2);
  const char *args2[] = {"--config", "config/does-not-exist.ini", NULL};
  pid = spawn(args2);
  waitpid(pid, &st, 0);
  ck_assert(WIFEXITED(st));
  ck_assert_int_eq(WEXITSTATUS(st), 2);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"plant_lcm", "publishes_images_truth_state_heartbeat", test_lcm__publishes_images_truth_state_heartbeat, 30, NULL},
      {"plant_lcm", "twists_move_arm_deadman_and_rejects", test_lcm__twists_move_arm_deadman_and_rejects, 30, NULL},
      {"plant_lcm", "bad_config_exits_2", test_lcm__bad_config_exits_2, 30, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
