// handeye-view — the operator's window (docs/tracker.md, "The operator's window"): both cameras
// live from HANDEYE_IMAGES, the tracked features from HANDEYE_FEATURES and the daemon's state
// from HANDEYE_STATUS over them; a click places a tracker corner (snapped, named, proposed in
// the other camera); keys stop, clear and hold the daemon. --snapshot FILE writes the first
// complete picture (both images, features drawn) as PNG and exits.
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "he/log.h"
#include "he/proc.h"
#include "he/time.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "trk_config.h"
#include "view_bus.h"
#include "view_cmd.h"
#include "view_draw.h"
#include "view_pick.h"

namespace {

const char kWindow[] = "handeye-view";

const char usage[] =
    "usage: handeye-view [--lcm-url URL] [--images-url URL] [--prefix P] [--cameras FILE]\n"
    "                    [--config FILE] [--set SECTION.KEY=VALUE]... [--scale S] [--max-fps F]\n"
    "                    [--snapshot FILE [--snapshot-after S]] [--timeout S] [--help] [--version]\n"
    "  The operator's window: both cameras (HANDEYE_IMAGES on --images-url, default\n"
    "  $HANDEYE_IMAGES_URL or the bus), the tracked features (HANDEYE_FEATURES) and the daemon's\n"
    "  state (HANDEYE_STATUS). Click near a corner: a tracker corner is placed there (snapped,\n"
    "  named) and the same corner proposed in the other camera. Keys: Enter accept the proposal,\n"
    "  Backspace drop it, n type the next name, r naming reference, s stop, c clear, h hold,\n"
    "  q or Esc quit. --config: tracker config ([acquire], setpoints; default config/tracker.ini),\n"
    "  --cameras: nominal calibration (default config/cameras.ini). --snapshot FILE: write the\n"
    "  first picture with both images and features as PNG (--snapshot-after S: the first one S s\n"
    "  after that), then exit 0 (1 after --timeout S, default 30 + S).\n";

struct Opts {
  std::string images_url;
  const char *prefix = nullptr, *cameras = "config/cameras.ini", *snapshot = nullptr;
  double scale = 1.0, max_fps = 30.0, timeout_s = -1, snapshot_after_s = 0;
  bool bad = false;
};

int extra_opt(int argc, char **argv, int i, void *user)
{
  Opts *o = static_cast<Opts *>(user);
  const char *a = argv[i];
  if (i + 1 >= argc) return 0;
  const char *v = argv[i + 1];
  char *end = nullptr;
  if (!strcmp(a, "--images-url")) return o->images_url = v, 2;
  if (!strcmp(a, "--prefix")) return o->prefix = v, 2;
  if (!strcmp(a, "--cameras")) return o->cameras = v, 2;
  if (!strcmp(a, "--snapshot")) return o->snapshot = v, 2;
  double *num = !strcmp(a, "--scale") ? &o->scale : !strcmp(a, "--max-fps") ? &o->max_fps
                : !strcmp(a, "--timeout") ? &o->timeout_s
                : !strcmp(a, "--snapshot-after") ? &o->snapshot_after_s : nullptr;
  if (!num) return 0;
  *num = strtod(v, &end);
  if (!end || *end || !std::isfinite(*num)) o->bad = true;
  return 2;
}

struct App {
  Opts o;
  trk::Config cfg;
  trk::Tracker tracker;
  view::Bus bus;
  view::Sender tx;
  view::Picker pick;
  view::Layout L;
  std::vector<std::string> setpoints, tool_corners;
  cv::Mat grey[2], canvas;
  int64_t frame_seq = -1, frame_utime = 0, frames_drawn = 0, last_draw = 0, last_changes = -1;
  int64_t first_complete = 0;     // when a picture first had both images and features
  bool have_image = false, layout_logged = false, typing = false, quit = false, dirty = true;
  std::string typed, bus_url, img_url;
  std::deque<cv::Point> clicks;
  view::Rate draw_rate;
  double draw_ms = 0, cpu_pct = 0;
  int64_t cpu_wall0 = 0, cpu_used0 = 0;
};

int64_t cpu_used_us()
{
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return (int64_t)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) * 1000000 + ru.ru_utime.tv_usec +
         ru.ru_stime.tv_usec;
}

void on_mouse(int event, int x, int y, int, void *user)
{
  if (event == cv::EVENT_LBUTTONDOWN) static_cast<App *>(user)->clicks.emplace_back(x, y);
}

