/* vs.h — libvs, the hand-eye skill math of Hager 1994 ("Six DOF Visual Control of Relative
 * Position", equation numbers below are the report's). This header is the whole contract.
 *
 * Conventions (everywhere, unless a comment says otherwise):
 * - Units: mm, rad, s. World frame W = robot base. Image values are UNIT-FOCAL metric
 *   (Appendix A): a point is (u, v) with the homogeneous p = (u, v, 1); a line is l = (nx, ny, d)
 *   with nx^2 + ny^2 = 1 and p . l = 0 for every point p on it (p . l is then the signed
 *   distance of p from the line). Pixels appear only in the vs_camera_pixel_* functions.
 * - Camera i: centre c (W, mm) and rotation R (row-major 3x3, rows x_i = image right,
 *   y_i = image down, z_i = optical axis, all in W): P' = R (P - c), eq. 1 (he/camera_cfg.h's
 *   R_WC is exactly this R).
 * - Lines in space: (Ld; Lv), Ld a point on the line (W, mm), Lv a unit direction (W).
 *   Line projection (eq. 2-3): L' = R (Lv x (Ld - c)), l = L' / |L'_xy|.
 * - Twist q = (u; w): u = velocity of the point a (W, mm/s), w = angular velocity (W, rad/s),
 *   so a point X attached to the tool moves as dX/dt = u + w x (X - a) (eq. 4-6).
 * - Matrices are row-major double arrays; a Jacobian J with r rows has r*6 entries, columns
 *   (u_x, u_y, u_z, w_x, w_y, w_z), entry (i, j) at J[i*6 + j].
 * - Functions that act return int: 0 (VS_OK) or a negative vs_err_t. Outputs come first in
 *   the argument list. Optional outputs may be NULL. No function allocates except
 *   vs_skill_create and the analysis function vs_stability_eigs (never in a control cycle);
 *   no function keeps a pointer it was given; no exception crosses this
 *   boundary; no output is ever NaN or inf (on an error, outputs are zeroed unless stated).
 * - Thread safety: functions touching different objects may run concurrently; one skill
 *   object must not be used from two threads at once.
 */
#ifndef VS_H
#define VS_H
#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------------- */
/* Return codes                                                                              */
/* ---------------------------------------------------------------------------------------- */

typedef enum {
  VS_OK = 0,
  VS_E_ARG = -1,          /* NULL where not optional, bad size/index/gain/enum value */
  VS_E_NONFINITE = -2,    /* an input (or an intermediate) is NaN or inf */
  VS_E_BEHIND = -3,       /* a point is behind or at a camera centre (depth <= 1e-9 mm) */
  VS_E_LINE_OF_SIGHT = -4,/* a line is parallel to a camera's line of sight (projection undefined) */
  VS_E_BASELINE = -5,     /* a point is on (or too near) the camera baseline: triangulation singular */
  VS_E_EPIPOLAR = -6,     /* a line lies in (or too near) an epipolar plane: direction unobservable */
  VS_E_SIGN = -7,         /* line sign assignment inconsistent between the cameras (3.2) */
  VS_E_SINGULAR = -8,     /* J singular or cond(J) above the configured bound */
  VS_E_CAMERA = -9,       /* camera model invalid (R not a rotation, focal <= 0, ...) */
  VS_E_DEGENERATE = -10,  /* geometric input degenerate (collinear points, parallel lines, ...) */
  VS_E_NO_SOLUTION = -11, /* Appendix B: no real stationing solution */
  VS_E_UNDISTORT = -12,   /* pixel undistortion did not converge */
  VS_E_UNOBSERVED = -13,  /* a feature needed is not observed in enough cameras (lost[]) */
  VS_E_UNOBSERVABLE = -14,/* calibration (vs_calib.h): a parameter is not determined by the data */
  VS_E_NOT_CONVERGED = -15/* calibration (vs_calib.h): the iteration cap, or a stall off a minimum */
} vs_err_t;

/* A static, human-readable name of a code ("ok", "point on baseline", ...). Never NULL; an
 * unknown code gives "unknown error". The caller must not free it. */
const char *vs_strerror(int code);

/* ---------------------------------------------------------------------------------------- */
/* Camera model (caller-owned POD structs, no destroy needed)                                */
/* ---------------------------------------------------------------------------------------- */

typedef struct {
  double fx, fy;          /* focal lengths, px */
  double cx, cy;          /* principal point, px (origin at the centre of the top-left pixel) */
  double k1, k2, p1, p2;  /* OpenCV radial/tangential distortion of the normalised coordinates */
  double c[3];            /* camera centre, W, mm */
  double R[9];            /* rotation W -> camera, row-major, rows x_i, y_i, z_i (eq. 1) */
} vs_camera_t;

/* The stereo pair: cam[0] and cam[1]. */
typedef struct {
  vs_camera_t cam[2];
} vs_rig_t;

/* Fills *out and checks it: fx, fy > 0 and finite, distortion finite, R orthonormal with
 * det +1 (within 1e-6; it is then re-orthonormalised), all finite.
 * Returns 0, VS_E_ARG (NULL), VS_E_NONFINITE or VS_E_CAMERA. */
int vs_camera_init(vs_camera_t *out, double fx, double fy, double cx, double cy, double k1,
                   double k2, double p1, double p2, const double c[3], const double R[9]);

/* A unit-focal camera (fx = fy = 1, cx = cy = 0, no distortion) at c with rotation R: for
 * simulations that work directly in unit-focal values. Same checks and returns. */
int vs_camera_init_unit(vs_camera_t *out, const double c[3], const double R[9]);

