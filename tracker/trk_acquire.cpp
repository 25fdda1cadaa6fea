// Acquisition of the plates' corners from images alone (see trk_acquire.h).
#include "trk_acquire.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <opencv2/imgproc.hpp>

#include "he/camera_cfg.h"

namespace trk {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxQuads = 12;        // per camera, for the assignment (largest kept)
constexpr double kUnmatched = 12.0;  // assignment cost of a quad left unmatched
constexpr double kInversion = 6.0;   // cost of two matches in opposite order in the two images

double wrap(double a)
{
  while (a > kPi) a -= 2 * kPi;
  while (a < -kPi) a += 2 * kPi;
  return a;
}

std::string fmt(const char *f, double a, double b = 0, double c = 0)
{
  char buf[160];
  snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// ---------------------------------------------------------------- outlines -> quads

// A quad being fitted: per side the visible segment (ends a, b) and whether each end is a
// corner (a gap keeps the fit off it) or the image border.
struct Work {
  AcqQuad q;
  double a[4][2], b[4][2];
  bool corner_a[4], corner_b[4];
  bool virt[4];                  // the side is beyond the image border: the border line stands in
  double sd[4];                  // 1-sigma offset of each side's line, px
};

double signed_area(const double *u, const double *v, int n)
{
  double s = 0;
  for (int i = 0; i < n; i++) {
    int j = (i + 1) % n;
    s += u[i] * v[j] - u[j] * v[i];
  }
  return 0.5 * s;
}

void finish_geometry(AcqQuad *q)
{
  q->area_px = std::fabs(signed_area(q->u, q->v, 4));
  q->cu = 0.25 * (q->u[0] + q->u[1] + q->u[2] + q->u[3]);
  q->cv = 0.25 * (q->v[0] + q->v[1] + q->v[2] + q->v[3]);
}

// Otsu threshold of hist[lo..hi]: classes [lo, t] and [t + 1, hi]. Returns false if there is
// no split; else the class means and counts.
bool otsu(const double *hist, int lo, int hi, int *t, double m[2], double n[2])
{
  double N = 0, S = 0;
  for (int i = lo; i <= hi; i++) N += hist[i], S += i * hist[i];
  if (N <= 0) return false;
  double best = -1, n0 = 0, s0 = 0;
  for (int i = lo; i < hi; i++) {
    n0 += hist[i], s0 += i * hist[i];
    double n1 = N - n0;
    if (n0 <= 0 || n1 <= 0) continue;
    double d = s0 / n0 - (S - s0) / n1, var = n0 * n1 * d * d;
    if (var > best) best = var, *t = i, m[0] = s0 / n0, m[1] = (S - s0) / n1, n[0] = n0, n[1] = n1;
  }
  return best >= 0;
}

// Thresholds: Otsu of the image, then Otsu within each class when it splits into two grey
// levels of at least min_contrast apart and min_area_px pixels each (a dark slot on a grey
// bezel on a darker background holds three).
std::vector<int> thresholds(const cv::Mat &img, const AcquireParams &p)
{
  double hist[256] = {};
  for (int y = 0; y < img.rows; y++) {
    const uint8_t *r = img.ptr<uint8_t>(y);
    for (int x = 0; x < img.cols; x++) hist[r[x]]++;
  }
  std::vector<int> out;
  int t;
  double m[2], n[2];
  if (!otsu(hist, 0, 255, &t, m, n) || m[1] - m[0] < p.min_contrast) return out;
  out.push_back(t);
  int lo[2] = {0, t + 1}, hi[2] = {t, 255};
  for (int c = 0; c < 2; c++) {
    int tc;
    double mc[2], nc[2];
    if (otsu(hist, lo[c], hi[c], &tc, mc, nc) && mc[1] - mc[0] >= p.min_contrast &&
        nc[0] >= p.min_area_px && nc[1] >= p.min_area_px)
      out.push_back(tc);
  }
  return out;
}

bool near_border(double x, double y, int W, int H, double d)
{
  return x <= d || y <= d || x >= W - 1 - d || y >= H - 1 - d;
}

// The border line a point lies on (0 left, 1 top, 2 right, 3 bottom; -1 none; the first).
int border_of(const cv::Point &p, int W, int H)
{
  if (p.x <= 1) return 0;
  if (p.y <= 1) return 1;
  if (p.x >= W - 2) return 2;
  if (p.y >= H - 2) return 3;
  return -1;
}

bool on_line(const cv::Point &p, int b, int W, int H)
{
  return (b == 0 && p.x <= 1) || (b == 1 && p.y <= 1) || (b == 2 && p.x >= W - 2) ||
         (b == 3 && p.y >= H - 2);
}

// The quad of a polygon cut by the image border. The edges that do not run along the border
// are the plate's visible sides. Four: a corner between two sides that do not meet in the
// polygon is extrapolated (beyond the border). Three, with the border run between two of them
// on one border line: the fourth side is beyond the border, and stands in as that border line
// (its two corners where the sides leave the image). Either way those corners are marked cut.
// Fills w's sides; returns "" or why not.
std::string cut_polygon(const std::vector<cv::Point> &poly, int W, int H, Work *w)
{
  int n = (int)poly.size();
  std::vector<int> real;
  for (int i = 0; i < n; i++) {
    const cv::Point &p = poly[i], &q = poly[(i + 1) % n];
    bool along = near_border(p.x, p.y, W, H, 1.0) && near_border(q.x, q.y, W, H, 1.0) &&
                 near_border(0.5 * (p.x + q.x), 0.5 * (p.y + q.y), W, H, 1.5);
    if (!along) real.push_back(i);
  }
  int nr = (int)real.size(), gaps = 0;
  for (int k = 0; k < nr; k++) gaps += (real[k] + 1) % n != real[(k + 1) % nr];
  if (nr != 4 && !(nr == 3 && gaps == 1))
    return "cut by the image border (" + std::to_string(nr) + " sides visible)";
  int m = 0;                                   // sides written
  for (int k = 0; k < nr; k++) {
    int e = real[k], f = real[(k + 1) % nr];
    const cv::Point &p = poly[e], &q = poly[(e + 1) % n];
    w->a[m][0] = p.x, w->a[m][1] = p.y, w->b[m][0] = q.x, w->b[m][1] = q.y;
    w->virt[m++] = false;
    if (nr == 3 && (e + 1) % n != f) {         // the hidden side: the border line between
      const cv::Point &r = poly[f];
      int bl = border_of(q, W, H);
      if (bl < 0 || !on_line(r, bl, W, H)) return "cut by the image border at an image corner";
      w->a[m][0] = q.x, w->a[m][1] = q.y, w->b[m][0] = r.x, w->b[m][1] = r.y;
      w->virt[m++] = true;
    }
  }
  for (int k = 0; k < 4; k++) {                // corner k + 1 joins sides k and k + 1
    int j = (k + 1) % 4;
    bool meet = !w->virt[k] && !w->virt[j] && w->b[k][0] == w->a[j][0] && w->b[k][1] == w->a[j][1];
    w->corner_b[k] = w->corner_a[j] = meet;
    w->q.cut[j] = !meet;
  }
  for (int k = 0; k < 4; k++) {               // corner k joins sides k - 1 and k
    int j = (k + 3) % 4;
    double t1x = w->b[j][0] - w->a[j][0], t1y = w->b[j][1] - w->a[j][1];
    double t2x = w->b[k][0] - w->a[k][0], t2y = w->b[k][1] - w->a[k][1];
    double l1 = std::hypot(t1x, t1y), l2 = std::hypot(t2x, t2y);
    if (l1 < 1 || l2 < 1 ||
        !line_intersect(w->a[j][0], w->a[j][1], t1x / l1, t1y / l1, w->a[k][0], w->a[k][1],
                        t2x / l2, t2y / l2, &w->q.u[k], &w->q.v[k]))
      return "cut by the image border (parallel sides)";
  }
  w->q.partial = true;
  return "";
}

// A polygon of four vertices, or one cut by the border, into w (corners, sides), in positive
// signed area order. Returns "" or why it is not a quad.
std::string polygon_quad(std::vector<cv::Point> poly, bool touches, int W, int H, Work *w)
{
  {
    std::vector<double> pu, pv;
    for (const cv::Point &pt : poly) pu.push_back(pt.x), pv.push_back(pt.y);
    if (signed_area(pu.data(), pv.data(), (int)poly.size()) < 0) std::reverse(poly.begin(), poly.end());
  }
  if (touches) {
    std::string why = cut_polygon(poly, W, H, w);
    if (!why.empty()) return why;
  } else {
    if (poly.size() != 4)
      return std::to_string(poly.size()) + " vertices (not a quadrilateral)";
    if (!cv::isContourConvex(poly)) return "not convex";
    for (int k = 0; k < 4; k++) {
      w->q.u[k] = poly[k].x, w->q.v[k] = poly[k].y;
      w->corner_a[k] = w->corner_b[k] = true;
    }
  }
  if (signed_area(w->q.u, w->q.v, 4) <= 0) return "not convex";
  return "";
}

// One pass of side fits and corner intersections. search: px perpendicular; gap: px kept from
// a corner end (border ends keep 3 px). Returns "" or why the quad is rejected.
std::string fit_pass(const Image &img, const AcquireParams &p, Work *w, double search, double gap,
                     bool first)
{
  AcqQuad &q = w->q;
  double lines[4][4];
  for (int k = 0; k < 4; k++) {
    if (w->virt[k]) {                          // no edge to fit: the border line
      double tx = w->b[k][0] - w->a[k][0], ty = w->b[k][1] - w->a[k][1], l = std::hypot(tx, ty);
      lines[k][0] = w->a[k][0], lines[k][1] = w->a[k][1], lines[k][2] = tx / l, lines[k][3] = ty / l;
      w->sd[k] = 1.0;
      continue;
    }
    int k1 = (k + 1) % 4;
    double ax = w->corner_a[k] ? q.u[k] : w->a[k][0], ay = w->corner_a[k] ? q.v[k] : w->a[k][1];
    double bx = w->corner_b[k] ? q.u[k1] : w->b[k][0], by = w->corner_b[k] ? q.v[k1] : w->b[k][1];
    double len = std::hypot(bx - ax, by - ay);
    if (len < 4) return fmt("side %.0f is %.1f px long", k, len);
    double tx = (bx - ax) / len, ty = (by - ay) / len;
    double ga = w->corner_a[k] ? std::min(gap, 0.25 * len) : 3.0;
    double gb = w->corner_b[k] ? std::min(gap, 0.25 * len) : 3.0;
    double use = len - ga - gb;
    if (use < 2.5) return fmt("side %.0f: only %.1f px of it can be fitted", k, use);
    EdgeParams ep;
    ep.length_px = use;
    ep.search_px = search;
    ep.blur_px = p.blur_px;
    ep.min_contrast = p.min_contrast;
    ep.max_turn_rad = std::max(first ? 0.2 : 0.1, std::atan((first ? 3.0 : 1.0) / len));
    double mid = ga + 0.5 * use;
    EdgeFit f = edge_fit(img, ep, ax + mid * tx, ay + mid * ty, std::atan2(ty, tx), q.polarity,
                         search);
    if (!f.found) return fmt("side %.0f: no edge of its polarity near it", k);
    if (f.ninliers < 0.6 * f.nsamples)
      return fmt("side %.0f: only %.0f of %.0f rows on the edge", k, f.ninliers, f.nsamples);
    if (f.rms_px > p.max_rms_px) return fmt("side %.0f: fit rms %.2f px", k, f.rms_px);
    lines[k][0] = f.px, lines[k][1] = f.py, lines[k][2] = f.tx, lines[k][3] = f.ty;
    w->sd[k] = f.sigma_d_px;
    q.contrast = q.contrast == 0 ? f.contrast : std::min(q.contrast, f.contrast);
    q.rms_px = std::max(q.rms_px, f.rms_px);
  }
  for (int k = 0; k < 4; k++) {
    const double *l1 = lines[(k + 3) % 4], *l2 = lines[k];
    double x, y;
    if (!line_intersect(l1[0], l1[1], l1[2], l1[3], l2[0], l2[1], l2[2], l2[3], &x, &y))
      return fmt("sides %.0f and %.0f are parallel", (k + 3) % 4, k);
    if (first && !q.cut[k] && std::hypot(x - q.u[k], y - q.v[k]) > 6)
      return fmt("corner %.0f moved %.1f px in the refinement", k, std::hypot(x - q.u[k], y - q.v[k]));
    q.u[k] = x, q.v[k] = y;
  }
  for (int k = 0; k < 4; k++) {
    q.lp[k][0] = lines[k][0], q.lp[k][1] = lines[k][1];
    q.lt[k][0] = lines[k][2], q.lt[k][1] = lines[k][3];
  }
  return "";
}

// The corners again from the sides' parts near each corner (0.4 of a side longer than 30 px):
// under lens distortion a side is slightly curved, and a line over all of it misses the
// corners by up to a tenth of a pixel. A fit that fails keeps the corner of the whole sides.
void local_corners(const Image &img, const AcquireParams &p, Work *w, double gap)
{
  AcqQuad &q = w->q;
  double nu[4], nv[4];
  for (int k = 0; k < 4; k++) {
    nu[k] = q.u[k], nv[k] = q.v[k];
    double l[2][4];
    bool ok = true;
    for (int s = 0; s < 2 && ok; s++) {
      // s = 0: side k - 1, which ends at corner k; s = 1: side k, which starts there
      int side = s == 0 ? (k + 3) % 4 : k, far = s == 0 ? side : (k + 1) % 4;
      double len = std::hypot(q.u[far] - q.u[k], q.v[far] - q.v[k]);
      double tx = q.lt[side][0], ty = q.lt[side][1], dir = s == 0 ? -1.0 : 1.0;
      l[s][0] = q.lp[side][0], l[s][1] = q.lp[side][1], l[s][2] = tx, l[s][3] = ty;
      if (len < 30 || (s == 0 ? !w->corner_b[side] : !w->corner_a[side])) continue;
      EdgeParams ep;
      ep.length_px = 0.4 * len;
      ep.search_px = 1.5;
      ep.blur_px = p.blur_px;
      ep.min_contrast = p.min_contrast;
      ep.max_turn_rad = 0.05;
      double off = dir * (gap + 0.2 * len);
      EdgeFit f = edge_fit(img, ep, q.u[k] + off * tx, q.v[k] + off * ty, std::atan2(ty, tx),
                           q.polarity, 1.5);
      ok = f.found && f.ninliers >= 0.6 * f.nsamples && f.rms_px <= p.max_rms_px;
      if (ok) l[s][0] = f.px, l[s][1] = f.py, l[s][2] = f.tx, l[s][3] = f.ty;
    }
    double x, y;
    if (ok && line_intersect(l[0][0], l[0][1], l[0][2], l[0][3], l[1][0], l[1][1], l[1][2],
                             l[1][3], &x, &y) && std::hypot(x - q.u[k], y - q.v[k]) < 1.0)
      nu[k] = x, nv[k] = y;
  }
  std::memcpy(q.u, nu, sizeof nu);
  std::memcpy(q.v, nv, sizeof nv);
}

// Sub-pixel refinement (three passes of whole sides, then near the corners), then the checks
// and the per-corner flags. The gap kept from a corner: 2.5 px while the corners are the
// polygon's, then 1 px (a pixel row nearer crosses the other side); plus 2.5 blur sigma.
std::string refine(const Image &img, const AcquireParams &p, Work *w)
{
  double blur = 2.5 * p.blur_px;
  for (int pass = 0; pass < 3; pass++) {
    std::string why = fit_pass(img, p, w, pass == 0 ? 4.0 : 2.0, (pass == 0 ? 2.5 : 1.0) + blur,
                               pass == 0);
    if (!why.empty()) return why;
  }
  local_corners(img, p, w, 1.0 + blur);
  AcqQuad &q = w->q;
  if (signed_area(q.u, q.v, 4) <= 0) return "not convex after the refinement";
  for (int k = 0; k < 4; k++) {
    int j = (k + 3) % 4;
    double s = std::fabs(q.lt[j][0] * q.lt[k][1] - q.lt[j][1] * q.lt[k][0]);
    if (s < std::sin(15 * kPi / 180)) return fmt("corner %.0f: its sides are %.0f deg apart", k,
                                                 std::asin(std::min(s, 1.0)) * 180 / kPi);
    q.sigma_px[k] = std::hypot(w->sd[j], w->sd[k]) / s;
    q.inside[k] = !q.cut[k] && !near_border(q.u[k], q.v[k], img.width, img.height, p.margin_px);
  }
  finish_geometry(&q);
  return "";
}

// Same plate: same polarity and a cyclic shift with every corner within tol px.
bool same_quad(const AcqQuad &a, const AcqQuad &b, double tol)
{
  if (a.polarity != b.polarity) return false;
  for (int s = 0; s < 4; s++) {
    bool all = true;
    for (int k = 0; k < 4 && all; k++)
      all = std::hypot(a.u[k] - b.u[(k + s) % 4], a.v[k] - b.v[(k + s) % 4]) <= tol;
    if (all) return true;
  }
  return false;
}

void add_quad(std::vector<AcqQuad> *quads, const AcqQuad &q)
{
  for (AcqQuad &o : *quads)
    if (same_quad(o, q, 2.0)) {
      if (q.rms_px < o.rms_px && q.partial == o.partial) o = q;
      return;
    }
  quads->push_back(q);
}

// Every contour of one binary image: quads into *quads, reasons into *rej.
void detect_level(const Image &img, const cv::Mat &bin, int camera, const AcquireParams &p,
                  std::vector<AcqQuad> *quads, std::vector<AcqReject> *rej)
{
  std::vector<std::vector<cv::Point>> cs;
  std::vector<cv::Vec4i> hier;
  cv::findContours(bin, cs, hier, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  double image_area = (double)img.width * img.height;
  for (size_t i = 0; i < cs.size(); i++) {
    const std::vector<cv::Point> &c = cs[i];
    double area = std::fabs(cv::contourArea(c));
    if (area < 0.25 * p.min_area_px || area > 0.9 * image_area) continue;
    cv::Moments mo = cv::moments(c);
    AcqReject r;
    r.camera = camera;
    r.u = mo.m00 > 0 ? mo.m10 / mo.m00 : c[0].x;
    r.v = mo.m00 > 0 ? mo.m01 / mo.m00 : c[0].y;
    if (area < p.min_area_px || area > p.max_area_px) {
      r.reason = fmt("area %.0f px^2 outside [%.0f, %.0f] (min_area_px, max_area_px)", area,
                     p.min_area_px, p.max_area_px);
      rej->push_back(r);
      continue;
    }
    bool touches = false;
    for (const cv::Point &pt : c)
      touches = touches || pt.x <= 0 || pt.y <= 0 || pt.x >= img.width - 1 || pt.y >= img.height - 1;
    double perim = cv::arcLength(c, true);
    std::vector<cv::Point> poly;
    cv::approxPolyDP(c, poly, std::min(4.0, std::max(1.5, 0.01 * perim + 1.0)), true);
    Work w{};
    w.q.polarity = hier[i][3] < 0 ? 1 : -1;
    std::string why = polygon_quad(poly, touches, img.width, img.height, &w);
    if (why.empty()) why = refine(img, p, &w);
    if (why.empty() && (w.q.area_px < p.min_area_px || w.q.area_px > p.max_area_px))
      why = fmt("area %.0f px^2 after the refinement", w.q.area_px);
    if (!why.empty()) {
      r.reason = (w.q.polarity > 0 ? "bright outline: " : "dark outline: ") + why;
      rej->push_back(r);
      continue;
    }
    add_quad(quads, w.q);
  }
}

// Drops rejections of outlines that became a quad at another threshold.
void prune_rejections(const std::vector<AcqQuad> &quads, std::vector<AcqReject> *rej, size_t from)
{
  std::vector<AcqReject> keep(rej->begin(), rej->begin() + (long)from);
  for (size_t i = from; i < rej->size(); i++) {
    const AcqReject &r = (*rej)[i];
    bool dup = false;
    for (const AcqQuad &q : quads) dup = dup || std::hypot(q.cu - r.u, q.cv - r.v) < 3;
    for (size_t j = from; j < keep.size() && !dup; j++)
      dup = std::hypot(keep[j].u - r.u, keep[j].v - r.v) < 3 && keep[j].reason == r.reason;
    if (!dup) keep.push_back(r);
  }
  *rej = keep;
}

// ---------------------------------------------------------------- epipolar geometry

struct Epi {
  vs_camera_t cam[2];
  double E[9];                   // x1^T E x0 = 0 in unit-focal coordinates
};

void epi_init(Epi *e, const vs_camera_t cams[2])
{
  e->cam[0] = cams[0], e->cam[1] = cams[1];
  const double *R0 = cams[0].R, *R1 = cams[1].R;
  double R[9], d[3], t[3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      R[3 * i + j] = R1[3 * i] * R0[3 * j] + R1[3 * i + 1] * R0[3 * j + 1] + R1[3 * i + 2] * R0[3 * j + 2];
  for (int i = 0; i < 3; i++) d[i] = cams[0].c[i] - cams[1].c[i];
  for (int i = 0; i < 3; i++) t[i] = R1[3 * i] * d[0] + R1[3 * i + 1] * d[1] + R1[3 * i + 2] * d[2];
  const double tx[9] = {0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      e->E[3 * i + j] = tx[3 * i] * R[j] + tx[3 * i + 1] * R[3 + j] + tx[3 * i + 2] * R[6 + j];
}

int epi_dist(const Epi &e, double u0, double v0, double u1, double v1, double *d)
{
  double x0[2], x1[2];
  int rc = vs_camera_pixel_to_point(x0, &e.cam[0], u0, v0);
  if (rc == 0) rc = vs_camera_pixel_to_point(x1, &e.cam[1], u1, v1);
  if (rc != 0) return rc;
  double l[3];
  for (int i = 0; i < 3; i++) l[i] = e.E[3 * i] * x0[0] + e.E[3 * i + 1] * x0[1] + e.E[3 * i + 2];
  double nl = std::hypot(l[0], l[1]);
  if (!(nl > 1e-12)) return VS_E_DEGENERATE;
  double sgn = (std::fabs(l[1]) >= std::fabs(l[0]) ? l[1] : l[0]) < 0 ? -1.0 : 1.0;
  *d = sgn * (l[0] * x1[0] + l[1] * x1[1] + l[2]) / nl * e.cam[1].fx;
  return std::isfinite(*d) ? 0 : VS_E_NONFINITE;
}

// ---------------------------------------------------------------- stereo assignment

struct Pair {
  bool ok = false;
  int shift = 0;
  double d[4] = {}, dmean = 0, lr = 0, cost = 0;
};

double side_len(const AcqQuad &q, int k)
{
  int j = (k + 1) % 4;
  return std::hypot(q.u[j] - q.u[k], q.v[j] - q.v[k]);
}

double side_dir(const AcqQuad &q, int k)
{
  int j = (k + 1) % 4;
  return std::atan2(q.v[j] - q.v[k], q.u[j] - q.u[k]);
}

// How well quad b of camera 1 fits quad a of camera 0, by itself: the corner correspondence
// (shift) with the most similar side lengths (up to scale) and directions and the most even
// epipolar distances; then the absolute epipolar distance (loosely) and the size ratio.
Pair pair_score(const AcqQuad &a, const AcqQuad &b, const Epi &e, const AcquireParams &p)
{
  Pair best;
  if (a.polarity != b.polarity) return best;
  double sig_spread = std::max(5.0, 0.5 * p.epipolar_px), best_c = 1e300;
  for (int s = 0; s < 4; s++) {
    double lr[4], d[4], mlr = 0, md = 0, c = 0;
    bool ok = true;
    for (int k = 0; k < 4; k++) {
      int j = (k + s) % 4;
      lr[k] = std::log(std::max(side_len(b, j), 0.5) / std::max(side_len(a, k), 0.5));
      mlr += 0.25 * lr[k];
      double da = wrap(side_dir(b, j) - side_dir(a, k));
      c += da * da / (0.26 * 0.26);  // 15 degrees
      ok = ok && epi_dist(e, a.u[k], a.v[k], b.u[j], b.v[j], &d[k]) == 0;
      md += 0.25 * d[k];
    }
    if (!ok) continue;
    for (int k = 0; k < 4; k++) {
      c += (lr[k] - mlr) * (lr[k] - mlr) / (0.15 * 0.15);
      c += (d[k] - md) * (d[k] - md) / (sig_spread * sig_spread);
    }
    if (c < best_c) {
      best_c = c, best.shift = s, best.dmean = md;
      std::memcpy(best.d, d, sizeof d);
    }
  }
  if (best_c >= 1e300 || std::fabs(best.dmean) > p.max_epipolar_px) return best;
  double lr_prior = 2 * std::log(e.cam[1].fx / e.cam[0].fx);
  best.lr = std::log(std::max(b.area_px, 1.0) / std::max(a.area_px, 1.0));
  double sa = 0.5 * p.max_epipolar_px;
  best.cost = best_c + best.dmean * best.dmean / (sa * sa) +
              (best.lr - lr_prior) * (best.lr - lr_prior) / (0.7 * 0.7);
  best.ok = true;
  return best;
}

double median(std::vector<double> v)
{
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + (long)v.size() / 2, v.end());
  double m = v[v.size() / 2];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + (long)v.size() / 2));
  return m;
}

struct Assign {
  const std::vector<AcqQuad> *q[2];
  std::vector<std::vector<Pair>> pairs;
  const AcquireParams *p;
  std::vector<int> cur, best;
  std::vector<bool> used;
  double best_cost = 1e300;
};

// The cost of a complete assignment beyond its pairs' own: consistency of the epipolar offsets
// and size ratios between the matches, order inversions, unmatched camera-1 quads.
double consistency(const Assign &A)
{
  std::vector<double> d, lr;
  std::vector<int> ii;
  for (size_t i = 0; i < A.cur.size(); i++)
    if (A.cur[i] >= 0) {
      d.push_back(A.pairs[i][(size_t)A.cur[i]].dmean);
      lr.push_back(A.pairs[i][(size_t)A.cur[i]].lr);
      ii.push_back((int)i);
    }
  double md = median(d), mlr = median(lr), c = 0, se = A.p->epipolar_px, tie = 2 * A.p->tie_px;
  for (size_t k = 0; k < d.size(); k++)
    c += (d[k] - md) * (d[k] - md) / (se * se) + (lr[k] - mlr) * (lr[k] - mlr) / (0.25 * 0.25);
  const std::vector<AcqQuad> &q0 = *A.q[0], &q1 = *A.q[1];
  for (size_t a = 0; a < ii.size(); a++)
    for (size_t b = a + 1; b < ii.size(); b++) {
      const AcqQuad &a0 = q0[(size_t)ii[a]], &b0 = q0[(size_t)ii[b]];
      const AcqQuad &a1 = q1[(size_t)A.cur[(size_t)ii[a]]], &b1 = q1[(size_t)A.cur[(size_t)ii[b]]];
      double du0 = a0.cu - b0.cu, du1 = a1.cu - b1.cu, dv0 = a0.cv - b0.cv, dv1 = a1.cv - b1.cv;
      if (du0 * du1 < 0 && std::fabs(du0) > tie && std::fabs(du1) > tie) c += kInversion;
      if (dv0 * dv1 < 0 && std::fabs(dv0) > tie && std::fabs(dv1) > tie) c += kInversion;
    }
  return c + kUnmatched * (double)(q1.size() - d.size());
}

void search(Assign *A, size_t i, double cost)
{
  if (cost >= A->best_cost) return;
  if (i == A->cur.size()) {
    double total = cost + consistency(*A);
    if (total < A->best_cost) A->best_cost = total, A->best = A->cur;
    return;
  }
  std::vector<std::pair<double, int>> opts;
  for (size_t j = 0; j < A->used.size(); j++)
    if (!A->used[j] && A->pairs[i][j].ok) opts.emplace_back(A->pairs[i][j].cost, (int)j);
  std::sort(opts.begin(), opts.end());
  for (const auto &o : opts) {
    A->cur[i] = o.second;
    A->used[(size_t)o.second] = true;
    search(A, i + 1, cost + o.first);
    A->used[(size_t)o.second] = false;
  }
  A->cur[i] = -1;
  search(A, i + 1, cost + kUnmatched);
}

// Indices of the largest kMaxQuads quads.
std::vector<int> largest(const std::vector<AcqQuad> &q)
{
  std::vector<int> idx;
  for (size_t i = 0; i < q.size(); i++) idx.push_back((int)i);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return q[(size_t)a].area_px > q[(size_t)b].area_px; });
  if (idx.size() > (size_t)kMaxQuads) idx.resize(kMaxQuads);
  return idx;
}

