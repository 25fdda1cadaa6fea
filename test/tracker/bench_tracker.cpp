// bench_tracker: BENCH lines for `make bench` — time per stereo frame at the report's load
// (16 edge segments = 8 corners over two 640x480 images), corner RMS at noise 0/5/10, the
// largest image speed tracked without loss with and without the predictor, frames lost over a
// long fast run (16 px/frame) and without the predictor (8 px/frame), frames from the end of an
// occlusion to ok, frames lost across gaps of missing frames (the renderer's own figures:
// test/render/bench_render.c).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench_baseline.h"
#include "crb.h"
#include "he/camera_cfg.h"
#include "scene.h"
#include "trk_track.h"
#include "vs.h"

namespace {

double now_us()
{
  return std::chrono::duration<double, std::micro>(
             std::chrono::steady_clock::now().time_since_epoch()).count();
}

void place(trk::Tracker *t, const std::string &name, int cam, const Rect &r, int k)
{
  double xy[8], a1, a2;
  r.corners(xy);
  corner_arms(xy, k, &a1, &a2);
  std::string err;
  t->init_corner(name, cam, xy[2 * k] + 0.5, xy[2 * k + 1] - 0.5, a1, a2, &err);
}

// The corner RMS error over 100 random rectangles (4 corners each) at noise sigma; the RMS of
// the reported sigma in *mean_sigma and the Cramér–Rao bound of the same corners (crb.h) in
// *crb.
double corner_rms(double sigma, double *mean_sigma, double *crb)
{
  Scene sc;
  sc.noise = sigma;
  sc.rng = 4242;
  uint64_t r = 17;
  double se = 0, ss = 0, sb = 0;
  int n = 0;
  trk::TrackParams tp;
  CrbSegment g;
  g.length_px = tp.edge.length_px, g.gap_px = tp.corner_gap_px, g.search_px = tp.edge.search_px;
  for (int trial = 0; trial < 100; trial++) {
    Rect R{320 + 12 * hr_randn(&r), 240 + 9 * hr_randn(&r), 90 + hr_randn(&r), 94 + hr_randn(&r),
           0.6 * hr_randn(&r)};
    sc.draw(R);
    trk::Tracker t;
    for (int k = 0; k < 4; k++) {
      place(&t, "c" + std::to_string(k), 0, R, k);
      t.get(k)->in_cam[1] = false;
    }
    trk::Image im[2] = {sc.view(), sc.view()};
    for (int it = 0; it < 3; it++) t.process(im);
    double xy[8];
    R.corners(xy);
    for (int k = 0; k < 4; k++) {
      const trk::CamState &c = t.get(k)->cam[0];
      double e2 = c.status == trk::ST_LOST ? 100.0 : std::pow(c.x - xy[2 * k], 2) + std::pow(c.y - xy[2 * k + 1], 2);
      se += e2;  // a lost corner counts as 10 px
      ss += c.sigma * c.sigma;
      double a1, a2;
      corner_arms(xy, k, &a1, &a2);
      sb += crb_corner_mse(xy[2 * k], xy[2 * k + 1], a1, a2, sc.bg, sc.fg, sigma, g);
      n++;
    }
  }
  *mean_sigma = std::sqrt(ss / n);
  *crb = std::sqrt(sb / n);
  return std::sqrt(se / n);
}

// true if the corner stays tracked (never lost, within 0.5 px) at speed px/frame on a circle
bool holds(double speed, bool predictor)
{
  Scene sc;
  trk::TrackParams p;
  p.predictor = predictor;
  trk::Tracker t(p);
  CirclePath path(sc, 150, 0.6);
  place(&t, "tl", 0, path.r, 0);
  t.get(0)->in_cam[1] = false;
  trk::Image im[2] = {sc.view(), sc.view()};
  t.process(im);
  int ramp = predictor ? 10 : 0;  // with the predictor the speed is reached over 10 frames
  for (int f = 1; f <= 60; f++) {
    const Rect &r = path.step(sc, f, speed, ramp);
    t.process(im);
    double xy[8];
    r.corners(xy);
    const trk::CamState &c = t.get(0)->cam[0];
    if (c.status == trk::ST_LOST || std::hypot(c.x - xy[0], c.y - xy[1]) > 0.5) return false;
  }
  return true;
}

// One frame of a run at 20 Hz: utime = frame index x 50 ms (missing frames are never passed).
void process_at(trk::Tracker *t, const trk::Image im[2], int frame)
{
  t->process(im, 1700000000000000LL + (int64_t)frame * 50000);
}

// A run of the rectangle of EllipsePath (scene.h): speed px/frame from the first frame, noise
// sigma (grey levels), its corner tl placed once; with gap > 0, frames come in runs of 6
// processed and `gap` missing (never processed); an occluder (a grey block) over tl in frames
// [occ0, occ1).
struct Run {
  double speed = 4, noise = 5;
  bool predictor = true;
  int frames = 600;
  int gap = 0;
  int occ0 = -1, occ1 = -1;
};

// Returns the frames tl is lost; the first frame >= occ1 where it is ok in *first_ok (if not
// null) and the frames it is reported more than 0.5 px from the truth in *wrong (if not null).
int run_ellipse(const Run &run, int *first_ok, int *wrong)
{
  Scene sc;
  sc.noise = run.noise;
  sc.rng = 31337;
  trk::TrackParams p;
  p.predictor = run.predictor;
  trk::Tracker t(p);
  EllipsePath path;
  int lost = 0;
  if (first_ok) *first_ok = -1;
  if (wrong) *wrong = 0;
  for (int f = 0; f <= run.frames; f++) {
    if (f > 0) path.advance(run.speed);
    Rect r = path.at(f);
    double xy[8];
    r.corners(xy);
    if (f == 0) {
      place(&t, "tl", 0, r, 0);
      t.get(0)->in_cam[1] = false;
    }
    if (f > 0 && run.gap > 0 && f % (run.gap + 6) >= 6) continue;
    sc.begin();
    sc.rect(r);
    if (f >= run.occ0 && f < run.occ1) {
      double occ[8] = {xy[0] - 40, xy[1] - 40, xy[0] + 40, xy[1] - 40, xy[0] + 40, xy[1] + 40,
                       xy[0] - 40, xy[1] + 40};
      sc.poly(occ, 4, 128);
    }
    sc.finish();
    trk::Image im[2] = {sc.view(), sc.view()};
    process_at(&t, im, f);
    if (f == 0) continue;
    const trk::CamState &c = t.get(0)->cam[0];
    if (c.status == trk::ST_LOST) {
      lost++;
      continue;
    }
    if (std::hypot(c.x - xy[0], c.y - xy[1]) > 0.5 && wrong) *wrong += 1;
    if (first_ok && *first_ok < 0 && f >= run.occ1 && c.status == trk::ST_OK) *first_ok = f;
  }
  return lost;
}

// frames lost across 20 gaps of n missing frames at 4 px/frame
int gap_lost(int n)
{
  Run run;
  run.speed = 4;
  run.noise = 2;
  run.gap = n;
  run.frames = 20 * (n + 6);
  return run_ellipse(run, nullptr, nullptr);
}

// The same tracker with camera 1's view replaced by clutter (60 random rectangles, noise 2)
// for 1 s (20 frames, while the lost corners' velocities are recent): every corner lost in
// camera 1 and tracked in camera 0, so searched along its path and along the epipolar line
// (config/cameras.ini, when it is there), windows finding edges that fail the checks. Median
// time per stereo frame, us.
double one_camera_lost_us(trk::Tracker *t, const std::vector<Scene> &cam0, int f0)
{
  vs_rig_t rig;
  bool have = true;
  for (int i = 0; i < 2 && have; i++) {
    he_camera_cfg_t cc;
    char err[512];
    double c[3], R[9];
    have = he_camera_cfg_load(&cc, "config/cameras.ini", "nominal", i, nullptr, 0, err, sizeof err) == 0 &&
           he_camera_cfg_pose(&cc, c, R) == 0 &&
           vs_camera_init(&rig.cam[i], cc.fx_px, cc.fy_px, cc.cx_px, cc.cy_px, cc.k1, cc.k2, cc.p1,
                          cc.p2, c, R) == 0;
  }
  t->set_cameras(have ? &rig : nullptr);
  Scene clutter;
  uint64_t r = 5;
  clutter.noise = 2.0;
  clutter.rng = 77;
  clutter.begin();
  for (int j = 0; j < 60; j++) {
    Rect q{320 + 200 * hr_randn(&r), 240 + 150 * hr_randn(&r), 30 + 10 * std::fabs(hr_randn(&r)),
           30 + 10 * std::fabs(hr_randn(&r)), hr_randn(&r)};
    double xy[8];
    q.corners(xy);
    clutter.poly(xy, 4, j % 2 ? 160 : 60);
  }
  clutter.finish();
  std::vector<double> us;
  for (int i = 0; i < 20; i++) {
    trk::Image im[2] = {cam0[(f0 + i) % cam0.size()].view(), clutter.view()};
    double t0 = now_us();
    t->process(im);
    us.push_back(now_us() - t0);
  }
  t->set_cameras(nullptr);
  std::sort(us.begin(), us.end());
  return us[us.size() / 2];
}

double max_speed(bool predictor)
{
  double best = 0;
  for (double s = 2; s <= 60; s += 1) {
    if (!holds(s, predictor)) break;
    best = s;
  }
  return best * 20.0;  // px/s at 20 Hz
}

}  // namespace

