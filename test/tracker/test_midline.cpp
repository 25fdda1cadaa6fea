// Check runner for the tracker's midline (trk_track.h): the centreline midway between two
// tracked side lines. The screwdriver scene (config/scenes/screwdriver.ini) rendered as plant_sim
// renders it (config/plant.ini's [camera] noise, the true cameras of config/cameras.ini), the
// corners placed at their true projections, tracked with config/scenes/screwdriver-tracker.ini:
// the screw's and the screwdriver's centrelines against the true projections of their axes, the
// points where they meet the end edges (intersection) against the true projections of those
// points; the status of a midline whose side is lost; the config's errors.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "trk_config.h"

extern "C" {
#include "sim_world.h"
}

#include "check_main.h"  // after the C++ headers: check.h defines a macro fail()

namespace {

const char *kScene = "config/scenes/screwdriver.ini";
const char *kConfig = "config/scenes/screwdriver-tracker.ini";

// The scene at the arm's home pose moved by dp_mm: frames rendered in both cameras (each frame
// its own noise) and every named corner's true W position and projection.
struct World {
  sim_world_t *w = nullptr;
  sim_tf_t T;
  std::map<std::string, std::vector<double>> p;   // name -> W, mm
  std::vector<float> work;
  uint64_t rng = 0x5eed5eedull;
  std::vector<uint8_t> img[2];

  explicit World(const double dp_mm[3])
  {
    std::string ov = std::string("sim.scene=") + kScene;
    const char *ovp[1] = {ov.c_str()};
    char err[512];
    w = sim_world_create("config/plant.ini", ovp, 1, err, sizeof err);
    ck_assert_msg(w != nullptr, "world: %s", err);
    const sim_arm_params_t *ap = sim_arm_params(sim_world_arm(w));
    sim_arm_fk(ap, ap->home_rad, &T, nullptr, nullptr);
    for (int i = 0; i < 3; i++) T.p[i] += dp_mm[i];
    char names[64][SIM_FULLNAME_MAX];
    double q[64][3];
    int n = sim_scene_points(sim_world_scene(w), &T, names, q, 64);
    for (int i = 0; i < n; i++) p[names[i]] = {q[i][0], q[i][1], q[i][2]};
    work.resize(640 * 480);
  }
  ~World() { sim_world_destroy(w); }

