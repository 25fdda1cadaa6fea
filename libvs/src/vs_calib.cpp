// Calibration by tracking the arm (vs_calib.h): Levenberg-Marquardt on analytic Jacobians with
// Huber weights and outlier rounds; the scaled Jacobian's SVD gives the condition, the
// covariance and the observability verdict (vs_calib_verdict.cpp words it).
#include "vs_calib_internal.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

using namespace vs;
using namespace vs::calib;

namespace vs {
namespace calib {

void textf(char *buf, size_t len, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, len, fmt, ap);
  va_end(ap);
}

M3 quat_R(const double q[4]) {
  double R[9];
  he_quat_to_R(R, q);
  return m3(R);
}

int project_px(Proj &o, const vs_camera_t &cam, const V3 &P, bool jac) {
  if (!P.allFinite()) return VS_E_NONFINITE;
  M3 R = camR(cam);
  V3 Pc = R * (P - camC(cam));
  if (!(Pc.z() > 1e-9)) return VS_E_BEHIND;
  double iz = 1 / Pc.z(), x = Pc.x() * iz, y = Pc.y() * iz;
  double r2 = x * x + y * y, rad = 1 + cam.k1 * r2 + cam.k2 * r2 * r2;
  double xd = x * rad + 2 * cam.p1 * x * y + cam.p2 * (r2 + 2 * x * x);
  double yd = y * rad + cam.p1 * (r2 + 2 * y * y) + 2 * cam.p2 * x * y;
  o.uv = V2(cam.fx * xd + cam.cx, cam.fy * yd + cam.cy);
  o.Pc = Pc;
  if (!o.uv.allFinite()) return VS_E_NONFINITE;
  if (!jac) return VS_OK;
  // d(xd, yd)/d(x, y): the OpenCV model differentiated term by term
  double g = 2 * (cam.k1 + 2 * cam.k2 * r2);  // d rad / d x = g x, d rad / d y = g y
  Eigen::Matrix2d D;
  D << rad + g * x * x + 2 * cam.p1 * y + 6 * cam.p2 * x, g * x * y + 2 * cam.p1 * x + 2 * cam.p2 * y,
      g * x * y + 2 * cam.p1 * x + 2 * cam.p2 * y, rad + g * y * y + 6 * cam.p1 * y + 2 * cam.p2 * x;
  M23 Pi;  // d(x, y)/d P'
  Pi << iz, 0, -x * iz, 0, iz, -y * iz;
  Eigen::Matrix2d F = Eigen::Vector2d(cam.fx, cam.fy).asDiagonal();
  o.A = F * D * Pi;
  o.Jin << xd, 0, 1, 0, cam.fx * x * r2, 0, yd, 0, 1, cam.fy * y * r2;
  return VS_OK;
}

int obs_blocks(V2 &r, Blocks *B, const vs_camera_t &cam, const V3 &p, const M3 &Q, const V3 &X,
               double u, double v) {
  Proj pr;
  int rc = project_px(pr, cam, p + Q * X, B != nullptr);
  if (rc) return rc;
  r = pr.uv - V2(u, v);
  if (B) {
    B->c = -pr.A;                       // c <- c + R^T dc: P' <- P' - dc
    B->rot = -pr.A * sk(pr.Pc);         // R <- Exp(d) R: P' <- P' + d x P' = P' - [P']x d
    B->X = pr.A * camR(cam) * Q;        // P = p + Q X
    B->in = pr.Jin;
  }
  return VS_OK;
}

// The weighted Jacobian with unit-norm columns (zero columns stay zero): Js = sqrt(W) J S.
void scaled(MX &Js, VX &scale, const Eval &E) {
  VX sw = E.w.cwiseSqrt();
  Js = sw.asDiagonal() * E.J;
  scale.resize(Js.cols());
  for (int k = 0; k < Js.cols(); k++) {
    double nk = Js.col(k).norm();
    scale(k) = nk > 0 ? 1 / nk : 1;
    Js.col(k) *= nk > 0 ? scale(k) : 0;
  }
}

}  // namespace calib
}  // namespace vs

