// Local stability under calibration error (4.1, eq. 24-26): 3-D skills and the 2-D problem.
#include "vs_internal.hpp"

#include <complex>

using namespace vs;

namespace {

// The 2-D camera (x-z plane): centre (x_c, 0), axis d = (sin th, cos th), image axis
// e = (cos th, -sin th), image u = e.(P - c) / d.(P - c).
struct Cam2 {
  V2 c, d, e;
};
void cams2(Cam2 out[2], const vs_cam2d_t &k) {
  double th[2] = {k.th1, k.th2};
  for (int i = 0; i < 2; i++) {
    out[i].c = V2(i == 0 ? -k.l / 2 : k.l / 2, 0);
    out[i].d = V2(std::sin(th[i]), std::cos(th[i]));
    out[i].e = V2(std::cos(th[i]), -std::sin(th[i]));
  }
}
// front: the point must be in front of the camera (true cameras); the calibrated model's
// estimate only needs D != 0 (its Jacobian is algebra there, as in the report's analysis).
int g2(double &u, Eigen::RowVector2d *J, const Cam2 &c, const V2 &P, bool front) {
  V2 w = P - c.c;
  double D = c.d.dot(w);
  if (front ? !(D > 1e-12) : !(std::fabs(D) > 1e-12)) return VS_E_BEHIND;
  u = c.e.dot(w) / D;
  if (J) *J = (c.e.transpose() * D - c.d.transpose() * c.e.dot(w)) / (D * D);  // eq. 9, 2-D
  return VS_OK;
}

}  // namespace

