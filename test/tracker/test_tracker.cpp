// Check runner for the tracker (tracker/): edge and line accuracy, corner accuracy and lock at
// speed, occlusion, setpoints (Figure 6) and line2, frame checks (garbage frames), commands,
// configuration, image-folder source (with a frames file); never lost: fast motion, no predictor, missing frames, a
// corner leaving the image, epipolar re-acquisition, derived features over a lost corner, wrong
// candidates rejected, a hidden line segment. Rendered images with exact truth (render/).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "he/camera_cfg.h"
#include "crb.h"
#include "he/validate.h"
#include "scene.h"
#include "trk_config.h"
#include "trk_source.h"
#include "trk_track.h"

#include "check_main.h"  // after the C++ headers: check.h defines a macro fail()

namespace {

const double kPi = 3.14159265358979323846;

// A tracker with corner `name` of rectangle r (corner index k: 0 tl, 1 tr, 2 br, 3 bl) placed in
// camera 0 only, off by (ex, ey) px and rotated by ea rad from the truth.
int place_corner(trk::Tracker *t, const std::string &name, const Rect &r, int k, double ex,
                 double ey, double ea)
{
  double xy[8], a1, a2;
  r.corners(xy);
  corner_arms(xy, k, &a1, &a2);
  std::string err;
  int rc = t->init_corner(name, 0, xy[2 * k] + ex, xy[2 * k + 1] + ey, a1 + ea, a2 - ea, &err);
  ck_assert_msg(rc == 0, "init_corner: %s", err.c_str());
  int i = t->find(name);
  t->get(i)->in_cam[1] = false;
  return i;
}

void track(trk::Tracker *t, const Scene &s)
{
  trk::Image im[2] = {s.view(), s.view()};
  t->process(im);
}

double corner_err(const trk::Tracker &t, int i, const Rect &r, int k)
{
  double xy[8];
  r.corners(xy);
  const trk::CamState &c = t.get(i)->cam[0];
  return std::hypot(c.x - xy[2 * k], c.y - xy[2 * k + 1]);
}

// RMS corner error over 40 random rectangles x 4 corners, contrast 60, noise sigma (the scene
// blurred by blur px and tracked with edge params ep when given); the Cramér–Rao bound of the
// same corners (crb.h) in *crb and every corner (x, y; 0, 0 when lost) in xy[320] when not
// null.
double corner_rms(double sigma, double *maxe, int *lost, double *crb = nullptr,
                  double *xy_out = nullptr, const trk::EdgeParams *ep = nullptr, double blur = 0)
{
  Scene sc;
  sc.noise = sigma;
  sc.rng = 12345;
  sc.blur = blur;
  uint64_t r = 99;
  double se = 0, sb = 0;
  int n = 0;
  trk::TrackParams tp;
  if (ep) tp.edge = *ep;
  CrbSegment g;
  g.length_px = tp.edge.length_px, g.gap_px = tp.corner_gap_px, g.search_px = tp.edge.search_px;
  *maxe = 0;
  *lost = 0;
  for (int trial = 0; trial < 40; trial++) {
    Rect R{320 + 12 * hr_randn(&r), 240 + 9 * hr_randn(&r), 90 + hr_randn(&r),
           94 + hr_randn(&r), 0.6 * hr_randn(&r)};
    sc.draw(R);
    trk::Tracker t(tp);
    for (int k = 0; k < 4; k++)
      place_corner(&t, "c" + std::to_string(k), R, k, 1.5 * hr_randn(&r), 1.5 * hr_randn(&r),
                   0.03 * hr_randn(&r));
    for (int it = 0; it < 3; it++) track(&t, sc);  // converge from the offset placement
    for (int k = 0; k < 4; k++) {
      const trk::CamState &c = t.get(k)->cam[0];
      bool ok = c.status != trk::ST_LOST;
      if (xy_out) xy_out[8 * trial + 2 * k] = ok ? c.x : 0, xy_out[8 * trial + 2 * k + 1] = ok ? c.y : 0;
      if (!ok) {
        (*lost)++;
        continue;
      }
      double xy[8], a1, a2;
      R.corners(xy);
      corner_arms(xy, k, &a1, &a2);
      sb += crb_corner_mse(xy[2 * k], xy[2 * k + 1], a1, a2, sc.bg, sc.fg, sigma, g);
      double e = corner_err(t, k, R, k);
      se += e * e;
      n++;
      *maxe = std::max(*maxe, e);
    }
  }
  if (crb) *crb = n ? std::sqrt(sb / n) : 0;
  return n ? std::sqrt(se / n) : 1e9;
}

// The pixels' values I = A + (B - A) c of the edge through (px, py) at angle a moved by d
// along its normal, c the exact coverage of its +n side by the renderer (hr_polygon_coverage
// of a large quad), in a w x w buffer.
std::vector<double> edge_pixels(double px, double py, double a, double d, double A, double B, int w)
{
  double ux = std::cos(a), uy = std::sin(a), nx = -uy, ny = ux, L = 4.0 * w;
  double ox = px + d * nx, oy = py + d * ny;
  double q[8] = {ox - L * ux, oy - L * uy, ox + L * ux, oy + L * uy,
                 ox + L * ux + L * nx, oy + L * uy + L * ny, ox - L * ux + L * nx, oy - L * uy + L * ny};
  std::vector<double> cov((size_t)w * w, 0.0);
  ck_assert_int_eq(hr_polygon_coverage(cov.data(), w, w, q, 4), 0);
  for (double &c : cov) c = A + (B - A) * c;
  return cov;
}

// Fisher information of (d, theta, A, B) (4 x 4, row-major) by central differences of the
// rendered pixels over the segment's pixels pix.
void numeric_fisher(double px, double py, double a, double A, double B, double sigma,
                    const std::vector<CrbPixel> &pix, int w, double F[16])
{
  const double h = 1e-6;
  std::vector<double> dp = edge_pixels(px, py, a, h, A, B, w), dm = edge_pixels(px, py, a, -h, A, B, w),
                      tp = edge_pixels(px, py, a + h, 0, A, B, w), tm = edge_pixels(px, py, a - h, 0, A, B, w),
                      c0 = edge_pixels(px, py, a, 0, 0, 1, w);
  std::fill(F, F + 16, 0.0);
  for (const CrbPixel &q : pix) {
    ck_assert(q.x >= 0 && q.x < w && q.y >= 0 && q.y < w);
    size_t i = (size_t)q.y * w + q.x;
    double g[4] = {(dp[i] - dm[i]) / (2 * h), (tp[i] - tm[i]) / (2 * h), 1 - c0[i], c0[i]};
    for (int r = 0; r < 4; r++)
      for (int k = 0; k < 4; k++) F[r * 4 + k] += g[r] * g[k] / (sigma * sigma);
  }
}

// The (d, theta) block of the inverse of the numeric Fisher information: the bound on the
// covariance of the arm's offset and direction at the corner.
void numeric_line_cov(double px, double py, double a, const CrbSegment &g, int w, double C2[4])
{
  double F[16], C[16];
  numeric_fisher(px, py, a, 100, 160, 5.0, crb_segment_pixels(px, py, a, g), w, F);
  ck_assert(crb_invert(F, 4, C));
  C2[0] = C[0], C2[1] = C[1], C2[2] = C[4], C2[3] = C[5];
}

}  // namespace

// corner_rms at noise sigma (what: printed with the figures): never lost, the RMS error at
// most max_rms px and the largest at most max_err px.
static void check_corner_accuracy(double sigma, const char *what, double max_rms, double max_err)
{
  double maxe;
  int lost;
  double rms = corner_rms(sigma, &maxe, &lost);
  printf("%s: rms %.4f max %.4f px\n", what, rms, maxe);
  ck_assert_int_eq(lost, 0);
  ck_assert_msg(rms <= max_rms && maxe <= max_err, "rms %.4f max %.4f", rms, maxe);
}

START_TEST(test_edge__corner_accuracy_zero_noise)
{
  check_corner_accuracy(0.0, "corner sigma 0", 0.05, 0.05);
}
END_TEST

START_TEST(test_edge__corner_accuracy_noise5)
{
  check_corner_accuracy(5.0, "corner sigma 5 contrast 60", 0.1, INFINITY);  // the RMS only
}
END_TEST

// The pixel refinement (unblurred images) against the area rule alone: the same corners within
// the noise, both exact without noise; with blurred images (blur_px > 0) the refinement is off
// and the corners are the area rule's, bit for bit.
START_TEST(test_edge__pixel_fit_matches_area_rule)
{
  trk::EdgeParams on, off;
  off.pixel_fit = false;
  for (double sigma : {0.0, 2.0}) {
    double xa[320], xb[320], maxe;
    int lost_a, lost_b;
    double rms_a = corner_rms(sigma, &maxe, &lost_a, nullptr, xa, &on);
    double rms_b = corner_rms(sigma, &maxe, &lost_b, nullptr, xb, &off);
    ck_assert_int_eq(lost_a, 0);
    ck_assert_int_eq(lost_b, 0);
    double dmax = 0;
    for (int i = 0; i < 160; i++) dmax = std::max(dmax, std::hypot(xa[2 * i] - xb[2 * i], xa[2 * i + 1] - xb[2 * i + 1]));
    printf("sigma %g: rms pixel fit %.4f, area rule %.4f, largest difference %.4f px\n", sigma,
           rms_a, rms_b, dmax);
    ck_assert_msg(dmax <= (sigma == 0 ? 0.01 : 0.12), "corners %.4f px apart", dmax);
    if (sigma == 0) ck_assert(rms_a <= 0.01 && rms_b <= 0.01);
  }
  on.blur_px = off.blur_px = 1.0;
  double xa[320], xb[320], maxe;
  int lost_a, lost_b;
  corner_rms(2.0, &maxe, &lost_a, nullptr, xa, &on, 1.0);
  corner_rms(2.0, &maxe, &lost_b, nullptr, xb, &off, 1.0);
  ck_assert_int_eq(lost_a, 0);
  ck_assert_int_eq(lost_b, 0);
  ck_assert(std::memcmp(xa, xb, sizeof xa) == 0);
}
END_TEST

