// Integration: the real handeye-tracker process over real LCM (udpm, ttl=0, port 7741). Rendered
// stereo frames in, HANDEYE_FEATURES out, checked against the exact truth; garbage frames are
// counted in HEARTBEAT's "dropped" and skipped; SIGTERM ends the process with 0.
#include <lcm/lcm.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "he/time.h"
#include "lcmtypes/handeye_features_t.h"
#include "lcmtypes/handeye_heartbeat_t.h"
#include "lcmtypes/handeye_stereo_image_t.h"
#include "lcmtypes/handeye_tracker_command_t.h"
#include "scene.h"

#include "check_main.h"  // after the C++ headers: check.h defines a macro fail()

namespace {

const char *kUrl = "udpm://239.255.76.67:7741?ttl=0&recv_buf_size=4194304";

struct Got {
  std::map<int64_t, std::vector<handeye_feature_t>> feats;   // by seq (names not kept)
  std::map<int64_t, int64_t> utime;
  std::map<int64_t, std::vector<std::string>> names;
  int64_t dropped = -1, frames = -1, lost = -1, badcmd = -1, gaps = -1;
  bool alive = false;
};

void on_features(const lcm_recv_buf_t *, const char *, const handeye_features_t *m, void *u)
{
  Got *g = static_cast<Got *>(u);
  std::vector<handeye_feature_t> v(m->features, m->features + m->nfeatures);
  std::vector<std::string> n;
  for (auto &f : v) n.push_back(f.name), f.name = nullptr;
  g->feats[m->seq] = v;
  g->names[m->seq] = n;
  g->utime[m->seq] = m->utime;
}

void on_heartbeat(const lcm_recv_buf_t *, const char *, const handeye_heartbeat_t *m, void *u)
{
  Got *g = static_cast<Got *>(u);
  if (strcmp(m->process, "handeye-tracker")) return;
  g->alive = true;
  for (int i = 0; i < m->ncounters; i++) {
    if (!strcmp(m->counter_names[i], "dropped")) g->dropped = m->counter_values[i];
    if (!strcmp(m->counter_names[i], "frames")) g->frames = m->counter_values[i];
    if (!strcmp(m->counter_names[i], "features_lost")) g->lost = m->counter_values[i];
    if (!strcmp(m->counter_names[i], "bad_commands")) g->badcmd = m->counter_values[i];
    if (!strcmp(m->counter_names[i], "seq_gaps")) g->gaps = m->counter_values[i];
  }
}

void spin(lcm_t *lcm, double seconds)
{
  int64_t end = he_mono_us() + (int64_t)(seconds * 1e6);
  while (he_mono_us() < end) lcm_handle_timeout(lcm, 20);
}

void command_corner(lcm_t *lcm, const char *name, int cam, const double xy[8], int k, int id)
{
  handeye_tracker_command_t c;
  memset(&c, 0, sizeof c);
  c.utime = he_utime_now();
  c.sender = (char *)"test_tracker_lcm";
  c.seq = id;
  c.id = id;
  c.command = HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER;
  c.name = (char *)name;
  c.camera = (int8_t)cam;
  c.x_px[0] = xy[2 * k] + 0.8;   // an operator's click, a little off
  c.y_px[0] = xy[2 * k + 1] - 0.6;
  corner_arms(xy, k, &c.angle_rad[0], &c.angle_rad[1]);
  handeye_tracker_command_t_publish(lcm, "HANDEYE_TRACKER_COMMAND", &c);
}

}  // namespace