namespace {

bool translation_only(vs_skill_kind_t kind) {
  return kind == VS_SKILL_POSITION || kind == VS_SKILL_HOLD;
}

// The calibrated model's estimates of the 3-D geometry from the observed images (eq. 24).
int goal_estimate(vs_geometry_t *est, vs_skill_kind_t kind, const vs_rig_t *rig_cal,
                  const vs_obs_t &obs) {
  int rc;
  if (translation_only(kind)) return vs_point_triangulate(est->tool, nullptr, rig_cal, &obs.tool);
  int nl = (kind == VS_SKILL_POSE || kind == VS_SKILL_GAMMA) ? 2 : 1;
  for (int k = 0; k < nl; k++) {
    if ((rc = vs_point_triangulate(est->line_d[k], nullptr, rig_cal, &obs.line_pt[k]))) return rc;
    if ((rc = vs_line_dir_estimate(est->line_v[k], rig_cal, &obs.line[k], est->line_d[k]))) return rc;
  }
  if (kind == VS_SKILL_ALIGN_POINT) return vs_point_triangulate(est->tool, nullptr, rig_cal, &obs.tool);
  return VS_OK;
}

// The calibrated Jacobian: estimated 3-D geometry, but the observed images (as the skill),
// exactly what the skill computes on its first cycle from these images.
int calibrated_jacobian(double Jc[VS_MAX_ROWS * 6], vs_skill_kind_t kind, const vs_rig_t *rig_cal,
                        const vs_geometry_t &est, const vs_obs_t &obs, int xcam) {
  vs_skill_params_t p;
  vs_skill_params_default(&p);
  p.cond_max = 1e300;
  p.center = VS_CENTER_GIVEN;
  p.xcam = xcam;
  int err;
  vs_skill_t *s = vs_skill_create(kind, rig_cal, &p, &err);
  if (!s) return err;
  vs_skill_set_center(s, est.a);
  vs_skill_out_t out;
  int rc = vs_skill_step(&out, Jc, s, &obs, nullptr, 1.0);
  vs_skill_destroy(s);
  return rc && rc != VS_E_SINGULAR ? rc : VS_OK;
}

// The eigenvalues of J^+(C) J(C*) (nc x nc), or of J(C*) J^+(C) (rows x rows) with fewer rows.
int loop_eigs(double eig_re[6], double eig_im[6], int *n, const double *Jt, const double *Jc,
              int rows, int nc) {
  using M6 = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  using RowsBy6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor, VS_MAX_ROWS, 6>;
  MJ A = Eigen::Map<const RowsBy6>(Jt, rows, 6).leftCols(nc);
  MJ B = Eigen::Map<const RowsBy6>(Jc, rows, 6).leftCols(nc);
  Eigen::JacobiSVD<MJ> svd(B, Eigen::ComputeThinU | Eigen::ComputeThinV);
  M6 M;
  if (rows >= nc) {
    M = svd.solve(A);  // J^+(C) J(C*), nc x nc
  } else {
    // J(C*) J^+(C), rows x rows: the pseudo-inverse of B applied to the identity
    M6 Bp = svd.solve(M6::Identity(rows, rows));
    M = A * Bp;
  }
  if (!M.allFinite()) return VS_E_SINGULAR;
  Eigen::EigenSolver<M6> es(M, false);
  *n = (int)M.rows();
  for (int i = 0; i < *n; i++) {
    eig_re[i] = es.eigenvalues()(i).real();
    eig_im[i] = es.eigenvalues()(i).imag();
  }
  return VS_OK;
}

// The augmented map of one mode with eigenvalue lam and a delay of d + f periods (vs.h,
// vs_stability_delay_radius): state (x_k, b_{k-1}, ..., b_{k-D}), D = ceil(d + f), b = T c.
Eigen::MatrixXcd delay_map(std::complex<double> lam, double g, int d, double f, bool comp) {
  const int D = d + (f > 0 ? 1 : 0);
  Eigen::RowVectorXcd b = Eigen::RowVectorXcd::Zero(D + 1);  // b_k on the state
  b(0) = -g;
  if (comp)
    for (int i = 1; i <= D; i++) b(i) = -g * (i <= d ? 1.0 : f);
  Eigen::MatrixXcd A = Eigen::MatrixXcd::Zero(D + 1, D + 1);
  A(0, 0) = 1.0;
  // x_{k+1} = x_k + lam ((1 - f) b_{k-d} + f b_{k-d-1}); b_{k-0} is the row b itself
  const double wgt[2] = {1.0 - f, f};
  for (int j = 0; j < 2; j++) {
    int lag = d + j;
    if (wgt[j] == 0) continue;
    if (lag == 0)
      A.row(0) += lam * wgt[j] * b;
    else
      A(0, lag) += lam * wgt[j];
  }
  if (D >= 1) A.row(1) = b;
  for (int i = 2; i <= D; i++) A(i, i - 1) = 1.0;
  return A;
}

bool delay_args_ok(const double *eig_re, const double *eig_im, int n, double delay) {
  return eig_re && eig_im && n >= 1 && n <= 6 && fin(delay) && delay >= 0 &&
         delay <= VS_DELAY_MAX && finv(eig_re, n) && finv(eig_im, n);
}

double delay_radius(const double *eig_re, const double *eig_im, int n, double g, double delay,
                    bool comp) {
  int d = (int)std::floor(delay);
  double f = delay - d;
  double rho = 0;
  for (int i = 0; i < n; i++) {
    Eigen::MatrixXcd A = delay_map({eig_re[i], eig_im[i]}, g, d, f, comp);
    Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(A, false);
    rho = std::fmax(rho, es.eigenvalues().cwiseAbs().maxCoeff());
  }
  return rho;
}

}  // namespace

