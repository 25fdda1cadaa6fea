/* test_daemon — handeyed's modules in-process: task files, config, request validation, the
 * state machine, every safety trigger (zero twist in the same cycle), the clamps, static
 * mode, and the LCM handlers over memq://. Time is simulated: every cycle gets its own
 * monotonic and wall-clock instant. */
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dmn_config.h"
#include "dmn_ctl.h"
#include "dmn_daemon.h"
#include "dmn_scene.h"
#include "he/geom.h"
#include "dmn_task.h"
#include "he/geom.h"
#include "he/time.h"

#define ST(x) HANDEYE_STATUS_T_STATE_##x
#define FT(x) HANDEYE_STATUS_T_FAULT_##x
#define RQ(x) HANDEYE_SKILL_REQUEST_T_##x

/* ---- task files ------------------------------------------------------------------------ */

static dmn_task_t task;

START_TEST(test_task__parses_shipped_files)
{
  char err[512];
  ck_assert_msg(dmn_task_load(&task, "config/tasks/square.task", err, sizeof err) == 0, "%s", err);
  ck_assert_str_eq(task.name, "square");
  ck_assert_int_eq(task.nsteps, 7);
  ck_assert_int_ge(task.repeat, 1);
  /* station 2: P half a disk length above target.tr, S = tool.bl */
  const dmn_step_t *st = &task.step[1];
  ck_assert_int_eq(st->skill, RQ(SKILL_POSITION));
  ck_assert_str_eq(st->role[DMN_ROLE_S], "tool.sp");
  ck_assert_str_eq(st->role[DMN_ROLE_P], "target.sp");
  ck_assert_int_eq(st->nsetpoints, 2);
  ck_assert_str_eq(st->setpoint[1].name, "target.sp");
  ck_assert_double_eq(st->setpoint[1].d1, -0.5);
  ck_assert_double_eq(st->setpoint[1].d2, 1.0);
  ck_assert_double_eq(st->k1, 6.0);    /* defaults reach every step */
  ck_assert_double_eq(st->k2, 0.0);
  ck_assert_double_eq(task.step[2].ramp_s, 0);   /* point-to-point: the setpoints jump */
  /* reversed: the last station is the first */
  ck_assert_double_eq(task.step[6].setpoint[1].d2, task.step[0].setpoint[1].d2);
  ck_assert_double_eq(task.step[6].setpoint[1].d1, task.step[0].setpoint[1].d1);
  ck_assert_msg(dmn_task_load(&task, "config/tasks/point.task", err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(task.nsteps, 1);
  ck_assert_msg(dmn_task_load(&task, "config/tasks/tower.task", err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(task.step[0].gripper, HANDEYE_GRIPPER_COMMAND_T_CMD_OPEN);
  ck_assert_int_eq(task.step[3].gripper, HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE);
  ck_assert_int_eq(task.step[3].skill, RQ(SKILL_NONE));
  ck_assert_str_eq(task.step[2].role[DMN_ROLE_S], "g.sp");
}
END_TEST

static const struct {
  const char *text;
  const char *expect;   /* substring of the error, incl. the line number */
} bad_tasks[] = {
    {"step a\n  skill position\n  s x\n", "task:1: step 'a': skill position needs feature role P"},
    {"step a\n  skill position\n  p x\n  s y\n  bogus 3\n", "task:5: unknown keyword 'bogus'"},
    {"step a\n  skill flying\n", "task:2: unknown skill 'flying'"},
    {"step a\n skill position\n p x\n s y\n k1 abc\n", "task:5: k1: 'abc' is not a number"},
    {"step a\n skill position\n p x\n s y\n setpoint x $nope 1\n", "task:5: setpoint d1: unknown variable"},
    {"setpoint x 0 0\nstep a\n", "task:1: 'setpoint' belongs inside a step"},
    {"# nothing\n\n", "task:2: no steps"},
    {"step a\n skill position\n p x\n s y\nrepeat 2\n", "task:5: 'repeat' must come once, before the steps"},
    {"repeat 0\nstep a\n", "task:1: repeat: 0 is outside"},
    {"step a\n skill position\n p x\n s y\n dwell -1\n", "task:5: dwell: -1 is outside"},
    {"step a\n skill position\n p x\n s y\n approach on\n", "task:1: step 'a': approach is only for the pose skill"},
    {"step a\n skill position\n p x\n s y\nstep b\n skill pose\n p x\n", "task:5: step 'b': skill pose needs"},
    {"step a b\n", "task:1: 'step' takes 1 argument, got 2"},
    {"step a\n skill position\n p bad\"name\n", "task:3: bad feature name"},
    {"step a\n skill position\n p x\n s y\nscene s.ini\n", "task:5: 'scene' belongs before the steps"},
    {"tracker a;b\nstep a\n", "task:1: tracker: 'a;b' is not a path"},
    {"plant sim.gripper\nstep a\n", "task:1: 'plant' takes 2 arguments, got 1"},
    {"gripper close\nstep a\n", "task:1: 'gripper' belongs inside a step"},
    {"step a\n gripper shut\n", "task:2: gripper: expected open or close, got 'shut'"},
    {"step a\n gripper close\n skill position\n p x\n s y\n", "task:1: step 'a': a gripper step runs no skill"},
    {"step a\n gripper open\n setpoint x 0 0\n", "task:1: step 'a': a gripper step takes no"},
};

START_TEST(test_task__rejects_malformed_with_line_numbers)
{
  char err[512];
  for (size_t i = 0; i < sizeof bad_tasks / sizeof bad_tasks[0]; i++) {
    ck_assert_int_eq(dmn_task_parse(&task, bad_tasks[i].text, "task", err, sizeof err), -1);
    ck_assert_msg(strstr(err, bad_tasks[i].expect), "case %zu: got '%s', expected '%s'", i, err,
                  bad_tasks[i].expect);
  }
}
END_TEST

START_TEST(test_task__variables_and_flipped_sign)
{
  char err[256];
  const char *t = "let up = 0.5\nstep a\n skill position\n p x\n s y\n setpoint x -$up $up\n";
  ck_assert_msg(dmn_task_parse(&task, t, "t", err, sizeof err) == 0, "%s", err);
  ck_assert_double_eq(task.step[0].setpoint[0].d1, -0.5);
  ck_assert_double_eq(task.step[0].setpoint[0].d2, 0.5);
  ck_assert_double_eq(task.step[0].dwell_s, -1.0);   /* -1 = daemon default */
}
END_TEST

START_TEST(test_task__world_header_is_accepted)
{
  char err[256];
  const char *t = "scene config/scenes/tower.ini\ntracker config/scenes/tower-tracker.ini\n"
                  "plant sim.gripper=parallel\nplant gripper.finger_mm 20,24,50\n"
                  "step a\n skill position\n p x\n s y\n";
  ck_assert_msg(dmn_task_parse(&task, t, "t", err, sizeof err) == 0, "%s", err);
  ck_assert_int_eq(task.nsteps, 1);
}
END_TEST

/* ---- config -------------------------------------------------------------------------- */

static dmn_settings_t set;

START_TEST(test_config__loads_shipped_file_and_cameras)
{
  char err[768];
  ck_assert_msg(dmn_settings_load(&set, "config/handeyed.ini", NULL, 0, err, sizeof err) == 0,
                "%s", err);
  ck_assert_double_eq(set.c.rate_hz, 10);
  ck_assert_int_eq(set.c.feature_stale_frames, 3);
  ck_assert_str_eq(set.cameras_path, "config/cameras.ini");
  ck_assert_double_eq_tol(set.cam[0].fx_px, 1136.4, 1e-9);
  ck_assert_double_eq_tol(set.cam[1].fx_px, 727.3, 1e-9);
  const char *ov[] = {"control.mode=static", "limits.v_max_mmps=20"};
  ck_assert_msg(dmn_settings_load(&set, "config/handeyed.ini", ov, 2, err, sizeof err) == 0, "%s",
                err);
  ck_assert_int_eq(set.c.mode, DMN_MODE_STATIC);
  ck_assert_double_eq(set.c.v_max_mmps, 20);
}
END_TEST

START_TEST(test_config__bad_values_name_file_line_key)
{
  char err[768], path[64];
  snprintf(path, sizeof path, "/tmp/dmn_cfg_%d.ini", (int)getpid());
  FILE *f = fopen(path, "w");
  ck_assert_ptr_nonnull(f);
  fputs("[daemon]\ncameras = /work/none.ini\n[control]\nrate_hz = 400\n", f);
  fclose(f);
  ck_assert_int_eq(dmn_settings_load(&set, path, NULL, 0, err, sizeof err), -1);
  ck_assert_msg(strstr(err, ":4: [control] rate_hz") != NULL, "%s", err);
  const char *ov[] = {"control.rate_hz=30"};   /* above feature_rate_hz 20 */
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov, 1, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "rate_hz") && strstr(err, "feature_rate_hz"), "%s", err);
  const char *ov2[] = {"daemon.cameras=missing.ini"};
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov2, 1, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "missing.ini"), "%s", err);
  const char *ov4[] = {"nominal.camera1.fx_px=700"};
  ck_assert_msg(dmn_settings_load(&set, "config/handeyed.ini", ov4, 1, err, sizeof err) == 0,
                "%s", err);
  ck_assert_double_eq(set.cam[1].fx_px, 700);
  const char *ov5[] = {"nominal.camera7.fx_px=700"};
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov5, 1, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "nominal.camera7"), "%s", err);
  const char *ov6[] = {"nominal.camera0.fx_px=-3"};
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov6, 1, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "fx_px"), "%s", err);
  const char *ov7[] = {"safety.stale_hold_ms=-5"};
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov7, 1, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "stale_hold_ms"), "%s", err);
  const char *ov3[] = {"limits.workspace_min_mm=0,0,0", "limits.workspace_max_mm=0,1,1"};
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov3, 2, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "workspace_min_mm"), "%s", err);
  unlink(path);
}
END_TEST

/* ---- controller: a scene with one tool point and one target point ---------------------- */

static dmn_ctl_t ctl;
static dmn_ctl_out_t out;
static sc_scene_t sc;
static int64_t T, U0;   /* simulated monotonic time and the wall clock at T = 0, us */
static int64_t fseq;
/* A lossy link in the in-process world: of every `every` messages of a kind, only the first
 * arrives (0 = none lost). */
static int lose_cmds_every, lose_frames_every;
static int64_t n_cmds_sent, n_frames_sent;

static int64_t arm_seq;          /* of the next ARM_STATE fed */

static void ctl_setup_with(const char *const *ov, int nov)
{
  char err[768];
  arm_seq = 0;
  const char *base[16] = {"control.rate_hz=20", "control.feature_rate_hz=20"};
  int n = 2;
  for (int i = 0; i < nov && n < 16; i++) base[n++] = ov[i];
  ck_assert_msg(dmn_settings_load(&set, "config/handeyed.ini", base, n, err, sizeof err) == 0,
                "%s", err);
  ck_assert_msg(dmn_ctl_init(&ctl, &set, "handeyed:test", err, sizeof err) == 0, "%s", err);
  memset(&sc, 0, sizeof sc);
  ck_assert_int_eq(sc_rig_load(&sc.rig, "config/cameras.ini", 0, 0), 0);
  sc.ntool = 3;
  double tool[3][3] = {{350, 40, 200}, {350, 130, 200}, {350, 40, 290}};
  memcpy(sc.tool, tool, sizeof tool);
  sc.ntarget = 3;
  double tgt[3][3] = {{350, -45, 144}, {350, 45, 144}, {350, -45, 50}};
  memcpy(sc.target, tgt, sizeof tgt);
  sc_add_point(&sc, "tool.bl", true, 0);
  sc_add_point(&sc, "target.tr", false, 1);
  sc_add_line(&sc, "tool.bottom", true, 0, 1);
  sc_add_setpoint(&sc, "tool.sp", true, 0, 1, 0, 0);
  sc_add_setpoint(&sc, "target.sp", false, 0, 1, 0, 1);
  T = 1000000;
  U0 = he_utime_now();
  fseq = 0;
}

static void ctl_setup(void)
{
  lose_cmds_every = lose_frames_every = 0;
  n_cmds_sent = n_frames_sent = 0;
  ctl_setup_with(NULL, 0);
}
static void ctl_teardown(void) { dmn_ctl_fini(&ctl); }

static void feed_features(void)
{
  handeye_features_t m;
  ck_assert_int_eq(sc_features(&sc, &m, U0 + T, fseq++), 0);
  dmn_ctl_on_features(&ctl, &m, T, U0 + T);
}

static void feed_arm(void)
{
  handeye_arm_state_t a;
  sc_arm_state(&sc, &a, U0 + T, arm_seq++, true, 0);
  dmn_ctl_on_arm(&ctl, &a, T);
}

static void feed(void)
{
  feed_features();
  feed_arm();
}

static dmn_tick_t tick_at(void)
{
  dmn_tick_t tk = {.mono_us = T, .utime = U0 + T, .credit_us = 0};
  return tk;
}

static void cycle(void)
{
  dmn_tick_t tk = tick_at();
  dmn_ctl_cycle(&ctl, &tk, &out);
}

