#include "sim_arm.h"

#include <ode/ode.h>
#include <stdlib.h>

#include "he/log.h"
#include "sim_ode.h"

#define MM 1e-3          /* mm -> m */
#define BACKLASH_SLACK 0.002   /* rad the motor may lead the link beyond the band */

struct sim_arm {
  sim_arm_params_t p;
  dWorldID world;
  dBodyID body[SIM_NJ];
  dJointID joint[SIM_NJ];
  sim_tf_t body0[SIM_NJ];    /* body poses at q = 0, mm (R = I: bodies are built axis-aligned) */
  double tcp_in_last[3];     /* TCP in the last body's frame, mm */
  double raw_prev[SIM_NJ];   /* last hinge angle read (wraps at +-pi) */
  double rel0[SIM_NJ][9];    /* parent^T child rotation at build */
  double axis_p[SIM_NJ][3];  /* hinge axis in the parent body's frame */
  double q_acc[SIM_NJ];      /* unwrapped hinge motion since build */
  double m[SIM_NJ];          /* motor angles, rad */
  double u[SIM_NJ];          /* commanded motor rates, rad/s */
  double md[SIM_NJ];
  double backlash;
  bool frozen;
};

static void joint_exp(const double axis[3], const double point[3], double q, sim_tf_t *T)
{
  double w[3] = {axis[0] * q, axis[1] * q, axis[2] * q};
  he_so3_exp(T->R, w);
  double Rr[3];
  sim_m3_mulv(T->R, point, Rr);
  sim_v3_sub(point, Rr, T->p);   /* p = (I - R) r */
}

void sim_arm_fk(const sim_arm_params_t *p, const double q[SIM_NJ], sim_tf_t *T_WT, double J[36],
                sim_tf_t link_tf[SIM_NJ])
{
  sim_tf_t G, E;
  double w[SIM_NJ][3], r[SIM_NJ][3];
  sim_tf_identity(&G);
  for (int i = 0; i < SIM_NJ; i++) {
    /* joint i's axis and point move with everything before it */
    sim_m3_mulv(G.R, p->axis[i], w[i]);
    sim_tf_apply(&G, p->point_mm[i], r[i]);
    joint_exp(p->axis[i], p->point_mm[i], q[i], &E);
    sim_tf_mul(&G, &E, &G);
    if (link_tf) link_tf[i] = G;
  }
  sim_tf_t M;
  sim_m3_identity(M.R);
  memcpy(M.p, p->tool0_mm, sizeof M.p);
  sim_tf_t T;
  sim_tf_mul(&G, &M, &T);
  if (T_WT) *T_WT = T;
  if (J) {
    for (int i = 0; i < SIM_NJ; i++) {
      double d[3], v[3];
      sim_v3_sub(T.p, r[i], d);
      sim_v3_cross(w[i], d, v);
      for (int k = 0; k < 3; k++) {
        J[k * 6 + i] = v[k];
        J[(k + 3) * 6 + i] = w[i][k];
      }
    }
  }
}

int sim_arm_dls(const double J[36], const double V[6], double lambda, double qd[SIM_NJ])
{
  double Js[36], A[36], b[6], x[6];
  for (int r = 0; r < 6; r++)
    for (int c = 0; c < 6; c++) Js[r * 6 + c] = J[r * 6 + c] * (r < 3 ? MM : 1.0);
  for (int r = 0; r < 6; r++) b[r] = V[r] * (r < 3 ? MM : 1.0);
  for (int r = 0; r < 6; r++)
    for (int c = 0; c < 6; c++) {
      double s = 0;
      for (int k = 0; k < 6; k++) s += Js[r * 6 + k] * Js[c * 6 + k];
      A[r * 6 + c] = s + (r == c ? lambda * lambda : 0);
    }
  if (sim_solve(A, b, 6, x) != 0) return -1;
  for (int c = 0; c < 6; c++) {
    double s = 0;
    for (int r = 0; r < 6; r++) s += Js[r * 6 + c] * x[r];
    qd[c] = s;
  }
  return 0;
}

void sim_tf_error(const sim_tf_t *a, const sim_tf_t *b, double e[6])
{
  sim_v3_sub(a->p, b->p, e);
  double dR[9];
  sim_m3_mul_bt(a->R, b->R, dR);
  he_so3_log(e + 3, dR);
}

