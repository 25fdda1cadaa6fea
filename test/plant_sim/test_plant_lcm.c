/* Integration tests of handeye-plant over real LCM (udpm, ttl=0, private ports 7721-7724 and,
 * for the gripper and the blocks, 7741-7742): the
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
#include "lcmtypes/handeye_ack_t.h"
#include "lcmtypes/handeye_arm_state_t.h"
#include "lcmtypes/handeye_gripper_command_t.h"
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

/* ---- the gripper and the blocks ----------------------------------------------------------- */

/* What a gripper test sees: the newest ARM_STATE and SIM_TRUTH (decoded and validated by
 * he_decode_*, copied out) and the ACKs to its gripper commands. */
typedef struct {
  int states, truths, bad;
  double tool_p[3], tool_q[4];
  bool present, closed, truth_present;
  int holding, truth_holding, nblocks;
  double width_mm;
  char block_name[8][32];
  double block_p[8][3], block_q[8][4], grip_p[3];
  int64_t ack_seq;
  int8_t ack_result;
  char ack_msg[256];
} grip_seen_t;

static void on_grip_state(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
  (void)ch;
  grip_seen_t *g = u;
  handeye_arm_state_t m;
  char why[256];
  if (he_decode_arm_state(rb->data, rb->data_size, &m, why, sizeof why) != 0) {
    g->bad++;
    return;
  }
  g->states++;
  memcpy(g->tool_p, m.tool_p_mm, sizeof g->tool_p);
  memcpy(g->tool_q, m.tool_q, sizeof g->tool_q);
  g->present = m.gripper_present;
  g->closed = m.gripper_closed;
  g->holding = m.gripper_holding;
  g->width_mm = m.gripper_width_mm;
  handeye_arm_state_t_decode_cleanup(&m);
}

static void on_grip_truth(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
  (void)ch;
  grip_seen_t *g = u;
  handeye_sim_truth_t m;
  char why[256];
  if (he_decode_sim_truth(rb->data, rb->data_size, &m, why, sizeof why) != 0) {
    g->bad++;
    return;
  }
  g->truths++;
  g->nblocks = m.nblocks;
  for (int i = 0; i < m.nblocks && i < 8; i++) {
    snprintf(g->block_name[i], sizeof g->block_name[i], "%s", m.block_names[i]);
    memcpy(g->block_p[i], m.block_p_mm[i], sizeof g->block_p[i]);
    memcpy(g->block_q[i], m.block_q[i], sizeof g->block_q[i]);
  }
  g->truth_present = m.gripper_present;
  g->truth_holding = m.gripper_holding;
  memcpy(g->grip_p, m.gripper_p_mm, sizeof g->grip_p);
  handeye_sim_truth_t_decode_cleanup(&m);
}

static void on_grip_ack(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
  (void)ch;
  grip_seen_t *g = u;
  handeye_ack_t m;
  char why[256];
  if (he_decode_ack(rb->data, rb->data_size, &m, why, sizeof why) != 0) return;
  if (!strcmp(m.sender, "test_plant_lcm") && !strcmp(m.channel, "HANDEYE_GRIPPER_COMMAND")) {
    g->ack_seq = m.seq;
    g->ack_result = m.result;
    snprintf(g->ack_msg, sizeof g->ack_msg, "%s", m.message);
  }
  handeye_ack_t_decode_cleanup(&m);
}

static lcm_t *grip_join(const char *url, grip_seen_t *g)
{
  lcm_t *lcm = lcm_create(url);
  ck_assert_ptr_nonnull(lcm);
  lcm_subscribe(lcm, "HANDEYE_ARM_STATE", on_grip_state, g);
  lcm_subscribe(lcm, "HANDEYE_SIM_TRUTH", on_grip_truth, g);
  lcm_subscribe(lcm, "HANDEYE_ACK", on_grip_ack, g);
  return lcm;
}

/* Sends gripper command (seq, command) until its ACK arrives (at most 2 s); returns the result. */
static int8_t grip_command(lcm_t *lcm, grip_seen_t *g, int64_t seq, int8_t command)
{
  handeye_gripper_command_t c;
  memset(&c, 0, sizeof c);
  c.utime = he_utime_now();
  c.sender = "test_plant_lcm";
  c.seq = seq;
  c.id = 1;
  c.command = command;
  g->ack_seq = 0;
  for (int k = 0; k < 20 && g->ack_seq != seq; k++) {
    handeye_gripper_command_t_publish(lcm, "HANDEYE_GRIPPER_COMMAND", &c);
    listen_for(lcm, 0.1);
  }
  ck_assert_msg(g->ack_seq == seq, "no ACK to gripper command seq %lld", (long long)seq);
  return g->ack_result;
}

/* Moves the tool (ARM_STATE's pose) to p_goal, turned yaw_rad about W's z from the identity, by
 * dynamic twists at 50 Hz (proportional, at most 80 mm/s and 0.5 rad/s), until within 0.3 mm and
 * 0.003 rad (at most 20 s); then a stop. */
