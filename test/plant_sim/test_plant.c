/* Unit tests of plant_sim (in-process, no LCM): arm kinematics against ODE, the resolved-rate
 * controller, the dead-man and validation, the scene, the rendered images against the true
 * camera projection, the blocks and the gripper in the arm's world, and the frame budget's
 * decision. The default configuration (config/plant.ini) is used, with image noise 0. */
#include "check_main.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/log.h"
#include "he/validate.h"
#include "sim_budget.h"
#include "sim_control.h"
#include "sim_world.h"

/* Before any test forks (check_main.h). */
void he_check_setup(void)
{
  he_log_init("test_plant", HE_LOG_WARN);
}

#define CFG "config/plant.ini"

static sim_world_t *make_world(const char **extra, int nextra)
{
  const char *ov[16] = {"camera.noise_sigma=0"};
  int n = 1;
  for (int i = 0; i < nextra; i++) ov[n++] = extra[i];
  char err[512];
  sim_world_t *w = sim_world_create(CFG, ov, n, err, sizeof err);
  ck_assert_msg(w != NULL, "world: %s", err);
  return w;
}

static handeye_twist_t twist(int8_t mode, const double v[3], const double wv[3], const double a[3], double T)
{
  handeye_twist_t t;
  memset(&t, 0, sizeof t);
  t.mode = mode;
  for (int i = 0; i < 3; i++) {
    t.v_mmps[i] = v ? v[i] : 0;
    t.w_radps[i] = wv ? wv[i] : 0;
    t.a_mm[i] = a ? a[i] : 0;
  }
  t.granularity_s = T;
  static int64_t seq;   /* every twist made here is a new one (copies are made by copying) */
  t.seq = ++seq;
  t.utime = seq;
  return t;
}

/* Runs for dur_s; when t is not NULL re-sends it every 100 ms (the daemon's 10 Hz). */
static void run(sim_world_t *w, double dur_s, const handeye_twist_t *t)
{
  int64_t end = sim_world_time_us(w) + (int64_t)(dur_s * 1e6), next = sim_world_time_us(w);
  while (sim_world_time_us(w) < end) {
    if (t && sim_world_time_us(w) >= next) {
      char why[256];
      ck_assert_int_eq(sim_world_twist(w, t, why, sizeof why), SIM_TWIST_ACCEPTED);
      next += 100000;
    }
    sim_world_advance(w);
  }
}

static double tool_speed(sim_world_t *w)
{
  sim_tf_t T;
  double v[3], om[3];
  sim_arm_true_tool(sim_world_arm(w), &T, v, om);
  return sim_v3_norm(v);
}

/* ---------------- arm ---------------- */

static double worst_body_mm;

static void check_bodies(sim_world_t *w, double tol_mm)
{
  for (int i = 0; i < SIM_NJ; i++) {
    sim_tf_t a, b;
    sim_arm_body_pose(sim_world_arm(w), i, &a, &b);
    double e[6];
    sim_tf_error(&a, &b, e);
    ck_assert_msg(sim_v3_norm(e) < tol_mm, "body %d: ODE vs FK %.4f mm", i, sim_v3_norm(e));
    if (sim_v3_norm(e) > worst_body_mm) worst_body_mm = sim_v3_norm(e);
    ck_assert_msg(sim_v3_norm(e + 3) < 1e-4, "body %d: ODE vs FK %.6f rad", i, sim_v3_norm(e + 3));
  }
  /* and the tool (TCP) itself: ODE body vs FK of the link angles */
  double q[SIM_NJ];
  sim_arm_link_q(sim_world_arm(w), q, NULL);
  sim_tf_t fk, ode;
  sim_arm_fk(sim_arm_params(sim_world_arm(w)), q, &fk, NULL, NULL);
  sim_arm_true_tool(sim_world_arm(w), &ode, NULL, NULL);
  double e[6];
  sim_tf_error(&fk, &ode, e);
  ck_assert_msg(sim_v3_norm(e) < tol_mm, "TCP: ODE vs FK %.4f mm", sim_v3_norm(e));
}