/* Rotation rows of a camera at c looking at look_at with "up" fixing the roll, as
 * config/cameras.ini: z = unit(look_at - c), x = unit(z x up), y = z x x. R out row-major
 * (he/geom.h's he_look_at with libvs's return codes).
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, or VS_E_DEGENERATE (look_at = c or axis parallel to up). */
int vs_camera_look_at(double R[9], const double c[3], const double look_at[3], const double up[3]);

/* Appendix A for points: pixel (u_px, v_px) -> undistorted unit-focal p[2] = (x/z, y/z).
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_UNDISTORT. */
int vs_camera_pixel_to_point(double p[2], const vs_camera_t *cam, double u_px, double v_px);

/* Inverse of the above: unit-focal p -> pixel (distorted). For simulators and tests. */
int vs_camera_point_to_pixel(double *u_px, double *v_px, const vs_camera_t *cam, const double p[2]);

/* Appendix A for lines, with the sign fixed: a pixel line n . x = d_px (unit normal (nx, ny)
 * taken at theta + pi/2, theta the line's image direction, as lcmtypes/feature_t.lcm) with a
 * reference pixel point (u_ref, v_ref) on or near it -> unit-focal l[3] = (n', -n' . p') where
 * p' is the undistorted reference point (projected onto the line) and n' is the unit normal
 * at theta' + pi/2 of the undistorted direction theta' near the reference point (so the
 * direction, and hence the sign, of the observation is preserved; p . l = 0 on the line).
 * Returns 0, VS_E_ARG (|n| not ~1), VS_E_NONFINITE, VS_E_UNDISTORT. */
int vs_camera_pixel_line_to_line(double l[3], const vs_camera_t *cam, double u_ref_px,
                                 double v_ref_px, double nx, double ny, double d_px);

/* The directed image line from x0 to x1 (unit-focal points, theta = direction x0 -> x1):
 * l = (n, -n . x0), n at theta + pi/2 (3.3: directed lines through two points).
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_DEGENERATE (x0 = x1). */
int vs_line_from_points(double l[3], const double x0[2], const double x1[2]);

/* The point of the image line l (normal (l[0], l[1]), p . l = 0 on it) nearest p: the foot
 * x = p - (p . l) n, with l scaled to |n| = 1 first. Any consistent units (unit-focal, or
 * pixels with l = (n, -d)). Returns 0, VS_E_ARG (NULL, |n| not 1 within 1e-3),
 * VS_E_NONFINITE. */
int vs_line_foot(double x[2], const double l[3], const double p[2]);

/* The intersection x of the image lines l and m: the homogeneous l x m, scaled to x_z = 1.
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_DEGENERATE (parallel: |(l x m)_z| <= 1e-9). */
int vs_line_intersect(double x[2], const double l[3], const double m[3]);

/* ---------------------------------------------------------------------------------------- */
/* Projection                                                                                */
/* ---------------------------------------------------------------------------------------- */

/* g_i (eq. 1): p[2] = unit-focal image of the point P (W, mm) in camera cam.
 * J_opt (optional, 2x3 row-major): d p / d P.
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_BEHIND (depth (P - c) . z <= 1e-9 mm). */
int vs_project_point(double p[2], double *J_opt, const vs_camera_t *cam, const double P[3]);

/* h_i (eq. 2-3): l[3] = unit-focal image of the line (Ld; Lv) in camera cam. Lv need not be
 * unit. Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_LINE_OF_SIGHT (|L'_xy| <= 1e-12 |Lv||Ld-c|). */
int vs_project_line(double l[3], const vs_camera_t *cam, const double Ld[3], const double Lv[3]);

/* ---------------------------------------------------------------------------------------- */
/* Estimation (3.2)                                                                          */
/* ---------------------------------------------------------------------------------------- */

/* Observation of one point in both cameras: x[i] = unit-focal (u, v) in camera i.
 * lost[i] != 0: not observed in camera i (occluded, outside the image, not tracked); x[i] is
 * then ignored. Zero-initialised means observed in both. */
typedef struct {
  double x[2][2];
  unsigned char lost[2];
} vs_point_obs_t;

/* Observation of one line in both cameras: l[i] = unit-focal (nx, ny, d) in camera i; lost[i]
 * as for points. */
typedef struct {
  double l[2][3];
  unsigned char lost[2];
} vs_line_obs_t;

/* Closed-form triangulation (eq. 14-16): P[3] (W, mm) from obs (VS_E_UNOBSERVED if it is lost
 * in a camera). cond_opt (optional): the
 * condition number of A (eq. 14, 4x3; about 1/sin of the angle between the rays, so it grows
 * without bound as the point approaches the baseline).
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_BASELINE (A^T A singular: the rays are parallel,
 * i.e. the point is on the baseline, or cond(A) > 1e8), VS_E_BEHIND (the solution is behind
 * a camera). */
int vs_point_triangulate(double P[3], double *cond_opt, const vs_rig_t *rig,
                         const vs_point_obs_t *obs);

/* One step of the sequential point estimator (eq. 17): with A, b from obs,
 *   P <- P + dt (u + w x (P - a)) - k3 A# (A P_pred - b)
 * (feed-forward of the commanded twist (u, w about a) applied during dt; pass u = w = NULL
 * for a point fixed in W). P is in/out (W, mm). 0 < k3 <= 1 (k3 = 1: deadbeat). A camera in
 * which obs is lost contributes no rows: with one camera left, A is 2x3 and A# its minimum-
 * norm inverse (the correction acts only across that camera's ray; along it the prediction
 * stands); with none, P is the prediction. On any error P is left unchanged.
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_BASELINE. */
int vs_point_update(double P[3], const vs_rig_t *rig, const vs_point_obs_t *obs,
                    const double u_opt[3], const double w_opt[3], const double a_opt[3],
                    double dt, double k3);

