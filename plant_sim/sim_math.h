/* sim_math.h — the small fixed-size linear algebra plant_sim needs (3-vectors, 3x3 matrices,
 * rigid transforms, one dense solve); rotations (exp, log, quaternions) are he/geom.h's.
 * Header-only, no allocation. Matrices are row-major
 * double[9]; a rigid transform sim_tf_t maps x to R x + p. */
#ifndef SIM_MATH_H
#define SIM_MATH_H
#include <math.h>
#include <string.h>

#include "he/geom.h"

typedef struct {
  double R[9];   /* rotation, row-major */
  double p[3];   /* translation */
} sim_tf_t;

static inline void sim_v3_set(double o[3], double x, double y, double z) { o[0] = x; o[1] = y; o[2] = z; }
static inline double sim_v3_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline double sim_v3_norm(const double a[3]) { return sqrt(sim_v3_dot(a, a)); }
static inline void sim_v3_cross(const double a[3], const double b[3], double o[3])
{
  double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  memcpy(o, t, sizeof t);
}
static inline void sim_v3_sub(const double a[3], const double b[3], double o[3]) { for (int i = 0; i < 3; i++) o[i] = a[i] - b[i]; }
static inline void sim_v3_add(const double a[3], const double b[3], double o[3]) { for (int i = 0; i < 3; i++) o[i] = a[i] + b[i]; }
static inline void sim_v3_axpy(double s, const double a[3], double o[3]) { for (int i = 0; i < 3; i++) o[i] += s * a[i]; }
static inline void sim_v3_scale(double s, const double a[3], double o[3]) { for (int i = 0; i < 3; i++) o[i] = s * a[i]; }

/* o = A b */
static inline void sim_m3_mulv(const double A[9], const double b[3], double o[3])
{
  double t[3];
  for (int i = 0; i < 3; i++) t[i] = A[3 * i] * b[0] + A[3 * i + 1] * b[1] + A[3 * i + 2] * b[2];
  memcpy(o, t, sizeof t);
}
/* O = A B */
static inline void sim_m3_mul(const double A[9], const double B[9], double O[9])
{
  double t[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) t[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
  memcpy(O, t, sizeof t);
}
/* O = A B^T */
static inline void sim_m3_mul_bt(const double A[9], const double B[9], double O[9])
{
  double t[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) t[3 * i + j] = A[3 * i] * B[3 * j] + A[3 * i + 1] * B[3 * j + 1] + A[3 * i + 2] * B[3 * j + 2];
  memcpy(O, t, sizeof t);
}
static inline void sim_m3_identity(double O[9])
{
  static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(O, I, sizeof I);
}

/* Rotation from roll-pitch-yaw (rad): R = Rz(yaw) Ry(pitch) Rx(roll). */
static inline void sim_rpy_to_R(const double rpy[3], double R[9])
{
  double x[3] = {rpy[0], 0, 0}, y[3] = {0, rpy[1], 0}, z[3] = {0, 0, rpy[2]}, Rx[9], Ry[9], Rz[9];
  he_so3_exp(Rx, x); he_so3_exp(Ry, y); he_so3_exp(Rz, z);
  sim_m3_mul(Ry, Rx, R);
  sim_m3_mul(Rz, R, R);
}

static inline void sim_tf_identity(sim_tf_t *T) { sim_m3_identity(T->R); sim_v3_set(T->p, 0, 0, 0); }
/* O = A B (apply B first). O may alias A or B. */
static inline void sim_tf_mul(const sim_tf_t *A, const sim_tf_t *B, sim_tf_t *O)
{
  sim_tf_t t;
  sim_m3_mul(A->R, B->R, t.R);
  sim_m3_mulv(A->R, B->p, t.p);
  sim_v3_add(t.p, A->p, t.p);
  *O = t;
}
static inline void sim_tf_apply(const sim_tf_t *T, const double x[3], double o[3])
{
  double t[3];
  sim_m3_mulv(T->R, x, t);
  sim_v3_add(t, T->p, o);
}

/* Solves A x = b for an n x n row-major A (n <= 8) by Gaussian elimination with partial
 * pivoting; A and b are overwritten. Returns 0, or -1 if A is singular to working precision. */
static inline int sim_solve(double *A, double *b, int n, double *x)
{
  for (int k = 0; k < n; k++) {
    int piv = k;
    for (int i = k + 1; i < n; i++)
      if (fabs(A[i * n + k]) > fabs(A[piv * n + k])) piv = i;
    if (fabs(A[piv * n + k]) < 1e-300) return -1;
    if (piv != k) {
      for (int j = 0; j < n; j++) { double t = A[k * n + j]; A[k * n + j] = A[piv * n + j]; A[piv * n + j] = t; }
      double t = b[k]; b[k] = b[piv]; b[piv] = t;
    }
    for (int i = k + 1; i < n; i++) {
      double f = A[i * n + k] / A[k * n + k];
      for (int j = k; j < n; j++) A[i * n + j] -= f * A[k * n + j];
      b[i] -= f * b[k];
    }
  }
  for (int i = n - 1; i >= 0; i--) {
    double s = b[i];
    for (int j = i + 1; j < n; j++) s -= A[i * n + j] * x[j];
    x[i] = s / A[i * n + i];
  }
  return 0;
}
#endif
