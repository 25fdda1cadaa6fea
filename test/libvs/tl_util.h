/* Helpers of test_libvs: seeded random numbers, small vector math, rigs and scenes (rotations
 * are he/geom.h's). */
#ifndef TL_UTIL_H
#define TL_UTIL_H
#include <stdint.h>

#include "he/geom.h"
#include "vs.h"

typedef struct {
  uint64_t s;
} tl_rng_t;
void tl_seed(tl_rng_t *r, uint64_t seed);
/* A generator seeded with seed (tl_seed). */
tl_rng_t tl_seeded(uint64_t seed);
double tl_uniform(tl_rng_t *r, double lo, double hi);
double tl_gauss(tl_rng_t *r);
void tl_unit(tl_rng_t *r, double v[3]);

double tl_dot(const double a[3], const double b[3]);
void tl_cross(double o[3], const double a[3], const double b[3]);
double tl_norm(const double a[3]);
void tl_matvec(double o[3], const double R[9], const double v[3]);
/* rigid motion of a tool by a twist (u, w about a) over dt, exactly: X <- a + R(X - a) + dt u */
void tl_move_point(double X[3], const vs_twist_t *tw, double dt);
void tl_move_dir(double V[3], const vs_twist_t *tw, double dt);
/* a random rigid displacement (rotation <= rot_max rad about centre, translation <= t_max) */
typedef struct {
  double R[9], t[3], c[3];
} tl_motion_t;
void tl_motion_random(tl_motion_t *m, tl_rng_t *r, const double c[3], double t_max, double rot_max);
void tl_motion_point(double X[3], const tl_motion_t *m);
void tl_motion_dir(double V[3], const tl_motion_t *m);
double tl_line_dist(const double X[3], const double d[3], const double v[3]);

/* The lab's nominal rig (config/cameras.ini, unit-focal): cams at x = 1000, y = -+125, z = 200
 * looking at (350, 0, 170). */
void tl_rig_lab(vs_rig_t *rig);
/* The same rig with camera 1 rotated by rot (rotation vector, rad) about its centre and moved by
 * shift (mm). */
void tl_rig_perturb(vs_rig_t *out, const vs_rig_t *in, int cam, const double rot[3], const double shift[3]);
/* A goal geometry for every skill in front of the lab rig (lines meet at P). */
void tl_goal_lab(vs_geometry_t *g);
#endif
