#include "sim_ctrl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "he/log.h"
#include "he/validate.h"

#define LIMIT_MARGIN_RAD 0.005   /* joints brake to stop this far inside their limits */

void sim_ctrl_init(sim_ctrl_t *c, const sim_ctrl_params_t *p, const sim_arm_params_t *arm)
{
  memset(c, 0, sizeof *c);
  c->p = *p;
  c->arm = arm;
  c->state = HANDEYE_ARM_STATE_T_STATE_IDLE;
  c->mode = HANDEYE_TWIST_T_MODE_STOP;
  c->move_done = true;
}

/* Rigid displacement of the spatial twist V (u0, w) applied for dt: x -> R x + t. */
static void twist_displacement(const double V[6], double dt, sim_tf_t *D)
{
  const double *u0 = V, *w = V + 3;
  double th = sim_v3_norm(w);
  double wdt[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
  he_so3_exp(D->R, wdt);
  if (th < 1e-12) {
    sim_v3_scale(dt, u0, D->p);
    return;
  }
  /* t = (I - R)(w x u0)/|w|^2 + w w^T u0 dt/|w|^2 */
  double wxu[3], Rwxu[3];
  sim_v3_cross(w, u0, wxu);
  sim_m3_mulv(D->R, wxu, Rwxu);
  double k = sim_v3_dot(w, u0) * dt;
  for (int i = 0; i < 3; i++) D->p[i] = (wxu[i] - Rwxu[i] + w[i] * k) / (th * th);
}

/* The static offset at fraction s: a moves by s u, rotation s w about a, applied to start. */
static void static_pose(const sim_ctrl_t *c, double s, sim_tf_t *out)
{
  double ws[3] = {c->s_w[0] * s, c->s_w[1] * s, c->s_w[2] * s}, Rd[9];
  he_so3_exp(Rd, ws);
  double d[3], Rdd[3];
  sim_v3_sub(c->s_start.p, c->s_a, d);
  sim_m3_mulv(Rd, d, Rdd);
  for (int i = 0; i < 3; i++) out->p[i] = Rdd[i] + c->s_a[i] + s * c->s_u[i];
  sim_m3_mul(Rd, c->s_start.R, out->R);
}

static double quintic(double x)
{
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  return x * x * x * (10 - 15 * x + 6 * x * x);
}

static void go_to_rest(sim_ctrl_t *c, int8_t state)
{
  c->state = state;
  c->deadman_armed = false;
  c->static_active = false;
  c->stopping = true;
  memset(c->V_des, 0, sizeof c->V_des);
}

void sim_ctrl_reject(sim_ctrl_t *c)
{
  c->rejected++;
  go_to_rest(c, HANDEYE_ARM_STATE_T_STATE_REJECTED);
  c->mode = HANDEYE_TWIST_T_MODE_STOP;
}

/* The checks beyond he_validate_twist: STOP carries no velocity, STATIC a granularity in
 * (0, max_granularity_s], the mode is known. Returns nonzero with reason set when t is bad. */
static int twist_mode_bad(const sim_ctrl_t *c, const handeye_twist_t *t, char *reason,
                          size_t reasonlen)
{
  double T = t->granularity_s;
  double vn = sim_v3_norm(t->v_mmps), wn = sim_v3_norm(t->w_radps);
  if (t->mode == HANDEYE_TWIST_T_MODE_STOP && (vn != 0 || wn != 0)) {
    snprintf(reason, reasonlen, "mode STOP with a non-zero velocity");
    return 1;
  }
  if (t->mode == HANDEYE_TWIST_T_MODE_STATIC && (!(T > 0) || T > c->p.max_granularity_s)) {
    snprintf(reason, reasonlen, "granularity_s %g outside (0, %g] s", T, c->p.max_granularity_s);
    return 1;
  }
  if (t->mode != HANDEYE_TWIST_T_MODE_STOP && t->mode != HANDEYE_TWIST_T_MODE_DYNAMIC &&
      t->mode != HANDEYE_TWIST_T_MODE_STATIC) {
    snprintf(reason, reasonlen, "unknown mode %d", t->mode);
    return 1;
  }
  return 0;
}

/* DYNAMIC: track the clamped twist (u, w) about t->a_mm until the next one. */
static void start_dynamic(sim_ctrl_t *c, const handeye_twist_t *t, const double u[3],
                          const double w[3])
{
  double axw[3];
  sim_v3_cross(t->a_mm, w, axw);
  for (int i = 0; i < 3; i++) {
    c->V_des[i] = u[i] + axw[i];   /* u0 = u - w x a */
    c->V_des[3 + i] = w[i];
  }
  c->deadman_armed = true;
  c->static_active = false;
  c->move_done = false;
}

/* STATIC: the offset of the clamped twist (u, w) over granularity_s, from where the reference is
 * now (the arm is at rest there, within tolerance), on a quintic profile. */
static void start_static(sim_ctrl_t *c, const handeye_twist_t *t, const double u[3],
                         const double w[3])
{
  double T = t->granularity_s;
  c->deadman_armed = false;
  memset(c->V_des, 0, sizeof c->V_des);
  memset(c->V_cmd, 0, sizeof c->V_cmd);
  c->static_active = true;
  c->move_done = false;
  c->s_start = c->ref;
  for (int i = 0; i < 3; i++) {
    c->s_u[i] = u[i] * T;
    c->s_w[i] = w[i] * T;
    c->s_a[i] = t->a_mm[i];
  }
  sim_tf_t goal;
  static_pose(c, 1, &goal);
  double e[6];
  sim_tf_error(&goal, &c->s_start, e);
  /* quintic peak speed is 1.875 x the mean */
  double d = T;
  double dv = 1.875 * sim_v3_norm(e) / c->p.static_max_v_mmps;
  double dw = 1.875 * sim_v3_norm(e + 3) / c->p.static_max_w_radps;
  if (dv > d) d = dv;
  if (dw > d) d = dw;
  if (d < 0.05) d = 0.05;
  c->s_dur = d;
  c->s_t = 0;
}

int sim_ctrl_twist(sim_ctrl_t *c, const handeye_twist_t *t, int64_t now_us, char *why, size_t whylen)
{
  char reason[256] = "";
  int bad = he_validate_twist(t, reason, sizeof reason) != 0;
  if (!bad) bad = twist_mode_bad(c, t, reason, sizeof reason);
  if (bad) {
    if (why) snprintf(why, whylen, "%s", reason);
    sim_ctrl_reject(c);
    return SIM_TWIST_REJECTED;
  }
  if (t->mode == HANDEYE_TWIST_T_MODE_STATIC && c->accepted > 0 &&
      t->utime == c->last_twist_utime && t->seq == c->last_twist_seq) {
    c->duplicates++;
    if (why) snprintf(why, whylen, "copy of the static twist already accepted");
    return SIM_TWIST_DUPLICATE;
  }
  if (c->static_active && t->mode != HANDEYE_TWIST_T_MODE_STOP) {
    c->busy++;
    if (why) snprintf(why, whylen, "static move still running");
    return SIM_TWIST_BUSY;
  }
  c->accepted++;
  c->last_twist_us = now_us;
  c->last_twist_utime = t->utime;
  c->last_twist_seq = t->seq;
  c->mode = t->mode;
  if (t->mode == HANDEYE_TWIST_T_MODE_STOP) {
    go_to_rest(c, HANDEYE_ARM_STATE_T_STATE_IDLE);
    return SIM_TWIST_ACCEPTED;
  }
  /* clamp the command to the arm's Cartesian limits (direction kept) */
  double u[3], w[3];
  memcpy(u, t->v_mmps, sizeof u);
  memcpy(w, t->w_radps, sizeof w);
  double vn = sim_v3_norm(u), wn = sim_v3_norm(w);
  if (vn > c->p.max_v_mmps) sim_v3_scale(c->p.max_v_mmps / vn, u, u);
  if (wn > c->p.max_w_radps) sim_v3_scale(c->p.max_w_radps / wn, w, w);
  c->state = HANDEYE_ARM_STATE_T_STATE_MOVING;
  c->stopping = false;
  if (t->mode == HANDEYE_TWIST_T_MODE_DYNAMIC) start_dynamic(c, t, u, w);
  else start_static(c, t, u, w);
  return SIM_TWIST_ACCEPTED;
}

/* Scales dV (spatial) so that the TCP's velocity change and the rotation-rate change stay
 * within the acceleration limits over dt (the stop limits while stopping). */
static void limit_step(const sim_ctrl_t *c, const double p_tcp[3], double dV[6], double dt)
{
  double wxp[3], dv[3];
  sim_v3_cross(dV + 3, p_tcp, wxp);
  sim_v3_add(dV, wxp, dv);
  double s = 1, a = sim_v3_norm(dv), b = sim_v3_norm(dV + 3);
  double amax = (c->stopping ? c->p.stop_acc_v_mmps2 : c->p.acc_v_mmps2) * dt;
  double bmax = (c->stopping ? c->p.stop_acc_w_radps2 : c->p.acc_w_radps2) * dt;
  if (a > amax) s = amax / a;
  if (b > bmax && bmax / b < s) s = bmax / b;
  for (int i = 0; i < 6; i++) dV[i] *= s;
}

/* Stuck motors: nothing to command, nothing to wind up; a static move ends there. */
static void hold_frozen(sim_ctrl_t *c, const sim_tf_t *X, double qd[SIM_NJ])
{
  c->ref = *X;
  memset(c->V_cmd, 0, sizeof c->V_cmd);
  memset(c->qd_prev, 0, sizeof c->qd_prev);
  memset(qd, 0, sizeof(double) * SIM_NJ);
  if (c->static_active) {
    c->static_active = false;
    c->move_done = true;
  }
  c->state = HANDEYE_ARM_STATE_T_STATE_FROZEN;
}

/* Pose error e (ref - X) at the start of the period, with the reference never running away
 * from an arm that cannot follow: clamped to err_clamp_mm / err_clamp_rad, the reference moved
 * back to X + e. */
static void pose_error(sim_ctrl_t *c, const sim_tf_t *X, double e[6])
{
  sim_tf_error(&c->ref, X, e);
  double en = sim_v3_norm(e), er = sim_v3_norm(e + 3);
  if (en > c->p.err_clamp_mm || er > c->p.err_clamp_rad) {
    double s1 = en > c->p.err_clamp_mm ? c->p.err_clamp_mm / en : 1;
    double s2 = er > c->p.err_clamp_rad ? c->p.err_clamp_rad / er : 1;
    for (int i = 0; i < 3; i++) e[i] *= s1;
    for (int i = 3; i < 6; i++) e[i] *= s2;
    double Rd[9];
    he_so3_exp(Rd, e + 3);
    sim_m3_mul(Rd, X->R, c->ref.R);
    sim_v3_add(X->p, e, c->ref.p);
  }
  memcpy(c->e_last, e, sizeof(double) * 6);
}

/* A dynamic twist: the dead-man check, then the acceleration-limited step of V_cmd towards
 * V_des, the reference moved by the period's mean twist. */
static void advance_dynamic(sim_ctrl_t *c, int64_t now_us, double dt)
{
  if (c->deadman_armed && now_us - c->last_twist_us >= (int64_t)(c->p.deadman_s * 1e6)) {
    c->deadman_trips++;
    he_warn("dead-man: no valid twist for %.0f ms: stopping the arm",
            (now_us - c->last_twist_us) / 1e3);
    go_to_rest(c, HANDEYE_ARM_STATE_T_STATE_DEADMAN);
  }
  double dV[6], V_old[6];
  memcpy(V_old, c->V_cmd, sizeof V_old);
  for (int i = 0; i < 6; i++) dV[i] = c->V_des[i] - c->V_cmd[i];
  limit_step(c, c->ref.p, dV, dt);
  for (int i = 0; i < 6; i++) c->V_cmd[i] += dV[i];
  double V_mid[6];
  for (int i = 0; i < 6; i++) V_mid[i] = (V_old[i] + c->V_cmd[i]) / 2;
  sim_tf_t D;
  twist_displacement(V_mid, dt, &D);
  sim_tf_mul(&D, &c->ref, &c->ref);
}

/* Advances the reference over the period; V_ff, its mean velocity (TCP twist: v of the TCP, w),
 * is the feedforward, so a held joint-rate command lands the arm on it at the end of the
 * period. */
static void advance_ref(sim_ctrl_t *c, int64_t now_us, double dt, double V_ff[6])
{
  sim_tf_t prev = c->ref;
  if (c->static_active) {
    c->s_t += dt;
    static_pose(c, quintic(c->s_t / c->s_dur), &c->ref);
  } else {
    advance_dynamic(c, now_us, dt);
  }
  sim_tf_error(&c->ref, &prev, V_ff);
  for (int i = 0; i < 6; i++) V_ff[i] /= dt;
  if (c->static_active) {
    /* keep V_cmd (spatial) equal to what is executed, so an abort decelerates smoothly */
    double wxp[3];
    sim_v3_cross(V_ff + 3, c->ref.p, wxp);
    for (int i = 0; i < 3; i++) {
      c->V_cmd[i] = V_ff[i] - wxp[i];
      c->V_cmd[3 + i] = V_ff[3 + i];
    }
  }
}

/* A static move past its profile is done once settled within tolerance (error e), or at the
 * settle timeout. */
static void static_done_check(sim_ctrl_t *c, const double e[6])
{
  if (!c->static_active || c->s_t < c->s_dur) return;
  bool settled = sim_v3_norm(e) < c->p.done_tol_mm && sim_v3_norm(e + 3) < c->p.done_tol_rad;
  if (settled || c->s_t >= c->s_dur + c->p.settle_timeout_s) {
    if (!settled)
      he_warn("static move: not settled %.1f s after its profile (error %.3f mm, %.4f rad)",
              c->p.settle_timeout_s, sim_v3_norm(e), sim_v3_norm(e + 3));
    c->static_active = false;
    c->move_done = true;
    memset(c->V_cmd, 0, sizeof c->V_cmd);
  }
}

/* The joint limits on qd at encoder angles m: velocity (the whole vector scaled, direction
 * kept), braking to stop before each position limit, acceleration from the last command. */
static void limit_joints(sim_ctrl_t *c, const double m[SIM_NJ], double dt, double qd[SIM_NJ])
{
  const sim_arm_params_t *ap = c->arm;
  double s = 1;
  for (int i = 0; i < SIM_NJ; i++) {
    double r = fabs(qd[i]) / ap->vmax_radps[i];
    if (r > 1 && 1 / r < s) s = 1 / r;
  }
  for (int i = 0; i < SIM_NJ; i++) qd[i] *= s;
  for (int i = 0; i < SIM_NJ; i++) {
    double up = ap->qmax_rad[i] - LIMIT_MARGIN_RAD - m[i], dn = m[i] - ap->qmin_rad[i] - LIMIT_MARGIN_RAD;
    double vup = up > 0 ? sqrt(2 * ap->amax_radps2[i] * up) : 0;
    double vdn = dn > 0 ? sqrt(2 * ap->amax_radps2[i] * dn) : 0;
    if (up < 0) vup = 0;
    if (qd[i] > vup) qd[i] = vup;
    if (qd[i] < -vdn) qd[i] = -vdn;
  }
  for (int i = 0; i < SIM_NJ; i++) {
    double da = ap->amax_radps2[i] * dt, d = qd[i] - c->qd_prev[i];
    if (d > da) qd[i] = c->qd_prev[i] + da;
    if (d < -da) qd[i] = c->qd_prev[i] - da;
    c->qd_prev[i] = qd[i];
  }
}

void sim_ctrl_update(sim_ctrl_t *c, int64_t now_us, const double m[SIM_NJ], bool frozen,
                     double qd[SIM_NJ])
{
  double dt = 1.0 / c->p.rate_hz;
  sim_tf_t X;
  double J[36];
  sim_arm_fk(c->arm, m, &X, J, NULL);
  if (!c->have_ref) {
    c->ref = X;
    c->have_ref = true;
  }
  if (frozen) {
    hold_frozen(c, &X, qd);
    return;
  }
  if (c->state == HANDEYE_ARM_STATE_T_STATE_FROZEN) c->state = HANDEYE_ARM_STATE_T_STATE_IDLE;
  double e[6], V_ff[6];
  pose_error(c, &X, e);
  advance_ref(c, now_us, dt, V_ff);
  static_done_check(c, e);
  double V[6];
  for (int i = 0; i < 6; i++) V[i] = V_ff[i] + c->p.kp_per_s * e[i];
  if (sim_arm_dls(J, V, c->p.lambda_m, qd) != 0) memset(qd, 0, sizeof(double) * SIM_NJ);
  limit_joints(c, m, dt, qd);
  bool still = !c->static_active && sim_v3_norm(c->V_cmd) == 0 && sim_v3_norm(c->V_cmd + 3) == 0;
  if (c->state == HANDEYE_ARM_STATE_T_STATE_MOVING && still && !c->deadman_armed) {
    c->state = HANDEYE_ARM_STATE_T_STATE_IDLE;
  }
}