/* Line direction from its two images (eq. 18) with the sign rule of 3.2 (VS_E_UNOBSERVED if the
 * line is lost in a camera):
 * Lv = unit(R_1^T l_1 x R_2^T l_2), then its sign is chosen so that h_i((Ld; Lv)) . l_i > 0 in
 * both cameras (the predicted image normal agrees with the observed one). Ld (W, mm) is the
 * estimated point on the line (needed for the sign test).
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_EPIPOLAR (the two plane normals are parallel
 * within 1e-9: the line is in an epipolar plane), VS_E_SIGN (the test disagrees between the
 * cameras: no line has both observed orientations), VS_E_LINE_OF_SIGHT. */
int vs_line_dir_estimate(double Lv[3], const vs_rig_t *rig, const vs_line_obs_t *obs,
                         const double Ld[3]);

/* One step of the sequential line-direction estimator: prediction Lv <- Lv + dt w x Lv
 * (w NULL: line fixed in W), then the correction of eq. 21 (exact = true) or of the
 * approximate eq. 22 (exact = false) with gain k4, the sign rule, and normalisation to unit
 * length. Lv in/out (W, unit). The correction needs both images: with the line lost in a
 * camera only the prediction is applied (return 0). On any error Lv is left unchanged.
 * Returns the codes of vs_line_dir_estimate. */
int vs_line_dir_update(double Lv[3], const vs_rig_t *rig, const vs_line_obs_t *obs,
                       const double Ld[3], const double w_opt[3], double dt, double k4, bool exact);

/* Center of rotation and orientation (3.2, least-squares absolute orientation, Horn/Arun
 * SVD): finds a (W, mm) and Omega (row-major rotation tool -> W) minimising
 * sum |P_W[k] - (a + Omega P_F[k])|^2 over n >= 3 non-collinear points. P_F, P_W: n*3 doubles
 * (row k = point k; P_F in the tool frame F, P_W estimated in W). rms_opt (optional): residual
 * RMS, mm. Returns 0, VS_E_ARG (n < 3), VS_E_NONFINITE, VS_E_DEGENERATE (collinear). */
int vs_center_estimate(double a[3], double Omega[9], double *rms_opt, const double *P_F,
                       const double *P_W, int n);

/* Tool-frame offset to L_d (3.2): off_F = Omega^T (Ld - a), the vector (tool frame F, mm) by
 * which to offset the tool frame so that rotations occur about Ld. Returns 0, VS_E_ARG,
 * VS_E_NONFINITE. */
int vs_tool_offset(double off_F[3], const double a[3], const double Omega[9], const double Ld[3]);

/* ---------------------------------------------------------------------------------------- */
/* Skills (DESIGN.md 3): error, analytic Jacobian, estimators and regulator in one object    */
/* ---------------------------------------------------------------------------------------- */

typedef enum {
  VS_SKILL_POSITION = 0,  /* alpha = g(S) - g(P), 4 rows, translation only (eq. 9-10) */
  VS_SKILL_POSE = 1,      /* beta, 6 rows (eq. 11-13), square regulator eq. 8 */
  VS_SKILL_ALIGN = 2,     /* kappa = beta_1..4, 4 rows, minimum-norm regulator (3.3) */
  VS_SKILL_ALIGN_POINT = 3,/* kappa + (x - p) along l in one camera, 5 rows, minimum norm */
  VS_SKILL_GAMMA = 4,     /* gamma (eq. 23), 6 rows, square; rows 3-4 gain k1_align */
  VS_SKILL_HOLD = 5       /* alpha against the images of S latched at reset, 4 rows */
} vs_skill_kind_t;

#define VS_MAX_ROWS 6

/* Observations for one cycle (all unit-focal, both cameras). Which fields a skill reads:
 *   POSITION:    target[0] = P (W-fixed setpoint), tool = S (on the tool).
 *   HOLD:        tool = S (its setpoint is the tool's image at reset).
 *   POSE, GAMMA: target[0..2] = P, S, T (W-fixed); line[0] = L, line[1] = M (on the tool);
 *                line_pt[0] = L_d (a tool point on L), line_pt[1] = M_d (a tool point on M).
 *   ALIGN:       target[0..1] = P, S; line[0] = L; line_pt[0] = L_d.
 *   ALIGN_POINT: as ALIGN, plus tool = X (a tool point on L to be put at P), error row 5 in
 *                camera params.xcam only (the other camera's image of X is used for estimation).
 * Unused fields are ignored (need not be set). */
typedef struct {
  vs_point_obs_t target[3];
  vs_point_obs_t tool;
  vs_line_obs_t line[2];
  vs_point_obs_t line_pt[2];
} vs_obs_t;

/* The commanded twist (output of a cycle, input of the next for feed-forward). */
typedef struct {
  double u[3];            /* velocity of the point a, W, mm/s */
  double w[3];            /* angular velocity, W, rad/s */
  double a[3];            /* centre of rotation a, W, mm */
} vs_twist_t;

typedef enum {
  VS_CENTER_GIVEN = 0,    /* a as set by vs_skill_set_center (default: origin of W) */
  VS_CENTER_LINE_PT = 1   /* a = the current estimate of L_d (13, simplified form) */
} vs_center_mode_t;