int sim_arm_ik(const sim_arm_params_t *p, const sim_tf_t *T_goal, const double q_init[SIM_NJ],
               double q_out[SIM_NJ])
{
  double q[SIM_NJ];
  memcpy(q, q_init, sizeof q);
  for (int it = 0; it < 200; it++) {
    sim_tf_t T;
    double J[36], e[6], dq[SIM_NJ];
    sim_arm_fk(p, q, &T, J, NULL);
    sim_tf_error(T_goal, &T, e);
    if (sim_v3_norm(e) < 1e-6 && sim_v3_norm(e + 3) < 1e-9) {
      memcpy(q_out, q, sizeof q);
      for (int i = 0; i < SIM_NJ; i++)
        if (q[i] < p->qmin_rad[i] || q[i] > p->qmax_rad[i]) return -1;
      return 0;
    }
    if (sim_arm_dls(J, e, 1e-4, dq) != 0) break;
    for (int i = 0; i < SIM_NJ; i++) q[i] += dq[i];
  }
  memcpy(q_out, q, sizeof q);
  return -1;
}

/* ---- ODE model ---- */

static int ode_users;

static bool params_ok(sim_arm_params_t *p)
{
  for (int i = 0; i < SIM_NJ; i++) {
    double n = sim_v3_norm(p->axis[i]);
    if (!(n > 1e-9)) {
      he_error("arm: joint %d axis is zero", i + 1);
      return false;
    }
    sim_v3_scale(1 / n, p->axis[i], p->axis[i]);
    if (!(p->mass_kg[i] > 0) || !(p->fmax_nm[i] > 0) || !(p->vmax_radps[i] > 0) ||
        !(p->amax_radps2[i] > 0)) {
      he_error("arm: joint %d needs positive mass, torque, velocity and acceleration limits", i + 1);
      return false;
    }
    if (!(p->qmin_rad[i] < p->qmax_rad[i]) || p->home_rad[i] < p->qmin_rad[i] ||
        p->home_rad[i] > p->qmax_rad[i]) {
      he_error("arm: joint %d: home %.1f deg is outside its limits [%.1f, %.1f] deg", i + 1,
               p->home_rad[i] * 180 / M_PI, p->qmin_rad[i] * 180 / M_PI, p->qmax_rad[i] * 180 / M_PI);
      return false;
    }
  }
  return true;
}