// ---------------------------------------------------------------- objects and names

// Largest corner motion of quad a to the nearest same-polarity quad of another pair (the best
// cyclic shift), or -1 if none is within max_px.
double quad_motion(const AcqQuad &a, const std::vector<AcqQuad> &others, double max_px)
{
  double best = -1;
  for (const AcqQuad &b : others) {
    if (b.polarity != a.polarity) continue;
    for (int s = 0; s < 4; s++) {
      double m = 0;
      for (int k = 0; k < 4; k++)
        m = std::max(m, std::hypot(a.u[k] - b.u[(k + s) % 4], a.v[k] - b.v[(k + s) % 4]));
      if (m <= max_px && (best < 0 || m < best)) best = m;
    }
  }
  return best;
}

const char *const kCornerNames[4] = {"bl", "br", "tr", "tl"};
// arms of each corner (by name index): towards these two neighbours
const int kArms[4][2] = {{1, 3}, {0, 2}, {3, 1}, {2, 0}};

int name_index(const char *n)
{
  for (int i = 0; i < 4; i++)
    if (!std::strcmp(n, kCornerNames[i])) return i;
  return -1;
}

std::string corner_reason(const AcqQuad &q, int k, int W, int H, double margin)
{
  if (q.cut[k] || q.u[k] < -0.5 || q.v[k] < -0.5 || q.u[k] > W - 0.5 || q.v[k] > H - 0.5)
    return fmt("the quad's corner is outside the image (%.1f, %.1f)", q.u[k], q.v[k]);
  double d = std::min(std::min(q.u[k], q.v[k]), std::min(W - 1 - q.u[k], H - 1 - q.v[k]));
  return fmt("the corner is %.1f px from the image border (margin_px %.0f)", d, margin);
}