typedef struct {
  double k1;              /* proportional gain, 1/s (> 0; report 1.0) */
  double k2;              /* integral gain, 1/s^2 (>= 0; 0 = integrator off) */
  double kd;              /* derivative gain, s (>= 0; 0 = off): adds kd de/dt */
  double k3;              /* point estimator gain (0, 1] (eq. 17) */
  double k4;              /* line estimator gain (0, 1] (eq. 21/22) */
  double k1_align;        /* GAMMA: proportional gain of rows 3-4 (alignment), 1/s; 0 = k1 */
  double z_max;           /* anti-windup: |z_j| <= z_max (error units * s), > 0 */
  double v_max;           /* clamp of |u|, mm/s (> 0) */
  double w_max;           /* clamp of |w|, rad/s (> 0); the whole twist is scaled so both hold */
  double cond_max;        /* cond(J) above this -> VS_E_SINGULAR (> 1) */
  bool line_exact;        /* true: line update eq. 21, false: eq. 22 */
  vs_center_mode_t center;/* how a is chosen (POSE, ALIGN*, GAMMA; POSITION/HOLD need none) */
  int xcam;               /* ALIGN_POINT: camera (0 or 1) of the extra row */
  double lost_gain;       /* (0, 1]: k1, k2, kd are scaled by this while rows are missing */
  double k1_inf;          /* adaptive gain (vs_gain_adaptive): the proportional gain at a
                           * large error, 1/s (> 0 when k1_slope > 0); k1 is the gain at zero */
  double k1_slope;        /* |d lambda / d x| at x = |e| = 0, 1/s per unit-focal unit (>= 0;
                           * 0 = fixed gain k1, the default) */
} vs_skill_params_t;

/* Defaults: k1 = 1, k2 = 0, kd = 0, k3 = k4 = 1, k1_align = 0, z_max = 1e3, v_max = 50 mm/s,
 * w_max = 0.5 rad/s, cond_max = 1e6, line_exact = true, center = VS_CENTER_LINE_PT, xcam = 0,
 * lost_gain = 0.5, k1_inf = 0, k1_slope = 0 (fixed gain). */
void vs_skill_params_default(vs_skill_params_t *p);

/* The adaptive gain schedule on the error norm x >= 0 (the form of ViSP's vpAdaptiveGain):
 *   lambda(x) = (l0 - linf) exp(-slope x / |l0 - linf|) + linf,
 * lambda(0) = l0, lambda(x) -> linf as x grows, monotone between them, |lambda'(0)| = slope;
 * l0 = linf (or slope = 0) is the fixed gain l0. With slope > 0 and linf > 0, vs_skill_step's
 * proportional gain is lambda(|e|) with l0 = k1, linf = k1_inf, slope = k1_slope and |e| the
 * norm of the observed rows (GAMMA rows 3-4 keep k1_align if it is set); vs_skill_predict uses
 * the same gain. Returns lambda, or l0 for a bad argument (non-finite, l0 or linf <= 0,
 * slope < 0, x < 0 or NaN). No allocation. */
double vs_gain_adaptive(double l0, double linf, double slope, double x);

/* The null-space projection of a secondary motion (the projection operator of ViSP's
 * secondary task, (I - J^+ J) q2): q_out = (I - J^+ J) q2, J^+ the pseudo-inverse of J's
 * observed rows, so that J q_out = 0 on those rows: the secondary motion leaves the primary
 * error's rate unchanged (to first order). J: rows*6 row-major about the twist's centre a
 * (vs_skill_step's J_opt; POSITION and HOLD have zero rotation columns, so their null space is
 * the rotations about a); q2, q_out: 6 values (u, w) about the same a (mm/s, rad/s, W); q_out
 * may alias q2. Singular values below 1e-9 sigma_max count as zero (their directions pass).
 * rows_valid: bit j = row j used (vs_skill_out_t.rows_valid). No allocation.
 * Returns 0, VS_E_ARG (NULL, rows not in 1..VS_MAX_ROWS, no row used), VS_E_NONFINITE; on an
 * error q_out is zero. */
int vs_null_project(double q_out[6], const double *J, int rows, unsigned rows_valid,
                    const double q2[6]);

/* Diagnostic flags (bit set in vs_skill_out_t.diag; more than one may be set). BASELINE and
 * EPIPOLAR are also set as warnings on a successful cycle (status 0) when an estimate is NEAR
 * the singularity: the two rays to an estimated point meet at an angle whose sine is below
 * VS_NEAR_BASELINE_SIN, or a line's direction makes an angle whose sine is below
 * VS_NEAR_EPIPOLAR_SIN with its epipolar plane (the plane through L_d and both centres). */
#define VS_NEAR_BASELINE_SIN 0.01
#define VS_NEAR_EPIPOLAR_SIN 0.01
enum {
  VS_DIAG_SINGULAR = 1 << 0,      /* cond(J) > cond_max or J rank-deficient */
  VS_DIAG_BASELINE = 1 << 1,      /* an estimated point is on/near the baseline */
  VS_DIAG_EPIPOLAR = 1 << 2,      /* a line is in/near an epipolar plane */
  VS_DIAG_SIGN = 1 << 3,          /* line sign assignment inconsistent */
  VS_DIAG_NONFINITE = 1 << 4,     /* non-finite input */
  VS_DIAG_LINE_OF_SIGHT = 1 << 5, /* a line parallel to a line of sight */
  VS_DIAG_BEHIND = 1 << 6,        /* an estimate behind a camera */
  VS_DIAG_SATURATED = 1 << 7,     /* the twist was clamped (integrator frozen this cycle) */
  VS_DIAG_ARG = 1 << 8            /* bad argument */
};

/* Slots of vs_skill_out_t.pt (estimated 3-D points, W, mm): */
enum { VS_PT_TARGET0 = 0, VS_PT_TARGET1 = 1, VS_PT_TARGET2 = 2, VS_PT_TOOL = 3,
       VS_PT_LINE0 = 4, VS_PT_LINE1 = 5, VS_NPT = 6 };

