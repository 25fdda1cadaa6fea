// Rendered test scenes with exact truth (render/): a rotated rectangle ("floppy") of one grey
// on a background of another, optionally blurred and with Gaussian noise.
#ifndef TEST_TRACKER_SCENE_H
#define TEST_TRACKER_SCENE_H
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "hr/render.h"
#include "trk_edge.h"

struct Rect {
  double cx, cy, w, h, rot;  // centre, size (px), rotation (rad)
  // corners in order tl, tr, br, bl (before rotation: top = -y)
  void corners(double xy[8]) const
  {
    const double sx[4] = {-0.5, 0.5, 0.5, -0.5}, sy[4] = {-0.5, -0.5, 0.5, 0.5};
    double c = std::cos(rot), s = std::sin(rot);
    for (int k = 0; k < 4; k++) {
      double x = sx[k] * w, y = sy[k] * h;
      xy[2 * k] = cx + c * x - s * y;
      xy[2 * k + 1] = cy + s * x + c * y;
    }
  }
};

struct Scene {
  int w = 640, h = 480;
  double bg = 100, fg = 160, blur = 0, noise = 0;
  std::vector<float> f;
  std::vector<uint8_t> img;
  uint64_t rng = 1;
  Scene(int w_ = 640, int h_ = 480) : w(w_), h(h_), f((size_t)w_ * h_), img((size_t)w_ * h_) {}
  // A 640 x 480 scene with Gaussian noise of sigma grey levels.
  static Scene noisy(double sigma)
  {
    Scene sc;
    sc.noise = sigma;
    return sc;
  }
  void begin() { hr_f32_fill(f.data(), w, h, w, bg); }
  void poly(const double *xy, int n, double grey) { hr_f32_polygon(f.data(), w, h, w, xy, n, grey); }
  void rect(const Rect &r) { double xy[8]; r.corners(xy); poly(xy, 4, fg); }
  // The background and one rectangle, finished (blur, noise, 8 bit).
  void draw(const Rect &r) { begin(); rect(r); finish(); }
  void finish()
  {
    if (blur > 0) hr_f32_blur(f.data(), w, h, w, blur);
    if (noise > 0) hr_f32_noise(f.data(), w, h, w, noise, &rng);
    hr_f32_to_gray8(f.data(), w, h, w, img.data(), w);
  }
  trk::Image view() const { trk::Image v; v.data = img.data(); v.width = w; v.height = h; v.stride = w; return v; }
};

// The moving rectangle of the long runs: its corner tl near an ellipse of radii 150 x 100 px
// about the image centre, the rectangle's centre advanced `speed` px per frame along it, its
// rotation swinging over -0.05 .. 0.85 rad (the arms through 45 degrees, where image rows
// cross both arms near the corner).
struct EllipsePath {
  double phi = 0;
  Rect at(int frame) const
  {
    return Rect{320 + 150 * std::cos(phi) + 45, 240 + 100 * std::sin(phi) + 47, 90, 94,
                0.4 + 0.45 * std::sin(0.02 * frame)};
  }
  void advance(double speed) { phi += speed / std::hypot(150 * std::sin(phi), 100 * std::cos(phi)); }
};

// The motion of the speed tests: the rectangle's centre on a circle of radius R about the image
// centre (its y scaled by ys), starting R px right of it (drawn into sc on construction), at
// `speed` px per frame, reached over `ramp` frames (0: from the first frame).
struct CirclePath {
  double R, ys, phi = 0;
  Rect r;
  CirclePath(Scene &sc, double R_, double ys_ = 1.0) : R(R_), ys(ys_), r{320 + R_, 240, 90, 94, 0.2}
  {
    sc.draw(r);
  }
  // Advances to frame f (1, 2, ...) and draws the rectangle there into sc.
  const Rect &step(Scene &sc, int f, double speed, int ramp)
  {
    double v = ramp ? speed * std::fmin(1.0, (double)f / ramp) : speed;
    phi += v / R;
    r.cx = 320 + R * std::cos(phi);
    r.cy = 240 + ys * R * std::sin(phi);
    sc.draw(r);
    return r;
  }
};

// Writes text to path; false if the file cannot be written.
inline bool write_text(const char *path, const char *text)
{
  FILE *f = std::fopen(path, "w");
  if (!f) return false;
  bool ok = std::fputs(text, f) >= 0;
  return std::fclose(f) == 0 && ok;
}

// Arm directions (rad) leaving corner k (0 tl, 1 tr, 2 br, 3 bl) towards its two neighbours.
inline void corner_arms(const double xy[8], int k, double *a1, double *a2)
{
  int n1 = (k + 1) % 4, n2 = (k + 3) % 4;
  *a1 = std::atan2(xy[2 * n1 + 1] - xy[2 * k + 1], xy[2 * n1] - xy[2 * k]);
  *a2 = std::atan2(xy[2 * n2 + 1] - xy[2 * k + 1], xy[2 * n2] - xy[2 * k]);
}
#endif