// The four corners of object o in both cameras, named in camera 0 by the rule, carried to
// camera 1 by the match.
void emit_corners(const AcqResult &r, const AcqObject &o, const int size[2][2],
                  const AcquireParams &p, std::vector<AcqCorner> *out)
{
  const AcqQuad &q0 = r.quads[0][(size_t)o.quad[0]];
  const char *names[4];
  acq_corner_names(q0, o.roll_deg, names);
  int at[4];                                   // name index -> corner index in camera 0
  for (int k = 0; k < 4; k++) at[name_index(names[k])] = k;
  for (int cam = 0; cam < 2; cam++) {
    const AcqQuad &q = r.quads[cam][(size_t)o.quad[cam]];
    int sh = cam == 0 ? 0 : o.shift;
    for (int n = 0; n < 4; n++) {
      int k = (at[n] + sh) % 4;
      AcqCorner c;
      c.name = o.name + "." + kCornerNames[n];
      c.camera = cam;
      c.u = q.u[k], c.v = q.v[k];
      for (int a = 0; a < 2; a++) {
        int j = (at[kArms[n][a]] + sh) % 4;
        c.angle_rad[a] = std::atan2(q.v[j] - q.v[k], q.u[j] - q.u[k]);
      }
      c.sigma_px = q.sigma_px[k];
      c.usable = q.inside[k];
      if (!c.usable) c.reason = corner_reason(q, k, size[cam][0], size[cam][1], p.margin_px);
      out->push_back(c);
    }
  }
}