  void uv(int cam, const std::vector<double> &X, double out[2]) const
  {
    ck_assert_int_eq(sim_camera_project(sim_world_camera(w, cam), X.data(), out), 0);
  }
  std::vector<double> mid(const std::string &a, const std::string &b) const
  {
    const std::vector<double> &x = p.at(a), &y = p.at(b);
    return {0.5 * (x[0] + y[0]), 0.5 * (x[1] + y[1]), 0.5 * (x[2] + y[2])};
  }
  void render(trk::Image im[2])
  {
    const sim_render_params_t *rp = &sim_world_config(w)->render;
    for (int c = 0; c < 2; c++) {
      img[c].assign(640 * 480, 0);
      ck_assert_int_eq(sim_camera_render(sim_world_camera(w, c), sim_world_scene(w), &T, rp,
                                         work.data(), img[c].data(), &rng), 0);
      im[c].data = img[c].data(), im[c].width = 640, im[c].height = 480, im[c].stride = 640;
    }
  }
};

// Places every corner of obj at its true projection, arms towards its neighbours.
void place(trk::Tracker *t, const World &w, const std::string &obj)
{
  static const char *cn[4] = {"bl", "br", "tr", "tl"};
  static const int arm[4][2] = {{1, 3}, {0, 2}, {3, 1}, {2, 0}};
  for (int c = 0; c < 2; c++) {
    double uv[4][2];
    for (int k = 0; k < 4; k++) w.uv(c, w.p.at(obj + "." + cn[k]), uv[k]);
    for (int k = 0; k < 4; k++) {
      double a[2];
      for (int j = 0; j < 2; j++)
        a[j] = std::atan2(uv[arm[k][j]][1] - uv[k][1], uv[arm[k][j]][0] - uv[k][0]);
      std::string err;
      ck_assert_msg(t->init_corner(obj + "." + cn[k], c, uv[k][0], uv[k][1], a[0], a[1], &err) == 0,
                    "%s", err.c_str());
    }
  }
}

struct Tracked {
  trk::Config cfg;
  trk::Tracker t;
  handeye_features_t msg{};
  handeye_feature_t store[trk::kMaxFeatures];
  const handeye_feature_t *get(const char *name) const
  {
    for (int i = 0; i < msg.nfeatures; i++)
      if (std::string(msg.features[i].name) == name) return &msg.features[i];
    ck_abort_msg("no feature %s", name);
    return nullptr;
  }
};

void track(Tracked *k, World *w, int frames)
{
  std::string err;
  ck_assert_msg(trk::config_load(kConfig, nullptr, 0, &k->cfg, &k->t, &err) == 0, "%s", err.c_str());
  for (const char *obj : {"screw", "head", "tool"}) place(&k->t, *w, obj);
  for (int i = 0; i < frames; i++) {
    trk::Image im[2];
    w->render(im);
    k->t.process(im, 1000000 + i * 50000);
  }
  k->t.fill(&k->msg, k->store);
}

// The largest distance, px, of the true projections of the axis's two ends (the middles of the
// shaft's bottom and top edges) from the published line of f in camera c, and the angle, deg.
void axis_error(const Tracked &k, const World &w, const char *feat, const char *obj, int c,
                double *dist_px, double *angle_deg)
{
  const handeye_feature_t *f = k.get(feat);
  ck_assert_msg(f->kind == HANDEYE_FEATURE_T_KIND_LINE, "%s is not a line", feat);
  ck_assert_msg(f->status[c] == HANDEYE_FEATURE_T_STATUS_OK, "%s camera %d status %d", feat, c,
                f->status[c]);
  double a[2], b[2];
  std::string o = obj;
  w.uv(c, w.mid(o + ".bl", o + ".br"), a);
  w.uv(c, w.mid(o + ".tl", o + ".tr"), b);
  double ea = f->nx[c] * a[0] + f->ny[c] * a[1] - f->d_px[c];
  double eb = f->nx[c] * b[0] + f->ny[c] * b[1] - f->d_px[c];
  *dist_px = std::max(std::fabs(ea), std::fabs(eb));
  *angle_deg = std::fabs(std::atan((eb - ea) / std::hypot(b[0] - a[0], b[1] - a[1]))) * 180 / M_PI;
  // the direction runs as the sides do (bottom to top) and the point is near the bottom middle
  double tu = f->ny[c], tv = -f->nx[c];
  ck_assert_msg(tu * (b[0] - a[0]) + tv * (b[1] - a[1]) > 0, "%s camera %d runs top to bottom", feat, c);
  ck_assert_msg(std::hypot(f->u_px[c] - a[0], f->v_px[c] - a[1]) < 0.5,
                "%s camera %d point (%.2f, %.2f) not at the bottom middle (%.2f, %.2f)", feat, c,
                f->u_px[c], f->v_px[c], a[0], a[1]);
  ck_assert_msg(f->sigma_px[c] > 0 && f->sigma_px[c] < 0.2, "%s camera %d sigma %g", feat, c,
                f->sigma_px[c]);
}

}  // namespace

// Both centrelines within 0.1 px and 0.05 deg of the true projected axes, at home and with the
// screwdriver moved 98 mm towards the screw (its tip above the head).
START_TEST(test_midline__rendered_axes)
{
  const double moves[2][3] = {{0, 0, 0}, {0, -90, -40}};
  for (const auto &dp : moves) {
    World w(dp);
    Tracked k;
    track(&k, &w, 4);
    for (int c = 0; c < 2; c++)
      for (const char *obj : {"screw", "tool"}) {
        std::string feat = std::string(obj) + ".axis";
        double d, ang;
        axis_error(k, w, feat.c_str(), obj, c, &d, &ang);
        printf("midline %s camera %d (tool moved %g, %g, %g mm): %.4f px, %.4f deg, sigma %.4f px\n",
               feat.c_str(), c, dp[0], dp[1], dp[2], d, ang, k.get(feat.c_str())->sigma_px[c]);
        ck_assert_msg(d < 0.1 && ang < 0.05, "%s camera %d: %.3f px, %.3f deg off the true axis",
                      feat.c_str(), c, d, ang);
      }
  }
}
END_TEST

