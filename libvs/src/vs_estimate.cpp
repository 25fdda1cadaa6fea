// Estimation (3.2): triangulation (eq. 14-16), sequential points (eq. 17), line direction
// (eq. 18, 21, 22) with the sign rule, centre of rotation (absolute orientation), tool offset.
#include "vs_internal.hpp"

using namespace vs;

namespace vs {

namespace {
using M43 = Eigen::Matrix<double, 4, 3>;

// Only what is observed must be finite (a lost camera's values are ignored).
bool obs_finite(const vs_point_obs_t &o) {
  return (o.lost[0] || finv(o.x[0], 2)) && (o.lost[1] || finv(o.x[1], 2));
}
bool obs_finite(const vs_line_obs_t &o) {
  return (o.lost[0] || finv(o.l[0], 3)) && (o.lost[1] || finv(o.l[1], 3));
}
bool both(const vs_point_obs_t &o) { return !o.lost[0] && !o.lost[1]; }
bool both(const vs_line_obs_t &o) { return !o.lost[0] && !o.lost[1]; }

// eq. 14-15: A P = b for the two cameras.
void build_A(M43 &A, Eigen::Vector4d &b, const vs_rig_t &rig, const vs_point_obs_t &o) {
  for (int i = 0; i < 2; i++) {
    const auto R = camR(rig.cam[i]);
    A.row(2 * i) = R.row(2) * o.x[i][0] - R.row(0);
    A.row(2 * i + 1) = R.row(2) * o.x[i][1] - R.row(1);
    b.segment<2>(2 * i) = A.middleRows<2>(2 * i) * camC(rig.cam[i]);
  }
}

// A# = (A^T A)^-1 A^T via the SVD, with the baseline test.
int left_inverse(Eigen::Matrix<double, 3, 4> &Ap, double *cond, const M43 &A) {
  Eigen::JacobiSVD<M43> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const V3 &s = svd.singularValues();
  double c = s(2) > 0 ? s(0) / s(2) : 1e300;
  if (cond) *cond = fin(c) ? c : 1e300;
  if (!(s(2) > 0) || !(c < 1e8)) return VS_E_BASELINE;
  Ap = svd.matrixV() * s.cwiseInverse().asDiagonal() * svd.matrixU().leftCols<3>().transpose();
  return VS_OK;
}

// x = A# r (A# of left_inverse, with its baseline test) by modified Gram-Schmidt on [A | r]:
// A = Q R, x = R^-1 Q^T r. The Frobenius condition |R| |R^-1| bounds the 2-norm one from
// above, so a bound under 1e8 passes left_inverse's test too; above it, left_inverse decides.
int left_solve(V3 &x, const M43 &A, const Eigen::Vector4d &r) {
  Eigen::Vector4d q[3], z = r;
  M3 R = M3::Zero();
  V3 zq = V3::Zero();
  for (int j = 0; j < 3; j++) {
    q[j] = A.col(j);
    for (int k = 0; k < j; k++) {
      R(k, j) = q[k].dot(q[j]);
      q[j] -= R(k, j) * q[k];
    }
    R(j, j) = q[j].norm();
    if (!(R(j, j) > 0)) break;
    q[j] /= R(j, j);
    zq(j) = q[j].dot(z);
    z -= zq(j) * q[j];
  }
  if (R(0, 0) > 0 && R(1, 1) > 0 && R(2, 2) > 0) {
    M3 Ri = M3::Zero();  // R^-1, upper triangular
    Ri(0, 0) = 1 / R(0, 0);
    Ri(1, 1) = 1 / R(1, 1);
    Ri(2, 2) = 1 / R(2, 2);
    Ri(0, 1) = -R(0, 1) * Ri(1, 1) * Ri(0, 0);
    Ri(1, 2) = -R(1, 2) * Ri(2, 2) * Ri(1, 1);
    Ri(0, 2) = -(R(0, 1) * Ri(1, 2) + R(0, 2) * Ri(2, 2)) * Ri(0, 0);
    double c = R.norm() * Ri.norm();
    if (c < 1e8) {
      x = Ri * zq;
      return VS_OK;
    }
  }
  Eigen::Matrix<double, 3, 4> Ap;
  int rc = left_inverse(Ap, nullptr, A);
  if (!rc) x = Ap * r;
  return rc;
}
}  // namespace

int triangulate(V3 &P, double *cond, const vs_rig_t &rig, const vs_point_obs_t &o) {
  if (!both(o)) return VS_E_UNOBSERVED;
  if (!obs_finite(o)) return VS_E_NONFINITE;
  M43 A;
  Eigen::Vector4d b;
  build_A(A, b, rig, o);
  Eigen::Matrix<double, 3, 4> Ap;
  int rc = left_inverse(Ap, cond, A);
  if (rc) return rc;
  V3 X = Ap * b;  // eq. 16
  if (!X.allFinite()) return VS_E_NONFINITE;
  for (int i = 0; i < 2; i++)
    if (!(((X - camC(rig.cam[i])).dot(camR(rig.cam[i]).row(2).transpose())) > 1e-9))
      return VS_E_BEHIND;
  P = X;
  return VS_OK;
}

namespace {
// The images h_i(L) of a line in both cameras (eq. 2-3).
int line_images(V3 h[2], const vs_rig_t &rig, const V3 &Ld, const V3 &Lv) {
  for (int i = 0; i < 2; i++) {
    int rc = project_line(h[i], nullptr, rig.cam[i], Ld, Lv);
    if (rc) return rc;
  }
  return VS_OK;
}

// 3.2's sign rule, stated on the normals: h_i(L) . l_i must have the same sign in both cameras
// (equivalent to s_1 s_2 > 0 of the report); sigma is that sign.
int sign_of(int &sigma, const V3 h[2], const vs_line_obs_t &o) {
  int sg[2];
  for (int i = 0; i < 2; i++) {
    double d = h[i].head<2>().dot(V2(o.l[i][0], o.l[i][1]));
    sg[i] = d >= 0 ? 1 : -1;
  }
  if (sg[0] != sg[1]) return VS_E_SIGN;
  sigma = sg[0];
  return VS_OK;
}
}  // namespace

int line_sign(int &sigma, const vs_rig_t &rig, const vs_line_obs_t &o, const V3 &Ld, const V3 &Lv) {
  V3 h[2];
  int rc = line_images(h, rig, Ld, Lv);
  return rc ? rc : sign_of(sigma, h, o);
}

int line_dir_closed(V3 &Lv, const vs_rig_t &rig, const vs_line_obs_t &o, const V3 &Ld) {
  if (!both(o)) return VS_E_UNOBSERVED;
  if (!obs_finite(o) || !Ld.allFinite()) return VS_E_NONFINITE;
  V3 n1 = camR(rig.cam[0]).transpose() * v3(o.l[0]);
  V3 n2 = camR(rig.cam[1]).transpose() * v3(o.l[1]);
  V3 v = n1.cross(n2);  // eq. 18
  if (!(v.norm() > 1e-9 * n1.norm() * n2.norm())) return VS_E_EPIPOLAR;
  v.normalize();
  int sigma;
  int rc = line_sign(sigma, rig, o, Ld, v);
  if (rc) return rc;
  Lv = sigma * v;
  return VS_OK;
}

}  // namespace vs