// At noise 5 the corners' RMS error is within 1.2 times the Cramér–Rao bound of their
// segments' pixels (crb.h): the estimator is near the physical limit of its pixels.
START_TEST(test_edge__corner_rms_near_cramer_rao_bound)
{
  double maxe, crb;
  int lost;
  double rms = corner_rms(5.0, &maxe, &lost, &crb);
  printf("corner sigma 5: rms %.4f px, Cramér–Rao bound %.4f px, ratio %.3f\n", rms, crb, rms / crb);
  ck_assert_int_eq(lost, 0);
  ck_assert(crb > 0.03 && crb < 0.1);  // sigma / contrast / sqrt(rows) in size
  ck_assert_msg(rms <= 1.2 * crb, "rms %.4f > 1.2 x bound %.4f", rms, crb);
}
END_TEST

// The bound's Fisher information (chords and coverages, crb.h) against central differences of
// the renderer's exact coverage over the same pixels, on edges at several angles and sub-pixel
// positions; the corner's bound against the intersection's numeric Jacobian applied to the two
// arms' numeric covariances.
START_TEST(test_crb__fisher_matches_numeric)
{
  const int w = 96;
  CrbSegment g;
  const double cases[][4] = {{48.3, 47.6, 0.0, 1.5708}, {47.81, 48.27, 0.3, 1.9},
                             {48.5, 48.5, 0.7854, 2.3562}, {48.13, 47.92, 1.2, -0.45},
                             {47.66, 48.41, 2.0, 3.3}, {48.02, 48.77, -1.0, 0.62}};
  for (const auto &c : cases) {
    double px = c[0], py = c[1];
    for (int k = 0; k < 2; k++) {
      double a = c[2 + k], Fa[16], Fn[16];
      std::vector<CrbPixel> pix = crb_segment_pixels(px, py, a, g);
      crb_edge_fisher(px, py, a, 100, 160, 5.0, pix, Fa);
      numeric_fisher(px, py, a, 100, 160, 5.0, pix, w, Fn);
      for (int i = 0; i < 16; i++) {
        double scale = std::sqrt(std::fabs(Fn[(i / 4) * 5] * Fn[(i % 4) * 5]));
        ck_assert_msg(std::fabs(Fa[i] - Fn[i]) <= 1e-5 * scale, "case (%g, %g, %g): F[%d] %.9g vs %.9g",
                      px, py, a, i, Fa[i], Fn[i]);
      }
    }
    // corner: (x, y) as a function of (d1, theta1, d2, theta2), numeric Jacobian
    double a1 = c[2], a2 = c[3], C1[4], C2[4];
    numeric_line_cov(px, py, a1, g, w, C1);
    numeric_line_cov(px, py, a2, g, w, C2);
    auto corner = [&](const double q[4], double *x, double *y) {
      double t1x = std::cos(a1 + q[1]), t1y = std::sin(a1 + q[1]);
      double t2x = std::cos(a2 + q[3]), t2y = std::sin(a2 + q[3]);
      ck_assert(trk::line_intersect(px - q[0] * t1y, py + q[0] * t1x, t1x, t1y, px - q[2] * t2y,
                                    py + q[2] * t2x, t2x, t2y, x, y));
    };
    double J[2][4];
    for (int j = 0; j < 4; j++) {
      double qp[4] = {0, 0, 0, 0}, qm[4] = {0, 0, 0, 0}, xp, yp, xm, ym;
      qp[j] = 1e-6, qm[j] = -1e-6;
      corner(qp, &xp, &yp);
      corner(qm, &xm, &ym);
      J[0][j] = (xp - xm) / 2e-6, J[1][j] = (yp - ym) / 2e-6;
    }
    double trace = 0;
    for (int r = 0; r < 2; r++)  // J blockdiag(C1, C2) J^T, diagonal
      for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
          trace += J[r][i] * C1[2 * i + j] * J[r][j] + J[r][2 + i] * C2[2 * i + j] * J[r][2 + j];
    double mse = crb_corner_mse(px, py, a1, a2, 100, 160, std::sqrt(25.0 - 1.0 / 12.0), g);
    ck_assert_msg(std::fabs(mse - trace) <= 1e-4 * trace, "corner (%g, %g): %.9g vs numeric %.9g",
                  px, py, mse, trace);
  }
}
END_TEST

// A long line feature on straight edges at many angles: angle and offset against the truth.
START_TEST(test_edge__line_angle_and_offset)
{
  for (int noisy = 0; noisy < 2; noisy++) {
    Scene sc;
    sc.noise = noisy ? 5.0 : 0.0;
    sc.rng = 777;
    double se_ang = 0, max_ang = 0, max_off = 0;
    int n = 0;
    for (int a = 0; a < 36; a++) {
      double th = a * kPi / 36 + 0.0137;  // edge direction
      double tx = std::cos(th), ty = std::sin(th), nx = -ty, ny = tx;
      double ox = 320.3, oy = 240.7;      // a point on the edge
      // the half plane on the +n side, as a big quadrilateral
      double q[8] = {ox - 900 * tx, oy - 900 * ty, ox + 900 * tx, oy + 900 * ty,
                     ox + 900 * tx + 900 * nx, oy + 900 * ty + 900 * ny,
                     ox - 900 * tx + 900 * nx, oy - 900 * ty + 900 * ny};
      sc.begin();
      sc.poly(q, 4, sc.fg);
      sc.finish();
      trk::Tracker t;
      std::string err;
      ck_assert(t.init_line("l", 0, ox - 30 * tx + 1.2 * nx, oy - 30 * ty + 1.2 * ny,
                            ox + 30 * tx + 1.2 * nx, oy + 30 * ty + 1.2 * ny, &err) == 0);
      t.get(0)->in_cam[1] = false;
      track(&t, sc);
      track(&t, sc);
      const trk::CamState &c = t.get(0)->cam[0];
      ck_assert_msg(c.status != trk::ST_LOST, "line at %.1f deg lost", th * 180 / kPi);
      double ang = std::fabs(std::asin(c.tx * ty - c.ty * tx)) * 180 / kPi;
      double off = std::fabs((c.x - ox) * nx + (c.y - oy) * ny);
      se_ang += ang * ang;
      n++;
      max_ang = std::max(max_ang, ang);
      max_off = std::max(max_off, off);
      ck_assert(c.tx * tx + c.ty * ty > 0.99);   // direction kept as placed
      // polarity: the bright side is +n (n = t rotated +90°)
      ck_assert_int_eq(c.pol[0], 1);
    }
    double rms_ang = std::sqrt(se_ang / n);
    printf("line sigma %g: angle rms %.4f max %.4f deg, offset max %.4f px\n", sc.noise, rms_ang,
           max_ang, max_off);
    if (!noisy) ck_assert_msg(max_ang <= 0.1 && max_off <= 0.05, "%.4f deg %.4f px", max_ang, max_off);
    else ck_assert_msg(rms_ang <= 0.1 && max_off <= 0.15, "%.4f deg %.4f px", rms_ang, max_off);
  }
}
END_TEST

// The corner tl of a rectangle moving on a circle at `speed` px/frame (reached after ramp
// frames). Returns the number of frames lost; *maxe = largest error while not lost.
static int run_motion(double speed, int ramp, bool predictor, int frames, double *maxe)
{
  Scene sc;
  trk::TrackParams p;
  p.predictor = predictor;
  trk::Tracker t(p);
  CirclePath path(sc, 120);
  int i = place_corner(&t, "tl", path.r, 0, 0.7, -0.6, 0.02);
  track(&t, sc);
  int lost = 0;
  *maxe = 0;
  for (int f = 1; f <= frames; f++) {
    const Rect &r = path.step(sc, f, speed, ramp);
    track(&t, sc);
    if (t.get(i)->cam[0].status == trk::ST_LOST) {
      lost++;
      continue;
    }
    *maxe = std::max(*maxe, corner_err(t, i, r, 0));
  }
  return lost;
}

START_TEST(test_corner__lock_200pxps_without_predictor)
{
  double maxe;
  int lost = run_motion(10.0, 0, false, 40, &maxe);  // 200 px/s at 20 Hz, from the first frame
  printf("200 px/s no predictor: lost %d max err %.4f\n", lost, maxe);
  ck_assert_int_eq(lost, 0);
  ck_assert_msg(maxe < 0.1, "max err %.4f", maxe);
}
END_TEST

START_TEST(test_corner__lock_400pxps_with_predictor)
{
  double maxe;
  int lost = run_motion(20.0, 10, true, 50, &maxe);
  printf("400 px/s predictor: lost %d max err %.4f\n", lost, maxe);
  ck_assert_int_eq(lost, 0);
  ck_assert_msg(maxe < 0.1, "max err %.4f", maxe);
  // without the predictor the same motion is beyond the +-10 px search: lost, never wrong
  lost = run_motion(20.0, 10, false, 50, &maxe);
  printf("400 px/s no predictor: lost %d max err while tracked %.4f\n", lost, maxe);
  ck_assert(lost > 0);
  ck_assert_msg(maxe < 0.5, "a wrong position was reported: %.4f px off", maxe);
}
END_TEST

START_TEST(test_corner__occlusion_lost_then_reacquired)
{
  Scene sc = Scene::noisy(2.0);
  trk::Tracker t;
  Rect r{300, 250, 90, 94, 0.15};
  double xy[8];
  int i = -1, lost_during = 0, ok_after = -1;
  for (int f = 0; f < 32; f++) {
    r.cx = 300 + 0.8 * f;  // slow drift
    r.corners(xy);
    sc.begin();
    sc.rect(r);
    if (f >= 10 && f < 20) {  // a grey block over the corner tl
      double ox = xy[0], oy = xy[1];
      double occ[8] = {ox - 40, oy - 40, ox + 40, oy - 40, ox + 40, oy + 40, ox - 40, oy + 40};
      sc.poly(occ, 4, 128);
    }
    sc.finish();
    if (f == 0) i = place_corner(&t, "tl", r, 0, 1.0, 1.0, 0.0);
    track(&t, sc);
    const trk::CamState &c = t.get(i)->cam[0];
    double e = corner_err(t, i, r, 0);
    if (c.status != trk::ST_LOST)
      ck_assert_msg(e < 0.5, "frame %d: status %d but %.3f px off",
                    f, c.status, e);
    if (f >= 10 && f < 20) lost_during += c.status == trk::ST_LOST;
    if (f < 10) ck_assert_int_eq(c.status, trk::ST_OK);
    if (f >= 20 && ok_after < 0 && c.status == trk::ST_OK) ok_after = f;
  }
  printf("occlusion: lost %d of 10 occluded frames, re-acquired at frame %d\n", lost_during, ok_after);
  ck_assert_int_eq(lost_during, 10);
  ck_assert_msg(ok_after >= 20 && ok_after <= 22, "re-acquired at %d", ok_after);
  ck_assert_int_eq(t.get(i)->cam[0].status, trk::ST_OK);
}
END_TEST

