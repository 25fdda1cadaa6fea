/* vs_calib.h — calibration of the stereo pair by tracking the arm (the report's 5: "calibrated
 * both cameras in 10-15 s by moving the arm to a series of poses"): a least-squares solver for
 * both cameras and the tool points from tracked tool points at known arm poses, with an
 * observability verdict, and a planner of those poses. Part of libvs; this header is the
 * contract of the calibration functions.
 *
 * Conventions are those of vs.h: mm, rad, W = the robot base (the arm's kinematics are
 * trusted, so W has no gauge freedom), camera i = vs_camera_t (centre c in W, R row-major with
 * rows x = image right, y = image down, z = optical axis, all in W; P' = R (P - c); pinhole and
 * OpenCV k1, k2, p1, p2 distortion; pixels with the origin at the centre of the top-left pixel).
 * The tool frame T is the arm's: a pose is the TCP position p (W, mm) and the unit quaternion
 * q = (w, x, y, z) taking tool coordinates to W (lcmtypes/arm_state_t.lcm tool_p_mm, tool_q).
 * A tool point j with offset X_j (tool frame, mm) is at P = p + R(q) X_j in W.
 *
 * Not for a control cycle: these functions allocate working memory (freed before they return)
 * and take milliseconds. All outputs are caller-owned structs; nothing is kept. No exception
 * crosses this boundary; no output is NaN or inf. Functions return 0 or a negative vs_err_t.
 * Thread safety: calls on different output structs may run concurrently.
 */
#ifndef VS_CALIB_H
#define VS_CALIB_H
#include <stdbool.h>
#include <stddef.h>

#include "vs.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VS_CALIB_MAX_POINTS 16     /* tool points per problem */
#define VS_CALIB_MIN_POSES 6       /* fewer poses are refused (VS_E_UNOBSERVABLE), see below */
#define VS_CALIB_PLAN_MIN 12       /* the planner plans at least this many poses */
#define VS_CALIB_PLAN_MAX 64       /* ... and at most this many */
#define VS_CALIB_TEXT_LEN 640      /* verdict and message buffers, bytes with the NUL */

/* One arm pose (as arm_state_t reports it). */
typedef struct {
  double p_mm[3];         /* TCP (tool frame origin), W, mm */
  double q[4];            /* tool -> W, unit quaternion (w, x, y, z) */
} vs_calib_pose_t;

/* One tracked tool point in one camera at one pose. A (pose, point, cam) triple that has no
 * entry is missing (not seen, lost); a triple may appear only once. */
typedef struct {
  int pose;               /* index into vs_calib_problem_t.pose, 0..npose-1 */
  int point;              /* index into the tool points, 0..npoint-1 */
  int cam;                /* 0 or 1 */
  double u_px, v_px;      /* tracked pixel, as the tracker publishes it (distorted image) */
} vs_calib_obs_t;

/* The data of one calibration. The arrays are the caller's and are only read. */
typedef struct {
  vs_rig_t rig;                   /* initial cameras: the nominal calibration */
  int npose;                      /* >= 1 */
  const vs_calib_pose_t *pose;    /* npose poses */
  int npoint;                     /* 1..VS_CALIB_MAX_POINTS */
  const double *X_T_mm;           /* npoint*3: nominal tool point offsets (row j = point j), mm */
  const char *const *point_name;  /* optional (NULL): npoint names used in the verdict */
  int nobs;                       /* >= 1 */
  const vs_calib_obs_t *obs;      /* nobs observations, any order */
} vs_calib_problem_t;

typedef struct {
  bool intrinsics;        /* also solve fx, fy, cx, cy, k1 of both cameras (k2, p1, p2 stay) */
  bool fix_tool;          /* keep the tool point offsets at their nominal values */
  double huber_px;        /* Huber threshold on the length |r| of a point's residual, px (> 0) */
  double reject_px;       /* after a convergence, points with |r| > reject_px are dropped and the
                           * problem is solved again (up to 3 rounds); 0 = drop nothing
                           * (else > huber_px) */
  int max_iter;           /* cap on Levenberg-Marquardt iterations over all rounds (>= 1) */
  double ftol;            /* converged when an accepted step lowers the cost by less than
                           * ftol * cost (>= 0) */
  double xtol_px;         /* ... or when no parameter's step changes the residuals by more than
                           * xtol_px (norm over all residuals, px; >= 0) */
  double sigma_rel_min;   /* observability: a singular value of the scaled Jacobian below
                           * sigma_rel_min times the largest is not determined (0 < x < 1) */
} vs_calib_options_t;

