// handeye-acquire — the acquisition from images as a command (docs/tracker.md, "Acquisition
// from images"): two stereo pairs as image files (before and after a jog of the arm), the
// nominal calibration and the tracker config's [acquire] sections in; every configured corner
// (name, camera, sub-pixel position, arm directions: what CMD_INIT_CORNER needs) out as JSON.
// Exit 0: every configured corner found in its cameras; 1: some missing (stderr says which and
// why); 2: bad input (stderr names it).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "he/log.h"
#include "he/proc.h"
#include "he/time.h"
#include "trk_acquire.h"
#include "trk_config.h"

namespace {

const char usage[] =
    "usage: handeye-acquire --before IMG0 IMG1 --after IMG0 IMG1 [--cameras FILE] [--config FILE]\n"
    "                       [--set SECTION.KEY=VALUE]... [--positions after|before] [--all-corners]\n"
    "                       [--truth-json FILE] [--out FILE] [--help] [--version]\n"
    "  Finds the plates of the stereo pair AFTER (images of camera 0 and 1: PNG, PGM, ...), tells\n"
    "  the tool (it moved since BEFORE) from the targets, names them from the [acquire] section of\n"
    "  the tracker config FILE (default config/tracker.ini) and prints every configured corner as\n"
    "  JSON on stdout (or --out FILE): {\"corners\": [{\"name\", \"camera\", \"u\", \"v\", \"angles\"}],\n"
    "  \"objects\", \"missing\", \"rejected\", \"seconds\"}. --cameras: the nominal calibration\n"
    "  (default config/cameras.ini, [nominal.cameraN]). --positions before: report the corners of\n"
    "  the BEFORE pair. --all-corners: all four corners of every named plate, not only the config's\n"
    "  corner features. --truth-json FILE ({\"corners\": [{\"name\", \"camera\", \"u\", \"v\"}]}): adds\n"
    "  each corner's error from the truth. Exit 0: all found; 1: some corner missing; 2: bad input.\n";

struct Opts {
  const char *cameras = "config/cameras.ini";
  const char *img[2][2] = {{nullptr, nullptr}, {nullptr, nullptr}};  // [before/after][camera]
  const char *truth = nullptr, *out = nullptr;
  bool before_positions = false, all_corners = false, bad_positions = false;
};

int extra_opt(int argc, char **argv, int i, void *user)
{
  Opts *o = static_cast<Opts *>(user);
  const char *a = argv[i];
  bool has1 = i + 1 < argc, has2 = i + 2 < argc;
  if ((!strcmp(a, "--before") || !strcmp(a, "--after")) && has2) {
    int k = a[2] == 'a' ? 1 : 0;
    o->img[k][0] = argv[i + 1], o->img[k][1] = argv[i + 2];
    return 3;
  }
  if (!strcmp(a, "--cameras") && has1) return o->cameras = argv[i + 1], 2;
  if (!strcmp(a, "--truth-json") && has1) return o->truth = argv[i + 1], 2;
  if (!strcmp(a, "--out") && has1) return o->out = argv[i + 1], 2;
  if (!strcmp(a, "--all-corners")) return o->all_corners = true, 1;
  if (!strcmp(a, "--positions") && has1) {
    o->before_positions = !strcmp(argv[i + 1], "before");
    o->bad_positions = !o->before_positions && strcmp(argv[i + 1], "after") != 0;
    return 2;
  }
  return 0;
}

// ---------------------------------------------------------------- JSON out

std::string jstr(const std::string &s)
{
  std::string o = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += (char)c;
    else if (c < 0x20) {
      char b[8];
      snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else o += (char)c;
  }
  return o + "\"";
}

std::string jnum(double v, int prec = 4)
{
  if (!std::isfinite(v)) return "null";
  char b[64];
  snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

// ---------------------------------------------------------------- inputs

struct Inputs {
  vs_camera_t cam[2];
  int size[2][2];
  cv::Mat mat[2][2];
  trk::Config cfg;
  trk::Tracker tracker;
};

int load_inputs(const he_args_t &args, const Opts &o, Inputs *in)
{
  std::string err;
  if (trk::config_load(args.config_path, args.overrides, args.noverrides, &in->cfg, &in->tracker,
                       &err) != 0) {
    fprintf(stderr, "handeye-acquire: config: %s\n", err.c_str());
    return -1;
  }
  for (int c = 0; c < 2; c++)
    if (trk::acq_camera_load(o.cameras, "nominal", c, &in->cam[c], &in->size[c][0],
                             &in->size[c][1], &err) != 0) {
      fprintf(stderr, "handeye-acquire: cameras: %s\n", err.c_str());
      return -1;
    }
  for (int k = 0; k < 2; k++)
    for (int c = 0; c < 2; c++) {
      const char *path = o.img[k][c];
      cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (m.empty()) {
        fprintf(stderr, "handeye-acquire: %s %s: cannot read the image (PNG, PGM, ...)\n",
                k ? "--after" : "--before", path);
        return -1;
      }
      if (m.cols != in->size[c][0] || m.rows != in->size[c][1]) {
        fprintf(stderr, "handeye-acquire: %s: %dx%d, but camera %d is %dx%d in %s\n", path,
                m.cols, m.rows, c, in->size[c][0], in->size[c][1], o.cameras);
        return -1;
      }
      in->mat[k][c] = m;
    }
  return 0;
}

trk::Image view(const cv::Mat &m)
{
  trk::Image v;
  v.data = m.data, v.width = m.cols, v.height = m.rows, v.stride = (int)m.step;
  return v;
}

// ---------------------------------------------------------------- wanted corners

struct Want {
  std::string name;
  int camera;
};

bool is_corner_name(const std::string &n, std::string *object)
{
  size_t dot = n.rfind('.');
  if (dot == std::string::npos) return false;
  std::string c = n.substr(dot + 1);
  if (c != "bl" && c != "br" && c != "tr" && c != "tl") return false;
  *object = n.substr(0, dot);
  return true;
}

// The config's corner features named <object>.<bl|br|tr|tl>, per camera; with none (or
// --all-corners), every corner of every named plate in both cameras.
std::vector<Want> wanted(const Inputs &in, bool all)
{
  std::vector<Want> w;
  for (int i = 0; i < in.tracker.count() && !all; i++) {
    const trk::Feature *f = in.tracker.get(i);
    std::string obj;
    if (f->kind != trk::KIND_CORNER || !is_corner_name(f->name, &obj)) continue;
    for (int c = 0; c < 2; c++)
      if (f->in_cam[c]) w.push_back({f->name, c});
  }
  if (!w.empty()) return w;
  trk::AcquireParams p = in.cfg.acquire_params();
  std::vector<std::string> objs = p.targets;
  if (!p.tool.empty()) objs.insert(objs.begin(), p.tool);
  for (const std::string &o : objs)
    for (const char *n : {"bl", "br", "tr", "tl"})
      for (int c = 0; c < 2; c++) w.push_back({o + "." + n, c});
  return w;
}

// Why the corner is not in the result.
std::string missing_reason(const Inputs &in, const trk::AcqResult &r, const Want &w)
{
  for (const trk::AcqCorner &c : r.corners)
    if (c.name == w.name && c.camera == w.camera) return c.reason;
  std::string obj;
  is_corner_name(w.name, &obj);
  for (const auto &m : r.missing)
    if (m.first == obj) return "no plate named " + obj + ": " + m.second;
  trk::AcquireParams p = in.cfg.acquire_params();
  bool known = obj == p.tool;
  for (const std::string &t : p.targets) known = known || t == obj;
  if (!known) return "'" + obj + "' is neither the [acquire] tool nor one of its targets";
  return "not found";
}

// ---------------------------------------------------------------- output

std::string corner_json(const trk::AcqCorner &c)
{
  return "{\"name\": " + jstr(c.name) + ", \"camera\": " + std::to_string(c.camera) +
         ", \"u\": " + jnum(c.u) + ", \"v\": " + jnum(c.v) + ", \"angles\": [" +
         jnum(c.angle_rad[0], 6) + ", " + jnum(c.angle_rad[1], 6) + "], \"sigma_px\": " +
         jnum(c.sigma_px) + "}";
}

std::string objects_json(const trk::AcqResult &r)
{
  std::string s = "[";
  for (size_t i = 0; i < r.objects.size(); i++) {
    const trk::AcqObject &o = r.objects[i];
    s += std::string(i ? ",\n    " : "\n    ") + "{\"name\": " + jstr(o.name) +
         ", \"moving\": " + (o.moving ? "true" : "false") + ", \"epipolar_px\": " +
         jnum(o.epipolar_px, 2) + ", \"epipolar_signed_px\": " + jnum(o.epipolar_signed_px, 2) +
         ", \"motion_px\": [" + jnum(o.motion_px[0], 3) + ", " + jnum(o.motion_px[1], 3) +
         "], \"roll_deg\": " + jnum(o.roll_deg, 1) + ", \"area_px\": [" +
         jnum(r.quads[0][(size_t)o.quad[0]].area_px, 0) + ", " +
         jnum(r.quads[1][(size_t)o.quad[1]].area_px, 0) + "]}";
  }
  return s + (r.objects.empty() ? "]" : "\n  ]");
}

std::string rejected_json(const trk::AcqResult &r)
{
  std::string s = "[";
  for (size_t i = 0; i < r.rejected.size(); i++) {
    const trk::AcqReject &j = r.rejected[i];
    s += std::string(i ? ",\n    " : "\n    ") + "{\"camera\": " + std::to_string(j.camera) +
         ", \"u\": " + jnum(j.u, 1) + ", \"v\": " + jnum(j.v, 1) + ", \"reason\": " +
         jstr(j.reason) + "}";
  }
  return s + (r.rejected.empty() ? "]" : "\n  ]");
}

// --truth-json: {"corners": [{"name", "camera", "u", "v"}]}. Returns "" or the JSON member.
int truth_json(const char *path, const std::vector<trk::AcqCorner> &out, std::string *json)
{
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
  } catch (const cv::Exception &) {
  }
  if (!fs.isOpened() || !fs["corners"].isSeq()) {
    fprintf(stderr, "handeye-acquire: --truth-json %s: not a JSON file with a \"corners\" list\n", path);
    return -1;
  }
  double se = 0, mx = 0;
  int n = 0;
  std::string errs;
  for (const trk::AcqCorner &c : out) {
    double best = -1;
    for (const cv::FileNode &t : fs["corners"])
      if ((std::string)t["name"] == c.name && (int)t["camera"] == c.camera)
        best = std::hypot((double)t["u"] - c.u, (double)t["v"] - c.v);
    if (best < 0) continue;
    se += best * best, mx = std::max(mx, best), n++;
    errs += std::string(errs.empty() ? "" : ", ") + "{\"name\": " + jstr(c.name) +
            ", \"camera\": " + std::to_string(c.camera) + ", \"error_px\": " + jnum(best) + "}";
  }
  *json = "{\"n\": " + std::to_string(n) + ", \"max_px\": " + jnum(mx) + ", \"rms_px\": " +
          jnum(n ? std::sqrt(se / n) : 0.0) + ", \"errors\": [" + errs + "]}";
  return 0;
}

int write_out(const char *path, const std::string &s)
{
  FILE *f = path ? fopen(path, "w") : stdout;
  if (!f) {
    fprintf(stderr, "handeye-acquire: --out %s: %s\n", path, strerror(errno));
    return -1;
  }
  bool ok = fputs(s.c_str(), f) >= 0;
  if (path) ok = fclose(f) == 0 && ok;
  else fflush(f);
  return ok ? 0 : -1;
}

// The corners asked for: found (JSON rows in corners, kept in found) or missing (JSON rows in
// missing, each with its reason on stderr). Returns the number missing.
int collect_corners(const Inputs &in, const Opts &o, const trk::AcqResult &res,
                    std::vector<trk::AcqCorner> *found, std::string *corners, std::string *missing)
{
  int nmissing = 0;
  for (const Want &w : wanted(in, o.all_corners)) {
    const trk::AcqCorner *c = nullptr;
    for (const trk::AcqCorner &a : res.corners)
      if (a.name == w.name && a.camera == w.camera && a.usable) c = &a;
    if (c) {
      found->push_back(*c);
      *corners += std::string(corners->empty() ? "\n    " : ",\n    ") + corner_json(*c);
      continue;
    }
    std::string why = missing_reason(in, res, w);
    fprintf(stderr, "handeye-acquire: %s not found in camera %d: %s\n", w.name.c_str(), w.camera,
            why.c_str());
    *missing += std::string(missing->empty() ? "\n    " : ",\n    ") + "{\"name\": " +
                jstr(w.name) + ", \"camera\": " + std::to_string(w.camera) + ", \"reason\": " +
                jstr(why) + "}";
    nmissing++;
  }
  if (nmissing)
    for (const trk::AcqReject &j : res.rejected)
      fprintf(stderr, "handeye-acquire: camera %d: outline at (%.0f, %.0f) not used: %s\n",
              j.camera, j.u, j.v, j.reason.c_str());
  return nmissing;
}

// The options that need each other. Returns 0, or 2 (printed) when they are wrong.
int check_opts(const Opts &o)
{
  if (o.bad_positions) {
    fprintf(stderr, "handeye-acquire: --positions is after or before\n");
    return 2;
  }
  if (!o.img[0][0] || !o.img[1][0]) {
    fprintf(stderr, "handeye-acquire: needs --before IMG0 IMG1 and --after IMG0 IMG1\n%s", usage);
    return 2;
  }
  return 0;
}

std::string json_list(const std::string &rows)
{
  return "[" + rows + (rows.empty() ? "]" : "\n  ]");
}

}  // namespace