/* dt_us on: the features (frames), an arm state (move_done, last_twist_utime), one cycle. */
static void step_arm(int64_t dt_us, bool frames, bool move_done, int64_t last_twist_utime)
{
  T += dt_us;
  if (frames) feed_features();
  handeye_arm_state_t a;
  sc_arm_state(&sc, &a, U0 + T, arm_seq++, move_done, last_twist_utime);
  dmn_ctl_on_arm(&ctl, &a, T);
  cycle();
}

static bool twist_zero(const handeye_twist_t *tw)
{
  return tw->mode == HANDEYE_TWIST_T_MODE_STOP && tw->v_mmps[0] == 0 && tw->v_mmps[1] == 0 &&
         tw->v_mmps[2] == 0 && tw->w_radps[0] == 0 && tw->w_radps[1] == 0 && tw->w_radps[2] == 0;
}

static bool twist_moving(const handeye_twist_t *tw)
{
  return tw->mode != HANDEYE_TWIST_T_MODE_STOP &&
         fabs(tw->v_mmps[0]) + fabs(tw->v_mmps[1]) + fabs(tw->v_mmps[2]) > 1e-6;
}

static handeye_skill_request_t position_request(int id, const char *s, const char *p)
{
  handeye_skill_request_t r;
  memset(&r, 0, sizeof r);
  r.id = id;
  r.command = RQ(CMD_SKILL);
  r.skill = RQ(SKILL_POSITION);
  r.p = (char *)p;
  r.s = (char *)s;
  r.t = r.l = r.m = r.x = r.task_text = "";
  r.sender = "test";
  r.seq = id > 0 ? id : 1;
  return r;
}


static bool arrives(int every, int64_t *count)
{
  return every <= 1 || (*count)++ % every == 0;
}

/* One 50 ms step of the world: features and arm state in, a control cycle, the robot moves,
 * the tracker applies the setpoint commands (the tracker's record of them shows in FEATURES). */
static void tick(void)
{
  if (arrives(lose_frames_every, &n_frames_sent)) feed_features();
  feed_arm();
  cycle();
  if (out.publish_twist && out.twist.mode == HANDEYE_TWIST_T_MODE_DYNAMIC)
    sc_robot_step(&sc, out.twist.v_mmps, out.twist.w_radps, out.twist.a_mm, 0.05);
  for (int i = 0; i < out.ncmds; i++)
    if (arrives(lose_cmds_every, &n_cmds_sent))
      sc_set_setpoint(&sc, out.cmd[i].name, out.cmd[i].d1, out.cmd[i].d2, out.cmd[i].sender,
                      out.cmd[i].seq);
  T += 50000;
}

static void start_position(void)
{
  feed();
  handeye_skill_request_t r = position_request(7, "tool.bl", "target.tr");
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  tick();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(twist_moving(&out.twist));
}

START_TEST(test_request__refused_with_reason)
{
  feed();
  struct { handeye_skill_request_t r; const char *why; } cases[6];
  cases[0].r = position_request(0, "tool.bl", "target.tr");
  cases[0].why = "id 0 is not > 0";
  cases[1].r = position_request(1, "tool.bl", "target.nowhere");
  cases[1].why = "unknown feature 'target.nowhere' for role P";
  cases[2].r = position_request(2, "tool.bottom", "target.tr");
  cases[2].why = "feature 'tool.bottom' for role S is a line";
  cases[3].r = position_request(3, "tool.bl", "");
  cases[3].why = "needs a feature for role P";
  cases[4].r = position_request(4, "tool.bl", "target.tr");
  cases[4].r.k1 = 9;
  cases[4].why = "k1 9 is above the limit";
  cases[5].r = position_request(5, "tool.bl", "target.tr");
  cases[5].r.approach = 1;
  cases[5].why = "approach is only for the pose skill";
  for (int i = 0; i < 6; i++) {
    ck_assert_int_eq(dmn_ctl_on_request(&ctl, &cases[i].r, T), -1);
    cycle();
    ck_assert_int_eq(out.status.state, ST(REJECTED));
    ck_assert_int_eq(out.status.fault, FT(BAD_REQUEST));
    ck_assert_msg(strstr(out.status.message, cases[i].why), "case %d: '%s'", i, out.status.message);
    ck_assert(twist_zero(&out.twist));
    ck_assert_int_eq(out.status.rejected_requests, i + 1);
  }
}
END_TEST

START_TEST(test_request__refused_lost_stale_singular_and_bad_task)
{
  handeye_skill_request_t r = position_request(1, "tool.bl", "target.tr");
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);          /* nothing received yet */
  ck_assert_msg(strstr(ctl.s.message, "no features received"), "%s", ctl.s.message);
  sc.f[0].status = HANDEYE_FEATURE_T_STATUS_LOST;
  feed();
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "'tool.bl' for role S is lost"), "%s", ctl.s.message);
  sc.f[0].status = HANDEYE_FEATURE_T_STATUS_OK;
  feed();
  ctl.set.c.sigma_min = 1e6;                                       /* everything is singular */
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "singular"), "%s", ctl.s.message);
  ctl.set.c.sigma_min = 1e-9;
  handeye_skill_request_t t = position_request(2, "", "");
  t.command = RQ(CMD_TASK);
  t.task_text = "step a\n skill position\n p target.tr\n s tool.bl\n k1 x\n";
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &t, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "task:5: k1"), "%s", ctl.s.message);
  T += 400000;                                                      /* features now stale */
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "stale"), "%s", ctl.s.message);
  cycle();
  ck_assert(twist_zero(&out.twist));
}
END_TEST

START_TEST(test_state__idle_running_converged_stop)
{
  feed();
  cycle();
  ck_assert_int_eq(out.status.state, ST(IDLE));
  ck_assert(out.publish_twist && twist_zero(&out.twist));
  start_position();
  ck_assert_int_eq(out.status.request_id, 7);
  ck_assert_int_eq(out.status.skill, RQ(SKILL_POSITION));
  ck_assert_int_eq(out.status.nerror, 4);
  ck_assert_int_eq(out.twist.image_utime, U0 + T - 50000);
  int i;
  for (i = 0; i < 400 && out.status.state != ST(CONVERGED); i++) tick();
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 0.5);
  /* position (4 rows, 3 DOF): converged on J J+ e, and the residual is bounded too */
  ck_assert_msg(ctl.sk.residual_px < 0.05, "stereo residual %.3f px", ctl.sk.residual_px);
  ck_assert_double_lt(ctl.sk.error_px, 0.5 + 1e-9);
  handeye_skill_request_t stop = position_request(8, "", "");
  stop.command = RQ(CMD_STOP);
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &stop, T), 0);
  tick();
  ck_assert_int_eq(out.status.state, ST(IDLE));
  ck_assert(twist_zero(&out.twist));
}
END_TEST

START_TEST(test_state__fault_latches_until_request_or_clear)
{
  start_position();
  T += 400000;                 /* features stale */
  cycle();
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert_int_eq(out.status.fault, FT(STALE_FEATURES));
  for (int i = 0; i < 5; i++) tick();      /* inputs recover: still latched */
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert(twist_zero(&out.twist));
  handeye_skill_request_t clr = position_request(9, "", "");
  clr.command = RQ(CMD_CLEAR);
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &clr, T), 0);
  tick();
  ck_assert_int_eq(out.status.state, ST(IDLE));
  ck_assert_int_eq(out.status.fault, FT(NONE));
  /* a new request also leaves the fault */
  T += 400000;
  ctl.s.state = ST(FAULT);
  start_position();
}
END_TEST

START_TEST(test_state__timeout_fails)
{
  feed();
  handeye_skill_request_t r = position_request(3, "tool.bl", "target.tr");
  r.timeout_s = 0.5;
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), 0);
  int i;
  for (i = 0; i < 20 && out.status.state != ST(FAILED); i++) tick();
  ck_assert_int_eq(out.status.state, ST(FAILED));
  ck_assert_int_eq(out.status.fault, FT(TIMEOUT));
  ck_assert(twist_zero(&out.twist));
  ck_assert_int_ge(i, 9);
  ck_assert_int_le(i, 12);
}
END_TEST

/* Safety triggers: each one gives a zero twist in the very cycle it is seen. */
static void expect_fault_now(int16_t fault, const char *why)
{
  cycle();
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert_msg(out.status.fault == fault, "fault %d (%s), expected %d", out.status.fault,
                out.status.message, fault);
  ck_assert(out.publish_twist);
  ck_assert(twist_zero(&out.twist));
  ck_assert_msg(strstr(out.status.message, why), "'%s' lacks '%s'", out.status.message, why);
}

START_TEST(test_safety__stale_features)
{
  start_position();
  T += 150000 - 50000;     /* bound 3 frames = 150 ms: the last features are 150 ms old */
  feed_arm();
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  T += 1000;
  feed_arm();
  expect_fault_now(FT(STALE_FEATURES), "ms old");
}
END_TEST

/* The loop's wake-up time (dmn_ctl_stale_deadline): the first instant a cycle faults stale,
 * only while a skill runs. */
START_TEST(test_safety__stale_deadline)
{
  ck_assert(dmn_ctl_stale_deadline(&ctl) == INT64_MAX);          /* IDLE: nothing moves */
  start_position();
  int64_t dl = dmn_ctl_stale_deadline(&ctl);
  ck_assert(dl != INT64_MAX && dl > T);
  T = dl - 1;
  feed_arm();
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  T = dl;
  feed_arm();
  expect_fault_now(FT(STALE_FEATURES), "ms old");
  ck_assert(dmn_ctl_stale_deadline(&ctl) == INT64_MAX);          /* FAULT: zero twist */
}
END_TEST

/* A feature lost in every camera: zero twist in the same cycle, RUNNING while the daemon waits
 * safety.feature_lost_wait_s for the tracker, FAULT_LOST_FEATURE after it. */
static void expect_lost_wait(const char *missing)
{
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(out.publish_twist && twist_zero(&out.twist));
  ck_assert_msg(strstr(out.status.message, "waiting for the tracker"), "%s", out.status.message);
  ck_assert_msg(strstr(out.status.missing, missing), "missing '%s'", out.status.missing);
  int64_t t0 = T;
  double wait_s = ctl.set.c.feature_lost_wait_s;
  while ((double)(T - t0) <= wait_s * 1e6) {
    ck_assert_int_eq(out.status.state, ST(RUNNING));
    ck_assert(twist_zero(&out.twist));
    T += 50000;
    feed();
    cycle();
  }
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert_int_eq(out.status.fault, FT(LOST_FEATURE));
  ck_assert_msg(strstr(out.status.message, "not re-acquired within"), "%s", out.status.message);
  ck_assert(twist_zero(&out.twist));
}

START_TEST(test_safety__lost_feature)
{
  start_position();
  sc.f[1].status = HANDEYE_FEATURE_T_STATUS_LOST;
  feed();
  expect_lost_wait("target.tr@cam0 target.tr@cam1");
}
END_TEST

START_TEST(test_safety__missing_feature)
{
  start_position();
  sc.nf = 1;                       /* target.tr no longer in the frame */
  feed();
  expect_lost_wait("target.tr@cam0");
}
END_TEST

/* Lost, then re-acquired within the wait: the skill resumes (from rest) and converges. */
START_TEST(test_safety__lost_feature_comes_back)
{
  start_position();
  sc.f[0].status = HANDEYE_FEATURE_T_STATUS_LOST;
  for (int i = 0; i < 20; i++) {                    /* 1 s of 3 s */
    tick();
    ck_assert_int_eq(out.status.state, ST(RUNNING));
    ck_assert(twist_zero(&out.twist));
  }
  sc.f[0].status = HANDEYE_FEATURE_T_STATUS_OK;
  tick();
  ck_assert(twist_moving(&out.twist));
  ck_assert_double_le(hypot(hypot(out.twist.v_mmps[0], out.twist.v_mmps[1]), out.twist.v_mmps[2]),
                      ctl.set.c.a_max_mmps2 * 0.05 + 1e-9);   /* one acceleration step */
  for (int i = 0; i < 400 && out.status.state != ST(CONVERGED); i++) tick();
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 0.5);
}
END_TEST

/* Lost in ONE camera: the skill runs on the other camera's rows (moving in the directions that
 * camera observes, gains scaled), never converges on them, and converges once both see it. */
START_TEST(test_safety__lost_in_one_camera_servos_on_the_other)
{
  start_position();
  sc.f[0].lost_cam[0] = true;                       /* tool.bl lost in camera 0 */
  double d0 = sc_dist(sc.tool[0], sc.target[1]);
  for (int i = 0; i < 200; i++) {
    tick();
    ck_assert_int_eq(out.status.state, ST(RUNNING));
    ck_assert_msg(strstr(out.status.missing, "tool.bl@cam0"), "'%s'", out.status.missing);
    if (i == 0) ck_assert(twist_moving(&out.twist));
  }
  /* camera 1's two rows are driven to zero: the tool is on the ray of camera 1 through the
   * target, but not (in general) on the target: nothing converged on one camera */
  ck_assert_msg(strstr(out.status.message, "servoing on the rows observed"), "%s",
                out.status.message);
  handeye_features_t m;
  ck_assert_int_eq(sc_features(&sc, &m, U0 + T, fseq++), 0);
  ck_assert_int_eq(m.features[0].status[0], HANDEYE_FEATURE_T_STATUS_LOST);
  double e1 = hypot(m.features[0].u_px[1] - m.features[1].u_px[1],
                    m.features[0].v_px[1] - m.features[1].v_px[1]);
  ck_assert_msg(e1 < 0.5, "camera 1 error %.3f px", e1);
  double d1 = sc_dist(sc.tool[0], sc.target[1]);
  ck_assert_msg(d1 < d0, "no progress: %.2f -> %.2f mm", d0, d1);
  sc.f[0].lost_cam[0] = false;
  for (int i = 0; i < 400 && out.status.state != ST(CONVERGED); i++) tick();
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_str_eq(out.status.missing, "");
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 0.5);
}
END_TEST