static void grip_move_to(lcm_t *lcm, grip_seen_t *g, const double p_goal[3], double yaw_rad)
{
  const double qg[4] = {cos(yaw_rad / 2), 0, 0, sin(yaw_rad / 2)};
  int64_t end = he_mono_us() + 20000000;
  double e_p = 1e9, e_r = 1e9;
  while (he_mono_us() < end && (e_p > 0.3 || e_r > 0.003)) {
    const double *q = g->tool_q;
    /* q_err = qg * conj(q): the rotation left to go, W */
    double qc[4] = {q[0], -q[1], -q[2], -q[3]}, v[3];
    double w = qg[0] * qc[0] - qg[1] * qc[1] - qg[2] * qc[2] - qg[3] * qc[3];
    v[0] = qg[0] * qc[1] + qg[1] * qc[0] + qg[2] * qc[3] - qg[3] * qc[2];
    v[1] = qg[0] * qc[2] - qg[1] * qc[3] + qg[2] * qc[0] + qg[3] * qc[1];
    v[2] = qg[0] * qc[3] + qg[1] * qc[2] - qg[2] * qc[1] + qg[3] * qc[0];
    if (w < 0) {
      w = -w;
      for (int k = 0; k < 3; k++) v[k] = -v[k];
    }
    double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    double ang = 2 * atan2(nv, w), rv[3], dp[3];
    for (int k = 0; k < 3; k++) rv[k] = nv > 1e-12 ? v[k] / nv * ang : 0;
    for (int k = 0; k < 3; k++) dp[k] = p_goal[k] - g->tool_p[k];
    e_p = sqrt(dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]);
    e_r = ang;
    double sv = 4 * e_p > 80 ? 80 / e_p : 4, sw = 4 * ang > 0.5 ? 0.5 / ang : 4;
    handeye_twist_t t;
    memset(&t, 0, sizeof t);
    t.utime = he_utime_now();
    t.mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
    for (int k = 0; k < 3; k++) {
      t.v_mmps[k] = sv * dp[k];
      t.w_radps[k] = sw * rv[k];
      t.a_mm[k] = g->tool_p[k];
    }
    handeye_twist_t_publish(lcm, "HANDEYE_TWIST", &t);
    listen_for(lcm, 0.02);
  }
  handeye_twist_t t;
  memset(&t, 0, sizeof t);
  t.utime = he_utime_now();
  t.mode = HANDEYE_TWIST_T_MODE_STOP;
  handeye_twist_t_publish(lcm, "HANDEYE_TWIST", &t);
  ck_assert_msg(e_p <= 0.3 && e_r <= 0.003, "tool %.2f mm, %.4f rad from (%.1f, %.1f, %.1f) yaw %.3f",
                e_p, e_r, p_goal[0], p_goal[1], p_goal[2], yaw_rad);
}

/* Block c of config/scenes/tower.ini (40 mm, 50 g, bottom face centred at (340, 100, 40) on the
 * table z = 40, turned 25 deg): the fingers over it, tips 10 mm above the table; closed, lifted
 * 50 mm; opened. */