// Config, calibration, names the window needs. Returns 0 or -1 (message printed).
int setup(App *a, const he_args_t &args)
{
  std::string err;
  if (trk::config_load(args.config_path, args.overrides, args.noverrides, &a->cfg, &a->tracker,
                       &err) != 0) {
    he_error("config: %s", err.c_str());
    return -1;
  }
  trk::AcquireParams p = a->cfg.acquire_params();
  for (int i = 0; i < a->tracker.count(); i++) {
    const trk::Feature *f = a->tracker.get(i);
    if (f->kind == trk::KIND_SETPOINT) a->setpoints.push_back(f->name);
    if (f->kind == trk::KIND_CORNER && !p.tool.empty() && f->name.rfind(p.tool + ".", 0) == 0)
      a->tool_corners.push_back(f->name);
  }
  vs_camera_t cams[2];
  bool have = true;
  for (int c = 0; c < 2; c++) {
    int w, h;
    if (trk::acq_camera_load(a->o.cameras, "nominal", c, &cams[c], &w, &h, &err) != 0) {
      he_error("cameras: %s", err.c_str());
      return -1;
    }
  }
  a->pick.init(cams, have, p, a->setpoints);
  return 0;
}

// The newest image pair, if one is new and a frame is due.
bool take_frame(App *a, int64_t now)
{
  if (now - a->last_draw < (int64_t)(1e6 / std::max(a->o.max_fps, 0.1))) return false;
  handeye_stereo_image_t m;
  std::string why;
  if (a->bus.take_image(&m, &why) != 1) return false;
  const handeye_camera_image_t &i0 = m.images[0], &i1 = m.images[1];
  bool ok = i0.width == i1.width && i0.height == i1.height;
  if (ok) {
    for (int c = 0; c < 2; c++) {
      const handeye_camera_image_t &im = m.images[c];
      a->grey[c] = cv::Mat(im.height, im.width, CV_8UC1, im.data, (size_t)im.stride).clone();
    }
    a->frame_seq = m.seq, a->frame_utime = m.utime;
    if (a->L.w != i0.width || a->L.h != i0.height) a->layout_logged = false;
    a->L.w = i0.width, a->L.h = i0.height;
  }
  handeye_stereo_image_t_decode_cleanup(&m);
  if (!ok) {
    he_warn("images of the two cameras differ in size: not drawn");
    return false;
  }
  if (!a->have_image) a->pick.reference(a->grey);
  a->have_image = true;
  return true;
}

std::string header_text(const App &a, int64_t now)
{
  char h[320];
  double age = a.have_image ? (he_utime_now() - a.frame_utime) * 1e-3 : 0;
  snprintf(h, sizeof h,
           "handeye-view  %.1f fps  draw %.1f ms  cpu %.0f%%  |  images %.1f Hz  features %.1f Hz"
           "  |  frame %lld, %.0f ms old  |  bad messages %lld",
           a.draw_rate.hz(now), a.draw_ms, a.cpu_pct, a.bus.image_hz(now), a.bus.features_hz(now),
           (long long)a.frame_seq, age, (long long)a.bus.bad_messages());
  return h;
}

std::vector<std::pair<std::string, cv::Scalar>> status_lines(const App &a)
{
  const view::StatusView &s = a.bus.status();
  char l1[400];
  if (!s.have) snprintf(l1, sizeof l1, "daemon: no HANDEYE_STATUS yet");
  else
    snprintf(l1, sizeof l1, "%s  skill %s  step %d/%d %s  error %.4f (%.2f px)  fault %s%s%s  %s",
             view::state_name(s.state), view::skill_name(s.skill), s.step + 1, s.nsteps,
             s.step_name.c_str(), s.error_norm, s.error_px, view::fault_name(s.fault),
             s.missing.empty() ? "" : "  missing ", s.missing.c_str(), s.message.c_str());
  cv::Scalar white(235, 235, 235), red(60, 60, 255);
  std::vector<std::pair<std::string, cv::Scalar>> out = {{l1, s.state == 4 ? red : white}};
  if (a.typing) {
    out.emplace_back("name for the next click: " + a.typed + "_   (Enter: done, Esc: cancel)", white);
  } else {
    bool tx_newer = !a.tx.message.empty() && a.tx.message_us >= a.pick.message_us;
    const std::string &m = tx_newer ? a.tx.message : a.pick.message;
    bool err = tx_newer ? a.tx.error : a.pick.error;
    std::string pend = a.tx.pending() ? "  (" + std::to_string(a.tx.pending()) + " waiting for an answer)" : "";
    out.emplace_back((m.empty() ? "click a corner to place a tracker corner" : m) + pend, err ? red : white);
  }
  return out;
}

