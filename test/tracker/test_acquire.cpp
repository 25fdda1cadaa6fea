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

#include "he/geom.h"
#include "he/time.h"
#include "scene.h"
#include "trk_acquire.h"
#include "trk_config.h"

extern "C" {
#include "sim_world.h"
}

#include "check_main.h"  // after the C++ headers: check.h defines a macro fail()

/* Before any test forks (check_main.h). */
void he_check_setup(void)
{
  setvbuf(stdout, nullptr, _IOLBF, 0);  // whole lines from the forked tests
}

namespace {

const double kPi = 3.14159265358979323846;

std::string build_dir()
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
// the pairs. The tool pose is the FK of [arm] home_deg (plant_sim builds the arm there), moved
// by base_mm (NULL = none) for both pairs.
void render(const char *scene, const std::vector<std::string> &extra, const double jog_mm[3],
            Rendered *r, const double *base_mm = nullptr)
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
  for (int i = 0; i < 3 && base_mm; i++) T[0].p[i] += base_mm[i];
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
  double rv[3], R[9], c[3];
  for (int i = 0; i < 3; i++) rv[i] = o.axis[i] / n * o.rot_deg * kPi / 180;
  he_camera_turn(R, k.R, rv);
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

START_TEST(test_acquire__screwdriver_scene)
{
  check_all_offs("config/scenes/screwdriver.ini", "config/scenes/screwdriver-tracker.ini",
                 "screwdriver");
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


// The naming rule on exact quads turned in the image: with the roll hint of their turn the
// names are the plate's at any turn; with no hint up to 44 deg either way.
START_TEST(test_acquire__naming_rule)
{
  const char *want[4] = {"bl", "br", "tr", "tl"};
  for (double roll : {0.0, 10.0, 30.0, 40.0, 44.0, -44.0, 45.0, 60.0, 90.0, 135.0, 180.0, -100.0}) {
    double r = roll * kPi / 180, rt[2] = {std::cos(r), -std::sin(r)}, dn[2] = {std::sin(r), std::cos(r)};
    const double sx[4] = {-1, 1, 1, -1}, sy[4] = {1, 1, -1, -1};  // bl br tr tl: right, down
    for (int start = 0; start < 4; start++) {
      trk::AcqQuad q;
      int idx[4];
      for (int n = 0; n < 4; n++) {   // bl, br, tr, tl run counter-clockwise on the screen
        int k = (start + 4 - n) % 4;  // store clockwise (positive area in u, v-down)
        idx[n] = k;
        q.u[k] = 200 + 45 * sx[n] * rt[0] + 30 * sy[n] * dn[0];
        q.v[k] = 150 + 45 * sx[n] * rt[1] + 30 * sy[n] * dn[1];
      }
      for (double hint : {roll, std::fabs(roll) < 44.5 ? 0.0 : roll}) {
        const char *got[4];
        trk::acq_corner_names(q, hint, got);
        for (int n = 0; n < 4; n++)
          ck_assert_msg(!strcmp(got[idx[n]], want[n]), "roll %g hint %g start %d: %s named %s",
                        roll, hint, start, want[n], got[idx[n]]);
      }
    }
  }
}
END_TEST

// The tool 50 mm higher: its top corners leave camera 0 (and stay in camera 1). They are
// reported outside the image, the others found where they are.
START_TEST(test_acquire__corner_outside_the_image)
{
  const double base[3] = {0, 0, 50}, jog[3] = {0, 3, 2};
  Rendered r;
  render("config/scene.ini", {}, jog, &r, base);
  trk::Config cfg;
  trk::Tracker t;
  std::string err;
  ck_assert(trk::config_load("config/tracker.ini", nullptr, 0, &cfg, &t, &err) == 0);
  vs_camera_t cams[2];
  nominal(kOffs[0], cams);
  trk::Image after[2] = {r.view(1, 0), r.view(1, 1)}, before[2] = {r.view(0, 0), r.view(0, 1)};
  trk::AcqResult res;
  ck_assert(trk::acquire(after, before, cams, cfg.acquire_params(), &res, &err) == 0);
  int usable = 0;
  for (const trk::AcqCorner &c : res.corners) {
    bool out = c.camera == 0 && (c.name == "tool.tl" || c.name == "tool.tr");
    printf("%s camera %d: %s %s\n", c.name.c_str(), c.camera, c.usable ? "found" : "not usable:",
           c.reason.c_str());
    ck_assert_msg(c.usable == !out, "%s camera %d usable %d", c.name.c_str(), c.camera, c.usable);
    if (out) ck_assert_msg(c.reason.find("outside the image") != std::string::npos, "%s", c.reason.c_str());
    if (!c.usable) continue;
    usable++;
    double e = std::hypot(c.u - r.u[c.camera].at(c.name), c.v - r.v[c.camera].at(c.name));
    ck_assert_msg(e < 0.2, "%s camera %d: %.3f px", c.name.c_str(), c.camera, e);
  }
  ck_assert_int_eq(usable, 14);
}
END_TEST

// Blank, noise and malformed images: no plate, every object missing with a reason, no crash.
START_TEST(test_acquire__garbage_images)
{
  vs_camera_t cams[2];
  nominal(kOffs[0], cams);
  trk::AcquireParams p;
  std::vector<uint8_t> flat(640 * 480, 40), noise(640 * 480);
  uint64_t s = 99;
  for (uint8_t &b : noise) {
    s ^= s << 13, s ^= s >> 7, s ^= s << 17;
    b = (uint8_t)(s >> 56);
  }
  for (const std::vector<uint8_t> *img : {&flat, &noise}) {
    trk::Image im;
    im.data = img->data(), im.width = 640, im.height = 480, im.stride = 640;
    trk::Image pr[2] = {im, im};
    trk::AcqResult res;
    std::string err;
    ck_assert(trk::acquire(pr, pr, cams, p, &res, &err) == 0);
    ck_assert(res.corners.empty());
    ck_assert_int_eq((int)res.missing.size(), 2);   // tool, target
    for (const auto &m : res.missing) ck_assert(!m.second.empty());
  }
  trk::Image a, b;
  a.data = flat.data(), a.width = 640, a.height = 480, a.stride = 640;
  b = a, b.width = 320, b.stride = 320;
  trk::Image p1[2] = {a, a}, p2[2] = {a, b}, p3[2] = {a, trk::Image()};
  trk::AcqResult res;
  std::string err;
  ck_assert(trk::acquire(p1, p2, cams, p, &res, &err) == -1 && err.find("differ") != std::string::npos);
  ck_assert(trk::acquire(p3, p1, cams, p, &res, &err) == -1 && err.find("camera 1") != std::string::npos);
}
END_TEST

// A click near a corner: snapped to a quad's corner; near a corner of no quad (an L-shaped
// outline): Shi-Tomasi, the arms from the local edges, two edge fits.
START_TEST(test_acquire__snap)
{
  const double jog[3] = {0, 0, 0};
  Rendered r;
  render("config/scene.ini", {}, jog, &r);
  trk::AcquireParams p;
  std::vector<trk::AcqQuad> quads;
  std::vector<trk::AcqReject> rej;
  trk::acq_detect(r.view(1, 0), 0, p, &quads, &rej);
  ck_assert_int_eq((int)quads.size(), 2);
  trk::AcqSnap sn;
  std::string why;
  double tu = r.u[0].at("tool.bl"), tv = r.v[0].at("tool.bl");
  ck_assert(trk::acq_snap(r.view(1, 0), quads, tu + 4, tv - 3, 10, p, &sn, &why) == 0);
  ck_assert(sn.quad >= 0 && std::hypot(sn.u - tu, sn.v - tv) < 0.05);
  ck_assert(trk::acq_snap(r.view(1, 0), quads, tu + 14, tv - 3, 10, p, &sn, &why) != 0);

  Scene sc;
  sc.bg = 40, sc.noise = 2;
  const double L[12] = {200.3, 200.6, 300.2, 200.6, 300.2, 260.4, 260.7, 260.4, 260.7, 320.1, 200.3, 320.1};
  sc.begin();
  sc.poly(L, 6, 200);
  sc.finish();
  struct { double x, y, a1, a2; } corners[] = {{260.7, 260.4, 0, kPi / 2}, {300.2, 200.6, kPi, kPi / 2},
                                               {200.3, 320.1, -kPi / 2, 0}};
  for (const auto &c : corners) {
    ck_assert_msg(trk::acq_snap(sc.view(), {}, c.x - 3, c.y + 2, 10, p, &sn, &why) == 0, "%s", why.c_str());
    double e = std::hypot(sn.u - c.x, sn.v - c.y);
    printf("L corner (%.1f, %.1f): snapped %.3f px away, arms %.1f %.1f deg\n", c.x, c.y, e,
           sn.angle_rad[0] * 180 / kPi, sn.angle_rad[1] * 180 / kPi);
    ck_assert(e < 0.1);
    double d1 = std::fabs(std::remainder(sn.angle_rad[0] - c.a1, 2 * kPi)) + std::fabs(std::remainder(sn.angle_rad[1] - c.a2, 2 * kPi));
    double d2 = std::fabs(std::remainder(sn.angle_rad[0] - c.a2, 2 * kPi)) + std::fabs(std::remainder(sn.angle_rad[1] - c.a1, 2 * kPi));
    ck_assert_msg(std::min(d1, d2) < 0.05, "arms %g %g", sn.angle_rad[0], sn.angle_rad[1]);
  }
  ck_assert(trk::acq_snap(sc.view(), {}, 100, 100, 10, p, &sn, &why) != 0);   // flat background
}
END_TEST

// The [acquire] keys and [acquire NAME] sections, and their errors naming file:line.
START_TEST(test_acquire__config)
{
  trk::Config cfg;
  trk::Tracker t;
  std::string err;
  ck_assert(trk::config_load("config/scenes/pose-tracker.ini", nullptr, 0, &cfg, &t, &err) == 0);
  trk::AcquireParams p = cfg.acquire_params();
  ck_assert(p.tool == "tool" && p.targets.size() == 3 && p.targets[0] == "mark_t" &&
            p.targets[1] == "mark_p" && p.targets[2] == "mark_s");
  ck_assert(p.roll_deg.at("mark_p") == 45 && p.roll_deg.at("tool") == 40);
  trk::Config c0;
  trk::Tracker t0;
  ck_assert(trk::config_load("config/tracker.ini", nullptr, 0, &c0, &t0, &err) == 0);
  p = c0.acquire_params();
  ck_assert(p.tool == "tool" && p.targets.size() == 1 && p.targets[0] == "target" && p.roll_deg.empty());
  struct { const char *text, *expect; } bad[] = {
      {"[acquire]\nbogus = 1\n", ":2: [acquire] bogus: unknown key"},
      {"[acquire]\nmin_area_px = 1\n", ":2: [acquire] min_area_px"},
      {"[acquire x]\nroll = 3\n", ":2: [acquire x] roll: unknown key"},
      {"[acquire x]\nroll_deg = 200\n", ":2: [acquire x] roll_deg"},
      {"[acquire]\ntargets = a, b\n\n[acquire c]\nroll_deg = 5\n", ":5: [acquire c] roll_deg: 'c' is neither"},
      {"[acquire]\ntargets = a, a\n", ":2: [acquire] targets: 'a' listed twice"},
      {"[acquire]\ntool = t\ntargets = b, t\n", ":3: [acquire] targets: 't'"},
      {"[acquire]\ntool = a b\n", ":2: [acquire] tool"},
      {"[acquire]\nmin_area_px = 500\nmax_area_px = 400\n", ":2: [acquire] min_area_px"},
  };
  std::string path = build_dir() + "/test/acquire-config.ini";
  for (const auto &b : bad) {
    ck_assert(write_text(path.c_str(), b.text));
    trk::Config c2;
    trk::Tracker t2;
    std::string e;
    ck_assert_msg(trk::config_load(path.c_str(), nullptr, 0, &c2, &t2, &e) != 0, "accepted: %s", b.text);
    ck_assert_msg(e.find(path + b.expect) != std::string::npos, "error '%s' lacks '%s'", e.c_str(), b.expect);
  }
  remove(path.c_str());
}
END_TEST

// handeye-acquire on PNG files: exit 0 with the configured corners as JSON; 1 with the missing
// corner named; 2 on bad input.
std::string run(const std::string &cmd, int *rc, std::string *err)
{
  std::string ef = build_dir() + "/test/acquire-stderr.txt";
  FILE *p = popen((cmd + " 2>" + ef).c_str(), "r");
  ck_assert(p);
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  int st = pclose(p);
  *rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  err->clear();
  if (FILE *f = fopen(ef.c_str(), "r")) {
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) err->append(buf, n);
    fclose(f);
  }
  remove(ef.c_str());
  return out;
}

std::string write_pairs(const Rendered &r, const std::string &tag)
{
  std::string args;
  for (int k = 0; k < 2; k++) {
    args += k ? " --after" : " --before";
    for (int c = 0; c < 2; c++) {
      std::string f = build_dir() + "/test/acquire-" + tag + "-" + (k ? "after" : "before") + std::to_string(c) + ".png";
      cv::Mat m(r.height, r.width, CV_8UC1, const_cast<uint8_t *>(r.img[k][c].data()));
      ck_assert(cv::imwrite(f, m));
      args += " " + f;
    }
  }
  return args;
}

START_TEST(test_acquire__command_line)
{
  std::string bin = build_dir() + "/bin/handeye-acquire";
  const double jog[3] = {0, 3, 2}, up[3] = {0, 0, 50};
  Rendered r, ru;
  render("config/scene.ini", {}, jog, &r);
  render("config/scene.ini", {}, jog, &ru, up);
  std::string ok = write_pairs(r, "home"), cut = write_pairs(ru, "up"), err;
  int rc;
  std::string out = run(bin + ok, &rc, &err);
  ck_assert_msg(rc == 0, "exit %d: %s", rc, err.c_str());
  int n = 0;
  for (size_t at = 0; (at = out.find("\"angles\"", at)) != std::string::npos; at++) n++;
  ck_assert_int_eq(n, 16);
  for (const char *key : {"\"name\": \"tool.bl\", \"camera\": 1", "\"objects\"", "\"moving\": true",
                          "\"missing\": []", "\"rejected\"", "\"seconds\""})
    ck_assert_msg(out.find(key) != std::string::npos, "no %s in %s", key, out.c_str());
  out = run(bin + cut, &rc, &err);
  ck_assert_int_eq(rc, 1);
  ck_assert_msg(err.find("tool.tl not found in camera 0: the quad's corner is outside the image") !=
                std::string::npos, "%s", err.c_str());
  out = run(bin + " --before nope0.png nope1.png --after nope0.png nope1.png", &rc, &err);
  ck_assert(rc == 2 && err.find("nope0.png: cannot read") != std::string::npos);
  out = run(bin + " --before x.png", &rc, &err);
  ck_assert(rc == 2);
  out = run(bin + ok + " --config config/nope.ini", &rc, &err);
  ck_assert(rc == 2 && err.find("config/nope.ini") != std::string::npos);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"acquire", "default_scene", test_acquire__default_scene, 120, NULL},
      {"acquire", "pose_scene", test_acquire__pose_scene, 120, NULL},
      {"acquire", "drive_slot_scene", test_acquire__drive_slot_scene, 120, NULL},
      {"acquire", "screwdriver_scene", test_acquire__screwdriver_scene, 120, NULL},
      {"acquire", "shipped_cameras", test_acquire__shipped_cameras, 120, NULL},
      {"acquire", "naming_rule", test_acquire__naming_rule, 30, NULL},
      {"acquire", "corner_outside_the_image", test_acquire__corner_outside_the_image, 60, NULL},
      {"acquire", "garbage_images", test_acquire__garbage_images, 60, NULL},
      {"acquire", "snap", test_acquire__snap, 60, NULL},
      {"acquire", "config", test_acquire__config, 30, NULL},
      {"acquire", "command_line", test_acquire__command_line, 120, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
