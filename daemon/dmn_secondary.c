#include "dmn_secondary.h"

#include <math.h>
#include <string.h>

#include "he/geom.h"

void dmn_secondary_reset(dmn_secondary_t *s)
{
  memset(s, 0, sizeof *s);
}

/* The arm's orientation as a rotation; false for a quaternion that is not a rotation. */
static bool arm_rotation(double R[9], const dmn_arm_t *arm)
{
  const double *q = arm->tool_q;
  double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!arm->valid || !isfinite(n) || fabs(n - 1.0) > 1e-3) return false;
  he_quat_to_R(R, q);
  return true;
}

bool dmn_secondary_apply(dmn_secondary_t *s, const dmn_skill_t *sk, const dmn_arm_t *arm,
                         double k_orient, double v[3], double w[3])
{
  double R[9];
  memset(s->w_radps, 0, sizeof s->w_radps);
  if (!(k_orient > 0) || !arm_rotation(R, arm)) return false;
  if (!s->latched) {
    memcpy(s->R_ref, R, sizeof s->R_ref);
    s->latched = true;
  }
  /* R_ref R^T: the rotation (W) from where the tool is to where it was */
  double E[9], r[3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      E[i * 3 + j] = s->R_ref[i * 3] * R[j * 3] + s->R_ref[i * 3 + 1] * R[j * 3 + 1] +
                     s->R_ref[i * 3 + 2] * R[j * 3 + 2];
  he_so3_log(r, E);
  s->drift_rad = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  double q2[6] = {0, 0, 0, k_orient * r[0], k_orient * r[1], k_orient * r[2]}, q[6];
  if (dmn_skill_null_project(sk, q2, q) != 0) return false;
  for (int k = 0; k < 3; k++) {
    v[k] += q[k];
    w[k] += q[3 + k];
    s->w_radps[k] = q[3 + k];
  }
  return true;
}