START_TEST(test_arm__fk_matches_ode_bodies)
{
  sim_world_t *w = make_world(NULL, 0);
  check_bodies(w, 0.1);
  run(w, 0.5, NULL);   /* holding against gravity */
  check_bodies(w, 0.1);
  double v[3] = {30, -40, 20}, om[3] = {0.1, -0.2, 0.3};
  sim_tf_t T;
  sim_world_tool_reported(w, &T);
  handeye_twist_t t = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, om, T.p, 0);
  for (int k = 0; k < 10; k++) {
    run(w, 0.1, &t);
    check_bodies(w, 0.1);
  }
  fprintf(stderr, "FK vs ODE bodies: worst %.5f mm\n", worst_body_mm);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_arm__jacobian_matches_finite_differences)
{
  sim_world_t *w = make_world(NULL, 0);
  const sim_arm_params_t *p = sim_arm_params(sim_world_arm(w));
  double cases[4][SIM_NJ] = {{0}, {0}, {0}, {0}};
  memcpy(cases[1], p->home_rad, sizeof cases[1]);
  srand(7);
  for (int c = 2; c < 4; c++)
    for (int i = 0; i < SIM_NJ; i++) cases[c][i] = p->qmin_rad[i] + (p->qmax_rad[i] - p->qmin_rad[i]) * rand() / (double)RAND_MAX;
  for (int c = 0; c < 4; c++) {
    double J[36];
    sim_tf_t T0;
    sim_arm_fk(p, cases[c], &T0, J, NULL);
    for (int j = 0; j < SIM_NJ; j++) {
      double qp[SIM_NJ], qm[SIM_NJ], h = 1e-6;
      memcpy(qp, cases[c], sizeof qp);
      memcpy(qm, cases[c], sizeof qm);
      qp[j] += h;
      qm[j] -= h;
      sim_tf_t Tp, Tm;
      sim_arm_fk(p, qp, &Tp, NULL, NULL);
      sim_arm_fk(p, qm, &Tm, NULL, NULL);
      double e[6];
      sim_tf_error(&Tp, &Tm, e);
      for (int r = 0; r < 6; r++)
        ck_assert_msg(fabs(e[r] / (2 * h) - J[r * 6 + j]) < (r < 3 ? 1e-4 : 1e-7),
                      "case %d J[%d][%d] %g vs %g", c, r, j, J[r * 6 + j], e[r] / (2 * h));
    }
  }
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_arm__joint_limits_hold)
{
  sim_world_t *w = make_world(NULL, 0);
  const sim_arm_params_t *p = sim_arm_params(sim_world_arm(w));
  /* spin about the vertical through the TCP (drives the wrist and base to their limits), then
   * push out of reach */
  sim_tf_t T;
  sim_world_tool_reported(w, &T);
  double om[3] = {0, 0, 1.5}, v[3] = {250, 0, -100};
  handeye_twist_t t1 = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, NULL, om, T.p, 0);
  handeye_twist_t t2 = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, NULL, T.p, 0);
  double worst = -1;
  int hit = 0;
  for (int phase = 0; phase < 2; phase++)
    for (int k = 0; k < 60; k++) {
      run(w, 0.1, phase ? &t2 : &t1);
      double q[SIM_NJ];
      sim_arm_link_q(sim_world_arm(w), q, NULL);
      for (int i = 0; i < SIM_NJ; i++) {
        double over = fmax(q[i] - p->qmax_rad[i], p->qmin_rad[i] - q[i]);
        if (over > worst) worst = over;
        if (over > -0.02) hit = 1;
      }
    }
  ck_assert_msg(hit, "no joint came near a limit: the test does not test");
  ck_assert_msg(worst < 1e-3, "a joint passed its limit by %.4f rad", worst);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_arm__absurd_command_saturates)
{
  sim_world_t *w = make_world(NULL, 0);
  const sim_arm_params_t *p = sim_arm_params(sim_world_arm(w));
  /* an absurd but well-formed twist: clamped to the arm's limits, never a jump */
  double v[3] = {0, -1300, 1300};   /* 1838 mm/s: below the validator's bound */
  handeye_twist_t t = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, NULL, NULL, 0);
  sim_tf_t prev;
  sim_world_tool_true(w, &prev);
  double vmax_seen = 0;
  for (int k = 0; k < 50; k++) {
    run(w, 0.01, &t);
    sim_tf_t T;
    sim_world_tool_true(w, &T);
    double d[3];
    sim_v3_sub(T.p, prev.p, d);
    double s = sim_v3_norm(d) / 0.01;
    if (s > vmax_seen) vmax_seen = s;
    prev = T;
    double q[SIM_NJ], qd[SIM_NJ];
    sim_arm_link_q(sim_world_arm(w), q, qd);
    for (int i = 0; i < SIM_NJ; i++)
      ck_assert_msg(fabs(qd[i]) < p->vmax_radps[i] * 1.05, "joint %d at %.3f rad/s", i, qd[i]);
  }
  ck_assert_msg(vmax_seen < sim_world_config(w)->ctrl.max_v_mmps * 1.1, "tool at %.0f mm/s", vmax_seen);
  ck_assert_msg(vmax_seen > 100, "the arm did not move (%.1f mm/s)", vmax_seen);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_arm__torque_limit_is_physical)
{
  /* a shoulder motor too weak for the arm's weight (about 15 N m at home) cannot hold it: the
   * arm sags under gravity, continuously, and the encoders report the sag */
  const char *ov[] = {"arm.fmax_nm=30,5,25,6,6,3"};
  sim_world_t *w = make_world(ov, 1);
  sim_tf_t A, B, R;
  sim_world_tool_true(w, &A);
  double zmin_step = 0, zprev = A.p[2];
  for (int k = 0; k < 50; k++) {
    run(w, 0.01, NULL);
    sim_world_tool_true(w, &B);
    if (B.p[2] - zprev < zmin_step) zmin_step = B.p[2] - zprev;
    zprev = B.p[2];
  }
  ck_assert_msg(A.p[2] - B.p[2] > 10, "the arm held with 5 N m at the shoulder (dropped %.2f mm)", A.p[2] - B.p[2]);
  ck_assert_msg(zmin_step > -30, "dropped %.1f mm in 10 ms: not physical", -zmin_step);
  sim_world_tool_reported(w, &R);
  double d[3];
  sim_v3_sub(R.p, B.p, d);
  ck_assert_msg(sim_v3_norm(d) < 3, "encoders do not follow the sag (%.2f mm apart)", sim_v3_norm(d));
  sim_world_destroy(w);
  /* with the default motors it holds */
  w = make_world(NULL, 0);
  sim_world_tool_true(w, &A);
  run(w, 0.5, NULL);
  sim_world_tool_true(w, &B);
  sim_v3_sub(A.p, B.p, d);
  ck_assert_msg(sim_v3_norm(d) < 0.01, "default arm drifts %.4f mm at rest", sim_v3_norm(d));
  sim_world_destroy(w);
}
END_TEST

/* ---------------- controller ---------------- */

START_TEST(test_ctrl__constant_twist_tracked)
{
  sim_world_t *w = make_world(NULL, 0);
  double v[3] = {0, -50, 0};
  handeye_twist_t t = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, NULL, NULL, 0);
  run(w, 0.5, &t);   /* past the acceleration */
  sim_tf_t A, B;
  sim_world_tool_true(w, &A);
  run(w, 1.0, &t);
  sim_world_tool_true(w, &B);
  double d[3];
  sim_v3_sub(B.p, A.p, d);
  double err = sqrt(pow(d[0] - 0, 2) + pow(d[1] + 50, 2) + pow(d[2], 2)) / 50;
  ck_assert_msg(err < 0.02, "velocity error %.3f %% (moved %.3f %.3f %.3f mm in 1 s)", err * 100, d[0], d[1], d[2]);
  fprintf(stderr, "50 mm/s twist: steady-state velocity error %.4f %%\n", err * 100);
  ck_assert_int_eq(sim_world_ctrl(w)->state, HANDEYE_ARM_STATE_T_STATE_MOVING);

  /* a rotation about a fixed point a (from rest): a stays put, the rate is tracked */
  handeye_twist_t stop = twist(HANDEYE_TWIST_T_MODE_STOP, NULL, NULL, NULL, 0);
  char why[256];
  ck_assert_int_eq(sim_world_twist(w, &stop, why, sizeof why), SIM_TWIST_ACCEPTED);
  run(w, 0.3, NULL);
  ck_assert_int_eq(sim_world_ctrl(w)->state, HANDEYE_ARM_STATE_T_STATE_IDLE);
  sim_tf_t T0;
  sim_world_tool_true(w, &T0);
  double a[3];
  ck_assert_int_eq(sim_scene_point(sim_world_scene(w), "tool.bl", &T0, a), 0);
  double om[3] = {0.1, 0, 0.2};
  handeye_twist_t r = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, NULL, om, a, 0);
  run(w, 0.5, &r);
  sim_world_tool_true(w, &A);
  run(w, 1.0, &r);
  sim_world_tool_true(w, &B);
  double e[6], pa[3];
  sim_tf_error(&B, &A, e);
  double rate_err = sqrt(pow(e[3] - 0.1, 2) + pow(e[4], 2) + pow(e[5] - 0.2, 2)) / sqrt(0.05);
  ck_assert_msg(rate_err < 0.02, "rotation rate error %.3f %%", rate_err * 100);
  sim_scene_point(sim_world_scene(w), "tool.bl", &B, pa);
  sim_v3_sub(pa, a, d);
  ck_assert_msg(sim_v3_norm(d) < 0.5, "the centre of rotation moved %.3f mm", sim_v3_norm(d));
  sim_world_destroy(w);
}
END_TEST

static void wait_done(sim_world_t *w, double max_s)
{
  int64_t end = sim_world_time_us(w) + (int64_t)(max_s * 1e6);
  while (!sim_world_ctrl(w)->move_done && sim_world_time_us(w) < end) sim_world_advance(w);
  ck_assert_msg(sim_world_ctrl(w)->move_done, "static move not done after %.1f s", max_s);
}