START_TEST(test_lcm__gripper_grasps_lifts_and_releases_a_block)
{
  grip_seen_t g = {0};
  lcm_t *lcm = grip_join(URL(7741), &g);
  const char *args[] = {"--lcm-url", URL(7741), "--set", "sim.headless=true", "--set", "sim.headless_speed=1",
                        "--set", "sim.scene=config/scenes/tower.ini", "--set", "sim.gripper=parallel", NULL};
  pid_t pid = spawn(args);
  listen_for(lcm, 0.6);
  ck_assert_msg(g.states > 3 && g.truths > 3 && g.bad == 0, "%d states, %d truths, %d invalid", g.states,
                g.truths, g.bad);
  ck_assert(g.present && g.truth_present);
  ck_assert_int_eq(g.holding, -1);
  ck_assert_double_eq_tol(g.width_mm, 80, 0.01);
  ck_assert_int_eq(g.nblocks, 3);
  ck_assert_str_eq(g.block_name[2], "c");
  ck_assert_double_eq_tol(g.block_p[2][2], 40, 0.05);   /* resting on the table */
  double b0[3];
  memcpy(b0, g.block_p[2], sizeof b0);

  const double yaw = 25 * M_PI / 180;
  double above[3] = {b0[0], b0[1], 40 + 40 + 20}, down[3] = {b0[0], b0[1], 50};
  grip_move_to(lcm, &g, above, yaw);
  grip_move_to(lcm, &g, down, yaw);
  ck_assert_int_eq(grip_command(lcm, &g, 1, HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE), HANDEYE_ACK_T_RESULT_APPLIED);
  int64_t end = he_mono_us() + 4000000;
  while (he_mono_us() < end && !(g.closed && g.holding == 2)) listen_for(lcm, 0.05);
  ck_assert_msg(g.closed && g.holding == 2, "closed %d holding %d width %.2f mm", g.closed, g.holding, g.width_mm);
  ck_assert_double_eq_tol(g.width_mm, 40, 0.5);

  /* lifted 50 mm: the block with the palm, held */
  double up[3] = {down[0], down[1], down[2] + 50};
  grip_move_to(lcm, &g, up, yaw);
  listen_for(lcm, 0.3);
  ck_assert_msg(fabs(g.block_p[2][2] - (b0[2] + 50)) < 2 && fabs(g.block_p[2][0] - b0[0]) < 2 &&
                    fabs(g.block_p[2][1] - b0[1]) < 2,
                "block at (%.2f, %.2f, %.2f) after a 50 mm lift from (%.2f, %.2f, %.2f)", g.block_p[2][0],
                g.block_p[2][1], g.block_p[2][2], b0[0], b0[1], b0[2]);
  ck_assert_double_eq_tol(g.grip_p[2] - g.block_p[2][2], 10, 2);   /* where it was grasped in G */
  ck_assert_int_eq(g.holding, 2);
  ck_assert_int_eq(g.truth_holding, 2);

  /* a malformed command is refused, naming what was wrong; nothing changes */
  ck_assert_int_eq(grip_command(lcm, &g, 2, 7), HANDEYE_ACK_T_RESULT_REFUSED);
  ck_assert_msg(strstr(g.ack_msg, "gripper_command_t.command = 7"), "ACK '%s'", g.ack_msg);
  listen_for(lcm, 0.2);
  ck_assert_int_eq(g.holding, 2);

  /* opened: the block falls 50 mm and settles on the table */
  ck_assert_int_eq(grip_command(lcm, &g, 3, HANDEYE_GRIPPER_COMMAND_T_CMD_OPEN), HANDEYE_ACK_T_RESULT_APPLIED);
  listen_for(lcm, 1.5);
  double z1 = g.block_p[2][2], q1 = fabs(g.block_q[2][0]);
  listen_for(lcm, 0.5);
  ck_assert_int_eq(g.holding, -1);
  ck_assert_msg(fabs(g.block_p[2][2] - 40) < 0.1 && fabs(g.block_p[2][2] - z1) < 0.05,
                "block at z %.3f mm (%.3f mm 0.5 s before), the table at 40", g.block_p[2][2], z1);
  ck_assert_double_eq_tol(fabs(g.block_q[2][0]), q1, 1e-4);   /* at rest, upright on its face */
  ck_assert_int_eq(grip_command(lcm, &g, 3, HANDEYE_GRIPPER_COMMAND_T_CMD_OPEN), HANDEYE_ACK_T_RESULT_DUPLICATE);
  ck_assert_int_eq(stop(pid, SIGINT), 0);
  lcm_destroy(lcm);
}
END_TEST

/* The shipped scene has no blocks and the lab no gripper: no block poses, present = false, and
 * a gripper command is refused. */
START_TEST(test_lcm__no_blocks_no_gripper)
{
  grip_seen_t g = {0};
  g.holding = g.truth_holding = 99;
  lcm_t *lcm = grip_join(URL(7742), &g);
  const char *args[] = {"--lcm-url", URL(7742), "--set", "sim.headless=true", "--set", "sim.headless_speed=1", NULL};
  pid_t pid = spawn(args);
  listen_for(lcm, 0.6);
  ck_assert_msg(g.states > 3 && g.truths > 3 && g.bad == 0, "%d states, %d truths, %d invalid", g.states,
                g.truths, g.bad);
  ck_assert_int_eq(g.nblocks, 0);
  ck_assert(!g.present && !g.truth_present);
  ck_assert_int_eq(g.holding, -1);
  ck_assert_double_eq(g.width_mm, 0);
  ck_assert_int_eq(grip_command(lcm, &g, 1, HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE), HANDEYE_ACK_T_RESULT_REFUSED);
  ck_assert_msg(strstr(g.ack_msg, "no gripper"), "ACK '%s'", g.ack_msg);
  ck_assert_int_eq(stop(pid, SIGINT), 0);
  lcm_destroy(lcm);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"plant_lcm", "publishes_images_truth_state_heartbeat", test_lcm__publishes_images_truth_state_heartbeat, 30, NULL},
      {"plant_lcm", "twists_move_arm_deadman_and_rejects", test_lcm__twists_move_arm_deadman_and_rejects, 30, NULL},
      {"plant_lcm", "bad_config_exits_2", test_lcm__bad_config_exits_2, 30, NULL},
      {"plant_lcm", "gripper_grasps_lifts_and_releases_a_block", test_lcm__gripper_grasps_lifts_and_releases_a_block, 90, NULL},
      {"plant_lcm", "no_blocks_no_gripper", test_lcm__no_blocks_no_gripper, 30, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
