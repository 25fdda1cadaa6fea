/* test_online — the online calibration: libvs's one-camera solve (vs_calib_online_solve) and
 * the daemon's module (dmn_online) fed FEATURES and ARM_STATE messages made from known true
 * cameras (no images): a bumped camera is recovered, switches are bounded, a deliberately wrong
 * update is rolled back, and the [online] keys load. */
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dmn_config.h"
#include "dmn_online.h"
#include "he/geom.h"
#include "vs_calib.h"
#include "vs_calib_online.h"

#define DEG (M_PI / 180.0)
static const char *const NAMES[4] = {"tool.bl", "tool.br", "tool.tr", "tool.tl"};
static const double X_T[4][3] = {{1.5, -45, -94}, {1.5, 45, -94}, {1.5, 45, 0}, {1.5, -45, 0}};

/* The shipped nominal cameras. */
static void nominal(he_camera_cfg_t cfg[2], vs_camera_t cam[2])
{
  char err[512];
  for (int i = 0; i < 2; i++) {
    ck_assert_msg(he_camera_cfg_load(&cfg[i], "config/cameras.ini", "nominal", i, NULL, 0, err,
                                     sizeof err) == 0, "%s", err);
    double c[3], R[9];
    ck_assert_int_eq(he_camera_cfg_pose(&cfg[i], c, R), 0);
    ck_assert_int_eq(vs_camera_init(&cam[i], cfg[i].fx_px, cfg[i].fy_px, cfg[i].cx_px,
                                    cfg[i].cy_px, 0, 0, 0, 0, c, R), 0);
  }
}

/* cam moved by dp (W, mm) and turned by rot (W rotation vector, deg) about its centre. */
static vs_camera_t bumped(const vs_camera_t *cam, const double dp[3], const double rot_deg[3])
{
  vs_camera_t b = *cam;
  double w[3] = {rot_deg[0] * DEG, rot_deg[1] * DEG, rot_deg[2] * DEG};
  for (int k = 0; k < 3; k++) b.c[k] += dp[k];
  he_camera_turn(b.R, cam->R, w);
  return b;
}

/* The tool pose at step k of a slow loop about the shipped home (TCP (348.5, 120, 278)): moves
 * of +-40 mm along y and z, +-20 mm along x, turns of a few degrees. */
static void pose_k(int k, double p[3], double q[4])
{
  double ph = 2 * M_PI * k / 80.0;
  p[0] = 348.5 + 20 * sin(2 * ph);
  p[1] = 120 + 40 * sin(ph);
  p[2] = 278 + 40 * cos(ph);
  double w[3] = {0.05 * sin(ph), 0.04 * cos(ph), 0.03 * sin(3 * ph)}, R[9];
  he_so3_exp(R, w);
  he_R_to_quat(q, R);
}

static double pixel(const vs_camera_t *cam, const double p[3], const double q[4], int j, int a)
{
  vs_calib_pose_t pose;
  memcpy(pose.p_mm, p, sizeof pose.p_mm);
  memcpy(pose.q, q, sizeof pose.q);
  double r[2];
  ck_assert_int_eq(vs_calib_residual(r, NULL, NULL, NULL, NULL, cam, &pose, X_T[j], 0, 0), 0);
  return r[a];
}

static double dist_mm(const vs_camera_t *a, const vs_camera_t *b)
{
  double d, r;
  dmn_online_distance(a, b, &d, &r);
  return d;
}

static double dist_deg(const vs_camera_t *a, const vs_camera_t *b)
{
  double d, r;
  dmn_online_distance(a, b, &d, &r);
  return r / DEG;
}

/* ---- libvs: the one-camera solve --------------------------------------------------------- */