START_TEST(test_ctrl__static_offset_reached)
{
  sim_world_t *w = make_world(NULL, 0);
  run(w, 0.2, NULL);
  sim_tf_t A, B;
  sim_world_tool_true(w, &A);
  double v[3] = {-20, -40, 30};
  handeye_twist_t t = twist(HANDEYE_TWIST_T_MODE_STATIC, v, NULL, NULL, 0.3);
  char why[256];
  ck_assert_int_eq(sim_world_twist(w, &t, why, sizeof why), SIM_TWIST_ACCEPTED);
  sim_world_advance(w);
  handeye_arm_state_t m;
  sim_world_arm_state(w, &m, 0);
  ck_assert(!m.move_done);
  ck_assert_int_eq(m.state, HANDEYE_ARM_STATE_T_STATE_MOVING);
  /* a copy of it is a duplicate (never a second move); a new one is busy while it runs */
  ck_assert_int_eq(sim_world_twist(w, &t, why, sizeof why), SIM_TWIST_DUPLICATE);
  t.seq++;
  ck_assert_int_eq(sim_world_twist(w, &t, why, sizeof why), SIM_TWIST_BUSY);
  wait_done(w, 3);
  sim_world_arm_state(w, &m, 1);
  ck_assert(m.move_done);
  ck_assert_int_eq(m.mode, HANDEYE_TWIST_T_MODE_STATIC);
  sim_world_tool_true(w, &B);
  double d[3], expect[3] = {-6, -12, 9};
  sim_v3_sub(B.p, A.p, d);
  sim_v3_sub(d, expect, d);
  ck_assert_msg(sim_v3_norm(d) < 0.5, "static offset missed by %.3f mm", sim_v3_norm(d));
  fprintf(stderr, "static offset (-6, -12, 9) mm: missed by %.4f mm\n", sim_v3_norm(d));

  /* a rotation about a named corner: the corner stays, the tool turns by w T */
  sim_world_tool_true(w, &A);
  double a[3], om[3] = {0, 0, 0.2}, pa[3];
  sim_scene_point(sim_world_scene(w), "tool.bl", &A, a);
  handeye_twist_t r = twist(HANDEYE_TWIST_T_MODE_STATIC, NULL, om, a, 0.3);
  ck_assert_int_eq(sim_world_twist(w, &r, why, sizeof why), SIM_TWIST_ACCEPTED);
  sim_world_advance(w);
  wait_done(w, 3);
  sim_world_tool_true(w, &B);
  double e[6];
  sim_tf_error(&B, &A, e);
  ck_assert_msg(fabs(e[5] - 0.06) < 1e-3 && fabs(e[3]) < 1e-3 && fabs(e[4]) < 1e-3,
                "rotation %.5f %.5f %.5f rad, expected 0 0 0.06", e[3], e[4], e[5]);
  sim_scene_point(sim_world_scene(w), "tool.bl", &B, pa);
  sim_v3_sub(pa, a, d);
  ck_assert_msg(sim_v3_norm(d) < 0.5, "centre of rotation moved %.3f mm", sim_v3_norm(d));
  /* holding afterwards: no drift, no dead-man in static mode */
  run(w, 1.0, NULL);
  sim_world_tool_true(w, &A);
  sim_tf_error(&A, &B, e);
  ck_assert_msg(sim_v3_norm(e) < 0.05, "drifted %.3f mm while holding", sim_v3_norm(e));
  ck_assert_int_eq(sim_world_ctrl(w)->deadman_trips, 0);
  sim_world_destroy(w);
}
END_TEST

/* Time from a command at 50 mm/s until the tool is below 0.5 mm/s, us of simulated time. */
static int64_t time_to_rest(sim_world_t *w, const handeye_twist_t *cmd)
{
  char why[256];
  ck_assert_int_eq(sim_world_twist(w, cmd, why, sizeof why), SIM_TWIST_ACCEPTED);
  int64_t t0 = sim_world_time_us(w);
  while (tool_speed(w) >= 0.5 && sim_world_time_us(w) < t0 + 1000000) sim_world_advance(w);
  return sim_world_time_us(w) - t0;
}