// Objects of the matches: motion, moving, then the names (tool: the largest moving quad;
// targets: the static ones in the documented order).
void name_objects(const std::vector<AcqQuad> other[2], const AcquireParams &p, AcqResult *r)
{
  std::vector<AcqObject> moving, fixed;
  for (const AcqMatch &m : r->matches) {
    AcqObject o;
    o.quad[0] = m.q0, o.quad[1] = m.q1, o.shift = m.shift;
    double sa = 0;
    for (int k = 0; k < 4; k++) sa += 0.25 * std::fabs(m.epipolar_px[k]);
    o.epipolar_px = sa, o.epipolar_signed_px = m.epipolar_mean_px;
    double mv = -1;
    for (int c = 0; c < 2; c++) {
      o.motion_px[c] = quad_motion(r->quads[c][(size_t)(c ? m.q1 : m.q0)], other[c], p.max_move_px);
      mv = std::max(mv, o.motion_px[c]);
    }
    o.moving = mv < 0 || mv > p.move_px;
    (o.moving ? moving : fixed).push_back(o);
  }
  const std::vector<AcqQuad> &q0 = r->quads[0];
  auto area = [&](const AcqObject &o) { return q0[(size_t)o.quad[0]].area_px; };
  // the tool: moved measurably (found in the other pair) before moved out of reach; larger first
  std::sort(moving.begin(), moving.end(), [&](const AcqObject &a, const AcqObject &b) {
    bool fa = std::max(a.motion_px[0], a.motion_px[1]) >= 0;
    bool fb = std::max(b.motion_px[0], b.motion_px[1]) >= 0;
    return fa != fb ? fa : area(a) > area(b);
  });
  std::sort(fixed.begin(), fixed.end(), [&](const AcqObject &a, const AcqObject &b) {
    return q0[(size_t)a.quad[0]].cu < q0[(size_t)b.quad[0]].cu;
  });
  for (size_t s = 0; s < fixed.size();) {     // runs within tie_px of their first: by area
    size_t e = s + 1;
    while (e < fixed.size() && q0[(size_t)fixed[e].quad[0]].cu - q0[(size_t)fixed[s].quad[0]].cu <= p.tie_px) e++;
    std::stable_sort(fixed.begin() + (long)s, fixed.begin() + (long)e,
                     [&](const AcqObject &a, const AcqObject &b) { return area(a) > area(b); });
    s = e;
  }
  if (!moving.empty() && !p.tool.empty()) moving[0].name = p.tool;
  for (size_t i = 0; i < fixed.size() && i < p.targets.size(); i++) fixed[i].name = p.targets[i];
  r->objects = moving;
  r->objects.insert(r->objects.end(), fixed.begin(), fixed.end());
  for (AcqObject &o : r->objects) {
    auto it = p.roll_deg.find(o.name);
    o.roll_deg = it != p.roll_deg.end() ? it->second : 0.0;
  }
}