// Part of an arm hidden (a background-grey block over its far end): weak, still accurate;
// ok again when it is uncovered.
START_TEST(test_corner__partly_hidden_is_weak)
{
  Scene sc;
  trk::Tracker t;
  Rect r{300, 250, 90, 94, 0.0};
  double xy[8];
  r.corners(xy);
  int i = place_corner(&t, "tl", r, 0, 0.5, 0.5, 0.0);
  for (int f = 0; f < 6; f++) {
    bool hide = f >= 2 && f < 4;
    sc.begin();
    sc.rect(r);
    if (hide) {  // covers the top edge from 14 px right of the corner on
      double occ[8] = {xy[0] + 14, xy[1] - 20, xy[0] + 60, xy[1] - 20, xy[0] + 60, xy[1] + 3,
                       xy[0] + 14, xy[1] + 3};
      sc.poly(occ, 4, sc.bg);
    }
    sc.finish();
    track(&t, sc);
    const trk::CamState &c = t.get(i)->cam[0];
    ck_assert_msg(c.status == (hide ? trk::ST_WEAK : trk::ST_OK), "frame %d status %d", f, c.status);
    ck_assert_msg(corner_err(t, i, r, 0) < 0.1, "frame %d: %.3f px off", f, corner_err(t, i, r, 0));
    ck_assert(std::isfinite(c.sigma) && c.sigma > 0 && c.sigma < 0.5);
  }
  handeye_features_t msg;
  handeye_feature_t st[trk::kMaxFeatures];
  t.fill(&msg, st);
  ck_assert(st[0].status[0] == HANDEYE_FEATURE_T_STATUS_OK);
}
END_TEST

// Figure 6 on tracked corners: s = c1 + d2 (c2 - c1) + d1 p, p = (c2 - c1) rotated +90°.
START_TEST(test_setpoint__figure6_formula)
{
  Scene sc;
  Rect r{320, 240, 90, 94, 0.1};
  sc.draw(r);
  trk::Tracker t;
  int c1 = place_corner(&t, "target.tl", r, 0, 0.5, 0.5, 0);
  int c2 = place_corner(&t, "target.tr", r, 1, -0.5, 0.5, 0);
  std::string err;
  int sp = t.add("target.sp", trk::KIND_SETPOINT, &err);
  t.get(sp)->ref[0] = "target.tl";
  t.get(sp)->ref[1] = "target.tr";
  t.get(sp)->in_cam[1] = false;
  int l2 = t.add("target.diag", trk::KIND_LINE2, &err);
  t.get(l2)->ref[0] = "target.tl";
  t.get(l2)->ref[1] = "target.sp";
  t.get(l2)->in_cam[1] = false;
  ck_assert(t.resolve(&err) == 0);
  const double ds[][2] = {{0, 0}, {0, 1}, {1, 0}, {-0.5, 1}, {0.25, 0.5}, {-1, -0.3}};
  for (const auto &d : ds) {
    handeye_tracker_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.command = HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT;
    cmd.name = (char *)"target.sp";
    cmd.camera = -1;
    cmd.d1 = d[0];
    cmd.d2 = d[1];
    std::string what;
    ck_assert_msg(trk::apply_command(&t, cmd, &what, &err) == 0, "%s", err.c_str());
    track(&t, sc);
    const trk::CamState &a = t.get(c1)->cam[0], &b = t.get(c2)->cam[0], &s = t.get(sp)->cam[0];
    ck_assert(a.status == trk::ST_OK && b.status == trk::ST_OK && s.status == trk::ST_OK);
    double ex = b.x - a.x, ey = b.y - a.y, px = -ey, py = ex;
    ck_assert(std::fabs(s.x - (a.x + d[1] * ex + d[0] * px)) < 1e-12);
    ck_assert(std::fabs(s.y - (a.y + d[1] * ey + d[0] * py)) < 1e-12);
    // and against the true corners (tracking error only)
    double xy[8];
    r.corners(xy);
    double tex = xy[2] - xy[0], tey = xy[3] - xy[1];
    double txs = xy[0] + d[1] * tex - d[0] * tey, tys = xy[1] + d[1] * tey + d[0] * tex;
    ck_assert(std::hypot(s.x - txs, s.y - tys) < 0.1);
    // the published message
    handeye_features_t msg;
    handeye_feature_t st[trk::kMaxFeatures];
    t.fill(&msg, st);
    ck_assert_int_eq(msg.nfeatures, 4);
    ck_assert_str_eq(st[sp].name, "target.sp");
    ck_assert(st[sp].kind == HANDEYE_FEATURE_T_KIND_POINT && st[sp].status[0] == HANDEYE_FEATURE_T_STATUS_OK);
    ck_assert(st[sp].status[1] == HANDEYE_FEATURE_T_STATUS_LOST && st[sp].u_px[1] == 0.0);
    ck_assert(st[sp].u_px[0] == s.x && st[sp].v_px[0] == s.y && st[sp].sigma_px[0] > 0);
    // the line through target.tl and the setpoint: both on it, unit normal at theta + pi/2
    const handeye_feature_t &L = st[l2];
    if (d[0] == 0 && d[1] == 0) {
      ck_assert(L.status[0] == HANDEYE_FEATURE_T_STATUS_LOST);  // the points coincide
      continue;
    }
    ck_assert(L.kind == HANDEYE_FEATURE_T_KIND_LINE && L.status[0] == HANDEYE_FEATURE_T_STATUS_OK);
    ck_assert(std::fabs(std::hypot(L.nx[0], L.ny[0]) - 1) < 1e-12);
    ck_assert(std::fabs(L.nx[0] * a.x + L.ny[0] * a.y - L.d_px[0]) < 1e-9);
    ck_assert(std::fabs(L.nx[0] * s.x + L.ny[0] * s.y - L.d_px[0]) < 1e-9);
    double th = std::atan2(s.y - a.y, s.x - a.x);
    ck_assert(std::fabs(L.nx[0] - std::cos(th + kPi / 2)) < 1e-9 &&
              std::fabs(L.ny[0] - std::sin(th + kPi / 2)) < 1e-9);
  }
  // the sign of p: for tl -> tr (pointing right), d1 = 1 lies one disk width below tl (+v)
  handeye_tracker_command_t cmd;
  memset(&cmd, 0, sizeof cmd);
  cmd.command = HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT;
  cmd.name = (char *)"target.sp";
  cmd.d1 = 1;
  std::string what;
  trk::apply_command(&t, cmd, &what, &err);
  track(&t, sc);
  ck_assert(t.get(sp)->cam[0].y > t.get(c1)->cam[0].y + 80);
  // a lost corner makes the setpoint lost
  std::string e2;
  ck_assert(t.remove("target.tr", 0, &e2) == 0);
  track(&t, sc);
  ck_assert_int_eq(t.get(sp)->cam[0].status, trk::ST_LOST);
}
END_TEST

START_TEST(test_command__bad_commands_rejected)
{
  trk::Tracker t;
  std::string err, what;
  handeye_tracker_command_t cmd;
  memset(&cmd, 0, sizeof cmd);
  cmd.name = (char *)"x.c";
  cmd.command = HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER;
  cmd.camera = -1;
  ck_assert(trk::apply_command(&t, cmd, &what, &err) < 0);              // camera -1
  cmd.camera = 0;
  cmd.angle_rad[0] = 0.1, cmd.angle_rad[1] = 0.15;
  ck_assert(trk::apply_command(&t, cmd, &what, &err) < 0);              // arms nearly parallel
  cmd.angle_rad[1] = 1.6;
  ck_assert(trk::apply_command(&t, cmd, &what, &err) == 0);
  cmd.command = HANDEYE_TRACKER_COMMAND_T_CMD_INIT_LINE;
  cmd.x_px[1] = 50;
  ck_assert(trk::apply_command(&t, cmd, &what, &err) < 0);              // x.c is a corner
  ck_assert(err.find("corner") != std::string::npos);
  cmd.command = HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT;
  ck_assert(trk::apply_command(&t, cmd, &what, &err) < 0);              // not a setpoint
  cmd.command = 99;
  ck_assert(trk::apply_command(&t, cmd, &what, &err) < 0);
  cmd.command = HANDEYE_TRACKER_COMMAND_T_CMD_REMOVE;
  cmd.name = (char *)"nope";
  ck_assert(trk::apply_command(&t, cmd, &what, &err) < 0);
  cmd.name = (char *)"x.c";
  cmd.camera = -1;
  ck_assert(trk::apply_command(&t, cmd, &what, &err) == 0);
  ck_assert(!t.get(0)->cam[0].placed);
}
END_TEST