// The points where the centrelines meet the end edges (intersection) within 0.1 px of the true
// projections of the 3-D points: the middles of the head's top edge, of the shaft's bottom edge
// and of the screwdriver's tip edge.
START_TEST(test_midline__rendered_intersections)
{
  const double dp[3] = {0, -90, -40};
  World w(dp);
  Tracked k;
  track(&k, &w, 4);
  const char *feat[3] = {"head.sp", "screw.sp", "tool.tip"};
  const char *ends[3][2] = {{"head.tl", "head.tr"}, {"screw.bl", "screw.br"}, {"tool.bl", "tool.br"}};
  for (int i = 0; i < 3; i++)
    for (int c = 0; c < 2; c++) {
      const handeye_feature_t *f = k.get(feat[i]);
      ck_assert_int_eq(f->kind, HANDEYE_FEATURE_T_KIND_POINT);
      ck_assert_int_eq(f->status[c], HANDEYE_FEATURE_T_STATUS_OK);
      double uv[2];
      w.uv(c, w.mid(ends[i][0], ends[i][1]), uv);
      double e = std::hypot(f->u_px[c] - uv[0], f->v_px[c] - uv[1]);
      printf("intersection %s camera %d: %.4f px, sigma %.4f px\n", feat[i], c, e, f->sigma_px[c]);
      ck_assert_msg(e < 0.1, "%s camera %d: %.3f px off", feat[i], c, e);
      ck_assert_msg(f->sigma_px[c] > 0 && f->sigma_px[c] < 0.2, "%s sigma %g", feat[i], f->sigma_px[c]);
    }
}
END_TEST

// A side lost in one camera loses the midline there (input lost); the other camera's and the
// other shaft's stay OK; placed again, it is OK again.
START_TEST(test_midline__status_follows_the_sides)
{
  const double dp[3] = {0, 0, 0};
  World w(dp);
  Tracked k;
  track(&k, &w, 2);
  std::string err;
  ck_assert(k.t.remove("screw.tl", 1, &err) == 0);
  trk::Image im[2];
  w.render(im);
  k.t.process(im, 2000000);
  k.t.fill(&k.msg, k.store);
  ck_assert_int_eq(k.get("screw.left")->status[1], HANDEYE_FEATURE_T_STATUS_LOST);
  ck_assert_int_eq(k.get("screw.axis")->status[1], HANDEYE_FEATURE_T_STATUS_LOST);
  ck_assert_int_eq(k.get("screw.axis")->status[0], HANDEYE_FEATURE_T_STATUS_OK);
  ck_assert_int_eq(k.get("tool.axis")->status[1], HANDEYE_FEATURE_T_STATUS_OK);
  ck_assert_int_eq(k.get("head.sp")->status[1], HANDEYE_FEATURE_T_STATUS_LOST);   // on the axis
  ck_assert_int_eq(k.get("tool.tip")->status[1], HANDEYE_FEATURE_T_STATUS_OK);
  const trk::Feature *ax = k.t.get(k.t.find("screw.axis"));
  ck_assert_int_eq(ax->cam[1].reason, trk::LR_INPUT_LOST);
  ck_assert_str_eq(trk::kind_name(ax->kind), "midline");
  ck_assert(k.t.remove("screw.axis", 1, &err) != 0 && err.find("derived") != std::string::npos);
  place(&k.t, w, "screw");
  w.render(im);
  k.t.process(im, 2050000);
  k.t.fill(&k.msg, k.store);
  ck_assert_int_eq(k.get("screw.axis")->status[1], HANDEYE_FEATURE_T_STATUS_OK);
}
END_TEST

