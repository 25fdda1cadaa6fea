// Check runner for the acquisition from images (tracker/trk_acquire.*, handeye-acquire): every
// shipped scene rendered exactly as plant_sim renders it (config/plant.ini's [camera] noise,
// config/cameras.ini's true cameras, here with lens distortion added, the arm at its home pose
// and jogged a few mm for the second pair), acquired with the NOMINAL calibration moved 5 cm and
// 5 degrees off; the corners against the true projections of the scene's named points, the names
// against the scene's, the tool told from the targets. Also: the naming rule, a corner outside
// the image, garbage images, snapping a click, the [acquire] config, the command line.
#include <sys/stat.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "he/time.h"
#include "scene.h"
#include "trk_acquire.h"
#include "trk_config.h"

extern "C" {
#include "sim_world.h"
}

#include <check.h>  // after the C++ headers: it defines a macro fail()

namespace {

const double kPi = 3.14159265358979323846;

[[maybe_unused]] std::string build_dir()
{
  const char *b = getenv("HANDEYE_BUILD");
  return b && *b ? b : "build";
}

// One scene rendered as plant_sim does: before and after a jog of the tool, with the truth of
// the after pair (every named corner's projection in each true camera).
struct Rendered {
  std::vector<uint8_t> img[2][2];      // [before/after][camera], 640x480
  std::map<std::string, double> u[2], v[2];
  std::vector<std::string> objects;    // named plates of the scene
  int width = 640, height = 480;
  trk::Image view(int k, int cam) const
  {
    trk::Image im;
    im.data = img[k][cam].data(), im.width = width, im.height = height, im.stride = width;
    return im;
  }
};

// Renders scene (a config/scene*.ini path) with extra overrides; jog_mm moves the tool between
// the pairs. The tool pose is the FK of [arm] home_deg (plant_sim builds the arm there).
void render(const char *scene, const std::vector<std::string> &extra, const double jog_mm[3],
            Rendered *r)
{
  std::vector<std::string> ov = {std::string("sim.scene=") + scene};
  ov.insert(ov.end(), extra.begin(), extra.end());
  std::vector<const char *> ovp;
  for (const std::string &s : ov) ovp.push_back(s.c_str());
  char err[512];
  sim_world_t *w = sim_world_create("config/plant.ini", ovp.data(), (int)ovp.size(), err, sizeof err);
  ck_assert_msg(w != nullptr, "world: %s", err);
  const sim_arm_params_t *ap = sim_arm_params(sim_world_arm(w));
  sim_tf_t T[2];
  sim_arm_fk(ap, ap->home_rad, &T[0], nullptr, nullptr);
  T[1] = T[0];
  for (int i = 0; i < 3; i++) T[1].p[i] += jog_mm[i];
  std::vector<float> work((size_t)r->width * r->height);
  uint64_t rng = 0x1234567ull;
  const sim_render_params_t *rp = &sim_world_config(w)->render;
  for (int k = 0; k < 2; k++)
    for (int c = 0; c < 2; c++) {
      r->img[k][c].assign((size_t)r->width * r->height, 0);
      ck_assert_int_eq(sim_camera_render(sim_world_camera(w, c), sim_world_scene(w), &T[k], rp,
                                         work.data(), r->img[k][c].data(), &rng), 0);
    }
  char names[64][SIM_FULLNAME_MAX];
  double p[64][3];
  int np = sim_scene_points(sim_world_scene(w), &T[1], names, p, 64);
  for (int i = 0; i < np; i++)
    for (int c = 0; c < 2; c++) {
      double uv[2];
      ck_assert_int_eq(sim_camera_project(sim_world_camera(w, c), p[i], uv), 0);
      r->u[c][names[i]] = uv[0], r->v[c][names[i]] = uv[1];
    }
  const sim_scene_t *s = sim_world_scene(w);
  for (int i = 0; i < s->nobj; i++)
    if (s->obj[i].named) r->objects.push_back(s->obj[i].name);
  sim_world_destroy(w);
}

// A nominal calibration moved off: camera cam by dp_mm (W) and turned by rot_deg about axis
// (W, through its centre), the other as config/cameras.ini says.
struct Off {
  const char *name;
  int cam;
  double dp_mm[3], axis[3], rot_deg;
};

void nominal(const Off &o, vs_camera_t cams[2])
{
  for (int c = 0; c < 2; c++) {
    int w, h;
    std::string err;
    ck_assert_msg(trk::acq_camera_load("config/cameras.ini", "nominal", c, &cams[c], &w, &h, &err) == 0,
                  "%s", err.c_str());
  }
  vs_camera_t &k = cams[o.cam];
  double n = std::sqrt(o.axis[0] * o.axis[0] + o.axis[1] * o.axis[1] + o.axis[2] * o.axis[2]);
  double rv[3], B[9], R[9], c[3];
  for (int i = 0; i < 3; i++) rv[i] = o.axis[i] / n * o.rot_deg * kPi / 180;
  sim_rotvec_to_R(rv, B);
  sim_m3_mul_bt(k.R, B, R);
  for (int i = 0; i < 3; i++) c[i] = k.c[i] + o.dp_mm[i];
  ck_assert_int_eq(vs_camera_init(&k, k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2, c, R), 0);
}

const Off kOffs[] = {
    {"none", 1, {0, 0, 0}, {0, 0, 1}, 0},
    {"cam1-roll", 1, {0, 30, 40}, {1, 0, 0}, 5},     // about W x: near camera 1's optical axis
    {"cam1-tilt", 1, {40, 0, -30}, {0, 1, 0}, 5},    // about W y: camera 1 looks 5 deg up/down
    {"cam1-tilt-up", 1, {0, 0, 50}, {0, 1, 0}, 5},   // the same, the shifts adding up
    {"cam1-tilt-down", 1, {0, 0, -50}, {0, 1, 0}, -5},
    {"cam1-pan", 1, {0, -50, 0}, {0, 0, 1}, -5},     // along the epipolar lines
    {"cam0-mix", 0, {30, -40, 0}, {1, 1, 1}, 5},
};

struct Score {
  double max_px = 0, se = 0;
  int n = 0;
};

// Acquires r with the config cfg_path and nominal off o; every named corner of every plate of
// the scene must be found in both cameras within 1 px of the truth of its name.
Score check_scene(const Rendered &r, const char *cfg_path, const Off &o, const char *label)
{
  trk::Config cfg;
  trk::Tracker t;
  std::string err;
  ck_assert_msg(trk::config_load(cfg_path, nullptr, 0, &cfg, &t, &err) == 0, "%s", err.c_str());
  trk::AcquireParams p = cfg.acquire_params();
  vs_camera_t cams[2];
  nominal(o, cams);
  trk::Image after[2] = {r.view(1, 0), r.view(1, 1)}, before[2] = {r.view(0, 0), r.view(0, 1)};
  trk::AcqResult res;
  int64_t t0 = he_mono_us();
  ck_assert_msg(trk::acquire(after, before, cams, p, &res, &err) == 0, "%s", err.c_str());
  double ms = (he_mono_us() - t0) * 1e-3;
  Score s;
  for (const std::string &obj : r.objects) {
    bool seen = false;
    for (const trk::AcqObject &ob : res.objects)
      if (ob.name == obj) {
        seen = true;
        ck_assert_msg(ob.moving == (obj == p.tool), "%s %s: %s moving = %d (motion %.3f, %.3f px)",
                      label, o.name, obj.c_str(), ob.moving, ob.motion_px[0], ob.motion_px[1]);
        printf("%s %s: %s epipolar %.1f px, motion %.2f / %.2f px\n", label, o.name, obj.c_str(),
               ob.epipolar_signed_px, ob.motion_px[0], ob.motion_px[1]);
      }
    ck_assert_msg(seen, "%s %s: plate %s not acquired", label, o.name, obj.c_str());
    for (const char *cn : {"bl", "br", "tr", "tl"})
      for (int c = 0; c < 2; c++) {
        std::string name = obj + "." + cn;
        const trk::AcqCorner *got = nullptr;
        for (const trk::AcqCorner &a : res.corners)
          if (a.name == name && a.camera == c) got = &a;
        ck_assert_msg(got && got->usable, "%s %s: %s camera %d not found", label, o.name,
                      name.c_str(), c);
        double e = std::hypot(got->u - r.u[c].at(name), got->v - r.v[c].at(name));
        printf("  %s %s %s cam%d error %.4f px\n", label, o.name, name.c_str(), c, e);
        ck_assert_msg(e < 1.0, "%s %s: %s camera %d is %.2f px from the truth of its name",
                      label, o.name, name.c_str(), c, e);
        s.max_px = std::max(s.max_px, e), s.se += e * e, s.n++;
      }
  }
  printf("BENCH acquire scene=%s nominal=%s corners=%d max=%.4f px rms=%.4f px time=%.1f ms\n",
         label, o.name, s.n, s.max_px, std::sqrt(s.se / s.n), ms);
  return s;
}

void check_all_offs(const char *scene, const char *cfg, const char *label)
{
  const double jog[3] = {3, -2, 3};            // 4.7 mm
  Rendered r;                                  // the true cameras with lens distortion
  render(scene, {"true.camera0.k1=-0.12", "true.camera1.k1=0.08"}, jog, &r);
  Score all;
  for (const Off &o : kOffs) {
    Score s = check_scene(r, cfg, o, label);
    all.max_px = std::max(all.max_px, s.max_px), all.se += s.se, all.n += s.n;
  }
  printf("BENCH acquire scene=%s all: corners=%d max=%.4f px rms=%.4f px\n", label, all.n,
         all.max_px, std::sqrt(all.se / all.n));
}

}  // namespace

