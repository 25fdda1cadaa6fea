#include "tl_util.h"

#include <math.h>
#include <string.h>

void tl_seed(tl_rng_t *r, uint64_t seed) { r->s = seed * 0x9E3779B97F4A7C15ull + 12345; }

tl_rng_t tl_seeded(uint64_t seed) {
  tl_rng_t r;
  tl_seed(&r, seed);
  return r;
}
static uint64_t next(tl_rng_t *r) {  /* splitmix64 */
  uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double tl_uniform(tl_rng_t *r, double lo, double hi) {
  return lo + (hi - lo) * ((next(r) >> 11) * (1.0 / 9007199254740992.0));
}
double tl_gauss(tl_rng_t *r) {
  double u1 = tl_uniform(r, 1e-300, 1), u2 = tl_uniform(r, 0, 1);
  return sqrt(-2 * log(u1)) * cos(2 * M_PI * u2);
}
void tl_unit(tl_rng_t *r, double v[3]) {
  double n;
  do {
    for (int i = 0; i < 3; i++) v[i] = tl_gauss(r);
    n = tl_norm(v);
  } while (n < 1e-6);
  for (int i = 0; i < 3; i++) v[i] /= n;
}
double tl_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
void tl_cross(double o[3], const double a[3], const double b[3]) {
  double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  memcpy(o, t, sizeof t);
}
double tl_norm(const double a[3]) { return sqrt(tl_dot(a, a)); }
void tl_matvec(double o[3], const double R[9], const double v[3]) {
  double t[3];
  for (int i = 0; i < 3; i++) t[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
  memcpy(o, t, sizeof t);
}
void tl_move_point(double X[3], const vs_twist_t *tw, double dt) {
  double r[3] = {tw->w[0] * dt, tw->w[1] * dt, tw->w[2] * dt}, R[9], d[3];
  he_so3_exp(R, r);
  for (int i = 0; i < 3; i++) d[i] = X[i] - tw->a[i];
  tl_matvec(d, R, d);
  for (int i = 0; i < 3; i++) X[i] = tw->a[i] + d[i] + dt * tw->u[i];
}
void tl_move_dir(double V[3], const vs_twist_t *tw, double dt) {
  double r[3] = {tw->w[0] * dt, tw->w[1] * dt, tw->w[2] * dt}, R[9];
  he_so3_exp(R, r);
  tl_matvec(V, R, V);
}
void tl_motion_random(tl_motion_t *m, tl_rng_t *r, const double c[3], double t_max, double rot_max) {
  double k[3], d[3];
  tl_unit(r, k);
  double th = tl_uniform(r, 0, rot_max);
  for (int i = 0; i < 3; i++) k[i] *= th;
  he_so3_exp(m->R, k);
  tl_unit(r, d);
  double t = tl_uniform(r, 0, t_max);
  for (int i = 0; i < 3; i++) {
    m->t[i] = d[i] * t;
    m->c[i] = c[i];
  }
}
void tl_motion_point(double X[3], const tl_motion_t *m) {
  double d[3];
  for (int i = 0; i < 3; i++) d[i] = X[i] - m->c[i];
  tl_matvec(d, m->R, d);
  for (int i = 0; i < 3; i++) X[i] = m->c[i] + d[i] + m->t[i];
}
void tl_motion_dir(double V[3], const tl_motion_t *m) { tl_matvec(V, m->R, V); }
double tl_line_dist(const double X[3], const double d[3], const double v[3]) {
  double w[3], c[3];
  for (int i = 0; i < 3; i++) w[i] = X[i] - d[i];
  tl_cross(c, w, v);
  return tl_norm(c) / tl_norm(v);
}
void tl_rig_lab(vs_rig_t *rig) {
  const double c[2][3] = {{1000, -125, 200}, {1000, 125, 200}};
  const double look[3] = {350, 0, 170}, up[3] = {0, 0, 1};
  for (int i = 0; i < 2; i++) {
    double R[9];
    vs_camera_look_at(R, c[i], look, up);
    vs_camera_init_unit(&rig->cam[i], c[i], R);
  }
}
void tl_rig_perturb(vs_rig_t *out, const vs_rig_t *in, int cam, const double rot[3], const double shift[3]) {
  *out = *in;
  double R[9], c[3];
  he_camera_turn(R, in->cam[cam].R, rot);
  for (int i = 0; i < 3; i++) c[i] = in->cam[cam].c[i] + shift[i];
  vs_camera_init_unit(&out->cam[cam], c, R);
}
void tl_goal_lab(vs_geometry_t *g) {
  memset(g, 0, sizeof *g);
  const double P[3] = {350, 0, 170};
  const double lv[3] = {0.25, 0.3, 0.92}, mv[3] = {0.3, 0.6, -0.74};
  double nl = tl_norm(lv), nm = tl_norm(mv);
  for (int i = 0; i < 3; i++) {
    g->target[0][i] = P[i];
    g->target[1][i] = P[i] + 80 * lv[i] / nl;
    g->target[2][i] = P[i] + 70 * mv[i] / nm;
    g->line_d[0][i] = P[i];
    g->line_d[1][i] = P[i];
    g->line_v[0][i] = lv[i] / nl;
    g->line_v[1][i] = mv[i] / nm;
    g->tool[i] = P[i];
    g->a[i] = P[i];
  }
}