int main()
{
  bench_baseline_qr16x6();
  // the report's load: per camera the target's tl, tr and the tool's bl, br (4 corners = 8
  // segments), two cameras; 40 pre-rendered frames of slow motion with noise 2, cycled
  const int nf = 40;
  std::vector<Scene> frames[2];
  for (int k = 0; k < 2; k++) frames[k].resize(nf);
  auto scene_at = [](int k, int f, Rect *tgt, Rect *tool) {
    *tgt = Rect{300.0 + 20 * k, 300, 90.0 - 20 * k, 94.0 - 20 * k, 0.03};
    *tool = Rect{320.0 + 3 * std::sin(f * 0.157) + 20 * k, 150 + 2 * std::cos(f * 0.157),
                 90.0 - 20 * k, 94.0 - 20 * k, -0.05};
  };
  for (int f = 0; f < nf; f++)
    for (int k = 0; k < 2; k++) {
      Scene &s = frames[k][f];
      s.noise = 2.0;
      s.rng = 1000 + f * 2 + k;
      Rect a, b;
      scene_at(k, f, &a, &b);
      s.begin();
      s.rect(a);
      s.rect(b);
      s.finish();
    }
  trk::Tracker t;
  Rect a, b;
  for (int k = 0; k < 2; k++) {
    scene_at(k, 0, &a, &b);
    place(&t, "target.tl", k, a, 0);
    place(&t, "target.tr", k, a, 1);
    place(&t, "tool.br", k, b, 2);
    place(&t, "tool.bl", k, b, 3);
  }
  std::vector<double> us;
  int lost = 0;
  for (int i = 0; i < 4000; i++) {
    int f = i % nf;
    trk::Image im[2] = {frames[0][f].view(), frames[1][f].view()};
    double t0 = now_us();
    t.process(im);
    us.push_back(now_us() - t0);
    for (int j = 0; j < t.count(); j++)
      for (int k = 0; k < 2; k++) lost += t.get(j)->cam[k].status == trk::ST_LOST;
  }
  std::sort(us.begin(), us.end());
  printf("BENCH tracker.stereo_frame_8corners_us_median %.1f us baseline=" BENCH_BASE_QR16X6 "\n",
         us[us.size() / 2]);
  printf("BENCH tracker.stereo_frame_8corners_us_p99 %.1f us baseline=" BENCH_BASE_QR16X6 "\n",
         us[us.size() * 99 / 100]);
  printf("BENCH tracker.stereo_frame_8corners_lost %d count\n", lost);
  printf("BENCH tracker.stereo_frame_8corners_lost_in_one_camera_us_median %.1f us"
         " baseline=" BENCH_BASE_QR16X6 "\n",
         one_camera_lost_us(&t, frames[0], 4000 % nf));
  for (double s : {0.0, 5.0, 10.0}) {
    double ms, crb, rms = corner_rms(s, &ms, &crb);
    if (s == 0) {  // (the bound of quantisation alone: no noise to read the RMS against)
      printf("BENCH tracker.corner_rms_sigma0_contrast60 %.4f px\n", rms);
      printf("BENCH tracker.corner_reported_sigma_rms_sigma0 %.4f px\n", ms);
      continue;
    }
    // the bound is the RMS line's baseline: the table's ratio column is RMS / bound
    printf("BASELINE base.corner_crb_sigma%g_px %.4f px\n", s, crb);
    printf("BENCH tracker.corner_rms_sigma%g_contrast60 %.4f px baseline=base.corner_crb_sigma%g_px\n",
           s, rms, s);
    printf("BENCH tracker.corner_reported_sigma_rms_sigma%g %.4f px\n", s, ms);
    printf("BENCH tracker.corner_crb_sigma%g_px %.4f px\n", s, crb);
    printf("BENCH tracker.corner_rms_over_crb_sigma%g %.3f ratio\n", s, rms / crb);
  }
  printf("BENCH tracker.max_speed_no_predictor %.0f px/s\n", max_speed(false));
  printf("BENCH tracker.max_speed_predictor %.0f px/s\n", max_speed(true));
  Run fast;
  fast.speed = 16;
  int wrong = 0;
  printf("BENCH tracker.lost_frames_16px_no_reinit %d count\n", run_ellipse(fast, nullptr, &wrong));
  printf("BENCH tracker.wrong_frames_16px_no_reinit %d count\n", wrong);
  Run slow;
  slow.speed = 8;
  slow.predictor = false;
  printf("BENCH tracker.lost_frames_8px_no_predictor %d count\n", run_ellipse(slow, nullptr, &wrong));
  printf("BENCH tracker.wrong_frames_8px_no_predictor %d count\n", wrong);
  Run occ;
  occ.noise = 2;
  occ.frames = 80;
  occ.occ0 = 20;
  occ.occ1 = 30;
  int first_ok = -1;
  run_ellipse(occ, &first_ok, nullptr);
  // frames from the occluder's removal to ok (never: the frames left in the run + 1)
  printf("BENCH tracker.reacquire_frames_after_occlusion %d frames\n",
         first_ok < 0 ? occ.frames - occ.occ1 + 1 : first_ok - occ.occ1);
  for (int n : {2, 4, 8}) printf("BENCH tracker.gap_tracking_%d_missing_lost %d count\n", n, gap_lost(n));
  return 0;
}
