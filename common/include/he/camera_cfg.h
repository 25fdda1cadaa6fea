/* he/camera_cfg.h — the camera sections of config/cameras.ini, read the same way by handeyed
 * (the [nominal.cameraN] calibration) and plant_sim (the [true.cameraN] cameras).
 *
 * Frames and conventions are those of config/cameras.ini and eq. 1 of the report: R_WC has rows
 * x_i (image right), y_i (image down), z_i (optical axis), all in W; P' = R (P - c). */
#ifndef HE_CAMERA_CFG_H
#define HE_CAMERA_CFG_H
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int width, height;           /* px */
  double fx_px, fy_px;         /* focal lengths, px */
  double cx_px, cy_px;         /* principal point, px (pixel-centre origin) */
  double k1, k2, p1, p2;       /* OpenCV radial/tangential distortion */
  double c_mm[3];              /* camera centre, W, mm (before the bump) */
  double look_at_mm[3];        /* point on the optical axis, W, mm (before the bump) */
  double up[3];                /* world up used to fix the roll */
  double bump_mm[3];           /* [true.*] only: extra translation, W, mm */
  double bump_rot_deg[3];      /* [true.*] only: extra rotation vector, W, deg, about the centre */
} he_camera_cfg_t;

/* Loads section "<kind>.camera<index>" (kind "nominal" or "true") of path; bump keys are
 * accepted (and required) only for kind "true". Other sections of the file are ignored.
 * overrides: "section.key=value" strings, those for other sections are ignored.
 * Returns 0, or -1 with a message naming file, line and key in err. */
int he_camera_cfg_load(he_camera_cfg_t *out, const char *path, const char *kind, int index,
                       const char *const *overrides, int noverrides, char *err, size_t errlen);

/* The camera's pose in W after the bump: centre c_mm[3] and R_WC[9] (row-major, rows x_i, y_i,
 * z_i). Returns 0, or -1 if the pose is degenerate (look_at = c, or the axis parallel to up). */
int he_camera_cfg_pose(const he_camera_cfg_t *cfg, double c_mm[3], double R_WC[9]);

#ifdef __cplusplus
}
#endif
#endif
