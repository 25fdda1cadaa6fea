/* Helpers of test_calib: the shipped lab as a calibration scenario (config/cameras.ini, the tool
 * disk of config/scene.ini at the home pose of docs/plant_sim.md), observations through libvs's
 * own camera model (vs_project_point, vs_camera_point_to_pixel), errors against truth. */
#ifndef TC_SCENE_H
#define TC_SCENE_H
#include "tl_util.h"
#include "vs_calib.h"

#define TC_NPOINT 4
extern const char *const TC_POINT_NAME[TC_NPOINT];  /* tool.bl, tool.br, tool.tr, tool.tl */
extern const double TC_X_T[TC_NPOINT][3];           /* their offsets in the tool frame, mm */
extern const vs_calib_pose_t TC_HOME;               /* the shipped home: TCP, W's axes */

/* Loads [<kind>.camera0/1] of config/cameras.ini (under $HANDEYE_ROOT, else "."), sizes[i] =
 * (width, height). Returns 0 or -1 (message on stderr). */
int tc_rig_load(vs_rig_t *rig, int size[2][2], const char *kind);
/* c += dc (W, mm), axes turned by rot (rotation vector, W, rad) about the centre, fx, fy *= f. */
void tc_cam_perturb(vs_camera_t *c, const double dc[3], const double rot[3], double f);
/* Pixel of the W point P in cam through libvs's camera model; 0, or the projection's error. */
int tc_pixel(double *u, double *v, const vs_camera_t *cam, const double P[3]);
/* W position of tool point X at pose. */
void tc_world(double P[3], const vs_calib_pose_t *pose, const double X[3]);
/* Observations of every point at every pose in both cameras of rig, plus Gaussian noise of
 * sigma px on u and v; points outside [0, size - 1] are missing. Returns the count (<= max). */
int tc_observe(vs_calib_obs_t *obs, int max, const vs_rig_t *rig, const int size[2][2],
               const vs_calib_pose_t *poses, int npose, const double X[][3], int npoint,
               double sigma, tl_rng_t *rng);
/* The calibration problem of the shipped tool points (TC_X_T, TC_POINT_NAME) from start, the
 * poses and the observations (the arrays are referenced, not copied). */
vs_calib_problem_t tc_problem(const vs_rig_t *start, const vs_calib_pose_t *poses, int np,
                              const vs_calib_obs_t *obs, int no);
/* |c - c_true| (mm), angle of R R_true^T (deg), (fx - fx_true) / fx_true (%). */
void tc_cam_error(double *dc_mm, double *rot_deg, double *focal_pct, const vs_camera_t *a,
                  const vs_camera_t *truth);
/* The frames a tracker at hz sees while the arm moves start -> poses -> start along straight
 * segments at v mm/s and w rad/s (each segment at the time max(|dp|/v, |dth|/w)), poses included.
 * Returns the count (<= max). */
int tc_path_frames(vs_calib_pose_t *out, int max, const vs_calib_pose_t *start,
                   const vs_calib_pose_t *poses, int n, double v, double w, double hz);
/* The rotation vector of Rb Ra^T (rad). */
void tc_rel_rotvec(double r[3], const double Ra[9], const double Rb[9]);
#endif