START_TEST(test_safety__stale_arm)
{
  start_position();
  T += 260000;
  feed_features();
  expect_fault_now(FT(STALE_ARM), "arm state");
}
END_TEST

/* An ARM_STATE whose seq went back (the arm process restarted) during a request latches
 * ARM_RESTARTED with zero twist; a seq that only goes forward does not; the next request runs. */
START_TEST(test_safety__arm_restarted)
{
  handeye_arm_state_t a;
  arm_seq = 100;
  start_position();
  for (int i = 0; i < 5; i++) {
    tick();
    ck_assert_int_eq(out.status.state, ST(RUNNING));
  }
  sc_arm_state(&sc, &a, U0 + T, 0, true, 0);
  dmn_ctl_on_arm(&ctl, &a, T);
  feed_features();
  expect_fault_now(FT(ARM_RESTARTED), "seq 0 after 106");
  arm_seq = 1;
  handeye_skill_request_t r = position_request(8, "tool.bl", "target.tr");
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  tick();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(twist_moving(&out.twist));
}
END_TEST

/* safety.stale_hold_ms: stale features command zero at the bound, as without the hold; fresh
 * ones within the hold resume the skill (from zero speed, under the acceleration clamp) and it
 * still converges; the hold is counted. */
static const char *hold200[] = {"safety.stale_hold_ms=200"};

START_TEST(test_safety__stale_hold_resumes_on_fresh_features)
{
  ctl_setup_with(hold200, 1);
  start_position();
  int64_t last = T - 50000;               /* capture time of the last features fed */
  T = last + 150000 + 1000;               /* just past the bound (3 frames = 150 ms) */
  feed_arm();
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert_int_eq(out.status.fault, FT(NONE));
  ck_assert(out.publish_twist && twist_zero(&out.twist));
  ck_assert_msg(strstr(out.status.message, "holding") && strstr(out.status.message, "ms old"),
                "%s", out.status.message);
  ck_assert_int_eq(ctl.wait.holds, 1);
  T = last + 150000 + 190000;             /* 190 ms into the 200 ms hold: still holding */
  feed_arm();
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(twist_zero(&out.twist));
  tick();                                 /* fresh features: the skill resumes */
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert_msg(strstr(out.status.message, "resumed after a"), "%s", out.status.message);
  ck_assert(twist_moving(&out.twist));
  double v = sqrt(out.twist.v_mmps[0] * out.twist.v_mmps[0] +
                  out.twist.v_mmps[1] * out.twist.v_mmps[1] +
                  out.twist.v_mmps[2] * out.twist.v_mmps[2]);
  ck_assert_msg(v <= set.c.a_max_mmps2 * 0.05 + 1e-9, "resumed at %.2f mm/s, not from rest", v);
  ck_assert_int_eq(ctl.wait.holds, 1);
  int i;
  for (i = 0; i < 400 && out.status.state != ST(CONVERGED); i++) tick();
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 0.5);
}
END_TEST

/* safety.hold_resume_ms: after a hold the skill resumes only once the inputs have been fresh
 * that long (zero twist until then), so that a STOP sent into the outage lands first: a STOP
 * within the settle ends the request without a single moving twist. */
static const char *hold_resume[] = {"safety.stale_hold_ms=2000", "safety.hold_resume_ms=100"};

START_TEST(test_safety__stale_hold_resumes_after_the_settle)
{
  for (int with_stop = 0; with_stop < 2; with_stop++) {
    ctl_setup_with(hold_resume, 2);
    start_position();
    T += 500000;                          /* an outage: features 550 ms old, holding */
    feed_arm();
    cycle();
    ck_assert_msg(strstr(out.status.message, "holding"), "%s", out.status.message);
    feed();                               /* fresh again at T */
    cycle();
    ck_assert(twist_zero(&out.twist));
    ck_assert_msg(strstr(out.status.message, "resuming in 100 ms"), "%s", out.status.message);
    T += 50000;
    feed();
    cycle();                              /* 50 ms fresh: still zero */
    ck_assert(twist_zero(&out.twist));
    if (with_stop) {
      handeye_skill_request_t stop = position_request(9, "", "");
      stop.command = RQ(CMD_STOP);
      ck_assert_int_eq(dmn_ctl_on_request(&ctl, &stop, T), 0);
      for (int i = 0; i < 4; i++) {
        tick();
        ck_assert_int_eq(out.status.state, ST(IDLE));
        ck_assert(twist_zero(&out.twist));
      }
    } else {
      T += 60000;                         /* 110 ms fresh: resumed */
      feed();
      cycle();
      ck_assert(twist_moving(&out.twist));
      ck_assert_msg(strstr(out.status.message, "resumed after a"), "%s", out.status.message);
    }
    dmn_ctl_fini(&ctl);
  }
}
END_TEST

/* No fresh features within the hold: the fault latches at bound + hold, and stays. */
START_TEST(test_safety__stale_hold_runs_out_and_latches)
{
  ctl_setup_with(hold200, 1);
  start_position();
  int64_t last = T - 50000;
  int64_t fault_at = -1;
  for (T = last + 100000; T <= last + 600000; T += 50000) {
    feed_arm();
    cycle();
    if (T - last > 150000) ck_assert(twist_zero(&out.twist));
    if (out.status.state == ST(FAULT) && fault_at < 0) fault_at = T - last;
    if (T - last <= 150000 + 200000) ck_assert_int_eq(out.status.state, ST(RUNNING));
  }
  /* the hold began at the first stale cycle (200 ms: the 150 ms one is not past the bound) and
   * runs out at the first cycle more than 200 ms after it */
  ck_assert_int_eq(fault_at, 450000);
  ck_assert_int_eq(out.status.fault, FT(STALE_FEATURES));
  ck_assert_msg(strstr(out.status.message, "200 ms hold"), "%s", out.status.message);
  tick();                                 /* fresh features do not clear a latched fault */
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert(twist_zero(&out.twist));
}
END_TEST

/* A request that finds the features stale within the hold is taken and held (zero twist) from
 * when they went stale, and resumes on fresh ones; past bound + hold it is refused. */
START_TEST(test_safety__stale_hold_takes_a_request)
{
  ctl_setup_with(hold200, 1);
  feed();
  int64_t last = T;
  T = last + 150000 + 120000;             /* 120 ms past the 150 ms bound, within the hold */
  feed_arm();
  handeye_skill_request_t r = position_request(8, "tool.bl", "target.tr");
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(out.publish_twist && twist_zero(&out.twist));
  ck_assert_msg(strstr(out.status.message, "holding"), "%s", out.status.message);
  ck_assert_int_eq(ctl.wait.holds, 1);
  T = last + 150000 + 190000;             /* the hold began at the bound: 10 ms left */
  feed_arm();
  cycle();
  ck_assert_msg(strstr(out.status.message, "FAULT in 10 ms"), "%s", out.status.message);
  tick();                                 /* fresh features: the skill starts moving */
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(twist_moving(&out.twist));
  int i;
  for (i = 0; i < 400 && out.status.state != ST(CONVERGED); i++) tick();
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_int_eq(ctl.wait.holds, 1);
  handeye_skill_request_t stop = position_request(9, "", "");
  stop.command = RQ(CMD_STOP);
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &stop, T), 0);
  last = T - 50000;
  T = last + 150000 + 210000;             /* past bound + hold: refused */
  feed_arm();
  r.id = 10;
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "features are stale"), "%s", ctl.s.message);
  cycle();
  ck_assert(twist_zero(&out.twist));
}
END_TEST

/* safety.feature_stale_min_ms: at 100 Hz, 3 frames are 30 ms; a floor of 300 ms keeps the
 * bound in time: 200 ms old features still run the skill, 310 ms old ones stop it, and the
 * fault says the bound was raised. Without the floor the bound is the frames'. */
START_TEST(test_safety__stale_bound_floor_in_ms)
{
  static const char *ov[] = {"control.feature_rate_hz=100", "safety.feature_stale_min_ms=300"};
  ctl_setup_with(ov, 2);
  ck_assert_int_eq(dmn_feature_bound_us(&ctl.set.c), 300000);
  dmn_config_t c0 = ctl.set.c;
  c0.feature_stale_min_ms = 0;
  ck_assert_int_eq(dmn_feature_bound_us(&c0), 30000);
  start_position();
  int64_t last = T - 50000;
  T = last + 200000;
  feed_arm();
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(twist_moving(&out.twist));
  T = last + 310000;
  feed_arm();
  cycle();
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert_int_eq(out.status.fault, FT(STALE_FEATURES));
  ck_assert_msg(strstr(out.status.message, "bound 300 ms") &&
                strstr(out.status.message, "raised to feature_stale_min_ms"), "%s",
                out.status.message);
  ck_assert(twist_zero(&out.twist));
}
END_TEST

/* The hold covers the arm state too; another fault during a hold is not swallowed by it. */
START_TEST(test_safety__stale_hold_arm_then_lost_feature)
{
  ctl_setup_with(hold200, 1);
  start_position();
  T += 260000;                            /* arm state 260 ms old (bound 250 ms) */
  feed_features();
  cycle();
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(twist_zero(&out.twist));
  ck_assert_msg(strstr(out.status.message, "holding") && strstr(out.status.message, "arm state"),
                "%s", out.status.message);
  T += 50000;
  tick();                                 /* the arm state is back: resumed */
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  ck_assert(twist_moving(&out.twist));
  T += 200000;                            /* stale features again: a second hold */
  feed_arm();
  cycle();
  ck_assert_msg(strstr(out.status.message, "holding"), "%s", out.status.message);
  ck_assert_int_eq(ctl.wait.holds, 2);
  sc.f[1].status = HANDEYE_FEATURE_T_STATUS_LOST;
  feed();                                 /* fresh, but the feature it uses is lost */
  cycle();
  ck_assert_msg(!ctl.wait.holding && strstr(out.status.message, "waiting for the tracker"),
                "%s", out.status.message);
  ck_assert(twist_zero(&out.twist));
}
END_TEST

/* A position task, then one feature update past a safety bound: FAULT now, zero twist. */
static void sf_workspace(void) { sc.tool[0][2] = 800; }  /* above workspace_max_mm z = 700 */
static void sf_singular(void) { ctl.set.c.sigma_min = 1e6; }
static void sf_ill_conditioned(void) { ctl.set.c.cond_max = 1.0001; }
static const struct {
  void (*set)(void);
  int16_t fault;
  const char *why;
} safety_bounds[] = {
    {sf_workspace, FT(WORKSPACE), "outside the workspace"},
    {sf_singular, FT(SINGULAR), "singular"},
    {sf_ill_conditioned, FT(ILL_CONDITIONED), "cond(J)"},
};

START_TEST(test_safety__bound_faults)
{
  start_position();
  safety_bounds[_i].set();
  feed();
  expect_fault_now(safety_bounds[_i].fault, safety_bounds[_i].why);
}
END_TEST

START_TEST(test_safety__nonfinite)
{
  start_position();
  handeye_features_t m;
  ck_assert_int_eq(sc_features(&sc, &m, U0 + T, fseq++), 0);
  m.features[0].u_px[1] = NAN;     /* past the validator: the controller must still stop */
  dmn_ctl_on_features(&ctl, &m, T, U0 + T);
  feed_arm();
  expect_fault_now(FT(NONFINITE), "");
}
END_TEST

START_TEST(test_safety__shutdown)
{
  start_position();
  dmn_tick_t tk = tick_at();
  dmn_ctl_shutdown(&ctl, &tk, &out);
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert_int_eq(out.status.fault, FT(SHUTDOWN));
  ck_assert(twist_zero(&out.twist));
}
END_TEST

START_TEST(test_safety__malformed_request_stops)
{
  start_position();
  dmn_ctl_refuse(&ctl, "decode failed");
  cycle();
  ck_assert_int_eq(out.status.state, ST(REJECTED));
  ck_assert(twist_zero(&out.twist));
}
END_TEST

