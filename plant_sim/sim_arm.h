/* sim_arm.h — the simulated 6-DOF arm: product-of-exponentials kinematics (forward kinematics,
 * geometric Jacobian, a numeric inverse) and its ODE model (rigid links with masses, hinge
 * joints with velocity motors of limited torque, joint stops, gravity, optional backlash and a
 * "stuck motor" freeze).
 *
 * Frames and units: world W = robot base, mm and rad (ODE runs in metres inside this module).
 * Joint i (0-based) turns about axis[i] through point_mm[i], both given in W at q = 0. The tool
 * frame at q = 0 has the axes of W and its origin at tool0_mm; T_WT(q) = e^(xi_0 q_0) ...
 * e^(xi_5 q_5) T_WT(0). Link i is the body between joint i and joint i+1 (the last one carries
 * the gripper and the held object).
 *
 * Joint readings: the link angle q (the hinge angle, from the ODE bodies' rotations, unwrapped)
 * and the motor angle m (the encoder). They agree except inside the backlash band (and by at most
 * 0.002 rad when a motor saturates). */
#ifndef SIM_ARM_H
#define SIM_ARM_H
#include <stdbool.h>
#include <stdint.h>

#include "sim_math.h"

#define SIM_NJ 6

typedef struct {
  double axis[SIM_NJ][3];      /* joint axes at q = 0, W, unit (normalised at init) */
  double point_mm[SIM_NJ][3];  /* a point on each axis at q = 0, W, mm */
  double tool0_mm[3];          /* tool origin (TCP) at q = 0, W, mm; tool axes = W axes there */
  double mass_kg[SIM_NJ];      /* link masses (the last includes gripper and held object) */
  double fmax_nm[SIM_NJ];      /* motor torque limits, N m */
  double vmax_radps[SIM_NJ];   /* joint velocity limits, rad/s */
  double amax_radps2[SIM_NJ];  /* joint acceleration limits, rad/s^2 */
  double qmin_rad[SIM_NJ];     /* joint limits, rad */
  double qmax_rad[SIM_NJ];
  double home_rad[SIM_NJ];     /* start configuration, rad */
  double gravity_mmps2;        /* magnitude, along -z of W */
} sim_arm_params_t;

/* Forward kinematics: tool pose T_WT (mm) at q. Optional outputs may be NULL: J (6x6 row-major,
 * rows 0-2 the TCP's linear velocity in mm/s per rad/s, rows 3-5 the angular velocity, both W),
 * link_tf[i] = e^(xi_0 q_0) ... e^(xi_i q_i) (the motion of link i from its q = 0 pose). */
void sim_arm_fk(const sim_arm_params_t *p, const double q[SIM_NJ], sim_tf_t *T_WT, double J[36],
                sim_tf_t link_tf[SIM_NJ]);

/* Damped-least-squares inverse: qd = J^T (J J^T + lambda^2 I)^-1 V, with the linear rows
 * scaled to metres so lambda is in m. V: (v_mmps[3], w_radps[3]) of the TCP, W. Returns 0 or -1. */
int sim_arm_dls(const double J[36], const double V[6], double lambda, double qd[SIM_NJ]);

/* Pose error of a relative to b: e[0..2] = a.p - b.p (mm), e[3..5] = rotvec(a.R b.R^T) (rad), W. */
void sim_tf_error(const sim_tf_t *a, const sim_tf_t *b, double e[6]);

/* Numeric inverse kinematics from q_init: iterates DLS steps until the pose error is below
 * 1e-6 mm / 1e-9 rad or 200 iterations. Returns 0 when converged (q_out within the joint
 * limits), -1 otherwise (q_out holds the best found). */
int sim_arm_ik(const sim_arm_params_t *p, const sim_tf_t *T_goal, const double q_init[SIM_NJ],
               double q_out[SIM_NJ]);

/* The ODE model. Opaque; create builds it at p->home_rad. */
typedef struct sim_arm sim_arm_t;

/* Returns NULL on an invalid parameter set (a message is logged). Copies p. Owner destroys. */
sim_arm_t *sim_arm_create(const sim_arm_params_t *p);
void sim_arm_destroy(sim_arm_t *a);   /* NULL does nothing */
const sim_arm_params_t *sim_arm_params(const sim_arm_t *a);
/* The arm's ODE world (a dWorldID: metres, gravity set), for other bodies to share (sim_blocks):
 * they move in sim_arm_step's dWorldStep. Owned by the arm. ODE's handle type is declared, not
 * included, so that C++ may include this header inside extern "C". */
struct dxWorld;
struct dxWorld *sim_arm_world(const sim_arm_t *a);

/* Sets the commanded motor rates (rad/s), held until the next call; clamped to vmax. */
void sim_arm_command(sim_arm_t *a, const double qd_radps[SIM_NJ]);
/* Advances the physics by one fixed step dt_s (dWorldStep). */
void sim_arm_step(sim_arm_t *a, double dt_s);

/* Link angles (hinges, unwrapped) and rates. */
void sim_arm_link_q(const sim_arm_t *a, double q[SIM_NJ], double qd[SIM_NJ]);
/* Encoder (motor) angles and rates: what a real arm reports. */
void sim_arm_motor_q(const sim_arm_t *a, double m[SIM_NJ], double md[SIM_NJ]);
/* True tool pose from the ODE body of the last link (mm), and the TCP's velocity (mm/s, rad/s). */
void sim_arm_true_tool(const sim_arm_t *a, sim_tf_t *T_WT, double v_mmps[3], double w_radps[3]);
/* Pose of ODE body i (mm), and the pose that FK predicts for it from the link angles. */
void sim_arm_body_pose(const sim_arm_t *a, int i, sim_tf_t *ode, sim_tf_t *fk);

/* Backlash band width (rad, >= 0), and the stuck-motor fault. */
void sim_arm_set_backlash(sim_arm_t *a, double band_rad);
void sim_arm_set_frozen(sim_arm_t *a, bool frozen);
bool sim_arm_frozen(const sim_arm_t *a);
#endif