// Garbage frames: wrong size, truncated, all black, all white, wrong format or camera order;
// the decoder refuses truncated payloads. The process counts and skips them (test_tracker_lcm).
START_TEST(test_frames__garbage_rejected)
{
  static uint8_t a[640 * 480], b[640 * 480];
  Scene sc;
  sc.draw(Rect{320, 240, 90, 94, 0.1});
  memcpy(a, sc.img.data(), sizeof a);
  memcpy(b, sc.img.data(), sizeof b);
  handeye_stereo_image_t m;
  memset(&m, 0, sizeof m);
  m.source = (char *)"test";
  for (int k = 0; k < 2; k++) {
    m.images[k].camera = k;
    m.images[k].width = 640, m.images[k].height = 480, m.images[k].stride = 640;
    m.images[k].pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
    m.images[k].size = 640 * 480;
    m.images[k].data = k ? b : a;
  }
  trk::FrameCheck fc;
  trk::Image img[2];
  ck_assert(trk::frame_check_stereo(&fc, &m, img).empty());
  ck_assert(img[1].data == b && img[1].width == 640);
  // wrong size (a consistent 320x240 image)
  m.images[1].width = 320, m.images[1].height = 240, m.images[1].stride = 320;
  m.images[1].size = 320 * 240;
  std::string w = trk::frame_check_stereo(&fc, &m, img);
  ck_assert_msg(w.find("wrong size") != std::string::npos, "%s", w.c_str());
  // truncated: fewer bytes than stride * height
  m.images[1].width = 640, m.images[1].height = 480, m.images[1].stride = 640;
  m.images[1].size = 640 * 480 - 1000;
  w = trk::frame_check_stereo(&fc, &m, img);
  ck_assert_msg(w.find("truncated") != std::string::npos, "%s", w.c_str());
  m.images[1].size = 640 * 480;
  // all black, all white
  memset(b, 0, sizeof b);
  w = trk::frame_check_stereo(&fc, &m, img);
  ck_assert_msg(w.find("blank") != std::string::npos, "%s", w.c_str());
  memset(b, 255, sizeof b);
  w = trk::frame_check_stereo(&fc, &m, img);
  ck_assert_msg(w.find("blank") != std::string::npos, "%s", w.c_str());
  memcpy(b, sc.img.data(), sizeof b);
  m.images[1].pixelformat = 7;
  ck_assert(trk::frame_check_stereo(&fc, &m, img).find("GRAY8") != std::string::npos);
  m.images[1].pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
  m.images[1].camera = 0;
  ck_assert(trk::frame_check_stereo(&fc, &m, img).find("camera") != std::string::npos);
  m.images[1].camera = 1;
  // size locked from the first frame when the config says 0
  trk::FrameCheck any;
  any.width = any.height = 0;
  ck_assert(trk::frame_check_stereo(&any, &m, img).empty());
  ck_assert(any.width == 640 && any.height == 480);
  // the decoder refuses a truncated payload at every length tried
  int len = handeye_stereo_image_t_encoded_size(&m);
  std::string buf((size_t)len, '\0');
  ck_assert_int_eq(handeye_stereo_image_t_encode(&buf[0], 0, len, &m), len);
  handeye_stereo_image_t out;
  char why[256];
  ck_assert_int_eq(he_decode_stereo_image(buf.data(), (size_t)len, &out, why, sizeof why), HE_OK);
  handeye_stereo_image_t_decode_cleanup(&out);
  for (int cut : {0, 7, 20, 100, len / 2, len - 1})
    ck_assert(he_decode_stereo_image(buf.data(), (size_t)cut, &out, why, sizeof why) != HE_OK);
  // and a tracker fed nothing but flat frames reports everything lost, finite zeros
  trk::Tracker t;
  place_corner(&t, "c", Rect{320, 240, 90, 94, 0.1}, 0, 0, 0, 0);
  trk::Image flat[2] = {{b, 640, 480, 640}, {b, 640, 480, 640}};
  memset(b, 0, sizeof b);
  t.process(flat);
  handeye_features_t msg;
  handeye_feature_t st[trk::kMaxFeatures];
  ck_assert_int_eq(t.fill(&msg, st), 1);
  ck_assert(st[0].status[0] == HANDEYE_FEATURE_T_STATUS_LOST && st[0].u_px[0] == 0.0);
}
END_TEST

START_TEST(test_config__default_and_errors)
{
  trk::Config cfg;
  trk::Tracker t;
  std::string err;
  ck_assert_msg(trk::config_load("config/tracker.ini", nullptr, 0, &cfg, &t, &err) == 0, "%s",
                err.c_str());
  const char *names[] = {"target.tl", "target.tr", "target.bl", "target.br", "tool.tl",
                         "tool.tr", "tool.bl", "tool.br", "target.sp", "tool.sp"};
  for (const char *n : names) ck_assert_msg(t.find(n) >= 0, "%s missing", n);
  const trk::Feature *sp = t.get(t.find("tool.sp"));
  ck_assert(sp->kind == trk::KIND_SETPOINT && sp->ref[0] == "tool.bl" && sp->ref[1] == "tool.br");
  ck_assert(sp->iref[0] == t.find("tool.bl"));
  ck_assert(cfg.source == trk::SRC_LCM && cfg.search_px == 10 && cfg.segment_length_px == 20);

  struct { const char *text, *expect; } bad[] = {
      {"[edge]\nsearch_px = 500\n", "tmp.ini:2: [edge] search_px"},
      {"[edge]\nwidth_px = 3\n", "tmp.ini:2: [edge] width_px: unknown key"},
      {"[feature a]\ntype = blob\n", "tmp.ini:2: [feature a] type"},
      {"[feature a]\ntype = corner\ninit0 = 1 2 3\n", "tmp.ini:3: [feature a] init0"},
      {"[feature a]\ntype = corner\ninit0 = 100 100 0 5\n", "[feature a] init0"},
      {"[feature s]\ntype = setpoint\nc1 = a\nc2 = b\n", "tmp.ini:3: [feature s] c1: no feature 'a'"},
      {"[feature a]\ntype = line\ninit0 = 1 1 50 1\n[feature s]\ntype = setpoint\nc1 = a\nc2 = a\n",
       "tmp.ini:6: [feature s] c1: 'a' is a line"},
      {"[feature a]\ntype = corner\n[feature a]\ntype = corner\n", "tmp.ini:4: [feature a] type: given twice"},
      {"[feature a]\ncameras = 0\n", "[feature a] type: missing"},
      {"[bogus]\nx = 1\n", "tmp.ini:2: [bogus] x"},
  };
  const char *path = "build-tmp-test-tracker.ini";
  for (const auto &b : bad) {
    ck_assert(write_text(path, b.text));
    trk::Config c2;
    trk::Tracker t2;
    std::string e;
    ck_assert_msg(trk::config_load(path, nullptr, 0, &c2, &t2, &e) != 0, "accepted: %s", b.text);
    std::string ex = b.expect;
    if (ex.rfind("tmp.ini", 0) == 0) ex = std::string("build-") + ex.substr(0, 3) + "-test-tracker" + ex.substr(3);
    ck_assert_msg(e.find(ex) != std::string::npos, "error '%s' lacks '%s'", e.c_str(), ex.c_str());
  }
  remove(path);
  // an initial position in the file places the corner
  FILE *f = fopen(path, "w");
  fputs("[feature a]\ntype = corner\ncameras = 1\ninit1 = 100.5 200.25 0 90\n", f);
  fclose(f);
  trk::Tracker t3;
  ck_assert(trk::config_load(path, nullptr, 0, &cfg, &t3, &err) == 0);
  remove(path);
  ck_assert(!t3.get(0)->in_cam[0] && t3.get(0)->cam[1].placed && t3.get(0)->cam[1].x == 100.5);
  ck_assert(std::fabs(t3.get(0)->cam[1].ang[1] - kPi / 2) < 1e-12);
}
END_TEST

// [tracker] cameras: relative to the config file's folder, [nominal.cameraN] read (with
// nominal.* overrides), a missing file or camera an error naming it, "" = no epipolar search.
START_TEST(test_config__cameras_file)
{
  namespace fs = std::filesystem;
  trk::Config cfg;
  trk::Tracker t;
  std::string err;
  ck_assert_msg(trk::config_load("config/tracker.ini", nullptr, 0, &cfg, &t, &err) == 0, "%s",
                err.c_str());
  ck_assert(t.has_cameras());
  ck_assert_str_eq(cfg.cameras_path, "config/cameras.ini");
  ck_assert(cfg.max_jump_px == 100 && cfg.predict_hold_s == 1 && cfg.epipolar_band_px == 40 &&
            cfg.predicted_sigma_px == 1 && cfg.predictor);
  std::string dir = "build-tmp-test-tracker-cams";
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file("config/cameras.ini", dir + "/cams.ini");
  FILE *f = fopen((dir + "/trk.ini").c_str(), "w");
  fputs("[tracker]\ncameras = cams.ini\n[track]\nmax_jump_px = 50\n", f);
  fclose(f);
  const char *ov[] = {"nominal.camera1.fx_px=800"};
  trk::Config c2;
  trk::Tracker t2;
  ck_assert_msg(trk::config_load((dir + "/trk.ini").c_str(), ov, 1, &c2, &t2, &err) == 0, "%s",
                err.c_str());
  ck_assert(t2.has_cameras() && c2.cameras_path == dir + "/cams.ini");
  ck_assert(t2.params().max_jump_px == 50);
  const char *bad_ov[] = {"nominal.camera2.fx_px=800"};
  trk::Config c3;
  trk::Tracker t3;
  ck_assert(trk::config_load((dir + "/trk.ini").c_str(), bad_ov, 1, &c3, &t3, &err) != 0);
  ck_assert_msg(err.find("nominal.camera2") != std::string::npos, "%s", err.c_str());
  fs::remove(dir + "/cams.ini");
  trk::Config c4;
  trk::Tracker t4;
  ck_assert(trk::config_load((dir + "/trk.ini").c_str(), nullptr, 0, &c4, &t4, &err) != 0);
  ck_assert_msg(err.find("cams.ini") != std::string::npos && err.find("[tracker] cameras") !=
                std::string::npos, "%s", err.c_str());
  f = fopen((dir + "/trk.ini").c_str(), "w");
  fputs("[tracker]\ncameras =\n", f);
  fclose(f);
  trk::Config c5;
  trk::Tracker t5;
  ck_assert(trk::config_load((dir + "/trk.ini").c_str(), nullptr, 0, &c5, &t5, &err) == 0);
  ck_assert(!t5.has_cameras());
  fs::remove_all(dir);
}
END_TEST

// Frame f of the recorded-footage tests: the rectangle moved by (dx, dy) px per frame from
// (300, 240), drawn into sc; the returned image shares sc's pixels.
static cv::Mat footage_frame(Scene &sc, int f, double dx, double dy)
{
  Rect r{300 + dx * f, 240 + dy * f, 90, 94, 0.1};
  sc.draw(r);
  return cv::Mat(480, 640, CV_8UC1, sc.img.data());
}