void report_unnamed(const AcquireParams &p, AcqResult *r)
{
  int nfixed = 0, nmoving = 0;
  for (const AcqObject &o : r->objects) {
    (o.moving ? nmoving : nfixed)++;
    if (!o.name.empty()) continue;
    const AcqQuad &q = r->quads[0][(size_t)o.quad[0]];
    AcqReject j;
    j.camera = -1, j.u = q.cu, j.v = q.cv;
    j.reason = o.moving ? "moves, but is not the tool (a larger quad moved too)"
                        : fmt("static quad beyond the %.0f configured targets", (double)p.targets.size());
    r->rejected.push_back(j);
  }
  if (!p.tool.empty() && nmoving == 0)
    r->missing.emplace_back(p.tool, fmt("no quad matched in both cameras moved by more than "
                                        "move_px %.2f between the pairs", p.move_px));
  for (size_t i = (size_t)nfixed; i < p.targets.size(); i++)
    r->missing.emplace_back(p.targets[i], fmt("only %.0f static quads were matched in both cameras "
                                              "for %.0f targets", nfixed, (double)p.targets.size()));
}

bool image_ok(const Image &im) { return im.data && im.width >= 32 && im.height >= 32 && im.stride >= im.width; }

cv::Mat as_mat(const Image &im)
{
  return cv::Mat(im.height, im.width, CV_8UC1, const_cast<uint8_t *>(im.data), (size_t)im.stride);
}

