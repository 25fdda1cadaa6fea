// Check runner for the tracker (tracker/): edge and line accuracy, corner accuracy and lock at
// speed, occlusion, setpoints (Figure 6) and line2, frame checks (garbage frames), commands,
// configuration, image-folder source. Rendered images with exact truth (render/).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "he/validate.h"
#include "scene.h"
#include "trk_config.h"
#include "trk_source.h"
#include "trk_track.h"

#include <check.h>  // after the C++ headers: it defines a macro fail()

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

// RMS corner error over 40 random rectangles x 4 corners, contrast 60, noise sigma.
double corner_rms(double sigma, double *maxe, int *lost)
{
  Scene sc;
  sc.noise = sigma;
  sc.rng = 12345;
  uint64_t r = 99;
  double se = 0;
  int n = 0;
  *maxe = 0;
  *lost = 0;
  for (int trial = 0; trial < 40; trial++) {
    Rect R{320 + 12 * hr_randn(&r), 240 + 9 * hr_randn(&r), 90 + hr_randn(&r),
           94 + hr_randn(&r), 0.6 * hr_randn(&r)};
    sc.begin();
    sc.rect(R);
    sc.finish();
    trk::Tracker t;
    for (int k = 0; k < 4; k++)
      place_corner(&t, "c" + std::to_string(k), R, k, 1.5 * hr_randn(&r), 1.5 * hr_randn(&r),
                   0.03 * hr_randn(&r));
    for (int it = 0; it < 3; it++) track(&t, sc);  // converge from the offset placement
    for (int k = 0; k < 4; k++) {
      if (t.get(k)->cam[0].status == trk::ST_LOST) {
        (*lost)++;
        continue;
      }
      double e = corner_err(t, k, R, k);
      se += e * e;
      n++;
      *maxe = std::max(*maxe, e);
    }
  }
  return n ? std::sqrt(se / n) : 1e9;
}

}  // namespace

START_TEST(test_edge__corner_accuracy_zero_noise)
{
  double maxe;
  int lost;
  double rms = corner_rms(0.0, &maxe, &lost);
  printf("corner sigma 0: rms %.4f max %.4f px\n", rms, maxe);
  ck_assert_int_eq(lost, 0);
  ck_assert_msg(rms <= 0.05 && maxe <= 0.05, "rms %.4f max %.4f", rms, maxe);
}
END_TEST

