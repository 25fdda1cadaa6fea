// The window's picture (see view_draw.h).
#include "view_draw.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "lcmtypes/handeye_feature_t.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_status_t.h"

namespace view {

// BGR
const cv::Scalar kOk(0, 255, 0), kWeak(0, 255, 255), kLost(0, 0, 255), kRole(255, 0, 255),
    kPlaced(255, 255, 255), kProposal(255, 255, 0), kCurve(0, 165, 255);

namespace {

constexpr int kShift = 4;            // sub-pixel drawing: coordinates in 1/16 px
constexpr double kOne = 1 << kShift;

cv::Point fx(const cv::Point2d &p) { return {(int)std::lround(p.x * kOne), (int)std::lround(p.y * kOne)}; }

void ring(cv::Mat *c, const cv::Point2d &p, int r, const cv::Scalar &col, int thick = 1)
{
  cv::circle(*c, fx(p), (int)(r * kOne), col, thick, cv::LINE_8, kShift);
}

void seg(cv::Mat *c, const cv::Point2d &a, const cv::Point2d &b, const cv::Scalar &col, int thick = 1)
{
  cv::line(*c, fx(a), fx(b), col, thick, cv::LINE_8, kShift);
}

void label(cv::Mat *c, const cv::Point2d &p, const std::string &t, const cv::Scalar &col)
{
  cv::putText(*c, t, cv::Point((int)p.x + 8, (int)p.y - 7), cv::FONT_HERSHEY_SIMPLEX, 0.35, col, 1,
              cv::LINE_8);
}

const cv::Scalar &colour(int status)
{
  return status == HANDEYE_FEATURE_T_STATUS_OK ? kOk : status == HANDEYE_FEATURE_T_STATUS_WEAK ? kWeak : kLost;
}

// The line n . x = d across camera cam's image.
void image_line(cv::Mat *c, const Layout &L, int cam, double nx, double ny, double d,
                const cv::Scalar &col, int thick)
{
  double px = nx * d, py = ny * d, tx = ny, ty = -nx, big = 4.0 * (L.w + L.h);
  cv::Point2d a = L.to_window(cam, px - big * tx, py - big * ty), b = L.to_window(cam, px + big * tx, py + big * ty);
  cv::Point ia((int)std::lround(a.x), (int)std::lround(a.y)), ib((int)std::lround(b.x), (int)std::lround(b.y));
  if (cv::clipLine(cv::Rect(L.origin_x(cam), L.header, L.iw(), L.ih()), ia, ib))
    cv::line(*c, ia, ib, col, thick, cv::LINE_8);
}

void diamond(cv::Mat *c, const cv::Point2d &p, int r, const cv::Scalar &col)
{
  cv::Point2d q[4] = {{p.x, p.y - r}, {p.x + r, p.y}, {p.x, p.y + r}, {p.x - r, p.y}};
  for (int k = 0; k < 4; k++) seg(c, q[k], q[(k + 1) % 4], col);
}

void feature(cv::Mat *c, const Layout &L, const FeatView &f, int cam, bool setpoint)
{
  int st = f.status[cam];
  bool lost = st == HANDEYE_FEATURE_T_STATUS_LOST;
  if (lost && !f.have_last[cam]) return;            // never seen: nowhere to draw
  const cv::Scalar &col = colour(st);
  if (f.kind == HANDEYE_FEATURE_T_KIND_LINE) {
    image_line(c, L, cam, lost ? f.lnx[cam] : f.nx[cam], lost ? f.lny[cam] : f.ny[cam],
               lost ? f.ld[cam] : f.d[cam], col, 1);
    return;
  }
  cv::Point2d p = L.to_window(cam, lost ? f.lu[cam] : f.u[cam], lost ? f.lv[cam] : f.v[cam]);
  if (setpoint) diamond(c, p, 6, col);
  else {
    ring(c, p, 6, col);
    seg(c, {p.x - 3, p.y}, {p.x + 3, p.y}, col);
    seg(c, {p.x, p.y - 3}, {p.x, p.y + 3}, col);
  }
  label(c, p, f.name, col);
}

const FeatView *find(const std::vector<FeatView> &feats, const std::string &name)
{
  for (const FeatView &f : feats)
    if (f.name == name) return &f;
  return nullptr;
}

}  // namespace

int Layout::camera_at(int x, int y, double *u, double *v) const
{
  for (int c = 0; c < 2; c++) {
    int ox = origin_x(c);
    if (x < ox || x >= ox + iw() || y < header || y >= header + ih()) continue;
    *u = (x - ox + 0.5) / scale - 0.5;
    *v = (y - header + 0.5) / scale - 0.5;
    return c;
  }
  return -1;
}

void draw_images(cv::Mat *canvas, const Layout &L, const cv::Mat grey[2])
{
  canvas->create(L.height(), L.width(), CV_8UC3);
  canvas->setTo(cv::Scalar(30, 30, 30));
  for (int c = 0; c < 2; c++) {
    cv::Mat dst = (*canvas)(cv::Rect(L.origin_x(c), L.header, L.iw(), L.ih()));
    if (grey[c].empty()) {
      dst.setTo(cv::Scalar(0, 0, 0));
      continue;
    }
    cv::Mat g = grey[c];
    if (L.scale != 1.0)
      cv::resize(grey[c], g, cv::Size(L.iw(), L.ih()), 0, 0, L.scale < 1 ? cv::INTER_AREA : cv::INTER_NEAREST);
    cv::cvtColor(g, dst, cv::COLOR_GRAY2BGR);
  }
}

void draw_features(cv::Mat *canvas, const Layout &L, const std::vector<FeatView> &feats,
                   const std::vector<std::string> &setpoints, const StatusView &st)
{
  for (const FeatView &f : feats) {
    bool sp = false;
    for (const std::string &n : setpoints) sp = sp || n == f.name;
    for (int c = 0; c < 2; c++) feature(canvas, L, f, c, sp);
  }
  if (!st.have || st.state != HANDEYE_STATUS_T_STATE_RUNNING) return;
  for (int c = 0; c < 2; c++) {                     // the running skill's roles
    for (const std::string &n : st.points) {
      const FeatView *f = find(feats, n);
      if (f && f->kind == HANDEYE_FEATURE_T_KIND_POINT && f->have_last[c])
        ring(canvas, L.to_window(c, f->lu[c], f->lv[c]), 11, kRole);
    }
    for (const std::string &n : st.lines) {
      const FeatView *f = find(feats, n);
      if (f && f->kind == HANDEYE_FEATURE_T_KIND_LINE && f->have_last[c])
        image_line(canvas, L, c, f->lnx[c], f->lny[c], f->ld[c], kRole, 2);
    }
    // position skill: S (the tool's point, last) onto P (the goal, first)
    if (st.skill == HANDEYE_SKILL_REQUEST_T_SKILL_POSITION && st.points.size() >= 2) {
      const FeatView *p = find(feats, st.points.front()), *s = find(feats, st.points.back());
      if (p && s && p->have_last[c] && s->have_last[c]) {
        cv::Point2d a = L.to_window(c, s->lu[c], s->lv[c]), b = L.to_window(c, p->lu[c], p->lv[c]);
        cv::arrowedLine(*canvas, fx(a), fx(b), kRole, 1, cv::LINE_8, kShift, 0.15);
      }
    }
  }
}

void draw_pick(cv::Mat *canvas, const Layout &L, const Placed &pl, const Proposal &pr)
{
  if (pl.valid) {
    cv::Point2d p = L.to_window(pl.camera, pl.u, pl.v);
    ring(canvas, p, 3, kPlaced);
    for (double a : pl.angle_rad) seg(canvas, p, {p.x + 18 * std::cos(a), p.y + 18 * std::sin(a)}, kPlaced);
  }
  if (!pr.active) return;
  for (size_t i = 0; i + 1 < pr.curve.size(); i++) {
    cv::Point2d a = L.to_window(pr.camera, pr.curve[i].x, pr.curve[i].y);
    cv::Point2d b = L.to_window(pr.camera, pr.curve[i + 1].x, pr.curve[i + 1].y);
    cv::Point ia((int)std::lround(a.x), (int)std::lround(a.y)), ib((int)std::lround(b.x), (int)std::lround(b.y));
    if (cv::clipLine(cv::Rect(L.origin_x(pr.camera), L.header, L.iw(), L.ih()), ia, ib))
      cv::line(*canvas, ia, ib, kCurve, 1, cv::LINE_8);
  }
  if (pr.have_point) {
    cv::Point2d p = L.to_window(pr.camera, pr.u, pr.v);
    ring(canvas, p, 9, kProposal);
    label(canvas, {p.x + 4, p.y - 6}, pr.name + "? (Enter)", kProposal);
  }
}

void draw_text(cv::Mat *canvas, const Layout &L, const std::string &header,
               const std::vector<std::pair<std::string, cv::Scalar>> &lines)
{
  cv::putText(*canvas, header, cv::Point(6, L.header - 7), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(235, 235, 235), 1, cv::LINE_8);
  for (size_t i = 0; i < lines.size() && i < 2; i++)
    cv::putText(*canvas, lines[i].first, cv::Point(6, L.header + L.ih() + 17 + 20 * (int)i),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, lines[i].second, 1, cv::LINE_8);
}

const char *state_name(int s)
{
  static const char *n[] = {"IDLE", "RUNNING", "CONVERGED", "DONE", "FAULT", "REJECTED", "FAILED"};
  return s >= 0 && s < 7 ? n[s] : "?";
}

const char *skill_name(int s)
{
  static const char *n[] = {"none", "POSITION", "POSE", "ALIGN", "ALIGN_POINT", "GAMMA", "HOLD"};
  return s >= 0 && s < 7 ? n[s] : "?";
}

const char *fault_name(int f)
{
  static const char *n[] = {"none", "STALE_FEATURES", "LOST_FEATURE", "STALE_ARM", "SINGULAR",
                            "ILL_CONDITIONED", "NONFINITE", "SHUTDOWN", "BAD_REQUEST", "TIMEOUT",
                            "WORKSPACE", "LINE_SIGN"};
  return f >= 0 && f < 12 ? n[f] : "?";
}

}  // namespace view