START_TEST(test_ctrl__stop_brakes_at_the_quick_stop_limit)
{
  sim_world_t *w = make_world(NULL, 0);
  const sim_config_t *cfg = sim_world_config(w);
  ck_assert(cfg->ctrl.stop_acc_v_mmps2 > 2 * cfg->ctrl.acc_v_mmps2);   /* else nothing to tell */
  double v[3] = {0, 50, 0}, zero[3] = {0, 0, 0};
  handeye_twist_t go = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, NULL, NULL, 0);
  handeye_twist_t stop = twist(HANDEYE_TWIST_T_MODE_STOP, NULL, NULL, NULL, 0);
  handeye_twist_t hold = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, zero, NULL, NULL, 0);
  run(w, 1.0, &go);
  ck_assert(tool_speed(w) > 45);
  int64_t t_stop = time_to_rest(w, &stop);
  ck_assert_int_eq(sim_world_ctrl(w)->state, HANDEYE_ARM_STATE_T_STATE_IDLE);
  run(w, 1.0, &go);   /* moving again: the quick stop is over */
  ck_assert(tool_speed(w) > 45);
  int64_t t_hold = time_to_rest(w, &hold);
  /* the braking time of each ramp from 50 mm/s, plus up to 30 ms of the arm's settling */
  double brake_stop = 50 / cfg->ctrl.stop_acc_v_mmps2 * 1e6, brake_hold = 50 / cfg->ctrl.acc_v_mmps2 * 1e6;
  fprintf(stderr, "from 50 mm/s to < 0.5 mm/s: STOP %.1f ms, zero DYNAMIC twist %.1f ms\n",
          t_stop / 1e3, t_hold / 1e3);
  ck_assert_msg(t_stop >= 0.9 * brake_stop && t_stop <= brake_stop + 30000, "STOP: at rest in %lld us",
                (long long)t_stop);
  ck_assert_msg(t_hold >= 0.9 * brake_hold && t_hold <= brake_hold + 30000,
                "zero DYNAMIC twist: at rest in %lld us", (long long)t_hold);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_ctrl__deadman_stops_arm)
{
  sim_world_t *w = make_world(NULL, 0);
  const sim_config_t *cfg = sim_world_config(w);
  double v[3] = {0, 50, 0};
  handeye_twist_t t = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, NULL, NULL, 0);
  run(w, 1.0, &t);
  /* the last twist was sent at the start of the last 100 ms */
  int64_t last = sim_world_ctrl(w)->last_twist_us;
  ck_assert(tool_speed(w) > 45);
  int64_t tripped = -1, rest = -1;
  double after_rest = 0;                  /* the fastest the tool went once at rest */
  while (sim_world_time_us(w) < last + 2000000) {
    int64_t now = sim_world_time_us(w);   /* the control update of this period runs at now */
    sim_world_advance(w);
    if (tripped < 0 && sim_world_ctrl(w)->state == HANDEYE_ARM_STATE_T_STATE_DEADMAN) tripped = now;
    if (rest >= 0) after_rest = fmax(after_rest, tool_speed(w));
    if (tripped >= 0 && rest < 0 && tool_speed(w) < 0.5) rest = sim_world_time_us(w);
  }
  ck_assert_msg(after_rest < 0.5, "moving again after the stop: %.3f mm/s", after_rest);
  int64_t bound = (int64_t)(cfg->ctrl.deadman_s * 1e6), period = sim_world_control_period_us(w);
  ck_assert_msg(tripped >= 0 && tripped - last <= bound + period, "dead-man after %lld us",
                (long long)(tripped - last));
  ck_assert_msg(tripped - last >= bound, "dead-man too early");
  /* braking from 50 mm/s at the stop deceleration limit, plus the arm's settling */
  double brake_us = 50 / cfg->ctrl.stop_acc_v_mmps2 * 1e6 + 60000;
  ck_assert_msg(rest >= 0 && rest - last <= bound + period + brake_us, "at rest %lld us after the last twist",
                (long long)(rest - last));
  ck_assert_int_eq(sim_world_ctrl(w)->deadman_trips, 1);
  fprintf(stderr, "dead-man: tripped %.1f ms, at rest (< 0.5 mm/s) %.1f ms after the last twist\n",
          (tripped - last) / 1e3, (rest - last) / 1e3);
  /* the next valid twist clears it */
  char why[256];
  ck_assert_int_eq(sim_world_twist(w, &t, why, sizeof why), SIM_TWIST_ACCEPTED);
  ck_assert_int_eq(sim_world_ctrl(w)->state, HANDEYE_ARM_STATE_T_STATE_MOVING);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_ctrl__malformed_twist_stops_arm)
{
  sim_world_t *w = make_world(NULL, 0);
  double v[3] = {0, 50, 0};
  handeye_twist_t good = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, NULL, NULL, 0);
  handeye_twist_t bad[5];
  for (int i = 0; i < 5; i++) bad[i] = good;
  bad[0].v_mmps[1] = NAN;
  bad[1].w_radps[2] = INFINITY;
  bad[2].v_mmps[0] = 1e6;                       /* absurd magnitude */
  bad[3].mode = 7;                              /* unknown mode */
  bad[4].mode = HANDEYE_TWIST_T_MODE_STOP;      /* STOP with a velocity */
  for (int k = 0; k < 5; k++) {
    run(w, 0.5, &good);
    ck_assert(tool_speed(w) > 45);
    char why[256] = "";
    ck_assert_int_eq(sim_world_twist(w, &bad[k], why, sizeof why), SIM_TWIST_REJECTED);
    ck_assert_msg(why[0] != '\0', "case %d: no reason given", k);
    ck_assert_int_eq(sim_world_ctrl(w)->rejected, k + 1);
    ck_assert_int_eq(sim_world_ctrl(w)->state, HANDEYE_ARM_STATE_T_STATE_REJECTED);
    run(w, 0.2, NULL);
    ck_assert_msg(tool_speed(w) < 0.5, "case %d (%s): still moving at %.2f mm/s", k, why, tool_speed(w));
    handeye_arm_state_t m;
    sim_world_arm_state(w, &m, 0);
    ck_assert_int_eq(m.twists_rejected, k + 1);
    ck_assert_int_eq(m.state, HANDEYE_ARM_STATE_T_STATE_REJECTED);
  }
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_ctrl__freeze_and_backlash)
{
  sim_world_t *w = make_world(NULL, 0);
  handeye_sim_control_t c = tp_sim_control("test", HANDEYE_SIM_CONTROL_T_CMD_FREEZE_ARM, 0);
  c.value = 0.5;
  char why[256];
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), 0);
  sim_tf_t A, B;
  sim_world_tool_true(w, &A);
  double v[3] = {0, 50, 0};
  handeye_twist_t t = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, NULL, NULL, 0);
  run(w, 0.4, &t);
  sim_world_tool_true(w, &B);
  double e[6];
  sim_tf_error(&B, &A, e);
  ck_assert_msg(sim_v3_norm(e) < 0.1, "a frozen arm moved %.3f mm", sim_v3_norm(e));
  ck_assert_int_eq(sim_world_ctrl(w)->state, HANDEYE_ARM_STATE_T_STATE_FROZEN);
  run(w, 0.6, &t);   /* the freeze ends after 0.5 s */
  ck_assert(tool_speed(w) > 45);

  /* backlash: after a reversal the encoders move before the link does */
  c.command = HANDEYE_SIM_CONTROL_T_CMD_SET_BACKLASH;
  c.value = 0.01;
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), 0);
  run(w, 0.5, &t);
  double vr[3] = {0, -50, 0};
  handeye_twist_t back = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, vr, NULL, NULL, 0);
  run(w, 0.3, &back);
  sim_world_tool_true(w, &A);
  sim_world_tool_reported(w, &B);
  sim_tf_error(&A, &B, e);
  ck_assert_msg(sim_v3_norm(e) > 1.0, "backlash shows no lost motion (%.3f mm)", sim_v3_norm(e));

  c.command = HANDEYE_SIM_CONTROL_T_CMD_SET_DELAY;
  c.value = 2.5;
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), -1);
  c.command = 42;
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), -1);
  sim_world_destroy(w);
}
END_TEST

/* ---------------- scene ---------------- */

START_TEST(test_scene__named_points_and_lines)
{
  sim_world_t *w = make_world(NULL, 0);
  handeye_sim_truth_t m;
  sim_world_truth(w, &m, 0, -1);
  ck_assert_int_eq(m.npoints, 8);
  ck_assert_int_eq(m.nlines, 8);
  const char *pn[8] = {"target.bl", "target.br", "target.tr", "target.tl", "tool.bl", "tool.br", "tool.tr", "tool.tl"};
  const char *ln[8] = {"target.bottom", "target.right", "target.top", "target.left",
                       "tool.bottom", "tool.right", "tool.top", "tool.left"};
  for (int i = 0; i < 8; i++) {
    ck_assert_str_eq(m.point_names[i], pn[i]);
    ck_assert_str_eq(m.line_names[i], ln[i]);
  }
  const double tgt[4][3] = {{350, -45, 50}, {350, 45, 50}, {350, 45, 144}, {350, -45, 144}};
  for (int i = 0; i < 4; i++)
    for (int k = 0; k < 3; k++) ck_assert_double_eq_tol(m.points_mm[i][k], tgt[i][k], 1e-9);
  /* the tool disk: 90 x 94 mm, upright, facing +x, its top edge at the TCP */
  double *bl = m.points_mm[4], *br = m.points_mm[5], *tl = m.points_mm[7];
  double d[3];
  sim_v3_sub(br, bl, d);
  ck_assert_double_eq_tol(sim_v3_norm(d), 90, 1e-9);
  ck_assert_double_eq_tol(d[1], 90, 0.5);
  sim_v3_sub(tl, bl, d);
  ck_assert_double_eq_tol(d[2], 94, 0.5);
  /* lines: point on the line and unit direction */
  for (int i = 0; i < 8; i++) ck_assert_double_eq_tol(sim_v3_norm(m.line_v[i]), 1, 1e-12);
  ck_assert_double_eq_tol(m.line_v[0][1], 1, 1e-12);   /* target.bottom runs left to right */
  /* the validator accepts what we publish */
  char why[256];
  ck_assert_msg(he_validate_sim_truth(&m, why, sizeof why) == 0, "%s", why);
  handeye_arm_state_t s;
  sim_world_arm_state(w, &s, 0);
  ck_assert_msg(he_validate_arm_state(&s, why, sizeof why) == 0, "%s", why);
  sim_world_destroy(w);
}
END_TEST