void draw(App *a, int64_t now)
{
  int64_t t0 = he_mono_us();
  view::draw_images(&a->canvas, a->L, a->grey);
  view::draw_features(&a->canvas, a->L, a->bus.features(), a->setpoints, a->bus.status());
  view::draw_pick(&a->canvas, a->L, a->pick.placed, a->pick.proposal);
  if (!a->have_image)
    cv::putText(a->canvas, "waiting for HANDEYE_IMAGES on " + a->img_url, cv::Point(20, 80),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(235, 235, 235), 1, cv::LINE_8);
  view::draw_text(&a->canvas, a->L, header_text(*a, now), status_lines(*a));
  cv::imshow(kWindow, a->canvas);
  a->draw_ms = (he_mono_us() - t0) * 1e-3;
  a->draw_rate.tick(now);
  a->last_draw = now;
  a->frames_drawn++;
  a->dirty = false;
  if (a->have_image && !a->layout_logged) {
    he_info("window %dx%d: camera 0 at (%d, %d), camera 1 at (%d, %d), scale %g", a->L.width(),
            a->L.height(), a->L.origin_x(0), a->L.header, a->L.origin_x(1), a->L.header, a->L.scale);
    a->layout_logged = true;
  }
}

void hold(App *a)
{
  std::string s = a->tool_corners.empty() ? "" : a->tool_corners.front();
  std::string tool = a->cfg.acquire_params().tool;
  for (const view::FeatView &f : a->bus.features()) {
    bool sp = false;
    for (const std::string &n : a->setpoints) sp = sp || n == f.name;
    if (s.empty() && !sp && f.kind == 0 && !tool.empty() && f.name.rfind(tool + ".", 0) == 0) s = f.name;
  }
  if (s.empty()) {
    a->tx.message = "hold: no corner of the tool '" + tool + "' is known (config or FEATURES)";
    a->tx.error = true;
    a->tx.message_us = he_mono_us();
    return;
  }
  a->tx.skill(HANDEYE_SKILL_REQUEST_T_CMD_SKILL, HANDEYE_SKILL_REQUEST_T_SKILL_HOLD, s,
              "hold (S = " + s + ")");
}

// Qt's key codes for Return, Enter, Escape and Backspace as their ASCII codes; the rest in
// 8 bits.
int ascii_key(int k)
{
  if (k == 0x1000004 || k == 0x1000005 || (k & 0xff) == 10) return 13;
  if (k == 0x1000000) return 27;
  if (k == 0x1000003) return 8;
  return k & 0xff;
}

// A key while a feature name is typed: Return takes it, Escape drops it.
void type_key(App *a, int k)
{
  if (k == 13) a->typing = false, a->pick.next_name = a->typed;
  else if (k == 27) a->typing = false;
  else if (k == 8 && !a->typed.empty()) a->typed.pop_back();
  else if (k > ' ' && k < 127 && a->typed.size() < 63) a->typed += (char)k;
}

void key(App *a, int k)
{
  k = ascii_key(k);
  a->dirty = true;
  if (a->typing) {
    type_key(a, k);
    return;
  }
  switch (k) {
  case 'q': case 27: a->quit = true; break;
  case 's': a->tx.skill(HANDEYE_SKILL_REQUEST_T_CMD_STOP, 0, "", "stop"); break;
  case 'c': a->tx.skill(HANDEYE_SKILL_REQUEST_T_CMD_CLEAR, 0, "", "clear the fault"); break;
  case 'h': hold(a); break;
  case 13: case ' ': case 'y': a->pick.accept(&a->tx); break;
  case 8: case 'x': a->pick.cancel(); break;
  case 'n': a->typing = true, a->typed.clear(); break;
  case 'r':
    if (a->have_image) a->pick.reference(a->grey), a->pick.message = "naming reference taken",
                       a->pick.error = false, a->pick.message_us = he_mono_us();
    break;
  default: break;
  }
}

void handle_clicks(App *a)
{
  while (!a->clicks.empty()) {
    cv::Point p = a->clicks.front();
    a->clicks.pop_front();
    double u, v;
    int cam = a->L.camera_at(p.x, p.y, &u, &v);
    if (cam < 0 || !a->have_image) continue;
    he_info("click at window (%d, %d): camera %d (%.1f, %.1f)", p.x, p.y, cam, u, v);
    a->pick.click(cam, u, v, a->grey, a->frame_seq, a->bus.features(), &a->tx);
    a->dirty = true;
  }
}

void measure_cpu(App *a, int64_t now)
{
  if (now - a->cpu_wall0 < 1000000) return;
  int64_t used = cpu_used_us();
  if (a->cpu_wall0 > 0) a->cpu_pct = 100.0 * (used - a->cpu_used0) / (double)(now - a->cpu_wall0);
  a->cpu_wall0 = now, a->cpu_used0 = used;
}