int main(int argc, char **argv)
{
  static Inputs in;  // cameras, images and the tracker: large, so static storage
  he_args_t args;
  Opts o;
  int st = he_main_start(&args, argc, argv, "handeye-acquire", "config/tracker.ini", usage,
                         extra_opt, &o, HE_LOG_WARN);
  if (st >= 0) return st;
  if (check_opts(o) != 0) return 2;
  if (load_inputs(args, o, &in) != 0) return 2;
  int pk = o.before_positions ? 0 : 1;
  trk::Image prim[2] = {view(in.mat[pk][0]), view(in.mat[pk][1])};
  trk::Image oth[2] = {view(in.mat[1 - pk][0]), view(in.mat[1 - pk][1])};
  trk::AcqResult res;
  std::string err;
  int64_t t0 = he_mono_us();
  if (trk::acquire(prim, oth, in.cam, in.cfg.acquire_params(), &res, &err) != 0) {
    fprintf(stderr, "handeye-acquire: %s\n", err.c_str());
    return 2;
  }
  double seconds = (he_mono_us() - t0) * 1e-6;
  std::vector<trk::AcqCorner> found;
  std::string corners, missing, truth;
  int nmissing = collect_corners(in, o, res, &found, &corners, &missing);
  if (o.truth && truth_json(o.truth, found, &truth) != 0) return 2;
  std::string s = "{\n  \"corners\": " + json_list(corners) + ",\n  \"objects\": " +
                  objects_json(res) + ",\n  \"missing\": " + json_list(missing) +
                  ",\n  \"rejected\": " + rejected_json(res) +
                  ",\n  \"positions\": " + (pk ? "\"after\"" : "\"before\"") +
                  (o.truth ? ",\n  \"truth\": " + truth : std::string()) +
                  ",\n  \"seconds\": " + jnum(seconds, 4) + "\n}\n";
  if (write_out(o.out, s) != 0) return 2;
  return nmissing ? 1 : 0;
}
