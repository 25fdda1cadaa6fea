// Named corner / line / setpoint / line2 features (see trk_track.h).
#include "trk_track.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>

namespace trk {
namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap(double a)
{
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

bool name_ok(const std::string &n)
{
  if (n.empty() || n.size() > 63) return false;
  for (unsigned char ch : n)
    if (ch <= ' ' || ch > '~') return false;
  return true;
}

bool is_point(int kind) { return kind == KIND_CORNER || kind == KIND_SETPOINT || kind == KIND_INTERSECTION; }

bool is_line(int kind) { return kind == KIND_LINE || kind == KIND_LINE2 || kind == KIND_MIDLINE; }


// What a derived feature's references must be, and the config keys that name them.
bool ref_ok(int kind, int ref_kind)
{
  if (kind == KIND_SETPOINT) return ref_kind == KIND_CORNER;
  if (kind == KIND_LINE2) return is_point(ref_kind);
  if (kind == KIND_MIDLINE) return ref_kind == KIND_LINE || ref_kind == KIND_LINE2;
  return is_line(ref_kind);
}

const char *ref_key(int kind) { return kind == KIND_SETPOINT ? "c" : kind == KIND_LINE2 ? "p" : "l"; }

const char *ref_rule(int kind)
{
  return kind == KIND_SETPOINT ? ", a setpoint needs two corners"
         : kind == KIND_LINE2  ? ", a line2 needs two points (corners or setpoints)"
         : kind == KIND_MIDLINE ? ", a midline needs two lines (tracked lines or line2)"
                                : ", an intersection needs two lines (tracked lines, line2 or midlines)";
}

bool good(const CamState &c) { return c.placed && c.status != ST_LOST; }

// outside the image's area [-0.5, w - 0.5] x [-0.5, h - 0.5]
bool outside(const Image &img, double x, double y)
{
  return !(x >= -0.5 && x <= img.width - 0.5 && y >= -0.5 && y <= img.height - 0.5);
}

// the name's prefix before its last '.' ("" if it has none): the object it belongs to
std::string object_of(const std::string &name)
{
  size_t dot = name.rfind('.');
  return dot == std::string::npos || dot == 0 ? std::string() : name.substr(0, dot);
}

}  // namespace

const char *kind_name(int kind)
{
  switch (kind) {
  case KIND_CORNER: return "corner";
  case KIND_LINE: return "line";
  case KIND_SETPOINT: return "setpoint";
  case KIND_LINE2: return "line2";
  case KIND_MIDLINE: return "midline";
  case KIND_INTERSECTION: return "intersection";
  }
  return "?";
}

bool kind_is_derived(int kind)
{
  return kind == KIND_SETPOINT || kind == KIND_LINE2 || kind == KIND_MIDLINE ||
         kind == KIND_INTERSECTION;
}

const char *lost_reason_name(int reason)
{
  switch (reason) {
  case LR_NONE: return "";
  case LR_NOT_PLACED: return "not placed";
  case LR_NOT_FOUND: return "not found";
  case LR_OUTSIDE: return "outside the image";
  case LR_INPUT_LOST: return "input lost";
  case LR_INCONSISTENT: return "inconsistent with its siblings";
  }
  return "?";
}

int Tracker::add(const std::string &name, int kind, std::string *err)
{
  if (!name_ok(name)) {
    *err = "bad feature name '" + name + "' (1..63 printable characters, no spaces)";
    return -1;
  }
  if (find(name) >= 0) {
    *err = "feature '" + name + "' defined twice";
    return -1;
  }
  if ((int)feats_.size() >= kMaxFeatures) {
    *err = "too many features (at most 64)";
    return -1;
  }
  Feature f;
  f.name = name;
  f.kind = kind;
  feats_.push_back(f);
  groups_dirty_ = true;
  return (int)feats_.size() - 1;
}

int Tracker::find(const std::string &name) const
{
  for (size_t i = 0; i < feats_.size(); i++)
    if (feats_[i].name == name) return (int)i;
  return -1;
}

int Tracker::resolve(std::string *err)
{
  for (auto &f : feats_) {
    if (!kind_is_derived(f.kind)) continue;
    for (int k = 0; k < 2; k++) {
      int i = find(f.ref[k]);
      if (i < 0) {
        *err = "feature '" + f.name + "': " + ref_key(f.kind) + std::to_string(k + 1) +
               " names unknown feature '" + f.ref[k] + "'";
        return -1;
      }
      int rk = feats_[i].kind;
      if (!ref_ok(f.kind, rk)) {
        *err = "feature '" + f.name + "': '" + f.ref[k] + "' is a " + kind_name(rk) + ref_rule(f.kind);
        return -1;
      }
      f.iref[k] = i;
    }
  }
  return 0;
}

namespace {

// camera is 0 or 1; else err says what could not be placed.
bool camera_ok(int camera, int kind, std::string *err)
{
  if (camera == 0 || camera == 1) return true;
  *err = std::string("camera must be 0 or 1 to place a ") + kind_name(kind);
  return false;
}

// Every coordinate finite and within 1e5 px.
bool coords_ok(std::initializer_list<double> v)
{
  for (double x : v)
    if (!std::isfinite(x) || std::fabs(x) > 1e5) return false;
  return true;
}

}  // namespace

int Tracker::place(const std::string &name, int kind, int camera, const CamState &c,
                   std::string *err)
{
  int i = find(name);
  if (i < 0 && (i = add(name, kind, err)) < 0) return -1;
  Feature &f = feats_[i];
  if (f.kind != kind) {
    *err = "feature '" + name + "' is a " + kind_name(f.kind) + ", not a " + kind_name(kind);
    return -1;
  }
  f.in_cam[camera] = true;
  f.cam[camera] = c;
  return 0;
}

int Tracker::init_corner(const std::string &name, int camera, double x, double y, double a1,
                         double a2, std::string *err)
{
  if (!camera_ok(camera, KIND_CORNER, err)) return -1;
  if (!coords_ok({x, y}) || !std::isfinite(a1) || !std::isfinite(a2)) {
    *err = "corner position or angles not finite";
    return -1;
  }
  double between = std::fabs(wrap(a1 - a2));
  double minang = p_.min_angle_deg * kPi / 180.0;
  if (between < minang || between > kPi - minang) {
    *err = "corner arms " + std::to_string(between * 180 / kPi) +
           " deg apart: must be between min_angle_deg and 180 - min_angle_deg";
    return -1;
  }
  CamState c;
  c.placed = true;
  c.fresh = true;
  c.x = x, c.y = y, c.ang[0] = wrap(a1), c.ang[1] = wrap(a2);
  return place(name, KIND_CORNER, camera, c, err);
}

int Tracker::init_line(const std::string &name, int camera, double x0, double y0, double x1,
                       double y1, std::string *err)
{
  if (!camera_ok(camera, KIND_LINE, err)) return -1;
  if (!coords_ok({x0, y0, x1, y1})) {
    *err = "line end points not finite";
    return -1;
  }
  double len = std::hypot(x1 - x0, y1 - y0);
  if (len < 8.0) {
    *err = "line segment shorter than 8 px";
    return -1;
  }
  CamState c;
  c.placed = true;
  c.fresh = true;
  c.x = 0.5 * (x0 + x1), c.y = 0.5 * (y0 + y1);
  c.ang[0] = std::atan2(y1 - y0, x1 - x0);
  c.tx = std::cos(c.ang[0]), c.ty = std::sin(c.ang[0]);
  c.length = std::min(len, 400.0);
  return place(name, KIND_LINE, camera, c, err);
}

int Tracker::set_setpoint(const std::string &name, double d1, double d2, std::string *err)
{
  int i = find(name);
  if (i < 0) {
    *err = "no feature '" + name + "'";
    return -1;
  }
  if (feats_[i].kind != KIND_SETPOINT) {
    *err = "feature '" + name + "' is a " + kind_name(feats_[i].kind) + ", not a setpoint";
    return -1;
  }
  if (!std::isfinite(d1) || !std::isfinite(d2) || std::fabs(d1) > 100 || std::fabs(d2) > 100) {
    *err = "d1, d2 must be finite and within +-100";
    return -1;
  }
  feats_[i].d1 = d1;
  feats_[i].d2 = d2;
  return 0;
}

int Tracker::remove(const std::string &name, int camera, std::string *err)
{
  int i = find(name);
  if (i < 0) {
    *err = "no feature '" + name + "'";
    return -1;
  }
  Feature &f = feats_[i];
  if (f.kind != KIND_CORNER && f.kind != KIND_LINE) {
    *err = "feature '" + name + "' is derived: remove the features it is made of";
    return -1;
  }
  if (camera < -1 || camera > 1) {
    *err = "camera must be -1, 0 or 1";
    return -1;
  }
  for (int k = 0; k < 2; k++)
    if (camera == -1 || camera == k) f.cam[k] = CamState();
  return 0;
}

void Tracker::set_cameras(const vs_rig_t *rig)
{
  have_rig_ = rig != nullptr;
  if (rig) rig_ = *rig;
}

// ---------------------------------------------------------------------------------------------
// Corners: one attempt at a place, the checks, the state update
// ---------------------------------------------------------------------------------------------

// Two arm fits from one corner estimate, the corner they give, and the checks' verdict.
struct Tracker::Attempt {
  EdgeFit fit[2];
  int alive = -1;         // fit_corner() found one arm only: which
  double cx = 0, cy = 0;  // corner, px
  double a[2] = {0, 0};   // fitted arm directions, rad
  int status = ST_LOST;
};

// A place to search: centre (px), search half-width (px) and the arm directions expected there.
struct Tracker::Window {
  double x = 0, y = 0, search = 0;
  double ang[2] = {0, 0};
};

namespace {

constexpr int kMaxWindows = 12;      // search windows per lost primitive and frame
constexpr int kPathWindows = 3;      // of them along the velocity's path, besides the prediction
constexpr int kEpipolarWindows = 4;  // of them along the epipolar line
constexpr int kMaxEpipolar = 32;     // window centres kept along one epipolar line
constexpr double kSiblingArmCos = 0.9962;  // cos 5°: a sibling's arm points at the corner

}  // namespace

// Constant velocity on the capture times, the displacement capped at max_jump_px.
void Tracker::predict(const CamState &c, double *x, double *y) const
{
  *x = c.x, *y = c.y;
  double dt = (now_ - c.t_good) * 1e-6;
  if (!p_.predictor || !c.have_v || dt <= 0) return;
  double dx = c.vx * dt, dy = c.vy * dt, d = std::hypot(dx, dy);
  if (d > p_.max_jump_px) dx *= p_.max_jump_px / d, dy *= p_.max_jump_px / d;
  *x += dx, *y += dy;
}

// The checks of a corner fit against the corner's state, with the arm directions expected
// (ang_ref: the last good ones, or those predicted from the siblings). Sets a->status.
bool Tracker::accept(const CamState &c, const double ang_ref[2], Attempt *a) const
{
  double maxchg = p_.max_angle_change_deg * kPi / 180.0;
  double L = p_.edge.length_px, off = p_.corner_gap_px + 0.5 * L;
  int st = ST_OK;
  for (int k = 0; k < 2; k++) {
    const EdgeFit &e = a->fit[k];
    a->a[k] = std::atan2(e.ty, e.tx);
    double frac = e.nsamples > 0 ? (double)e.ninliers / e.nsamples : 0.0;
    double ref = c.ref_contrast[k];
    bool contrast_ok = ref <= 0 || (e.contrast >= ref / p_.contrast_ratio &&
                                    e.contrast <= ref * p_.contrast_ratio);
    bool turn_ok = std::fabs(wrap(a->a[k] - ang_ref[k])) <= maxchg;
    bool pol_ok = c.pol[k] == 0 || e.polarity == c.pol[k];
    if (!contrast_ok || !turn_ok || !pol_ok || frac < p_.weak_inlier_frac) st = ST_LOST;
    else if (st == ST_OK && (frac < p_.ok_inlier_frac || e.rms_px > p_.ok_rms_px)) st = ST_WEAK;
  }
  double between = std::fabs(wrap(a->a[0] - a->a[1]));
  double minang = p_.min_angle_deg * kPi / 180.0;
  double before = std::fabs(wrap(ang_ref[0] - ang_ref[1]));
  if (between < minang || between > kPi - minang || std::fabs(between - before) > maxchg)
    st = ST_LOST;
  // the corner must lie near the near ends of both segments (not beyond them)
  for (int k = 0; k < 2 && st != ST_LOST; k++) {
    const EdgeFit &e = a->fit[k];
    double along = (e.px - a->cx) * e.tx + (e.py - a->cy) * e.ty;
    if (along < 0.5 * L || along > off + 0.5 * L + p_.edge.search_px) st = ST_LOST;
  }
  a->status = st;
  return st != ST_LOST;
}

// Both arms from the corner estimate (px, py) with arm directions ang, searched +-search; the
// segments re-placed on the new corner and refitted (up to 3 passes) when it moved: a
// prediction that was off along an arm leaves part of the other arm's segment past the corner.
// Returns the number of arms found in the last pass (2: corner in a->cx, a->cy; 1: a->alive).
int Tracker::fit_corner(const Image &img, const CamState &c, double px, double py,
                        const double ang[2], double search, Attempt *a) const
{
  EdgeParams ep = p_.edge;
  ep.max_turn_rad = p_.max_angle_change_deg * kPi / 180.0;
  double off = p_.corner_gap_px + 0.5 * ep.length_px;
  double an[2] = {ang[0], ang[1]};
  for (int iter = 0; iter < 3; iter++) {
    bool found[2];
    for (int k = 0; k < 2; k++) {
      double ux = std::cos(an[k]), uy = std::sin(an[k]);
      a->fit[k] = edge_fit(img, ep, px + off * ux, py + off * uy, an[k], c.pol[k], search);
      found[k] = a->fit[k].found;
    }
    if (!found[0] || !found[1]) {
      a->alive = found[0] ? 0 : found[1] ? 1 : -1;
      return a->alive >= 0 ? 1 : 0;
    }
    const EdgeFit &f0 = a->fit[0], &f1 = a->fit[1];
    if (!line_intersect(f0.px, f0.py, f0.tx, f0.ty, f1.px, f1.py, f1.tx, f1.ty, &a->cx, &a->cy))
      return 0;
    if (std::hypot(a->cx - px, a->cy - py) < 0.75) break;
    px = a->cx, py = a->cy;
    search = p_.edge.search_px;
    for (int k = 0; k < 2; k++) an[k] = std::atan2(a->fit[k].ty, a->fit[k].tx);
  }
  return 2;
}

// One search window: both arms at (px, py); if only one is found, the corner lies on its
// line: the other arm's segment is re-placed at points along that line (from the projection
// of (px, py), steps of search_px, up to 2 search_px either way) and the corner refitted from
// the first place it is found. True if an attempt passes the checks (in *a).
bool Tracker::try_corner(const Image &img, const CamState &c, double px, double py,
                         const double ang_ref[2], double search, Attempt *a) const
{
  int n = fit_corner(img, c, px, py, ang_ref, search, a);
  if (n == 2) return accept(c, ang_ref, a);
  if (n == 0) return false;
  int j = a->alive, k = 1 - j;
  const EdgeFit fj = a->fit[j];
  double aj = std::atan2(fj.ty, fj.tx);
  double maxchg = p_.max_angle_change_deg * kPi / 180.0;
  double ref = c.ref_contrast[j];
  if (std::fabs(wrap(aj - ang_ref[j])) > maxchg || (c.pol[j] != 0 && fj.polarity != c.pol[j]) ||
      (ref > 0 && (fj.contrast < ref / p_.contrast_ratio || fj.contrast > ref * p_.contrast_ratio)))
    return false;  // the arm found is not this corner's: nothing to re-place along
  double ak = ang_ref[k] + wrap(aj - ang_ref[j]);  // the other arm turned as much
  EdgeParams ep = p_.edge;
  ep.max_turn_rad = maxchg;
  double off = p_.corner_gap_px + 0.5 * ep.length_px;
  double s0 = (px - fj.px) * fj.tx + (py - fj.py) * fj.ty;
  double step = p_.edge.search_px, reach = std::max(2.0 * p_.edge.search_px, search);
  int nsteps = (int)std::floor(reach / step);
  for (int i = 0; i <= 2 * nsteps; i++) {
    double s = s0 + step * ((i + 1) / 2) * (i % 2 ? 1 : -1);
    double qx = fj.px + s * fj.tx, qy = fj.py + s * fj.ty;
    EdgeFit fk = edge_fit(img, ep, qx + off * std::cos(ak), qy + off * std::sin(ak), ak, c.pol[k],
                          p_.edge.search_px);
    double cx, cy;
    if (!fk.found || !line_intersect(fj.px, fj.py, fj.tx, fj.ty, fk.px, fk.py, fk.tx, fk.ty, &cx, &cy))
      continue;
    double an[2];
    an[j] = aj;
    an[k] = std::atan2(fk.ty, fk.tx);
    Attempt b;
    if (fit_corner(img, c, cx, cy, an, p_.edge.search_px, &b) == 2 && accept(c, ang_ref, &b)) {
      *a = b;
      return true;
    }
  }
  return false;
}

// A corner's edges end at it: an edge that goes on through the corner (fitted on the far side
// of it, either polarity, on the same line) makes a T-junction or a crossing, such as an
// occluder's edge across an arm, not a corner. Checked on corners found by the lost search,
// whose windows are wide enough to reach such junctions.
bool Tracker::ends_at_corner(const Image &img, const Attempt &a) const
{
  EdgeParams ep = p_.edge;
  ep.max_turn_rad = p_.max_angle_change_deg * kPi / 180.0;
  double off = p_.corner_gap_px + 0.5 * ep.length_px;
  for (int k = 0; k < 2; k++) {
    const EdgeFit &f = a.fit[k];
    EdgeFit e = edge_fit(img, ep, a.cx - off * f.tx, a.cy - off * f.ty, a.a[k], 0, 2.0);
    if (e.found && e.ninliers >= p_.weak_inlier_frac * e.nsamples) return false;
  }
  return true;
}

// A found corner becomes the state: position, arms, polarity, contrast, sigma, and the
// velocity from the last good frame (when that was at most predict_hold_s ago).
void Tracker::commit_corner(CamState *c, const Attempt &a)
{
  double dt = (now_ - c->t_good) * 1e-6;
  if (c->tracked && dt > 0 && dt <= p_.predict_hold_s)
    c->vx = (a.cx - c->x) / dt, c->vy = (a.cy - c->y) / dt, c->have_v = true;
  else if (!c->tracked || dt > 0)  // (a frame not later than the last keeps the velocity)
    c->vx = c->vy = 0, c->have_v = false;
  c->x = a.cx, c->y = a.cy;
  for (int k = 0; k < 2; k++) {
    c->ang[k] = a.a[k];
    c->pol[k] = a.fit[k].polarity;
    c->ref_contrast[k] = c->ref_contrast[k] <= 0 ? a.fit[k].contrast
                                                 : 0.9 * c->ref_contrast[k] + 0.1 * a.fit[k].contrast;
  }
  // each line's offset error at the corner: at its fit point plus the direction error times
  // the distance to the corner; the corner moves by that over sin(angle)
  double var = 0;
  for (int k = 0; k < 2; k++) {
    const EdgeFit &e = a.fit[k];
    double D = std::hypot(e.px - a.cx, e.py - a.cy);
    var += e.sigma_d_px * e.sigma_d_px + D * D * e.sigma_theta * e.sigma_theta;
  }
  c->sigma = std::sqrt(var) / std::fabs(std::sin(wrap(a.a[0] - a.a[1])));
  c->status = a.status;
  c->reason = LR_NONE;
  c->tracked = true;
  c->t_good = now_;
  c->lost_frames = 0;
  c->pred = false;
}

// A corner tracked in the previous frame (or just placed): at its prediction, +-search_px.
// False (and LOST) if not found there.
bool Tracker::track_corner(const Image &img, CamState *c)
{
  c->fresh = false;
  double px, py;
  predict(*c, &px, &py);
  Attempt a;
  if (try_corner(img, *c, px, py, c->ang, p_.edge.search_px, &a)) {
    commit_corner(c, a);
    return true;
  }
  // the prediction extrapolated the velocity over a gap of frames: the object may have
  // stopped in it (a controller that holds the arm when frames go missing), so the corner is
  // looked for where it was last seen too
  if (std::hypot(px - c->x, py - c->y) > 0.5 * p_.edge.search_px &&
      try_corner(img, *c, c->x, c->y, c->ang, p_.edge.search_px, &a)) {
    commit_corner(c, a);
    return true;
  }
  c->status = ST_LOST;
  c->reason = LR_NOT_FOUND;
  c->lost_frames = 1;
  return false;
}

// ---------------------------------------------------------------------------------------------
// Lost corners: where to look
// ---------------------------------------------------------------------------------------------

// Corners of one object: the same name prefix before the last '.'.
void Tracker::group_siblings()
{
  for (auto &f : feats_) {
    f.nsib = 0;
    std::string obj = object_of(f.name);
    if (f.kind != KIND_CORNER || obj.empty()) continue;
    for (int j = 0; j < (int)feats_.size() && f.nsib < kMaxSiblings; j++)
      if (&feats_[j] != &f && feats_[j].kind == KIND_CORNER && object_of(feats_[j].name) == obj)
        f.sib[f.nsib++] = j;
  }
  groups_dirty_ = false;
}

// The siblings tracked now, with their positions in this corner's last good frame.
void Tracker::snapshot_siblings(int fi, int cam)
{
  Feature &f = feats_[fi];
  CamState &c = f.cam[cam];
  c.nref = 0;
  for (int i = 0; i < f.nsib; i++) {
    const Feature &s = feats_[f.sib[i]];
    if (!s.in_cam[cam] || !good(s.cam[cam])) continue;
    SiblingRef &r = c.ref[c.nref++];
    r.feature = f.sib[i];
    r.x = s.cam[cam].x, r.y = s.cam[cam].y;
    r.ang[0] = s.cam[cam].ang[0], r.ang[1] = s.cam[cam].ang[1];
  }
}

namespace {

// Least-squares 2-D transform q = A p + t from n point pairs (A row-major 2x2): translation
// (n = 1), similarity (n = 2, or collinear points), affine (n >= 3). *rho = rms residual, px.
bool fit_transform(const double *p, const double *q, int n, double A[4], double t[2], double *rho)
{
  A[0] = 1, A[1] = 0, A[2] = 0, A[3] = 1;
  double pm[2] = {0, 0}, qm[2] = {0, 0};
  for (int i = 0; i < n; i++)
    for (int d = 0; d < 2; d++) pm[d] += p[2 * i + d] / n, qm[d] += q[2 * i + d] / n;
  bool affine = false;
  if (n >= 3) {
    double sxx = 0, sxy = 0, syy = 0, b[2][2] = {{0, 0}, {0, 0}};
    for (int i = 0; i < n; i++) {
      double x = p[2 * i] - pm[0], y = p[2 * i + 1] - pm[1];
      sxx += x * x, sxy += x * y, syy += y * y;
      for (int d = 0; d < 2; d++) {
        double v = q[2 * i + d] - qm[d];
        b[d][0] += x * v, b[d][1] += y * v;
      }
    }
    double det = sxx * syy - sxy * sxy;
    if (det > 1e-3 * (sxx + syy) * (sxx + syy) && det > 1.0) {
      for (int d = 0; d < 2; d++) {
        A[2 * d] = (b[d][0] * syy - b[d][1] * sxy) / det;
        A[2 * d + 1] = (b[d][1] * sxx - b[d][0] * sxy) / det;
      }
      affine = true;
    }
  }
  if (!affine && n >= 2) {  // similarity: q - qm = (a -b; b a)(p - pm)
    double num_a = 0, num_b = 0, den = 0;
    for (int i = 0; i < n; i++) {
      double x = p[2 * i] - pm[0], y = p[2 * i + 1] - pm[1];
      double u = q[2 * i] - qm[0], v = q[2 * i + 1] - qm[1];
      num_a += x * u + y * v, num_b += x * v - y * u, den += x * x + y * y;
    }
    if (den > 1.0) A[0] = num_a / den, A[1] = -num_b / den, A[2] = num_b / den, A[3] = num_a / den;
  }
  t[0] = qm[0] - A[0] * pm[0] - A[1] * pm[1];
  t[1] = qm[1] - A[2] * pm[0] - A[3] * pm[1];
  double se = 0;
  for (int i = 0; i < n; i++) {
    double ex = A[0] * p[2 * i] + A[1] * p[2 * i + 1] + t[0] - q[2 * i];
    double ey = A[2] * p[2 * i] + A[3] * p[2 * i + 1] + t[1] - q[2 * i + 1];
    se += ex * ex + ey * ey;
  }
  *rho = n > 0 ? std::sqrt(se / n) : 0.0;
  return std::isfinite(A[0] + A[1] + A[2] + A[3] + t[0] + t[1]);
}

}  // namespace

// Where the siblings tracked now put this lost corner: the intersection of two of their arms'
// lines that pointed at it in its last good frame (exact for straight edges under any motion),
// else the 2-D transform of the siblings' motion since then applied to its last position
// (projected onto one such line if there is one). Arms: the siblings' reversed arms, else the
// transform's. Returns false without siblings tracked now; *rho is the spread of the fit, px.
// *strong: from two lines or at least two siblings (not a translation alone).
bool Tracker::sibling_predict(int fi, int cam, double *x, double *y, double ang[2], double *rho,
                              bool *strong) const
{
  const CamState &c = feats_[fi].cam[cam];
  double p[2 * kMaxSiblings], q[2 * kMaxSiblings];
  double lp[2 * kMaxSiblings][2], lt[2 * kMaxSiblings][2];  // lines: point, unit direction
  int larm[2 * kMaxSiblings];                               // this corner's arm toward it (-1)
  int n = 0, nl = 0;
  for (int i = 0; i < c.nref; i++) {
    const SiblingRef &r = c.ref[i];
    const Feature &s = feats_[r.feature];
    if (!s.in_cam[cam] || !good(s.cam[cam])) continue;
    const CamState &sc = s.cam[cam];
    p[2 * n] = r.x, p[2 * n + 1] = r.y, q[2 * n] = sc.x, q[2 * n + 1] = sc.y;
    n++;
    double dx = c.x - r.x, dy = c.y - r.y, d = std::hypot(dx, dy);
    if (d < 1.0) continue;
    for (int a = 0; a < 2; a++) {
      if ((std::cos(r.ang[a]) * dx + std::sin(r.ang[a]) * dy) / d < kSiblingArmCos) continue;
      lp[nl][0] = sc.x, lp[nl][1] = sc.y;
      lt[nl][0] = std::cos(sc.ang[a]), lt[nl][1] = std::sin(sc.ang[a]);
      larm[nl] = -1;
      for (int k = 0; k < 2; k++)
        if (-(std::cos(c.ang[k]) * dx + std::sin(c.ang[k]) * dy) / d >= kSiblingArmCos) larm[nl] = k;
      nl++;
    }
  }
  if (n == 0) return false;
  double A[4], t[2];
  if (!fit_transform(p, q, n, A, t, rho)) return false;
  double px = A[0] * c.x + A[1] * c.y + t[0], py = A[2] * c.x + A[3] * c.y + t[1];
  for (int k = 0; k < 2; k++)
    ang[k] = std::atan2(A[2] * std::cos(c.ang[k]) + A[3] * std::sin(c.ang[k]),
                        A[0] * std::cos(c.ang[k]) + A[1] * std::sin(c.ang[k]));
  int bi = -1, bj = -1;
  double best = std::sin(p_.min_angle_deg * kPi / 180.0);
  for (int i = 0; i < nl; i++)
    for (int j = i + 1; j < nl; j++) {
      double s = std::fabs(lt[i][0] * lt[j][1] - lt[i][1] * lt[j][0]);
      if (s >= best) best = s, bi = i, bj = j;
    }
  *strong = n >= 2;
  if (bi >= 0) {
    line_intersect(lp[bi][0], lp[bi][1], lt[bi][0], lt[bi][1], lp[bj][0], lp[bj][1], lt[bj][0],
                   lt[bj][1], &px, &py);
    *rho = 0;
    *strong = true;
  } else if (nl > 0 && n >= 2) {
    double s = (px - lp[0][0]) * lt[0][0] + (py - lp[0][1]) * lt[0][1];
    px = lp[0][0] + s * lt[0][0], py = lp[0][1] + s * lt[0][1];
  }
  for (int i = 0; i < nl; i++)
    if (larm[i] >= 0) ang[larm[i]] = std::atan2(-lt[i][1], -lt[i][0]);
  *x = px, *y = py;
  return std::isfinite(px) && std::isfinite(py);
}

// Windows along the path of the last velocity: the prediction first, then points from the
// last good position (0) to 1.5 x the predicted displacement, spaced by reacquire_search_px,
// kPathWindows of them per frame in turn (the prediction alone when it is within half a window
// of the last position). Without a velocity (predictor off, never measured, or older than
// predict_hold_s): the last good position alone. Returns the count.
int Tracker::path_windows(const CamState &c, Window *w, int max) const
{
  double R = p_.reacquire_search_px;
  auto put = [&](int i, double x, double y) {
    w[i].x = x, w[i].y = y, w[i].search = R;
    w[i].ang[0] = c.ang[0], w[i].ang[1] = c.ang[1];
  };
  double age = (now_ - c.t_good) * 1e-6;
  double px, py;
  predict(c, &px, &py);
  double dx = px - c.x, dy = py - c.y, D = std::hypot(dx, dy);
  if (max < 1) return 0;
  if (!p_.predictor || !c.have_v || age > p_.predict_hold_s) {
    put(0, c.x, c.y);
    return 1;
  }
  put(0, px, py);
  if (D < 0.5 * R) return 1;
  int m = 1 + (int)std::ceil(1.5 * D / R);  // points f = i R / D, i = 0 .. m - 1
  int n = 1, start = (c.lost_frames - 1) * kPathWindows;
  for (int i = 0; i < std::min(kPathWindows, m) && n < max; i++) {
    double f = std::min(1.5, ((start + i) % m) * R / D);
    if (std::fabs(f - 1.0) * D < 0.5 * R) continue;  // the prediction itself
    put(n++, c.x + f * dx, c.y + f * dy);
  }
  return n;
}

namespace {

// Centres every B px along the epipolar line in camera ci of the ray d from the other camera
// co's centre (the ray sampled from 50 mm to 20 m), inside img, with their distances to
// (nx, ny). Returns the count (at most kMaxEpipolar).
int epipolar_centres(const vs_camera_t &co, const vs_camera_t &ci, const double d[3],
                     const Image &img, double B, double nx, double ny, double *cx, double *cy,
                     double *dist)
{
  const int kDepths = 48;
  int nc = 0;
  double lu = 0, lv = 0, arc = 0, next = 0;  // arc length walked, and of the next centre, px
  bool have_last = false;
  for (int s = 0; s < kDepths && nc < kMaxEpipolar; s++) {
    double lam = 50.0 * std::pow(400.0, s / (double)(kDepths - 1));
    double X[3] = {co.c[0] + lam * d[0], co.c[1] + lam * d[1], co.c[2] + lam * d[2]};
    double q[2], u, v;
    if (vs_project_point(q, nullptr, &ci, X) != 0 || vs_camera_point_to_pixel(&u, &v, &ci, q) != 0 ||
        std::fabs(u) > 1e5 || std::fabs(v) > 1e5)
      continue;
    double len = have_last ? std::hypot(u - lu, v - lv) : 0.0;
    for (; have_last && next <= arc + len && nc < kMaxEpipolar; next += B) {
      double t = len > 0 ? (next - arc) / len : 0.0;
      double x = lu + t * (u - lu), y = lv + t * (v - lv);
      if (!outside(img, x, y)) cx[nc] = x, cy[nc] = y, dist[nc] = std::hypot(x - nx, y - ny), nc++;
    }
    arc += len;
    lu = u, lv = v, have_last = true;
  }
  return nc;
}

}  // namespace

// Windows along the epipolar line, in this camera, of the corner's position in the other
// camera (nominal calibration): centres every epipolar_band_px along the line inside the
// image, searched +-epipolar_band_px. near_only: the one nearest (nx, ny) and its neighbours
// (if within a band of it); else kEpipolarWindows per frame in turn, nearest to (nx, ny)
// first. Returns the count (0 without cameras or without the corner in the other camera).
int Tracker::epipolar_windows(int fi, int cam, const Image &img, double nx, double ny,
                              bool near_only, const double ang[2], Window *w, int max) const
{
  const Feature &f = feats_[fi];
  int other = 1 - cam;
  if (!have_rig_ || max < 1 || !f.in_cam[other] || !good(f.cam[other])) return 0;
  const vs_camera_t &co = rig_.cam[other], &ci = rig_.cam[cam];
  double p[2];
  if (vs_camera_pixel_to_point(p, &co, f.cam[other].x, f.cam[other].y) != 0) return 0;
  double d[3];
  for (int i = 0; i < 3; i++) d[i] = co.R[i] * p[0] + co.R[3 + i] * p[1] + co.R[6 + i];
  double B = p_.epipolar_band_px;
  double cx[kMaxEpipolar], cy[kMaxEpipolar], dist[kMaxEpipolar];
  int nc = epipolar_centres(co, ci, d, img, B, nx, ny, cx, cy, dist);
  if (nc == 0) return 0;
  int order[kMaxEpipolar];
  for (int i = 0; i < nc; i++) order[i] = i;
  std::sort(order, order + nc, [&](int a, int b) { return dist[a] < dist[b]; });
  int n = 0, start = near_only ? 0 : (f.cam[cam].lost_frames - 1) * kEpipolarWindows;
  int want = near_only ? 2 : kEpipolarWindows;
  for (int i = 0; i < std::min(want, nc) && n < max; i++) {
    int k = order[(start + i) % nc];
    if (near_only && dist[k] > 2 * B) break;
    w[n].x = cx[k], w[n].y = cy[k], w[n].search = B;
    w[n].ang[0] = ang[0], w[n].ang[1] = ang[1];
    n++;
  }
  return n;
}

// A corner lost (now or before): predicted from its siblings (LOST "outside the image" if
// that is outside), searched there and along the epipolar line near it; without siblings
// along its velocity's path and the epipolar line. just_failed: not found at its prediction
// this frame (with predictor = false only the siblings and the epipolar line are searched in
// that frame).
void Tracker::search_corner(const Image &img, int fi, int cam, bool just_failed)
{
  CamState *c = &feats_[fi].cam[cam];
  Window w[kMaxWindows];
  int n = 0;
  bool out = false;
  double sx, sy, sang[2], rho;
  bool strong = false;
  c->pred = false;
  if (sibling_predict(fi, cam, &sx, &sy, sang, &rho, &strong)) {
    c->pred = strong;
    c->pred_x = sx, c->pred_y = sy;
    c->pred_sigma = std::sqrt(c->sigma * c->sigma + rho * rho +
                              p_.predicted_sigma_px * p_.predicted_sigma_px);
    out = outside(img, sx, sy);
    if (!out) {
      for (double s : {p_.edge.search_px, p_.reacquire_search_px}) {
        w[n].x = sx, w[n].y = sy, w[n].search = s;
        w[n].ang[0] = sang[0], w[n].ang[1] = sang[1];
        n++;
      }
      n += epipolar_windows(fi, cam, img, sx, sy, true, sang, w + n, kMaxWindows - n);
    }
  } else {
    double px, py;
    predict(*c, &px, &py);
    out = c->have_v && (now_ - c->t_good) * 1e-6 <= p_.predict_hold_s && outside(img, px, py);
    if (p_.predictor || !just_failed) n += path_windows(*c, w + n, kMaxWindows - n);
    n += epipolar_windows(fi, cam, img, px, py, false, c->ang, w + n, kMaxWindows - n);
  }
  for (int i = 0; i < n; i++) {
    Attempt a;
    if (outside(img, w[i].x, w[i].y)) continue;
    if (!try_corner(img, *c, w[i].x, w[i].y, w[i].ang, w[i].search, &a)) continue;
    // a corner at a strong prediction from its siblings needs no junction test: there an edge
    // going on through it is another plate's that it touches (two plates' corners meeting, as
    // at a touch station), and the siblings already say where it is
    double from_pred = std::hypot(a.cx - c->pred_x, a.cy - c->pred_y);
    bool at_prediction = c->pred && from_pred <= std::max(3.0, 3.0 * c->pred_sigma);
    // and one far from a strong prediction is not it (a corner of what covers it, say)
    if (c->pred && from_pred > std::max(6.0, 4.0 * c->pred_sigma)) continue;
    if (at_prediction || ends_at_corner(img, a)) {
      commit_corner(c, a);
      return;
    }
  }
  c->status = ST_LOST;
  c->reason = out ? LR_OUTSIDE : LR_NOT_FOUND;
}

// ---------------------------------------------------------------------------------------------
// Lines
// ---------------------------------------------------------------------------------------------

// A line: its segment at the prediction; if not found there, re-placed along the predicted
// line (0.75 and 1.5 segment lengths either way). lost_search: a lost line, searched
// +-reacquire_search_px at its prediction and at its last good position. True if found.
bool Tracker::track_line(const Image &img, CamState *c, bool lost_search)
{
  c->fresh = false;
  double px, py;
  predict(*c, &px, &py);
  EdgeParams ep = p_.edge;
  ep.max_turn_rad = p_.max_angle_change_deg * kPi / 180.0;
  ep.length_px = c->length > 0 ? c->length : p_.line_length_px;
  double ux = std::cos(c->ang[0]), uy = std::sin(c->ang[0]);
  double at[5][3];  // centre x, y, search
  int n = 0;
  if (lost_search) {
    at[n][0] = px, at[n][1] = py, at[n++][2] = p_.reacquire_search_px;
    if (std::hypot(px - c->x, py - c->y) > 0.5 * p_.reacquire_search_px)
      at[n][0] = c->x, at[n][1] = c->y, at[n++][2] = p_.reacquire_search_px;
  } else {
    for (double s : {0.0, 0.75, -0.75, 1.5, -1.5})
      at[n][0] = px + s * ep.length_px * ux, at[n][1] = py + s * ep.length_px * uy,
      at[n++][2] = p_.edge.search_px;
  }
  for (int i = 0; i < n; i++) {
    if (outside(img, at[i][0], at[i][1])) continue;
    EdgeFit e = edge_fit(img, ep, at[i][0], at[i][1], c->ang[0], c->pol[0], at[i][2]);
    if (!e.found) continue;
    double a = std::atan2(e.ty, e.tx);
    double frac = e.nsamples > 0 ? (double)e.ninliers / e.nsamples : 0.0;
    double ref = c->ref_contrast[0];
    bool contrast_ok = ref <= 0 || (e.contrast >= ref / p_.contrast_ratio &&
                                    e.contrast <= ref * p_.contrast_ratio);
    bool turn_ok = std::fabs(wrap(a - c->ang[0])) <= ep.max_turn_rad;
    bool pol_ok = c->pol[0] == 0 || e.polarity == c->pol[0];
    if (!contrast_ok || !turn_ok || !pol_ok || frac < p_.weak_inlier_frac) continue;
    // velocity of the line's reference point across the line (along it, it is arbitrary)
    double nx = -std::sin(c->ang[0]), ny = std::cos(c->ang[0]);
    double moved = (e.px - c->x) * nx + (e.py - c->y) * ny;
    double dt = (now_ - c->t_good) * 1e-6;
    if (c->tracked && dt > 0 && dt <= p_.predict_hold_s)
      c->vx = moved * nx / dt, c->vy = moved * ny / dt, c->have_v = true;
    else if (!c->tracked || dt > 0)
      c->vx = c->vy = 0, c->have_v = false;
    c->status = frac >= p_.ok_inlier_frac && e.rms_px <= p_.ok_rms_px ? ST_OK : ST_WEAK;
    c->reason = LR_NONE;
    c->x = e.px, c->y = e.py, c->ang[0] = a, c->tx = e.tx, c->ty = e.ty;
    c->pol[0] = e.polarity;
    c->ref_contrast[0] = ref <= 0 ? e.contrast : 0.9 * ref + 0.1 * e.contrast;
    c->sigma = e.sigma_d_px;
    c->tracked = true;
    c->t_good = now_;
    c->lost_frames = 0;
    return true;
  }
  c->status = ST_LOST;
  c->reason = LR_NOT_FOUND;
  if (!lost_search) c->lost_frames = 1;
  return false;
}

// ---------------------------------------------------------------------------------------------
// Derived features and the frame
// ---------------------------------------------------------------------------------------------

// A lost corner's position from its siblings this frame, usable by a derived feature: strong
// (two lines or two siblings), its last good frame at most predict_hold_s ago, and the corner
// not lost in the other camera (if it is tracked there).
bool Tracker::predicted_input(int fi, int cam, double *x, double *y, double *sigma) const
{
  const Feature &f = feats_[fi];
  const CamState &c = f.cam[cam];
  if (f.kind != KIND_CORNER || !c.placed || !c.pred) return false;
  if ((now_ - c.t_good) * 1e-6 > p_.predict_hold_s) return false;
  if (f.in_cam[1 - cam] && !good(f.cam[1 - cam])) return false;
  *x = c.pred_x, *y = c.pred_y, *sigma = c.pred_sigma;
  return true;
}

// The midline of two lines (trk_track.h): the bisector n = n1 + n2, d = d1 + d2 normalised,
// l2 first turned to run as l1 does.
void Tracker::derive_midline(Feature *f, int cam)
{
  CamState &c = f->cam[cam];
  const CamState &a = feats_[f->iref[0]].cam[cam], &b = feats_[f->iref[1]].cam[cam];
  c.placed = a.placed && b.placed;
  c.status = c.placed ? std::max(a.status, b.status) : ST_LOST;
  c.reason = c.status == ST_LOST ? LR_INPUT_LOST : LR_NONE;
  if (c.status == ST_LOST) return;
  double sb = a.tx * b.tx + a.ty * b.ty < 0 ? -1.0 : 1.0;   // l2 the way l1 runs
  double nx = -a.ty - sb * b.ty, ny = a.tx + sb * b.tx;     // n1 + n2, n = (-t.v, t.u)
  double d = (-a.ty * a.x + a.tx * a.y) + sb * (-b.ty * b.x + b.tx * b.y);
  double m = std::hypot(nx, ny);   // >= sqrt(2): the two directions are within 90 degrees
  nx /= m, ny /= m, d /= m;
  double mx = 0.5 * (a.x + b.x), my = 0.5 * (a.y + b.y), off = d - (nx * mx + ny * my);
  c.x = mx + off * nx, c.y = my + off * ny;
  c.tx = ny, c.ty = -nx;          // t = (n.v, -n.u): l1's side of the bisector
  c.sigma = std::sqrt(a.sigma * a.sigma + b.sigma * b.sigma) / m;
}

// The crossing of two lines (trk_track.h): n1 . x = d1, n2 . x = d2 solved by Cramer's rule.
void Tracker::derive_intersection(Feature *f, int cam)
{
  CamState &c = f->cam[cam];
  const CamState &a = feats_[f->iref[0]].cam[cam], &b = feats_[f->iref[1]].cam[cam];
  c.placed = a.placed && b.placed;
  c.status = c.placed ? std::max(a.status, b.status) : ST_LOST;
  double n1x = -a.ty, n1y = a.tx, n2x = -b.ty, n2y = b.tx;
  double det = n1x * n2y - n1y * n2x;   // sin of the angle between them
  if (std::fabs(det) < std::sin(5 * kPi / 180)) c.status = ST_LOST;
  c.reason = c.status == ST_LOST ? LR_INPUT_LOST : LR_NONE;
  if (c.status == ST_LOST) return;
  double d1 = n1x * a.x + n1y * a.y, d2 = n2x * b.x + n2y * b.y;
  c.x = (d1 * n2y - n1y * d2) / det;
  c.y = (n1x * d2 - d1 * n2x) / det;
  c.sigma = std::sqrt(a.sigma * a.sigma + b.sigma * b.sigma) / std::fabs(det);
}

void Tracker::derive(Feature *f, int cam)
{
  if (f->kind == KIND_MIDLINE || f->kind == KIND_INTERSECTION) {
    if (f->kind == KIND_MIDLINE) derive_midline(f, cam);
    else derive_intersection(f, cam);
    return;
  }
  CamState &c = f->cam[cam];
  const CamState &a = feats_[f->iref[0]].cam[cam], &b = feats_[f->iref[1]].cam[cam];
  c.placed = a.placed && b.placed;
  double ax = a.x, ay = a.y, as = a.sigma, bx = b.x, by = b.y, bs = b.sigma;
  int sa = a.status, sb = b.status;
  if (sa == ST_LOST && predicted_input(f->iref[0], cam, &ax, &ay, &as)) sa = ST_WEAK;
  if (sb == ST_LOST && predicted_input(f->iref[1], cam, &bx, &by, &bs)) sb = ST_WEAK;
  c.status = std::max(sa, sb);
  c.reason = c.status == ST_LOST ? LR_INPUT_LOST : LR_NONE;
  if (c.status == ST_LOST) return;
  double ex = bx - ax, ey = by - ay;
  if (f->kind == KIND_SETPOINT) {
    double qx = -ey, qy = ex;  // p: (c2 - c1) rotated +90° in the image
    c.x = ax + f->d2 * ex + f->d1 * qx;   // Figure 6: s = c1 + d2 (c2 - c1) + d1 p
    c.y = ay + f->d2 * ey + f->d1 * qy;
    double wa = (1 - f->d2) * (1 - f->d2) + f->d1 * f->d1, wb = f->d2 * f->d2 + f->d1 * f->d1;
    c.sigma = std::sqrt(wa * as * as + wb * bs * bs);
  } else {
    double len = std::hypot(ex, ey);
    if (len < 1.0) {  // the two points coincide: no line
      c.status = ST_LOST;
      c.reason = LR_INPUT_LOST;
      return;
    }
    c.x = ax, c.y = ay, c.tx = ex / len, c.ty = ey / len;
    c.sigma = std::max(as, bs);
  }
}

namespace {

// Least-squares 2-D similarity q = [a -b; b a] p + t from n >= 2 point pairs; *rho = rms
// residual, px. False when the points coincide.
bool fit_similarity(const double *p, const double *q, int n, double *a, double *b, double t[2],
                    double *rho)
{
  double pm[2] = {0, 0}, qm[2] = {0, 0};
  for (int i = 0; i < n; i++)
    for (int d = 0; d < 2; d++) pm[d] += p[2 * i + d] / n, qm[d] += q[2 * i + d] / n;
  double spp = 0, sa = 0, sb = 0;
  for (int i = 0; i < n; i++) {
    double px = p[2 * i] - pm[0], py = p[2 * i + 1] - pm[1];
    double qx = q[2 * i] - qm[0], qy = q[2 * i + 1] - qm[1];
    spp += px * px + py * py;
    sa += px * qx + py * qy;
    sb += px * qy - py * qx;
  }
  if (!(spp > 1e-9)) return false;
  *a = sa / spp, *b = sb / spp;
  t[0] = qm[0] - (*a * pm[0] - *b * pm[1]);
  t[1] = qm[1] - (*b * pm[0] + *a * pm[1]);
  double r = 0;
  for (int i = 0; i < n; i++) {
    double ex = *a * p[2 * i] - *b * p[2 * i + 1] + t[0] - q[2 * i];
    double ey = *b * p[2 * i] + *a * p[2 * i + 1] + t[1] - q[2 * i + 1];
    r += ex * ex + ey * ey;
  }
  *rho = std::sqrt(r / n);
  return true;
}

}  // namespace

// A plate's corners move together between frames: a corner found this frame whose motion the
// motion of at least three siblings (found too, and agreeing with each other: a similarity fit
// within 1 px) does not explain by more than max(3 px, 4 x that fit) has been taken by
// something else (an occluder's edge across its arm, a touching plate's corner): it is not
// trusted, its state goes back to the last frame's, and the lost search looks for it at the
// siblings' prediction.
void Tracker::check_siblings(const Image img[2], bool just_failed[][2])
{
  (void)img;
  for (int i = 0; i < (int)feats_.size(); i++) {
    Feature &f = feats_[i];
    if (f.kind != KIND_CORNER || f.nsib < 3) continue;
    for (int k = 0; k < 2; k++) {
      CamState &c = f.cam[k];
      const CamState &was = prev_[2 * i + k];
      if (!f.in_cam[k] || just_failed[i][k] || !good(c) || !good(was) || was.fresh) continue;
      double p[2 * kMaxSiblings], q[2 * kMaxSiblings];
      int n = 0;
      for (int j = 0; j < f.nsib; j++) {
        int s = f.sib[j];
        const CamState &sn = feats_[s].cam[k], &sp = prev_[2 * s + k];
        if (!feats_[s].in_cam[k] || just_failed[s][k] || !good(sn) || !good(sp) || sp.fresh)
          continue;
        p[2 * n] = sp.x, p[2 * n + 1] = sp.y, q[2 * n] = sn.x, q[2 * n + 1] = sn.y;
        n++;
      }
      double a, b, t[2], rho;
      if (n < 3 || !fit_similarity(p, q, n, &a, &b, t, &rho) || rho > 1.0) continue;
      double px = a * was.x - b * was.y + t[0], py = b * was.x + a * was.y + t[1];
      if (std::hypot(c.x - px, c.y - py) <= std::max(3.0, 4.0 * rho)) continue;
      c = was;
      c.status = ST_LOST;
      c.reason = LR_INCONSISTENT;
      c.lost_frames = 1;
      just_failed[i][k] = true;
    }
  }
}

void Tracker::process(const Image img[2])
{
  process(img, now_ + (int64_t)std::llround(p_.frame_period_s * 1e6));
}

// The primitives tracked in the previous frame (or just placed), at their predictions;
// just_failed marks those not found.
void Tracker::track_all(const Image img[2], bool just_failed[][2])
{
  for (int i = 0; i < (int)feats_.size(); i++)
    for (int k = 0; k < 2; k++) {
      Feature &f = feats_[i];
      CamState &c = f.cam[k];
      if (!f.in_cam[k] || (f.kind != KIND_CORNER && f.kind != KIND_LINE)) continue;
      c.pred = false;
      if (!c.placed) {
        c.status = ST_LOST;
        c.reason = LR_NOT_PLACED;
        continue;
      }
      if (c.status == ST_LOST && !c.fresh) {
        c.lost_frames++;
        continue;
      }
      bool found = f.kind == KIND_CORNER ? track_corner(img[k], &c) : track_line(img[k], &c, false);
      just_failed[i][k] = !found;
    }
}

// The lost ones, knowing where their siblings and their other camera's view are now.
void Tracker::search_lost(const Image img[2], bool just_failed[][2])
{
  for (int i = 0; i < (int)feats_.size(); i++)
    for (int k = 0; k < 2; k++) {
      Feature &f = feats_[i];
      CamState &c = f.cam[k];
      if (!f.in_cam[k] || !c.placed || c.status != ST_LOST) continue;
      if (f.kind == KIND_CORNER) search_corner(img[k], i, k, just_failed[i][k]);
      else if (f.kind == KIND_LINE && (p_.predictor || !just_failed[i][k]))
        track_line(img[k], &c, true);
    }
}

// The derived features from this frame's primitives: setpoints first, line2 may use them, then
// the midlines of lines and line2, the intersections of all of them.
void Tracker::derive_all()
{
  const int order[4] = {KIND_SETPOINT, KIND_LINE2, KIND_MIDLINE, KIND_INTERSECTION};
  for (int pass = 0; pass < 4; pass++)
    for (auto &f : feats_)
      for (int k = 0; k < 2; k++)
        if (f.kind == order[pass] && f.iref[0] >= 0 && f.iref[1] >= 0) derive(&f, k);
}

void Tracker::process(const Image img[2], int64_t utime)
{
  if (groups_dirty_) group_siblings();
  now_ = utime;
  bool just_failed[kMaxFeatures][2] = {};
  prev_.resize(2 * feats_.size());
  for (size_t i = 0; i < feats_.size(); i++)
    for (int k = 0; k < 2; k++) prev_[2 * i + k] = feats_[i].cam[k];
  track_all(img, just_failed);
  check_siblings(img, just_failed);
  search_lost(img, just_failed);
  for (int i = 0; i < (int)feats_.size(); i++)
    for (int k = 0; k < 2; k++)
      if (feats_[i].kind == KIND_CORNER && feats_[i].in_cam[k] && good(feats_[i].cam[k]))
        snapshot_siblings(i, k);
  derive_all();
}

int Tracker::fill(handeye_features_t *msg, handeye_feature_t *storage) const
{
  int lost = 0, n = 0;
  for (const auto &f : feats_) {
    if (n >= kMaxFeatures) break;
    handeye_feature_t &o = storage[n++];
    std::memset(&o, 0, sizeof o);
    o.name = const_cast<char *>(f.name.c_str());
    o.cmd_sender = const_cast<char *>(f.cmd_sender.c_str());
    o.cmd_seq = f.cmd_seq;
    bool line = is_line(f.kind);
    o.kind = line ? HANDEYE_FEATURE_T_KIND_LINE : HANDEYE_FEATURE_T_KIND_POINT;
    for (int k = 0; k < 2; k++) {
      const CamState &c = f.cam[k];
      bool good = f.in_cam[k] && c.status != ST_LOST && std::isfinite(c.x) &&
                  std::isfinite(c.y) && std::isfinite(c.sigma) && std::isfinite(c.tx) &&
                  std::isfinite(c.ty);
      if (!good) {
        o.status[k] = HANDEYE_FEATURE_T_STATUS_LOST;
        if (f.in_cam[k]) lost++;
        continue;
      }
      o.status[k] = c.status == ST_OK ? HANDEYE_FEATURE_T_STATUS_OK : HANDEYE_FEATURE_T_STATUS_WEAK;
      o.u_px[k] = c.x;
      o.v_px[k] = c.y;
      o.sigma_px[k] = c.sigma;
      if (line) {
        o.nx[k] = -c.ty;   // n at theta + pi/2
        o.ny[k] = c.tx;
        o.d_px[k] = o.nx[k] * c.x + o.ny[k] * c.y;
      }
    }
  }
  msg->nfeatures = n;
  msg->features = storage;
  return lost;
}

int apply_command(Tracker *t, const handeye_tracker_command_t &cmd, std::string *what,
                  std::string *err)
{
  std::string name = cmd.name ? cmd.name : "";
  char buf[256];
  switch (cmd.command) {
  case HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER:
    if (t->init_corner(name, cmd.camera, cmd.x_px[0], cmd.y_px[0], cmd.angle_rad[0],
                       cmd.angle_rad[1], err) != 0)
      return -1;
    snprintf(buf, sizeof buf, "corner %s camera %d placed at (%.2f, %.2f) arms %.1f, %.1f deg",
             name.c_str(), cmd.camera, cmd.x_px[0], cmd.y_px[0], cmd.angle_rad[0] * 180 / kPi,
             cmd.angle_rad[1] * 180 / kPi);
    break;
  case HANDEYE_TRACKER_COMMAND_T_CMD_INIT_LINE:
    if (t->init_line(name, cmd.camera, cmd.x_px[0], cmd.y_px[0], cmd.x_px[1], cmd.y_px[1], err) != 0)
      return -1;
    snprintf(buf, sizeof buf, "line %s camera %d placed (%.2f, %.2f)-(%.2f, %.2f)", name.c_str(),
             cmd.camera, cmd.x_px[0], cmd.y_px[0], cmd.x_px[1], cmd.y_px[1]);
    break;
  case HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT:
    if (t->set_setpoint(name, cmd.d1, cmd.d2, err) != 0) return -1;
    snprintf(buf, sizeof buf, "setpoint %s: d1 %.4g d2 %.4g", name.c_str(), cmd.d1, cmd.d2);
    break;
  case HANDEYE_TRACKER_COMMAND_T_CMD_REMOVE:
    if (t->remove(name, cmd.camera, err) != 0) return -1;
    snprintf(buf, sizeof buf, "%s camera %d removed", name.c_str(), cmd.camera);
    break;
  default:
    *err = "unknown command " + std::to_string(cmd.command);
    return -1;
  }
  int i = t->find(name);
  if (i >= 0) {
    t->get(i)->cmd_sender = cmd.sender ? cmd.sender : "";
    t->get(i)->cmd_seq = cmd.seq;
  }
  *what = buf;
  return 0;
}

}  // namespace trk
