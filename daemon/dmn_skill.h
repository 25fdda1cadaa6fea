/* dmn_skill.h — the daemon's side of a skill: gathers the features that play the roles of a
 * step, converts them to unit-focal values with the nominal cameras (Appendix A) and runs the
 * libvs estimators, error term, Jacobian and regulator. All the math is libvs's (vs.h).
 *
 * dmn_skill_t is caller-owned, fixed-size; nothing here allocates after dmn_skill_init. */
#ifndef DMN_SKILL_H
#define DMN_SKILL_H
#include <stdbool.h>
#include <stdint.h>

#include "dmn_features.h"
#include "dmn_task.h"
#include "he/camera_cfg.h"

#define DMN_MAX_ERROR 8
#define DMN_MAX_POINTS 8
#define DMN_MAX_LINES 4

typedef struct {
  int nerror;
  double error[DMN_MAX_ERROR];       /* unit focal */
  double error_norm;
  double error_px;                   /* largest component of the consistent error J J+ e,
                                        x the focal length of its camera, px: what
                                        convergence is judged on */
  double residual_px;                /* largest component of e - J J+ e, px (position, hold:
                                        the part of the stereo error no motion removes) */
  double cond_j, sigma_min;
  double v_mmps[3], w_radps[3], a_mm[3];   /* regulator output before clamping, W */
  bool compensated;                  /* v, w act on the predicted error (dq given) */
  double predicted_px;               /* largest component of the predicted error e + J dq, px
                                        (0 unless compensated) */
  int npoints;
  const char *point_names[DMN_MAX_POINTS];
  double points_mm[DMN_MAX_POINTS][3];
  int nlines;
  const char *line_names[DMN_MAX_LINES];
  double line_dirs[DMN_MAX_LINES][3];
  int rows;                          /* error rows of the skill */
  int kind;                          /* vs_skill_kind_t of the skill (-1 none) */
  double J[DMN_MAX_ERROR * 6];       /* its Jacobian, rows x 6 row-major, columns about a_mm
                                        (vs_skill_step's J_opt) */
  unsigned rows_valid;               /* bit j: row j observed and used (vs_skill_out_t) */
  bool degraded;                     /* some rows missing: the skill runs on the others */
  char missing[200];                 /* role features lost, "NAME@camK" blank-separated */
  int16_t fault;                     /* status_t.FAULT_* or FAULT_NONE; LOST_FEATURE: no row
                                        can be observed (or, at start, a feature is not seen
                                        in both cameras): wait for the tracker */
  char why[160];                     /* reason when fault != NONE */
} dmn_skill_out_t;

typedef struct dmn_skill dmn_skill_t;

/* Creates a skill runner for the nominal cameras: the runner and its six libvs skill objects
 * are allocated here, once, never in a cycle. Returns NULL on a bad camera model or no memory
 * (why filled). dmn_skill_destroy frees it all; NULL does nothing. */
dmn_skill_t *dmn_skill_create(const he_camera_cfg_t cam[2], double k3, double k4, double z_max,
                              char *why, size_t whylen);
void dmn_skill_destroy(dmn_skill_t *sk);

/* Replaces the nominal cameras (a new calibration): every skill's estimates start again from
 * the next cycle (vs_skill_set_rig). Returns 0, or -1 with why (the old cameras stay). */
int dmn_skill_set_cameras(dmn_skill_t *sk, const he_camera_cfg_t cam[2], char *why,
                          size_t whylen);

/* Starts step st on the current features: resolves the role names (unknown name, wrong kind
 * are refused), initialises the estimators (eq. 16, 18: every role feature must be seen in
 * both cameras, else FAULT_LOST_FEATURE: the caller waits), resets the integrator and checks
 * the Jacobian at the start (singular or cond above cond_max is refused).
 * k1, k2, kd: effective gains; lost_gain: their scale while rows are missing. dt_s: the
 * control period (the static granularity in static mode). Returns 0, or a status_t.FAULT_*
 * code (> 0) with a reason in why. */
int dmn_skill_start(dmn_skill_t *sk, const dmn_step_t *st, const dmn_features_t *fs,
                    double k1, double k2, double kd, double lost_gain, double dt_s,
                    double cond_max, double sigma_min, char *why, size_t whylen);

/* One control cycle on the current features: estimation update (eq. 17, 21) with the
 * feed-forward of the last commanded twist, error, Jacobian, diagnostics, regulator. A role
 * feature lost in one camera takes its rows out (out->degraded, out->missing): the skill
 * runs on the rows left; none left is FAULT_LOST_FEATURE.
 * dq_W0_opt (6, or NULL = no delay compensation): the tool's motion commanded between the
 * capture of fs and the moment this cycle's twist takes effect, (displacement of the point at
 * the W origin, mm; rotation vector, rad), W; with it the proportional term acts on the
 * predicted error e + J dq (vs_skill_predict: the same J, about the twist's centre), the
 * integral and derivative terms on the measured e; error, error_px and convergence stay the
 * measured ones. cond_max, sigma_min: the bounds in force (config). Fills out; out->fault != 0
 * means the twist must be zero. */
void dmn_skill_cycle(dmn_skill_t *sk, const dmn_features_t *fs, const double last_v_mmps[3],
                     const double last_w_radps[3], const double dq_W0_opt[6], double cond_max,
                     double sigma_min, dmn_skill_out_t *out);

/* The adaptive gain schedule of the steps started from now on (vs_gain_adaptive): k1_adaptive
 * = (l0, linf in 1/s, slope in 1/s per px), the proportional gain lambda(x) of the error norm x
 * in px of the nominal cameras (|e| unit focal x their mean focal length): l0 at x = 0,
 * tending to linf, |lambda'(0)| = slope. It replaces the k1 of dmn_skill_start; slope 0 = the
 * fixed k1. The values must be in range (l0, linf > 0 when slope > 0), or the start is refused
 * by libvs (BAD_REQUEST). */
void dmn_skill_set_schedule(dmn_skill_t *sk, const double k1_adaptive[3]);

/* The secondary motion q2 = (u; w) (about the running skill's twist centre a, out->a_mm of the
 * last cycle; mm/s, rad/s, W) projected onto the null space of the last good cycle's Jacobian,
 * q = (I - J^+ J) q2 (vs_null_project): a motion the skill's error does not see, to first
 * order. Returns 0, or -1 (q zero) when no cycle since the start produced a Jacobian. */
int dmn_skill_null_project(const dmn_skill_t *sk, const double q2[6], double q[6]);

/* Clears the integrator of the running skill (at the end of a setpoint ramp, so that what it
 * wound up while tracking the moving setpoint does not overshoot the station). */
void dmn_skill_reset_integrator(dmn_skill_t *sk);

/* Appendix B: an open-loop displacement (translation t_mm and rotation vector r_rad about a_mm,
 * W) that places the tool near the goal of the pose skill started last. Returns 0, or a
 * FAULT_* code with a reason. */
int dmn_skill_approach(dmn_skill_t *sk, const dmn_features_t *fs, double t_mm[3],
                       double r_rad[3], double a_mm[3], char *why, size_t whylen);

#endif