START_TEST(test_clamp__velocity_and_acceleration)
{
  /* far away, high gain: the regulator asks for far more than the limits */
  sc.tool[0][1] = 200;
  feed();
  handeye_skill_request_t r = position_request(3, "tool.bl", "target.tr");
  r.k1 = 2.5;
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), 0);
  double prev[3] = {0, 0, 0}, vmax = 0;
  for (int i = 0; i < 40; i++) {
    tick();
    double d[3] = {out.twist.v_mmps[0] - prev[0], out.twist.v_mmps[1] - prev[1],
                   out.twist.v_mmps[2] - prev[2]};
    double dn = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    ck_assert_double_le(dn, set.c.a_max_mmps2 * 0.05 * (1 + 1e-9));
    double n = sqrt(out.twist.v_mmps[0] * out.twist.v_mmps[0] +
                    out.twist.v_mmps[1] * out.twist.v_mmps[1] +
                    out.twist.v_mmps[2] * out.twist.v_mmps[2]);
    ck_assert_double_le(n, set.c.v_max_mmps * (1 + 1e-9));
    if (n > vmax) vmax = n;
    memcpy(prev, out.twist.v_mmps, sizeof prev);
  }
  ck_assert_double_gt(vmax, 0.99 * set.c.v_max_mmps);   /* the clamp was reached */
}
END_TEST

START_TEST(test_static__waits_for_move_done)
{
  dmn_ctl_fini(&ctl);
  const char *ov[] = {"control.mode=static"};
  ctl_setup_with(ov, 1);
  feed();
  handeye_skill_request_t r = position_request(3, "tool.bl", "target.tr");
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), 0);
  T += 50000;
  feed();
  cycle();
  ck_assert(out.publish_twist);
  ck_assert_int_eq(out.twist.mode, HANDEYE_TWIST_T_MODE_STATIC);
  ck_assert_double_eq(out.twist.granularity_s, 0.3);
  int64_t sent = out.twist.utime;
  handeye_twist_t first = out.twist;
  for (int i = 0; i < 4; i++) {    /* the move is under way: no new command */
    step_arm(50000, true, false, sent);
    ck_assert(!out.publish_twist);
    ck_assert_int_eq(out.status.state, ST(RUNNING));
  }
  /* the arm moves by v x granularity and reports move_done */
  sc_robot_step(&sc, first.v_mmps, first.w_radps, first.a_mm, first.granularity_s);
  step_arm(50000, false, true, sent);
  ck_assert(!out.publish_twist);   /* needs a frame taken after the move */
  step_arm(50000, true, true, sent);
  ck_assert(out.publish_twist);
  ck_assert_int_eq(out.twist.mode, HANDEYE_TWIST_T_MODE_STATIC);
  ck_assert_int_gt(out.twist.utime, sent);
  /* no move_done in time: fault */
  step_arm((int64_t)((set.c.static_wait_s + set.c.granularity_s) * 1e6) + 100000, true, false, sent);
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert(twist_zero(&out.twist));
}
END_TEST

/* Static (look-and-move) closed loop: every offset move finishes before the next is computed
 * (report 5.3: 0.3 s granularity, 10 Hz). */
START_TEST(test_static__closed_loop_converges)
{
  dmn_ctl_fini(&ctl);
  const char *ov[] = {"control.mode=static", "control.rate_hz=10"};
  ctl_setup_with(ov, 2);
  feed();
  handeye_skill_request_t r = position_request(3, "tool.bl", "target.tr");
  r.tolerance_px = 0.05;
  r.dwell_s = 0.3;
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), 0);
  int64_t last_sent = 0;
  int moves = 0, i;
  for (i = 0; i < 600 && out.status.state != ST(CONVERGED); i++) {
    step_arm(100000, true, true, last_sent);
    ck_assert_msg(out.status.state == ST(RUNNING) || out.status.state == ST(CONVERGED), "%s",
                  out.status.message);
    if (out.publish_twist && out.twist.mode == HANDEYE_TWIST_T_MODE_STATIC) {
      /* the arm moves by velocity x granularity, done before the next frame */
      sc_robot_step(&sc, out.twist.v_mmps, out.twist.w_radps, out.twist.a_mm,
                    out.twist.granularity_s);
      last_sent = out.twist.utime;
      moves++;
    }
  }
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 0.1);
  ck_assert_int_lt(moves, i);   /* it waited between moves */
  ck_assert_int_gt(moves, 5);
}
END_TEST

/* config/tasks/square.task's text (static storage). */
static char *square_task(void)
{
  static char text[65536];
  FILE *f = fopen("config/tasks/square.task", "r");
  ck_assert_ptr_nonnull(f);
  size_t n = fread(text, 1, sizeof text - 1, f);
  fclose(f);
  text[n] = '\0';
  /* the daemon as config/system.ini runs it for this task: delay compensation on, requests up
   * to k1 = 10 */
  ctl.set.c.delay_compensation = 1;
  ctl.set.c.request_max_k1 = 10;
  return text;
}

START_TEST(test_task__square_runs_to_done)
{
  char *text = square_task();
  /* the tool at the right of the target, its bottom edge 90 mm long like the target's top */
  feed();
  handeye_skill_request_t r = position_request(11, "", "");
  r.command = RQ(CMD_TASK);
  r.task_text = text;
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  int last_step = -1, steps_seen = 0;
  double above_z = 0;
  int i;
  for (i = 0; i < 20000 && out.status.state != ST(DONE); i++) {
    tick();
    ck_assert_msg(out.status.state == ST(RUNNING) || out.status.state == ST(DONE),
                  "state %d: %s", out.status.state, out.status.message);
    if (out.status.step != last_step) {
      steps_seen++;
      last_step = out.status.step;
      if (steps_seen > 1 && out.status.state == ST(RUNNING))   /* progress and the result */
        ck_assert_msg(strstr(out.status.message, "previous step done:") &&
                      strstr(out.status.message, out.status.step_name), "%s", out.status.message);
    }
    if (out.status.step == 1 && sc.tool[0][2] > above_z) above_z = sc.tool[0][2];
  }
  ck_assert_int_eq(out.status.state, ST(DONE));
  ck_assert_int_ge(steps_seen, 14);          /* 7 stations x 2 repetitions */
  ck_assert(twist_zero(&out.twist));
  /* back at the first station: tool.bl on target.tr */
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 1.0);
  /* station 2 was above the corner by about half the disk width (90 mm): the sign is right */
  ck_assert_double_gt(above_z, sc.target[1][2] + 30);
}
END_TEST

/* The whole square with 2 of every 3 setpoint commands and every second frame lost on the way:
 * the daemon resends each step's setpoints until FEATURES show them applied, never starts a
 * step on the previous step's setpoint, and ends at the same place. */
START_TEST(test_task__square_over_a_lossy_link)
{
  char *text = square_task();
  lose_cmds_every = 3;
  lose_frames_every = 2;
  feed();
  handeye_skill_request_t r = position_request(12, "", "");
  r.command = RQ(CMD_TASK);
  r.task_text = text;
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  int i, waits = 0, last_step = -1;
  for (i = 0; i < 40000 && out.status.state != ST(DONE); i++) {
    tick();
    ck_assert_msg(out.status.state == ST(RUNNING) || out.status.state == ST(DONE), "%s",
                  out.status.message);
    if (strstr(out.status.message, "waiting for the tracker to apply")) {
      waits++;
      ck_assert(twist_zero(&out.twist));   /* no motion on the old setpoint */
    }
    if (out.status.step != last_step) {
      last_step = out.status.step;
      /* a new step's setpoints are resent with one seq until applied */
      for (int k = 1; k < out.ncmds; k++) ck_assert_int_ne(out.cmd[k].seq, out.cmd[0].seq);
    }
  }
  ck_assert_int_eq(out.status.state, ST(DONE));
  ck_assert_int_gt(waits, 0);
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 1.0);
}
END_TEST

/* A jump step starts only once the tracker applied its setpoints; the same command (one seq)
 * is resent every cycle until then; never applied: FAULT_TRACKER_COMMAND after
 * safety.setpoint_ack_s. */
START_TEST(test_setpoint__resent_until_applied_then_fault)
{
  feed();
  handeye_skill_request_t r = position_request(13, "", "");
  r.command = RQ(CMD_TASK);
  r.task_text = "step a\n skill position\n s tool.sp\n p target.sp\n setpoint target.sp -0.5 1\n";
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  lose_cmds_every = 1000000;                 /* the first copy arrives, no other */
  n_cmds_sent = 1;                           /* ... not even the first */
  int64_t seq = 0, t0 = T;
  int copies = 0;
  while (out.status.state == ST(RUNNING) || copies == 0) {
    tick();
    if (out.status.state != ST(RUNNING)) break;
    ck_assert(twist_zero(&out.twist));
    ck_assert_int_eq(out.ncmds, 1);
    ck_assert_str_eq(out.cmd[0].name, "target.sp");
    ck_assert_double_eq(out.cmd[0].d1, -0.5);
    if (!seq) seq = out.cmd[0].seq;
    ck_assert_int_eq(out.cmd[0].seq, seq);  /* copies, not new commands */
    copies++;
    ck_assert_int_lt(T - t0, 10000000);
  }
  ck_assert_int_eq(out.status.state, ST(FAULT));
  ck_assert_int_eq(out.status.fault, FT(TRACKER_COMMAND));
  ck_assert_msg(strstr(out.status.message, "did not apply setpoint 'target.sp'"), "%s",
                out.status.message);
  double waited = (double)(T - t0) / 1e6;
  ck_assert_double_ge(waited, ctl.set.c.setpoint_ack_s);
  ck_assert_double_le(waited, ctl.set.c.setpoint_ack_s + 0.2);
  ck_assert_int_ge(copies, 30);
  /* applied on the third copy: the step starts then, not before */
  ctl_teardown();
  ctl_setup();
  feed();
  r.id = 14;
  r.seq = 14;
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  lose_cmds_every = 3;
  n_cmds_sent = 1;                           /* copies 1, 2 lost, copy 3 arrives */
  for (int k = 0; k < 3; k++) {
    tick();
    ck_assert(twist_zero(&out.twist));
  }
  feed();
  cycle();
  ck_assert_msg(twist_moving(&out.twist), "%s", out.status.message);
}
END_TEST

/* CMD_SET_CAMERAS: the text of a cameras file becomes the calibration (camera 1 moved here);
 * a running skill goes on and converges; a text with a bad value is refused naming the key, and
 * the calibration in force stays. */
START_TEST(test_cameras__replaced_by_request)
{
  start_position();
  static char text[8192];
  FILE *f = fopen("config/cameras.ini", "r");
  ck_assert_ptr_nonnull(f);
  text[fread(text, 1, sizeof text - 1, f)] = '\0';
  fclose(f);
  char *c1 = strstr(text, "[nominal.camera1]");
  ck_assert_ptr_nonnull(c1);
  char *cm = strstr(c1, "c_mm = 1000, 125, 200");
  ck_assert_ptr_nonnull(cm);
  memcpy(cm, "c_mm = 1010, 125, 200", 21);           /* camera 1 10 mm further out */
  handeye_skill_request_t r = position_request(20, "", "");
  r.command = RQ(CMD_SET_CAMERAS);
  r.task_text = text;
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  ck_assert_double_eq(ctl.set.cam[1].c_mm[0], 1010);
  ck_assert_msg(strstr(ctl.s.message, "new calibration in use"), "%s", ctl.s.message);
  int i;
  for (i = 0; i < 400 && out.status.state != ST(CONVERGED); i++) tick();
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[1]), 0.5);
  cm = strstr(text, "fx_px = 727.3");
  ck_assert_ptr_nonnull(cm);
  memcpy(cm, "fx_px = -27.3", 13);
  r.id = r.seq = 21;
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "fx_px"), "%s", ctl.s.message);
  ck_assert_double_eq(ctl.set.cam[1].c_mm[0], 1010);   /* the one in force stays */
}
END_TEST

/* CMD_MOVE: one static twist about the TCP, resent (same utime and seq) while ARM_STATEs do not
 * show it, DONE on move_done; moves outside the workspace or the limits are refused. */
START_TEST(test_move__offset_resent_until_taken_then_done)
{
  feed();
  handeye_skill_request_t r = position_request(15, "", "");
  r.command = RQ(CMD_MOVE);
  r.move_mm[0] = 5;
  r.move_mm[2] = -3;
  r.move_rot_rad[2] = 0.05;
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
  cycle();
  ck_assert(out.publish_twist);
  ck_assert_int_eq(out.twist.mode, HANDEYE_TWIST_T_MODE_STATIC);
  handeye_twist_t first = out.twist;
  double g = first.granularity_s;
  ck_assert_double_eq_tol(first.v_mmps[0] * g, 5, 1e-9);
  ck_assert_double_eq_tol(first.v_mmps[2] * g, -3, 1e-9);
  ck_assert_double_eq_tol(first.w_radps[2] * g, 0.05, 1e-9);
  ck_assert_double_eq_tol(first.a_mm[0], sc.tool[0][0], 1e-9);   /* about the TCP */
  for (int k = 0; k < 3; k++) {            /* arm states that never saw it: copies */
    step_arm(50000, false, true, 0);
    ck_assert(out.publish_twist);
    ck_assert_int_eq(out.twist.utime, first.utime);
    ck_assert_int_eq(out.twist.seq, first.seq);
  }
  step_arm(50000, false, false, first.utime);   /* taken, under way: nothing more */
  ck_assert(!out.publish_twist);
  ck_assert_int_eq(out.status.state, ST(RUNNING));
  step_arm(50000, false, true, first.utime);
  ck_assert_msg(out.status.state == ST(DONE), "%s", out.status.message);
  ck_assert(twist_zero(&out.twist));
  /* refusals */
  ctl.set.c.move_max_mm = 1000;
  r.id = r.seq = 16;
  r.move_mm[0] = 900;                      /* past workspace_max x = 800 and move_max_mm */
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "move_max_mm") || strstr(ctl.s.message, "workspace"), "%s",
                ctl.s.message);
  r.move_mm[0] = 0;
  r.move_mm[2] = -sc.tool[0][2] - 150;     /* below workspace_min z = -100 */
  ck_assert_int_eq(dmn_ctl_on_request(&ctl, &r, T), -1);
  ck_assert_msg(strstr(ctl.s.message, "outside the workspace"), "%s", ctl.s.message);
}
END_TEST