/* The report's square (5.2): station 1 tool.bl at target.tr; 2: lifted by half a disk (47 mm);
 * 3: tool.br above target.tl; 4: tool.br at target.tl. All reachable, in both views. */
START_TEST(test_scene__trajectory_reachable_and_visible)
{
  sim_world_t *w = make_world(NULL, 0);
  const sim_arm_params_t *p = sim_arm_params(sim_world_arm(w));
  const sim_scene_t *s = sim_world_scene(w);
  sim_tf_t T;
  sim_world_tool_true(w, &T);
  double tr[3], tl[3], bl[3], br[3];
  sim_scene_point(s, "target.tr", &T, tr);
  sim_scene_point(s, "target.tl", &T, tl);
  sim_scene_point(s, "tool.bl", &T, bl);
  sim_scene_point(s, "tool.br", &T, br);
  double off_bl[3], off_br[3];   /* corner offsets from the TCP (tool frame = W axes here) */
  sim_v3_sub(bl, T.p, off_bl);
  sim_v3_sub(br, T.p, off_br);
  double d0[3];
  sim_v3_sub(bl, tr, d0);
  ck_assert_msg(sim_v3_norm(d0) > 20 && sim_v3_norm(d0) < 80, "home is %.1f mm from station 1", sim_v3_norm(d0));
  double tcp[4][3];
  for (int k = 0; k < 3; k++) {
    tcp[0][k] = tr[k] - off_bl[k];
    tcp[1][k] = tcp[0][k] + (k == 2 ? 47 : 0);
    tcp[3][k] = tl[k] - off_br[k];
    tcp[2][k] = tcp[3][k] + (k == 2 ? 47 : 0);
  }
  double q[SIM_NJ];
  memcpy(q, p->home_rad, sizeof q);
  for (int st = 0; st < 4; st++) {
    sim_tf_t G;
    sim_m3_identity(G.R);
    memcpy(G.p, tcp[st], sizeof G.p);
    ck_assert_msg(sim_arm_ik(p, &G, q, q) == 0, "station %d unreachable", st + 1);
    double pts[8][3];
    char names[8][SIM_FULLNAME_MAX];
    int n = sim_scene_points(s, &G, names, pts, 8);
    for (int c = 0; c < 2; c++)
      for (int i = 0; i < n; i++) {
        double uv[2];
        ck_assert_int_eq(sim_camera_project(sim_world_camera(w, c), pts[i], uv), 0);
        double margin = fmin(fmin(uv[0], 639 - uv[0]), fmin(uv[1], 479 - uv[1]));
        ck_assert_msg(margin > 20, "station %d camera %d %s only %.1f px inside", st + 1, c, names[i], margin);
      }
  }
  sim_world_destroy(w);
}
END_TEST

/* ---------------- rendering ---------------- */

/* Sub-pixel edge position along one pixel row (vertical-ish edge) or column from the grey levels:
 * the covered length of a strip crossing a straight edge equals the summed coverage. */
static double edge_pos(const uint8_t *img, int W, bool vertical, int line, int from, int to, double bg, double fg)
{
  double s = 0;
  for (int k = from; k <= to; k++) {
    int v = vertical ? img[line * W + k] : img[k * W + line];
    s += (v - bg) / (fg - bg);
  }
  int a = vertical ? img[line * W + from] : img[from * W + line];
  int b = vertical ? img[line * W + to] : img[to * W + line];
  return b > a ? to + 0.5 - s : from - 0.5 + s;   /* object on the high side / the low side */
}

/* Fits each edge of the quad with predicted corners c[4] (BL, BR, TR, TL), returns the measured
 * corners. Vertical edges: x = a + b y; horizontal: y = a + b x. */
static void measure_corners(const uint8_t *img, int W, const double c[4][2], double bg, double fg, double out[4][2])
{
  double A[4], B[4];
  for (int e = 0; e < 4; e++) {
    const double *p = c[e], *q = c[(e + 1) % 4];
    bool vertical = fabs(q[1] - p[1]) > fabs(q[0] - p[0]);
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    double lo = vertical ? fmin(p[1], q[1]) : fmin(p[0], q[0]), hi = vertical ? fmax(p[1], q[1]) : fmax(p[0], q[0]);
    for (int t = (int)ceil(lo + 6); t <= (int)floor(hi - 6); t++) {
      double f = (t - (vertical ? p[1] : p[0])) / ((vertical ? q[1] : q[0]) - (vertical ? p[1] : p[0]));
      double guess = vertical ? p[0] + f * (q[0] - p[0]) : p[1] + f * (q[1] - p[1]);
      int g = (int)lround(guess);
      double pos = edge_pos(img, W, vertical, t, g - 4, g + 4, bg, fg);
      sx += t; sy += pos; sxx += (double)t * t; sxy += t * pos;
      n++;
    }
    ck_assert_int_gt(n, 20);
    B[e] = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    A[e] = (sy - B[e] * sx) / n;
  }
  /* corner k is where edge k-1 and edge k meet */
  for (int k = 0; k < 4; k++) {
    int e1 = (k + 3) % 4, e2 = k;
    bool v1 = fabs(c[k][1] - c[e1][1]) > fabs(c[k][0] - c[e1][0]);
    int ev = v1 ? e1 : e2, eh = v1 ? e2 : e1;
    double x = (A[ev] + B[ev] * A[eh]) / (1 - B[ev] * B[eh]);
    out[k][0] = x;
    out[k][1] = A[eh] + B[eh] * x;
  }
}

static double check_render_corners(sim_world_t *w, int cam)
{
  sim_camera_t *cm = sim_world_camera(w, cam);
  int W = cm->cfg.width, H = cm->cfg.height;
  uint8_t *img = malloc((size_t)W * H);
  ck_assert_int_eq(sim_world_render(w, cam, img), 0);
  const sim_scene_t *s = sim_world_scene(w);
  sim_tf_t T;
  sim_world_tool_true(w, &T);
  double worst = 0;
  for (int o = 0; o < s->nobj; o++) {
    double X[4][3], c[4][2], meas[4][2];
    sim_scene_corners(s, o, &T, X);
    for (int k = 0; k < 4; k++) ck_assert_int_eq(sim_camera_project(cm, X[k], c[k]), 0);
    measure_corners(img, W, c, s->background, s->obj[o].grey, meas);
    for (int k = 0; k < 4; k++) {
      double e = hypot(meas[k][0] - c[k][0], meas[k][1] - c[k][1]);
      ck_assert_msg(e < 0.05, "camera %d %s corner %d: found (%.3f, %.3f), projects to (%.3f, %.3f)",
                    cam, s->obj[o].name, k, meas[k][0], meas[k][1], c[k][0], c[k][1]);
      if (e > worst) worst = e;
    }
    /* contrast at the corners */
    int u = (int)lround((c[0][0] + c[2][0]) / 2), v = (int)lround((c[0][1] + c[2][1]) / 2);
    ck_assert_int_ge(img[v * W + u] - img[5 * W + 5], 60);
  }
  free(img);
  return worst;
}

