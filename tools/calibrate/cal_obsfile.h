/* cal_obsfile.h — the observation file of handeye-calib-solve (docs/libvs.md, "Calibration"):
 *
 *   # a comment (anywhere on a line)
 *   point NAME X Y Z                    nominal tool point offset, tool frame, mm
 *   pose ID PX PY PZ QW QX QY QZ        arm pose ID (integer >= 0): TCP, W, mm; tool -> W quaternion
 *   obs ID NAME CAM U V                 point NAME tracked in camera CAM (0 or 1) at pose ID, px
 *
 * Lines may come in any order; every NAME and ID an obs line names must be defined somewhere in
 * the file; a (pose, point, camera) appears at most once. */
#ifndef CAL_OBSFILE_H
#define CAL_OBSFILE_H
#include <stdbool.h>
#include <stddef.h>

#include "vs_calib.h"

#define CAL_NAME_MAX 64

typedef struct {
  int npoint;
  char name[VS_CALIB_MAX_POINTS][CAL_NAME_MAX];
  const char *name_ptr[VS_CALIB_MAX_POINTS];  /* name[j], for vs_calib_problem_t.point_name */
  double X[VS_CALIB_MAX_POINTS][3];           /* tool frame, mm */
  int npose;
  long long *pose_id;                         /* npose: the file's IDs */
  vs_calib_pose_t *pose;                      /* npose, quaternions normalised */
  int nobs;
  vs_calib_obs_t *obs;                        /* nobs, indices into pose[] and X[] */
  int *obs_line;                              /* nobs: the line of each observation */
} cal_data_t;

/* Reads path. Returns 0, or -1 with "path:line: what was wrong" in err (errlen bytes); d is
 * then empty (nothing to free, but cal_data_fini is harmless). Free with cal_data_fini. */
int cal_data_load(cal_data_t *d, const char *path, char *err, size_t errlen);
void cal_data_fini(cal_data_t *d);

/* Reads only the point lines of path (other valid lines are ignored). Same returns. */
int cal_points_load(cal_data_t *d, const char *path, char *err, size_t errlen);

/* The front-face corners <object>.bl .br .tr .tl of the plate [object.<object>] of a scene file
 * (config/scene.ini: origin_mm, rpy_deg, width_mm, height_mm; attach = tool) as tool points.
 * Returns 0 or -1 with "path: what" in err. */
int cal_points_from_scene(cal_data_t *d, const char *path, const char *object, char *err,
                          size_t errlen);
#endif
