// bench_tracker: BENCH lines for `make bench` — time per stereo frame at the report's load
// (16 edge segments = 8 corners over two 640x480 images), corner RMS at noise 0/5/10, the
// largest image speed tracked without loss with and without the predictor, render times.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "scene.h"
#include "trk_track.h"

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

double corner_rms(double sigma, double *mean_sigma)
{
  Scene sc;
  sc.noise = sigma;
  sc.rng = 4242;
  uint64_t r = 17;
  double se = 0, ss = 0;
  int n = 0;
  for (int trial = 0; trial < 100; trial++) {
    Rect R{320 + 12 * hr_randn(&r), 240 + 9 * hr_randn(&r), 90 + hr_randn(&r), 94 + hr_randn(&r),
           0.6 * hr_randn(&r)};
    sc.begin();
    sc.rect(R);
    sc.finish();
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
      n++;
    }
  }
  *mean_sigma = std::sqrt(ss / n);
  return std::sqrt(se / n);
}

// true if the corner stays tracked (never lost, within 0.5 px) at speed px/frame on a circle
bool holds(double speed, bool predictor)
{
  Scene sc;
  trk::TrackParams p;
  p.predictor = predictor;
  trk::Tracker t(p);
  const double R = 150;
  double phi = 0;
  Rect r{320 + R, 240, 90, 94, 0.2};
  sc.begin();
  sc.rect(r);
  sc.finish();
  place(&t, "tl", 0, r, 0);
  t.get(0)->in_cam[1] = false;
  trk::Image im[2] = {sc.view(), sc.view()};
  t.process(im);
  int ramp = predictor ? 10 : 0;  // with the predictor the speed is reached over 10 frames
  for (int f = 1; f <= 60; f++) {
    double v = ramp ? speed * std::min(1.0, (double)f / ramp) : speed;
    phi += v / R;
    r.cx = 320 + R * std::cos(phi);
    r.cy = 240 + 0.6 * R * std::sin(phi);
    sc.begin();
    sc.rect(r);
    sc.finish();
    t.process(im);
    double xy[8];
    r.corners(xy);
    const trk::CamState &c = t.get(0)->cam[0];
    if (c.status == trk::ST_LOST || std::hypot(c.x - xy[0], c.y - xy[1]) > 0.5) return false;
  }
  return true;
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
  double t_render = 0, t_noise = 0;
  for (int f = 0; f < nf; f++)
    for (int k = 0; k < 2; k++) {
      Scene &s = frames[k][f];
      s.noise = 2.0;
      s.rng = 1000 + f * 2 + k;
      Rect a, b;
      scene_at(k, f, &a, &b);
      double t0 = now_us();
      s.begin();
      s.rect(a);
      s.rect(b);
      double t1 = now_us();
      s.finish();
      double t2 = now_us();
      t_render += t1 - t0;
      t_noise += t2 - t1;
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
  printf("BENCH tracker.stereo_frame_8corners_us_median %.1f us\n", us[us.size() / 2]);
  printf("BENCH tracker.stereo_frame_8corners_us_p99 %.1f us\n", us[us.size() * 99 / 100]);
  printf("BENCH tracker.stereo_frame_8corners_lost %d count\n", lost);
  for (double s : {0.0, 5.0, 10.0}) {
    double ms;
    printf("BENCH tracker.corner_rms_sigma%g_contrast60 %.4f px\n", s, corner_rms(s, &ms));
    printf("BENCH tracker.corner_reported_sigma_rms_sigma%g %.4f px\n", s, ms);
  }
  printf("BENCH tracker.max_speed_no_predictor %.0f px/s\n", max_speed(false));
  printf("BENCH tracker.max_speed_predictor %.0f px/s\n", max_speed(true));
  printf("BENCH render.scene_640x480_ms %.3f ms\n", t_render / (2 * nf) / 1000);
  printf("BENCH render.noise_quantise_640x480_ms %.3f ms\n", t_noise / (2 * nf) / 1000);
  return 0;
}