typedef struct {
  int status;             /* the return code of vs_skill_step */
  unsigned diag;          /* VS_DIAG_* flags */
  int rows;               /* number of error rows of this skill (4, 5 or 6) */
  double e[VS_MAX_ROWS];  /* error vector (unit-focal units; beta rows are image distances) */
  double e_norm;          /* |e| */
  double cond;            /* cond(J) = sigma_max / sigma_min (1e300 if sigma_min = 0) */
  double sigma_min;       /* smallest singular value of J (of its translation block for POSITION/HOLD) */
  double pt[VS_NPT][3];   /* estimated points, slots VS_PT_*; unused slots zero */
  unsigned pt_valid;      /* bit k set: pt[k] is estimated by this skill */
  double dir[2][3];       /* estimated unit line directions L_v, M_v (W); unused zero */
  unsigned dir_valid;     /* bit k set: dir[k] is estimated */
  double z[VS_MAX_ROWS];  /* integrator state */
  unsigned rows_valid;    /* bit j set: row j was observed and used; a row needs every
                           * feature it is built from in its camera (lost[]); missing rows are
                           * zero in e, left out of e_norm, J, cond and the regulator */
  vs_twist_t twist;       /* command, clamped; all zero (a kept) on any error */
} vs_skill_out_t;

/* Opaque skill state: estimates, integrator, previous error, latched setpoint. */
typedef struct vs_skill vs_skill_t;

/* Creates a skill of the given kind with a copy of the rig (the calibration used for
 * estimation and Jacobians) and of params. The only allocating function. Returns NULL on a
 * bad kind, bad params (see vs_skill_params_t ranges) or invalid rig; err_opt (optional)
 * receives the vs_err_t. Free with vs_skill_destroy. */
vs_skill_t *vs_skill_create(vs_skill_kind_t kind, const vs_rig_t *rig,
                            const vs_skill_params_t *params, int *err_opt);

/* Frees; NULL does nothing. */
void vs_skill_destroy(vs_skill_t *s);

/* Clears the integrator, the derivative memory and all estimates (the next step re-initialises
 * them in closed form, and HOLD latches its setpoint again). */
void vs_skill_reset(vs_skill_t *s);

/* Clears only the integrator z. */
void vs_skill_reset_integrator(vs_skill_t *s);

/* Replaces the gains/limits (same ranges as create; kind-specific fields as well). Keeps the
 * state. Returns 0 or VS_E_ARG. */
int vs_skill_set_params(vs_skill_t *s, const vs_skill_params_t *params);

/* Replaces the calibration (e.g. a re-calibration); resets the estimates. 0, VS_E_ARG,
 * VS_E_CAMERA. */
int vs_skill_set_rig(vs_skill_t *s, const vs_rig_t *rig);

/* Sets the centre of rotation a (W, mm) used with VS_CENTER_GIVEN. 0, VS_E_ARG, VS_E_NONFINITE. */
int vs_skill_set_center(vs_skill_t *s, const double a[3]);

/* One control cycle, no allocation:
 *   1. estimation: closed-form on the first cycle (or after reset; every feature must then be
 *      observed in both cameras, else VS_E_UNOBSERVED), then eq. 17 / 21-22 with feed-forward
 *      of prev_opt (the twist commanded in the previous cycle, applied for dt; NULL = none)
 *      for tool features; W-fixed targets are updated without feed-forward; a feature lost in
 *      a camera is estimated from what is left (vs_point_update, vs_line_dir_update);
 *   2. error e and analytic Jacobian J at the estimates (J_opt, optional, VS_MAX_ROWS*6
 *      doubles row-major, first out->rows rows written);
 *   3. regulator: q = -J^+ (k1 e + k2 z + kd de/dt) (k1 = vs_gain_adaptive(k1, k1_inf,
 *      k1_slope, |e|) when k1_slope > 0), J^+ = J^-1 (square), (J^T J)^-1 J^T
 *      (POSITION/HOLD, eq. 10) or J^T (J J^T)^-1 (ALIGN*, 3.3); clamped to v_max/w_max by a
 *      common scale; z += e dt unless the output saturated, then |z_j| <= z_max. With rows
 *      missing (rows_valid) the observed rows alone are used, through the minimum-norm
 *      inverse (the twist moves only in directions they observe), the gains are scaled by
 *      lost_gain, and missing rows neither integrate nor differentiate; no observed row at
 *      all is VS_E_UNOBSERVED;
 *   4. diagnostics.
 * dt in s (> 0). On an error the twist is zero (with a), e/J are filled when they could be
 * computed, the integrator is not advanced, and out->status = the return code.
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_BASELINE, VS_E_EPIPOLAR, VS_E_SIGN,
 * VS_E_LINE_OF_SIGHT, VS_E_BEHIND, VS_E_SINGULAR, VS_E_UNOBSERVED. */
int vs_skill_step(vs_skill_out_t *out, double *J_opt, vs_skill_t *s, const vs_obs_t *obs,
                  const vs_twist_t *prev_opt, double dt);

/* Static (look-and-move) use: the offsets to move in one granularity_s (s > 0):
 * dx = u * granularity (mm, of the point a, W), drot = w * granularity (rotation vector, rad, W).
 * Returns 0, VS_E_ARG, VS_E_NONFINITE. */
int vs_twist_offset(double dx[3], double drot[3], const vs_twist_t *tw, double granularity_s);