namespace {

// Loads a config of the given feature sections; returns the error ("" when it loads).
std::string load_text(const std::string &features)
{
  std::string path = std::string(getenv("HANDEYE_BUILD") ? getenv("HANDEYE_BUILD") : "build") +
                     "/test/midline_config.ini";
  FILE *f = fopen(path.c_str(), "w");
  ck_assert(f != nullptr);
  fprintf(f, "[feature a.bl]\ntype = corner\n[feature a.br]\ntype = corner\n"
             "[feature a.tl]\ntype = corner\n[feature a.tr]\ntype = corner\n"
             "[feature a.left]\ntype = line2\np1 = a.bl\np2 = a.tl\n"
             "[feature a.right]\ntype = line2\np1 = a.br\np2 = a.tr\n"
             "[feature a.edge]\ntype = line\n%s", features.c_str());
  fclose(f);
  trk::Config cfg;
  trk::Tracker t;
  std::string err;
  int r = trk::config_load(path.c_str(), nullptr, 0, &cfg, &t, &err);
  return r == 0 ? "" : err;
}

// The config loads.
void loads(const std::string &features)
{
  std::string e = load_text(features);
  ck_assert_msg(e.empty(), "%s", e.c_str());
}

}  // namespace

// Two lines or line2 load; a corner, a missing side, the keys of another kind are errors naming
// file:line, the section and the key.
START_TEST(test_midline__config)
{
  loads("[feature a.axis]\ntype = midline\nl1 = a.left\nl2 = a.right\n");
  loads("[feature a.axis]\ntype = midline\nl1 = a.left\nl2 = a.edge\n");
  std::string e = load_text("[feature a.axis]\ntype = midline\nl1 = a.bl\nl2 = a.right\n");
  ck_assert_msg(e.find("midline_config.ini:21: [feature a.axis] l1: 'a.bl' is a corner; a midline needs two lines") !=
                    std::string::npos, "%s", e.c_str());
  e = load_text("[feature a.axis]\ntype = midline\nl1 = a.left\n");
  ck_assert_msg(e.find("[feature a.axis] l2: missing") != std::string::npos, "%s", e.c_str());
  e = load_text("[feature a.axis]\ntype = midline\np1 = a.left\np2 = a.right\n");
  ck_assert_msg(e.find("[feature a.axis] p1: a midline names its references l1, l2") !=
                    std::string::npos, "%s", e.c_str());
  e = load_text("[feature a.sp]\ntype = setpoint\nl1 = a.bl\nl2 = a.br\n");
  ck_assert_msg(e.find("[feature a.sp] l1: a setpoint names its references c1, c2") !=
                    std::string::npos, "%s", e.c_str());
  loads("[feature a.axis]\ntype = midline\nl1 = a.left\nl2 = a.right\n"
                             "[feature a.x]\ntype = intersection\nl1 = a.axis\nl2 = a.edge\n");
  e = load_text("[feature a.x]\ntype = intersection\nl1 = a.left\nl2 = a.tr\n");
  ck_assert_msg(e.find("[feature a.x] l2: 'a.tr' is a corner; an intersection needs two lines") !=
                    std::string::npos, "%s", e.c_str());
  e = load_text("[feature a.axis]\ntype = midline\nl1 = a.left\nl2 = a.right\n"
                "[feature a.m]\ntype = midline\nl1 = a.axis\nl2 = a.edge\n");
  ck_assert_msg(e.find("l1: 'a.axis' is a midline; a midline needs two lines or line2") !=
                    std::string::npos, "%s", e.c_str());
  e = load_text("[feature a.axis]\ntype = midline\nl1 = a.left\nl2 = a.nope\n");
  ck_assert_msg(e.find("l2: no feature 'a.nope'") != std::string::npos, "%s", e.c_str());
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"midline", "rendered_axes", test_midline__rendered_axes, 120, NULL},
      {"midline", "rendered_intersections", test_midline__rendered_intersections, 120, NULL},
      {"midline", "status_follows_the_sides", test_midline__status_follows_the_sides, 60, NULL},
      {"midline", "config", test_midline__config, 30, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
