/* vs_calib_online.h — one camera's extrinsics refined from tracked points at known places: the
 * online calibration's solve (the daemon's dmn_online.c). The residual and the increments are
 * those of vs_calib_solve (vs_calib.h) with the intrinsics and the tool points fixed: with the
 * tool known, the two cameras do not share an unknown, and each is a 6-parameter problem
 * (centre increment along the camera's own axes, c <- c + R^T dc; rotation increment in the
 * camera frame, R <- Exp(d) R).
 *
 * Fixed-size: nothing allocates, at most VS_CALIB_ONLINE_MAX_OBS observations and opt->max_iter
 * iterations, so the cost is bounded (a control cycle may call it). Outputs are caller-owned;
 * nothing is kept. No exception crosses this boundary. Conventions of vs.h (mm, rad, W).
 * Functions return 0 or a negative vs_err_t.
 */
#ifndef VS_CALIB_ONLINE_H
#define VS_CALIB_ONLINE_H

#include "vs.h"

#ifdef __cplusplus
extern "C" {
#endif

#define VS_CALIB_ONLINE_MAX_OBS 512   /* point observations per solve */

/* One tracked point: where it is (W, mm: the arm's pose applied to the tool point's offset)
 * and where the camera saw it (px, the distorted image as the tracker publishes it). */
typedef struct {
  double P_W_mm[3];
  double u_px, v_px;
} vs_calib_online_obs_t;

typedef struct {
  double huber_px;        /* Huber threshold on |r| of a point, px (> 0) */
  int max_iter;           /* Levenberg-Marquardt iterations at most (1..100) */
} vs_calib_online_options_t;

typedef struct {
  vs_camera_t cam;        /* the refined camera (intrinsics as given) */
  double rms_initial_px;  /* sqrt(mean |r|^2) over the observations at the given camera, px */
  double rms_px;          /* ... at the refined camera */
  double cond;            /* condition number of the column-scaled 2n x 6 Jacobian at the refined
                           * camera (1e300 when a combination is not determined) */
  int iterations;         /* damped solves, accepted or not */
  int n;                  /* observations used */
} vs_calib_online_result_t;

/* Defaults: huber_px = 2, max_iter = 15. */
void vs_calib_online_options_default(vs_calib_online_options_t *o);

/* Refines cam from the n observations (3..VS_CALIB_ONLINE_MAX_OBS): minimises the Huber cost of
 * r = pi(P_W) - (u, v) by Levenberg-Marquardt (Marquardt damping on diag(J^T W J)) from cam.
 * Returns 0, VS_E_ARG (NULL, n out of range, bad options), VS_E_NONFINITE, VS_E_CAMERA (cam
 * invalid), VS_E_BEHIND (a point behind the camera at the start); on an error out is zero. */
int vs_calib_online_solve(vs_calib_online_result_t *out, const vs_camera_t *cam,
                          const vs_calib_online_obs_t *obs, int n,
                          const vs_calib_online_options_t *opt);

/* The RMS of |r| (px) of the n observations (1..VS_CALIB_ONLINE_MAX_OBS) at cam, and with
 * cond_opt (may be NULL) the condition number of the column-scaled Jacobian there. Returns 0,
 * VS_E_ARG, VS_E_NONFINITE, VS_E_CAMERA, VS_E_BEHIND. */
int vs_calib_online_rms(double *rms_px, double *cond_opt, const vs_camera_t *cam,
                        const vs_calib_online_obs_t *obs, int n);

#ifdef __cplusplus
}
#endif
#endif