/* Every skill kind through the daemon's role mapping, in-process closed loop. Tool: corner A
 * with lines L (A -> B) and M (A -> C); target points P, S on the goal L, T on the goal M. */
static const double kL[3] = {0, 0.6, 0.8}, kM[3] = {0, -0.8, 0.6}, kA[3] = {350, -20, 160};

static void skills_scene(void)
{
  memset(&sc, 0, sizeof sc);
  ck_assert_int_eq(sc_rig_load(&sc.rig, "config/cameras.ini", 0, 0), 0);
  double r[3] = {0.03, -0.02, 0.04}, t[3] = {3, -4, 3};
  ck_assert_int_eq(sc_pose_lab(&sc, r, t, "tool.a"), 0);
}

static void run_kind(int8_t kind)
{
  skills_scene();
  feed();
  handeye_skill_request_t r = position_request(21, "", "");
  r.skill = kind;
  r.p = "target.p";
  r.s = kind == RQ(SKILL_HOLD) ? "tool.a" : "target.s";
  r.t = "target.t";
  r.l = kind == RQ(SKILL_ALIGN) ? "tool.l@tool.a" : "tool.l";   /* explicit L_d once */
  r.m = "tool.m";
  r.x = "tool.a";
  r.k1 = 2.0;
  r.tolerance_px = 0.05;
  r.dwell_s = 0.2;
  ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s: %s", dmn_skill_name(kind), ctl.s.message);
  double held[3];
  memcpy(held, sc.tool[0], sizeof held);
  if (kind == RQ(SKILL_HOLD)) {          /* a push: hold must bring the tool back */
    tick();
    double push[3] = {0, 4, -3}, z[3] = {0, 0, 0};
    sc_tool_move(&sc, z, kA, push);
  }
  int i;
  for (i = 0; i < 600 && out.status.state != ST(CONVERGED); i++) {
    tick();
    ck_assert_msg(out.status.state == ST(RUNNING) || out.status.state == ST(CONVERGED),
                  "%s: %s", dmn_skill_name(kind), out.status.message);
  }
  ck_assert_msg(out.status.state == ST(CONVERGED), "%s: not converged, %.3f px",
                dmn_skill_name(kind), out.status.error_px);
  /* converged is judged on J J+ e; the rest, the residual no motion removes, is ~0 here (exact
   * cameras, one rigid tool): a large one would be a wrong error term, not convergence */
  ck_assert_msg(ctl.sk.residual_px < 0.05, "%s: stereo residual %.3f px at convergence",
                dmn_skill_name(kind), ctl.sk.residual_px);
  double dP = sc_point_line_dist(sc.target[0], sc.tool[0], sc.tool[1]);
  double dS = sc_point_line_dist(sc.target[1], sc.tool[0], sc.tool[1]);
  double dT = sc_point_line_dist(sc.target[2], sc.tool[0], sc.tool[2]);
  switch (kind) {
  case RQ(SKILL_POSE):
  case RQ(SKILL_GAMMA):
    ck_assert_double_lt(dT, 0.1);
    /* fall through */
  case RQ(SKILL_ALIGN):
    ck_assert_double_lt(dP, 0.1);
    ck_assert_double_lt(dS, 0.1);
    break;
  case RQ(SKILL_ALIGN_POINT):
    ck_assert_double_lt(dP, 0.1);
    ck_assert_double_lt(dS, 0.1);
    ck_assert_double_lt(sc_dist(sc.tool[0], sc.target[0]), 0.2);   /* X = A put at P */
    break;
  case RQ(SKILL_HOLD):
    ck_assert_double_lt(sc_dist(sc.tool[0], held), 0.1);
    break;
  }
  ck_assert_int_gt(out.status.npoints, 0);
}

START_TEST(test_skills__every_kind_converges)
{
  const int8_t kinds[] = {RQ(SKILL_POSE), RQ(SKILL_ALIGN), RQ(SKILL_ALIGN_POINT),
                          RQ(SKILL_GAMMA), RQ(SKILL_HOLD)};
  run_kind(kinds[_i]);
}
END_TEST

START_TEST(test_skills__pose_with_appendix_b_approach)
{
  skills_scene();
  double r[3] = {0.15, -0.2, 0.25}, t[3] = {20, -15, 10};   /* ~19 deg and ~27 mm further */
  sc_tool_move(&sc, r, sc.tool[0], t);
  feed();
  handeye_skill_request_t q = position_request(31, "", "");
  sc_pose_request(&q);
  q.approach = 1;
  q.tolerance_px = 0.05;
  q.dwell_s = 0.2;
  ck_assert_msg(dmn_ctl_on_request(&ctl, &q, T) == 0, "%s", ctl.s.message);
  T += 50000;
  feed();
  cycle();
  ck_assert(out.publish_twist);
  ck_assert_int_eq(out.twist.mode, HANDEYE_TWIST_T_MODE_STATIC);   /* the open-loop move */
  ck_assert_double_ge(out.twist.granularity_s, 1.0);
  /* speed limits hold for the move */
  double v = sqrt(out.twist.v_mmps[0] * out.twist.v_mmps[0] + out.twist.v_mmps[1] * out.twist.v_mmps[1] +
                  out.twist.v_mmps[2] * out.twist.v_mmps[2]);
  ck_assert_double_le(v, set.c.v_max_mmps * (1 + 1e-9));
  sc_robot_step(&sc, out.twist.v_mmps, out.twist.w_radps, out.twist.a_mm, out.twist.granularity_s);
  int64_t sent = out.twist.utime;
  double B0[3], C0[3];
  for (int k = 0; k < 3; k++) {
    B0[k] = kA[k] + kL[k];
    C0[k] = kA[k] + kM[k];
  }
  double pos = sc_dist(sc.tool[0], kA);
  double ang = fmax(sc_angle_deg(sc.tool[0], sc.tool[1], kA, B0),
                    sc_angle_deg(sc.tool[0], sc.tool[2], kA, C0));
  ck_assert_msg(pos < 0.5 && ang < 0.1, "after the approach: %.3f mm, %.3f deg", pos, ang);
  /* move done: the closed loop takes over */
  for (int i = 0; i < 200 && out.status.state != ST(CONVERGED); i++) {
    step_arm(50000, true, true, sent);
    ck_assert_msg(out.status.state == ST(RUNNING) || out.status.state == ST(CONVERGED), "%s",
                  out.status.message);
    if (out.publish_twist && out.twist.mode == HANDEYE_TWIST_T_MODE_DYNAMIC)
      sc_robot_step(&sc, out.twist.v_mmps, out.twist.w_radps, out.twist.a_mm, 0.05);
  }
  ck_assert_int_eq(out.status.state, ST(CONVERGED));
  ck_assert_double_lt(sc_dist(sc.tool[0], kA), 0.1);
}
END_TEST

/* ---- the frame trigger (dmn_gate_t) --------------------------------------------------- */

/* Frames at feature_hz (each jittered by up to +-jitter_ms, deterministic; each also
 * published again dup_ms later with its capture time: not fresh) from 0 to silent_ms, then
 * from resume_ms to the end; the watchdog ticks at rate_hz from 10 ms on. Counted: the frame
 * cycles and the tick cycles over end_ms. */
typedef struct {
  const char *what;
  double feature_hz, rate_hz;
  int jitter_ms, dup_ms, silent_ms, resume_ms, end_ms;
  int frame_cycles, tick_cycles;
} gate_case_t;

static const gate_case_t gate_cases[] = {
    {"20/10: every second frame", 20, 10, 0, 0, 2000, 2000, 2000, 20, 0},
    {"20/10, frames +-10 ms late/early", 20, 10, 10, 0, 2000, 2000, 2000, 20, 0},
    {"20/20: every frame", 20, 20, 0, 0, 2000, 2000, 2000, 40, 0},
    {"30/10, +-5 ms: every third frame", 30, 10, 5, 0, 2000, 2000, 2000, 21, 0},
    {"5/5, a copy of each frame 100 ms later", 5, 5, 0, 100, 2000, 2000, 2000, 10, 0},
    {"20/10, silent after 500 ms: the watchdog ticks", 20, 10, 0, 0, 501, 2000, 1600, 6, 9},
    {"20/10, silent 500-1000 ms, then frames again", 20, 10, 0, 0, 501, 1000, 1501, 12, 3},
};

static int64_t gate_jitter(uint32_t *lcg, int jitter_ms)
{
  *lcg = *lcg * 1664525u + 1013904223u;
  return jitter_ms ? ((int64_t)(*lcg >> 8) % (2 * jitter_ms + 1) - jitter_ms) * 1000 : 0;
}

START_TEST(test_gate__cycle_per_fresh_frame_at_most_at_the_rate)
{
  const gate_case_t *gc = &gate_cases[_i];
  dmn_config_t c = {.rate_hz = gc->rate_hz, .feature_rate_hz = gc->feature_hz};
  dmn_gate_t g;
  dmn_gate_init(&g, &c);
  int64_t fp = (int64_t)(1e6 / gc->feature_hz), tp = (int64_t)(1e6 / gc->rate_hz);
  int64_t end = gc->end_ms * 1000LL, next_frame = 0, next_tick = 10000, copy_at = INT64_MAX;
  int64_t copy_utime = 0;
  uint32_t lcg = 1;
  int frames = 0, ticks = 0, fresh = 0;
  while (next_frame < end || next_tick < end) {
    if (next_tick <= next_frame && next_tick <= copy_at) {
      if (dmn_gate_tick(&g, next_tick)) ticks++;
      next_tick += tp;
      continue;
    }
    bool copy = copy_at < next_frame;
    int64_t t = copy ? copy_at : next_frame + gate_jitter(&lcg, gc->jitter_ms);
    int64_t utime = copy ? copy_utime : 1000000 + next_frame;
    if (copy) {
      copy_at = INT64_MAX;
    } else {
      fresh++;
      if (gc->dup_ms) copy_at = t + gc->dup_ms * 1000LL, copy_utime = utime;
      next_frame += fp;
      if (next_frame >= gc->silent_ms * 1000LL && next_frame < gc->resume_ms * 1000LL)
        next_frame = gc->resume_ms * 1000LL;
    }
    if (dmn_gate_frame(&g, t, utime)) {
      ck_assert_msg(!copy, "%s: a cycle on a copy of a frame already used", gc->what);
      dmn_gate_cycled(&g, t, utime);
      frames++;
    }
  }
  ck_assert_msg(frames == gc->frame_cycles && ticks == gc->tick_cycles,
                "%s: %d frame cycles, %d tick cycles (%d fresh frames); expected %d, %d",
                gc->what, frames, ticks, fresh, gc->frame_cycles, gc->tick_cycles);
  ck_assert_int_le(frames, gc->end_ms * gc->rate_hz / 1000 + 1);
}
END_TEST

/* ---- the LCM side over memq:// --------------------------------------------------------- */

static dmn_daemon_t dd;
static lcm_t *mq;
static int n_twist, n_status;
static handeye_status_t last_status;
static handeye_twist_t last_twist;
static char last_msg[256];
static handeye_twist_t_subscription_t *sub_twist;
static handeye_status_t_subscription_t *sub_status;

static void on_twist(const lcm_recv_buf_t *rb, const char *ch, const handeye_twist_t *m, void *u)
{
  (void)rb; (void)ch; (void)u;
  n_twist++;
  last_twist = *m;
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const handeye_status_t *m, void *u)
{
  (void)rb; (void)ch; (void)u;
  n_status++;
  last_status = *m;   /* scalars only are used after the callback */
  snprintf(last_msg, sizeof last_msg, "%s", m->message);
}

static void mq_setup(void)
{
  char err[768];
  const char *ov[] = {"control.rate_hz=20", "control.feature_rate_hz=20"};
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov, 2, err, sizeof err), 0);
  mq = lcm_create("memq://");
  ck_assert_ptr_nonnull(mq);
  ck_assert_msg(dmn_daemon_init(&dd, &set, mq, err, sizeof err) == 0, "%s", err);
  sub_twist = handeye_twist_t_subscribe(mq, "HANDEYE_TWIST", on_twist, NULL);
  sub_status = handeye_status_t_subscribe(mq, "HANDEYE_STATUS", on_status, NULL);
  const double tool[3] = {350, 40, 200}, target[3] = {350, 0, 150};
  ck_assert_int_eq(sc_position_lab(&sc, "config/cameras.ini", 0, 0, tool, target), 0);
  n_twist = n_status = 0;
}