// dir cleared, then frames 0..n-1 of the footage (footage_frame, 3 px per frame along x) as
// PNGs named name_fmt % frame in each of dir's folders.
static void write_footage(const std::string &dir, std::initializer_list<const char *> folders,
                          const char *name_fmt, int n)
{
  std::filesystem::remove_all(dir);
  for (const char *folder : folders) std::filesystem::create_directories(dir + folder);
  Scene sc;
  for (int f = 0; f < n; f++) {
    cv::Mat m = footage_frame(sc, f, 3, 0);
    char name[64];
    snprintf(name, sizeof name, name_fmt, f);
    for (const char *folder : folders) ck_assert(cv::imwrite(dir + folder + name, m));
  }
}

// Opens vs on the video source (v0, v1): first with v1 = missing, refused with an error that
// contains want_err, then with v1, opened.
static void open_video(trk::VideoSource *vs, const std::string &v0, const std::string &v1,
                       const std::string &missing, const char *want_err)
{
  trk::Config cfg;
  cfg.source = trk::SRC_VIDEO;
  snprintf(cfg.video0, sizeof cfg.video0, "%s", v0.c_str());
  snprintf(cfg.video1, sizeof cfg.video1, "%s", missing.c_str());
  std::string err;
  ck_assert_msg(vs->open(cfg, &err) != 0 && err.find(want_err) != std::string::npos, "%s", err.c_str());
  snprintf(cfg.video1, sizeof cfg.video1, "%s", v1.c_str());
  ck_assert_msg(vs->open(cfg, &err) == 0, "%s", err.c_str());
}

// Recorded footage: two folders of PNGs through the video source into the tracker.
START_TEST(test_source__image_folders)
{
  std::string dir = "build-tmp-test-tracker-frames";
  write_footage(dir, {"/cam0", "/cam1"}, "/f%03d.png", 6);
  Scene sc;   // camera 1's frame 3 of the wrong size
  cv::Mat m3 = footage_frame(sc, 3, 3, 0);
  ck_assert(cv::imwrite(dir + "/cam1/f003.png", m3(cv::Rect(0, 0, 320, 240))));
  trk::VideoSource vs;
  open_video(&vs, dir + "/cam0", dir + "/cam1", dir + "/nope", "does not exist");
  trk::Tracker t;
  Rect r{300, 240, 90, 94, 0.1};   // frame 0 of footage_frame
  int i = place_corner(&t, "tl", r, 0, 0.5, 0.5, 0);
  trk::FrameCheck fc;
  trk::Image img[2];
  int good = 0, bad = 0;
  for (int f = 0; f < 6; f++) {
    std::string why;
    int n = vs.next(&fc, img, &why);
    ck_assert(n != 0);
    if (n < 0) {
      bad++;
      ck_assert_msg(f == 3 && why.find("wrong size") != std::string::npos, "%d: %s", f, why.c_str());
      continue;
    }
    good++;
    t.process(img);
    r.cx = 300 + 3 * f;
    ck_assert_int_eq(t.get(i)->cam[0].status, trk::ST_OK);
    ck_assert(corner_err(t, i, r, 0) < 0.05);
  }
  std::string why;
  ck_assert_int_eq(vs.next(&fc, img, &why), 0);  // end of the recording
  ck_assert(good == 5 && bad == 1);
  std::filesystem::remove_all(dir);
}
END_TEST

// Recorded footage as two video files (FFV1, lossless; read back as colour and converted).
START_TEST(test_source__video_files)
{
  std::string f0 = "build-tmp-test-tracker-cam0.avi", f1 = "build-tmp-test-tracker-cam1.avi";
  cv::VideoWriter w0(f0, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 20, cv::Size(640, 480), false);
  cv::VideoWriter w1(f1, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 20, cv::Size(640, 480), false);
  ck_assert(w0.isOpened() && w1.isOpened());
  Scene sc;
  for (int f = 0; f < 8; f++) {
    cv::Mat m = footage_frame(sc, f, 0, 2.5);
    w0.write(m);
    w1.write(m);
  }
  w0.release();
  w1.release();
  trk::VideoSource vs;
  open_video(&vs, f0, f1, "build-tmp-no-such-video.avi", "build-tmp-no-such-video.avi");
  trk::Tracker t;
  Rect r{300, 240, 90, 94, 0.1};   // frame 0 of footage_frame
  int i = place_corner(&t, "tl", r, 0, -0.7, 0.4, 0.01);
  trk::FrameCheck fc;
  trk::Image img[2];
  std::string why;
  for (int f = 0; f < 8; f++) {
    ck_assert_msg(vs.next(&fc, img, &why) == 1, "frame %d: %s", f, why.c_str());
    t.process(img);
    r.cy = 240 + 2.5 * f;
    ck_assert_int_eq(t.get(i)->cam[0].status, trk::ST_OK);
    ck_assert(corner_err(t, i, r, 0) < 0.05);
  }
  ck_assert_int_eq(vs.next(&fc, img, &why), 0);
  ck_assert_int_eq(vs.seq(), 8);
  remove(f0.c_str());
  remove(f1.c_str());
}
END_TEST

// Footage from `tools/handeye record-video`: the folders' parent holds frames.txt, whose seq and
// capture time each pair carries; bad lines are errors naming file:line; without the file the
// pairs are numbered from 1.
START_TEST(test_source__frames_file)
{
  namespace fs = std::filesystem;
  std::string dir = "build-tmp-test-tracker-timed";
  write_footage(dir, {"/rec/cam0", "/rec/cam1", "/other/cam1"}, "/%06d.png", 4);
  auto write = [&](const std::string &text) {
    FILE *f = fopen((dir + "/rec/frames.txt").c_str(), "w");
    ck_assert(f);
    fputs(text.c_str(), f);
    fclose(f);
  };
  trk::Config cfg;
  cfg.source = trk::SRC_VIDEO;
  snprintf(cfg.video0, sizeof cfg.video0, "%s/rec/cam0", dir.c_str());
  snprintf(cfg.video1, sizeof cfg.video1, "%s/rec/cam1/", dir.c_str());
  trk::VideoSource vs;
  trk::FrameCheck fc;
  trk::Image img[2];
  std::string err, why;
  // no frames file: numbered from 1
  ck_assert_msg(vs.open(cfg, &err) == 0, "%s", err.c_str());
  ck_assert(!vs.timed());
  for (int f = 1; f <= 4; f++) {
    ck_assert_int_eq(vs.next(&fc, img, &why), 1);
    ck_assert_int_eq(vs.seq(), f);
  }
  ck_assert_int_eq(vs.next(&fc, img, &why), 0);
  ck_assert_int_eq(vs.frames(), 4);
  // the recorded seqs (a gap) and capture times
  const int64_t t0 = 1700000000000000LL;
  write("# seq utime\n\n35 1700000000000000\n36 1700000000050000  # a comment\r\n"
        "38 1700000000150000\n39\t1700000000200000\n");
  ck_assert_msg(vs.open(cfg, &err) == 0, "%s", err.c_str());
  ck_assert(vs.timed());
  ck_assert(vs.times_path().size() > 15 &&
            vs.times_path().compare(vs.times_path().size() - 15, 15, "/rec/frames.txt") == 0);
  trk::Tracker t;
  Rect r{300, 240, 90, 94, 0.1};   // frame 0 of footage_frame
  int i = place_corner(&t, "tl", r, 0, 0.5, 0.5, 0);
  const int64_t seqs[] = {35, 36, 38, 39}, dts[] = {0, 50000, 150000, 200000};
  for (int f = 0; f < 4; f++) {
    ck_assert_int_eq(vs.next(&fc, img, &why), 1);
    ck_assert_int_eq(vs.seq(), seqs[f]);
    ck_assert(vs.utime() == t0 + dts[f]);
    t.process(img, vs.utime());
    r.cx = 300 + 3 * f;
    ck_assert_int_eq(t.get(i)->cam[0].status, trk::ST_OK);
    ck_assert(corner_err(t, i, r, 0) < 0.05);
  }
  ck_assert_int_eq(vs.next(&fc, img, &why), 0);
  // bad files: file:line and the reason
  const struct { const char *text, *want; } bad[] = {
      {"35 1700000000000000\n36 17x\n", "frames.txt:2: expected 'seq utime'"},
      {"35 1700000000000000\n\n# c\n36\n", "frames.txt:4: expected 'seq utime'"},
      {"35 1700000000000000 7\n", "frames.txt:1: expected 'seq utime'"},
      {"35 1700000000000000\n36 1700000000050000\n36 1700000000100000\n",
       "frames.txt:3: seq 36 does not follow the previous frame's 36"},
      {"35 1700000000000000\n36 1699999999990000\n", "frames.txt:2: utime 1699999999990000 is before"},
      {"-1 1700000000000000\n", "frames.txt:1: seq -1 is negative"},
      {"1 0\n", "frames.txt:1: utime 0 is not a capture time"},
      {"1 99999999999999999999\n", "frames.txt:1: expected 'seq utime'"},
      {"1 1700000000000000\n2 1700000000050000\n3 1700000000100000\n",
       "frames.txt: 3 frames for 4 images in video0"},
  };
  for (const auto &b : bad) {
    write(b.text);
    ck_assert_msg(vs.open(cfg, &err) != 0 && err.find(b.want) != std::string::npos,
                  "'%s': got '%s'", b.text, err.c_str());
  }
  write("1 1700000000000000\n2 1700000000050000\n3 1700000000100000\n4 1700000000150000\n");
  ck_assert_msg(vs.open(cfg, &err) == 0, "%s", err.c_str());
  cfg.loop = true;
  ck_assert_msg(vs.open(cfg, &err) != 0 && err.find("loop = true") != std::string::npos, "%s",
                err.c_str());
  cfg.loop = false;
  snprintf(cfg.video1, sizeof cfg.video1, "%s/other/cam1", dir.c_str());
  ck_assert_msg(vs.open(cfg, &err) != 0 && err.find("same folder") != std::string::npos, "%s",
                err.c_str());
  fs::remove_all(dir);
}
END_TEST