/* Defaults: intrinsics = fix_tool = false, huber_px = 1, reject_px = 5, max_iter = 200,
 * ftol = 1e-12, xtol_px = 1e-9, sigma_rel_min = 1e-5. */
void vs_calib_options_default(vs_calib_options_t *o);

/* 1-sigma of one camera's parameters (from the covariance, see vs_calib_solve). */
typedef struct {
  double c_C_mm[3];       /* centre along the camera's own x, y, z axes (z = optical axis), mm */
  double c_W_mm[3];       /* centre along W's axes, mm */
  double rot_rad[3];      /* rotation about the camera's own x, y, z axes, rad */
  double fx_px, fy_px, cx_px, cy_px, k1;  /* 0 when the intrinsics are not solved */
} vs_calib_sigma_t;

typedef struct {
  vs_rig_t rig;                                  /* the solved cameras (k2, p1, p2 as given) */
  int npoint;
  double X_T_mm[VS_CALIB_MAX_POINTS][3];         /* solved (or fixed) tool point offsets, mm */
  double sigma_X_T_mm[VS_CALIB_MAX_POINTS][3];   /* their 1-sigma, mm (0 when fixed) */
  vs_calib_sigma_t sigma[2];                     /* per camera */
  double rms_px[2];       /* reprojection RMS per camera over the points used:
                           * sqrt(mean over points of |r|^2), px (|r| = length of (du, dv)) */
  int n_used[2];          /* point observations (u, v pairs) used, per camera */
  int n_rejected[2];      /* point observations dropped as outliers (|r| > reject_px) */
  int nparam;             /* unknowns solved */
  int iterations;         /* LM iterations (damped solves, accepted or not), all rounds */
  double cost_initial;    /* robust cost at the initial values, px^2 */
  double cost_final;      /* ... at the solution */
  double s0_px;           /* a-posteriori sigma of one pixel coordinate (scales the covariance) */
  double cond;            /* condition number of the scaled Jacobian (below) */
  double cond_cam[2];     /* ... of the columns of one camera's parameters alone */
  double sigma_rel_min;   /* smallest singular value of the scaled Jacobian / the largest */
  char verdict[VS_CALIB_TEXT_LEN];  /* see vs_calib_solve; never empty after a solve */
} vs_calib_result_t;