START_TEST(test_online__solve_recovers_a_known_offset)
{
  he_camera_cfg_t cfg[2];
  vs_camera_t cam[2];
  nominal(cfg, cam);
  const double dp[3] = {0, 50, 0}, rot[3] = {0, 0, 8};
  vs_camera_t truth = bumped(&cam[1], dp, rot);
  vs_calib_online_obs_t obs[4 * 20];
  int n = 0;
  for (int k = 0; k < 20; k++) {
    double p[3], q[4], R[9];
    pose_k(2 * k, p, q);
    he_quat_to_R(R, q);
    for (int j = 0; j < 4; j++) {
      for (int a = 0; a < 3; a++)
        obs[n].P_W_mm[a] = p[a] + R[3 * a] * X_T[j][0] + R[3 * a + 1] * X_T[j][1] + R[3 * a + 2] * X_T[j][2];
      obs[n].u_px = pixel(&truth, p, q, j, 0);
      obs[n].v_px = pixel(&truth, p, q, j, 1);
      n++;
    }
  }
  vs_calib_online_options_t opt;
  vs_calib_online_options_default(&opt);
  vs_calib_online_result_t res;
  ck_assert_int_eq(vs_calib_online_solve(&res, &cam[1], obs, n, &opt), 0);
  ck_assert_double_gt(res.rms_initial_px, 20);
  ck_assert_double_lt(res.rms_px, 1e-6);
  ck_assert_double_lt(dist_mm(&res.cam, &truth), 1e-4);
  ck_assert_double_lt(dist_deg(&res.cam, &truth), 1e-5);
  ck_assert_double_gt(res.cond, 1);
  ck_assert_double_lt(res.cond, 1e4);
  /* the RMS of the same observations at the truth, and refusals */
  double rms, cond;
  ck_assert_int_eq(vs_calib_online_rms(&rms, &cond, &truth, obs, n), 0);
  ck_assert_double_lt(rms, 1e-9);
  ck_assert_int_eq(vs_calib_online_solve(&res, &cam[1], obs, 2, &opt), VS_E_ARG);
  opt.max_iter = 0;
  ck_assert_int_eq(vs_calib_online_solve(&res, &cam[1], obs, n, &opt), VS_E_ARG);
  /* one frame of four coplanar corners alone: solvable, but worse conditioned */
  opt.max_iter = 15;
  ck_assert_int_eq(vs_calib_online_solve(&res, &cam[1], obs, 4, &opt), 0);
  ck_assert_double_gt(res.cond, cond);
}
END_TEST

/* ---- the daemon's module ----------------------------------------------------------------- */

static dmn_online_t on;

static void cfg_default(dmn_online_cfg_t *c)
{
  dmn_settings_t s;
  char err[512];
  const char *ov[] = {"online.enabled=true"};
  ck_assert_msg(dmn_settings_load(&s, "config/handeyed.ini", ov, 1, err, sizeof err) == 0, "%s",
                err);
  *c = s.c.online;
}

/* One 20 Hz frame k seen by the true cameras: its ARM_STATEs (one at the capture, one after)
 * and its FEATURES, then the step between cycles. Returns what dmn_online_step did. */
static bool feed(dmn_online_t *o, const vs_camera_t truth[2], int k)
{
  double p[3], q[4];
  pose_k(k, p, q);
  int64_t t = 1000000 + (int64_t)k * 50000;
  handeye_arm_state_t a;
  memset(&a, 0, sizeof a);
  a.utime = t;
  memcpy(a.tool_p_mm, p, sizeof a.tool_p_mm);
  memcpy(a.tool_q, q, sizeof a.tool_q);
  dmn_online_on_arm(o, &a);
  handeye_feature_t f[4];
  memset(f, 0, sizeof f);
  for (int j = 0; j < 4; j++) {
    f[j].name = (char *)NAMES[j];
    f[j].kind = HANDEYE_FEATURE_T_KIND_POINT;
    f[j].cmd_sender = "";
    for (int i = 0; i < 2; i++) {
      f[j].u_px[i] = pixel(&truth[i], p, q, j, 0);
      f[j].v_px[i] = pixel(&truth[i], p, q, j, 1);
    }
  }
  handeye_features_t m = {.utime = t, .seq = k, .nfeatures = 4, .features = f};
  dmn_online_on_features(o, &m);
  a.utime = t + 1;                  /* the next reading: the pose at capture is known */
  dmn_online_on_arm(o, &a);
  return dmn_online_step(o);
}

/* Feeds frames from k0 on until camera i's calibration in use is within 0.05 mm and 0.005 deg
 * of truth (at most nmax frames); checks that every switch stays within its bounds. Returns the
 * frame after the last fed. */