static void mq_teardown(void)
{
  handeye_twist_t_unsubscribe(mq, sub_twist);
  handeye_status_t_unsubscribe(mq, sub_status);
  dmn_daemon_fini(&dd);
  lcm_destroy(mq);
}

/* ---- delay compensation ------------------------------------------------------------------ */

/* The position skill in a loop with d control cycles (50 ms each) between a twist and the
 * motion it makes (sc_delay_t), at gain k1, with the daemon told that delay
 * (control.actuation_delay_ms) and compensation comp ("on"/"off"): a 7.2 mm move. */
#define DELAY_CYCLES 48
typedef struct {
  double v[DELAY_CYCLES][3];     /* the twist of each cycle, mm/s */
  double overshoot_mm;           /* largest travel past the target along the move */
  double err_mm[DELAY_CYCLES];   /* tool - target after each cycle's motion, mm */
} delay_run_t;

static void delay_run(delay_run_t *run, const char *comp, int d, double k1)
{
  char comp_ov[64], delay_ov[64];
  snprintf(comp_ov, sizeof comp_ov, "control.delay_compensation=%s", comp);
  snprintf(delay_ov, sizeof delay_ov, "control.actuation_delay_ms=%d", d * 50);
  const char *ov[] = {"limits.a_max_mmps2=100000", "limits.v_max_mmps=500",
                      "safety.request_max_k1=20", comp_ov, delay_ov};
  ctl_setup_with(ov, 5);
  const double tool[3] = {350, 40, 200}, target[3] = {350, 46, 196};
  ck_assert_int_eq(sc_position_lab(&sc, "config/cameras.ini", 0, 0, tool, target), 0);
  U0 = 1700000000000000LL;     /* fixed: the run is compared with golden twists */
  double dir[3], len = sc_dist(tool, target);
  for (int k = 0; k < 3; k++) dir[k] = (target[k] - tool[k]) / len;
  sc_delay_t dl;
  sc_delay_init(&dl, d);
  memset(run, 0, sizeof *run);
  for (int i = 0; i < DELAY_CYCLES; i++) {
    feed();
    if (i == 0) {
      handeye_skill_request_t r = position_request(31, "tool.bl", "target.tr");
      r.k1 = k1;
      ck_assert_msg(dmn_ctl_on_request(&ctl, &r, T) == 0, "%s", ctl.s.message);
    }
    cycle();
    ck_assert_msg(out.status.state == ST(RUNNING) || out.status.state == ST(CONVERGED), "%s",
                  out.status.message);
    bool moving = out.publish_twist && out.twist.mode == HANDEYE_TWIST_T_MODE_DYNAMIC;
    memcpy(run->v[i], out.twist.v_mmps, sizeof run->v[i]);
    sc_delay_step(&sc, &dl, moving ? &out.twist : NULL, 0.05);
    double past = 0;
    for (int k = 0; k < 3; k++) past += (sc.tool[0][k] - target[k]) * dir[k];
    if (past > run->overshoot_mm) run->overshoot_mm = past;
    run->err_mm[i] = sc_dist(sc.tool[0], target);
    T += 50000;
  }
  dmn_ctl_fini(&ctl);
}

/* Twists of the daemon without delay compensation in delay_run(.., 2, 8.0), cycles 0, 4, .. 36:
 * what the controller computed before compensation existed (compared to 1e-9 relative: the
 * regulator's own solver may round differently). */
static const double kUncompensated[10][3] = {
    {-0.42555651953866125, 48.014123895154981, -31.993202312043746},
    {0.32338757835832582, 9.5899793568265892, -6.4056600832771515},
    {0.094733869828720563, -21.12329245269818, 14.078581619119642},
    {-0.14656180423970011, 10.833840803146522, -7.2169680495661375},
    {0.073167807275429597, 0.50433754678791842, -0.3390148020727482},
    {0.014150523222657363, -4.3104912738087755, 2.8731210909813765},
    {-0.033805521334069305, 2.702202072092931, -1.8001788200149722},
    {0.017868076495786152, -0.22906314060951641, 0.15202746407643525},
    {0.00085371063593461111, -0.83762989009342526, 0.55838737512992132},
    {-0.0069789888154280846, 0.6450510470496188, -0.42976791582478818},
};

static delay_run_t run_off, run_on;

START_TEST(test_delay__compensation_removes_the_overshoot)
{
  /* k1 T = 0.4 with a 2-cycle delay: the uncompensated loop rings (stable below 0.618) */
  delay_run(&run_off, "off", 2, 8.0);
  delay_run(&run_on, "on", 2, 8.0);
  ck_assert_msg(run_off.overshoot_mm > 2.0, "uncompensated overshoot %.3f mm",
                run_off.overshoot_mm);
  ck_assert_msg(run_on.overshoot_mm < 0.05, "compensated overshoot %.3f mm (uncompensated %.3f)",
                run_on.overshoot_mm, run_off.overshoot_mm);
  /* settled within 1.5 s of the request (30 cycles); the uncompensated loop still swings */
  for (int i = 30; i < DELAY_CYCLES; i++)
    ck_assert_msg(run_on.err_mm[i] < 0.02, "cycle %d: compensated error %.4f mm", i,
                  run_on.err_mm[i]);
  double worst_off = 0;
  for (int i = 30; i < DELAY_CYCLES; i++) worst_off = fmax(worst_off, run_off.err_mm[i]);
  ck_assert_msg(worst_off > 0.05, "uncompensated error after 1.5 s %.4f mm", worst_off);
}
END_TEST

START_TEST(test_delay__off_gives_the_uncompensated_twists)
{
  delay_run(&run_off, "off", 2, 8.0);
  for (int j = 0; j < 10; j++)
    for (int k = 0; k < 3; k++)
      ck_assert_msg(fabs(run_off.v[4 * j][k] - kUncompensated[j][k]) <=
                        1e-9 * fmax(1.0, fabs(kUncompensated[j][k])),
                    "cycle %d v[%d]: %.17g, uncompensated %.17g", 4 * j, k,
                    run_off.v[4 * j][k], kUncompensated[j][k]);
  /* with compensation on, the first cycle (nothing commanded yet) is the same, the rest not */
  delay_run(&run_on, "on", 2, 8.0);
  for (int k = 0; k < 3; k++) ck_assert_double_eq(run_on.v[0][k], run_off.v[0][k]);
  double diff = 0;
  for (int i = 1; i < 10; i++) diff = fmax(diff, fabs(run_on.v[i][1] - run_off.v[i][1]));
  ck_assert_msg(diff > 1.0, "compensation changed the twists by only %.3g mm/s", diff);
}
END_TEST

/* A rigid motion of the geometry's tool features: displacement du of a, rotation dw about a. */
static void geo_move(vs_geometry_t *g, vs_skill_kind_t kind, const double dq[6])
{
  double R[9];
  he_so3_exp(R, dq + 3);
  double *pts[4] = {g->tool, g->line_d[0], g->line_d[1], NULL};
  if (kind == VS_SKILL_POSITION || kind == VS_SKILL_HOLD) pts[1] = pts[2] = NULL;
  for (int p = 0; p < 3 && pts[p]; p++) {
    double x[3] = {pts[p][0] - g->a[0], pts[p][1] - g->a[1], pts[p][2] - g->a[2]};
    for (int i = 0; i < 3; i++)
      pts[p][i] = g->a[i] + dq[i] + R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2];
  }
  for (int l = 0; l < 2 && pts[1]; l++) {
    double v[3] = {g->line_v[l][0], g->line_v[l][1], g->line_v[l][2]};
    for (int i = 0; i < 3; i++)
      g->line_v[l][i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
  }
}

/* The pose lab's geometry moved off its goal (as sc_pose_lab), centre a = L_d. */
static void pose_geometry(vs_geometry_t *g)
{
  memset(g, 0, sizeof *g);
  const double A[3] = {352, -22, 163};
  for (int k = 0; k < 3; k++) {
    g->target[0][k] = kA[k] + 15 * kL[k];
    g->target[1][k] = kA[k] + 45 * kL[k];
    g->target[2][k] = kA[k] + 30 * kM[k];
    g->line_d[0][k] = g->line_d[1][k] = g->tool[k] = g->a[k] = A[k];
    g->line_v[0][k] = kL[k];
    g->line_v[1][k] = kM[k];
  }
  g->line_v[0][0] = 0.05;   /* a little off the goal's directions too */
  g->line_v[1][2] += 0.04;
}

START_TEST(test_delay__prediction_is_first_order)
{
  vs_rig_t rig;
  ck_assert_int_eq(sc_rig_load(&rig, "config/cameras.ini", 0, 0), 0);
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.k1 = 3.0;
  const vs_skill_kind_t kinds[] = {VS_SKILL_POSITION, VS_SKILL_POSE, VS_SKILL_ALIGN,
                                   VS_SKILL_ALIGN_POINT, VS_SKILL_GAMMA};
  const double dir[6] = {0.6, -0.3, 0.5, 0.004, -0.003, 0.005};   /* mm, rad */
  for (size_t n = 0; n < sizeof kinds / sizeof kinds[0]; n++) {
    vs_skill_kind_t kind = kinds[n];
    vs_geometry_t g;
    pose_geometry(&g);
    double e[VS_MAX_ROWS], J[VS_MAX_ROWS * 6], e1[VS_MAX_ROWS], ep[VS_MAX_ROWS], du[3], dw[3];
    int rows;
    ck_assert_int_eq(vs_skill_error(e, J, &rows, kind, &rig, &g, 0), 0);
    unsigned all = (1u << rows) - 1;
    double gap[2];
    for (int h = 0; h < 2; h++) {   /* the step and half of it: the gap falls as its square */
      double dq[6], s = h ? 0.5 : 1.0;
      for (int i = 0; i < 6; i++) dq[i] = dir[i] * s;
      if (kind == VS_SKILL_POSITION) dq[3] = dq[4] = dq[5] = 0;
      vs_geometry_t m = g;
      geo_move(&m, kind, dq);
      ck_assert_int_eq(vs_skill_error(e1, NULL, NULL, kind, &rig, &m, 0), 0);
      ck_assert_int_eq(vs_skill_predict(ep, du, dw, kind, &p, J, e, rows, all, dq), 0);
      double change = 0;
      gap[h] = 0;
      for (int r = 0; r < rows; r++) {
        change = fmax(change, fabs(e1[r] - e[r]));
        gap[h] = fmax(gap[h], fabs(ep[r] - e1[r]));
      }
      ck_assert_msg(gap[h] < 0.02 * change, "kind %d: prediction off by %.3g of a change %.3g",
                    kind, gap[h], change);
      /* the command's change is the regulator's inverse of -k1 J dq: J_c d = -k1 J dq on the
       * columns the skill moves (exactly for the square and minimum-norm kinds, in the least
       * squares sense for POSITION: J_c^T (J_c d + k1 J dq) = 0) */
      int nc = kind == VS_SKILL_POSITION ? 3 : 6;
      double d[6] = {du[0], du[1], du[2], dw[0], dw[1], dw[2]}, res[VS_MAX_ROWS], normal = 0;
      for (int r = 0; r < rows; r++) {
        res[r] = p.k1 * (ep[r] - e[r]);
        for (int c = 0; c < nc; c++) res[r] += J[6 * r + c] * d[c];
      }
      for (int c = 0; c < nc; c++) {
        double x = 0;
        for (int r = 0; r < rows; r++) x += (rows >= nc ? J[6 * r + c] : 0) * res[r];
        normal = fmax(normal, fabs(x));
      }
      for (int r = 0; r < rows && rows < nc; r++) normal = fmax(normal, fabs(res[r]));
      ck_assert_msg(normal < 1e-9, "kind %d: the command's change is not J^+ k1 J dq (%.3g)",
                    kind, normal);
      if (kind == VS_SKILL_POSE || kind == VS_SKILL_GAMMA) {
        /* square J: the command's change is -k1 dq (GAMMA: k1_align = 0 means k1) */
        for (int i = 0; i < 3; i++) {
          ck_assert_double_eq_tol(du[i], -p.k1 * dq[i], 1e-9);
          ck_assert_double_eq_tol(dw[i], -p.k1 * dq[3 + i], 1e-9);
        }
      }
    }
    ck_assert_msg(gap[1] < 0.35 * gap[0], "kind %d: not second order (%.3g, %.3g)", kind,
                  gap[0], gap[1]);
  }
}
END_TEST