namespace {

// A stalled iteration (no step lowers the cost) is a minimum when the gradient's largest cosine
// is below this: at a minimum the cosine stalls at the cost's rounding floor, orders of magnitude
// below 1e-6, while a stall away from one leaves it far above.
const double GTOL = 1e-6;

double huber_rho(double e, double d) { return e <= d ? 0.5 * e * e : d * (e - 0.5 * d); }
double huber_w(double e, double d) { return e <= d ? 1.0 : d / e; }

// Residuals (and the Jacobian) of the used observations at state s.
int evaluate(Eval &E, const Ctx &C, const State &s, bool jac) {
  int m = 0;
  for (const Obs &o : C.obs) m += o.used ? 2 : 0;
  E.r.resize(m);
  E.w.resize(m);
  if (jac) E.J.setZero(m, C.L.n);
  E.cost = 0;
  int row = 0;
  for (const Obs &o : C.obs) {
    if (!o.used) continue;
    V2 r;
    Blocks B;
    const vs_camera_t &cam = s.cam[o.cam];
    int rc = obs_blocks(r, jac ? &B : nullptr, cam, C.p[o.pose], C.Q[o.pose], s.X[o.point], o.u, o.v);
    if (rc) return rc;
    double e = r.norm(), w = huber_w(e, C.huber);
    E.cost += huber_rho(e, C.huber);
    E.r.segment<2>(row) = r;
    E.w.segment<2>(row).setConstant(w);
    if (jac) {
      int c0 = C.L.cam_off[o.cam];
      E.J.block<2, 3>(row, c0) = B.c;
      E.J.block<2, 3>(row, c0 + 3) = B.rot;
      if (C.L.intr) E.J.block<2, 5>(row, c0 + 6) = B.in;
      if (C.L.tool_off >= 0) E.J.block<2, 3>(row, C.L.tool_off + 3 * o.point) = B.X;
    }
    row += 2;
  }
  return std::isfinite(E.cost) ? VS_OK : VS_E_NONFINITE;
}

State apply_step(const State &s, const VX &d, const Layout &L) {
  State t = s;
  for (int i = 0; i < 2; i++) {
    int o = L.cam_off[i];
    vs_camera_t &c = t.cam[i];
    M3 R = camR(s.cam[i]);
    put3(c.c, camC(s.cam[i]) + R.transpose() * d.segment<3>(o));
    putm3(c.R, rotvec(d.segment<3>(o + 3)) * R);
    if (L.intr) {
      c.fx += d(o + 6); c.fy += d(o + 7); c.cx += d(o + 8); c.cy += d(o + 9); c.k1 += d(o + 10);
    }
  }
  if (L.tool_off >= 0)
    for (size_t j = 0; j < t.X.size(); j++) t.X[j] += d.segment<3>(L.tool_off + 3 * (int)j);
  return t;
}

// Levenberg-Marquardt from s until converged (0), or VS_E_NOT_CONVERGED at the cap.
int lm(State &s, Eval &E, const Ctx &C, const vs_calib_options_t &opt, int &iters) {
  int rc = evaluate(E, C, s, true);
  if (rc) return rc;
  double lambda = 1e-4;
  while (iters < opt.max_iter) {
    MX Js;
    VX scale;
    scaled(Js, scale, E);
    VX rw = E.w.cwiseSqrt().cwiseProduct(E.r);
    MX H = Js.transpose() * Js;
    VX g = Js.transpose() * rw;
    bool accepted = false;
    while (!accepted && iters < opt.max_iter) {
      iters++;
      MX A = H;
      A.diagonal().array() += lambda;
      VX ds = -A.ldlt().solve(g);
      if (!ds.allFinite()) return VS_E_NONFINITE;
      double step = ds.cwiseAbs().maxCoeff();   // px moved by the largest parameter change
      if (step <= opt.xtol_px && lambda <= 1) return VS_OK;  // a Gauss-Newton-like step is nil
      State t = apply_step(s, scale.cwiseProduct(ds), C.L);
      Eval Et;
      bool focal_ok = t.cam[0].fx > 0 && t.cam[0].fy > 0 && t.cam[1].fx > 0 && t.cam[1].fy > 0;
      int rt = focal_ok ? evaluate(Et, C, t, false) : VS_E_BEHIND;  // rejected like a point behind
      if (rt == VS_OK && Et.cost < E.cost) {
        double dec = E.cost - Et.cost, prev = E.cost;
        s = t;
        if ((rc = evaluate(E, C, s, true))) return rc;
        lambda = std::max(lambda / 10, 1e-12);
        accepted = true;
        if (dec <= opt.ftol * prev || step <= opt.xtol_px || E.cost <= 1e-300) return VS_OK;
      } else if (rt != VS_OK && rt != VS_E_BEHIND) {
        return rt;
      } else {
        lambda *= 10;
        // no step lowers the cost: a minimum at double precision if the gradient vanishes (the
        // columns of Js are unit vectors: g_k = |r| cos(angle of column k to r))
        if (lambda > 1e12)
          return g.cwiseAbs().maxCoeff() <= GTOL * rw.norm() ? VS_OK : VS_E_NOT_CONVERGED;
      }
    }
  }
  return VS_E_NOT_CONVERGED;
}

int check_args(char *why, size_t n, const vs_calib_problem_t *p, const vs_calib_options_t *o) {
  if (!(o->huber_px > 0) || !(o->reject_px == 0 || o->reject_px > o->huber_px) ||
      o->max_iter < 1 || !(o->ftol >= 0) || !(o->xtol_px >= 0) ||
      !(o->sigma_rel_min > 0 && o->sigma_rel_min < 1)) {
    textf(why, n, "bad options (huber_px > 0, reject_px 0 or > huber_px, max_iter >= 1, "
                  "ftol, xtol_px >= 0, 0 < sigma_rel_min < 1)");
    return VS_E_ARG;
  }
  if (p->npose < 1 || !p->pose || p->npoint < 1 || p->npoint > VS_CALIB_MAX_POINTS ||
      !p->X_T_mm || p->nobs < 1 || !p->obs) {
    textf(why, n, "bad sizes: %d poses, %d points (1..%d), %d observations", p->npose,
          p->npoint, VS_CALIB_MAX_POINTS, p->nobs);
    return VS_E_ARG;
  }
  int rc = rig_check(p->rig);
  if (rc) {
    textf(why, n, "initial cameras: %s", vs_strerror(rc));
    return rc;
  }
  if (!finv(p->X_T_mm, 3 * p->npoint)) {
    textf(why, n, "tool point offsets: non-finite value");
    return VS_E_NONFINITE;
  }
  for (int k = 0; k < p->npose; k++) {
    const vs_calib_pose_t &q = p->pose[k];
    if (!fin3(q.p_mm) || !finv(q.q, 4)) {
      textf(why, n, "pose %d: non-finite value", k);
      return VS_E_NONFINITE;
    }
    double qn = std::sqrt(q.q[0] * q.q[0] + q.q[1] * q.q[1] + q.q[2] * q.q[2] + q.q[3] * q.q[3]);
    if (std::fabs(qn - 1) > 1e-6) {
      textf(why, n, "pose %d: quaternion norm %.9g is not 1", k, qn);
      return VS_E_ARG;
    }
  }
  return VS_OK;
}

int build_obs(Ctx &C, char *why, size_t n, const vs_calib_problem_t *p) {
  std::vector<int> seen((size_t)p->npose * p->npoint * 2, -1);
  for (int t = 0; t < p->nobs; t++) {
    const vs_calib_obs_t &o = p->obs[t];
    if (o.pose < 0 || o.pose >= p->npose || o.point < 0 || o.point >= p->npoint || o.cam < 0 ||
        o.cam > 1) {
      textf(why, n, "observation %d: pose %d, point %d or camera %d out of range", t, o.pose,
            o.point, o.cam);
      return VS_E_ARG;
    }
    if (!fin(o.u_px) || !fin(o.v_px)) {
      textf(why, n, "observation %d: non-finite pixel", t);
      return VS_E_NONFINITE;
    }
    int &s = seen[((size_t)o.pose * p->npoint + o.point) * 2 + o.cam];
    if (s >= 0) {
      textf(why, n, "observation %d repeats observation %d (pose %d, point %d, camera %d)", t, s,
            o.pose, o.point, o.cam);
      return VS_E_ARG;
    }
    s = t;
    C.obs.push_back(Obs{o.pose, o.point, o.cam, o.u_px, o.v_px, true});
  }
  return VS_OK;
}

Layout make_layout(const vs_calib_options_t &o, int npoint) {
  Layout L;
  L.intr = o.intrinsics;
  L.ncp = o.intrinsics ? 11 : 6;
  L.cam_off[0] = 0;
  L.cam_off[1] = L.ncp;
  L.tool_off = o.fix_tool ? -1 : 2 * L.ncp;
  L.n = 2 * L.ncp + (o.fix_tool ? 0 : 3 * npoint);
  return L;
}

// Drops the points whose residual exceeds reject_px (all points are judged again); true when
// the set of used points changed.
bool reject_round(Ctx &C, const State &s, double reject_px) {
  bool changed = false;
  for (Obs &o : C.obs) {
    V2 r;
    int rc = obs_blocks(r, nullptr, s.cam[o.cam], C.p[o.pose], C.Q[o.pose], s.X[o.point], o.u, o.v);
    bool use = rc == VS_OK && r.norm() <= reject_px;
    changed |= use != o.used;
    o.used = use;
  }
  return changed;
}

void fill_stats(vs_calib_result_t *out, const Ctx &C, const State &s) {
  double ss[2] = {0, 0};
  for (int i = 0; i < 2; i++) out->n_used[i] = out->n_rejected[i] = 0;
  for (const Obs &o : C.obs) {
    if (!o.used) {
      out->n_rejected[o.cam]++;
      continue;
    }
    V2 r;
    if (obs_blocks(r, nullptr, s.cam[o.cam], C.p[o.pose], C.Q[o.pose], s.X[o.point], o.u, o.v))
      continue;
    ss[o.cam] += r.squaredNorm();
    out->n_used[o.cam]++;
  }
  for (int i = 0; i < 2; i++) {
    out->rms_px[i] = out->n_used[i] ? std::sqrt(ss[i] / out->n_used[i]) : 0;
    out->rig.cam[i] = s.cam[i];
  }
  out->npoint = (int)s.X.size();
  for (size_t j = 0; j < s.X.size(); j++) put3(out->X_T_mm[j], s.X[j]);
}

int prepare(Ctx &C, State &s, vs_calib_result_t *out, const vs_calib_problem_t *prob,
            const vs_calib_options_t *opt) {
  char *why = out->verdict;
  size_t n = sizeof out->verdict;
  int rc = check_args(why, n, prob, opt);
  if (rc) return rc;
  C.prob = prob;
  C.L = make_layout(*opt, prob->npoint);
  C.huber = opt->huber_px;
  C.sigma_rel_min = opt->sigma_rel_min;
  for (int k = 0; k < prob->npose; k++) {
    C.p.push_back(v3(prob->pose[k].p_mm));
    C.Q.push_back(quat_R(prob->pose[k].q));
  }
  if ((rc = build_obs(C, why, n, prob))) return rc;
  s.cam[0] = prob->rig.cam[0];
  s.cam[1] = prob->rig.cam[1];
  for (int j = 0; j < prob->npoint; j++) s.X.push_back(v3(prob->X_T_mm + 3 * j));
  for (size_t t = 0; t < C.obs.size(); t++) {
    const Obs &o = C.obs[t];
    V2 r;
    rc = obs_blocks(r, nullptr, s.cam[o.cam], C.p[o.pose], C.Q[o.pose], s.X[o.point], o.u, o.v);
    if (rc) {
      textf(why, n, "observation %zu (pose %d, point %d, camera %d): %s at the initial values", t,
            o.pose, o.point, o.cam, vs_strerror(rc));
      return rc;
    }
  }
  return VS_OK;
}

// Refusals before solving: too few poses or residuals (the verdict says so).
int precheck(vs_calib_result_t *out, const Ctx &C) {
  std::vector<char> has(C.p.size(), 0);
  for (const Obs &o : C.obs) has[o.pose] = 1;
  int k = (int)std::count(has.begin(), has.end(), 1);
  if (k < VS_CALIB_MIN_POSES) {
    textf(out->verdict, sizeof out->verdict,
          "too few poses: %d < %d needed (poses with observations; rotations about two axes and "
          "a translation fix the gauge with 3 poses, and the solve requires twice that so that "
          "lost and rejected observations do not leave it at that limit)",
          k, VS_CALIB_MIN_POSES);
    return VS_E_UNOBSERVABLE;
  }
  int m = 2 * (int)C.obs.size();
  if (m <= C.L.n) {
    textf(out->verdict, sizeof out->verdict,
          "too few observations: %d residuals for %d unknowns", m, C.L.n);
    return VS_E_UNOBSERVABLE;
  }
  return VS_OK;
}

// An error that leaves no result: everything zero but the verdict, which says where (why =
// NULL: the verdict already says it).
int failed(vs_calib_result_t *out, int rc, const char *why) {
  char v[VS_CALIB_TEXT_LEN];
  if (why) textf(v, sizeof v, "%s: %s", why, vs_strerror(rc));
  else std::memcpy(v, out->verdict, sizeof v);
  std::memset(out, 0, sizeof *out);
  std::memcpy(out->verdict, v, sizeof v);
  return rc;
}

int solve_rounds(State &s, Eval &E, Ctx &C, const vs_calib_options_t &opt, int &iters) {
  int rc = VS_OK;
  for (int round = 0; round < 4; round++) {
    rc = lm(s, E, C, opt, iters);
    if (rc || opt.reject_px <= 0 || round == 3) break;
    if (!reject_round(C, s, opt.reject_px)) break;
    int m = 0;
    for (const Obs &o : C.obs) m += o.used ? 2 : 0;
    if (m <= C.L.n) return VS_E_UNOBSERVABLE;
  }
  return rc;
}

}  // namespace