// ---------------------------------------------------------------------------------------------
// Never lost: prediction on time, re-placing, lost search, siblings, epipolar line, derived
// ---------------------------------------------------------------------------------------------

namespace {

const int64_t kT0 = 1700000000000000LL;  // capture time of frame 0, us; frames 50 ms apart

int64_t frame_utime(int f) { return kT0 + (int64_t)f * 50000; }

void track_at(trk::Tracker *t, const Scene &s, int f)
{
  trk::Image im[2] = {s.view(), s.view()};
  t->process(im, frame_utime(f));
}

// The rectangle of EllipsePath at `speed` px/frame from the first frame, noise sigma, its
// corner tl placed once (never re-initialised). Returns the frames it is lost; *wrong = frames
// it is reported (ok or weak) more than 0.5 px from the truth, *maxe the largest error then.
int ellipse_run(double speed, double sigma, bool predictor, int frames, int *wrong, double *maxe)
{
  Scene sc;
  sc.noise = sigma;
  sc.rng = 2024;
  trk::TrackParams p;
  p.predictor = predictor;
  trk::Tracker t(p);
  EllipsePath path;
  int lost = 0, i = -1;
  *wrong = 0;
  *maxe = 0;
  for (int f = 0; f <= frames; f++) {
    if (f > 0) path.advance(speed);
    Rect r = path.at(f);
    sc.draw(r);
    if (f == 0) i = place_corner(&t, "tl", r, 0, 0.6, -0.5, 0.02);
    track_at(&t, sc, f);
    if (t.get(i)->cam[0].status == trk::ST_LOST) {
      lost += f > 0;
      continue;
    }
    double e = corner_err(t, i, r, 0);
    *maxe = std::max(*maxe, e);
    *wrong += e > 0.5;
  }
  return lost;
}

}  // namespace

START_TEST(test_tracker__16px_per_frame_never_lost)
{
  int wrong;
  double maxe;
  int lost = ellipse_run(16.0, 5.0, true, 400, &wrong, &maxe);
  printf("16 px/frame, sigma 5, 400 frames: lost %d, wrong %d, max err %.3f px\n", lost, wrong, maxe);
  ck_assert_int_eq(lost, 0);
  ck_assert_int_eq(wrong, 0);
}
END_TEST

START_TEST(test_tracker__8px_per_frame_without_predictor_never_lost)
{
  int wrong;
  double maxe;
  int lost = ellipse_run(8.0, 5.0, false, 400, &wrong, &maxe);
  printf("8 px/frame, no predictor, sigma 5, 400 frames: lost %d, wrong %d, max err %.3f px\n",
         lost, wrong, maxe);
  ck_assert_int_eq(lost, 0);
  ck_assert_int_eq(wrong, 0);
}
END_TEST

// Frames missing (never processed) at 4 px/frame: the prediction spans the time elapsed.
START_TEST(test_tracker__gaps_tracked_on_first_frame_after)
{
  for (int gap : {2, 4, 8}) {
    Scene sc;
    sc.noise = 2.0;
    sc.rng = 11 + gap;
    trk::Tracker t;
    EllipsePath path;
    int i = -1, f = 0, checked = 0;
    for (int g = 0; g < 5; g++) {
      for (int k = 0; k < 8 + gap + 1; k++, f++) {  // 8 frames tracked, gap missing, 1 after
        if (f > 0) path.advance(4.0);
        if (k >= 8 && k < 8 + gap) continue;
        Rect r = path.at(f);
        sc.draw(r);
        if (f == 0) i = place_corner(&t, "tl", r, 0, 0.5, 0.5, 0.0);
        track_at(&t, sc, f);
        const trk::CamState &c = t.get(i)->cam[0];
        if (f == 0) continue;
        ck_assert_msg(c.status != trk::ST_LOST, "gap %d: lost at frame %d (%s)", gap, f,
                      k == 8 + gap ? "first frame after the gap" : "between gaps");
        ck_assert_msg(corner_err(t, i, r, 0) < 0.5, "gap %d frame %d: %.3f px off", gap, f,
                      corner_err(t, i, r, 0));
        checked += k == 8 + gap;
      }
    }
    ck_assert_int_eq(checked, 5);
  }
}
END_TEST

// The corner tl of a rectangle (rotation rot) moving (dx, dy) px per frame until frame f_stop,
// then at rest, over frames 0..30 at 20 Hz with frames gap_lo..gap_hi missing: never lost,
// within 0.5 px on every frame; with check_v, from frame 2 on its velocity within 4 px/s of
// the true one (px/s of capture time).
static void run_gap(double rot, double dx, double dy, int f_stop, int gap_lo, int gap_hi, bool check_v)
{
  Scene sc = Scene::noisy(2.0);
  trk::Tracker t;
  Rect r{150, 200, 90, 94, rot};
  int i = -1;
  for (int f = 0; f <= 30; f++) {
    int g = std::min(f, f_stop);
    r.cx = 150 + dx * g, r.cy = 200 + dy * g;
    if (f >= gap_lo && f <= gap_hi) continue;
    sc.draw(r);
    if (f == 0) i = place_corner(&t, "tl", r, 0, 0.5, -0.5, 0.0);
    track_at(&t, sc, f);
    const trk::CamState &c = t.get(i)->cam[0];
    ck_assert_msg(c.status != trk::ST_LOST, "frame %d lost", f);
    ck_assert_msg(corner_err(t, i, r, 0) < 0.5, "frame %d: %.3f px off", f, corner_err(t, i, r, 0));
    if (check_v && f >= 2)
      ck_assert_msg(std::fabs(c.vx - 20 * dx) < 4 && std::fabs(c.vy - 20 * dy) < 4,
                    "frame %d: velocity (%.1f, %.1f) px/s, want (%.0f, %.0f)", f, c.vx, c.vy,
                    20 * dx, 20 * dy);
  }
}

// A straight run at 10 px/frame (200 px/s) with 8 frames missing: 90 px between two frames,
// beyond every search window; only a prediction over the time elapsed finds it there. The
// velocity is in px/s of capture time.
START_TEST(test_tracker__prediction_spans_the_time_of_a_gap)
{
  run_gap(0.3, 8.0, 6.0, 30, 11, 18, true);  // 10 px/frame, frames 11..18 missing
}
END_TEST

// The object stops while frames are missing (a controller holding the arm when its frames
// go stale): the prediction over the gap is far off, and the corner is found where it was last
// seen, on the first frame after the gap.
START_TEST(test_tracker__object_stopped_during_a_gap)
{
  run_gap(0.2, 6.0, 4.0, 10, 11, 22, false);  // 7 px/frame, then at rest; frames 11..22 missing
}
END_TEST

// Two plates whose corners touch (the tool's br on the target's tl, as at a touch station of
// the square): tool.br, occluded for a few frames, is re-acquired at its siblings' prediction
// although the target's edges go on through it (no junction test at a strong prediction),
// and never reported away from the truth.
START_TEST(test_tracker__touching_corner_reacquired)
{
  Scene sc = Scene::noisy(2.0);
  sc.bg = 40;
  trk::Tracker t;
  Rect tool{250, 200, 90, 94, 0.0}, target{250 + 90, 200 + 94, 90, 94, 0.0};
  const char *names[4] = {"tool.tl", "tool.tr", "tool.br", "tool.bl"};
  double xy[8];
  tool.corners(xy);
  int idx[4];
  for (int k = 0; k < 4; k++) {
    double a1, a2;
    corner_arms(xy, k, &a1, &a2);
    std::string err;
    ck_assert_int_eq(t.init_corner(names[k], 0, xy[2 * k] + 0.4, xy[2 * k + 1] - 0.3, a1, a2, &err), 0);
    idx[k] = t.find(names[k]);
    t.get(idx[k])->in_cam[1] = false;
  }
  int back = -1;
  for (int f = 0; f < 30; f++) {
    sc.begin();
    double txy[8], oxy[8];
    target.corners(txy);
    tool.corners(oxy);
    sc.poly(txy, 4, 215);
    sc.poly(oxy, 4, 200);
    if (f >= 5 && f < 10) {                     // a dark block over the touching corners
      double occ[8] = {xy[4] - 12, xy[5] - 12, xy[4] + 12, xy[5] - 12, xy[4] + 12, xy[5] + 12,
                       xy[4] - 12, xy[5] + 12};
      sc.poly(occ, 4, 40);
    }
    sc.finish();
    track_at(&t, sc, f);
    const trk::CamState &c = t.get(idx[2])->cam[0];
    if (f >= 10 && c.status != trk::ST_LOST && back < 0) back = f;
    if (c.status != trk::ST_LOST)
      ck_assert_msg(corner_err(t, idx[2], tool, 2) < 0.5, "frame %d: %.3f px off", f,
                    corner_err(t, idx[2], tool, 2));
  }
  printf("touching corner: back at frame %d (occluder gone at 10)\n", back);
  ck_assert_msg(back >= 10 && back <= 11, "re-acquired at frame %d", back);
}
END_TEST