START_TEST(test_delay__stability_margin_grows)
{
  /* an exact calibration (lambda = 1): the classic margins, k1 T < 1 with a 1-cycle delay,
   * < (sqrt 5 - 1)/2 with 2; compensated, the delay-free margin 2 */
  const double one_re[1] = {1}, one_im[1] = {0};
  double g;
  ck_assert_int_eq(vs_stability_delay_margin(&g, one_re, one_im, 1, 1, false), 0);
  ck_assert_double_eq_tol(g, 1.0, 1e-5);
  ck_assert_int_eq(vs_stability_delay_margin(&g, one_re, one_im, 1, 2, false), 0);
  ck_assert_double_eq_tol(g, (sqrt(5.0) - 1) / 2, 1e-5);
  ck_assert_int_eq(vs_stability_delay_margin(&g, one_re, one_im, 1, 2, true), 0);
  ck_assert_double_eq_tol(g, 2.0, 1e-5);
  ck_assert_int_eq(vs_stability_delay_margin(&g, one_re, one_im, 1, 0, false), 0);
  ck_assert_double_eq_tol(g, 2.0, 1e-5);
  /* the pose skill under a calibration error (camera 1 shifted 20 mm, turned 2 deg) */
  vs_rig_t tru, cal;
  ck_assert_int_eq(sc_rig_load(&tru, "config/cameras.ini", 20, 2), 0);
  ck_assert_int_eq(sc_rig_load(&cal, "config/cameras.ini", 0, 0), 0);
  vs_geometry_t goal;
  pose_geometry(&goal);
  double re[6], im[6];
  int n;
  ck_assert_int_eq(vs_stability_eigs(re, im, &n, VS_SKILL_POSE, &tru, &cal, &goal, 0), 0);
  ck_assert_int_eq(n, 6);
  const double delays[] = {0.5, 1, 1.5, 2, 3};
  for (int i = 0; i < 5; i++) {
    double g_off, g_on, rho;
    ck_assert_int_eq(vs_stability_delay_margin(&g_off, re, im, n, delays[i], false), 0);
    ck_assert_int_eq(vs_stability_delay_margin(&g_on, re, im, n, delays[i], true), 0);
    ck_assert_msg(g_off > 0.1 && g_on > 1.2 * g_off, "delay %.1f: margin %.4f compensated, "
                  "%.4f not", delays[i], g_on, g_off);
    /* between the two margins: unstable without, stable with */
    double mid = 0.5 * (g_off + g_on);
    ck_assert_int_eq(vs_stability_delay_radius(&rho, re, im, n, mid, delays[i], false), 0);
    ck_assert_double_gt(rho, 1.0);
    ck_assert_int_eq(vs_stability_delay_radius(&rho, re, im, n, mid, delays[i], true), 0);
    ck_assert_double_lt(rho, 1.0);
  }
  ck_assert_int_eq(vs_stability_delay_margin(&g, one_re, one_im, 1, -1, false), VS_E_ARG);
}
END_TEST

/* ---- gripper steps ----------------------------------------------------------------------- */

static const char *grip_task = "task grip\n"
                               "skill position\np target.tr\ns tool.bl\n"   /* defaults: ignored */
                               "step shut\n  gripper close\n  timeout 3\n"
                               "step release\n  gripper open\n  timeout 3\n";

/* One 50 ms step: an ARM_STATE with the given gripper state, one cycle. */
static void step_grip(bool present, double width, bool close_cmd, bool closed)
{
  T += 50000;
  handeye_arm_state_t a;
  sc_arm_state(&sc, &a, U0 + T, arm_seq++, true, 0);
  a.gripper_present = present;
  a.gripper_width_mm = width;
  a.gripper_close_cmd = close_cmd;
  a.gripper_closed = closed;
  a.gripper_holding = closed ? 0 : -1;
  dmn_ctl_on_arm(&ctl, &a, T);
  cycle();
}

static void start_grip_task(bool present)
{
  step_grip(present, 80, false, false);
  handeye_skill_request_t r = position_request(41, "", "");
  r.command = RQ(CMD_TASK);
  r.task_text = (char *)grip_task;
  dmn_ctl_on_request(&ctl, &r, T);
  cycle();
}

START_TEST(test_grip__close_then_open_on_arm_state)
{
  start_grip_task(true);
  ck_assert_msg(ctl.s.state == ST(RUNNING), "%s", ctl.s.message);
  ck_assert(out.publish_gripper);           /* no features needed: the arm stands still */
  ck_assert(twist_zero(&out.twist));
  handeye_gripper_command_t first = out.gripper;
  ck_assert_int_eq(first.command, HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE);
  ck_assert_int_gt(first.seq, 0);
  ck_assert_str_eq(first.sender, "handeyed:test");
  for (int k = 0; k < 3; k++) {             /* arm states that do not show it: the same copy */
    step_grip(true, 80, false, false);
    ck_assert(out.publish_gripper);
    ck_assert_int_eq(out.gripper.seq, first.seq);
    ck_assert_int_eq(out.gripper.utime, first.utime);
  }
  for (double w = 75; w > 40; w -= 5) {     /* taken, closing: no copies, still running */
    step_grip(true, w, true, false);
    ck_assert(!out.publish_gripper);
    ck_assert_msg(out.status.state == ST(RUNNING), "%s", out.status.message);
    ck_assert(twist_zero(&out.twist));
  }
  step_grip(true, 40, true, true);          /* at rest on the block: step 2, open */
  ck_assert_msg(ctl.job.step == 1, "%s", out.status.message);
  cycle();
  ck_assert(out.publish_gripper);
  ck_assert_int_eq(out.gripper.command, HANDEYE_GRIPPER_COMMAND_T_CMD_OPEN);
  ck_assert_int_gt(out.gripper.seq, first.seq);
  for (double w = 45; w < 80; w += 5) {     /* opening: not done while the width changes */
    step_grip(true, w, false, false);
    ck_assert_msg(out.status.state == ST(RUNNING), "%s", out.status.message);
  }
  for (int k = 0; k < 5 && out.status.state == ST(RUNNING); k++) step_grip(true, 80, false, false);
  ck_assert_msg(out.status.state == ST(DONE), "%s", out.status.message);
  ck_assert(!out.publish_gripper);
}
END_TEST

START_TEST(test_grip__timeout_fails_stop_and_no_gripper)
{
  start_grip_task(true);
  for (int k = 0; k < 80 && out.status.state == ST(RUNNING); k++)
    step_grip(true, 60, true, false);       /* never at rest */
  ck_assert_msg(out.status.state == ST(FAILED) && out.status.fault == FT(TIMEOUT), "%s",
                out.status.message);
  ck_assert_msg(strstr(out.status.message, "gripper close not reached within 3.0 s"), "%s",
                out.status.message);
  ck_assert_double_ge((double)(T - ctl.run.start_mono) / 1e6, 3.0);
  /* a STOP while it runs: no more commands (the gripper keeps its last one) */
  start_grip_task(true);
  ck_assert(out.publish_gripper);
  handeye_skill_request_t stop = position_request(42, "", "");
  stop.command = RQ(CMD_STOP);
  dmn_ctl_on_request(&ctl, &stop, T);
  for (int k = 0; k < 5; k++) {
    step_grip(true, 80, false, false);
    ck_assert(!out.publish_gripper);
    ck_assert_int_eq(out.status.state, ST(IDLE));
  }
  /* a tool without a gripper: refused at the start */
  start_grip_task(false);
  ck_assert_int_eq(ctl.s.state, ST(REJECTED));
  ck_assert_msg(strstr(ctl.s.message, "the tool has no gripper"), "%s", ctl.s.message);
}
END_TEST

static const he_check_opts_t ctl_opts = {ctl_setup, ctl_teardown, 0};
static const he_check_opts_t ctl_teardown_opts = {NULL, ctl_teardown, 0};
static const he_check_opts_t ctl_loop5_opts = {ctl_setup, ctl_teardown, 5};
static const he_check_opts_t mq_opts = {mq_setup, mq_teardown, 0};
static const he_check_opts_t gate_opts = {NULL, NULL, HE_NCASES(gate_cases)};
#define CTL (&ctl_opts)
#define CTL_TEARDOWN (&ctl_teardown_opts)
#define CTL_LOOP5 (&ctl_loop5_opts)
static const he_check_opts_t ctl_loop_bounds_opts = {ctl_setup, ctl_teardown, HE_NCASES(safety_bounds)};
#define CTL_LOOP_BOUNDS (&ctl_loop_bounds_opts)
#define MQ (&mq_opts)

static void mq_round(void)
{
  ck_assert_int_ge(dmn_daemon_drain(&dd), 0);
  dmn_daemon_cycle(&dd);
  ck_assert_int_ge(dmn_daemon_drain(&dd), 0);
}

START_TEST(test_lcm__request_runs_and_twist_carries_image_utime)
{
  handeye_features_t m;
  int64_t u = he_utime_now();
  ck_assert_int_eq(sc_features(&sc, &m, u, 1), 0);
  handeye_features_t_publish(mq, "HANDEYE_FEATURES", &m);
  handeye_arm_state_t a;
  sc_arm_state(&sc, &a, u, 1, true, 0);
  handeye_arm_state_t_publish(mq, "HANDEYE_ARM_STATE", &a);
  handeye_skill_request_t r = position_request(5, "tool.bl", "target.tr");
  handeye_skill_request_t_publish(mq, "HANDEYE_SKILL", &r);
  mq_round();
  ck_assert_int_eq(n_twist, 1);
  ck_assert_int_eq(n_status, 1);
  ck_assert_msg(last_status.state == ST(RUNNING), "%s", last_msg);
  ck_assert_int_eq(last_twist.image_utime, u);
  ck_assert_int_eq(last_twist.mode, HANDEYE_TWIST_T_MODE_DYNAMIC);
  ck_assert_double_gt(last_status.latency_ms, 0);
  ck_assert_double_gt(last_status.compute_us, 0);
}
END_TEST

START_TEST(test_lcm__garbage_counted_on_every_channel)
{
  unsigned char junk[64];
  for (size_t i = 0; i < sizeof junk; i++) junk[i] = (unsigned char)(i * 37 + 11);
  lcm_publish(mq, "HANDEYE_FEATURES", junk, sizeof junk);
  lcm_publish(mq, "HANDEYE_ARM_STATE", junk, 3);
  lcm_publish(mq, "HANDEYE_SKILL", junk, sizeof junk);
  lcm_publish(mq, "HANDEYE_FEATURES", junk, 0);
  mq_round();
  ck_assert_int_eq(last_status.rejected_features, 2);
  ck_assert_int_eq(last_status.rejected_arm, 1);
  ck_assert_int_eq(last_status.rejected_requests, 1);
  ck_assert_int_eq(last_status.state, ST(REJECTED));
  ck_assert_int_eq(last_twist.mode, HANDEYE_TWIST_T_MODE_STOP);
  /* a valid message with a bad value (non-finite) is refused by validation too */
  handeye_features_t m;
  ck_assert_int_eq(sc_features(&sc, &m, he_utime_now(), 2), 0);
  m.features[0].u_px[0] = INFINITY;
  handeye_features_t_publish(mq, "HANDEYE_FEATURES", &m);
  mq_round();
  ck_assert_int_eq(last_status.rejected_features, 3);
  ck_assert(!dd.ctl.m.feat.valid);
}
END_TEST

static int n_grip;
static handeye_gripper_command_t last_grip;

static void on_grip(const lcm_recv_buf_t *rb, const char *ch, const handeye_gripper_command_t *m,
                    void *u)
{
  (void)rb; (void)ch; (void)u;
  n_grip++;
  last_grip = *m;   /* scalars only are used after the callback */
}

/* A task's gripper step over memq: the command goes out on HANDEYE_GRIPPER_COMMAND until an
 * ARM_STATE shows it; the step is done when the arm state says closed. */
START_TEST(test_lcm__gripper_step_publishes_the_command)
{
  handeye_gripper_command_t_subscription_t *sub =
      handeye_gripper_command_t_subscribe(mq, "HANDEYE_GRIPPER_COMMAND", on_grip, NULL);
  n_grip = 0;
  handeye_arm_state_t a;
  sc_arm_state(&sc, &a, he_utime_now(), 1, true, 0);
  a.gripper_present = true;
  a.gripper_width_mm = 80;
  a.gripper_holding = -1;
  handeye_arm_state_t_publish(mq, "HANDEYE_ARM_STATE", &a);
  handeye_skill_request_t r = position_request(6, "", "");
  r.command = RQ(CMD_TASK);
  r.task_text = "task g\nstep shut\n gripper close\n";
  handeye_skill_request_t_publish(mq, "HANDEYE_SKILL", &r);
  mq_round();
  mq_round();
  ck_assert_msg(last_status.state == ST(RUNNING), "%s", last_msg);
  ck_assert_int_eq(n_grip, 1);
  ck_assert_int_eq(last_grip.command, HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE);
  int64_t seq = last_grip.seq;
  a.seq = 2;
  a.utime = he_utime_now();
  handeye_arm_state_t_publish(mq, "HANDEYE_ARM_STATE", &a);   /* not taken: one more copy */
  mq_round();
  ck_assert_int_eq(n_grip, 2);
  ck_assert_int_eq(last_grip.seq, seq);
  a.seq = 3;
  a.utime = he_utime_now();
  a.gripper_close_cmd = a.gripper_closed = true;
  a.gripper_width_mm = 40;
  handeye_arm_state_t_publish(mq, "HANDEYE_ARM_STATE", &a);
  mq_round();
  ck_assert_int_eq(n_grip, 2);
  ck_assert_msg(last_status.state == ST(DONE), "%s", last_msg);
  handeye_gripper_command_t_unsubscribe(mq, sub);
}
END_TEST

/* ---- adaptive gain and the secondary task ------------------------------------------- */

/* k1_adaptive L0 LINF SLOPE in a task (defaults and steps) and in the config; out of range, a
 * schedule without L0 or LINF, refused with the key named. */
