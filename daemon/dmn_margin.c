#include "dmn_margin.h"

#include <math.h>
#include <string.h>

#include "he/geom.h"

void dmn_margin_start(dmn_margin_t *mg, int kind, int window)
{
  vs_margin_params_t p;
  vs_margin_params_default(&p);
  p.window = window;
  mg->on = vs_margin_init(&mg->est, (vs_skill_kind_t)kind, 0, &p) == 0;
  mg->have_prev = false;
  mg->valid = false;
  mg->min_margin = 1;
  memset(&mg->out, 0, sizeof mg->out);
}

void dmn_margin_stop(dmn_margin_t *mg)
{
  mg->on = false;
  mg->have_prev = false;
  mg->valid = false;
}

void dmn_margin_on_arm(dmn_margin_t *mg, const handeye_arm_state_t *m)
{
  dmn_arm_pose_t *a = &mg->arm[mg->next_arm];
  a->utime = m->utime;
  memcpy(a->p_mm, m->tool_p_mm, sizeof a->p_mm);
  he_quat_to_R(a->R, m->tool_q);
  mg->next_arm = (mg->next_arm + 1) % DMN_MARGIN_ARM_RING;
  if (mg->n_arm < DMN_MARGIN_ARM_RING) mg->n_arm++;
}

/* The tool pose at utime, interpolated between the two readings around it (the rotation along
 * the geodesic). False when utime is outside the readings held. */
static bool pose_at(const dmn_margin_t *mg, int64_t utime, double p[3], double R[9])
{
  int first = (mg->next_arm - mg->n_arm + DMN_MARGIN_ARM_RING) % DMN_MARGIN_ARM_RING;
  for (int i = 0; i + 1 < mg->n_arm; i++) {
    const dmn_arm_pose_t *a = &mg->arm[(first + i) % DMN_MARGIN_ARM_RING];
    const dmn_arm_pose_t *b = &mg->arm[(first + i + 1) % DMN_MARGIN_ARM_RING];
    if (!(a->utime <= utime && utime <= b->utime) || b->utime <= a->utime) continue;
    double t = (double)(utime - a->utime) / (double)(b->utime - a->utime);
    double Rab[9], w[3], Rt[9];
    /* b = exp(w) a: w = log(R_b R_a^T) */
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++)
        Rab[3 * r + c] = b->R[3 * r] * a->R[3 * c] + b->R[3 * r + 1] * a->R[3 * c + 1] +
                         b->R[3 * r + 2] * a->R[3 * c + 2];
    he_so3_log(w, Rab);
    for (int k = 0; k < 3; k++) w[k] *= t;
    he_so3_exp(Rt, w);
    for (int r = 0; r < 3; r++) {
      p[r] = a->p_mm[r] + t * (b->p_mm[r] - a->p_mm[r]);
      for (int c = 0; c < 3; c++)
        R[3 * r + c] = Rt[3 * r] * a->R[c] + Rt[3 * r + 1] * a->R[3 + c] + Rt[3 * r + 2] * a->R[6 + c];
    }
    return true;
  }
  return false;
}

/* The tool's measured motion from t0 to t1 about the point a: (displacement of a, rotation
 * vector), W. False without arm poses at both times. */
static bool motion(const dmn_margin_t *mg, int64_t t0, int64_t t1, const double a[3],
                   double dq[6])
{
  double p0[3], R0[9], p1[3], R1[9], R10[9];
  if (!pose_at(mg, t0, p0, R0) || !pose_at(mg, t1, p1, R1)) return false;
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      R10[3 * r + c] = R1[3 * r] * R0[3 * c] + R1[3 * r + 1] * R0[3 * c + 1] +
                       R1[3 * r + 2] * R0[3 * c + 2];
  double *w = dq + 3;
  he_so3_log(w, R10);
  /* a point X on the tool: X1 = R10 (X0 - p0) + p1; for X0 = a, to first order in w */
  double d[3] = {a[0] - p0[0], a[1] - p0[1], a[2] - p0[2]};
  double Rd[3];
  for (int r = 0; r < 3; r++) Rd[r] = R10[3 * r] * d[0] + R10[3 * r + 1] * d[1] + R10[3 * r + 2] * d[2];
  for (int k = 0; k < 3; k++) dq[k] = p1[k] + Rd[k] - a[k];
  return true;
}

static void hold_sample(dmn_margin_t *mg, const dmn_skill_out_t *sk, int64_t image_utime)
{
  mg->have_prev = true;
  mg->prev_utime = image_utime;
  mg->rows = sk->rows;
  mg->prev_valid = sk->rows_valid;
  memcpy(mg->prev_e, sk->error, sizeof mg->prev_e);
  memcpy(mg->prev_J, sk->J, sizeof mg->prev_J);
  memcpy(mg->prev_a, sk->a_mm, sizeof mg->prev_a);
}

void dmn_margin_cycle(dmn_margin_t *mg, const dmn_skill_out_t *sk, int64_t image_utime,
                      bool sampling, int min_samples, int window)
{
  if (!mg->on || sk->kind != mg->est.kind) dmn_margin_start(mg, sk->kind, window);
  if (!mg->on) return;
  if (!sampling || sk->kind != mg->est.kind) {
    mg->have_prev = false;
    return;
  }
  if (mg->have_prev && image_utime > mg->prev_utime && sk->rows == mg->rows) {
    double dq[6], de[DMN_MAX_ERROR];
    if (motion(mg, mg->prev_utime, image_utime, mg->prev_a, dq)) {
      for (int j = 0; j < sk->rows; j++) de[j] = sk->error[j] - mg->prev_e[j];
      vs_margin_add(&mg->est, mg->prev_J, de, sk->rows, mg->prev_valid & sk->rows_valid, dq);
    }
  }
  if (!mg->have_prev || image_utime > mg->prev_utime) hold_sample(mg, sk, image_utime);
  if (vs_margin_estimate(&mg->out, &mg->est) == 0 && mg->out.samples >= min_samples) {
    mg->valid = true;
    if (mg->out.margin < mg->min_margin) mg->min_margin = mg->out.margin;
  } else {
    mg->valid = false;
  }
}

double dmn_margin_scale(const dmn_margin_t *mg, double slow)
{
  if (!mg->on || !mg->valid || !(slow > 0) || mg->out.margin >= slow) return 1.0;
  return mg->out.margin > 0 ? mg->out.margin / slow : 0.0;
}

double dmn_margin_value(const dmn_margin_t *mg)
{
  return mg->on && mg->valid ? mg->out.margin : 1.0;
}

int dmn_margin_camera(const dmn_margin_t *mg)
{
  return mg->on && mg->valid ? mg->out.camera : -1;
}