/* Solves the calibration (the report's 5, "a least-squares minimisation"):
 *
 *   minimise  sum over used observations o of rho(|r_o|),
 *   r_o = pi_i(p_k + R(q_k) X_j) - (u, v)_o   (px; pi_i = camera i's projection with distortion)
 *
 * with rho the Huber function of threshold huber_px (iteratively reweighted). Unknowns, per
 * camera: the centre (increments along the camera's own axes), the rotation (a rotation-vector
 * increment in the camera frame, R <- Exp(d) R), and with intrinsics fx, fy, cx, cy, k1; then the
 * tool point offsets X_j unless fix_tool. Levenberg-Marquardt with analytic Jacobians, started
 * from prob->rig and prob->X_T_mm; see vs_calib_residual for the Jacobian blocks.
 *
 * Scaled Jacobian: the Jacobian of the weighted residuals (rows sqrt(w_o) r_o, px) with every
 * column divided by its norm (a column of zeros stays zero): each parameter is measured in the
 * unit that moves the residuals by 1 px (norm over all residuals), so the condition number does
 * not depend on the units of the parameters. cond = sigma_max / sigma_min of it (1e300 when
 * sigma_min = 0). The covariance is s0^2 (J^T W J)^-1 with s0^2 = sum w |r|^2 / (m - n),
 * m = 2 * points used, n = nparam.
 *
 * Observability: a right-singular vector whose singular value is below sigma_rel_min times
 * the largest is a combination of parameters that the data do not determine. The parameters
 * with a share in those vectors of at least a fifth of the largest share are named in words in
 * verdict (grouped per camera: focal length, distance along its optical axis, position across
 * it, rotation about its image x or y axis or its optical axis, principal point, k1; and the
 * tool point offsets), with the cause read from the poses (no rotation, rotation about one axis
 * only, the points' depth span along a camera's axis, no translation, translation along one
 * line, a camera or point with no observations), the count of weak singular values and a
 * summary of the poses. E.g. "tool point offsets are not separable from camera 0 position and
 * ..., and camera 1 ...: the poses do not rotate the tool (4 relative singular values below
 * 1e-05, the smallest 6.6e-17; 10 poses; translations along one line W (0.00, 1.00, 0.00) ...)",
 * or "camera 0 focal length, position, ... are not separable: the poses do not vary in depth
 * along camera 0's optical axis enough (the points' depths span 25 mm at 681 mm) (...)".
 * Fewer than VS_CALIB_MIN_POSES poses with observations are refused before solving ("too few
 * poses: 5 < 6 needed ..."): rotations about two axes and a translation, which fix the gauge,
 * take 3 poses, and the solve requires twice that so that lost and rejected observations do
 * not leave it at that limit. With the tool free the poses must rotate the tool about two
 * axes; the scale needs a translation; with intrinsics the depth along each optical axis must
 * vary.
 *
 * Returns 0 (solved and observable: verdict names the weakest combination, "ok: ..."),
 * VS_E_UNOBSERVABLE (too few poses or observations, or ill-conditioned: verdict says what is
 * not determined and why; out holds the values reached, not a calibration to use),
 * VS_E_NOT_CONVERGED (max_iter reached, or no step lowers the cost while the gradient is not
 * nil; out holds the values reached), VS_E_ARG (NULL, sizes,
 * an index out of range, a repeated observation, a quaternion whose norm is not 1 within 1e-6,
 * bad options: verdict says which), VS_E_NONFINITE, VS_E_CAMERA (prob->rig invalid),
 * VS_E_BEHIND (a tool point is behind a camera at the initial values; verdict says which).
 * On VS_E_ARG, VS_E_NONFINITE, VS_E_CAMERA and VS_E_BEHIND every field but verdict is zero
 * (the verdict says what and where). */
int vs_calib_solve(vs_calib_result_t *out, const vs_calib_problem_t *prob,
                   const vs_calib_options_t *opt);

/* The residual of one observation and its analytic Jacobian blocks (each optional, 2 rows,
 * row-major), at camera cam, pose and tool offset X_T_mm: r = pi(p + R(q) X) - (u_px, v_px), px.
 *   J_c   2x3  d r / d (centre increment along the camera's x, y, z axes: c <- c + R^T dc), px/mm
 *   J_rot 2x3  d r / d (rotation increment d in the camera frame: R <- Exp(d) R), px/rad
 *   J_in  2x5  d r / d (fx, fy, cx, cy, k1)
 *   J_X   2x3  d r / d X_T, px/mm
 * The quaternion is normalised. Returns 0, VS_E_ARG, VS_E_NONFINITE, VS_E_CAMERA, VS_E_BEHIND
 * (depth <= 1e-9 mm; outputs zero). */
int vs_calib_residual(double r[2], double *J_c, double *J_rot, double *J_in, double *J_X,
                      const vs_camera_t *cam, const vs_calib_pose_t *pose,
                      const double X_T_mm[3], double u_px, double v_px);

/* ---------------------------------------------------------------------------------------- */
/* Pose planner                                                                              */
/* ---------------------------------------------------------------------------------------- */

typedef struct {
  int width[2], height[2];  /* image sizes of cameras 0 and 1, px (>= 16) */
  double margin_px;         /* every tool point at least this far inside both images (>= 0) */
  double box_min_mm[3];     /* the TCP and every tool point stay inside this box, W, mm */
  double box_max_mm[3];
  double max_trans_mm[3];   /* |TCP - start TCP| along each W axis at most, mm (>= 0) */
  double max_rot_rad;       /* rotation from the start orientation at most, rad (0..pi/2) */
  double v_mmps;            /* speeds of the motion-time estimate: mm/s (> 0) */
  double w_radps;           /*   and rad/s (> 0) */
  double max_time_s;        /* motion-time budget, s (> 0) */
  int npose;                /* poses to plan, VS_CALIB_PLAN_MIN..VS_CALIB_PLAN_MAX */
} vs_calib_plan_params_t;