sim_arm_t *sim_arm_create(const sim_arm_params_t *params)
{
  sim_arm_t *a = calloc(1, sizeof *a);
  if (!a) return NULL;
  a->p = *params;
  if (!params_ok(&a->p)) {
    free(a);
    return NULL;
  }
  const sim_arm_params_t *p = &a->p;
  if (ode_users++ == 0) dInitODE2(0);
  a->world = dWorldCreate();
  dWorldSetGravity(a->world, 0, 0, -p->gravity_mmps2 * MM);
  dWorldSetERP(a->world, 0.2);
  dWorldSetCFM(a->world, 1e-10);

  /* body i sits at the middle of its link at q = 0 (joint i to joint i+1, the last to the TCP) */
  for (int i = 0; i < SIM_NJ; i++) {
    const double *from = p->point_mm[i];
    const double *to = i + 1 < SIM_NJ ? p->point_mm[i + 1] : p->tool0_mm;
    sim_tf_identity(&a->body0[i]);
    for (int k = 0; k < 3; k++) a->body0[i].p[k] = (from[k] + to[k]) / 2;
  }
  sim_tf_t link_tf[SIM_NJ], T;
  sim_arm_fk(p, p->home_rad, &T, NULL, link_tf);
  for (int i = 0; i < SIM_NJ; i++) {
    a->body[i] = dBodyCreate(a->world);
    dMass mass;
    const double *to = i + 1 < SIM_NJ ? p->point_mm[i + 1] : p->tool0_mm;
    double len[3];
    sim_v3_sub(to, p->point_mm[i], len);
    double rad = sim_v3_norm(len) / 2 * MM;
    if (rad < 0.03) rad = 0.03;
    dMassSetSphereTotal(&mass, p->mass_kg[i], rad);
    dBodySetMass(a->body[i], &mass);
    sim_tf_t B;
    sim_tf_mul(&link_tf[i], &a->body0[i], &B);
    sim_ode_body_set_pose(a->body[i], &B);
  }
  for (int k = 0; k < 3; k++) a->tcp_in_last[k] = p->tool0_mm[k] - a->body0[SIM_NJ - 1].p[k];

  for (int i = 0; i < SIM_NJ; i++) {
    /* joint i's axis and point at the home pose move with links before it */
    sim_tf_t G;
    if (i == 0) sim_tf_identity(&G); else G = link_tf[i - 1];
    double w[3], r[3];
    sim_m3_mulv(G.R, p->axis[i], w);
    sim_tf_apply(&G, p->point_mm[i], r);
    a->joint[i] = dJointCreateHinge(a->world, 0);
    /* (child, parent): the hinge angle then reads +q */
    dJointAttach(a->joint[i], a->body[i], i ? a->body[i - 1] : 0);
    dJointSetHingeAnchor(a->joint[i], r[0] * MM, r[1] * MM, r[2] * MM);
    dJointSetHingeAxis(a->joint[i], w[0], w[1], w[2]);
    double lo = p->qmin_rad[i] - p->home_rad[i], hi = p->qmax_rad[i] - p->home_rad[i];
    /* ODE's stops work only within (-pi, pi) of the build pose; a wider range is held by the
     * drive alone (sim_arm_step), as is every range in any case */
    const double lim = M_PI - 0.01;
    if (lo > -lim && hi < lim) {   /* a one-sided stop would catch the angle's wrap */
      dJointSetHingeParam(a->joint[i], dParamLoStop, lo);
      dJointSetHingeParam(a->joint[i], dParamHiStop, hi);
    }
    dJointSetHingeParam(a->joint[i], dParamBounce, 0);
    dJointSetHingeParam(a->joint[i], dParamFMax, p->fmax_nm[i]);
    dJointSetHingeParam(a->joint[i], dParamVel, 0);
    a->m[i] = p->home_rad[i];
    /* reference for hinge_angle */
    sim_tf_t C, P;
    sim_ode_body_pose(a->body[i], &C);
    if (i) sim_ode_body_pose(a->body[i - 1], &P);
    else sim_tf_identity(&P);
    double Pt[9];
    for (int r2 = 0; r2 < 3; r2++)
      for (int c2 = 0; c2 < 3; c2++) Pt[3 * r2 + c2] = P.R[3 * c2 + r2];
    sim_m3_mul(Pt, C.R, a->rel0[i]);
    sim_m3_mulv(Pt, w, a->axis_p[i]);
  }
  return a;
}

/* The hinge angle from the two bodies' rotations (same as dJointGetHingeAngle, kept independent
 * of ODE's wrap handling). */
static double hinge_angle(const sim_arm_t *a, int i)
{
  sim_tf_t C, P;
  sim_ode_body_pose(a->body[i], &C);
  if (i) sim_ode_body_pose(a->body[i - 1], &P);
  else sim_m3_identity(P.R);
  double rel[9], D[9];
  double Pt[9];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) Pt[3 * r + c] = P.R[3 * c + r];
  sim_m3_mul(Pt, C.R, rel);
  sim_m3_mul_bt(rel, a->rel0[i], D);   /* rotation since build, in the parent's frame */
  const double *w = a->axis_p[i];
  double sn = 0.5 * ((D[7] - D[5]) * w[0] + (D[2] - D[6]) * w[1] + (D[3] - D[1]) * w[2]);
  double cs = 0.5 * (D[0] + D[4] + D[8] - 1);
  return atan2(sn, cs);
}

void sim_arm_destroy(sim_arm_t *a)
{
  if (!a) return;
  dWorldDestroy(a->world);
  if (--ode_users == 0) dCloseODE();
  free(a);
}

const sim_arm_params_t *sim_arm_params(const sim_arm_t *a) { return &a->p; }
struct dxWorld *sim_arm_world(const sim_arm_t *a) { return a->world; }

void sim_arm_command(sim_arm_t *a, const double qd[SIM_NJ])
{
  for (int i = 0; i < SIM_NJ; i++) {
    double v = isfinite(qd[i]) ? qd[i] : 0, vm = a->p.vmax_radps[i];
    a->u[i] = v > vm ? vm : (v < -vm ? -vm : v);
  }
}

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

