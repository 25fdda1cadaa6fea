/* dmn_secondary.h — a secondary task in the running skill's free directions: the tool's
 * orientation held at what it was when the step's skill started. The position and hold skills
 * leave every rotation about their point free, alignment the rotation about and the
 * translation along its axis; the orientation error's correction is projected onto the null
 * space of the skill's Jacobian (dmn_skill_null_project, the projection operator (I - J^+ J) of
 * ViSP's secondary task), so it leaves the skill's error rate unchanged to first order (pose
 * and gamma use all six directions: nothing is added).
 *
 * The orientation is the arm's own report (ARM_STATE tool_q), never the simulator's truth.
 * dmn_secondary_t is caller-owned, fixed-size; nothing allocates. */
#ifndef DMN_SECONDARY_H
#define DMN_SECONDARY_H
#include <stdbool.h>

#include "dmn_features.h"
#include "dmn_skill.h"

typedef struct {
  bool latched;                  /* R_ref holds the orientation at the start */
  double R_ref[9];               /* tool -> W at the start, row-major */
  double drift_rad;              /* angle between the tool's orientation and R_ref, last cycle */
  double w_radps[3];             /* the projected secondary rotation added last cycle, W */
} dmn_secondary_t;

/* Forgets the reference: the next dmn_secondary_apply latches the arm's orientation then
 * (call when a step's skill starts). */
void dmn_secondary_reset(dmn_secondary_t *s);

/* The orientation hold of one cycle: with gain k_orient (1/s, > 0; 0 = off: nothing is done)
 * the rotation w2 = k_orient log(R_ref R^T) (W, rad/s) that turns the tool's orientation R
 * (arm->tool_q) back to R_ref, about the skill's twist centre, projected onto the skill's null
 * space and added to v (mm/s, of that centre) and w (rad/s), W. Without a valid arm state (or a
 * quaternion far from unit length), or before the skill's first good cycle, nothing is added.
 * Returns true when a correction was added. */
bool dmn_secondary_apply(dmn_secondary_t *s, const dmn_skill_t *sk, const dmn_arm_t *arm,
                         double k_orient, double v[3], double w[3]);

#endif