extern "C" {

int vs_stability_2d(double M_opt[4], const vs_cam2d_t *true_cam, const vs_cam2d_t *cal_cam,
                    double Px, double Pz) {
  if (M_opt)
    for (int i = 0; i < 4; i++) M_opt[i] = 0;
  if (!true_cam || !cal_cam) return VS_E_ARG;
  if (!fin(Px) || !fin(Pz) || !fin(true_cam->l) || !fin(true_cam->th1) || !fin(true_cam->th2) ||
      !fin(cal_cam->l) || !fin(cal_cam->th1) || !fin(cal_cam->th2))
    return VS_E_NONFINITE;
  if (!(true_cam->l > 0) || !(cal_cam->l > 0)) return VS_E_ARG;
  Cam2 ct[2], cc[2];
  cams2(ct, *true_cam);
  cams2(cc, *cal_cam);
  V2 P(Px, Pz);
  Eigen::Matrix2d Jt, A, Jc;
  V2 b;
  double u[2];
  int rc;
  for (int i = 0; i < 2; i++) {
    Eigen::RowVector2d r;
    if ((rc = g2(u[i], &r, ct[i], P, true))) return rc;
    Jt.row(i) = r;
    A.row(i) = u[i] * cc[i].d.transpose() - cc[i].e.transpose();  // eq. 14, 2-D
    b(i) = A.row(i).dot(cc[i].c);                                 // eq. 15
  }
  double detA = A.determinant();
  if (!(std::fabs(detA) > 1e-12 * A.cwiseAbs().maxCoeff() * A.cwiseAbs().maxCoeff()))
    return VS_E_BASELINE;
  V2 Sh = A.inverse() * b;  // eq. 24
  for (int i = 0; i < 2; i++) {
    Eigen::RowVector2d r;
    double uu;
    if ((rc = g2(uu, &r, cc[i], Sh, false))) return rc;
    Jc.row(i) = r;
  }
  if (!(std::fabs(Jc.determinant()) > 1e-300)) return VS_E_BASELINE;
  Eigen::Matrix2d M = -Jt * Jc.inverse();  // eq. 26
  if (!M.allFinite()) return VS_E_NONFINITE;
  if (M_opt) {
    Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> Mo(M_opt);
    Mo = M;
  }
  return (M.determinant() > 0 && M.trace() < 0) ? 1 : 0;
}

int vs_stability_eigs(double eig_re[6], double eig_im[6], int *n_opt, vs_skill_kind_t kind,
                      const vs_rig_t *rig_true, const vs_rig_t *rig_cal,
                      const vs_geometry_t *goal, int xcam) {
  if (!eig_re || !eig_im || !rig_true || !rig_cal || !goal) return VS_E_ARG;
  for (int i = 0; i < 6; i++) eig_re[i] = eig_im[i] = 0;
  if (n_opt) *n_opt = 0;
  if (kind < VS_SKILL_POSITION || kind > VS_SKILL_HOLD) return VS_E_ARG;
  // the images the true cameras see at the goal, and the calibrated model's estimates (eq. 24)
  vs_obs_t obs;
  int rc = vs_observe(&obs, rig_true, goal, kind);
  if (rc) return rc;
  vs_geometry_t est = *goal;
  if ((rc = goal_estimate(&est, kind, rig_cal, obs))) return rc;
  // the commanded centre of rotation is the calibrated estimate of L_d; the true motion is
  // about that same point
  vs_geometry_t tru = *goal;
  if (!translation_only(kind)) {
    for (int i = 0; i < 3; i++) est.a[i] = tru.a[i] = est.line_d[0][i];
  }
  double e[VS_MAX_ROWS], Jt[VS_MAX_ROWS * 6], Jc[VS_MAX_ROWS * 6];
  int rows;
  if ((rc = vs_skill_error(e, Jt, &rows, kind, rig_true, &tru, xcam))) return rc;
  if ((rc = calibrated_jacobian(Jc, kind, rig_cal, est, obs, xcam))) return rc;
  int n;
  if ((rc = loop_eigs(eig_re, eig_im, &n, Jt, Jc, rows, translation_only(kind) ? 3 : 6))) return rc;
  if (n_opt) *n_opt = n;
  return VS_OK;
}

int vs_stability_delay_radius(double *rho, const double *eig_re, const double *eig_im, int n,
                              double g, double delay, bool compensated) {
  if (!rho) return VS_E_ARG;
  *rho = 0;
  if (!delay_args_ok(eig_re, eig_im, n, delay) || !(g > 0) || !fin(g)) return VS_E_ARG;
  *rho = delay_radius(eig_re, eig_im, n, g, delay, compensated);
  return VS_OK;
}

int vs_stability_delay_margin(double *g_max, const double *eig_re, const double *eig_im, int n,
                              double delay, bool compensated) {
  if (!g_max) return VS_E_ARG;
  *g_max = 0;
  if (!delay_args_ok(eig_re, eig_im, n, delay)) return VS_E_ARG;
  const double step = 1e-3, top = 4.0;
  double lo = 0, hi = 0;
  for (double g = step; g <= top + 1e-12; g += step) {
    if (delay_radius(eig_re, eig_im, n, g, delay, compensated) >= 1.0) {
      hi = g;
      break;
    }
    lo = g;
  }
  if (hi == 0) {  // stable up to the top of the search
    *g_max = lo;
    return VS_OK;
  }
  if (lo == 0) return VS_OK;
  while (hi - lo > 1e-6) {
    double mid = 0.5 * (lo + hi);
    (delay_radius(eig_re, eig_im, n, mid, delay, compensated) < 1.0 ? lo : hi) = mid;
  }
  *g_max = lo;
  return VS_OK;
}

}  // extern "C"