namespace {

// The C entry points' output: the estimate, or zeros and the error.
int put3_or_zero(double out[3], int rc, const V3 &x) {
  if (rc) {
    out[0] = out[1] = out[2] = 0;
    return rc;
  }
  put3(out, x);
  return VS_OK;
}

bool opt_fin3(const double *x) { return !x || fin3(x); }

int point_update_check(const double P[3], const vs_rig_t *rig, const vs_point_obs_t *obs,
                       const double u_opt[3], const double w_opt[3], const double a_opt[3],
                       double dt, double k3) {
  if (!P || !rig || !obs || !(dt >= 0) || !(k3 > 0 && k3 <= 1)) return VS_E_ARG;
  if (!fin3(P) || !obs_finite(*obs) || !fin(dt) || !opt_fin3(u_opt) || !opt_fin3(w_opt) ||
      !opt_fin3(a_opt))
    return VS_E_NONFINITE;
  return VS_OK;
}

// eq. 17 on the rows observed: both cameras, one (its two rows, the minimum-norm correction
// across its ray only), or none (the prediction alone).
int point_correct(V3 &Xn, const vs_rig_t &rig, const vs_point_obs_t &obs, const V3 &pred,
                  double k3) {
  M43 A;
  Eigen::Vector4d b;
  build_A(A, b, rig, obs);
  Xn = pred;
  if (both(obs)) {
    V3 dx;
    int rc = left_solve(dx, A, A * pred - b);
    if (rc) return rc;
    Xn = pred - k3 * dx;  // eq. 17
  } else if (!obs.lost[0] || !obs.lost[1]) {
    int i = obs.lost[0] ? 1 : 0;
    M23 Ai = A.middleRows<2>(2 * i);
    Eigen::Matrix2d AAt = Ai * Ai.transpose();
    if (!(std::fabs(AAt.determinant()) > 1e-300)) return VS_E_BASELINE;
    Xn = pred - k3 * Ai.transpose() * AAt.inverse() * (Ai * pred - b.segment<2>(2 * i));
  }
  return VS_OK;
}

int line_update_check(const double Lv[3], const vs_rig_t *rig, const vs_line_obs_t *obs,
                      const double Ld[3], const double w_opt[3], double dt, double k4) {
  if (!Lv || !rig || !obs || !Ld || !(dt >= 0) || !(k4 > 0 && k4 <= 1)) return VS_E_ARG;
  if (!fin3(Lv) || !fin3(Ld) || !obs_finite(*obs) || !opt_fin3(w_opt) || !fin(dt))
    return VS_E_NONFINITE;
  return VS_OK;
}

// The corrected direction (eq. 21 exact, or eq. 22), before its sense is settled: nv from the
// prediction v, its images lh, and the observations taken in the estimate's orientation sigma.
int line_correct(V3 &nv, const vs_rig_t &rig, const vs_line_obs_t &obs, const V3 lh[2],
                 int sigma, double k4, bool exact) {
  V3 e[2], d[2], n[2], E[2];
  for (int i = 0; i < 2; i++) {
    V3 l = sigma * v3(obs.l[i]);
    d[i] = lh[i].cross(l);     // delta_i = h_i(L^) x l_i
    e[i] = d[i].cross(lh[i]);  // e_i = delta_i x l^_i  (l_i ~ l^_i + e_i)
    const auto Rt = camR(rig.cam[i]).transpose();
    n[i] = Rt * lh[i];
    E[i] = Rt * e[i];
    d[i] = Rt * d[i];
  }
  V3 raw = n[0].cross(n[1]);  // eq. 18 at the estimate: parallel to v
  if (!(raw.norm() > 1e-9 * n[0].norm() * n[1].norm())) return VS_E_EPIPOLAR;
  V3 inc;
  if (exact)  // eq. 21 (the report's R_1^T l^_2 is R_2^T l^_2)
    inc = n[0].cross(E[1]) + E[0].cross(n[1]) + E[0].cross(E[1]);
  else  // eq. 22, triple products; the sign of its first term derived (see docs/libvs.md)
    inc = (d[1] - d[0]) * n[0].dot(n[1]) + (d[0] + d[1]).cross(raw);
  nv = raw + k4 * inc;
  return VS_OK;
}

}  // namespace

