/* The numeric check of 4.1: the boundary of the 2-D stability map (vs_stability_2d) against the
 * analytic curves eq. 27-30 (and 31-32 for coordinated vergence). Shared by tools/stability-map
 * and test_libvs. */
#ifndef STAB2D_CHECK_H
#define STAB2D_CHECK_H
#include "vs.h"

/* The report's 2-D setup for an error dth: calibration C = cameras parallel (th = 0) at x = -+1
 * (l = 2); the TRUE cameras rotated so that dth1 = dth, dth2 = -dth (coordinated, 4.1), with
 * dth_i = th_i(calibrated) - th_i(true) in the report's sign (see docs/libvs.md). */
void stab2d_setup(vs_cam2d_t *true_cam, vs_cam2d_t *cal_cam, double dth);

/* Distance of (x, z) from the nearest curve of eq. 27-30 (det M = 0) for dth1 = dth, dth2 = -dth. */
double stab2d_dist_det(double x, double z, double dth);
/* ... and from eq. 31-32 (tr M = 0, coordinated case). */
double stab2d_dist_tr(double x, double z, double dth);

typedef struct {
  int n_boundary;    /* grid cells where det M changes sign */
  int n_stab_edges;  /* cells where the stable flag changes */
  double max_dist;   /* largest distance of a det-boundary cell centre from eq. 27-30 */
  double max_dist_stab; /* largest distance of a stability-boundary cell from eq. 27-32 */
  double step;       /* grid step */
} stab2d_result_t;

/* Scans x in [-3, 3], z in (0, 6] with the given step. Returns 0 or a negative VS_E_*. */
int stab2d_check(stab2d_result_t *res, double dth, double step);
#endif