static int converge(dmn_online_t *o, const vs_camera_t truth[2], int i, int k0, int nmax)
{
  int k = k0;
  for (; k < k0 + nmax; k++) {
    vs_camera_t before = o->cam[i].in_use;
    if (feed(o, truth, k)) {
      he_camera_cfg_t c[2];
      dmn_online_take(o, c);
      ck_assert(!o->changed);
      ck_assert_double_le(dist_mm(&before, &o->cam[i].in_use), o->cfg.max_step_mm + 1e-9);
      ck_assert_double_le(dist_deg(&before, &o->cam[i].in_use), o->cfg.max_step_deg + 1e-9);
    }
    if (dist_mm(&o->cam[i].in_use, &truth[i]) < 0.05 &&
        dist_deg(&o->cam[i].in_use, &truth[i]) < 0.005 && !o->cam[i].checking)
      return k + 1;
  }
  ck_abort_msg("camera %d not recovered in %d frames: %.2f mm %.3f deg off", i, nmax,
               dist_mm(&o->cam[i].in_use, &truth[i]), dist_deg(&o->cam[i].in_use, &truth[i]));
  return k;
}

/* on (the shipped keys, enabled) with the cameras file's calibration, the true cameras that
 * calibration */
static void start_on_file(vs_camera_t cam[2], vs_camera_t truth[2])
{
  he_camera_cfg_t cfg[2];
  nominal(cfg, cam);
  dmn_online_cfg_t oc;
  cfg_default(&oc);
  char why[256];
  ck_assert_msg(dmn_online_init(&on, &oc, cfg, why, sizeof why) == 0, "%s", why);
  truth[0] = cam[0];
  truth[1] = cam[1];
}

START_TEST(test_online__recovers_a_bumped_camera_in_bounded_switches)
{
  vs_camera_t cam[2], truth[2];
  start_on_file(cam, truth);
  int k = 0;
  for (; k < 20; k++) ck_assert(!feed(&on, truth, k));   /* the file is right: no switch */
  ck_assert_int_eq(on.cam[0].updates + on.cam[1].updates, 0);
  const double dp[3] = {0, 50, 0}, rot[3] = {0, 0, 8};
  truth[1] = bumped(&cam[1], dp, rot);
  k = converge(&on, truth, 1, k, 200);
  /* 50 mm at 15 mm a switch: at least 4 switches, none rolled back; camera 0 untouched */
  ck_assert_int_ge(on.cam[1].updates, 4);
  ck_assert_int_eq(on.cam[1].rollbacks, 0);
  ck_assert_int_eq(on.cam[0].updates, 0);
  ck_assert_double_lt(dist_mm(&on.cam[0].in_use, &cam[0]), 1e-9);
  /* the message: the drift from the file is the bump */
  handeye_calibration_t m;
  dmn_online_message(&on, 5, 7, &m);
  ck_assert(m.online);
  ck_assert_double_lt(fabs(m.drift_mm[1] - 50), 0.05);
  ck_assert_double_lt(fabs(m.drift_deg[1] - 8), 0.005);
  ck_assert_int_eq(m.updates[1], on.cam[1].updates);
  /* the camera configs given to the skills hold the same pose */
  he_camera_cfg_t c[2];
  dmn_online_take(&on, c);
  double cc[3], R[9];
  ck_assert_int_eq(he_camera_cfg_pose(&c[1], cc, R), 0);
  for (int a = 0; a < 9; a++) ck_assert_double_lt(fabs(R[a] - on.cam[1].in_use.R[a]), 1e-9);
  for (int a = 0; a < 3; a++) ck_assert_double_lt(fabs(cc[a] - on.cam[1].in_use.c[a]), 1e-9);
  /* settled: more frames switch nothing */
  int64_t u = on.cam[1].updates;
  for (int j = 0; j < 40; j++) feed(&on, truth, k + j);
  ck_assert_int_eq(on.cam[1].updates, u);
}
END_TEST