/* check_render_corners on both cameras of a world made with ov[0..nov); prints the worst
 * errors after what. */
static void check_render_world(const char **ov, int nov, const char *what)
{
  sim_world_t *w = make_world(ov, nov);
  double e0 = check_render_corners(w, 0), e1 = check_render_corners(w, 1);
  fprintf(stderr, "%s vs true projection: worst %.4f px (camera 0), %.4f px (camera 1)\n", what, e0, e1);
  sim_world_destroy(w);
}

START_TEST(test_render__corners_match_true_projection)
{
  check_render_world(NULL, 0, "rendered corners");
}
END_TEST

START_TEST(test_render__blur_keeps_edges)
{
  const char *ov[] = {"camera.blur_sigma_px=1"};
  check_render_world(ov, 1, "blurred (sigma 1 px) corners");
}
END_TEST

/* With lens distortion the edges are curves: the rendered edge follows the distorted
 * projection of the 3-D edge (checked row by row along target.left and target.right). */
START_TEST(test_render__distortion_follows_model)
{
  const char *ov[] = {"true.camera0.k1=-0.8", "true.camera0.k2=0.5"};
  sim_world_t *w = make_world(ov, 2);
  sim_camera_t *cm = sim_world_camera(w, 0);
  uint8_t *img = malloc(640 * 480);
  ck_assert_int_eq(sim_world_render(w, 0, img), 0);
  const sim_scene_t *sc = sim_world_scene(w);
  sim_tf_t T;
  sim_world_tool_true(w, &T);
  double worst = 0, bend = 0;
  for (int side = 0; side < 4; side++) {
    int obj = side / 2;   /* left and right edges of the target, then of the tool */
    double X[4][3];
    sim_scene_corners(sc, obj, &T, X);
    const double *a = X[side % 2 ? SIM_BR : SIM_BL], *b = X[side % 2 ? SIM_TR : SIM_TL];
    double ua[2], ub[2];
    sim_camera_project(cm, a, ua);
    sim_camera_project(cm, b, ub);
    for (int row = (int)ceil(fmin(ua[1], ub[1]) + 8); row <= (int)floor(fmax(ua[1], ub[1]) - 8); row += 7) {
      /* the point of the 3-D edge that images at this row (bisection along the edge) */
      double lo = 0, hi = 1, uv[2], P[3];
      for (int it = 0; it < 60; it++) {
        double m = (lo + hi) / 2;
        for (int k = 0; k < 3; k++) P[k] = a[k] + m * (b[k] - a[k]);
        sim_camera_project(cm, P, uv);
        if ((uv[1] > row) == (ua[1] > row)) lo = m; else hi = m;
      }
      int g = (int)lround(uv[0]);
      double meas = edge_pos(img, 640, true, row, g - 4, g + 4, sc->background, sc->obj[obj].grey);
      double e = fabs(meas - uv[0]);
      worst = e > worst ? e : worst;
      double f = (row - ua[1]) / (ub[1] - ua[1]), chord = ua[0] + f * (ub[0] - ua[0]);
      bend = fmax(bend, fabs(uv[0] - chord));
    }
  }
  ck_assert_msg(bend > 0.3, "the distortion hardly bends the edges (%.3f px): the test does not test", bend);
  ck_assert_msg(worst < 0.05, "rendered edge %.4f px off the distorted projection", worst);
  fprintf(stderr, "distortion: edges bent by up to %.2f px, rendered within %.4f px\n", bend, worst);
  free(img);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_render__moved_camera_moves_image)
{
  sim_world_t *w = make_world(NULL, 0);
  sim_camera_t *cm = sim_world_camera(w, 1);
  double X[3] = {350, 45, 144}, before[2], after[2];   /* target.tr */
  sim_camera_project(cm, X, before);
  handeye_sim_control_t c = tp_sim_control("test", HANDEYE_SIM_CONTROL_T_CMD_MOVE_CAMERA, 1);
  c.dp_mm[1] = 15;
  c.drot_rad[2] = -0.02;
  c.drot_rad[0] = 0.01;
  char why[256];
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), 0);
  sim_camera_project(cm, X, after);
  ck_assert_msg(hypot(after[0] - before[0], after[1] - before[1]) > 5, "the move hardly changes the image");
  check_render_corners(w, 1);   /* the image agrees with the new pose */
  handeye_sim_truth_t m;
  sim_world_truth(w, &m, 0, -1);
  ck_assert_double_eq_tol(m.cam_c_mm[1][1], 125 + 18 + 15, 1e-9);   /* true c (incl. bump) + dp */
  c.command = HANDEYE_SIM_CONTROL_T_CMD_RESET_CAMERAS;
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), 0);
  sim_camera_project(cm, X, after);
  ck_assert_double_eq_tol(after[0], before[0], 1e-9);
  /* occlusion paints the rectangle */
  c.command = HANDEYE_SIM_CONTROL_T_CMD_OCCLUDE;
  c.camera = 0;
  c.rect_px[0] = 10; c.rect_px[1] = 20; c.rect_px[2] = 30; c.rect_px[3] = 40;
  c.value = 123;
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), 0);
  uint8_t *img = malloc(640 * 480);
  ck_assert_int_eq(sim_world_render(w, 0, img), 0);
  ck_assert_int_eq(img[30 * 640 + 20], 123);
  ck_assert_int_eq(img[70 * 640 + 50], 40);
  free(img);
  c.rect_px[0] = 2147483647;   /* would overflow x + w */
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), -1);
  c.rect_px[0] = 10;
  c.value = 300;
  ck_assert_int_eq(sim_world_sim_control(w, &c, why, sizeof why), -1);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_render__noise_has_configured_sigma)
{
  const char *ov[] = {"camera.noise_sigma=5"};
  char err[512];
  sim_world_t *w = sim_world_create(CFG, ov, 1, err, sizeof err);
  ck_assert_msg(w != NULL, "%s", err);
  uint8_t *img = malloc(640 * 480);
  ck_assert_int_eq(sim_world_render(w, 0, img), 0);
  double s1 = 0, s2 = 0;
  int n = 0;
  for (int y = 0; y < 100; y++)   /* the top-left corner is background */
    for (int x = 0; x < 100; x++) {
      double v = img[y * 640 + x];
      s1 += v;
      s2 += v * v;
      n++;
    }
  double mean = s1 / n, sd = sqrt(s2 / n - mean * mean);
  ck_assert_msg(fabs(mean - 40) < 0.3 && fabs(sd - 5) < 0.3, "mean %.2f sd %.2f", mean, sd);
  /* the next frame has different noise */
  uint8_t *img2 = malloc(640 * 480);
  ck_assert_int_eq(sim_world_render(w, 0, img2), 0);
  ck_assert(memcmp(img, img2, 640 * 100) != 0);
  free(img);
  free(img2);
  sim_world_destroy(w);
}
END_TEST

