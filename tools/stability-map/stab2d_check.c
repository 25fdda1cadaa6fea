#include "stab2d_check.h"

#include <math.h>

void stab2d_setup(vs_cam2d_t *true_cam, vs_cam2d_t *cal_cam, double dth) {
  cal_cam->l = 2;
  cal_cam->th1 = 0;
  cal_cam->th2 = 0;
  true_cam->l = 2;
  /* vs_cam2d_t angles turn the optical axis toward +x; camera 1 is at x = -1, so th1 > 0 turns
   * it toward camera 2: dth > 0 = the true cameras verge more than calibrated (4.1's
   * dth1 - dth2 > 0). */
  true_cam->th1 = dth;
  true_cam->th2 = -dth;
}

static double dist_line(double x, double z, double x0, double slope) {
  /* line z = slope (x - x0) */
  return fabs(z - slope * (x - x0)) / sqrt(1 + slope * slope);
}
static double dist_circle(double x, double z, double cz, double r) {
  return fabs(hypot(x, z - cz) - fabs(r));
}

double stab2d_dist_det(double x, double z, double dth) {
  double d1 = dth, d2 = -dth;
  double m = fabs(z);                                    /* eq. 27 */
  m = fmin(m, dist_line(x, z, 1, tan(d1)));              /* eq. 28 */
  /* eq. 29 as printed is P_z = -tan(dth2)(P_x + 1): the mirror image of eq. 28 is
   * P_z = tan(dth2)(P_x + 1) (found numerically, see docs/libvs.md) */
  m = fmin(m, dist_line(x, z, -1, tan(d2)));             /* eq. 29, corrected */
  double dd = d1 - d2;                                   /* eq. 30 */
  m = fmin(m, dist_circle(x, z, 1 / tan(dd), 1 / sin(dd)));
  return m;
}

double stab2d_dist_tr(double x, double z, double dth) {
  double m = fabs(z - tan(dth));                          /* eq. 31 */
  m = fmin(m, dist_circle(x, z, 1 / tan(dth), 1 / sin(dth))); /* eq. 32 */
  return m;
}

/* cell class: 1 stable, 0 not stable, -1 undefined (point behind a true camera) */
static int cls(const vs_cam2d_t *tc, const vs_cam2d_t *cc, double x, double z, double *det) {
  double M[4];
  int s = vs_stability_2d(M, tc, cc, x, z);
  *det = M[0] * M[3] - M[1] * M[2];
  return s < 0 ? -1 : s;
}

int stab2d_check(stab2d_result_t *res, double dth, double step) {
  vs_cam2d_t tc, cc;
  stab2d_setup(&tc, &cc, dth);
  res->n_boundary = res->n_stab_edges = 0;
  res->max_dist = res->max_dist_stab = 0;
  res->step = step;
  int nx = (int)(6 / step), nz = (int)(6 / step);
  for (int i = 0; i < nx; i++)
    for (int k = 0; k < nz; k++) {
      double x = -3 + (i + 0.5) * step, z = (k + 0.5) * step;
      double d0, dx, dz;
      int s = cls(&tc, &cc, x, z, &d0);
      int sx = cls(&tc, &cc, x + step, z, &dx);
      int sz = cls(&tc, &cc, x, z + step, &dz);
      for (int dir = 0; dir < 2; dir++) {
        int s2 = dir ? sz : sx;
        double d2 = dir ? dz : dx;
        double cx = dir ? x : x + step / 2, cz = dir ? z + step / 2 : z;
        if (s >= 0 && s2 >= 0 && (d0 > 0) != (d2 > 0)) { /* det M changes sign */
          res->n_boundary++;
          double d = stab2d_dist_det(cx, cz, dth);
          if (d > res->max_dist) res->max_dist = d;
        }
        if ((s == 1) != (s2 == 1)) { /* the stable region's edge */
          res->n_stab_edges++;
          double d = fmin(stab2d_dist_det(cx, cz, dth), stab2d_dist_tr(cx, cz, dth));
          if (d > res->max_dist_stab) res->max_dist_stab = d;
        }
      }
    }
  return 0;
}