START_TEST(test_online__corrupted_update_is_rolled_back)
{
  vs_camera_t cam[2], truth[2];
  start_on_file(cam, truth);
  int k = 0;
  for (; k < 20; k++) feed(&on, truth, k);
  /* a deliberately wrong update: camera 0 moved 20 mm and turned 1 deg */
  const double dp[3] = {0, 0, 20}, rot[3] = {1, 0, 0};
  vs_camera_t wrong = bumped(&cam[0], dp, rot);
  ck_assert_int_eq(dmn_online_force(&on, 0, &wrong), 0);
  ck_assert(on.changed);
  ck_assert_double_gt(dist_mm(&on.cam[0].in_use, &cam[0]), 19.9);
  for (int j = 0; j < on.cfg.check_frames; j++) feed(&on, truth, k++);
  ck_assert_int_eq(on.cam[0].rollbacks, 1);
  ck_assert_double_lt(dist_mm(&on.cam[0].in_use, &cam[0]), 1e-9);
  ck_assert_double_lt(dist_deg(&on.cam[0].in_use, &cam[0]), 1e-9);
  ck_assert(strstr(on.event, "rolled back") != NULL);
  /* a right update is kept: the camera bumped for real, then the truth forced in */
  truth[0] = wrong;
  ck_assert_int_eq(dmn_online_force(&on, 0, &wrong), 0);
  for (int j = 0; j < on.cfg.check_frames; j++) feed(&on, truth, k++);
  ck_assert_int_eq(on.cam[0].rollbacks, 1);
  ck_assert_double_lt(dist_mm(&on.cam[0].in_use, &wrong), 1e-9);
  ck_assert_int_eq(dmn_online_force(&on, 2, &wrong), -1);
}
END_TEST

START_TEST(test_online__off_and_unposed_frames_change_nothing)
{
  he_camera_cfg_t cfg[2];
  vs_camera_t cam[2], truth[2];
  nominal(cfg, cam);
  dmn_online_cfg_t oc;
  cfg_default(&oc);
  char why[256];
  const double dp[3] = {0, 50, 0}, rot[3] = {0, 0, 8};
  truth[0] = cam[0];
  truth[1] = bumped(&cam[1], dp, rot);
  oc.enabled = false;
  ck_assert_int_eq(dmn_online_init(&on, &oc, cfg, why, sizeof why), 0);
  for (int k = 0; k < 60; k++) ck_assert(!feed(&on, truth, k));
  ck_assert_int_eq(on.cam[1].updates, 0);
  ck_assert_int_eq(on.frames, 0);
  /* on, but the frames come without any ARM_STATE after them: no pose, no window */
  oc.enabled = true;
  ck_assert_int_eq(dmn_online_init(&on, &oc, cfg, why, sizeof why), 0);
  handeye_feature_t f = {.name = (char *)NAMES[0], .kind = HANDEYE_FEATURE_T_KIND_POINT,
                         .cmd_sender = ""};
  handeye_features_t m = {.utime = 5, .nfeatures = 1, .features = &f};
  for (int k = 0; k < 10; k++) {
    m.utime = 1000 + k;
    dmn_online_on_features(&on, &m);
    ck_assert(!dmn_online_step(&on));
  }
  ck_assert_int_eq(on.cam[0].win.n + on.cam[1].win.n, 0);
  /* a bad point list is refused */
  snprintf(oc.points, sizeof oc.points, "tool.bl tool.br");
  ck_assert_int_eq(dmn_online_init(&on, &oc, cfg, why, sizeof why), -1);
  ck_assert(strstr(why, "[online] points") != NULL);
}
END_TEST

START_TEST(test_online__config_keys_load_and_override)
{
  dmn_settings_t s;
  char err[512];
  ck_assert_msg(dmn_settings_load(&s, "config/handeyed.ini", NULL, 0, err, sizeof err) == 0, "%s",
                err);
  ck_assert(!s.c.online.enabled);
  ck_assert_str_eq(s.c.online.points, "tool.bl tool.br tool.tr tool.tl");
  ck_assert_double_eq(s.c.online.offsets_mm[2], -94);
  const char *ov[] = {"online.enabled=on", "online.max_step_mm=5", "online.window_frames=20"};
  ck_assert_msg(dmn_settings_load(&s, "config/handeyed.ini", ov, 3, err, sizeof err) == 0, "%s",
                err);
  ck_assert(s.c.online.enabled);
  ck_assert_double_eq(s.c.online.max_step_mm, 5);
  ck_assert_int_eq(s.c.online.window_frames, 20);
  const char *bad[] = {"online.window_frames=1000"};
  ck_assert_int_eq(dmn_settings_load(&s, "config/handeyed.ini", bad, 1, err, sizeof err), -1);
  ck_assert(strstr(err, "window_frames") != NULL);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"online", "solve", test_online__solve_recovers_a_known_offset, 30, NULL},
      {"online", "bumped", test_online__recovers_a_bumped_camera_in_bounded_switches, 60, NULL},
      {"online", "rollback", test_online__corrupted_update_is_rolled_back, 30, NULL},
      {"online", "off", test_online__off_and_unposed_frames_change_nothing, 30, NULL},
      {"online", "config", test_online__config_keys_load_and_override, 30, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