START_TEST(test_scene__other_scene_as_data)
{
  const char *ov[] = {"sim.scene=config/scenes/drive_slot.ini"};
  sim_world_t *w = make_world(ov, 1);
  handeye_sim_truth_t m;
  sim_world_truth(w, &m, 0, -1);
  ck_assert_int_eq(m.npoints, 20);   /* the bezel, the slot, two tabs, the disk */
  ck_assert_str_eq(m.point_names[4], "slot.bl");
  /* (0, -48, -8) of the slot's centre (350.5, 0, 125), turned -25 deg about x */
  const double c = cos(25 * M_PI / 180), s = sin(25 * M_PI / 180);
  ck_assert_double_eq_tol(m.points_mm[4][1], -48 * c - 8 * s, 1e-9);
  ck_assert_double_eq_tol(m.points_mm[4][2], 125 + 48 * s - 8 * c, 1e-9);
  /* the slot is drawn over the panel */
  uint8_t *img = malloc(640 * 480);
  ck_assert_int_eq(sim_world_render(w, 1, img), 0);
  double uv[2];
  double X[3] = {350.5, 0, 125};
  sim_camera_project(sim_world_camera(w, 1), X, uv);
  ck_assert_int_eq(img[(int)lround(uv[1]) * 640 + (int)lround(uv[0])], 20);
  double Y[3] = {350, 60, 110};
  sim_camera_project(sim_world_camera(w, 1), Y, uv);
  ck_assert_int_eq(img[(int)lround(uv[1]) * 640 + (int)lround(uv[0])], 150);
  free(img);
  sim_world_destroy(w);
}
END_TEST

/* ---------------- blocks and gripper ---------------- */

/* The shipped scene and lab: nothing of the blocks' module is built, nothing reported. */
START_TEST(test_world__no_blocks_no_gripper_by_default)
{
  sim_world_t *w = make_world(NULL, 0);
  ck_assert_ptr_null(sim_world_blocks(w));
  handeye_sim_truth_t m;
  sim_world_truth(w, &m, 0, -1);
  ck_assert_int_eq(m.nblocks, 0);
  ck_assert(!m.gripper_present);
  ck_assert_int_eq(m.gripper_holding, -1);
  char why[256];
  ck_assert_int_eq(he_validate_sim_truth(&m, why, sizeof why), 0);
  handeye_arm_state_t a;
  sim_world_arm_state(w, &a, 0);
  ck_assert(!a.gripper_present);
  ck_assert_int_eq(a.gripper_holding, -1);
  ck_assert_double_eq(a.gripper_width_mm, 0);
  ck_assert_int_eq(he_validate_arm_state(&a, why, sizeof why), 0);
  ck_assert_int_eq(sim_world_gripper(w, true, why, sizeof why), -1);
  ck_assert_msg(strstr(why, "no gripper"), "%s", why);
  sim_world_destroy(w);
}
END_TEST

/* The same twists move the arm exactly the same with and without the blocks and the gripper in
 * its world (they are bodies of their own: the arm never touches them here), and the palm
 * follows the true tool pose within one physics step. */
START_TEST(test_world__blocks_and_gripper_leave_the_arm_alone)
{
  const char *ov[] = {"sim.scene=config/scenes/tower.ini", "sim.gripper=parallel"};
  sim_world_t *w0 = make_world(NULL, 0), *w1 = make_world(ov, 2);
  ck_assert_ptr_nonnull(sim_world_blocks(w1));
  double v[3] = {-20, -40, -60}, om[3] = {0, 0, 0.2};
  handeye_twist_t t = twist(HANDEYE_TWIST_T_MODE_DYNAMIC, v, om, NULL, 0);
  run(w0, 1.0, &t);
  run(w1, 1.0, &t);
  sim_tf_t A, B;
  sim_world_tool_true(w0, &A);
  sim_world_tool_true(w1, &B);
  double e[6];
  sim_tf_error(&B, &A, e);
  for (int k = 0; k < 6; k++) ck_assert_msg(fabs(e[k]) < 1e-9, "tool pose differs: e[%d] = %g", k, e[k]);
  handeye_sim_truth_t m;
  sim_world_truth(w1, &m, 0, -1);
  char why[256];
  ck_assert_msg(he_validate_sim_truth(&m, why, sizeof why) == 0, "%s", why);
  ck_assert_int_eq(m.nblocks, 3);
  ck_assert_str_eq(m.block_names[2], "c");
  ck_assert_double_eq_tol(m.block_p_mm[2][0], 340, 0.01);   /* resting where the scene puts it */
  ck_assert_double_eq_tol(m.block_p_mm[2][2], 40, 0.01);
  ck_assert_double_eq_tol(m.block_q[2][3], sin(25 * M_PI / 360), 1e-4);
  ck_assert(m.gripper_present);
  double d[3];
  sim_v3_sub(m.gripper_p_mm, B.p, d);
  /* one 1 ms step behind a tool moving at |v| = 75 mm/s (and turning 0.2 rad/s) */
  ck_assert_msg(sim_v3_norm(d) < 0.1, "palm %.4f mm from the tool", sim_v3_norm(d));
  handeye_arm_state_t a;
  sim_world_arm_state(w1, &a, 0);
  ck_assert(a.gripper_present);
  ck_assert_double_eq_tol(a.gripper_width_mm, 80, 0.01);
  ck_assert_int_eq(a.gripper_holding, -1);
  ck_assert_int_eq(sim_world_gripper(w1, true, why, sizeof why), 0);
  run(w1, 2.0, NULL);   /* nothing between the fingers: they shut (80 mm at 2 x 25 mm/s) */
  sim_world_arm_state(w1, &a, 0);
  ck_assert(a.gripper_close_cmd && a.gripper_closed);
  ck_assert_double_lt(a.gripper_width_mm, 0.5);
  sim_world_destroy(w0);
  sim_world_destroy(w1);
}
END_TEST

/* A scene file's sections other than [scene], [object.NAME], [table] and [block.NAME] are
 * refused, naming the section. */
START_TEST(test_scene__unknown_section_refused)
{
  char path[] = "/tmp/test_plant_sceneXXXXXX";
  int fd = mkstemp(path);
  ck_assert_int_ge(fd, 0);
  static const char text[] = "[scene]\nbackground = 40\n[table]\nheight_mm = 40\n[tabel]\nmu = 1\n";
  ck_assert_int_eq(write(fd, text, sizeof text - 1), (ssize_t)(sizeof text - 1));
  close(fd);
  char set[64], err[512];
  snprintf(set, sizeof set, "sim.scene=%s", path);
  const char *ov[] = {set};
  sim_world_t *w = sim_world_create(CFG, ov, 1, err, sizeof err);
  unlink(path);
  ck_assert_ptr_null(w);
  ck_assert_msg(strstr(err, "tabel") && strstr(err, "unknown section"), "%s", err);
}
END_TEST

/* ---------------- frame budget ---------------- */