START_TEST(test_task__k1_adaptive_in_tasks_and_config)
{
  char err[768];
  const char *t = "k1_adaptive 2 0.5 0.02\nstep a\n skill position\n p x\n s y\n"
                  "step b\n skill position\n p x\n s y\n k1_adaptive 1.5 3 0\n";
  ck_assert_msg(dmn_task_parse(&task, t, "t", err, sizeof err) == 0, "%s", err);
  ck_assert(task.step[0].k1_adaptive_set && task.step[1].k1_adaptive_set);
  ck_assert_double_eq(task.step[0].k1_adaptive[0], 2);
  ck_assert_double_eq(task.step[0].k1_adaptive[1], 0.5);
  ck_assert_double_eq(task.step[0].k1_adaptive[2], 0.02);
  ck_assert_double_eq(task.step[1].k1_adaptive[1], 3);
  ck_assert_double_eq(task.step[1].k1_adaptive[2], 0);
  const char *bad[][2] = {
      {"step a\n skill position\n p x\n s y\n k1_adaptive 0 1 1\n", "task:5: k1_adaptive L0: 0 is outside"},
      {"step a\n skill position\n p x\n s y\n k1_adaptive 1 1 -2\n", "task:5: k1_adaptive SLOPE: -2 is outside"},
      {"step a\n skill position\n p x\n s y\n k1_adaptive 1 1\n", "task:5: 'k1_adaptive' takes 3 arguments, got 2"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    ck_assert_int_eq(dmn_task_parse(&task, bad[i][0], "task", err, sizeof err), -1);
    ck_assert_msg(strstr(err, bad[i][1]), "case %zu: got '%s'", i, err);
  }
  ck_assert_msg(dmn_settings_load(&set, "config/handeyed.ini", NULL, 0, err, sizeof err) == 0,
                "%s", err);
  ck_assert(set.c.k1_adaptive[2] == 0 && set.c.secondary_orientation_gain == 0);  /* off */
  const char *ov[] = {"control.k1_adaptive=0, 1, 0.5"};
  ck_assert_int_eq(dmn_settings_load(&set, "config/handeyed.ini", ov, 1, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "k1_adaptive"), "%s", err);
}
END_TEST

/* A position request's first cycle and its run to convergence under overrides ov: the
 * regulator's twist before the clamps (|v|), the error norm it acted on (px of the nominal
 * cameras' mean focal length), the ticks to CONVERGED, the tool's final distance from the target
 * and the tool's rotation at the end (scene truth, deg). */
typedef struct {
  double v0, x0_px;
  int ticks;
  double dist_mm, drift_deg, w_max;
} pos_run_t;

static pos_run_t position_run(const char *const *ov, int nov, const double w_drift[3])
{
  pos_run_t r = {0};
  ctl_setup_with(ov, nov);
  if (w_drift) memcpy(sc.w_drift, w_drift, sizeof sc.w_drift);
  start_position();
  double f = 0.5 * (set.cam[0].fx_px + set.cam[1].fx_px);
  r.v0 = sqrt(ctl.sk.v_mmps[0] * ctl.sk.v_mmps[0] + ctl.sk.v_mmps[1] * ctl.sk.v_mmps[1] +
              ctl.sk.v_mmps[2] * ctl.sk.v_mmps[2]);
  r.x0_px = ctl.sk.error_norm * f;
  for (r.ticks = 0; r.ticks < 600 && out.status.state != ST(CONVERGED); r.ticks++) {
    tick();
    double wn = sqrt(out.twist.w_radps[0] * out.twist.w_radps[0] +
                     out.twist.w_radps[1] * out.twist.w_radps[1] +
                     out.twist.w_radps[2] * out.twist.w_radps[2]);
    r.w_max = fmax(r.w_max, wn);
  }
  ck_assert_msg(out.status.state == ST(CONVERGED), "%s", ctl.s.message);
  r.dist_mm = sc_dist(sc.tool[0], sc.target[1]);
  double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  r.drift_deg = sc.R_set ? he_so3_angle(sc.R_tool, I) * 180 / M_PI : 0;
  dmn_ctl_fini(&ctl);
  return r;
}

/* The schedule is applied in the daemon's loop: with control.k1_adaptive the first cycle's
 * regulator output is the fixed gain's (k1 = L0) scaled by lambda(x) / L0 at the measured error
 * norm x (a daemon that ignored the schedule gives the ratio 1), with the slope read per px;
 * the adaptive run converges to the target. */
START_TEST(test_gain__adaptive_schedule_applied_in_the_loop)
{
  const char *fixed[] = {"control.k1=2"}, *adapt[] = {"control.k1_adaptive=2, 0.5, 0.01"};
  pos_run_t a = position_run(fixed, 1, NULL), b = position_run(adapt, 1, NULL);
  ck_assert_double_eq_tol(a.x0_px, b.x0_px, 1e-9);
  double want = vs_gain_adaptive(2, 0.5, 0.01, b.x0_px) / 2;
  ck_assert_msg(want < 0.9, "the schedule is flat at %.1f px", b.x0_px);
  ck_assert_msg(fabs(b.v0 / a.v0 - want) < 1e-6, "adaptive |v| %.4f / fixed %.4f = %.5f, the "
                "schedule says %.5f at %.1f px", b.v0, a.v0, b.v0 / a.v0, want, b.x0_px);
  ck_assert_double_lt(b.dist_mm, 0.5);
  ck_assert_double_lt(a.dist_mm, 0.5);
  fprintf(stderr, "position move: fixed k1 2 converged in %d ticks, adaptive (2, 0.5, 0.01) in "
          "%d\n", a.ticks, b.ticks);
}
END_TEST

/* The orientation hold in the position skill's free directions: an arm that turns the tool by
 * itself (sc.w_drift) leaves it turned by the end of the move without the hold; with
 * control.secondary_orientation_gain the drift stays near w_drift / gain, and the primary
 * convergence is the same (ticks to CONVERGED, final distance). */
START_TEST(test_secondary__orientation_hold_keeps_the_primary_convergence)
{
  const double drift[3] = {0.01, 0.03, -0.02};   /* rad/s */
  const char *on[] = {"control.secondary_orientation_gain=2"};
  pos_run_t a = position_run(NULL, 0, drift), b = position_run(on, 1, drift);
  pos_run_t c = position_run(NULL, 0, NULL), d = position_run(on, 1, NULL);
  double wd = sqrt(drift[0] * drift[0] + drift[1] * drift[1] + drift[2] * drift[2]);
  fprintf(stderr, "orientation drift at convergence: %.3f deg without the hold (%d ticks), "
          "%.3f deg with it (%d ticks); final distance %.3f / %.3f mm\n", a.drift_deg, a.ticks,
          b.drift_deg, b.ticks, a.dist_mm, b.dist_mm);
  ck_assert_msg(a.drift_deg > 2 * wd / 2 * 180 / M_PI, "no drift without the hold: %.3f deg",
                a.drift_deg);
  ck_assert_msg(b.drift_deg < 0.3 * a.drift_deg && b.drift_deg < 1.5 * wd / 2 * 180 / M_PI,
                "with the hold %.3f deg, without %.3f deg", b.drift_deg, a.drift_deg);
  ck_assert_msg(b.w_max > 0.5 * wd, "the hold commanded no rotation (%.4f rad/s)", b.w_max);
  ck_assert_msg(abs(a.ticks - b.ticks) <= 2 + a.ticks / 10, "converged in %d ticks without the "
                "hold, %d with it", a.ticks, b.ticks);
  ck_assert_double_lt(a.dist_mm, 0.5);
  ck_assert_double_lt(b.dist_mm, 0.5);
  /* without a drift the hold adds nothing: the same run */
  ck_assert_int_eq(c.ticks, d.ticks);
  ck_assert_double_eq_tol(c.dist_mm, d.dist_mm, 1e-9);
  ck_assert_double_eq_tol(d.drift_deg, 0, 1e-9);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"daemon", "task_files", test_task__parses_shipped_files, 30, NULL},
      {"daemon", "gate_frames", test_gate__cycle_per_fresh_frame_at_most_at_the_rate, 30, &gate_opts},
      {"daemon", "task_malformed", test_task__rejects_malformed_with_line_numbers, 30, NULL},
      {"daemon", "task_variables", test_task__variables_and_flipped_sign, 30, NULL},
      {"daemon", "task_world_header", test_task__world_header_is_accepted, 30, NULL},
      {"daemon", "task_k1_adaptive", test_task__k1_adaptive_in_tasks_and_config, 30, NULL},
      {"daemon", "gain_adaptive_loop", test_gain__adaptive_schedule_applied_in_the_loop, 60, NULL},
      {"daemon", "secondary_orientation", test_secondary__orientation_hold_keeps_the_primary_convergence, 60, NULL},
      {"daemon", "config_shipped", test_config__loads_shipped_file_and_cameras, 30, NULL},
      {"daemon", "config_bad", test_config__bad_values_name_file_line_key, 30, NULL},
      {"daemon", "request_refused", test_request__refused_with_reason, 30, CTL},
      {"daemon", "request_refused_inputs", test_request__refused_lost_stale_singular_and_bad_task, 30, CTL},
      {"daemon", "state_basic", test_state__idle_running_converged_stop, 30, CTL},
      {"daemon", "state_latch", test_state__fault_latches_until_request_or_clear, 30, CTL},
      {"daemon", "state_timeout", test_state__timeout_fails, 30, CTL},
      {"daemon", "safety_stale_features", test_safety__stale_features, 30, CTL},
      {"daemon", "safety_stale_deadline", test_safety__stale_deadline, 30, CTL},
      {"daemon", "safety_lost", test_safety__lost_feature, 30, CTL},
      {"daemon", "safety_lost_back", test_safety__lost_feature_comes_back, 30, CTL},
      {"daemon", "safety_lost_one_cam", test_safety__lost_in_one_camera_servos_on_the_other, 30, CTL},
      {"daemon", "task_square_lossy", test_task__square_over_a_lossy_link, 30, CTL},
      {"daemon", "setpoint_ack", test_setpoint__resent_until_applied_then_fault, 30, CTL},
      {"daemon", "cameras_replaced", test_cameras__replaced_by_request, 30, CTL},
      {"daemon", "move_offset", test_move__offset_resent_until_taken_then_done, 30, CTL},
      {"daemon", "grip_close_open", test_grip__close_then_open_on_arm_state, 30, CTL},
      {"daemon", "grip_timeout_stop", test_grip__timeout_fails_stop_and_no_gripper, 30, CTL},
      {"daemon", "safety_missing", test_safety__missing_feature, 30, CTL},
      {"daemon", "safety_stale_arm", test_safety__stale_arm, 30, CTL},
      {"daemon", "safety_arm_restarted", test_safety__arm_restarted, 30, CTL},
      {"daemon", "safety_hold_resumes", test_safety__stale_hold_resumes_on_fresh_features, 30, CTL_TEARDOWN},
      {"daemon", "safety_hold_runs_out", test_safety__stale_hold_runs_out_and_latches, 30, CTL_TEARDOWN},
      {"daemon", "safety_hold_arm_lost", test_safety__stale_hold_arm_then_lost_feature, 30, CTL_TEARDOWN},
      {"daemon", "safety_hold_request", test_safety__stale_hold_takes_a_request, 30, CTL_TEARDOWN},
      {"daemon", "safety_stale_floor", test_safety__stale_bound_floor_in_ms, 30, CTL_TEARDOWN},
      {"daemon", "safety_hold_settle", test_safety__stale_hold_resumes_after_the_settle, 30, NULL},
      {"daemon", "safety_bounds", test_safety__bound_faults, 30, CTL_LOOP_BOUNDS},
      {"daemon", "safety_nonfinite", test_safety__nonfinite, 30, CTL},
      {"daemon", "safety_shutdown", test_safety__shutdown, 30, CTL},
      {"daemon", "safety_malformed_request", test_safety__malformed_request_stops, 30, CTL},
      {"daemon", "clamp", test_clamp__velocity_and_acceleration, 30, CTL},
      {"daemon", "static_mode", test_static__waits_for_move_done, 30, CTL},
      {"daemon", "static_loop", test_static__closed_loop_converges, 30, CTL},
      {"daemon", "task_square", test_task__square_runs_to_done, 30, CTL},
      {"daemon", "skills", test_skills__every_kind_converges, 0, CTL_LOOP5},
      {"daemon", "skills", test_skills__pose_with_appendix_b_approach, 0, CTL},
      {"daemon", "delay_overshoot", test_delay__compensation_removes_the_overshoot, 30, CTL_TEARDOWN},
      {"daemon", "delay_off", test_delay__off_gives_the_uncompensated_twists, 30, CTL_TEARDOWN},
      {"daemon", "delay_prediction", test_delay__prediction_is_first_order, 30, NULL},
      {"daemon", "delay_margin", test_delay__stability_margin_grows, 30, NULL},
      {"daemon", "lcm_request", test_lcm__request_runs_and_twist_carries_image_utime, 30, MQ},
      {"daemon", "lcm_garbage", test_lcm__garbage_counted_on_every_channel, 30, MQ},
      {"daemon", "lcm_gripper", test_lcm__gripper_step_publishes_the_command, 30, MQ},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