// The gradient of a square patch about a point (x, y), pixel (i, j) of the patch at image
// (x0 + i, y0 + j); r is the outer radius of the annulus the arms are read in, px.
struct GradPatch {
  cv::Mat gx, gy;
  int x0, y0, r;
  double x, y;
};

// The two dominant edge orientations (mod pi) of the annulus 3..r px as histogram bins of
// 5 deg, at least 20 deg apart, the weaker at least 0.2 of the stronger.
bool arm_bins(const GradPatch &g, int *p1, int *p2)
{
  double hist[36] = {};
  for (int j = 0; j < g.gx.rows; j++)
    for (int i = 0; i < g.gx.cols; i++) {
      double dx = g.x0 + i - g.x, dy = g.y0 + j - g.y, rr = std::hypot(dx, dy);
      if (rr < 3 || rr > g.r) continue;
      double g1 = g.gx.at<float>(j, i), g2 = g.gy.at<float>(j, i), mag = std::hypot(g1, g2);
      double th = std::atan2(g2, g1) + kPi / 2;  // edge direction, mod pi
      int b = ((int)std::floor(th / kPi * 36) % 36 + 36) % 36;
      hist[b] += mag;
    }
  double sm[36];
  for (int b = 0; b < 36; b++) sm[b] = hist[(b + 35) % 36] + 2 * hist[b] + hist[(b + 1) % 36];
  *p1 = (int)(std::max_element(sm, sm + 36) - sm), *p2 = -1;
  for (int b = 0; b < 36; b++) {
    int d = std::abs(b - *p1);
    if (std::min(d, 36 - d) >= 4 && (*p2 < 0 || sm[b] > sm[*p2])) *p2 = b;
  }
  return *p2 >= 0 && !(sm[*p2] < 0.2 * sm[*p1]);
}

// Each edge runs from the corner one way: the side whose pixels (within 30 deg of the ray,
// 5..r px out) carry the gradient of that orientation. th: the two orientations (mod pi) in,
// the arms' directions out.
void arm_sides(const GradPatch &g, double th[2])
{
  double s[2][2] = {{0, 0}, {0, 0}};
  for (int j = 0; j < g.gx.rows; j++)
    for (int i = 0; i < g.gx.cols; i++) {
      double dx = g.x0 + i - g.x, dy = g.y0 + j - g.y, rr = std::hypot(dx, dy);
      if (rr < 5 || rr > g.r) continue;
      double g1 = g.gx.at<float>(j, i), g2 = g.gy.at<float>(j, i), mag = std::hypot(g1, g2);
      double ph = std::atan2(g2, g1) + kPi / 2, psi = std::atan2(dy, dx);
      for (int k = 0; k < 2; k++) {
        if (std::fabs(std::remainder(ph - th[k], kPi)) > 15 * kPi / 180) continue;
        if (std::fabs(wrap(psi - th[k])) < 30 * kPi / 180) s[k][0] += mag;
        if (std::fabs(wrap(psi - th[k] - kPi)) < 30 * kPi / 180) s[k][1] += mag;
      }
    }
  for (int k = 0; k < 2; k++) th[k] = s[k][0] >= s[k][1] ? th[k] : th[k] + kPi;
}