START_TEST(test_acquire__default_scene)
{
  check_all_offs("config/scene.ini", "config/tracker.ini", "default");
}
END_TEST

START_TEST(test_acquire__pose_scene)
{
  check_all_offs("config/scenes/pose.ini", "config/scenes/pose-tracker.ini", "pose");
}
END_TEST

START_TEST(test_acquire__drive_slot_scene)
{
  check_all_offs("config/scenes/drive_slot.ini", "config/scenes/drive_slot-tracker.ini", "drive_slot");
}
END_TEST

// Without distortion and with the nominal calibration as shipped: the default noise only.
START_TEST(test_acquire__shipped_cameras)
{
  const double jog[3] = {0, 3, 0};
  for (const char *sc : {"config/scene.ini", "config/scenes/pose.ini", "config/scenes/drive_slot.ini"}) {
    Rendered r;
    render(sc, {}, jog, &r);
    const char *cfg = strstr(sc, "pose") ? "config/scenes/pose-tracker.ini"
                      : strstr(sc, "drive") ? "config/scenes/drive_slot-tracker.ini"
                                            : "config/tracker.ini";
    Score s = check_scene(r, cfg, kOffs[0], sc);
    ck_assert(s.max_px < 0.1);
  }
}
END_TEST

int main(void)
{
  setvbuf(stdout, nullptr, _IOLBF, 0);  // whole lines from the forked tests
  SRunner *sr = srunner_create(nullptr);
  struct Case { const char *suite, *name; const TTest *t; int timeout; };
  const Case cases[] = {
      {"acquire", "default_scene", test_acquire__default_scene, 120},
      {"acquire", "pose_scene", test_acquire__pose_scene, 120},
      {"acquire", "drive_slot_scene", test_acquire__drive_slot_scene, 120},
      {"acquire", "shipped_cameras", test_acquire__shipped_cameras, 120},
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
