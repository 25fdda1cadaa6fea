// Skills: error terms and analytic Jacobians (eq. 9, 11-13, 23, 3.3), estimators (3.2) and
// regulators (eq. 8, 10, minimum norm of 3.3) with integrator, derivative term and clamps.
#include <new>

#include "vs_internal.hpp"

using namespace vs;

struct vs_skill {
  vs_skill_kind_t kind;
  vs_rig_t rig;
  vs_skill_params_t p;
  V3 a_given;
  bool init;
  V3 pt[VS_NPT];
  V3 dir[2];
  double z[VS_MAX_ROWS];
  double eprev[VS_MAX_ROWS];
  unsigned eprev_valid;  // rows of eprev that were observed
  bool have_eprev;
  bool latched;
  vs_point_obs_t hold;
};

namespace {

// What the error function needs, however it was obtained (observations + estimates, or a
// geometry and its exact images).
struct EvalIn {
  V2 tq[3][2];   // images of the W-fixed targets (P, S, T), camera i
  V2 xq[2];      // image of the tool point (S for POSITION/HOLD, X for ALIGN_POINT)
  V3 X;          // 3-D tool point (for its Jacobian)
  V3 l[2][2];    // line k, camera i: the image line used in the error
  V3 Ld[2], Lv[2];  // 3-D line estimates (for the Jacobian)
  V3 a;
};

int nrows(vs_skill_kind_t k) {
  switch (k) {
    case VS_SKILL_POSITION:
    case VS_SKILL_HOLD:
    case VS_SKILL_ALIGN: return 4;
    case VS_SKILL_ALIGN_POINT: return 5;
    default: return 6;
  }
}
bool translation_only(vs_skill_kind_t k) { return k == VS_SKILL_POSITION || k == VS_SKILL_HOLD; }
bool kind_ok(int k) { return k >= VS_SKILL_POSITION && k <= VS_SKILL_HOLD; }

unsigned diag_of(int rc) {
  switch (rc) {
    case VS_E_ARG: return VS_DIAG_ARG;
    case VS_E_NONFINITE: return VS_DIAG_NONFINITE;
    case VS_E_BEHIND: return VS_DIAG_BEHIND;
    case VS_E_LINE_OF_SIGHT: return VS_DIAG_LINE_OF_SIGHT;
    case VS_E_BASELINE: return VS_DIAG_BASELINE;
    case VS_E_EPIPOLAR: return VS_DIAG_EPIPOLAR;
    case VS_E_SIGN: return VS_DIAG_SIGN;
    case VS_E_SINGULAR: return VS_DIAG_SINGULAR;
    default: return 0;
  }
}

// The unnormalised images m of the lines' estimates (project_line), each computed once a cycle
// when a row first needs it.
struct LineImages {
  LineImages(const vs_rig_t &r, const EvalIn &i) : rig(r), in(i) {}
  const vs_rig_t &rig;
  const EvalIn &in;
  bool done[2][2] = {};
  int rc[2][2] = {};
  V3 m[2][2];
  int get(V3 &out, int k, int i) {
    if (!done[k][i]) {
      V3 lh;
      rc[k][i] = project_line(lh, &m[k][i], rig.cam[i], in.Ld[k], in.Lv[k]);
      done[k][i] = true;
    }
    out = m[k][i];
    return rc[k][i];
  }
};

// One beta row: q . l_i (eq. 11) and q^T N(m) dm/dq (eq. 12-13), line k in camera i.
int beta_row(double &e, R6 &J, LineImages &li, const V2 &q, int k, int i) {
  V3 qh(q.x(), q.y(), 1.0);
  e = qh.dot(li.in.l[k][i]);
  V3 m;
  int rc = li.get(m, k, i);
  if (rc) return rc;
  J = line_row_jac(li.rig.cam[i], li.in.Ld[k], li.in.Lv[k], li.in.a, norm_jac(m).transpose() * qh);
  return VS_OK;
}

// Rows whose inputs are not observed (valid bit clear) are left zero.
int eval(VE &e, MJ &J, vs_skill_kind_t kind, const vs_rig_t &rig, const EvalIn &in, int xcam,
         unsigned valid) {
  int r = nrows(kind);
  e.setZero(r);
  J.setZero(r, 6);
  int rc;
  if (translation_only(kind)) {  // alpha = g(S) - g(P) (eq. 9), translation columns only
    for (int i = 0; i < 2; i++) {
      if (!(valid & (1u << (2 * i)))) continue;
      V2 s;
      M23 G;
      if ((rc = project_point(s, &G, rig.cam[i], in.X))) return rc;
      e.segment<2>(2 * i) = in.xq[i] - in.tq[0][i];
      J.block<2, 3>(2 * i, 0) = G;
    }
    return VS_OK;
  }
  // beta rows: (P on L) cam 0, 1; (S on L) cam 0, 1; (T on M) cam 0, 1
  LineImages li(rig, in);
  int nb = (kind == VS_SKILL_POSE || kind == VS_SKILL_GAMMA) ? 3 : 2;
  for (int j = 0; j < nb; j++) {
    int k = j < 2 ? 0 : 1;
    for (int i = 0; i < 2; i++) {
      // (gamma rows 2-3 are built from beta rows 0-3: their own validity covers both)
      if (!(valid & (1u << (2 * j + i))) && !(kind == VS_SKILL_GAMMA && j == 0 &&
                                               (valid & (1u << (2 + i)))))
        continue;
      double ej;
      R6 Jj;
      if ((rc = beta_row(ej, Jj, li, in.tq[j][i], k, i))) return rc;
      e(2 * j + i) = ej;
      J.row(2 * j + i) = Jj;
    }
  }
  if (kind == VS_SKILL_GAMMA) {  // eq. 23
    e(2) -= e(0);
    e(3) -= e(1);
    J.row(2) -= J.row(0);
    J.row(3) -= J.row(1);
  }
  if (kind == VS_SKILL_ALIGN_POINT && (valid & (1u << 4))) {
    // row 5: signed distance along the image of L from the target P to the tool point X, in
    // camera xcam: b . (x - p) with b = (l_y, -l_x) the line's image direction theta.
    const vs_camera_t &cam = rig.cam[xcam];
    const V3 &l = in.l[0][xcam];
    V2 b(l.y(), -l.x());
    V2 dxp = in.xq[xcam] - in.tq[0][xcam];
    e(4) = b.dot(dxp);
    V3 m;
    if ((rc = li.get(m, 0, xcam))) return rc;
    M23 dB;
    dB << 0, 1, 0, -1, 0, 0;
    V2 x;
    M23 G;
    if ((rc = project_point(x, &G, cam, in.X))) return rc;
    J.row(4) = dxp.transpose() * dB * norm_jac(m) * line_m_jac(cam, in.Ld[0], in.Lv[0], in.a) +
               b.transpose() * point_q_jac(G, in.X, in.a);
  }
  return VS_OK;
}

bool params_ok(const vs_skill_params_t &p) {
  auto pos = [](double x) { return std::isfinite(x) && x > 0; };
  auto nonneg = [](double x) { return std::isfinite(x) && x >= 0; };
  return pos(p.k1) && nonneg(p.k2) && nonneg(p.kd) && pos(p.k3) && p.k3 <= 1 && pos(p.k4) &&
         pos(p.lost_gain) && p.lost_gain <= 1 &&
         p.k4 <= 1 && nonneg(p.k1_align) && pos(p.z_max) && pos(p.v_max) && pos(p.w_max) &&
         std::isfinite(p.cond_max) && p.cond_max > 1 &&
         (p.center == VS_CENTER_GIVEN || p.center == VS_CENTER_LINE_PT) &&
         (p.xcam == 0 || p.xcam == 1) && gain_params_ok(p);
}

V2 ob(const vs_point_obs_t &o, int i) { return V2(o.x[i][0], o.x[i][1]); }

// Which estimate slots and obs fields a kind uses.
struct Uses {
  int ntarget;
  bool tool;
  int nline;
};
Uses uses(vs_skill_kind_t k) {
  switch (k) {
    case VS_SKILL_POSITION: return {1, true, 0};
    case VS_SKILL_HOLD: return {0, true, 0};
    case VS_SKILL_POSE:
    case VS_SKILL_GAMMA: return {3, false, 2};
    case VS_SKILL_ALIGN: return {2, false, 1};
    default: return {2, true, 1};
  }
}

// Only what is observed must be finite (lost cameras' values are ignored).
bool pfin(const vs_point_obs_t &o) {
  return (o.lost[0] || finv(o.x[0], 2)) && (o.lost[1] || finv(o.x[1], 2));
}
bool lfin(const vs_line_obs_t &o) {
  return (o.lost[0] || finv(o.l[0], 3)) && (o.lost[1] || finv(o.l[1], 3));
}
bool obs_finite(const vs_obs_t &o, vs_skill_kind_t k) {
  Uses u = uses(k);
  for (int j = 0; j < u.ntarget; j++)
    if (!pfin(o.target[j])) return false;
  if (u.tool && !pfin(o.tool)) return false;
  for (int j = 0; j < u.nline; j++)
    if (!lfin(o.line[j]) || !pfin(o.line_pt[j])) return false;
  return true;
}

// The observed rows (bit j = row j): a row needs every feature it is built from in its camera.
unsigned rows_observed(const vs_obs_t &o, vs_skill_kind_t kind, int xcam) {
  unsigned m = 0;
  if (translation_only(kind)) {
    for (int i = 0; i < 2; i++)
      if (!o.tool.lost[i] && (kind == VS_SKILL_HOLD || !o.target[0].lost[i])) m |= 3u << (2 * i);
    return m;
  }
  int nb = (kind == VS_SKILL_POSE || kind == VS_SKILL_GAMMA) ? 3 : 2;
  for (int j = 0; j < nb; j++)
    for (int i = 0; i < 2; i++)
      if (!o.target[j].lost[i] && !o.line[j < 2 ? 0 : 1].lost[i]) m |= 1u << (2 * j + i);
  if (kind == VS_SKILL_GAMMA)  // rows 2-3 are beta rows 2-3 minus 0-1
    for (int i = 0; i < 2; i++)
      if (!(m & (1u << i))) m &= ~(1u << (2 + i));
  if (kind == VS_SKILL_ALIGN_POINT && !o.tool.lost[xcam] && !o.target[0].lost[xcam] &&
      !o.line[0].lost[xcam])
    m |= 1u << 4;
  return m;
}

// Estimation step (3.2). Tool features get the feed-forward of the previous command.
int estimate(vs_skill *s, const vs_obs_t &o, const vs_twist_t *prev, double dt) {
  Uses u = uses(s->kind);
  const vs_rig_t &rig = s->rig;
  int rc;
  V3 pt[VS_NPT];
  V3 dir[2];
  for (int k = 0; k < VS_NPT; k++) pt[k] = s->pt[k];
  dir[0] = s->dir[0];
  dir[1] = s->dir[1];
  const double *fu = prev ? prev->u : nullptr, *fw = prev ? prev->w : nullptr,
               *fa = prev ? prev->a : nullptr;
  auto point = [&](V3 &X, const vs_point_obs_t &po, bool tool) -> int {
    if (!s->init) return triangulate(X, nullptr, rig, po);
    // (step_check and params_ok have checked what vs_point_update would)
    return point_update(X, rig, po, tool ? fu : nullptr, tool ? fw : nullptr,
                        tool ? fa : nullptr, dt, s->p.k3);
  };
  for (int j = 0; j < u.ntarget; j++)
    if ((rc = point(pt[VS_PT_TARGET0 + j], o.target[j], false))) return rc;
  if (s->kind == VS_SKILL_HOLD) {
    if (!s->latched) {
      s->hold = o.tool;
      if ((rc = triangulate(pt[VS_PT_TARGET0], nullptr, rig, s->hold))) return rc;
    }
  }
  if (u.tool && (rc = point(pt[VS_PT_TOOL], o.tool, true))) return rc;
  for (int j = 0; j < u.nline; j++) {
    if ((rc = point(pt[VS_PT_LINE0 + j], o.line_pt[j], true))) return rc;
    if (!s->init) {
      if ((rc = line_dir_closed(dir[j], rig, o.line[j], pt[VS_PT_LINE0 + j]))) return rc;
    } else {
      double L[3] = {dir[j].x(), dir[j].y(), dir[j].z()}, Ld[3];
      put3(Ld, pt[VS_PT_LINE0 + j]);
      if ((rc = vs_line_dir_update(L, &rig, &o.line[j], Ld, fw, dt, s->p.k4, s->p.line_exact)))
        return rc;
      dir[j] = v3(L);
    }
  }
  for (int k = 0; k < VS_NPT; k++) s->pt[k] = pt[k];
  s->dir[0] = dir[0];
  s->dir[1] = dir[1];
  s->init = true;
  if (s->kind == VS_SKILL_HOLD) s->latched = true;
  return VS_OK;
}

unsigned pt_mask_of(const Uses &u, vs_skill_kind_t k) {
  unsigned m = 0;
  for (int j = 0; j < u.ntarget; j++) m |= 1u << (VS_PT_TARGET0 + j);
  if (k == VS_SKILL_HOLD) m |= 1u << VS_PT_TARGET0;
  if (u.tool) m |= 1u << VS_PT_TOOL;
  for (int j = 0; j < u.nline; j++) m |= 1u << (VS_PT_LINE0 + j);
  return m;
}

// Warnings (no error): estimated points whose rays meet at a small angle, lines close to their
// epipolar plane (4.2).
unsigned near_singular(const vs_skill *s) {
  Uses u = uses(s->kind);
  V3 c0 = camC(s->rig.cam[0]), c1 = camC(s->rig.cam[1]);
  unsigned d = 0;
  auto ray_sin = [&](const V3 &X) {
    V3 a = X - c0, b = X - c1;
    double n = a.norm() * b.norm();
    return n > 0 ? a.cross(b).norm() / n : 0.0;
  };
  const unsigned used = pt_mask_of(u, s->kind);
  for (int k = 0; k < VS_NPT; k++)
    if ((used & (1u << k)) && ray_sin(s->pt[k]) < VS_NEAR_BASELINE_SIN) d |= VS_DIAG_BASELINE;
  for (int j = 0; j < u.nline; j++) {
    V3 n = (c1 - c0).cross(s->pt[VS_PT_LINE0 + j] - c0);
    double nn = n.norm();
    if (nn > 0 && std::fabs(n.dot(s->dir[j])) / nn < VS_NEAR_EPIPOLAR_SIN) d |= VS_DIAG_EPIPOLAR;
  }
  return d;
}

unsigned pt_mask(vs_skill_kind_t k) { return pt_mask_of(uses(k), k); }

void out_clear(vs_skill_out_t *out) {
  // (memset-free: the struct is POD, value-initialise)
  *out = vs_skill_out_t{};
}

int fail_out(vs_skill_out_t *out, int rc) {
  out->status = rc;
  out->diag |= diag_of(rc);
  return rc;
}

int step_check(const vs_skill *s, const vs_obs_t *obs, const vs_twist_t *prev, double dt) {
  if (!s || !obs || !std::isfinite(dt) || !(dt > 0)) return VS_E_ARG;
  if (!obs_finite(*obs, s->kind)) return VS_E_NONFINITE;
  if (prev && (!fin3(prev->u) || !fin3(prev->w) || !fin3(prev->a))) return VS_E_NONFINITE;
  return VS_OK;
}

// a: the point the twist refers to
V3 twist_center(const vs_skill *s) {
  if (translation_only(s->kind)) return s->pt[VS_PT_TOOL];
  if (s->p.center == VS_CENTER_LINE_PT) return s->pt[VS_PT_LINE0];
  return s->a_given;
}

// The error function's inputs from the observations and the estimates.
void eval_in_observed(EvalIn &in, const vs_skill *s, const vs_obs_t &obs, const V3 &a) {
  Uses u = uses(s->kind);
  for (int j = 0; j < u.ntarget; j++)
    for (int i = 0; i < 2; i++) in.tq[j][i] = ob(obs.target[j], i);
  if (s->kind == VS_SKILL_HOLD)
    for (int i = 0; i < 2; i++) in.tq[0][i] = ob(s->hold, i);
  for (int i = 0; i < 2; i++) in.xq[i] = ob(obs.tool, i);
  in.X = s->pt[VS_PT_TOOL];
  for (int k = 0; k < u.nline; k++) {
    for (int i = 0; i < 2; i++) in.l[k][i] = v3(obs.line[k].l[i]);
    in.Ld[k] = s->pt[VS_PT_LINE0 + k];
    in.Lv[k] = s->dir[k];
  }
  in.a = a;
}

// The error function's inputs from a geometry: its exact images in the rig's cameras.
int eval_in_geometry(EvalIn &in, vs_skill_kind_t kind, const vs_rig_t &rig, const vs_geometry_t &geo) {
  int rc;
  Uses u = uses(kind);
  int nt = kind == VS_SKILL_HOLD ? 1 : u.ntarget;
  for (int j = 0; j < nt; j++)
    for (int i = 0; i < 2; i++)
      if ((rc = project_point(in.tq[j][i], nullptr, rig.cam[i], v3(geo.target[j])))) return rc;
  in.X = v3(geo.tool);
  if (u.tool)
    for (int i = 0; i < 2; i++)
      if ((rc = project_point(in.xq[i], nullptr, rig.cam[i], in.X))) return rc;
  for (int k = 0; k < u.nline; k++) {
    in.Ld[k] = v3(geo.line_d[k]);
    in.Lv[k] = v3(geo.line_v[k]);
    for (int i = 0; i < 2; i++)
      if ((rc = project_line(in.l[k][i], nullptr, rig.cam[i], in.Ld[k], in.Lv[k]))) return rc;
  }
  in.a = v3(geo.a);
  return VS_OK;
}

bool geometry_finite(const vs_geometry_t &geo) {
  return finv(&geo.target[0][0], 9) && fin3(geo.tool) && finv(&geo.line_d[0][0], 6) &&
         finv(&geo.line_v[0][0], 6) && fin3(geo.a);
}

// e (its rows) and, if asked for, J (row-major, 6 columns) out.
void put_eJ(double *e_out, double *J_opt, const VE &e, const MJ &J) {
  for (int j = 0; j < e.size(); j++) e_out[j] = e(j);
  if (J_opt)
    for (int j = 0; j < e.size(); j++)
      for (int c = 0; c < 6; c++) J_opt[j * 6 + c] = J(j, c);
}

// Estimates out (even on an error: the last good ones), and the integrator.
void put_estimates(vs_skill_out_t *out, const vs_skill *s) {
  out->pt_valid = s->init ? pt_mask(s->kind) : 0;
  for (int k = 0; k < VS_NPT; k++)
    if (out->pt_valid & (1u << k)) put3(out->pt[k], s->pt[k]);
  int nl = uses(s->kind).nline;
  out->dir_valid = s->init ? (nl == 2 ? 3u : nl == 1 ? 1u : 0u) : 0u;
  for (int k = 0; k < nl; k++)
    if (s->init) put3(out->dir[k], s->dir[k]);
  for (int j = 0; j < VS_MAX_ROWS; j++) out->z[j] = s->z[j];
}

using VQ = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
using M6 = Eigen::Matrix<double, 6, 6>;
using SVD = Eigen::JacobiSVD<MJ>;

// The regulator's terms on the observed rows (all of them, normally): row indices, J's first
// nc columns, e, de/dt, the integrator before and after this cycle, the gains.
struct Reg {
  int idx[VS_MAX_ROWS];
  int nv = 0;
  MJ J;
  VE e, ed, znew, zold, k1v;
  double g = 1.0;
};

// The factorisation of the observed rows' J: its extreme singular values and the minimum-norm
// least-squares solve J^+ r. A square J is solved by LU, its singular values taken from the
// eigenvalues of J^T J, while its condition is under kLuCond (the smallest singular value is
// then accurate to about eps cond^2 < 1e-8 relative); otherwise, and for a J that is not
// square, one SVD gives the three forms at once (eq. 8, eq. 10, minimum norm of 3.3).
struct RegFact {
  static constexpr double kLuCond = 1e4;
  bool lu_path = false;
  Lu6 lu;
  SVD svd;
  double smax = 0, smin = 0;