// Dominant edge directions around (x, y) from the gradient in an annulus: two orientations
// (mod pi) at least 20 deg apart, then for each the side of the corner its edge lies on.
bool local_arms(const Image &img, double x, double y, double *a1, double *a2)
{
  cv::Mat m = as_mat(img);
  GradPatch g;
  g.r = 12, g.x = x, g.y = y;
  g.x0 = (int)std::lround(x) - g.r - 1, g.y0 = (int)std::lround(y) - g.r - 1;
  int side = 2 * g.r + 3;
  if (g.x0 < 1 || g.y0 < 1 || g.x0 + side >= img.width || g.y0 + side >= img.height) return false;
  cv::Mat roi = m(cv::Rect(g.x0, g.y0, side, side));
  cv::Sobel(roi, g.gx, CV_32F, 1, 0);
  cv::Sobel(roi, g.gy, CV_32F, 0, 1);
  int p1, p2;
  if (!arm_bins(g, &p1, &p2)) return false;
  double th[2] = {(p1 + 0.5) * kPi / 36, (p2 + 0.5) * kPi / 36};
  arm_sides(g, th);
  *a1 = wrap(th[0]), *a2 = wrap(th[1]);
  return true;
}

}  // namespace

int acq_camera_load(const char *path, const char *kind, int index, vs_camera_t *cam, int *width,
                    int *height, std::string *err)
{
  he_camera_cfg_t cfg;
  char buf[512];
  if (he_camera_cfg_load(&cfg, path, kind, index, nullptr, 0, buf, sizeof buf) != 0) {
    *err = buf;
    return -1;
  }
  double c[3], R[9];
  if (he_camera_cfg_pose(&cfg, c, R) != 0 ||
      vs_camera_init(cam, cfg.fx_px, cfg.fy_px, cfg.cx_px, cfg.cy_px, cfg.k1, cfg.k2, cfg.p1,
                     cfg.p2, c, R) != 0) {
    *err = std::string(path) + ": [" + kind + ".camera" + std::to_string(index) +
           "]: not a valid camera (degenerate pose or intrinsics)";
    return -1;
  }
  *width = cfg.width, *height = cfg.height;
  return 0;
}

void acq_detect(const Image &img, int camera, const AcquireParams &p, std::vector<AcqQuad> *quads,
                std::vector<AcqReject> *rejected)
{
  if (!image_ok(img)) return;
  cv::Mat smooth;
  cv::GaussianBlur(as_mat(img), smooth, cv::Size(3, 3), 0.8);
  size_t from = rejected->size(), nq = quads->size();
  std::vector<AcqQuad> found;
  for (int t : thresholds(smooth, p)) {
    cv::Mat bin;
    cv::threshold(smooth, bin, t, 255, cv::THRESH_BINARY);
    detect_level(img, bin, camera, p, &found, rejected);
  }
  for (const AcqQuad &q : found) add_quad(quads, q);
  std::vector<AcqQuad> mine(quads->begin() + (long)nq, quads->end());
  prune_rejections(mine, rejected, from);
}

void acq_match(const std::vector<AcqQuad> &q0, const std::vector<AcqQuad> &q1,
               const vs_camera_t cams[2], const AcquireParams &p, std::vector<AcqMatch> *matches,
               std::vector<AcqReject> *rejected)
{
  Epi e;
  epi_init(&e, cams);
  std::vector<int> i0 = largest(q0), i1 = largest(q1);
  std::vector<AcqQuad> s0, s1;
  for (int i : i0) s0.push_back(q0[(size_t)i]);
  for (int i : i1) s1.push_back(q1[(size_t)i]);
  Assign A;
  A.q[0] = &s0, A.q[1] = &s1, A.p = &p;
  A.pairs.assign(s0.size(), std::vector<Pair>(s1.size()));
  for (size_t i = 0; i < s0.size(); i++)
    for (size_t j = 0; j < s1.size(); j++) A.pairs[i][j] = pair_score(s0[i], s1[j], e, p);
  A.cur.assign(s0.size(), -1);
  A.best = A.cur;
  A.used.assign(s1.size(), false);
  search(&A, 0, 0.0);
  std::vector<bool> matched1(q1.size(), false), matched0(q0.size(), false);
  for (size_t i = 0; i < s0.size(); i++) {
    if (A.best[i] < 0) continue;
    const Pair &pr = A.pairs[i][(size_t)A.best[i]];
    AcqMatch m;
    m.q0 = i0[i], m.q1 = i1[(size_t)A.best[i]], m.shift = pr.shift;
    std::memcpy(m.epipolar_px, pr.d, sizeof pr.d);
    m.epipolar_mean_px = pr.dmean;
    m.cost = pr.cost;
    matches->push_back(m);
    matched0[(size_t)m.q0] = matched1[(size_t)m.q1] = true;
  }
  for (int c = 0; c < 2; c++) {
    const std::vector<AcqQuad> &q = c ? q1 : q0;
    const std::vector<bool> &mt = c ? matched1 : matched0;
    for (size_t i = 0; i < q.size(); i++)
      if (!mt[i]) {
        AcqReject r;
        r.camera = c, r.u = q[i].cu, r.v = q[i].cv;
        r.reason = std::string("quad not matched in camera ") + (c ? "0" : "1");
        rejected->push_back(r);
      }
  }
}

void acq_corner_names(const AcqQuad &q, double roll_deg, const char *names[4])
{
  double r = roll_deg * kPi / 180, dn[2] = {std::sin(r), std::cos(r)}, rt[2] = {std::cos(r), -std::sin(r)};
  int bottom = 0;
  double best = -2;
  for (int k = 0; k < 4; k++) {
    int j = (k + 1) % 4;
    double tx = q.u[j] - q.u[k], ty = q.v[j] - q.v[k], l = std::hypot(tx, ty);
    if (l <= 0) continue;
    double out = (ty * dn[0] - tx * dn[1]) / l;  // outward normal -n = (ty, -tx) / l
    if (out > best) best = out, bottom = k;
  }
  int a = bottom, b = (bottom + 1) % 4;
  int bl = q.u[a] * rt[0] + q.v[a] * rt[1] <= q.u[b] * rt[0] + q.v[b] * rt[1] ? a : b;
  int br = bl == a ? b : a;
  int tl = (bl + 1) % 4 == br ? (bl + 3) % 4 : (bl + 1) % 4;
  int tr = (br + 1) % 4 == bl ? (br + 3) % 4 : (br + 1) % 4;
  names[bl] = "bl", names[br] = "br", names[tl] = "tl", names[tr] = "tr";
}