extern "C" {

void vs_calib_options_default(vs_calib_options_t *o) {
  if (!o) return;
  o->intrinsics = false;
  o->fix_tool = false;
  o->huber_px = 1;
  o->reject_px = 5;
  o->max_iter = 200;
  o->ftol = 1e-12;
  o->xtol_px = 1e-9;
  o->sigma_rel_min = 1e-5;
}

int vs_calib_solve(vs_calib_result_t *out, const vs_calib_problem_t *prob,
                   const vs_calib_options_t *opt) {
  if (!out) return VS_E_ARG;
  std::memset(out, 0, sizeof *out);
  if (!prob || !opt) return failed(out, VS_E_ARG, "NULL problem or options");
  try {
    Ctx C;
    State s;
    int rc = prepare(C, s, out, prob, opt);
    if (rc) return failed(out, rc, nullptr);
    out->nparam = C.L.n;
    fill_stats(out, C, s);
    if ((rc = precheck(out, C))) return rc;
    Eval E;
    if ((rc = evaluate(E, C, s, false))) return failed(out, rc, "the initial residuals");
    out->cost_initial = E.cost;
    int iters = 0;
    rc = solve_rounds(s, E, C, *opt, iters);
    out->iterations = iters;
    fill_stats(out, C, s);
    if (rc == VS_E_UNOBSERVABLE) {
      textf(out->verdict, sizeof out->verdict,
            "too few observations left after rejecting outliers (|r| > %g px)", opt->reject_px);
      return rc;
    }
    if (rc && rc != VS_E_NOT_CONVERGED) return failed(out, rc, "the iteration");
    if (evaluate(E, C, s, true)) return failed(out, VS_E_NONFINITE, "the final residuals");
    out->cost_final = E.cost;
    int ra = analyse(out, C, s, E);
    if (rc == VS_E_NOT_CONVERGED) {
      char v[VS_CALIB_TEXT_LEN];
      std::memcpy(v, out->verdict, sizeof v);
      textf(out->verdict, sizeof out->verdict, "did not converge (%d iterations, at most %d); %s",
            iters, opt->max_iter, v);
      return rc;
    }
    return ra;
  } catch (...) {
    return failed(out, VS_E_ARG, "internal error (allocation)");
  }
}

int vs_calib_residual(double r[2], double *J_c, double *J_rot, double *J_in, double *J_X,
                      const vs_camera_t *cam, const vs_calib_pose_t *pose,
                      const double X_T_mm[3], double u_px, double v_px) {
  if (!r || !cam || !pose || !X_T_mm) return VS_E_ARG;
  double *outs[4] = {J_c, J_rot, J_X, J_in};
  int sizes[4] = {6, 6, 6, 10};
  r[0] = r[1] = 0;
  for (int k = 0; k < 4; k++)
    if (outs[k]) std::fill(outs[k], outs[k] + sizes[k], 0.0);
  if (!fin3(pose->p_mm) || !finv(pose->q, 4) || !fin3(X_T_mm) || !fin(u_px) || !fin(v_px))
    return VS_E_NONFINITE;
  int rc = camera_check(*cam);
  if (rc) return rc;
  double qn = std::sqrt(pose->q[0] * pose->q[0] + pose->q[1] * pose->q[1] +
                        pose->q[2] * pose->q[2] + pose->q[3] * pose->q[3]);
  if (!(qn > 1e-12)) return VS_E_ARG;
  V2 rr;
  Blocks B;
  bool jac = J_c || J_rot || J_in || J_X;
  rc = obs_blocks(rr, jac ? &B : nullptr, *cam, v3(pose->p_mm), quat_R(pose->q), v3(X_T_mm),
                  u_px, v_px);
  if (rc) return rc;
  r[0] = rr.x();
  r[1] = rr.y();
  using Map23 = Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>;
  using Map25 = Eigen::Map<Eigen::Matrix<double, 2, 5, Eigen::RowMajor>>;
  if (J_c) Map23{J_c} = B.c;
  if (J_rot) Map23{J_rot} = B.rot;
  if (J_X) Map23{J_X} = B.X;
  if (J_in) Map25{J_in} = B.in;
  return VS_OK;
}

}  // extern "C"