  // The square path; false (nothing decided) if J is not square or its condition is too high.
  bool compute_square(const MJ &J) {
    if (J.rows() != 6 || J.cols() != 6) return false;  // the only square J: pose, gamma
    const M6 Jf = J;
    double a[6][6], ev[6];  // J^T J, one triangle computed
    for (int i = 0; i < 6; i++)
      for (int j = i; j < 6; j++) a[i][j] = a[j][i] = Jf.col(i).dot(Jf.col(j));
    if (!sym_eigenvalues(ev, a, 6)) return false;
    double lmin = ev[0], lmax = ev[0];
    for (int i = 1; i < 6; i++) {
      lmin = std::fmin(lmin, ev[i]);
      lmax = std::fmax(lmax, ev[i]);
    }
    if (!(lmin > 0) || !(lmax < kLuCond * kLuCond * lmin) || !lu.compute(Jf)) return false;
    smax = std::sqrt(lmax);
    smin = std::sqrt(lmin);
    return true;
  }
  void compute(const MJ &J) {
    lu_path = compute_square(J);
    if (lu_path) return;
    svd.compute(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const auto &sv = svd.singularValues();
    smax = sv(0);
    smin = sv(sv.size() - 1);
  }
  VQ solve(const VE &rhs) const {
    if (!lu_path) return svd.solve(rhs);
    VQ q(6);
    lu.solve(q.data(), rhs.data());
    return q;
  }
};

void reg_rows(Reg &rg, const VE &e, const MJ &J, unsigned valid, int nc) {
  for (int j = 0; j < e.size(); j++)
    if (valid & (1u << j)) rg.idx[rg.nv++] = j;
  rg.J.resize(rg.nv, nc);
  rg.e.resize(rg.nv);
  for (int k = 0; k < rg.nv; k++) {
    rg.J.row(k) = J.row(rg.idx[k]).head(nc);
    rg.e(k) = e(rg.idx[k]);
  }
}

// Derivative and integrator per observed row (a row seen again starts its derivative anew).
void reg_terms(Reg &rg, const vs_skill *s, const VE &e, double dt) {
  const int nv = rg.nv;
  rg.ed = VE::Zero(nv);
  if (s->p.kd > 0)
    for (int k = 0; k < nv; k++)
      if (s->have_eprev && (s->eprev_valid & (1u << rg.idx[k])))
        rg.ed(k) = (rg.e(k) - s->eprev[rg.idx[k]]) / dt;
  rg.znew.resize(nv);
  rg.zold.resize(nv);
  for (int k = 0; k < nv; k++) {
    int j = rg.idx[k];
    rg.zold(k) = s->z[j];
    double zj = s->p.k2 > 0 ? s->z[j] + e(j) * dt : s->z[j];
    rg.znew(k) = std::fmax(-s->p.z_max, std::fmin(s->p.z_max, zj));
  }
  rg.k1v = VE::Constant(nv, k1_scheduled(s->p, rg.e.norm()));
  if (s->kind == VS_SKILL_GAMMA && s->p.k1_align > 0)
    for (int k = 0; k < nv; k++)
      if (rg.idx[k] == 2 || rg.idx[k] == 3) rg.k1v(k) = s->p.k1_align;
}

// The singular values of the observed rows; false if J is singular or too ill-conditioned.
bool reg_conditioned(vs_skill_out_t *out, const RegFact &f, double cond_max) {
  double smax = f.smax, smin = f.smin;
  out->sigma_min = smin;
  out->cond = smin > 0 ? smax / smin : 1e300;
  return (smin > 1e-12 * smax) && (out->cond <= cond_max);
}

VQ reg_solve(const RegFact &f, const Reg &rg, const vs_skill_params_t &p) {
  VE rhs = rg.g * (rg.k1v.cwiseProduct(rg.e) + p.k2 * rg.znew + p.kd * rg.ed);
  VQ q = -f.solve(rhs);
  return q;
}

// The factor that brings |u| <= v_max and |w| <= w_max.
double reg_scale(const VQ &q, const vs_skill_params_t &p, int nc) {
  double sc = 1.0;
  double nu = q.head<3>().norm();
  if (nu > p.v_max) sc = std::fmin(sc, p.v_max / nu);
  if (nc == 6) {
    double nw = q.tail<3>().norm();
    if (nw > p.w_max) sc = std::fmin(sc, p.w_max / nw);
  }
  return sc;
}

// regulator: q = -J^+ (k1 e + k2 z + kd de/dt) (eq. 8, eq. 10, minimum norm of 3.3), on the
// observed rows only
int regulate(vs_skill_out_t *out, vs_skill *s, const VE &e, const MJ &J, unsigned valid,
             double dt) {
  const int nc = translation_only(s->kind) ? 3 : 6;
  const unsigned all = (1u << nrows(s->kind)) - 1;
  Reg rg;
  reg_rows(rg, e, J, valid, nc);
  rg.g = valid == all ? 1.0 : s->p.lost_gain;
  RegFact f;
  f.compute(rg.J);
  if (!reg_conditioned(out, f, s->p.cond_max)) return fail_out(out, VS_E_SINGULAR);
  reg_terms(rg, s, e, dt);
  VQ q = reg_solve(f, rg, s->p);
  double sc = reg_scale(q, s->p, nc);
  if (sc < 1.0) {  // anti-windup: conditional integration, the integrator holds while saturated
    rg.znew = rg.zold;
    q = reg_solve(f, rg, s->p);
    sc = reg_scale(q, s->p, nc);
    out->diag |= VS_DIAG_SATURATED;
  }
  q *= sc;
  if (!q.allFinite()) return fail_out(out, VS_E_NONFINITE);
  for (int k = 0; k < rg.nv; k++) {
    int j = rg.idx[k];
    s->z[j] = rg.znew(k);
    out->z[j] = rg.znew(k);
    s->eprev[j] = e(j);
  }
  s->eprev_valid = valid;
  s->have_eprev = true;
  put3(out->twist.u, q.head<3>());
  if (nc == 6) put3(out->twist.w, q.tail<3>());
  out->status = VS_OK;
  return VS_OK;
}

}  // namespace

extern "C" {

void vs_skill_params_default(vs_skill_params_t *p) {
  if (!p) return;
  *p = vs_skill_params_t{.k1 = 1.0, .k2 = 0.0, .kd = 0.0, .k3 = 1.0, .k4 = 1.0, .k1_align = 0.0,
                         .z_max = 1e3, .v_max = 50.0, .w_max = 0.5, .cond_max = 1e6,
                         .line_exact = true, .center = VS_CENTER_LINE_PT, .xcam = 0,
                         .lost_gain = 0.5, .k1_inf = 0.0, .k1_slope = 0.0};
}

vs_skill_t *vs_skill_create(vs_skill_kind_t kind, const vs_rig_t *rig,
                            const vs_skill_params_t *params, int *err_opt) {
  int rc = VS_OK;
  vs_skill *s = nullptr;
  if (!rig || !params || !kind_ok(kind)) rc = VS_E_ARG;
  if (!rc) rc = rig_check(*rig);
  if (!rc && !params_ok(*params)) rc = VS_E_ARG;
  if (!rc) {
    s = new (std::nothrow) vs_skill;
    if (!s) rc = VS_E_ARG;
  }
  if (err_opt) *err_opt = rc;
  if (rc) return nullptr;
  s->kind = kind;
  s->rig = *rig;
  s->p = *params;
  s->a_given = V3::Zero();
  vs_skill_reset(s);
  return s;
}

void vs_skill_destroy(vs_skill_t *s) { delete s; }

void vs_skill_reset(vs_skill_t *s) {
  if (!s) return;
  s->init = false;
  for (int k = 0; k < VS_NPT; k++) s->pt[k] = V3::Zero();
  s->dir[0] = s->dir[1] = V3::Zero();
  s->have_eprev = false;
  s->latched = false;
  for (int j = 0; j < VS_MAX_ROWS; j++) s->z[j] = s->eprev[j] = 0;
}

void vs_skill_reset_integrator(vs_skill_t *s) {
  if (!s) return;
  for (int j = 0; j < VS_MAX_ROWS; j++) s->z[j] = 0;
}

int vs_skill_set_params(vs_skill_t *s, const vs_skill_params_t *params) {
  if (!s || !params || !params_ok(*params)) return VS_E_ARG;
  s->p = *params;
  return VS_OK;
}

int vs_skill_set_rig(vs_skill_t *s, const vs_rig_t *rig) {
  if (!s || !rig) return VS_E_ARG;
  int rc = rig_check(*rig);
  if (rc) return rc;
  s->rig = *rig;
  bool latched = s->latched;
  vs_point_obs_t hold = s->hold;
  double z[VS_MAX_ROWS];
  for (int j = 0; j < VS_MAX_ROWS; j++) z[j] = s->z[j];
  vs_skill_reset(s);
  s->latched = latched;  // a hold setpoint is an image: it survives a new calibration
  s->hold = hold;
  for (int j = 0; j < VS_MAX_ROWS; j++) s->z[j] = z[j];
  return VS_OK;
}

int vs_skill_set_center(vs_skill_t *s, const double a[3]) {
  if (!s || !a) return VS_E_ARG;
  if (!fin3(a)) return VS_E_NONFINITE;
  s->a_given = v3(a);
  return VS_OK;
}

int vs_skill_step(vs_skill_out_t *out, double *J_opt, vs_skill_t *s, const vs_obs_t *obs,
                  const vs_twist_t *prev_opt, double dt) {
  if (!out) return VS_E_ARG;
  out_clear(out);
  if (J_opt)
    for (int j = 0; j < VS_MAX_ROWS * 6; j++) J_opt[j] = 0;
  int rc = step_check(s, obs, prev_opt, dt);
  if (rc) {
    if (s) out->rows = nrows(s->kind);
    return fail_out(out, rc);
  }
  const vs_skill_kind_t kind = s->kind;
  out->rows = nrows(kind);
  const unsigned valid = rows_observed(*obs, kind, s->p.xcam);
  out->rows_valid = valid;
  rc = estimate(s, *obs, prev_opt, dt);
  if (!rc && !valid) rc = VS_E_UNOBSERVED;
  V3 a = twist_center(s);
  put3(out->twist.a, a.allFinite() ? a : V3::Zero());
  unsigned warn = rc ? 0u : near_singular(s);
  VE e;
  MJ J;
  if (!rc) {
    EvalIn in;
    eval_in_observed(in, s, *obs, a);
    rc = eval(e, J, kind, s->rig, in, s->p.xcam, valid);
  }
  put_estimates(out, s);
  out->diag = warn;
  if (rc) return fail_out(out, rc);
  if (!e.allFinite() || !J.allFinite()) return fail_out(out, VS_E_NONFINITE);
  put_eJ(out->e, J_opt, e, J);
  out->e_norm = e.norm();
  return regulate(out, s, e, J, valid, dt);
}

int vs_twist_offset(double dx[3], double drot[3], const vs_twist_t *tw, double granularity_s) {
  if (!dx || !drot || !tw || !std::isfinite(granularity_s) || !(granularity_s > 0)) return VS_E_ARG;
  if (!fin3(tw->u) || !fin3(tw->w)) return VS_E_NONFINITE;
  for (int i = 0; i < 3; i++) {
    dx[i] = tw->u[i] * granularity_s;
    drot[i] = tw->w[i] * granularity_s;
  }
  return VS_OK;
}

int vs_skill_error(double e[VS_MAX_ROWS], double *J_opt, int *rows_opt, vs_skill_kind_t kind,
                   const vs_rig_t *rig, const vs_geometry_t *geo, int xcam) {
  if (!e || !rig || !geo || !kind_ok(kind) || (xcam != 0 && xcam != 1)) return VS_E_ARG;
  for (int j = 0; j < VS_MAX_ROWS; j++) e[j] = 0;
  if (J_opt)
    for (int j = 0; j < VS_MAX_ROWS * 6; j++) J_opt[j] = 0;
  if (rows_opt) *rows_opt = nrows(kind);
  int rc = rig_check(*rig);
  if (rc) return rc;
  if (!geometry_finite(*geo)) return VS_E_NONFINITE;
  EvalIn in;
  if ((rc = eval_in_geometry(in, kind, *rig, *geo))) return rc;
  VE ev;
  MJ J;
  if ((rc = eval(ev, J, kind, *rig, in, xcam, (1u << nrows(kind)) - 1))) return rc;
  if (!ev.allFinite() || !J.allFinite()) return VS_E_NONFINITE;
  put_eJ(e, J_opt, ev, J);
  return VS_OK;
}

int vs_observe(vs_obs_t *obs, const vs_rig_t *rig, const vs_geometry_t *geo, vs_skill_kind_t kind) {
  if (!obs || !rig || !geo || !kind_ok(kind)) return VS_E_ARG;
  *obs = vs_obs_t{};
  Uses u = uses(kind);
  int rc;
  auto pt = [&](vs_point_obs_t &o, const double *P) -> int {
    for (int i = 0; i < 2; i++) {
      int r = vs_project_point(o.x[i], nullptr, &rig->cam[i], P);
      if (r) return r;
    }
    return VS_OK;
  };
  for (int j = 0; j < u.ntarget; j++)
    if ((rc = pt(obs->target[j], geo->target[j]))) return rc;
  if (u.tool && (rc = pt(obs->tool, geo->tool))) return rc;
  for (int k = 0; k < u.nline; k++) {
    if ((rc = pt(obs->line_pt[k], geo->line_d[k]))) return rc;
    for (int i = 0; i < 2; i++)
      if ((rc = vs_project_line(obs->line[k].l[i], &rig->cam[i], geo->line_d[k], geo->line_v[k])))
        return rc;
  }
  return VS_OK;
}

}  // extern "C"