int acquire(const Image primary[2], const Image other[2], const vs_camera_t cams[2],
            const AcquireParams &p, AcqResult *out, std::string *err)
{
  *out = AcqResult();
  for (int c = 0; c < 2; c++) {
    if (!image_ok(primary[c]) || !image_ok(other[c])) {
      *err = "camera " + std::to_string(c) + ": no image (or smaller than 32x32)";
      return -1;
    }
    if (primary[c].width != other[c].width || primary[c].height != other[c].height) {
      *err = "camera " + std::to_string(c) + ": the two pairs' images differ in size";
      return -1;
    }
  }
  std::vector<AcqQuad> oq[2];
  std::vector<AcqReject> ignored;
  for (int c = 0; c < 2; c++) {
    acq_detect(primary[c], c, p, &out->quads[c], &out->rejected);
    if (other[c].data == primary[c].data) oq[c] = out->quads[c];
    else acq_detect(other[c], c, p, &oq[c], &ignored);
  }
  acq_match(out->quads[0], out->quads[1], cams, p, &out->matches, &out->rejected);
  name_objects(oq, p, out);
  report_unnamed(p, out);
  const int size[2][2] = {{primary[0].width, primary[0].height}, {primary[1].width, primary[1].height}};
  for (const AcqObject &o : out->objects)
    if (!o.name.empty()) emit_corners(*out, o, size, p, &out->corners);
  return 0;
}

int acq_refine_corner(const Image &img, double x, double y, double a1, double a2,
                      const AcquireParams &p, AcqSnap *out, std::string *why)
{
  double ang[2] = {a1, a2}, L = 16, gap = 2 + 2.5 * p.blur_px, cx = x, cy = y;
  EdgeFit f[2];
  EdgeParams ep;
  ep.length_px = L;
  ep.blur_px = p.blur_px;
  ep.min_contrast = p.min_contrast;
  ep.max_turn_rad = 0.3;
  for (int it = 0; it < 4; it++) {
    for (int k = 0; k < 2; k++) {
      double ux = std::cos(ang[k]), uy = std::sin(ang[k]);
      f[k] = edge_fit(img, ep, cx + (gap + 0.5 * L) * ux, cy + (gap + 0.5 * L) * uy, ang[k], 0,
                      it == 0 ? 4.0 : 2.0);
      if (!f[k].found) {
        *why = "no edge along arm " + std::to_string(k + 1);
        return -1;
      }
    }
    double nx, ny;
    if (!line_intersect(f[0].px, f[0].py, f[0].tx, f[0].ty, f[1].px, f[1].py, f[1].tx, f[1].ty,
                        &nx, &ny)) {
      *why = "the arms are parallel";
      return -1;
    }
    double moved = std::hypot(nx - cx, ny - cy);
    cx = nx, cy = ny;
    for (int k = 0; k < 2; k++) ang[k] = std::atan2(f[k].ty, f[k].tx);
    if (moved < 0.05) break;
  }
  if (std::hypot(cx - x, cy - y) > 8) {
    *why = fmt("the arms meet %.1f px away", std::hypot(cx - x, cy - y));
    return -1;
  }
  double s = std::fabs(f[0].tx * f[1].ty - f[0].ty * f[1].tx);
  if (s < std::sin(15 * kPi / 180)) {
    *why = "the arms are nearly parallel";
    return -1;
  }
  out->u = cx, out->v = cy, out->angle_rad[0] = ang[0], out->angle_rad[1] = ang[1];
  out->sigma_px = std::hypot(f[0].sigma_d_px, f[1].sigma_d_px) / s;
  out->quad = out->corner = -1;
  return 0;
}

int acq_snap(const Image &img, const std::vector<AcqQuad> &quads, double x, double y,
             double radius_px, const AcquireParams &p, AcqSnap *out, std::string *why)
{
  double best = radius_px;
  for (size_t i = 0; i < quads.size(); i++)
    for (int k = 0; k < 4; k++) {
      const AcqQuad &q = quads[i];
      double d = std::hypot(q.u[k] - x, q.v[k] - y);
      if (d > best || q.u[k] < 0 || q.v[k] < 0 || q.u[k] > img.width - 1 || q.v[k] > img.height - 1) continue;
      best = d;
      int n1 = (k + 1) % 4, n2 = (k + 3) % 4;
      out->u = q.u[k], out->v = q.v[k], out->sigma_px = q.sigma_px[k];
      out->angle_rad[0] = std::atan2(q.v[n1] - q.v[k], q.u[n1] - q.u[k]);
      out->angle_rad[1] = std::atan2(q.v[n2] - q.v[k], q.u[n2] - q.u[k]);
      out->quad = (int)i, out->corner = k;
    }
  if (best < radius_px) return 0;
  if (!image_ok(img)) {
    *why = "no image";
    return -1;
  }
  int r = (int)std::ceil(radius_px) + 4;
  cv::Rect box((int)std::lround(x) - r, (int)std::lround(y) - r, 2 * r + 1, 2 * r + 1);
  box &= cv::Rect(0, 0, img.width, img.height);
  if (box.width < 8 || box.height < 8) {
    *why = "too near the image border";
    return -1;
  }
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(as_mat(img)(box), pts, 8, 0.05, 3, cv::noArray(), 5, false);
  std::string last = "no corner within " + fmt("%.0f px", radius_px);
  for (const cv::Point2f &pt : pts) {
    double cx = pt.x + box.x, cy = pt.y + box.y, a1, a2;
    if (std::hypot(cx - x, cy - y) > radius_px) continue;
    if (!local_arms(img, cx, cy, &a1, &a2)) {
      last = "no two edge directions at the corner";
      continue;
    }
    if (acq_refine_corner(img, cx, cy, a1, a2, p, out, &last) == 0 &&
        std::hypot(out->u - x, out->v - y) <= radius_px + 2)
      return 0;
  }
  *why = last;
  return -1;
}

int acq_epipolar_distance(const vs_camera_t cams[2], double u0, double v0, double u1, double v1,
                          double *d_px)
{
  Epi e;
  epi_init(&e, cams);
  return epi_dist(e, u0, v0, u1, v1, d_px);
}

int acq_epipolar_curve(const vs_camera_t cams[2], int to, double u, double v, int n, double *uv)
{
  const vs_camera_t &from = cams[1 - to], &dst = cams[to];
  double x[2];
  if (n < 2 || vs_camera_pixel_to_point(x, &from, u, v) != 0) return 0;
  double ray[3];
  for (int i = 0; i < 3; i++) ray[i] = from.R[i] * x[0] + from.R[3 + i] * x[1] + from.R[6 + i];
  int m = 0;
  for (int k = 0; k < n; k++) {
    double depth = 100.0 * std::pow(100.0, (double)k / (n - 1)), P[3], p[2];
    for (int i = 0; i < 3; i++) P[i] = from.c[i] + depth * ray[i];
    if (vs_project_point(p, nullptr, &dst, P) != 0) continue;
    if (vs_camera_point_to_pixel(&uv[2 * m], &uv[2 * m + 1], &dst, p) != 0) continue;
    m++;
  }
  return m;
}

}  // namespace trk