// An object (tool.tl, tool.tr, tool.br, tool.bl) moves up until tool.tl is 27 px above the
// image, right by 150 px (turning 0.1 rad, tl up to 31 px out) while tl is out, then down: tl
// is LOST "outside the image" while out (predicted from its siblings), ok within 2 frames of
// re-entering 150 px from where it left, and no corner is ever reported more than 0.5 px from
// the truth.
START_TEST(test_tracker__corner_leaves_image_and_returns)
{
  Scene sc = Scene::noisy(2.0);
  trk::Tracker t;
  const char *names[4] = {"tool.tl", "tool.tr", "tool.br", "tool.bl"};
  int idx[4];
  Rect r{260, 150, 160, 120, 0.4};
  int f_in = -1, out_frames = 0;
  bool was_out = false;
  for (int f = 0; f < 62; f++) {
    if (f > 0 && f <= 15) r.cy -= 6;
    else if (f > 15 && f <= 40) r.cx += 6, r.rot += 0.004;
    else if (f > 40) r.cy += 6;
    double xy[8];
    r.corners(xy);
    sc.draw(r);
    if (f == 0)
      for (int k = 0; k < 4; k++) idx[k] = place_corner(&t, names[k], r, k, 0.4, -0.3, 0.0);
    track_at(&t, sc, f);
    for (int k = 0; k < 4; k++) {
      const trk::CamState &c = t.get(idx[k])->cam[0];
      double e = corner_err(t, idx[k], r, k);
      if (c.status != trk::ST_LOST)
        ck_assert_msg(e < 0.5, "frame %d %s: reported %.2f px from the truth", f, names[k], e);
      if (k > 0) ck_assert_msg(c.status != trk::ST_LOST, "frame %d: %s lost", f, names[k]);
    }
    const trk::CamState &tl = t.get(idx[0])->cam[0];
    double ytl = xy[1];
    if (ytl < -1.0) {
      ck_assert_msg(tl.status == trk::ST_LOST && tl.reason == trk::LR_OUTSIDE,
                    "frame %d: tl %.1f px above the image: status %d reason %s", f, -ytl,
                    tl.status, trk::lost_reason_name(tl.reason));
      out_frames++;
    }
    if (ytl < -0.5) was_out = true;
    if (was_out && ytl >= -0.5 && f_in < 0) f_in = f;
    if (f_in >= 0 && f >= f_in + 2)
      ck_assert_msg(tl.status == trk::ST_OK, "frame %d (%d after re-entering at y %.1f): tl "
                    "status %d reason %s", f, f - f_in, ytl, tl.status,
                    trk::lost_reason_name(tl.reason));
  }
  printf("corner out of the image for %d frames, back in at frame %d\n", out_frames, f_in);
  ck_assert(out_frames > 30 && f_in > 40);
}
END_TEST

namespace {

// The cameras of config/cameras.ini: the nominal calibration, and true cameras with camera 1
// moved by bump_mm and turned by bump_rot_deg from it.
bool load_camera(vs_camera_t *cam, const char *kind, int i, const char *bump_mm,
                 const char *bump_rot_deg)
{
  std::string o[4] = {std::string("true.camera1.bump_mm=") + bump_mm,
                      std::string("true.camera1.bump_rot_deg=") + bump_rot_deg,
                      "true.camera0.bump_mm=0,0,0", "true.camera0.bump_rot_deg=0,0,0"};
  const char *ov[4] = {o[0].c_str(), o[1].c_str(), o[2].c_str(), o[3].c_str()};
  he_camera_cfg_t cc;
  char err[512];
  double c[3], R[9];
  if (he_camera_cfg_load(&cc, "config/cameras.ini", kind, i, ov, 4, err, sizeof err) != 0 ||
      he_camera_cfg_pose(&cc, c, R) != 0)
    return false;
  return vs_camera_init(cam, cc.fx_px, cc.fy_px, cc.cx_px, cc.cy_px, cc.k1, cc.k2, cc.p1, cc.p2,
                        c, R) == 0;
}

void project(const vs_camera_t &cam, const double P[3], double *u, double *v)
{
  double p[2];
  ck_assert(vs_project_point(p, nullptr, &cam, P) == 0);
  ck_assert(vs_camera_point_to_pixel(u, v, &cam, p) == 0);
}

// Distance (px) of (u1, v1) in camera 1 from the epipolar line of (u0, v0) of camera 0 under
// the calibration n.
double epipolar_distance(const vs_camera_t n[2], double u0, double v0, double u1, double v1)
{
  double p[2], d[3], A[3], B[3], ua, va, ub, vb;
  ck_assert(vs_camera_pixel_to_point(p, &n[0], u0, v0) == 0);
  for (int i = 0; i < 3; i++) d[i] = n[0].R[i] * p[0] + n[0].R[3 + i] * p[1] + n[0].R[6 + i];
  for (int i = 0; i < 3; i++) A[i] = n[0].c[i] + 400 * d[i], B[i] = n[0].c[i] + 1200 * d[i];
  project(n[1], A, &ua, &va);
  project(n[1], B, &ub, &vb);
  double tx = ub - ua, ty = vb - va;
  return std::fabs((u1 - ua) * ty - (v1 - va) * tx) / std::hypot(tx, ty);
}

// A 60 mm square plate facing the cameras at x = 350 mm, centred at (350, y, 170) mm: its
// corner tl in both cameras, occluded in camera 1 in frames 11..20 while the plate reverses
// (y: +2 mm/frame to 20 mm, then -6 mm/frame to -40 mm, then still). With cameras: the nominal
// calibration. Returns the first frame >= 21 where tl is ok in camera 1 (-1: never by 35);
// *err21 = the true tl's distance from the nominal epipolar line at frame 21.
int plate_run(const vs_camera_t truth[2], const vs_camera_t *nominal, double *err21)
{
  Scene sc[2];
  trk::Tracker t;
  if (nominal) {
    vs_rig_t rig;
    rig.cam[0] = nominal[0], rig.cam[1] = nominal[1];
    t.set_cameras(&rig);
  }
  int first_ok = -1;
  for (int f = 0; f <= 35; f++) {
    double y = f <= 10 ? 2.0 * f : f <= 20 ? 20.0 - 6.0 * (f - 10) : -40.0;
    const double W[4][3] = {{350, y - 30, 200}, {350, y + 30, 200}, {350, y + 30, 140},
                            {350, y - 30, 140}};  // tl, tr, br, bl (image right = +y, down = -z)
    double xy[2][8];
    trk::Image im[2];
    for (int k = 0; k < 2; k++) {
      for (int j = 0; j < 4; j++) project(truth[k], W[j], &xy[k][2 * j], &xy[k][2 * j + 1]);
      sc[k].noise = 2.0;
      sc[k].rng = 100 * f + k + 1;
      sc[k].begin();
      sc[k].poly(xy[k], 4, sc[k].fg);
      if (k == 1 && f >= 11 && f <= 20) {
        double ox = xy[1][0], oy = xy[1][1];
        double occ[8] = {ox - 40, oy - 40, ox + 40, oy - 40, ox + 40, oy + 40, ox - 40, oy + 40};
        sc[k].poly(occ, 4, 128);
      }
      sc[k].finish();
      im[k] = sc[k].view();
      if (f == 0) {
        double a1 = std::atan2(xy[k][3] - xy[k][1], xy[k][2] - xy[k][0]);
        double a2 = std::atan2(xy[k][7] - xy[k][1], xy[k][6] - xy[k][0]);
        std::string err;
        ck_assert(t.init_corner("tl", k, xy[k][0] + 0.5, xy[k][1] - 0.4, a1, a2, &err) == 0);
      }
    }
    t.process(im, frame_utime(f));
    if (f == 21 && nominal) *err21 = epipolar_distance(nominal, xy[0][0], xy[0][1], xy[1][0], xy[1][1]);
    for (int k = 0; k < 2; k++) {
      const trk::CamState &c = t.get(0)->cam[k];
      double e = std::hypot(c.x - xy[k][0], c.y - xy[k][1]);
      if (c.status != trk::ST_LOST)
        ck_assert_msg(e < 0.5, "frame %d camera %d: reported %.2f px from the truth", f, k, e);
      if (k == 0) ck_assert_msg(c.status != trk::ST_LOST, "frame %d: lost in camera 0", f);
      if (k == 1 && f >= 11 && f <= 20) ck_assert_int_eq(c.status, trk::ST_LOST);
      if (k == 1 && f >= 21 && first_ok < 0 && c.status == trk::ST_OK) first_ok = f;
    }
  }
  return first_ok;
}

}  // namespace

// Occluded in camera 1 while the object reverses: when the occluder goes, the corner is far
// (> 60 px) from its last position and from its velocity's path, but on the epipolar line of
// its camera-0 track; the nominal calibration is 5 cm / 5 degrees off the true cameras.
START_TEST(test_tracker__epipolar_reacquires_occluded_corner)
{
  vs_camera_t truth[2], nominal[2];
  for (int k = 0; k < 2; k++) {
    ck_assert(load_camera(&truth[k], "true", k, "0,30,40", "5,0,0"));
    ck_assert(load_camera(&nominal[k], "nominal", k, "0,0,0", "0,0,0"));
  }
  double err21 = 0;
  int with = plate_run(truth, nominal, &err21);
  int without = plate_run(truth, nullptr, nullptr);
  printf("epipolar: nominal line %.1f px from the truth; re-acquired at frame %d with the "
         "cameras, %d without (occluder gone at 21)\n", err21, with, without);
  ck_assert_msg(err21 > 15 && err21 < 40, "calibration error %.1f px", err21);
  ck_assert_msg(with >= 21 && with <= 25, "re-acquired at %d", with);
  ck_assert_msg(without < 0, "re-acquired at %d without the epipolar line", without);
}
END_TEST

