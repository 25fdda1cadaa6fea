// Named corner / line / setpoint / line2 features (see trk_track.h).
#include "trk_track.h"

#include <cmath>
#include <cstdio>
#include <cstring>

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

bool is_point(int kind) { return kind == KIND_CORNER || kind == KIND_SETPOINT; }

}  // namespace

const char *kind_name(int kind)
{
  switch (kind) {
  case KIND_CORNER: return "corner";
  case KIND_LINE: return "line";
  case KIND_SETPOINT: return "setpoint";
  case KIND_LINE2: return "line2";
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
    if (f.kind != KIND_SETPOINT && f.kind != KIND_LINE2) continue;
    for (int k = 0; k < 2; k++) {
      int i = find(f.ref[k]);
      if (i < 0) {
        *err = "feature '" + f.name + "': " + (f.kind == KIND_SETPOINT ? "c" : "p") +
               std::to_string(k + 1) + " names unknown feature '" + f.ref[k] + "'";
        return -1;
      }
      int rk = feats_[i].kind;
      bool ok = f.kind == KIND_SETPOINT ? rk == KIND_CORNER : is_point(rk);
      if (!ok) {
        *err = "feature '" + f.name + "': '" + f.ref[k] + "' is a " + kind_name(rk) +
               (f.kind == KIND_SETPOINT ? ", a setpoint needs two corners"
                                        : ", a line2 needs two points (corners or setpoints)");
        return -1;
      }
      f.iref[k] = i;
    }
  }
  return 0;
}

int Tracker::init_corner(const std::string &name, int camera, double x, double y, double a1,
                         double a2, std::string *err)
{
  if (camera != 0 && camera != 1) {
    *err = "camera must be 0 or 1 to place a corner";
    return -1;
  }
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(a1) || !std::isfinite(a2) ||
      std::fabs(x) > 1e5 || std::fabs(y) > 1e5) {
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
  int i = find(name);
  if (i < 0 && (i = add(name, KIND_CORNER, err)) < 0) return -1;
  Feature &f = feats_[i];
  if (f.kind != KIND_CORNER) {
    *err = "feature '" + name + "' is a " + kind_name(f.kind) + ", not a corner";
    return -1;
  }
  f.in_cam[camera] = true;
  CamState c;
  c.placed = true;
  c.fresh = true;
  c.x = x, c.y = y, c.ang[0] = wrap(a1), c.ang[1] = wrap(a2);
  f.cam[camera] = c;
  return 0;
}

int Tracker::init_line(const std::string &name, int camera, double x0, double y0, double x1,
                       double y1, std::string *err)
{
  if (camera != 0 && camera != 1) {
    *err = "camera must be 0 or 1 to place a line";
    return -1;
  }
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1) ||
      std::fabs(x0) > 1e5 || std::fabs(y0) > 1e5 || std::fabs(x1) > 1e5 || std::fabs(y1) > 1e5) {
    *err = "line end points not finite";
    return -1;
  }
  double len = std::hypot(x1 - x0, y1 - y0);
  if (len < 8.0) {
    *err = "line segment shorter than 8 px";
    return -1;
  }
  int i = find(name);
  if (i < 0 && (i = add(name, KIND_LINE, err)) < 0) return -1;
  Feature &f = feats_[i];
  if (f.kind != KIND_LINE) {
    *err = "feature '" + name + "' is a " + kind_name(f.kind) + ", not a line";
    return -1;
  }
  f.in_cam[camera] = true;
  CamState c;
  c.placed = true;
  c.fresh = true;
  c.x = 0.5 * (x0 + x1), c.y = 0.5 * (y0 + y1);
  c.ang[0] = std::atan2(y1 - y0, x1 - x0);
  c.tx = std::cos(c.ang[0]), c.ty = std::sin(c.ang[0]);
  c.length = std::min(len, 400.0);
  f.cam[camera] = c;
  return 0;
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