START_TEST(test_edge__corner_accuracy_noise5)
{
  double maxe;
  int lost;
  double rms = corner_rms(5.0, &maxe, &lost);
  printf("corner sigma 5 contrast 60: rms %.4f max %.4f px\n", rms, maxe);
  ck_assert_int_eq(lost, 0);
  ck_assert_msg(rms <= 0.1, "rms %.4f", rms);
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
  const double R = 120;
  double phi = 0;
  Rect r{320 + R, 240, 90, 94, 0.2};
  sc.begin();
  sc.rect(r);
  sc.finish();
  int i = place_corner(&t, "tl", r, 0, 0.7, -0.6, 0.02);
  track(&t, sc);
  int lost = 0;
  *maxe = 0;
  for (int f = 1; f <= frames; f++) {
    double v = ramp ? speed * std::min(1.0, (double)f / ramp) : speed;
    phi += v / R;
    r.cx = 320 + R * std::cos(phi);
    r.cy = 240 + R * std::sin(phi);
    sc.begin();
    sc.rect(r);
    sc.finish();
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
  Scene sc;
  sc.noise = 2.0;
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
  sc.begin();
  sc.rect(r);
  sc.finish();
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
  sc.begin();
  sc.rect(Rect{320, 240, 90, 94, 0.1});
  sc.finish();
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
    FILE *f = fopen(path, "w");
    ck_assert(f);
    fputs(b.text, f);
    fclose(f);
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

// Recorded footage: two folders of PNGs through the video source into the tracker.
START_TEST(test_source__image_folders)
{
  namespace fs = std::filesystem;
  std::string dir = "build-tmp-test-tracker-frames";
  fs::remove_all(dir);
  fs::create_directories(dir + "/cam0");
  fs::create_directories(dir + "/cam1");
  Scene sc;
  Rect r{300, 240, 90, 94, 0.1};
  for (int f = 0; f < 6; f++) {
    r.cx = 300 + 3 * f;
    sc.begin();
    sc.rect(r);
    sc.finish();
    cv::Mat m(480, 640, CV_8UC1, sc.img.data());
    char name[64];
    snprintf(name, sizeof name, "/f%03d.png", f);
    ck_assert(cv::imwrite(dir + "/cam0" + name, m));
    ck_assert(cv::imwrite(dir + "/cam1" + name, f == 3 ? m(cv::Rect(0, 0, 320, 240)) : m));
  }
  trk::Config cfg;
  cfg.source = trk::SRC_VIDEO;
  snprintf(cfg.video0, sizeof cfg.video0, "%s/cam0", dir.c_str());
  snprintf(cfg.video1, sizeof cfg.video1, "%s/nope", dir.c_str());
  trk::VideoSource vs;
  std::string err;
  ck_assert(vs.open(cfg, &err) != 0 && err.find("does not exist") != std::string::npos);
  snprintf(cfg.video1, sizeof cfg.video1, "%s/cam1", dir.c_str());
  ck_assert_msg(vs.open(cfg, &err) == 0, "%s", err.c_str());
  trk::Tracker t;
  r.cx = 300;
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
  fs::remove_all(dir);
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
  Rect r{300, 240, 90, 94, 0.1};
  for (int f = 0; f < 8; f++) {
    r.cy = 240 + 2.5 * f;
    sc.begin();
    sc.rect(r);
    sc.finish();
    cv::Mat m(480, 640, CV_8UC1, sc.img.data());
    w0.write(m);
    w1.write(m);
  }
  w0.release();
  w1.release();
  trk::Config cfg;
  cfg.source = trk::SRC_VIDEO;
  snprintf(cfg.video0, sizeof cfg.video0, "%s", f0.c_str());
  snprintf(cfg.video1, sizeof cfg.video1, "%s", "build-tmp-no-such-video.avi");
  trk::VideoSource vs;
  std::string err;
  ck_assert(vs.open(cfg, &err) != 0 && err.find("build-tmp-no-such-video.avi") != std::string::npos);
  snprintf(cfg.video1, sizeof cfg.video1, "%s", f1.c_str());
  ck_assert_msg(vs.open(cfg, &err) == 0, "%s", err.c_str());
  trk::Tracker t;
  r.cy = 240;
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

int main(void)
{
  SRunner *sr = srunner_create(nullptr);
  struct Case { const char *suite, *name; const TTest *t; int timeout; };
  const Case cases[] = {
      {"edge", "corner_accuracy_zero_noise", test_edge__corner_accuracy_zero_noise, 60},
      {"edge", "corner_accuracy_noise5", test_edge__corner_accuracy_noise5, 60},
      {"edge", "line_angle_and_offset", test_edge__line_angle_and_offset, 60},
      {"corner", "lock_200pxps_without_predictor", test_corner__lock_200pxps_without_predictor, 60},
      {"corner", "lock_400pxps_with_predictor", test_corner__lock_400pxps_with_predictor, 60},
      {"corner", "occlusion_lost_then_reacquired", test_corner__occlusion_lost_then_reacquired, 60},
      {"corner", "partly_hidden_is_weak", test_corner__partly_hidden_is_weak, 30},
      {"setpoint", "figure6_formula", test_setpoint__figure6_formula, 30},
      {"command", "bad_commands_rejected", test_command__bad_commands_rejected, 30},
      {"frames", "garbage_rejected", test_frames__garbage_rejected, 30},
      {"config", "default_and_errors", test_config__default_and_errors, 30},
      {"source", "image_folders", test_source__image_folders, 30},
      {"source", "video_files", test_source__video_files, 30},
  };
  const char *cur = "";
  Suite *s = nullptr;
  for (const Case &c : cases) {
    if (strcmp(cur, c.suite)) {
      s = suite_create(c.suite);
      srunner_add_suite(sr, s);
      cur = c.suite;
    }
    TCase *tc = tcase_create(c.name);
    tcase_set_timeout(tc, c.timeout);
    tcase_add_test(tc, c.t);
    suite_add_tcase(s, tc);
  }
  srunner_run_all(sr, CK_ENV);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed ? 1 : 0;
}
