// The calibration's condition, covariance and observability verdict (vs_calib.h): the SVD of
// the scaled Jacobian at the solution, the parameters that its weak singular vectors move
// named in words, and the cause read from the poses.
#include <cstdarg>
#include <cstdio>
#include <string>

#include "vs_calib_internal.hpp"

using namespace vs;
using namespace vs::calib;

namespace {

const double ROT_NONE_RAD = 0.5 * M_PI / 180;  // RMS rotation below this: "no rotation"
const double TRANS_NONE_MM = 1.0;              // RMS translation below this: "no translation"
const double SHARE_NAMED = 0.2;                // named: share >= this times the largest share

// What the poses and observations do, for the words of the verdict.
struct Design {
  int nposes = 0;
  double trans_mm[3] = {0, 0, 0};  // RMS spread of the TCP along its principal axes (desc.)
  V3 trans_dir[3];
  double rot_rad[3] = {0, 0, 0};   // RMS rotation about the principal axes (desc.)
  V3 rot_dir[3];
  int ncam[2] = {0, 0};            // used points per camera
  double depth_min[2], depth_max[2], depth_mean[2];  // depths of the used points, mm
  std::vector<int> npt;            // used observations per tool point
};

// Principal RMS spreads (descending) and axes of a set of 3-vectors, about c.
void spread(double rms[3], V3 dir[3], const std::vector<V3> &v, const V3 &c) {
  M3 S = M3::Zero();
  for (const V3 &x : v) S += (x - c) * (x - c).transpose();
  if (!v.empty()) S /= (double)v.size();
  Eigen::SelfAdjointEigenSolver<M3> es(S);
  for (int k = 0; k < 3; k++) {
    rms[k] = std::sqrt(std::max(0.0, es.eigenvalues()(2 - k)));
    dir[k] = es.eigenvectors().col(2 - k);
  }
}

Design design_of(const Ctx &C, const State &s) {
  Design d;
  d.npt.assign(s.X.size(), 0);
  std::vector<char> has(C.p.size(), 0);
  for (int i = 0; i < 2; i++) {
    d.depth_min[i] = 1e300;
    d.depth_max[i] = -1e300;
    d.depth_mean[i] = 0;
  }
  for (const Obs &o : C.obs) {
    if (!o.used) continue;
    has[o.pose] = 1;
    d.npt[o.point]++;
    V3 Pc = camR(s.cam[o.cam]) * (C.p[o.pose] + C.Q[o.pose] * s.X[o.point] - camC(s.cam[o.cam]));
    d.ncam[o.cam]++;
    d.depth_min[o.cam] = std::min(d.depth_min[o.cam], Pc.z());
    d.depth_max[o.cam] = std::max(d.depth_max[o.cam], Pc.z());
    d.depth_mean[o.cam] += Pc.z();
  }
  for (int i = 0; i < 2; i++)
    if (d.ncam[i]) d.depth_mean[i] /= d.ncam[i];
  std::vector<V3> pos, rot;
  int ref = -1;
  for (size_t k = 0; k < C.p.size(); k++) {
    if (!has[k]) continue;
    if (ref < 0) ref = (int)k;
    pos.push_back(C.p[k]);
    Eigen::AngleAxisd aa(M3(C.Q[k] * C.Q[ref].transpose()));
    rot.push_back(aa.angle() * aa.axis());
  }
  d.nposes = (int)pos.size();
  V3 mean = V3::Zero();
  for (const V3 &x : pos) mean += x;
  if (!pos.empty()) mean /= (double)pos.size();
  spread(d.trans_mm, d.trans_dir, pos, mean);
  spread(d.rot_rad, d.rot_dir, rot, V3::Zero());  // rotations relative to the first pose
  return d;
}

std::string fmt(const char *f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char *f, ...) {
  char b[256];
  va_list ap;
  va_start(ap, f);
  vsnprintf(b, sizeof b, f, ap);
  va_end(ap);
  return b;
}

std::string vec_text(const V3 &v) {
  V3 u = v;
  if (u.cwiseAbs().maxCoeff() == -u.minCoeff() && u.minCoeff() < 0) u = -u;  // sign: largest +
  return fmt("W (%.2f, %.2f, %.2f)", u.x(), u.y(), u.z());
}

std::string design_text(const Design &d) {
  std::string t = fmt("%d poses; translations ", d.nposes);
  if (d.trans_mm[0] < TRANS_NONE_MM) t += "none";
  else if (d.trans_mm[1] < TRANS_NONE_MM) t += "along one line " + vec_text(d.trans_dir[0]);
  else if (d.trans_mm[2] < TRANS_NONE_MM) t += "in one plane";
  else t += "in 3-D";
  t += fmt(" (RMS %.1f, %.1f, %.1f mm); rotations ", d.trans_mm[0], d.trans_mm[1], d.trans_mm[2]);
  if (d.rot_rad[0] < ROT_NONE_RAD) t += "none";
  else if (d.rot_rad[1] < ROT_NONE_RAD) t += "about one axis " + vec_text(d.rot_dir[0]);
  else t += "about two or more axes";
  const double deg = 180 / M_PI;
  t += fmt(" (RMS %.1f, %.1f, %.1f deg)", d.rot_rad[0] * deg, d.rot_rad[1] * deg, d.rot_rad[2] * deg);
  return t;
}

std::string join(const std::vector<std::string> &v, const char *last) {
  std::string t;
  for (size_t k = 0; k < v.size(); k++) {
    if (k) t += k + 1 == v.size() ? last : ", ";
    t += v[k];
  }
  return t;
}

// Which parameters a set of weak directions moves: named[k] for column k.
struct Named {
  bool cam_any[2] = {false, false};
  bool pos_across[2], dist[2], rot[2][3], focal[2], pp[2], k1[2];
  std::vector<int> points;
};

Named named_of(const VX &share, const Layout &L, int npoint) {
  Named nm;
  double mx = share.maxCoeff();
  auto on = [&](int k) { return mx > 0 && share(k) >= SHARE_NAMED * mx; };
  for (int i = 0; i < 2; i++) {
    int o = L.cam_off[i];
    nm.pos_across[i] = on(o) || on(o + 1);
    nm.dist[i] = on(o + 2);
    for (int a = 0; a < 3; a++) nm.rot[i][a] = on(o + 3 + a);
    nm.focal[i] = L.intr && (on(o + 6) || on(o + 7));
    nm.pp[i] = L.intr && (on(o + 8) || on(o + 9));
    nm.k1[i] = L.intr && on(o + 10);
    nm.cam_any[i] = nm.pos_across[i] || nm.dist[i] || nm.rot[i][0] || nm.rot[i][1] ||
                    nm.rot[i][2] || nm.focal[i] || nm.pp[i] || nm.k1[i];
  }
  if (L.tool_off >= 0)
    for (int j = 0; j < npoint; j++)
      if (on(L.tool_off + 3 * j) || on(L.tool_off + 3 * j + 1) || on(L.tool_off + 3 * j + 2))
        nm.points.push_back(j);
  return nm;
}

std::vector<std::string> cam_words(const Named &nm, int i) {
  std::vector<std::string> w;
  if (nm.focal[i]) w.push_back("focal length");
  if (nm.pos_across[i] && nm.dist[i]) w.push_back("position");
  else if (nm.dist[i]) w.push_back("distance along its optical axis");
  else if (nm.pos_across[i]) w.push_back("position across its optical axis");
  const bool *r = nm.rot[i];
  if (r[0] && r[1] && r[2]) w.push_back("orientation");
  else if (r[0] && r[1]) w.push_back("rotation about its image x and y axes");
  else if (r[0] && r[2]) w.push_back("rotation about its image x axis and its optical axis");
  else if (r[1] && r[2]) w.push_back("rotation about its image y axis and its optical axis");
  else if (r[0]) w.push_back("rotation about its image x axis");
  else if (r[1]) w.push_back("rotation about its image y axis");
  else if (r[2]) w.push_back("rotation about its optical axis");
  if (nm.pp[i]) w.push_back("principal point");
  if (nm.k1[i]) w.push_back("radial distortion k1");
  return w;
}

std::string point_name(const Ctx &C, int j) {
  const char *const *nm = C.prob->point_name;
  return nm && nm[j] ? std::string(nm[j]) : fmt("%d", j);
}

// The parameters named: tool offsets and, per camera, "camera i <words>".
struct What {
  std::string tool;
  std::vector<std::string> cams;
  int nwords = 0;
  bool multi = false;     // a camera has more than one word: join the cameras with ", and "
  std::string cams_text() const { return join(cams, multi ? ", and " : " and "); }
};

What what_of(const Named &nm, const Ctx &C, int npoint) {
  What w;
  for (int i = 0; i < 2; i++) {
    std::vector<std::string> cw = cam_words(nm, i);
    w.nwords += (int)cw.size();
    w.multi |= cw.size() > 1;
    if (!cw.empty()) w.cams.push_back(fmt("camera %d ", i) + join(cw, " and "));
  }
  if (!nm.points.empty()) {
    if ((int)nm.points.size() == npoint) w.tool = "tool point offsets";
    else {
      std::vector<std::string> p;
      for (int j : nm.points) p.push_back(point_name(C, j));
      w.tool = "tool point offsets of " + join(p, " and ");
    }
  }
  return w;
}

// "<what> are not separable[ from <what>]" / "<what> is not observable".
std::string not_text(const What &w) {
  if (!w.tool.empty() && !w.cams.empty()) return w.tool + " are not separable from " + w.cams_text();
  if (!w.tool.empty()) return w.tool + " are not observable";
  if (w.nwords >= 2) return w.cams_text() + " are not separable";
  if (w.nwords == 1) return w.cams[0] + " is not observable";
  return "a combination of parameters is not observable";
}

std::string list_text(const What &w) {
  if (w.tool.empty() && w.cams.empty()) return "no named parameter";
  if (w.cams.empty()) return w.tool;
  return w.tool.empty() ? w.cams_text() : w.tool + (w.multi ? ", and " : " and ") + w.cams_text();
}

std::string cause_text(const Named &nm, const Design &d, const Ctx &C) {
  for (int i = 0; i < 2; i++)
    if (nm.cam_any[i] && d.ncam[i] == 0) return fmt("camera %d has no observations", i);
  for (int j : nm.points)
    if (d.npt[j] == 0) return "tool point " + point_name(C, j) + " has no observations";
  bool cams = nm.cam_any[0] || nm.cam_any[1];
  if (!nm.points.empty() && cams) {
    if (d.rot_rad[0] < ROT_NONE_RAD) return "the poses do not rotate the tool";
    if (d.rot_rad[1] < ROT_NONE_RAD)
      return "the poses rotate the tool about one axis only, " + vec_text(d.rot_dir[0]);
  }
  for (int i = 0; i < 2; i++)
    if (nm.focal[i] && nm.dist[i])
      return fmt("the poses do not vary in depth along camera %d's optical axis enough (the "
                 "points' depths span %.0f mm at %.0f mm)",
                 i, d.depth_max[i] - d.depth_min[i], d.depth_mean[i]);
  if (d.trans_mm[0] < TRANS_NONE_MM) return "the poses do not translate the tool";
  if (d.trans_mm[1] < TRANS_NONE_MM && (nm.dist[0] || nm.dist[1] || nm.pos_across[0] || nm.pos_across[1]))
    return "the poses translate the tool along one line only, " + vec_text(d.trans_dir[0]);
  return "the poses do not separate them";
}

void fill_sigma(vs_calib_result_t *out, const VX &sd, const MX &Cov, const Layout &L,
                const State &s) {
  for (int i = 0; i < 2; i++) {
    int o = L.cam_off[i];
    vs_calib_sigma_t &g = out->sigma[i];
    for (int a = 0; a < 3; a++) {
      g.c_C_mm[a] = sd(o + a);
      g.rot_rad[a] = sd(o + 3 + a);
    }
    M3 R = camR(s.cam[i]);
    M3 Sw = R.transpose() * M3(Cov.block<3, 3>(o, o)) * R;  // c_W = c + R^T dc
    for (int a = 0; a < 3; a++) g.c_W_mm[a] = std::min(1e300, std::sqrt(std::max(0.0, Sw(a, a))));
    if (L.intr) {
      g.fx_px = sd(o + 6); g.fy_px = sd(o + 7); g.cx_px = sd(o + 8); g.cy_px = sd(o + 9);
      g.k1 = sd(o + 10);
    }
  }
  if (L.tool_off >= 0)
    for (size_t j = 0; j < s.X.size(); j++)
      for (int a = 0; a < 3; a++) out->sigma_X_T_mm[j][a] = sd(L.tool_off + 3 * (int)j + a);
}

double cond_of(const VX &sv) {
  double smin = sv(sv.size() - 1);
  return smin > 0 ? std::min(1e300, sv(0) / smin) : 1e300;
}

}  // namespace