/* The error and analytic Jacobian of a skill kind for given 3-D geometry (no estimation, no
 * state): the function the regulator linearises, for analyses (stability, Appendix B checks,
 * finite-difference tests). geo fields by kind as vs_obs_t: target[k] = P, S, T (W, mm),
 * tool = S (POSITION) or X (ALIGN_POINT), line_d[k]/line_v[k] = L, M (Ld, Lv).
 * For HOLD, target[0] is the latched point. a = centre of rotation (W, mm).
 * e: VS_MAX_ROWS, J_opt: VS_MAX_ROWS*6 row-major, rows_opt: number of rows.
 * Returns 0 or the projection error codes. */
typedef struct {
  double target[3][3];
  double tool[3];
  double line_d[2][3];
  double line_v[2][3];
  double a[3];
} vs_geometry_t;
int vs_skill_error(double e[VS_MAX_ROWS], double *J_opt, int *rows_opt, vs_skill_kind_t kind,
                   const vs_rig_t *rig, const vs_geometry_t *geo, int xcam);

/* The part of a skill's error its regulator can act on, e_c = J J^+ e, and the rest, the
 * residual r = e - J J^+ e, with J^+ the pseudo-inverse vs_skill_step uses: of J's translation
 * block (columns 0-2) for POSITION and HOLD (eq. 10: 4 rows, 3 translations, so stereo images
 * that are not views of one point, e.g. setpoints built in each image, Figure 6, leave a
 * residual no motion removes), of all of J otherwise, where J J^+ = I (square POSE and GAMMA,
 * minimum-norm ALIGN*): e_c = e and r = 0 exactly. J: rows*6 row-major (vs_skill_step's J_opt),
 * e: rows values. Returns 0, VS_E_ARG (NULL, rows not in 1..VS_MAX_ROWS, bad kind),
 * VS_E_NONFINITE, or VS_E_SINGULAR (the block is rank-deficient: sigma_min <= 1e-12 sigma_max,
 * or has fewer rows than columns for POSITION/HOLD); on an error *out is zeroed. */
typedef struct {
  int rows;               /* number of rows of e, e_c and r */
  double e_c[VS_MAX_ROWS];/* J J^+ e */
  double r[VS_MAX_ROWS];  /* e - J J^+ e */
  double r_norm;          /* |r| */
} vs_error_split_t;
int vs_error_split(vs_error_split_t *out, vs_skill_kind_t kind, const double *J, const double *e,
                   int rows);

/* The images of a geometry (unit-focal, as the cameras of rig would see them): fills the
 * fields of *obs that skill kind reads (the others are zeroed). For simulators and tests.
 * Returns 0 or the projection error codes. */
int vs_observe(vs_obs_t *obs, const vs_rig_t *rig, const vs_geometry_t *geo, vs_skill_kind_t kind);

/* ---------------------------------------------------------------------------------------- */
/* Appendix B: open-loop stationing                                                          */
/* ---------------------------------------------------------------------------------------- */

/* A rigid motion of the tool: X' = Rm (X - Ld) + Ld + t for every tool point X, where Ld is
 * the L_d passed in (rotation about L_d, then translation). */
typedef struct {
  double Rm[9];           /* row-major rotation, W */
  double t[3];            /* translation, W, mm */
  double residual;        /* max distance of P, S from L' and T from M' after the motion, mm */
} vs_station_t;

#define VS_STATION_MAX 4

/* Appendix B: every rigid tool motion that places P and S on L and T on M (P, S, T W-fixed;
 * L = (Ld; Lv), M = (Md; Mv) on the tool; all W, mm). Intersecting L, M (eq. 33-36): up to 4
 * candidates (signs of S - P and T - P); non-intersecting (eq. 37-44): up to 4 (2 x 2).
 * Candidates are verified (residual < 1e-6 mm relative to the scene size) and only verified
 * ones are returned, sorted by rotation angle. out: VS_STATION_MAX entries; n: the count.
 * Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_DEGENERATE (P, S, T collinear or L parallel to M),
 * VS_E_NO_SOLUTION (no real solution: |S - P| vs the geometry of M makes it impossible). */
int vs_station_solve(vs_station_t out[VS_STATION_MAX], int *n, const double P[3],
                     const double S[3], const double T[3], const double Ld[3],
                     const double Lv[3], const double Md[3], const double Mv[3]);

/* Applies a stationing motion to a tool point (X) and a tool direction (V, may be NULL):
 * X' = Rm (X - Ld) + Ld + t, V' = Rm V. Returns 0, VS_E_ARG. */
int vs_station_apply(double Xo[3], double Vo_opt[3], const vs_station_t *st, const double Ld[3],
                     const double X[3], const double V_opt[3]);

/* ---------------------------------------------------------------------------------------- */
/* Stability analysis (4.1, eq. 26)                                                          */
/* ---------------------------------------------------------------------------------------- */

/* Local stability of a skill at a goal geometry under calibration error (eq. 26 generalised):
 * C* = rig_true, C = rig_cal; J(C) is what the skill computes on its first cycle from the true
 * images (estimates from the calibrated model, eq. 24), J(C*) the true Jacobian, both about the
 * commanded centre a (the calibrated estimate of L_d for the line skills; the robot rotates
 * about what it is told). The loop e' = -k1 M e is locally stable iff every eigenvalue of
 * M = J^+(C) J(C*) (n x n, n = 3 for POSITION/HOLD, 6 for POSE/GAMMA) or, for the
 * under-determined ALIGN (4) and ALIGN_POINT (5), of J(C*) J^+(C) (rows x rows) has a positive
 * real part; the discrete loop with period dt needs |1 - dt k1 lambda| < 1.
 * eig_re/eig_im: 6 doubles each (first n used), n_opt: n. Allocates (analysis only).
 * Returns 0 (stable or not: inspect the eigenvalues), VS_E_* of estimation/projection. */