START_TEST(test_lcm__rendered_stereo_to_features)
{
  const char *build = getenv("HANDEYE_BUILD");
  ck_assert_msg(build != nullptr, "HANDEYE_BUILD not set (run through ctest)");
  std::string exe = std::string(build) + "/bin/handeye-tracker";
  const char *cfg = "build-tmp-test-tracker-lcm.ini";
  FILE *f = fopen(cfg, "w");
  ck_assert(f);
  fputs("[feature target.tl]\ntype = corner\n[feature target.tr]\ntype = corner\n"
        "[feature target.sp]\ntype = setpoint\nc1 = target.tl\nc2 = target.tr\n"
        "[feature target.top]\ntype = line2\np1 = target.tl\np2 = target.tr\n", f);
  fclose(f);

  lcm_t *lcm = lcm_create(kUrl);
  ck_assert_msg(lcm != nullptr, "cannot join %s", kUrl);
  Got got;
  handeye_features_t_subscription_t *sf =
      handeye_features_t_subscribe(lcm, "HANDEYE_FEATURES", on_features, &got);
  handeye_heartbeat_t_subscription_t *sh =
      handeye_heartbeat_t_subscribe(lcm, "HANDEYE_HEARTBEAT", on_heartbeat, &got);

  pid_t pid = fork();
  ck_assert(pid >= 0);
  if (pid == 0) {
    execl(exe.c_str(), exe.c_str(), "--config", cfg, "--lcm-url", kUrl, (char *)nullptr);
    _exit(127);
  }
  for (int i = 0; i < 50 && !got.alive; i++) spin(lcm, 0.1);
  ck_assert_msg(got.alive, "no heartbeat from handeye-tracker within 5 s");

  // two cameras see the target at different places
  Rect r[2] = {{300.4, 250.2, 90, 94, 0.08}, {352.7, 231.9, 60, 63, -0.05}};
  double xy[2][8];
  for (int k = 0; k < 2; k++) {
    r[k].corners(xy[k]);
    command_corner(lcm, "target.tl", k, xy[k], 0, 1 + 2 * k);
    command_corner(lcm, "target.tr", k, xy[k], 1, 2 + 2 * k);
  }
  handeye_tracker_command_t c;
  memset(&c, 0, sizeof c);
  c.sender = (char *)"test_tracker_lcm";
  c.seq = 10;
  c.command = HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT;
  c.name = (char *)"target.sp";
  c.camera = -1;
  c.d1 = -0.5;   // half a disk width above the top edge (p points down in the image)
  c.d2 = 1.0;    // over target.tr
  handeye_tracker_command_t_publish(lcm, "HANDEYE_TRACKER_COMMAND", &c);
  // two bad commands: a NaN (refused by he_decode) and a setpoint command on a corner
  handeye_tracker_command_t bad = c;
  bad.d1 = NAN;
  bad.seq = 11;
  handeye_tracker_command_t_publish(lcm, "HANDEYE_TRACKER_COMMAND", &bad);
  bad.d1 = 0;
  bad.seq = 12;
  bad.name = (char *)"target.tl";
  handeye_tracker_command_t_publish(lcm, "HANDEYE_TRACKER_COMMAND", &bad);
  spin(lcm, 0.3);

  Scene sc[2];
  std::vector<std::vector<uint8_t>> frames(2);
  for (int k = 0; k < 2; k++) {
    sc[k].noise = 2.0;
    sc[k].rng = 5 + k;
  }
  handeye_stereo_image_t m;
  memset(&m, 0, sizeof m);
  m.source = (char *)"test_tracker_lcm";
  auto publish = [&](int64_t seq, int kind) {
    // kind 0 good, 1 wrong size, 2 truncated payload, 3 all black, 4 all white
    for (int k = 0; k < 2; k++) {
      sc[k].begin();
      sc[k].rect(r[k]);
      sc[k].finish();
      handeye_camera_image_t &ci = m.images[k];
      ci.camera = (int8_t)k;
      ci.pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
      ci.width = kind == 1 ? 320 : 640;
      ci.height = kind == 1 ? 240 : 480;
      ci.stride = ci.width;
      ci.size = ci.width * ci.height;
      ci.data = sc[k].img.data();
      if (kind == 3 || kind == 4) memset(sc[k].img.data(), kind == 3 ? 0 : 255, (size_t)ci.size);
    }
    m.seq = seq;
    m.utime = 1700000000000000LL + seq * 50000;
    if (kind == 2) {
      int len = handeye_stereo_image_t_encoded_size(&m);
      std::vector<uint8_t> buf((size_t)len);
      handeye_stereo_image_t_encode(buf.data(), 0, len, &m);
      lcm_publish(lcm, "HANDEYE_IMAGES", buf.data(), (unsigned)(len / 2));
    } else {
      handeye_stereo_image_t_publish(lcm, "HANDEYE_IMAGES", &m);
    }
    spin(lcm, 0.05);
  };
  int seq = 100;
  for (int i = 0; i < 10; i++) publish(seq++, 0);
  for (int kind = 1; kind <= 4; kind++) publish(seq++, kind);
  for (int i = 0; i < 5; i++) publish(seq++, 0);
  for (int i = 0; i < 30 && (got.dropped < 4 || got.frames < 15 || got.gaps < 4); i++) spin(lcm, 0.1);  // heartbeats

  ck_assert_msg(got.dropped == 4, "heartbeat dropped = %lld, want 4", (long long)got.dropped);
  ck_assert_msg(got.frames == 15, "heartbeat frames = %lld, want 15", (long long)got.frames);
  ck_assert_msg(got.lost == 0, "heartbeat features_lost = %lld", (long long)got.lost);
  ck_assert_msg(got.badcmd == 2, "heartbeat bad_commands = %lld, want 2", (long long)got.badcmd);
  ck_assert_msg(got.gaps == 4, "heartbeat seq_gaps = %lld, want 4 (the garbage frames)", (long long)got.gaps);
  for (int s = 110; s < 114; s++) ck_assert_msg(!got.feats.count(s), "garbage frame %d tracked", s);
  int checked = 0;
  for (int s = 102; s < 119; s++) {
    if (s >= 110 && s < 114) continue;
    ck_assert_msg(got.feats.count(s), "no HANDEYE_FEATURES for frame %d", s);
    ck_assert(got.utime[s] == 1700000000000000LL + s * 50000);
    const auto &v = got.feats[s];
    const auto &n = got.names[s];
    ck_assert_int_eq((int)v.size(), 4);
    ck_assert(n[0] == "target.tl" && n[1] == "target.tr" && n[2] == "target.sp" &&
              n[3] == "target.top");
    for (int k = 0; k < 2; k++) {
      for (int i = 0; i < 4; i++) ck_assert_int_eq(v[i].status[k], HANDEYE_FEATURE_T_STATUS_OK);
      for (int i = 0; i < 2; i++) {
        double e = std::hypot(v[i].u_px[k] - xy[k][2 * i], v[i].v_px[k] - xy[k][2 * i + 1]);
        ck_assert_msg(e < 0.1, "frame %d %s camera %d: %.3f px off", s, n[i].c_str(), k, e);
        ck_assert(v[i].sigma_px[k] > 0 && v[i].sigma_px[k] < 0.5);
      }
      // target.sp = c2 - 0.5 p: above target.tr by half the top edge's length
      double ex = v[1].u_px[k] - v[0].u_px[k], ey = v[1].v_px[k] - v[0].v_px[k];
      ck_assert(std::fabs(v[2].u_px[k] - (v[1].u_px[k] + 0.5 * ey)) < 1e-9);
      ck_assert(std::fabs(v[2].v_px[k] - (v[1].v_px[k] - 0.5 * ex)) < 1e-9);
      ck_assert(v[2].v_px[k] < xy[k][3] - 25);
      // target.top: both corners on it
      ck_assert(v[3].kind == HANDEYE_FEATURE_T_KIND_LINE);
      for (int i = 0; i < 2; i++)
        ck_assert(std::fabs(v[3].nx[k] * v[i].u_px[k] + v[3].ny[k] * v[i].v_px[k] - v[3].d_px[k]) < 1e-9);
    }
    checked++;
  }
  ck_assert_int_eq(checked, 13);

  kill(pid, SIGTERM);
  int status = 0;
  ck_assert(waitpid(pid, &status, 0) == pid);
  ck_assert_msg(WIFEXITED(status) && WEXITSTATUS(status) == 0, "tracker exit status %d", status);
  handeye_features_t_unsubscribe(lcm, sf);
  handeye_heartbeat_t_unsubscribe(lcm, sh);
  lcm_destroy(lcm);
  remove(cfg);
}
END_TEST

START_TEST(test_lcm__bad_config_exits_nonzero)
{
  std::string exe = std::string(getenv("HANDEYE_BUILD")) + "/bin/handeye-tracker";
  const char *cfg = "build-tmp-test-tracker-lcm-bad.ini";
  FILE *f = fopen(cfg, "w");
  fputs("[edge]\nsearch_px = -3\n", f);
  fclose(f);
  std::string cmd = exe + " --config " + cfg + " --lcm-url memq:// 2>/dev/null";
  int rc = system(cmd.c_str());
  remove(cfg);
  ck_assert(WIFEXITED(rc) && WEXITSTATUS(rc) == 2);
  cmd = exe + " --bogus 2>/dev/null";
  rc = system(cmd.c_str());
  ck_assert(WIFEXITED(rc) && WEXITSTATUS(rc) == 2);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"lcm", "rendered_stereo_to_features", test_lcm__rendered_stereo_to_features, 60, NULL},
      {"lcm", "bad_config_exits_nonzero", test_lcm__bad_config_exits_nonzero, 0, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