// tool.sp over tool.bl, tool.br; tool.br occluded in camera 0 in frames 5..39 while the tool
// moves and turns: tool.sp in camera 0 is WEAK from tool.br's sibling prediction, within 1 px
// of Figure 6 on the true corners, its sigma inflated, for predict_hold_s; LOST after that.
START_TEST(test_tracker__setpoint_survives_corner_lost_in_one_camera)
{
  Scene sc[2];
  trk::Tracker t;
  const char *names[4] = {"tool.tl", "tool.tr", "tool.br", "tool.bl"};
  Rect r[2] = {{300, 240, 90, 94, 0.1}, {340, 220, 80, 84, -0.05}};
  std::string err;
  int idx[4] = {-1, -1, -1, -1};
  int sp = t.add("tool.sp", trk::KIND_SETPOINT, &err);
  t.get(sp)->ref[0] = "tool.bl";
  t.get(sp)->ref[1] = "tool.br";
  t.get(sp)->d1 = 0.5, t.get(sp)->d2 = 0.5;
  double ok_sigma = 0;
  int weak = 0;
  for (int f = 0; f < 50; f++) {
    trk::Image im[2];
    double xy[2][8];
    for (int k = 0; k < 2; k++) {
      r[k].cx += 1.5, r[k].cy += 0.5, r[k].rot += 0.004;
      r[k].corners(xy[k]);
      sc[k].noise = 2.0;
      sc[k].begin();
      sc[k].rect(r[k]);
      if (k == 0 && f >= 5 && f < 40) {
        double ox = xy[0][4], oy = xy[0][5];
        double occ[8] = {ox - 40, oy - 40, ox + 40, oy - 40, ox + 40, oy + 40, ox - 40, oy + 40};
        sc[k].poly(occ, 4, 128);
      }
      sc[k].finish();
      im[k] = sc[k].view();
      for (int j = 0; f == 0 && j < 4; j++) {
        double a1, a2;
        corner_arms(xy[k], j, &a1, &a2);
        ck_assert(t.init_corner(names[j], k, xy[k][2 * j] + 0.4, xy[k][2 * j + 1] - 0.3, a1, a2,
                                &err) == 0);
      }
    }
    if (f == 0) {
      for (int j = 0; j < 4; j++) idx[j] = t.find(names[j]);
      ck_assert(t.resolve(&err) == 0);
    }
    t.process(im, frame_utime(f));
    handeye_features_t msg;
    handeye_feature_t st[trk::kMaxFeatures];
    t.fill(&msg, st);
    for (int k = 0; k < 2; k++) {
      const trk::CamState &s = t.get(sp)->cam[k];
      double ex = xy[k][4] - xy[k][6], ey = xy[k][5] - xy[k][7];  // br - bl
      double tx = xy[k][6] + 0.5 * ex - 0.5 * ey, ty = xy[k][7] + 0.5 * ey + 0.5 * ex;
      double e = std::hypot(s.x - tx, s.y - ty);
      bool occluded = k == 0 && f >= 5 && f < 40;
      if (!occluded) {
        ck_assert_msg(s.status == trk::ST_OK && e < 0.1, "frame %d camera %d: status %d, %.3f "
                      "px off", f, k, s.status, e);
        if (k == 0) ok_sigma = std::max(ok_sigma, s.sigma);
        continue;
      }
      ck_assert_int_eq(t.get(idx[2])->cam[0].status, trk::ST_LOST);
      ck_assert(st[idx[2]].status[0] == HANDEYE_FEATURE_T_STATUS_LOST);
      if (f <= 24) {  // tool.br last good at frame 4: predicted for predict_hold_s = 1 s
        ck_assert_msg(s.status == trk::ST_WEAK && e < 1.0, "frame %d: setpoint status %d, %.3f px "
                      "off", f, s.status, e);
        ck_assert(st[sp].status[0] == HANDEYE_FEATURE_T_STATUS_WEAK && st[sp].u_px[0] == s.x);
        ck_assert_msg(s.sigma > 0.4 && s.sigma > 5 * ok_sigma, "sigma %.3f (ok: %.3f)", s.sigma,
                      ok_sigma);
        weak++;
      } else {
        ck_assert_msg(s.status == trk::ST_LOST, "frame %d: setpoint status %d", f, s.status);
      }
    }
  }
  ck_assert_int_eq(weak, 20);
  ck_assert_int_eq(t.get(idx[2])->cam[0].status, trk::ST_OK);  // re-acquired after the occluder
}
END_TEST

// The corner vanishes and a different corner appears 8 px away: dark on bright (both
// polarities flipped), then turned 26 degrees, then with twice the contrast. The lost search
// reaches it every frame and must never take it; the true corner coming back is taken.
START_TEST(test_tracker__checks_reject_wrong_corner)
{
  Scene sc = Scene::noisy(2.0);
  trk::Tracker t;
  Rect a{300, 250, 90, 94, 0.1};
  int i = -1;
  for (int f = 0; f < 70; f++) {
    Rect b = a;
    double grey = sc.fg;
    int phase = f < 5 ? 0 : f < 25 ? 1 : f < 45 ? 2 : f < 60 ? 3 : 4;
    if (phase == 1) b.cx += 7, b.cy -= 4, grey = 40;                    // other polarity
    if (phase == 2) b.cx += 6, b.cy += 5, b.rot += 0.45;                // other angle
    if (phase == 3) b.cx -= 5, b.cy += 6, grey = sc.bg + 2.2 * (sc.fg - sc.bg);  // contrast
    sc.begin();
    double xy[8];
    b.corners(xy);
    sc.poly(xy, 4, grey);
    sc.finish();
    if (f == 0) i = place_corner(&t, "tl", a, 0, 0.5, 0.5, 0.0);
    track_at(&t, sc, f);
    const trk::CamState &c = t.get(i)->cam[0];
    if (phase == 0 || phase == 4) {
      if (f == 4 || f == 64) ck_assert_int_eq(c.status, trk::ST_OK);
      if (c.status != trk::ST_LOST) ck_assert(corner_err(t, i, a, 0) < 0.5);
    } else {
      ck_assert_msg(c.status == trk::ST_LOST, "frame %d: the corner of phase %d taken at (%.1f, "
                    "%.1f)", f, phase, c.x, c.y);
    }
  }
}
END_TEST

// A line whose segment is hidden (a block over 80 px of it) while the line drifts: the segment
// is re-placed along the predicted line and the line stays tracked, exact.
START_TEST(test_tracker__line_replaced_along_itself)
{
  Scene sc = Scene::noisy(2.0);
  trk::Tracker t;
  double th = 0.3, tx = std::cos(th), ty = std::sin(th), nx = -ty, ny = tx;
  std::string err;
  for (int f = 0; f < 14; f++) {
    double ox = 320 + 1.0 * f * nx, oy = 240 + 1.0 * f * ny;  // drifts across the line
    double q[8] = {ox - 900 * tx, oy - 900 * ty, ox + 900 * tx, oy + 900 * ty,
                   ox + 900 * tx + 900 * nx, oy + 900 * ty + 900 * ny,
                   ox - 900 * tx + 900 * nx, oy - 900 * ty + 900 * ny};
    sc.begin();
    sc.poly(q, 4, sc.fg);
    if (f >= 4 && f < 10) {  // hides the line from 40 px before to 40 px after (ox, oy)
      double h[8] = {ox - 40 * tx - 20 * nx, oy - 40 * ty - 20 * ny, ox + 40 * tx - 20 * nx,
                     oy + 40 * ty - 20 * ny, ox + 40 * tx + 20 * nx, oy + 40 * ty + 20 * ny,
                     ox - 40 * tx + 20 * nx, oy - 40 * ty + 20 * ny};
      sc.poly(h, 4, sc.bg);
    }
    sc.finish();
    if (f == 0) {
      ck_assert(t.init_line("l", 0, ox - 30 * tx + 1.0 * nx, oy - 30 * ty + 1.0 * ny,
                            ox + 30 * tx + 1.0 * nx, oy + 30 * ty + 1.0 * ny, &err) == 0);
      t.get(0)->in_cam[1] = false;
    }
    track_at(&t, sc, f);
    const trk::CamState &c = t.get(0)->cam[0];
    ck_assert_msg(c.status != trk::ST_LOST, "frame %d: line lost", f);
    double off = std::fabs((c.x - ox) * nx + (c.y - oy) * ny);
    ck_assert_msg(off < 0.1, "frame %d: line %.3f px off", f, off);
  }
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"edge", "corner_accuracy_zero_noise", test_edge__corner_accuracy_zero_noise, 60, NULL},
      {"edge", "corner_accuracy_noise5", test_edge__corner_accuracy_noise5, 60, NULL},
      {"edge", "pixel_fit_matches_area_rule", test_edge__pixel_fit_matches_area_rule, 120, NULL},
      {"edge", "corner_rms_near_cramer_rao_bound", test_edge__corner_rms_near_cramer_rao_bound, 60, NULL},
      {"edge", "line_angle_and_offset", test_edge__line_angle_and_offset, 60, NULL},
      {"crb", "fisher_matches_numeric", test_crb__fisher_matches_numeric, 60, NULL},
      {"corner", "lock_200pxps_without_predictor", test_corner__lock_200pxps_without_predictor, 60, NULL},
      {"corner", "lock_400pxps_with_predictor", test_corner__lock_400pxps_with_predictor, 60, NULL},
      {"corner", "occlusion_lost_then_reacquired", test_corner__occlusion_lost_then_reacquired, 60, NULL},
      {"corner", "partly_hidden_is_weak", test_corner__partly_hidden_is_weak, 30, NULL},
      {"setpoint", "figure6_formula", test_setpoint__figure6_formula, 30, NULL},
      {"command", "bad_commands_rejected", test_command__bad_commands_rejected, 30, NULL},
      {"frames", "garbage_rejected", test_frames__garbage_rejected, 30, NULL},
      {"config", "default_and_errors", test_config__default_and_errors, 30, NULL},
      {"config", "cameras_file", test_config__cameras_file, 30, NULL},
      {"source", "image_folders", test_source__image_folders, 30, NULL},
      {"source", "video_files", test_source__video_files, 30, NULL},
      {"source", "frames_file", test_source__frames_file, 30, NULL},
      {"tracker", "16px_per_frame_never_lost", test_tracker__16px_per_frame_never_lost, 240, NULL},
      {"tracker", "8px_per_frame_without_predictor_never_lost", test_tracker__8px_per_frame_without_predictor_never_lost, 240, NULL},
      {"tracker", "gaps_tracked_on_first_frame_after", test_tracker__gaps_tracked_on_first_frame_after, 120, NULL},
      {"tracker", "prediction_spans_the_time_of_a_gap", test_tracker__prediction_spans_the_time_of_a_gap, 30, NULL},
      {"tracker", "corner_leaves_image_and_returns", test_tracker__corner_leaves_image_and_returns, 60, NULL},
      {"tracker", "object_stopped_during_a_gap", test_tracker__object_stopped_during_a_gap, 60, NULL},
      {"tracker", "touching_corner_reacquired", test_tracker__touching_corner_reacquired, 60, NULL},
      {"tracker", "epipolar_reacquires_occluded_corner", test_tracker__epipolar_reacquires_occluded_corner, 120, NULL},
      {"tracker", "setpoint_survives_corner_lost_in_one_camera", test_tracker__setpoint_survives_corner_lost_in_one_camera, 60, NULL},
      {"tracker", "checks_reject_wrong_corner", test_tracker__checks_reject_wrong_corner, 60, NULL},
      {"tracker", "line_replaced_along_itself", test_tracker__line_replaced_along_itself, 30, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