/* Defaults for a start pose and tool points (npoint*3 offsets, mm): 640 x 480 images (set them
 * from the camera files), margin 30 px, max_trans 100 mm per axis, max_rot 0.35 rad (20 deg),
 * 50 mm/s and 0.35 rad/s, a 15 s budget, 24 poses, and the box of the TCP and the tool points at
 * the start grown by 100 mm along x and y, 200 mm up (+z) and 30 mm down: the arm starts
 * above what it must not touch (the target disk is 40 mm below the tool at the shipped home).
 * Returns 0, VS_E_ARG, VS_E_NONFINITE. */
int vs_calib_plan_params_default(vs_calib_plan_params_t *p, const vs_calib_pose_t *start,
                                 const double *X_T_mm, int npoint);

typedef struct {
  int npose;
  vs_calib_pose_t pose[VS_CALIB_PLAN_MAX];  /* the poses in visiting order */
  double time_s;            /* estimated motion time start -> pose[0] -> ... -> start */
  double path_mm;           /* total TCP travel, mm */
  double path_rad;          /* total rotation, rad */
  double min_margin_px;     /* least distance of a tool point inside an image border over the
                             * poses and the paths between them (nominal cameras), px */
  double centre_mm[3];      /* the design's centre: offset of the tool points' centroid from
                             * its place at the start, W, mm */
  double half_mm[3];        /* the design's translation half-extents along W's axes, mm */
  double rot_rad;           /* the design's rotation amplitude, rad */
} vs_calib_plan_t;

/* Plans the calibration poses. The design: npose poses on a closed ring around a centre near
 * the start, pose k at phase phi = 2 pi k / npose: the tool turned about its points' centroid by
 * the rotation vector rot (0.5 sin 2phi, 0.866 cos phi, 0.866 sin phi) (W; its norm <= rot),
 * then the centroid moved by (hx sin phi, hy cos phi, hz cos 2phi) from the centre. The
 * translations span x, y and z (not in one plane), the rotations turn both ways about all three
 * axes, and each pose is a short step from the last. The amplitudes grow from zero in turn (hx,
 * hy, hz by 5 mm, rot by 0.025 rad up to max_rot), the centre moving by up to 5 mm per axis
 * with each step, for as long as every pose and every point of the straight paths between
 * consecutive poses (TCP on a line, rotation about one axis, sampled every 5 mm and 0.02 rad)
 * keeps every tool point inside both NOMINAL images by margin_px (pixels cover [-0.5, size -
 * 0.5]), the TCP and the tool points inside the box, the TCP within max_trans of the start, and
 * the motion time within max_time_s. The ring is entered at the pose, and in the direction,
 * that make the path start -> ring -> start shortest.
 * Motion time: each straight segment takes max(|dp| / v, |dtheta| / w) (translation and rotation
 * at once, constant speeds), summed from the start to pose[0], along the poses, and back.
 * Deterministic. msg (optional, msglen bytes) says why on a failure.
 * Returns 0, VS_E_ARG (bad parameters), VS_E_NONFINITE, VS_E_CAMERA, VS_E_NO_SOLUTION (the tool
 * is not inside both images with the margin, or not inside the box, at the start; or no ring
 * fits). */
int vs_calib_plan(vs_calib_plan_t *out, const vs_calib_pose_t *start, const vs_rig_t *nominal,
                  const double *X_T_mm, int npoint, const vs_calib_plan_params_t *p, char *msg,
                  size_t msglen);

/* The motion time of the path start -> poses[0] -> ... -> poses[n-1] -> start under the model
 * above (v mm/s, w rad/s). Returns it (s), or -1 on bad arguments. */
double vs_calib_motion_time(const vs_calib_pose_t *start, const vs_calib_pose_t *poses, int n,
                            double v_mmps, double w_radps);

#ifdef __cplusplus
}
#endif
#endif
