// One camera's extrinsics from tracked points at known places (vs_calib_online.h): the residual
// and increments of vs_calib_solve with the tool and the intrinsics fixed, a 6-parameter
// Levenberg-Marquardt on fixed-size normal equations (nothing allocates).
#include "vs_calib_online.h"

#include <Eigen/Eigenvalues>

#include "vs_calib_internal.hpp"

using namespace vs;
using namespace vs::calib;

namespace {

using M6 = Eigen::Matrix<double, 6, 6>;
using V6 = Eigen::Matrix<double, 6, 1>;
using M26 = Eigen::Matrix<double, 2, 6>;

// The normal equations of the Huber-weighted residuals at one camera.
struct Normal {
  M6 H = M6::Zero();      // sum w J^T J
  V6 g = V6::Zero();      // sum w J^T r
  double cost = 0;        // sum rho(|r|)
  double sq = 0;          // sum |r|^2
};

double huber_rho(double a, double h) { return a <= h ? 0.5 * a * a : h * (a - 0.5 * h); }

// Accumulates the residuals (and with jac the normal equations) of the observations at cam.
int accumulate(Normal &N, const vs_camera_t &cam, const vs_calib_online_obs_t *obs, int n,
               double h, bool jac) {
  for (int k = 0; k < n; k++) {
    Proj pr;
    int rc = project_px(pr, cam, v3(obs[k].P_W_mm), jac);
    if (rc) return rc;
    V2 r = pr.uv - V2(obs[k].u_px, obs[k].v_px);
    double a = r.norm();
    N.cost += huber_rho(a, h);
    N.sq += a * a;
    if (!jac) continue;
    double w = a <= h ? 1.0 : h / a;
    M26 J;
    J.leftCols<3>() = -pr.A;                  // c <- c + R^T dc
    J.rightCols<3>() = -pr.A * sk(pr.Pc);     // R <- Exp(d) R
    N.H += w * J.transpose() * J;
    N.g += w * J.transpose() * r;
  }
  return VS_OK;
}

// The camera moved by the increment x (dc along the camera's axes, d in the camera frame).
vs_camera_t stepped(const vs_camera_t &cam, const V6 &x) {
  vs_camera_t out = cam;
  M3 R = camR(cam);
  put3(out.c, camC(cam) + R.transpose() * x.head<3>());
  putm3(out.R, rotvec(x.tail<3>()) * R);
  return out;
}

// Condition number of the column-scaled Jacobian from its normal matrix: the scaled normal
// matrix is D^-1 H D^-1 with D = sqrt(diag H), its eigenvalues the squared singular values.
double scaled_cond(const M6 &H) {
  V6 d = H.diagonal().cwiseSqrt();
  if (!(d.minCoeff() > 0)) return 1e300;
  M6 S = d.cwiseInverse().asDiagonal() * H * d.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<M6> es(S, Eigen::EigenvaluesOnly);
  double lo = es.eigenvalues()(0), hi = es.eigenvalues()(5);
  if (!(lo > hi * 1e-24)) return 1e300;
  return std::sqrt(hi / lo);
}

bool args_ok(const vs_camera_t *cam, const vs_calib_online_obs_t *obs, int n, int nmin) {
  return cam && obs && n >= nmin && n <= VS_CALIB_ONLINE_MAX_OBS;
}

int check_inputs(const vs_camera_t &cam, const vs_calib_online_obs_t *obs, int n) {
  int rc = camera_check(cam);
  if (rc) return rc;
  for (int k = 0; k < n; k++)
    if (!fin3(obs[k].P_W_mm) || !fin(obs[k].u_px) || !fin(obs[k].v_px)) return VS_E_NONFINITE;
  return VS_OK;
}

// One damped Levenberg-Marquardt pass from cur: true when a step lowered the cost (cur, N
// updated), false when every damping up to the cap failed.
bool lm_step(vs_camera_t &cur, Normal &N, double &mu, const vs_calib_online_obs_t *obs, int n,
             double h, int &iterations, int max_iter) {
  while (iterations < max_iter) {
    iterations++;
    M6 A = N.H;
    A.diagonal() *= 1 + mu;
    V6 x = A.ldlt().solve(-N.g);
    if (!x.allFinite()) return false;
    vs_camera_t cand = stepped(cur, x);
    Normal M;
    if (accumulate(M, cand, obs, n, h, true) == VS_OK && M.cost < N.cost) {
      cur = cand;
      N = M;
      mu = std::max(mu / 10, 1e-9);
      return true;
    }
    mu *= 10;
  }
  return false;
}

}  // namespace

extern "C" {

void vs_calib_online_options_default(vs_calib_online_options_t *o) {
  if (!o) return;
  o->huber_px = 2.0;
  o->max_iter = 15;
}

int vs_calib_online_rms(double *rms_px, double *cond_opt, const vs_camera_t *cam,
                        const vs_calib_online_obs_t *obs, int n) {
  if (!rms_px || !args_ok(cam, obs, n, 1)) return VS_E_ARG;
  *rms_px = 0;
  if (cond_opt) *cond_opt = 0;
  int rc = check_inputs(*cam, obs, n);
  if (rc) return rc;
  Normal N;
  rc = accumulate(N, *cam, obs, n, 1e300, cond_opt != nullptr);
  if (rc) return rc;
  *rms_px = std::sqrt(N.sq / n);
  if (cond_opt) *cond_opt = scaled_cond(N.H);
  return VS_OK;
}

int vs_calib_online_solve(vs_calib_online_result_t *out, const vs_camera_t *cam,
                          const vs_calib_online_obs_t *obs, int n,
                          const vs_calib_online_options_t *opt) {
  if (!out) return VS_E_ARG;
  *out = vs_calib_online_result_t{};
  if (!args_ok(cam, obs, n, 3) || !opt || !(opt->huber_px > 0) || opt->max_iter < 1 ||
      opt->max_iter > 100)
    return VS_E_ARG;
  int rc = check_inputs(*cam, obs, n);
  if (rc) return rc;
  vs_camera_t cur = *cam;
  Normal N;
  rc = accumulate(N, cur, obs, n, opt->huber_px, true);
  if (rc) return rc;
  out->rms_initial_px = std::sqrt(N.sq / n);
  double mu = 1e-3;
  int it = 0;
  while (it < opt->max_iter) {
    double before = N.cost;
    if (!lm_step(cur, N, mu, obs, n, opt->huber_px, it, opt->max_iter)) break;
    if (before - N.cost <= 1e-12 * before) break;
  }
  out->cam = cur;
  out->rms_px = std::sqrt(N.sq / n);
  out->cond = scaled_cond(N.H);
  out->iterations = it;
  out->n = n;
  return VS_OK;
}

}  // extern "C"