START_TEST(test_budget__fits_or_warns_once_per_interval)
{
  sim_budget_t b;
  char msg[512];
  sim_budget_init(&b, 100, 1.0, 10000000);   /* 100 Hz: 10 ms a frame, a warning per 10 s */
  ck_assert_int_eq(b.period_us, 10000);
  int64_t t = 1000000;
  /* frames that fit: counted, nothing late, no warning */
  for (int k = 0; k < 50; k++, t += 10000) ck_assert(!sim_budget_frame(&b, 3000, 2500, t));
  ck_assert(b.frames == 50 && b.late == 0 && b.over == 0);
  /* exactly the period still fits */
  ck_assert(!sim_budget_frame(&b, 10000, 10000, t));
  /* late on the wall clock but not over budget (the CPU was elsewhere): counted, not warned */
  ck_assert(!sim_budget_frame(&b, 40000, 4000, t += 10000));
  ck_assert(b.late == 1 && b.over == 0);
  /* over budget: the first warns at once, naming the rate, the period and the time */
  ck_assert(sim_budget_frame(&b, 12500, 12000, t += 10000));
  const int64_t warned_at = t;
  sim_budget_warning(&b, msg, sizeof msg);
  ck_assert_msg(strstr(msg, "image_hz = 100") && strstr(msg, "12.0 ms of CPU") &&
                    strstr(msg, "12.5 ms wall") && strstr(msg, "10.0 ms frame period") &&
                    strstr(msg, "cannot render at this rate"),
                "%s", msg);
  /* the next ones within 10 s are counted but not warned; the worst of them is kept */
  for (int k = 0; k < 20; k++) {
    t += 12000;
    ck_assert(!sim_budget_frame(&b, 13000, k == 7 ? 19000 : 12500, t));
  }
  ck_assert_msg(b.over == 21 && b.late == 22 && b.frames == 73, "over %lld late %lld frames %lld",
                (long long)b.over, (long long)b.late, (long long)b.frames);
  /* 10 s after the first warning: the second, with the count and the worst since */
  ck_assert(!sim_budget_frame(&b, 13000, 12500, warned_at + 10000000 - 1));
  t = warned_at + 10000000;
  ck_assert(sim_budget_frame(&b, 13000, 12500, t));
  sim_budget_warning(&b, msg, sizeof msg);
  ck_assert_msg(strstr(msg, "19.0 ms of CPU") && strstr(msg, "22 frames over budget since the last"),
                "%s", msg);
  /* after the warning the worst is reset: a new interval */
  ck_assert(!sim_budget_frame(&b, 11000, 10500, t + 1));
  ck_assert(b.worst_cpu_us == 10500);
}
END_TEST

START_TEST(test_budget__period_follows_rate_and_speed)
{
  sim_budget_t b;
  /* 20 Hz in real time: 50 ms; a 12 ms frame fits */
  sim_budget_init(&b, 20, 1.0, 0);
  ck_assert_int_eq(b.period_us, 50000);
  ck_assert(!sim_budget_frame(&b, 12000, 12000, 0));
  /* 20 Hz at speed 4: 12.5 ms of real time a frame; 12 ms fits, 13 ms does not */
  sim_budget_init(&b, 20, 4.0, 0);
  ck_assert_int_eq(b.period_us, 12500);
  ck_assert(!sim_budget_frame(&b, 12000, 12000, 0));
  ck_assert(sim_budget_frame(&b, 13000, 13000, 1));
  /* warn_every 0: every over-budget frame warns */
  ck_assert(sim_budget_frame(&b, 13000, 13000, 1));
  /* 30 Hz: 33333 us, rounded */
  sim_budget_init(&b, 30, 1.0, 0);
  ck_assert_int_eq(b.period_us, 33333);
}
END_TEST

START_TEST(test_config__errors_name_the_key)
{
  char err[512];
  static const struct {
    const char *set, *why;   /* one --set, and what the error must name */
  } bad[] = {
      {"control.deadman_ms=5", "deadman_ms"},
      {"arm.nonsense=1", "nonsense"},
      {"object.target.width_mm=-3", "width_mm"},
      {"arm.home_deg=0,0,0,0,0,175", "joint 6"},
      {"control.rate_hz=300", "rate_hz"},
      {"gripper.force_n=0", "force_n"},
      {"gripper.finger_mm=20,8", "finger_mm"},
      {"sim.gripper=vacuum", "gripper"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    ck_assert_msg(sim_world_create(CFG, &bad[i].set, 1, err, sizeof err) == NULL, "%s accepted", bad[i].set);
    ck_assert_msg(strstr(err, bad[i].why) != NULL, "%s: %s", bad[i].set, err);
  }
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"arm", "fk_matches_ode_bodies", test_arm__fk_matches_ode_bodies, 60, NULL},
      {"arm", "jacobian_matches_finite_differences", test_arm__jacobian_matches_finite_differences, 60, NULL},
      {"arm", "joint_limits_hold", test_arm__joint_limits_hold, 60, NULL},
      {"arm", "absurd_command_saturates", test_arm__absurd_command_saturates, 60, NULL},
      {"arm", "torque_limit_is_physical", test_arm__torque_limit_is_physical, 60, NULL},
      {"ctrl", "constant_twist_tracked", test_ctrl__constant_twist_tracked, 60, NULL},
      {"ctrl", "static_offset_reached", test_ctrl__static_offset_reached, 60, NULL},
      {"ctrl", "stop_brakes_at_the_quick_stop_limit", test_ctrl__stop_brakes_at_the_quick_stop_limit, 60, NULL},
      {"ctrl", "deadman_stops_arm", test_ctrl__deadman_stops_arm, 60, NULL},
      {"ctrl", "malformed_twist_stops_arm", test_ctrl__malformed_twist_stops_arm, 60, NULL},
      {"ctrl", "freeze_and_backlash", test_ctrl__freeze_and_backlash, 60, NULL},
      {"scene", "named_points_and_lines", test_scene__named_points_and_lines, 60, NULL},
      {"scene", "trajectory_reachable_and_visible", test_scene__trajectory_reachable_and_visible, 60, NULL},
      {"scene", "other_scene_as_data", test_scene__other_scene_as_data, 60, NULL},
      {"scene", "unknown_section_refused", test_scene__unknown_section_refused, 60, NULL},
      {"world", "no_blocks_no_gripper_by_default", test_world__no_blocks_no_gripper_by_default, 60, NULL},
      {"world", "blocks_and_gripper_leave_the_arm_alone", test_world__blocks_and_gripper_leave_the_arm_alone, 60, NULL},
      {"render", "corners_match_true_projection", test_render__corners_match_true_projection, 60, NULL},
      {"render", "blur_keeps_edges", test_render__blur_keeps_edges, 60, NULL},
      {"render", "distortion_follows_model", test_render__distortion_follows_model, 60, NULL},
      {"render", "moved_camera_moves_image", test_render__moved_camera_moves_image, 60, NULL},
      {"render", "noise_has_configured_sigma", test_render__noise_has_configured_sigma, 60, NULL},
      {"budget", "fits_or_warns_once_per_interval", test_budget__fits_or_warns_once_per_interval, 60, NULL},
      {"budget", "period_follows_rate_and_speed", test_budget__period_follows_rate_and_speed, 60, NULL},
      {"config", "errors_name_the_key", test_config__errors_name_the_key, 60, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