void sim_arm_link_q(const sim_arm_t *a, double q[SIM_NJ], double qd[SIM_NJ])
{
  for (int i = 0; i < SIM_NJ; i++) {
    if (q) q[i] = a->p.home_rad[i] + a->q_acc[i];
    if (qd) qd[i] = dJointGetHingeAngleRate(a->joint[i]);
  }
}

void sim_arm_motor_q(const sim_arm_t *a, double m[SIM_NJ], double md[SIM_NJ])
{
  for (int i = 0; i < SIM_NJ; i++) {
    if (m) m[i] = a->m[i];
    if (md) md[i] = a->md[i];
  }
}

void sim_arm_step(sim_arm_t *a, double dt)
{
  double q[SIM_NJ];
  sim_arm_link_q(a, q, NULL);
  for (int i = 0; i < SIM_NJ; i++) {
    double u = a->frozen ? 0 : a->u[i];
    a->m[i] += u * dt;
    /* the link goes where the motor pushes it: inside the band it stays (friction holds it) */
    double h = a->backlash / 2;
    double target = clampd(q[i], a->m[i] - h, a->m[i] + h);
    double v = (target - q[i]) / dt, vcap = 2 * a->p.vmax_radps[i];
    /* the drive never pushes a joint further past its limits */
    if (q[i] >= a->p.qmax_rad[i] && v > 0) v = 0;
    if (q[i] <= a->p.qmin_rad[i] && v < 0) v = 0;
    dJointSetHingeParam(a->joint[i], dParamVel, clampd(v, -vcap, vcap));
  }
  dWorldStep(a->world, dt);
  for (int i = 0; i < SIM_NJ; i++) {
    double raw = hinge_angle(a, i);
    double d = raw - a->raw_prev[i];
    while (d > M_PI) d -= 2 * M_PI;
    while (d < -M_PI) d += 2 * M_PI;
    a->q_acc[i] += d;
    a->raw_prev[i] = raw;
    /* a motor cannot run away from a link that does not follow (torque saturation, a stop) */
    double ql = a->p.home_rad[i] + a->q_acc[i], h = a->backlash / 2 + BACKLASH_SLACK;
    double m_prev = a->m[i] - (a->frozen ? 0 : a->u[i]) * dt;
    a->m[i] = clampd(a->m[i], ql - h, ql + h);
    a->md[i] = (a->m[i] - m_prev) / dt;
  }
}

void sim_arm_true_tool(const sim_arm_t *a, sim_tf_t *T_WT, double v_mmps[3], double w_radps[3])
{
  sim_tf_t B;
  dBodyID b = a->body[SIM_NJ - 1];
  sim_ode_body_pose(b, &B);
  /* the body's axes were W's at q = 0, like the tool's */
  memcpy(T_WT->R, B.R, sizeof B.R);
  sim_tf_apply(&B, a->tcp_in_last, T_WT->p);
  if (v_mmps) {
    dVector3 v;
    dBodyGetPointVel(b, T_WT->p[0] * MM, T_WT->p[1] * MM, T_WT->p[2] * MM, v);
    for (int k = 0; k < 3; k++) v_mmps[k] = v[k] / MM;
  }
  if (w_radps) {
    const dReal *w = dBodyGetAngularVel(b);
    for (int k = 0; k < 3; k++) w_radps[k] = w[k];
  }
}

void sim_arm_body_pose(const sim_arm_t *a, int i, sim_tf_t *ode, sim_tf_t *fk)
{
  if (ode) sim_ode_body_pose(a->body[i], ode);
  if (fk) {
    double q[SIM_NJ];
    sim_tf_t link_tf[SIM_NJ];
    sim_arm_link_q(a, q, NULL);
    sim_arm_fk(&a->p, q, NULL, NULL, link_tf);
    sim_tf_mul(&link_tf[i], &a->body0[i], fk);
  }
}

void sim_arm_set_backlash(sim_arm_t *a, double band_rad) { a->backlash = band_rad > 0 ? band_rad : 0; }
void sim_arm_set_frozen(sim_arm_t *a, bool frozen) { a->frozen = frozen; }
bool sim_arm_frozen(const sim_arm_t *a) { return a->frozen; }
