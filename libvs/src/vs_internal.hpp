// Internal helpers of libvs (C++17, Eigen, fixed-size only). Not part of the API.
#pragma once
// GCC 12 reports false maybe-uninitialized warnings inside Eigen's fixed-size SVD.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Dense>
#include <cmath>
#include "he/geom.h"
#include "vs.h"

namespace vs {

using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;
using RowM3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using M23 = Eigen::Matrix<double, 2, 3>;
using R6 = Eigen::Matrix<double, 1, 6>;
using M36 = Eigen::Matrix<double, 3, 6>;
// Jacobians of up to VS_MAX_ROWS rows: max-size fixed storage, so never on the heap.
using MJ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, VS_MAX_ROWS, 6>;
using VE = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, VS_MAX_ROWS, 1>;

inline V3 v3(const double *p) { return V3(p[0], p[1], p[2]); }
inline void put3(double *o, const V3 &v) { o[0] = v.x(); o[1] = v.y(); o[2] = v.z(); }
inline M3 m3(const double *r) { return Eigen::Map<const RowM3>(r); }
inline void putm3(double *o, const M3 &m) {
  Eigen::Map<RowM3> mo(o);
  mo = m;
}
inline bool fin(double x) { return std::isfinite(x); }
inline bool fin3(const double *p) { return fin(p[0]) && fin(p[1]) && fin(p[2]); }
inline bool finv(const double *p, int n) {
  for (int i = 0; i < n; i++)
    if (!fin(p[i])) return false;
  return true;
}
inline M3 sk(const V3 &v) {
  M3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}
// R of a camera, in place (row-major, not copied).
inline Eigen::Map<const RowM3> camR(const vs_camera_t &c) { return Eigen::Map<const RowM3>(c.R); }
inline V3 camC(const vs_camera_t &c) { return v3(c.c); }

// The number of error rows of a skill kind (vs.h's vs_skill_kind_t comments).
inline int skill_rows(int kind) {
  switch (kind) {
    case VS_SKILL_POSITION:
    case VS_SKILL_HOLD:
    case VS_SKILL_ALIGN: return 4;
    case VS_SKILL_ALIGN_POINT: return 5;
    default: return 6;
  }
}

// Exp: rotation by angle |r| about r (he/geom.h).
inline M3 rotvec(const V3 &r) {
  double w[3] = {r.x(), r.y(), r.z()}, R[9];
  he_so3_exp(R, w);
  return m3(R);
}

// eq. 1 with its Jacobian d p / d P (2x3).
int project_point(V2 &p, M23 *J, const vs_camera_t &cam, const V3 &P);
// eq. 2-3 with the unnormalised m = R (Lv x (Ld - c)).
int project_line(V3 &l, V3 *m_out, const vs_camera_t &cam, const V3 &Ld, const V3 &Lv);
// Jacobian of the normalisation l = m / |m_xy| (the report's N(m), corrected).
M3 norm_jac(const V3 &m);
// d m / d q for a line (Ld; Lv) on the tool rotating about a (eq. 13), 3x6.
M36 line_m_jac(const vs_camera_t &cam, const V3 &Ld, const V3 &Lv, const V3 &a);
// r^T d m / d q of line_m_jac for one row vector r (3), by cross products: 1x6.
R6 line_row_jac(const vs_camera_t &cam, const V3 &Ld, const V3 &Lv, const V3 &a, const V3 &r);
// d p / d q for a tool point X rotating about a, 2x6.
Eigen::Matrix<double, 2, 6> point_q_jac(const M23 &G, const V3 &X, const V3 &a);

// The eigenvalues d[0..n-1] (unsorted) of the symmetric a (n x n, n <= 6, both triangles set;
// overwritten): Householder tridiagonalisation and implicit QL with Wilkinson shifts. False if
// the iteration did not converge or a value is not finite.
bool sym_eigenvalues(double d[6], double a[6][6], int n);
// A = P^T L U of a 6x6 by partial pivoting (row-major factors in lu, the row swaps in perm).
struct Lu6 {
  double lu[6][6];
  int perm[6];
  // False if a pivot is zero or not finite (A singular to working precision).
  bool compute(const Eigen::Matrix<double, 6, 6> &A);
  // x = A^-1 b.
  void solve(double x[6], const double b[6]) const;
};

// vs_point_update (eq. 17) on arguments already checked (X finite, obs finite where observed,
// the feed-forward finite, dt >= 0, 0 < k3 <= 1): X updated, or an error and X as it was.
int point_update(V3 &X, const vs_rig_t &rig, const vs_point_obs_t &obs, const double *u_opt,
                 const double *w_opt, const double *a_opt, double dt, double k3);
int triangulate(V3 &P, double *cond, const vs_rig_t &rig, const vs_point_obs_t &o);
int line_dir_closed(V3 &Lv, const vs_rig_t &rig, const vs_line_obs_t &o, const V3 &Ld);
int line_sign(int &sigma, const vs_rig_t &rig, const vs_line_obs_t &o, const V3 &Ld, const V3 &Lv);
int camera_check(const vs_camera_t &c);
int rig_check(const vs_rig_t &r);
// The proportional gain for the error norm e_norm: k1, or the adaptive schedule (vs_gain.cpp).
double k1_scheduled(const vs_skill_params_t &p, double e_norm);
// The adaptive gain's fields of p are in range (k1_slope >= 0; k1_inf > 0 when it is on).
bool gain_params_ok(const vs_skill_params_t &p);

}  // namespace vs