int vs_stability_eigs(double eig_re[6], double eig_im[6], int *n_opt, vs_skill_kind_t kind,
                      const vs_rig_t *rig_true, const vs_rig_t *rig_cal,
                      const vs_geometry_t *goal, int xcam);

/* The report's 2-D positioning problem (4.1): camera 1 at (-l/2, 0), camera 2 at (l/2, 0) in
 * the x-z plane, optical axis of camera i (sin th_i, cos th_i) (th > 0 turns it toward +x, so
 * th1 > 0 / th2 < 0 turn the cameras toward each other), image axis (cos th_i, -sin th_i),
 * 1-D images u = x'/z'. The true point must be in front of both TRUE cameras; the calibrated
 * estimate only off the calibrated image planes. For the point (Px, Pz) computes the
 * 2x2 M = -J(P, C*) J^-1(P^, C) (eq. 26, M[4] row-major) and returns
 * 1 if locally stable (Det M > 0 and Tr M < 0, i.e. both eigenvalues of M with negative real
 * part), 0 if not, or a negative VS_E_* (point behind a camera, on the baseline). */
typedef struct {
  double l;               /* baseline, mm (> 0) */
  double th1, th2;        /* camera rotations about the y axis, rad */
} vs_cam2d_t;
int vs_stability_2d(double M_opt[4], const vs_cam2d_t *true_cam, const vs_cam2d_t *cal_cam,
                    double Px, double Pz);

/* ---------------------------------------------------------------------------------------- */
/* Online stability margin (eq. 26 from the observed motion)                                 */
/* ---------------------------------------------------------------------------------------- */

/* The loop matrix M of vs_stability_eigs estimated while a skill runs, from what the features
 * did against what the arm did. A sample is one interval between two control cycles: J, the
 * calibrated Jacobian vs_skill_step computed at its start (rows*6 row-major, columns about the
 * twist's centre a), de = e(end) - e(start), the change of the skill's error (rows), and dq, the
 * arm's MEASURED motion over the same interval (dq[0..2]: displacement of the point a, mm;
 * dq[3..5]: rotation vector, rad; W). To first order de = J(C*) dq, so the samples give
 *   POSITION, HOLD, POSE, GAMMA (n = 3, 3, 6, 6):  x = dq (first n),  y = J^+ de = M x,
 *   ALIGN, ALIGN_POINT (n = rows):                 x = J dq,         y = de      = M x,
 * with M = J^+(C) J(C*) or J(C*) J^+(C) exactly as vs_stability_eigs. M is the least-squares fit
 * y = M x over the window, regularised towards I (the exact calibration) by ridge x the mean
 * excitation, so that a direction the window did not excite keeps the calibrated model's
 * prediction; rotation columns are scaled by len_mm (a similarity: the eigenvalues are kept).
 *   margin = min_i Re(lambda_i(M)): 1 with an exact calibration, 0 at the edge of the stability
 * region, negative outside it (vs_stability_eigs's criterion; vs_margin_of_eigs computes the
 * same number from its eigenvalues). The camera whose model disagrees most: the larger relative
 * prediction residual |de_c - J_c dq| / |J_c dq| over the window, rows by camera as the skill
 * (POSITION, HOLD: rows 0-1 camera 0, 2-3 camera 1; ALIGN_POINT row 4: xcam; else row & 1).
 * vs_margin_t is caller-owned and fixed-size; add and estimate allocate nothing (control cycle). */
#define VS_MARGIN_WINDOW_MAX 32

typedef struct {
  int window;             /* samples kept, 1..VS_MARGIN_WINDOW_MAX (oldest dropped) */
  double len_mm;          /* scale of the rotation columns, mm (> 0) */
  double min_motion;      /* samples with |x| below this are skipped: the motion is lost in the
                           * tracker's noise (x in mm and len_mm x rad, or for ALIGN* in 1e-3
                           * unit focal) */
  double max_gain;        /* samples with |y| > max_gain |x| are outliers (a feature jump, a
                           * bumped camera within the interval) and skipped (> 1) */
  double ridge;           /* regularisation towards I, relative to the mean excitation (> 0) */
} vs_margin_params_t;

/* Defaults: window 16, len_mm 100, min_motion 0.3, max_gain 50, ridge 0.03 (a direction the
 * window excited less than 3 % of the mean keeps the calibrated model's prediction: the motion
 * of a servo near its goal is the tracker's noise in every direction but the one it moves in). */
void vs_margin_params_default(vs_margin_params_t *p);

typedef struct {
  vs_margin_params_t p;
  int kind;               /* vs_skill_kind_t */
  int xcam;
  int dim;                /* n of M */
  int n, next;            /* samples held; slot of the next one */
  double x[VS_MARGIN_WINDOW_MAX][6], y[VS_MARGIN_WINDOW_MAX][6];   /* scaled */
  double res2[VS_MARGIN_WINDOW_MAX][2], pred2[VS_MARGIN_WINDOW_MAX][2];  /* per camera */
  long skipped_small, skipped_outlier, skipped_rows;
} vs_margin_t;

typedef struct {
  double margin;          /* min Re(lambda) of the estimated M (1 = exact calibration) */
  int n;                  /* eigenvalues (dim of M) */
  double eig_re[6], eig_im[6];
  int camera;             /* 0 or 1: the camera whose model disagrees most (-1: no samples) */
  double disagree[2];     /* relative prediction residual per camera (0 = as predicted) */
  int samples;            /* samples in the window */
  double excitation;      /* sqrt(smallest / largest eigenvalue) of sum x x^T: 1 = every
                           * direction excited equally, 0 = some direction not at all */
} vs_margin_out_t;

