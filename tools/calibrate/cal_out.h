/* cal_out.h — what handeye-calib-solve writes: a cameras file in config/cameras.ini's format
 * (checked by reloading it) and JSON helpers. */
#ifndef CAL_OUT_H
#define CAL_OUT_H
#include <stddef.h>
#include <stdio.h>

#include "vs.h"

/* Writes rig as [nominal.camera0] and [nominal.camera1] (width, height, fx_px, fy_px, cx_px,
 * cy_px, k1, k2, p1, p2, c_mm, look_at_mm = c + 1000 z, up = -y: config/cameras.ini builds
 * x = unit(z x up) = x and y = z x x = y from them, so R is represented exactly), after the
 * given comment lines ("# " is prepended). Writes path.tmp, reloads it with he/camera_cfg.h and
 * compares (R and c to 1e-9, the intrinsics exactly), then renames it to path. Returns 0, or -1
 * with a message in err (and nothing at path). */
int cal_write_cameras(const char *path, const vs_rig_t *rig, const int size[2][2],
                      const char *const *comments, int ncomments, char *err, size_t errlen);

/* The shortest %g text (15 to 17 digits) that reads back to exactly v; buf of 32 bytes. */
const char *cal_g(char buf[32], double v);

/* JSON: a string with escapes, an array of n numbers (cal_g). */
void cal_json_str(FILE *f, const char *s);
void cal_json_vec(FILE *f, const double *v, int n);
#endif