namespace vs {
namespace calib {

int analyse(vs_calib_result_t *out, const Ctx &C, const State &s, const Eval &E) {
  MX Js;
  VX scale;
  scaled(Js, scale, E);
  Eigen::JacobiSVD<MX> svd(Js, Eigen::ComputeThinV);
  VX sv = svd.singularValues();
  const MX &V = svd.matrixV();
  int n = (int)sv.size(), m = (int)E.r.size();
  out->cond = cond_of(sv);
  out->sigma_rel_min = sv(0) > 0 ? sv(n - 1) / sv(0) : 0;
  for (int i = 0; i < 2; i++) {
    Eigen::JacobiSVD<MX> sc(Js.middleCols(C.L.cam_off[i], C.L.ncp));
    out->cond_cam[i] = cond_of(sc.singularValues());
  }
  // covariance s0^2 (J^T W J)^-1 = s0^2 S V Sigma^-2 V^T S
  double chi = E.w.cwiseProduct(E.r.cwiseAbs2()).sum();
  double s0sq = m > n ? chi / (m - n) : 0;
  out->s0_px = std::sqrt(s0sq);
  VX inv2(n);
  for (int k = 0; k < n; k++) inv2(k) = 1 / std::max(sv(k) * sv(k), 1e-300);
  MX Cs = V * inv2.asDiagonal() * V.transpose();
  MX Cov = scale.asDiagonal() * Cs * scale.asDiagonal() * s0sq;
  VX sd(n);
  for (int k = 0; k < n; k++) sd(k) = std::min(1e300, std::sqrt(std::max(0.0, Cov(k, k))));
  fill_sigma(out, sd, Cov, C.L, s);

  // the weak directions (or the weakest one) and the words
  double thr = C.sigma_rel_min * sv(0);
  int nweak = 0;
  while (nweak < n && sv(n - 1 - nweak) < thr) nweak++;
  bool bad = nweak > 0 || !(sv(0) > 0);
  VX share = VX::Zero(n);
  for (int l = 0; l < std::max(nweak, 1); l++) share += V.col(n - 1 - l).cwiseAbs2();
  Named nm = named_of(share, C.L, (int)s.X.size());
  Design d = design_of(C, s);
  What w = what_of(nm, C, (int)s.X.size());
  std::string t;
  if (bad)
    t = not_text(w) + ": " + cause_text(nm, d, C) +
        fmt(" (%d relative singular value%s below %.0e, the smallest %.1e; ", nweak,
            nweak == 1 ? "" : "s", C.sigma_rel_min, out->sigma_rel_min) +
        design_text(d) + ")";
  else
    t = fmt("ok: the weakest combination (relative singular value %.1e >= %.0e) moves ",
            out->sigma_rel_min, C.sigma_rel_min) +
        list_text(w) + "; " + design_text(d);
  textf(out->verdict, sizeof out->verdict, "%s", t.c_str());
  return bad ? VS_E_UNOBSERVABLE : VS_OK;
}

}  // namespace calib
}  // namespace vs