void Tracker::track_corner(const Image &img, CamState *c)
{
  if (!c->placed) {
    c->status = ST_LOST;
    return;
  }
  bool reacq = c->status == ST_LOST && !c->fresh;
  c->fresh = false;
  double px = c->x, py = c->y;
  if (p_.predictor && c->have_v && !reacq) px += c->vx, py += c->vy;
  double search = reacq ? p_.reacquire_search_px : p_.edge.search_px;
  EdgeParams ep = p_.edge;
  ep.max_turn_rad = p_.max_angle_change_deg * kPi / 180.0;
  double L = ep.length_px, off = p_.corner_gap_px + 0.5 * L;
  double ang[2] = {c->ang[0], c->ang[1]};
  EdgeFit fit[2];
  double cx = px, cy = py;
  bool ok = false;
  for (int iter = 0; iter < 3; iter++) {
    ok = true;
    for (int k = 0; k < 2; k++) {
      double ux = std::cos(ang[k]), uy = std::sin(ang[k]);
      fit[k] = edge_fit(img, ep, px + off * ux, py + off * uy, ang[k], c->pol[k], search);
      if (!fit[k].found) ok = false;
    }
    if (!ok) break;
    if (!line_intersect(fit[0].px, fit[0].py, fit[0].tx, fit[0].ty, fit[1].px, fit[1].py,
                        fit[1].tx, fit[1].ty, &cx, &cy)) {
      ok = false;
      break;
    }
    // re-place the segments on the new corner when it moved: a prediction that was off along
    // an arm leaves part of the other arm's segment past the corner
    double moved = std::hypot(cx - px, cy - py);
    if (moved < 0.75) break;
    px = cx, py = cy;
    search = p_.edge.search_px;
    for (int k = 0; k < 2; k++) ang[k] = std::atan2(fit[k].ty, fit[k].tx);
  }
  int st = ST_LOST;
  if (ok) {
    st = ST_OK;
    double maxchg = p_.max_angle_change_deg * kPi / 180.0;
    double a[2];
    for (int k = 0; k < 2; k++) {
      const EdgeFit &e = fit[k];
      a[k] = std::atan2(e.ty, e.tx);
      double frac = e.nsamples > 0 ? (double)e.ninliers / e.nsamples : 0.0;
      double ref = c->ref_contrast[k];
      bool contrast_ok = ref <= 0 || (e.contrast >= ref / p_.contrast_ratio &&
                                      e.contrast <= ref * p_.contrast_ratio);
      bool turn_ok = std::fabs(wrap(a[k] - c->ang[k])) <= maxchg;
      bool pol_ok = c->pol[k] == 0 || e.polarity == c->pol[k];
      if (!contrast_ok || !turn_ok || !pol_ok || frac < p_.weak_inlier_frac) st = ST_LOST;
      else if (st == ST_OK && (frac < p_.ok_inlier_frac || e.rms_px > p_.ok_rms_px)) st = ST_WEAK;
    }
    double between = std::fabs(wrap(a[0] - a[1]));
    double minang = p_.min_angle_deg * kPi / 180.0;
    double before = std::fabs(wrap(c->ang[0] - c->ang[1]));
    if (between < minang || between > kPi - minang || std::fabs(between - before) > maxchg)
      st = ST_LOST;
    // the corner must lie near the near ends of both segments (not beyond them)
    for (int k = 0; k < 2 && st != ST_LOST; k++) {
      double along = (fit[k].px - cx) * fit[k].tx + (fit[k].py - cy) * fit[k].ty;
      if (along < 0.5 * L || along > off + 0.5 * L + p_.edge.search_px) st = ST_LOST;
    }
    if (st != ST_LOST) {
      if (c->status != ST_LOST && !reacq) {
        c->vx = cx - c->x, c->vy = cy - c->y, c->have_v = true;
      } else {
        c->vx = c->vy = 0, c->have_v = false;
      }
      c->x = cx, c->y = cy;
      for (int k = 0; k < 2; k++) {
        c->ang[k] = a[k];
        c->pol[k] = fit[k].polarity;
        c->ref_contrast[k] = c->ref_contrast[k] <= 0
                                 ? fit[k].contrast
                                 : 0.9 * c->ref_contrast[k] + 0.1 * fit[k].contrast;
      }
      // each line's offset error at the corner: at its fit point plus the direction error
      // times the distance to the corner; the corner moves by that over sin(angle)
      double var = 0;
      for (int k = 0; k < 2; k++) {
        double D = std::hypot(fit[k].px - cx, fit[k].py - cy);
        var += fit[k].sigma_d_px * fit[k].sigma_d_px +
               D * D * fit[k].sigma_theta * fit[k].sigma_theta;
      }
      c->sigma = std::sqrt(var) / std::fabs(std::sin(between));
    }
  }
  if (st == ST_LOST) c->have_v = false, c->vx = c->vy = 0;
  c->status = st;
}

