/* he/geom.h — the project's one geometry: rotations (SO(3) exp and log, unit quaternions) and
 * the camera look-at, in C with libm only (library hegeom). libvs, hecommon, the plant, the
 * tools and the tests call these; tools/hetools/geom.py is the same in Python, and
 * test/common/test_geom.py checks the two against each other.
 *
 * Conventions (libvs/include/vs.h, config/cameras.ini): matrices are row-major double[9];
 * rotation vectors are axis * angle in rad; quaternions are (w, x, y, z); a camera's R has rows
 * x (image right), y (image down), z (optical axis), all in W, so P' = R (P - c) (eq. 1).
 * Outputs come first; outputs may alias inputs; nothing allocates or keeps a pointer. */
#ifndef HE_GEOM_H
#define HE_GEOM_H

#ifdef __cplusplus
extern "C" {
#endif

/* Exp: R = the rotation by |w| rad about w (Rodrigues), exact to rounding also for tiny |w|
 * (Taylor terms below 1e-4 rad) and w = 0 (R = I). */
void he_so3_exp(double R[9], const double w[3]);

/* Log: the rotation vector w of the rotation R, angle |w| in [0, pi]. Accurate at every angle:
 * tiny ones through atan2 of the antisymmetric part, angles beyond pi/2 take the axis from the
 * symmetric part (at exactly pi either sign is a valid answer). R must be a rotation. */
void he_so3_log(double w[3], const double R[9]);

/* The angle (rad, in [0, pi]) of the rotation between Ra and Rb: |Log(Ra Rb^T)|. */
double he_so3_angle(const double Ra[9], const double Rb[9]);

/* The rotation of the quaternion q = (w, x, y, z); q need not be unit (it is normalised),
 * must not be zero. */
void he_quat_to_R(double R[9], const double q[4]);

/* The unit quaternion (w, x, y, z) of the rotation R, with w >= 0. */
void he_R_to_quat(double q[4], const double R[9]);

/* The rotation rows of a camera at c (W, mm) looking at look (W, mm), "up" (W) fixing the roll,
 * as config/cameras.ini builds them: z = unit(look - c), x = unit(z x up), y = z x x.
 * Returns 0, or -1 (R untouched) if |look - c| <= 1e-9 mm, |z x up| <= 1e-9 |up| (the axis
 * along up, or up = 0) or an input is not finite. */
int he_look_at(double R[9], const double c[3], const double look[3], const double up[3]);

/* The camera R_WC with its axes turned by the rotation vector w (W, rad) about its centre:
 * each axis a becomes Exp(w) a, so R_out = R Exp(w)^T (config/cameras.ini's bump_rot_deg). */
void he_camera_turn(double R_out[9], const double R[9], const double w[3]);

#ifdef __cplusplus
}
#endif
#endif