namespace vs {

int point_update(V3 &X, const vs_rig_t &rig, const vs_point_obs_t &obs, const double *u_opt,
                 const double *w_opt, const double *a_opt, double dt, double k3) {
  V3 pred = X;
  if (u_opt) pred += dt * v3(u_opt);
  if (w_opt) pred += dt * v3(w_opt).cross(X - (a_opt ? v3(a_opt) : V3::Zero()));
  V3 Xn;
  int rc = point_correct(Xn, rig, obs, pred, k3);
  if (rc) return rc;
  if (!Xn.allFinite()) return VS_E_NONFINITE;
  X = Xn;
  return VS_OK;
}

}  // namespace vs

extern "C" {

int vs_point_triangulate(double P[3], double *cond_opt, const vs_rig_t *rig,
                         const vs_point_obs_t *obs) {
  if (!P || !rig || !obs) return VS_E_ARG;
  V3 X;
  int rc = rig_check(*rig);
  if (!rc) rc = triangulate(X, cond_opt, *rig, *obs);
  return put3_or_zero(P, rc, X);
}

int vs_point_update(double P[3], const vs_rig_t *rig, const vs_point_obs_t *obs,
                    const double u_opt[3], const double w_opt[3], const double a_opt[3],
                    double dt, double k3) {
  int rc = point_update_check(P, rig, obs, u_opt, w_opt, a_opt, dt, k3);
  if (rc) return rc;
  V3 X = v3(P);
  if ((rc = point_update(X, *rig, *obs, u_opt, w_opt, a_opt, dt, k3))) return rc;
  put3(P, X);
  return VS_OK;
}

int vs_line_dir_estimate(double Lv[3], const vs_rig_t *rig, const vs_line_obs_t *obs,
                         const double Ld[3]) {
  if (!Lv || !rig || !obs || !Ld) return VS_E_ARG;
  V3 v;
  int rc = rig_check(*rig);
  if (!rc) rc = line_dir_closed(v, *rig, *obs, v3(Ld));
  return put3_or_zero(Lv, rc, v);
}

int vs_line_dir_update(double Lv[3], const vs_rig_t *rig, const vs_line_obs_t *obs,
                       const double Ld[3], const double w_opt[3], double dt, double k4, bool exact) {
  int rc = line_update_check(Lv, rig, obs, Ld, w_opt, dt, k4);
  if (rc) return rc;
  V3 v = v3(Lv);
  if (!(v.norm() > 0)) return VS_E_ARG;
  if (w_opt) v += dt * v3(w_opt).cross(v);  // prediction (eq. 21, first term)
  v.normalize();
  if (!both(*obs)) {  // the correction needs both images: the prediction alone
    put3(Lv, v);
    return VS_OK;
  }
  V3 ld = v3(Ld);
  int sigma;
  V3 lh[2];
  if ((rc = line_images(lh, *rig, ld, v)) || (rc = sign_of(sigma, lh, *obs))) return rc;
  // observations taken in the estimate's orientation (sigma = -1: both are flipped)
  V3 nv;
  if ((rc = line_correct(nv, *rig, *obs, lh, sigma, k4, exact))) return rc;
  if (!(nv.norm() > 0) || !nv.allFinite()) return VS_E_NONFINITE;
  nv.normalize();
  if (nv.dot(v) < 0) nv = -nv;  // raw may be antiparallel to v: keep the estimate's sense
  if (sigma < 0) nv = -nv;      // then make the estimate agree with the observations
  if ((rc = line_sign(sigma, *rig, *obs, ld, nv))) return rc;
  if (sigma < 0) return VS_E_SIGN;
  put3(Lv, nv);
  return VS_OK;
}

int vs_center_estimate(double a[3], double Omega[9], double *rms_opt, const double *P_F,
                       const double *P_W, int n) {
  if (!a || !Omega || !P_F || !P_W || n < 3) return VS_E_ARG;
  if (!finv(P_F, 3 * n) || !finv(P_W, 3 * n)) return VS_E_NONFINITE;
  V3 cf = V3::Zero(), cw = V3::Zero();
  for (int k = 0; k < n; k++) {
    cf += v3(P_F + 3 * k);
    cw += v3(P_W + 3 * k);
  }
  cf /= n;
  cw /= n;
  M3 H = M3::Zero(), Sf = M3::Zero();
  for (int k = 0; k < n; k++) {
    V3 f = v3(P_F + 3 * k) - cf, w = v3(P_W + 3 * k) - cw;
    H += f * w.transpose();
    Sf += f * f.transpose();
  }
  Eigen::SelfAdjointEigenSolver<M3> es(Sf);
  double scale = es.eigenvalues()(2);
  if (!(scale > 0) || !(es.eigenvalues()(1) > 1e-12 * scale)) return VS_E_DEGENERATE;
  Eigen::JacobiSVD<M3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  M3 U = svd.matrixU(), V = svd.matrixV();
  M3 D = M3::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0 ? -1 : 1;
  M3 Om = V * D * U.transpose();
  V3 t = cw - Om * cf;
  if (rms_opt) {
    double s = 0;
    for (int k = 0; k < n; k++) s += (v3(P_W + 3 * k) - t - Om * v3(P_F + 3 * k)).squaredNorm();
    *rms_opt = std::sqrt(s / n);
  }
  put3(a, t);
  putm3(Omega, Om);
  return VS_OK;
}

int vs_tool_offset(double off_F[3], const double a[3], const double Omega[9], const double Ld[3]) {
  if (!off_F || !a || !Omega || !Ld) return VS_E_ARG;
  if (!fin3(a) || !finv(Omega, 9) || !fin3(Ld)) return VS_E_NONFINITE;
  put3(off_F, m3(Omega).transpose() * (v3(Ld) - v3(a)));
  return VS_OK;
}

}  // extern "C"