void Tracker::track_line(const Image &img, CamState *c)
{
  if (!c->placed) {
    c->status = ST_LOST;
    return;
  }
  bool reacq = c->status == ST_LOST && !c->fresh;
  c->fresh = false;
  double px = c->x, py = c->y;
  if (p_.predictor && c->have_v && !reacq) px += c->vx, py += c->vy;
  EdgeParams ep = p_.edge;
  ep.max_turn_rad = p_.max_angle_change_deg * kPi / 180.0;
  ep.length_px = c->length > 0 ? c->length : p_.line_length_px;
  EdgeFit e = edge_fit(img, ep, px, py, c->ang[0], c->pol[0],
                       reacq ? p_.reacquire_search_px : p_.edge.search_px);
  int st = ST_LOST;
  if (e.found) {
    double a = std::atan2(e.ty, e.tx);
    double frac = e.nsamples > 0 ? (double)e.ninliers / e.nsamples : 0.0;
    double ref = c->ref_contrast[0];
    bool contrast_ok = ref <= 0 || (e.contrast >= ref / p_.contrast_ratio &&
                                    e.contrast <= ref * p_.contrast_ratio);
    bool turn_ok = std::fabs(wrap(a - c->ang[0])) <= p_.max_angle_change_deg * kPi / 180.0;
    bool pol_ok = c->pol[0] == 0 || e.polarity == c->pol[0];
    if (contrast_ok && turn_ok && pol_ok && frac >= p_.weak_inlier_frac)
      st = frac >= p_.ok_inlier_frac && e.rms_px <= p_.ok_rms_px ? ST_OK : ST_WEAK;
    if (st != ST_LOST) {
      if (c->status != ST_LOST && !reacq)
        c->vx = e.px - c->x, c->vy = e.py - c->y, c->have_v = true;
      else
        c->vx = c->vy = 0, c->have_v = false;
      c->x = e.px, c->y = e.py, c->ang[0] = a, c->tx = e.tx, c->ty = e.ty;
      c->pol[0] = e.polarity;
      c->ref_contrast[0] = ref <= 0 ? e.contrast : 0.9 * ref + 0.1 * e.contrast;
      c->sigma = e.sigma_d_px;
    }
  }
  if (st == ST_LOST) c->have_v = false, c->vx = c->vy = 0;
  c->status = st;
}

void Tracker::derive(Feature *f, int cam)
{
  CamState &c = f->cam[cam];
  const CamState &a = feats_[f->iref[0]].cam[cam], &b = feats_[f->iref[1]].cam[cam];
  c.placed = a.placed && b.placed;
  c.status = std::max(a.status, b.status);
  if (c.status == ST_LOST) return;
  double ex = b.x - a.x, ey = b.y - a.y;
  if (f->kind == KIND_SETPOINT) {
    double qx = -ey, qy = ex;  // p: (c2 - c1) rotated +90° in the image
    c.x = a.x + f->d2 * ex + f->d1 * qx;   // Figure 6: s = c1 + d2 (c2 - c1) + d1 p
    c.y = a.y + f->d2 * ey + f->d1 * qy;
    double wa = (1 - f->d2) * (1 - f->d2) + f->d1 * f->d1, wb = f->d2 * f->d2 + f->d1 * f->d1;
    c.sigma = std::sqrt(wa * a.sigma * a.sigma + wb * b.sigma * b.sigma);
  } else {
    double len = std::hypot(ex, ey);
    if (len < 1.0) {  // the two points coincide: no line
      c.status = ST_LOST;
      return;
    }
    c.x = a.x, c.y = a.y, c.tx = ex / len, c.ty = ey / len;
    c.sigma = std::max(a.sigma, b.sigma);
  }
}

void Tracker::process(const Image img[2])
{
  for (auto &f : feats_)
    for (int k = 0; k < 2; k++) {
      if (!f.in_cam[k]) continue;
      if (f.kind == KIND_CORNER) track_corner(img[k], &f.cam[k]);
      else if (f.kind == KIND_LINE) track_line(img[k], &f.cam[k]);
    }
  for (int pass = 0; pass < 2; pass++)  // setpoints first: line2 may use them
    for (auto &f : feats_)
      for (int k = 0; k < 2; k++) {
        if (f.iref[0] < 0 || f.iref[1] < 0) continue;
        if ((pass == 0 && f.kind == KIND_SETPOINT) || (pass == 1 && f.kind == KIND_LINE2))
          derive(&f, k);
      }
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
    bool line = f.kind == KIND_LINE || f.kind == KIND_LINE2;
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
