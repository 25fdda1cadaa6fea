// Click to place a corner, and the proposal in the other camera (see view_pick.h).
#include "view_pick.h"

#include <cmath>
#include <cstdio>

#include "he/log.h"
#include "he/time.h"

namespace view {
namespace {

constexpr double kSnapPx = 10.0;

trk::Image as_image(const cv::Mat &m)
{
  trk::Image v;
  v.data = m.data, v.width = m.cols, v.height = m.rows, v.stride = (int)m.step;
  return v;
}

double curve_distance(const std::vector<cv::Point2d> &c, double u, double v)
{
  double best = 1e300;
  for (size_t i = 0; i + 1 < c.size(); i++) {
    cv::Point2d a = c[i], d = c[i + 1] - c[i], q(u - a.x, v - a.y);
    double l2 = d.dot(d), t = l2 > 0 ? std::max(0.0, std::min(1.0, q.dot(d) / l2)) : 0.0;
    best = std::min(best, std::hypot(q.x - t * d.x, q.y - t * d.y));
  }
  return best;
}

}  // namespace

void Picker::init(const vs_camera_t cams[2], bool have_cams, const trk::AcquireParams &p,
                  const std::vector<std::string> &setpoints)
{
  cams_[0] = cams[0], cams_[1] = cams[1];
  have_cams_ = have_cams;
  p_ = p;
  setpoints_ = setpoints;
}

void Picker::say(const std::string &m, bool err)
{
  message = m, error = err, message_us = he_mono_us();
  if (err) he_warn("%s", m.c_str());
  else he_info("%s", m.c_str());
}

void Picker::reference(const cv::Mat img[2])
{
  for (int c = 0; c < 2; c++) ref_[c] = img[c].clone();
  frame_ = -1;
}

// The quads of the current pair, their stereo matches and (against the reference pair) their
// names, once per frame.
void Picker::detect(const cv::Mat img[2], int64_t frame)
{
  if (frame == frame_) return;
  frame_ = frame;
  trk::Image cur[2] = {as_image(img[0]), as_image(img[1])};
  trk::Image ref[2] = {has_reference() ? as_image(ref_[0]) : cur[0],
                       has_reference() ? as_image(ref_[1]) : cur[1]};
  std::string err;
  named_ = false;
  if (trk::acquire(cur, ref, cams_, p_, &acq_, &err) != 0) {
    acq_ = trk::AcqResult();
    return;
  }
  for (const trk::AcqObject &o : acq_.objects) named_ = named_ || (o.moving && !o.name.empty());
}

std::string Picker::name_for(int cam, const trk::AcqSnap &s, const std::vector<FeatView> &feats)
{
  if (!next_name.empty()) {
    std::string n = next_name;
    next_name.clear();
    return n;
  }
  double best = kSnapPx;
  std::string name;
  for (const FeatView &f : feats) {                  // a tracked corner at that place
    bool sp = false;
    for (const std::string &n : setpoints_) sp = sp || n == f.name;
    if (f.kind != 0 || sp || !f.have_last[cam]) continue;
    double d = std::hypot(f.lu[cam] - s.u, f.lv[cam] - s.v);
    if (d < best) best = d, name = f.name;
  }
  if (!name.empty()) return name;
  if (named_ && s.quad >= 0)                         // the plate corner's acquisition name
    for (const trk::AcqCorner &c : acq_.corners)
      if (c.camera == cam && std::hypot(c.u - s.u, c.v - s.v) < 1e-6) return c.name;
  return "click." + std::to_string(++clicks_);
}

void Picker::click(int cam, double x, double y, const cv::Mat img[2], int64_t frame,
                   const std::vector<FeatView> &feats, Sender *tx)
{
  detect(img, frame);
  trk::AcqSnap s;
  std::string why;
  if (trk::acq_snap(as_image(img[cam]), acq_.quads[cam], x, y, kSnapPx, p_, &s, &why) != 0) {
    char m[200];
    snprintf(m, sizeof m, "camera %d (%.0f, %.0f): no corner to snap to: %s", cam, x, y, why.c_str());
    say(m, true);
    return;
  }
  std::string name;
  if (proposal.active && proposal.camera == cam) {   // the second click: the proposal's name
    name = proposal.name;
    proposal = Proposal();
  } else {
    name = name_for(cam, s, feats);
    propose(cam, s, name);
  }
  tx->corner(name, cam, s.u, s.v, s.angle_rad[0], s.angle_rad[1]);
  placed.valid = true, placed.camera = cam, placed.u = s.u, placed.v = s.v, placed.name = name;
  placed.angle_rad[0] = s.angle_rad[0], placed.angle_rad[1] = s.angle_rad[1];
  char m[200];
  snprintf(m, sizeof m, "%s camera %d at (%.2f, %.2f)%s", name.c_str(), cam, s.u, s.v,
           s.quad >= 0 ? " (plate corner)" : " (corner)");
  say(m, false);
}

// The other camera's corner: the stereo match of the plate, else the detected corner nearest
// the epipolar curve (within max_epipolar_px), else only the curve.
void Picker::propose(int cam, const trk::AcqSnap &s, const std::string &name)
{
  proposal = Proposal();
  proposal.active = true;
  proposal.camera = 1 - cam;
  proposal.name = name;
  if (have_cams_) {
    double uv[2 * 48];
    int n = trk::acq_epipolar_curve(cams_, 1 - cam, s.u, s.v, 48, uv);
    for (int k = 0; k < n; k++) proposal.curve.emplace_back(uv[2 * k], uv[2 * k + 1]);
  }
  const std::vector<trk::AcqQuad> &oq = acq_.quads[1 - cam];
  int oquad = -1, ocorner = -1;
  for (const trk::AcqMatch &m : acq_.matches)
    if (s.quad >= 0 && (cam == 0 ? m.q0 : m.q1) == s.quad)
      oquad = cam == 0 ? m.q1 : m.q0, ocorner = cam == 0 ? (s.corner + m.shift) % 4 : (s.corner + 4 - m.shift) % 4;
  double best = p_.max_epipolar_px;
  for (size_t i = 0; oquad < 0 && !proposal.curve.empty() && i < oq.size(); i++)
    for (int k = 0; k < 4; k++) {
      double d = curve_distance(proposal.curve, oq[i].u[k], oq[i].v[k]);
      if (d < best) best = d, ocorner = k, oquad = (int)i;
    }
  if (oquad < 0) return;
  const trk::AcqQuad &q = oq[(size_t)oquad];
  int k = ocorner, n1 = (k + 1) % 4, n2 = (k + 3) % 4;
  proposal.have_point = true;
  proposal.u = q.u[k], proposal.v = q.v[k];
  proposal.angle_rad[0] = std::atan2(q.v[n1] - q.v[k], q.u[n1] - q.u[k]);
  proposal.angle_rad[1] = std::atan2(q.v[n2] - q.v[k], q.u[n2] - q.u[k]);
}

void Picker::accept(Sender *tx)
{
  if (!proposal.active || !proposal.have_point) {
    say(proposal.active ? "no corner proposed: click it in camera " + std::to_string(proposal.camera)
                        : "nothing to accept",
        true);
    return;
  }
  const Proposal &p = proposal;
  tx->corner(p.name, p.camera, p.u, p.v, p.angle_rad[0], p.angle_rad[1]);
  placed.valid = true, placed.camera = p.camera, placed.u = p.u, placed.v = p.v, placed.name = p.name;
  placed.angle_rad[0] = p.angle_rad[0], placed.angle_rad[1] = p.angle_rad[1];
  char m[200];
  snprintf(m, sizeof m, "%s camera %d at (%.2f, %.2f) (accepted)", p.name.c_str(), p.camera, p.u, p.v);
  say(m, false);
  proposal = Proposal();
}

}  // namespace view