/* Initialises m for a skill kind (xcam: ALIGN_POINT's camera) with params p (NULL = defaults).
 * Returns 0 or VS_E_ARG (bad kind, xcam, a parameter out of range). */
int vs_margin_init(vs_margin_t *m, vs_skill_kind_t kind, int xcam, const vs_margin_params_t *p);

/* Drops every sample (a new skill or step: its M is another one). */
void vs_margin_reset(vs_margin_t *m);

/* Adds a sample (J, de, dq as above; rows = the kind's rows; rows_valid = vs_skill_out_t's at
 * the start and at the end, ANDed: a sample needs every row). Returns 1 if it was added, 0 if
 * it was skipped (rows missing, motion too small, an outlier: counted in m), VS_E_ARG,
 * VS_E_NONFINITE, VS_E_SINGULAR (J rank-deficient). No allocation. */
int vs_margin_add(vs_margin_t *m, const double *J, const double *de, int rows,
                  unsigned rows_valid, const double dq[6]);

/* The estimate over the window. Returns 0, or VS_E_UNOBSERVED with no sample (out: margin 1,
 * camera -1), VS_E_NONFINITE. No allocation. */
int vs_margin_estimate(vs_margin_out_t *out, const vs_margin_t *m);

/* The margin of vs_stability_eigs's eigenvalues (n of them), the offline counterpart of
 * vs_margin_estimate's: min_i Re(lambda_i), leaving out structural zeros (|lambda| < 1e-9: a
 * direction the regulator never moves in); 0 if n < 1. */
double vs_margin_of_eigs(const double *eig_re, const double *eig_im, int n);

/* ---------------------------------------------------------------------------------------- */
/* Delay compensation                                                                        */
/* ---------------------------------------------------------------------------------------- */

/* The error a skill predicts after the tool moves by dq, and the change that prediction makes
 * to its command (a Smith predictor on vs_skill_step's regulator). dq = (du; dw): the rigid
 * motion of the tool commanded between the capture of the images and the moment the new twist
 * takes effect, as the integral of the commanded twists: du = displacement of the point a
 * (W, mm), dw = rotation vector (W, rad), about the centre a that J was computed for
 * (vs_skill_out_t.twist.a). To first order
 *   e_pred = e + J dq                      (observed rows; the others stay 0),
 *   (du_cmd; dw_cmd) = -J^+ (g K1 (e_pred - e)),
 * with vs_skill_step's inverse J^+ of the observed rows, its row gains K1 (k1, or the
 * adaptive gain at |e| of the observed rows of the e passed; k1_align on GAMMA rows 3-4) and its scale g (1, or lost_gain with rows missing): the twist of the cycle
 * plus (du_cmd; dw_cmd) is the regulator's output on e_pred instead of e; its integral and
 * derivative terms stay on the measured e. No allocation (control cycle).
 * e_pred: VS_MAX_ROWS; du_cmd, dw_cmd: 3 each (mm/s, rad/s; dw_cmd zero for POSITION/HOLD);
 * p: the skill's params (k1, k1_align, lost_gain); J: rows*6 row-major and e: rows values, as
 * a successful vs_skill_step wrote them (its regulator checked J's rank and condition: with six
 * observed rows and one gain, POSE and GAMMA take J^+ J = I without a solve, and so do
 * POSITION and HOLD with three or more rows for a dq without rotation); rows_valid:
 * vs_skill_out_t.rows_valid; dq: 6 values.
 * Returns 0, VS_E_ARG (NULL, bad kind, rows not the kind's, no observed row), VS_E_NONFINITE,
 * VS_E_SINGULAR (the observed rows are rank-deficient, where a solve is needed); on an error
 * the outputs are zero. */
int vs_skill_predict(double e_pred[VS_MAX_ROWS], double du_cmd[3], double dw_cmd[3],
                     vs_skill_kind_t kind, const vs_skill_params_t *p, const double *J,
                     const double *e, int rows, unsigned rows_valid, const double dq[6]);

/* The discrete closed loop with a transport delay, mode by mode: for an eigenvalue lambda of
 * vs_stability_eigs's M (1 with an exact calibration) and control period T, the error x of the
 * mode and its commands c follow
 *   x_{k+1} = x_k + T lambda ((1 - f) c_{k-d} + f c_{k-d-1})    (delay d + f periods, 0 <= f < 1,
 *                                                                 capture to effect)
 *   c_k = -k1 x_k                                   (uncompensated)
 *   c_k = -k1 (x_k + T (c_{k-1} + ... + c_{k-d} + f c_{k-d-1}))   (compensated: the prediction
 *                                                    of vs_skill_predict with the calibrated J)
 * an augmented state of x and the last ceil(d + f) commands. vs_stability_delay_radius: its
 * spectral radius (the largest over the n modes) at the dimensionless gain g = k1 T (> 0);
 * the loop is stable iff it is below 1. delay: d + f in periods, 0..VS_DELAY_MAX.
 * vs_stability_delay_margin: the largest g of the stable interval that starts at g -> 0+
 * (0 if the loop is unstable at every gain), within 1e-6, searched up to g = 4.
 * eig_re, eig_im: n values (1..6). Allocates (analysis only). Return 0 or VS_E_ARG. */
#define VS_DELAY_MAX 32
int vs_stability_delay_radius(double *rho, const double *eig_re, const double *eig_im, int n,
                              double g, double delay, bool compensated);
int vs_stability_delay_margin(double *g_max, const double *eig_re, const double *eig_im, int n,
                              double delay, bool compensated);

#ifdef __cplusplus
}
#endif
#endif