// One turn of the loop; returns 0 to go on, or the exit code.
int step(App *a, int64_t start)
{
  if (a->bus.handle(5, -1) < 0) {
    he_error("LCM receive failed");
    return 1;
  }
  int64_t now = he_mono_us();
  a->tx.poll(now);
  measure_cpu(a, now);
  bool fresh = take_frame(a, now);
  bool news = a->bus.changes() != a->last_changes && now - a->last_draw > 100000;
  if (fresh || news || (a->dirty && now - a->last_draw > 30000) || now - a->last_draw > 500000) {
    a->last_changes = a->bus.changes();
    draw(a, now);
    bool complete = a->have_image && a->bus.have_features();
    if (complete && !a->first_complete) a->first_complete = now;
    if (a->o.snapshot && complete && now - a->first_complete >= (int64_t)(a->o.snapshot_after_s * 1e6)) {
      if (!cv::imwrite(a->o.snapshot, a->canvas)) {
        he_error("--snapshot %s: cannot write the PNG", a->o.snapshot);
        return 1;
      }
      he_info("snapshot of frame %lld written to %s (%dx%d)", (long long)a->frame_seq,
              a->o.snapshot, a->canvas.cols, a->canvas.rows);
      return -1;
    }
  }
  int k = cv::waitKeyEx(1);
  if (k >= 0) key(a, k);
  if (a->frames_drawn > 0 && cv::getWindowProperty(kWindow, cv::WND_PROP_VISIBLE) < 1) {
    he_info("window closed");
    return -1;
  }
  handle_clicks(a);
  if (a->o.timeout_s > 0 && now - start > (int64_t)(a->o.timeout_s * 1e6)) {
    he_error("no picture with both images and features within %.0f s (images %s, features %s)",
             a->o.timeout_s, a->have_image ? "seen" : "none", a->bus.have_features() ? "seen" : "none");
    return 1;
  }
  return a->quit ? -1 : 0;
}

}  // namespace

int main(int argc, char **argv)
{
  static App a;
  he_args_t args;
  int r = he_args_parse(&args, argc, argv, "handeye-view", "config/tracker.ini", usage, extra_opt, &a.o);
  if (r != 0) return r > 0 ? 0 : 2;
  if (a.o.bad || !(a.o.scale >= 0.25 && a.o.scale <= 4) || !(a.o.max_fps > 0)) {
    fprintf(stderr, "handeye-view: --scale must be in [0.25, 4], --max-fps > 0, --timeout a number\n");
    return 2;
  }
  if (a.o.snapshot && a.o.timeout_s < 0) a.o.timeout_s = 30 + a.o.snapshot_after_s;
  he_log_init("handeye-view", HE_LOG_INFO);
  if (setup(&a, args) != 0) return 2;
  a.L.scale = a.o.scale;
  const char *env_img = getenv("HANDEYE_IMAGES_URL");
  a.bus_url = args.lcm_url;
  a.img_url = !a.o.images_url.empty() ? a.o.images_url : env_img && *env_img ? env_img : a.bus_url;
  std::string prefix = a.o.prefix ? a.o.prefix : a.cfg.channel_prefix, err;
  int sigfd = he_signals_init();
  if (sigfd < 0 || a.bus.open(a.bus_url, a.img_url, prefix, &err) != 0) {
    he_error("%s", sigfd < 0 ? "cannot install signal handlers" : err.c_str());
    return 1;
  }
  a.tx.init(a.bus.lcm(), prefix);
  a.bus.set_ack_handler([&](const handeye_ack_t &m) { a.tx.on_ack(m); a.dirty = true; });
  cv::namedWindow(kWindow, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);
  cv::setMouseCallback(kWindow, on_mouse, &a);
  he_info("started: bus %s, images %s, sender %s", a.bus_url.c_str(), view::image_url(a.img_url).c_str(),
          a.tx.sender().c_str());
  int64_t start = he_mono_us();
  int rc = 0;
  while (!he_signals_stop_requested() && (rc = step(&a, start)) == 0) {
  }
  double secs = (he_mono_us() - start) * 1e-6, cpu = cpu_used_us() * 1e-6;
  he_info("stopping: %lld pictures drawn in %.1f s (%.1f per s), cpu %.1f s (%.0f%%), %lld command copies sent",
          (long long)a.frames_drawn, secs, a.frames_drawn / std::max(secs, 1e-3), cpu,
          100 * cpu / std::max(secs, 1e-3), (long long)a.tx.copies_sent);
  cv::destroyAllWindows();
  return rc < 0 ? 0 : rc;
}
