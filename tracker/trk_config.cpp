// Tracker configuration (see trk_config.h).
#include "trk_config.h"

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <vector>

#include "he/camera_cfg.h"
#include "he/config.h"

namespace trk {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

#define F(field) offsetof(Config, field)
const he_cfg_entry_t kTable[] = {
    {"tracker", "source", HE_CFG_ENUM, 0, 0, "lcm", F(source), 0, "lcm|video|camera",
     "image source: HANDEYE_IMAGES, two video files / image folders, or two live cameras"},
    {"tracker", "channel_prefix", HE_CFG_STRING, 0, 0, "", F(channel_prefix), 33, nullptr,
     "prefix of every LCM channel name"},
    {"tracker", "images_lcm_url", HE_CFG_STRING, 0, 0, "", F(images_lcm_url), 256, nullptr,
     "source = lcm: LCM URL HANDEYE_IMAGES arrive on (\"\" = the bus of --lcm-url)"},
    {"tracker", "video0", HE_CFG_STRING, 0, 0, "", F(video0), 256, nullptr,
     "source = video: camera 0's video file or folder of images (sorted by name)"},
    {"tracker", "video1", HE_CFG_STRING, 0, 0, "", F(video1), 256, nullptr,
     "source = video: camera 1's video file or folder of images (two folders beside a frames.txt: its seq and capture time per pair)"},
    {"tracker", "camera0", HE_CFG_INT, 0, 63, "0", F(camera0), 0, nullptr,
     "source = camera: device index of camera 0"},
    {"tracker", "camera1", HE_CFG_INT, 0, 63, "1", F(camera1), 0, nullptr,
     "source = camera: device index of camera 1"},
    {"tracker", "rate_hz", HE_CFG_DOUBLE, 0, 1000, "20", F(rate_hz), 0, nullptr,
     "video/camera: frames per second read (0 = as fast as possible), Hz"},
    {"tracker", "loop", HE_CFG_BOOL, 0, 0, "false", F(loop), 0, nullptr,
     "video: start again at the end"},
    {"tracker", "width", HE_CFG_INT, 0, 4096, "640", F(width), 0, nullptr,
     "expected image width (0 = the first frame's), px"},
    {"tracker", "height", HE_CFG_INT, 0, 4096, "480", F(height), 0, nullptr,
     "expected image height (0 = the first frame's), px"},
    {"tracker", "min_frame_range", HE_CFG_DOUBLE, 0, 255, "10", F(min_frame_range), 0, nullptr,
     "a frame whose max - min grey is below this is blank (dropped), grey levels"},
    {"tracker", "cameras", HE_CFG_STRING, 0, 0, "", F(cameras), 256, nullptr,
     "camera file with [nominal.camera0/1], relative to this file's folder, for the epipolar search of a corner lost in one camera (\"\" = none)"},
    {"edge", "segment_length_px", HE_CFG_DOUBLE, 6, 200, "20", F(segment_length_px), 0, nullptr,
     "edge segment length, px"},
    {"edge", "search_px", HE_CFG_DOUBLE, 2, 100, "10", F(search_px), 0, nullptr,
     "search half-width perpendicular to the predicted edge, px"},
    {"edge", "blur_px", HE_CFG_DOUBLE, 0, 5, "0", F(blur_px), 0, nullptr,
     "expected image blur sigma (widens the sub-pixel window), px"},
    {"edge", "min_contrast", HE_CFG_DOUBLE, 1, 255, "20", F(min_contrast), 0, nullptr,
     "weakest edge accepted, grey levels"},
    {"corner", "gap_px", HE_CFG_DOUBLE, 0, 20, "2", F(corner_gap_px), 0, nullptr,
     "segments start this far from the corner along each arm, px"},
    {"corner", "min_angle_deg", HE_CFG_DOUBLE, 1, 89, "20", F(min_angle_deg), 0, nullptr,
     "corner arms at least this far from parallel, deg"},
    {"corner", "max_angle_change_deg", HE_CFG_DOUBLE, 1, 90, "15", F(max_angle_change_deg), 0, nullptr,
     "largest rotation of an edge (and change of a corner's angle) per frame, deg"},
    {"line", "length_px", HE_CFG_DOUBLE, 10, 400, "60", F(line_length_px), 0, nullptr,
     "default length of a long line feature's segment, px"},
    {"track", "predictor", HE_CFG_BOOL, 0, 0, "true", F(predictor), 0, nullptr,
     "constant-velocity prediction of every primitive on the frames' capture times"},
    {"track", "max_jump_px", HE_CFG_DOUBLE, 1, 1000, "100", F(max_jump_px), 0, nullptr,
     "largest predicted displacement from the last good position, px"},
    {"track", "reacquire_search_px", HE_CFG_DOUBLE, 2, 200, "30", F(reacquire_search_px), 0, nullptr,
     "search half-width of a window while lost, px"},
    {"track", "predict_hold_s", HE_CFG_DOUBLE, 0, 60, "1", F(predict_hold_s), 0, nullptr,
     "a lost primitive's velocity, and a derived feature's predicted input, are used this long after its last good frame, s"},
    {"track", "predicted_sigma_px", HE_CFG_DOUBLE, 0, 100, "1", F(predicted_sigma_px), 0, nullptr,
     "1-sigma added (in quadrature) to a corner predicted from its siblings, px"},
    {"track", "epipolar_band_px", HE_CFG_DOUBLE, 2, 200, "40", F(epipolar_band_px), 0, nullptr,
     "search half-width about the nominal epipolar line, px"},
    {"track", "ok_inlier_frac", HE_CFG_DOUBLE, 0, 1, "0.8", F(ok_inlier_frac), 0, nullptr,
     "fraction of a segment's rows fitted for status ok"},
    {"track", "weak_inlier_frac", HE_CFG_DOUBLE, 0, 1, "0.5", F(weak_inlier_frac), 0, nullptr,
     "fraction for status weak (below: lost)"},
    {"track", "ok_rms_px", HE_CFG_DOUBLE, 0.01, 10, "0.6", F(ok_rms_px), 0, nullptr,
     "largest rms fit residual for status ok, px"},
    {"track", "contrast_ratio", HE_CFG_DOUBLE, 1.05, 100, "2", F(contrast_ratio), 0, nullptr,
     "an edge's contrast must stay within [ref / r, ref * r] of its tracked contrast"},
    {"acquire", "tool", HE_CFG_STRING, 0, 0, "tool", F(acq_tool), 64, nullptr,
     "acquisition: name of the plate that moves between the two pairs (\"\" = none)"},
    {"acquire", "targets", HE_CFG_STRING, 0, 0, "target", F(acq_targets), 512, nullptr,
     "acquisition: static plates, comma-separated, named in order of centroid u in camera 0"},
    {"acquire", "min_area_px", HE_CFG_DOUBLE, 10, 1e7, "80", F(acq_min_area_px), 0, nullptr,
     "acquisition: smallest plate (quad area), px^2"},
    {"acquire", "max_area_px", HE_CFG_DOUBLE, 10, 1e8, "200000", F(acq_max_area_px), 0, nullptr,
     "acquisition: largest plate (quad area), px^2"},
    {"acquire", "min_contrast", HE_CFG_DOUBLE, 1, 255, "20", F(acq_min_contrast), 0, nullptr,
     "acquisition: weakest plate edge, grey levels"},
    {"acquire", "max_rms_px", HE_CFG_DOUBLE, 0.01, 5, "0.5", F(acq_max_rms_px), 0, nullptr,
     "acquisition: largest rms residual of a plate side's line fit, px"},
    {"acquire", "margin_px", HE_CFG_DOUBLE, 0, 100, "8", F(acq_margin_px), 0, nullptr,
     "acquisition: corners nearer the image border than this are not used, px"},
    {"acquire", "move_px", HE_CFG_DOUBLE, 0.01, 100, "0.5", F(acq_move_px), 0, nullptr,
     "acquisition: a plate whose corners moved more between the pairs is the tool, px"},
    {"acquire", "max_move_px", HE_CFG_DOUBLE, 1, 1000, "60", F(acq_max_move_px), 0, nullptr,
     "acquisition: largest corner motion between the pairs still the same plate, px"},
    {"acquire", "tie_px", HE_CFG_DOUBLE, 0, 100, "5", F(acq_tie_px), 0, nullptr,
     "acquisition: targets whose centroids are this close in u are ordered by area, px"},
    {"acquire", "epipolar_px", HE_CFG_DOUBLE, 1, 500, "20", F(acq_epipolar_px), 0, nullptr,
     "acquisition: expected spread of the epipolar offsets between plates, px"},
    {"acquire", "max_epipolar_px", HE_CFG_DOUBLE, 1, 2000, "150", F(acq_max_epipolar_px), 0, nullptr,
     "acquisition: largest epipolar distance of a stereo match (nominal calibration), px"},
};
#undef F
constexpr size_t kTableN = sizeof kTable / sizeof kTable[0];

struct Pending {  // one [feature NAME] section as read
  std::string name;
  int line = 0;
  std::string type;
  int type_line = 0;
  bool cams[2] = {true, true};
  bool has_init[2] = {false, false};
  double init[2][4] = {};
  std::string ref[2];
  std::string ref_key[2];    // the key that named it (c1, p1, l1; c2, p2, l2)
  int ref_line[2] = {0, 0};
  double d1 = 0, d2 = 0;
  double length = 0;
  std::vector<std::pair<std::string, int>> keys;  // seen, with their lines
};

struct RollHint {  // one [acquire NAME] section as read
  std::string name;
  int line = 0;
  bool has_roll = false;
  double roll_deg = 0;
};

struct Loader {
  std::vector<Pending> feats;
  std::vector<RollHint> rolls;
  std::string path;
};

// An object name of the acquisition: it prefixes corner names "<object>.bl".
bool object_name_ok(const std::string &n)
{
  if (n.empty() || n.size() > 59) return false;
  for (unsigned char ch : n)
    if (ch <= ' ' || ch > '~' || ch == '.' || ch == ',') return false;
  return true;
}

// value as a number in [lo, hi] into *v; else why says so ("'x' is not a number in [lo, hi]"
// and the unit, when given).
bool number_in(const char *value, double lo, double hi, const char *unit, double *v, char *why,
               size_t whylen)
{
  if (he_cfg_parse_double(value, v) == 0 && !(*v < lo) && !(*v > hi)) return true;
  snprintf(why, whylen, "'%s' is not a number in [%g, %g]%s%s", value, lo, hi, unit ? " " : "",
           unit ? unit : "");
  return false;
}

int acquire_cb(Loader *L, const char *section, const char *key, const char *value, int line,
               char *why, size_t whylen)
{
  std::string name = section + 8;
  while (!name.empty() && name[0] == ' ') name.erase(0, 1);
  if (!object_name_ok(name)) {
    snprintf(why, whylen, "object name must be 1..59 characters without spaces, '.' or ','");
    return -1;
  }
  if (L->rolls.empty() || L->rolls.back().name != name) {
    for (auto &r : L->rolls)
      if (r.name == name) {
        snprintf(why, whylen, "section [acquire %s] given twice (first at line %d)", name.c_str(),
                 r.line);
        return -1;
      }
    if ((int)L->rolls.size() >= Config::kMaxRoll) {
      snprintf(why, whylen, "more than %d [acquire NAME] sections", Config::kMaxRoll);
      return -1;
    }
    L->rolls.emplace_back();
    L->rolls.back().name = name;
    L->rolls.back().line = line;
  }
  RollHint &r = L->rolls.back();
  if (strcmp(key, "roll_deg") != 0) {
    snprintf(why, whylen, "unknown key ([acquire NAME] keys: roll_deg)");
    return -1;
  }
  if (r.has_roll) {
    snprintf(why, whylen, "given twice");
    return -1;
  }
  double v;
  if (!number_in(value, -180, 180, "(deg)", &v, why, whylen)) return -1;
  r.has_roll = true;
  r.roll_deg = v;
  return 0;
}

// The [feature NAME] section a key belongs to (a new one at its first key), or nullptr with
// why set.
Pending *feature_section(Loader *L, const char *section, int line, char *why, size_t whylen)
{
  std::string name = section + 8;
  while (!name.empty() && name[0] == ' ') name.erase(0, 1);
  if (name.empty() || name.size() > 63 || name.find(' ') != std::string::npos) {
    snprintf(why, whylen, "feature name must be 1..63 characters without spaces");
    return nullptr;
  }
  if (L->feats.empty() || L->feats.back().name != name) {
    for (auto &f : L->feats)
      if (f.name == name) {
        snprintf(why, whylen, "feature '%s' defined twice (first at line %d)", name.c_str(),
                 f.line);
        return nullptr;
      }
    L->feats.emplace_back();
    L->feats.back().name = name;
    L->feats.back().line = line;
  }
  return &L->feats.back();
}

int feature_type(Pending *f, const char *value, int line, char *why, size_t whylen)
{
  if (strcmp(value, "corner") && strcmp(value, "line") && strcmp(value, "setpoint") &&
      strcmp(value, "line2") && strcmp(value, "midline") && strcmp(value, "intersection")) {
    snprintf(why, whylen, "'%s' is not one of corner|line|setpoint|line2|midline|intersection",
             value);
    return -1;
  }
  f->type = value;
  f->type_line = line;
  return 0;
}

int feature_cameras(Pending *f, const char *value, char *why, size_t whylen)
{
  if (!strcmp(value, "0,1") || !strcmp(value, "0, 1") || !strcmp(value, "both")) {
    f->cams[0] = f->cams[1] = true;
  } else if (!strcmp(value, "0")) {
    f->cams[0] = true, f->cams[1] = false;
  } else if (!strcmp(value, "1")) {
    f->cams[0] = false, f->cams[1] = true;
  } else {
    snprintf(why, whylen, "'%s' is not 0, 1 or 0,1", value);
    return -1;
  }
  return 0;
}

int feature_init(Pending *f, int cam, const char *value, char *why, size_t whylen)
{
  if (he_cfg_parse_doubles(value, f->init[cam], 4) != 0) {
    snprintf(why, whylen, "'%s' is not 4 numbers (corner: u v arm1_deg arm2_deg; line: u0 v0 "
                          "u1 v1)", value);
    return -1;
  }
  for (int i = 0; i < 4; i++)
    if (std::fabs(f->init[cam][i]) > 1e5) {
      snprintf(why, whylen, "value %g out of range", f->init[cam][i]);
      return -1;
    }
  f->has_init[cam] = true;
  return 0;
}

// One key of a [feature NAME] section, its repetition already checked.
int feature_key(Pending *f, const std::string &k, const char *value, int line, char *why,
                size_t whylen)
{
  if (k == "type") return feature_type(f, value, line, why, whylen);
  if (k == "cameras") return feature_cameras(f, value, why, whylen);
  if (k == "init0" || k == "init1") return feature_init(f, k[4] - '0', value, why, whylen);
  if (k == "c1" || k == "c2" || k == "p1" || k == "p2" || k == "l1" || k == "l2") {
    int i = k[1] - '1';
    f->ref[i] = value;
    f->ref_key[i] = k;
    f->ref_line[i] = line;
    return 0;
  }
  if (k == "d1" || k == "d2")
    return number_in(value, -100, 100, nullptr, k == "d1" ? &f->d1 : &f->d2, why, whylen) ? 0
                                                                                          : -1;
  if (k == "length_px") return number_in(value, 10, 400, nullptr, &f->length, why, whylen) ? 0 : -1;
  snprintf(why, whylen, "unknown key (feature keys: type, cameras, init0, init1, c1, c2, p1, "
                        "p2, l1, l2, d1, d2, length_px)");
  return -1;
}

int other_cb(void *user, const char *section, const char *key, const char *value, int line,
             char *why, size_t whylen)
{
  Loader *L = static_cast<Loader *>(user);
  if (strncmp(section, "acquire ", 8) == 0)
    return acquire_cb(L, section, key, value, line, why, whylen);
  if (strncmp(section, "feature ", 8) != 0) {
    snprintf(why, whylen, "unknown section (sections: tracker, edge, corner, line, track, "
                          "acquire, 'feature NAME', 'acquire NAME')");
    return -1;
  }
  Pending *f = feature_section(L, section, line, why, whylen);
  if (!f) return -1;
  std::string k = key;
  for (auto &kl : f->keys)
    if (kl.first == k) {
      snprintf(why, whylen, "given twice (also at line %d)", kl.second);
      return -1;
    }
  f->keys.emplace_back(k, line);
  return feature_key(f, k, value, line, why, whylen);
}

// The command line's overrides: those of nominal.camera0/1 are the camera file's.
int split_overrides(const char *const *overrides, int n, std::vector<const char *> *mine,
                    std::vector<const char *> *cams, std::string *err)
{
  he_cfg_file_ov_t ov[2] = {{NULL, {}, 0}, {"nominal.camera0 nominal.camera1", {}, 0}};
  char e[512];
  if (he_cfg_overrides_split(overrides, n, ov, 2, e, sizeof e) != 0) {
    *err = e;
    return -1;
  }
  mine->assign(ov[0].ov, ov[0].ov + ov[0].n);
  cams->assign(ov[1].ov, ov[1].ov + ov[1].n);
  return 0;
}

// [tracker] cameras: the path relative to the config file's folder (as handeyed's [daemon]
// cameras), its [nominal.camera0/1] with the nominal.* overrides, into the tracker.
int load_cameras(const char *path, const char *const *cams, int ncams, Config *cfg,
                 Tracker *tracker, std::string *err)
{
  const char *where = path ? path : "(defaults)";
  if (!cfg->cameras[0]) {
    if (ncams > 0) {
      *err = std::string("--set ") + cams[0] + ": [tracker] cameras is not set";
      return -1;
    }
    tracker->set_cameras(nullptr);
    return 0;
  }
  int n;
  if (cfg->cameras[0] == '/' || !path || !strchr(path, '/')) {
    n = snprintf(cfg->cameras_path, sizeof cfg->cameras_path, "%s", cfg->cameras);
  } else {
    int dirlen = (int)(strrchr(path, '/') - path);
    n = snprintf(cfg->cameras_path, sizeof cfg->cameras_path, "%.*s/%s", dirlen, path, cfg->cameras);
  }
  if (n < 0 || n >= (int)sizeof cfg->cameras_path) {
    *err = std::string(where) + ": [tracker] cameras: path too long";
    return -1;
  }
  vs_rig_t rig;
  for (int i = 0; i < 2; i++) {
    he_camera_cfg_t cc;
    char cerr[512];
    if (he_camera_cfg_load(&cc, cfg->cameras_path, "nominal", i, cams, ncams, cerr, sizeof cerr) != 0) {
      *err = std::string(cerr) + " (camera file named by " + where + " [tracker] cameras)";
      return -1;
    }
    double c[3], R[9];
    if (he_camera_cfg_pose(&cc, c, R) != 0 ||
        vs_camera_init(&rig.cam[i], cc.fx_px, cc.fy_px, cc.cx_px, cc.cy_px, cc.k1, cc.k2, cc.p1,
                       cc.p2, c, R) != 0) {
      *err = std::string(cfg->cameras_path) + ": [nominal.camera" + std::to_string(i) +
             "]: degenerate pose or invalid camera (look_at = c_mm, axis parallel to up)";
      return -1;
    }
  }
  tracker->set_cameras(&rig);
  return 0;
}

// The line of key in [section] of path (0 if not found): for errors found after loading.
int key_line(const char *path, const char *section, const char *key)
{
  FILE *f = path ? fopen(path, "r") : nullptr;
  if (!f) return 0;
  char buf[1024], sec[128] = "";
  int n = 0, found = 0;
  while (!found && fgets(buf, sizeof buf, f)) {
    n++;
    char *s = buf;
    while (*s == ' ' || *s == '\t') s++;
    if (*s == '[') {
      char *e = strchr(s, ']');
      if (e) snprintf(sec, sizeof sec, "%.*s", (int)(e - s - 1), s + 1);
      continue;
    }
    size_t kl = strlen(key);
    if (!strcmp(sec, section) && !strncmp(s, key, kl) && (s[kl] == ' ' || s[kl] == '=' || s[kl] == '\t'))
      found = n;
  }
  fclose(f);
  return found;
}

std::vector<std::string> split_names(const char *text)
{
  std::vector<std::string> out;
  std::string cur;
  for (const char *c = text;; c++) {
    if (*c == ',' || !*c) {
      while (!cur.empty() && cur.back() == ' ') cur.pop_back();
      out.push_back(cur);
      cur.clear();
      if (!*c) break;
    } else if (!(cur.empty() && *c == ' ')) {
      cur += *c;
    }
  }
  if (out.size() == 1 && out[0].empty()) out.clear();
  return out;
}

// "path:line: [section] key: msg" into *err. Returns -1.
int fail_at(std::string *err, const std::string &path, int line, const std::string &sec,
            const char *key, const std::string &msg)
{
  *err = path + ":" + std::to_string(line) + ": [" + sec + "] " + key + ": " + msg;
  return -1;
}

// [acquire]: object names, and the [acquire NAME] sections naming one of them.
int check_acquire(const Loader &L, const char *path, Config *cfg, std::string *err)
{
  auto at = [&](int line, const std::string &sec, const char *key, const std::string &msg) {
    return fail_at(err, L.path, line, sec, key, msg);
  };
  std::string tool = cfg->acq_tool;
  if (!tool.empty() && !object_name_ok(tool))
    return at(key_line(path, "acquire", "tool"), "acquire", "tool",
              "'" + tool + "' is not an object name (1..59 characters, no spaces, '.' or ',')");
  std::vector<std::string> t = split_names(cfg->acq_targets);
  for (size_t i = 0; i < t.size(); i++) {
    if (!object_name_ok(t[i]) || t[i] == tool)
      return at(key_line(path, "acquire", "targets"), "acquire", "targets",
                "'" + t[i] + "' is not an object name, or is the tool");
    for (size_t j = 0; j < i; j++)
      if (t[j] == t[i])
        return at(key_line(path, "acquire", "targets"), "acquire", "targets",
                  "'" + t[i] + "' listed twice");
  }
  if (cfg->acq_min_area_px >= cfg->acq_max_area_px)
    return at(key_line(path, "acquire", "min_area_px"), "acquire", "min_area_px",
              "must be below max_area_px");
  cfg->acq_nroll = 0;
  for (const RollHint &r : L.rolls) {
    bool known = r.name == tool;
    for (const std::string &n : t) known = known || n == r.name;
    if (!known)
      return at(r.line, "acquire " + r.name, "roll_deg",
                "'" + r.name + "' is neither the [acquire] tool nor one of its targets");
    snprintf(cfg->acq_roll_name[cfg->acq_nroll], sizeof cfg->acq_roll_name[0], "%s", r.name.c_str());
    cfg->acq_roll_deg[cfg->acq_nroll++] = r.roll_deg;
  }
  return 0;
}

int feature_kind(const std::string &type)
{
  return type == "corner" ? KIND_CORNER
         : type == "line" ? KIND_LINE
         : type == "setpoint" ? KIND_SETPOINT
         : type == "midline" ? KIND_MIDLINE
         : type == "intersection" ? KIND_INTERSECTION
                              : KIND_LINE2;
}

// The keys naming a derived feature's two references: setpoint c1, c2; line2 p1, p2; midline
// and intersection l1, l2.
const char *ref_key(int kind, int k)
{
  static const char *keys[3][2] = {{"c1", "c2"}, {"p1", "p2"}, {"l1", "l2"}};
  return keys[kind == KIND_SETPOINT ? 0 : kind == KIND_LINE2 ? 1 : 2][k];
}


// The keys of a [feature NAME] that depend on its type: references for derived features only,
// initial positions for tracked ones only, offsets for setpoints only.
int check_feature_keys(const Pending &f, int kind, const std::string &path, std::string *err)
{
  std::string sec = "feature " + f.name;
  bool derived = kind_is_derived(kind);
  const char *r1 = ref_key(kind, 0), *r2 = ref_key(kind, 1);
  if (derived) {
    if (f.ref[0].empty() || f.ref[1].empty())
      return fail_at(err, path, f.type_line, sec, f.ref[0].empty() ? r1 : r2, "missing");
    if (f.has_init[0] || f.has_init[1])
      return fail_at(err, path, f.type_line, sec, "init0",
                     "a derived feature has no initial position");
  } else if (!f.ref[0].empty() || !f.ref[1].empty()) {
    return fail_at(err, path, f.ref_line[f.ref[0].empty() ? 1 : 0], sec,
                   f.ref[0].empty() ? "c2" : "c1",
                   "only setpoint, line2, midline and intersection features name other "
                   "features");
  }
  bool lines = kind == KIND_MIDLINE || kind == KIND_INTERSECTION;
  for (int k = 0; derived && k < 2; k++)  // l1, l2 name lines: a midline's or an intersection's
    if (lines != (f.ref_key[k][0] == 'l'))
      return fail_at(err, path, f.ref_line[k], sec, f.ref_key[k].c_str(),
                     std::string("a ") + kind_name(kind) + " names its references " + r1 +
                         ", " + r2);
  if (kind != KIND_SETPOINT && (f.d1 != 0 || f.d2 != 0))
    return fail_at(err, path, f.type_line, sec, "d1", "only setpoints have d1, d2");
  return 0;
}

// One [feature NAME] into the tracker, with its initial positions.
int add_feature(const Pending &f, const std::string &path, Tracker *tracker, std::string *err)
{
  std::string sec = "feature " + f.name;
  if (f.type.empty())
    return fail_at(err, path, f.line, sec, "type", "missing (corner|line|setpoint|line2)");
  int kind = feature_kind(f.type);
  if (check_feature_keys(f, kind, path, err) != 0) return -1;
  std::string why;
  int i = tracker->add(f.name, kind, &why);
  if (i < 0) return fail_at(err, path, f.line, sec, "type", why);
  Feature *ft = tracker->get(i);
  ft->in_cam[0] = f.cams[0];
  ft->in_cam[1] = f.cams[1];
  ft->ref[0] = f.ref[0];
  ft->ref[1] = f.ref[1];
  ft->d1 = f.d1;
  ft->d2 = f.d2;
  for (int cam = 0; cam < 2; cam++) {
    if (!f.has_init[cam]) continue;
    const double *v = f.init[cam];
    std::string key = "init" + std::to_string(cam);
    int r = kind == KIND_CORNER
                ? tracker->init_corner(f.name, cam, v[0], v[1], v[2] * kDeg, v[3] * kDeg, &why)
                : tracker->init_line(f.name, cam, v[0], v[1], v[2], v[3], &why);
    if (r != 0) return fail_at(err, path, f.type_line, sec, key.c_str(), why);
    if (kind == KIND_LINE && f.length > 0) ft->cam[cam].length = f.length;
  }
  return 0;
}

// The features a setpoint (two corners), a line2 (two corners or setpoints), a midline (two
// lines or line2) or an intersection (two lines, line2 or midlines) names.
int check_refs(const Pending &f, const std::string &path, Tracker *tracker, std::string *err)
{
  int kind = feature_kind(f.type);
  static const char *rule[4] = {"a setpoint needs two corners",
                                "a line2 needs two corners or setpoints",
                                "a midline needs two lines or line2",
                                "an intersection needs two lines, line2 or midlines"};
  int which = kind == KIND_SETPOINT ? 0 : kind == KIND_LINE2 ? 1 : kind == KIND_MIDLINE ? 2 : 3;
  for (int k = 0; k < 2; k++) {
    const char *key = ref_key(kind, k);
    int i = tracker->find(f.ref[k]);
    if (i < 0)
      return fail_at(err, path, f.ref_line[k], "feature " + f.name, key,
                     "no feature '" + f.ref[k] + "'");
    int rk = tracker->get(i)->kind;
    bool line = rk == KIND_LINE || rk == KIND_LINE2;
    bool ok = which == 0 ? rk == KIND_CORNER
              : which == 1 ? (rk == KIND_CORNER || rk == KIND_SETPOINT)
              : which == 2 ? line
                           : line || rk == KIND_MIDLINE;
    if (!ok)
      return fail_at(err, path, f.ref_line[k], "feature " + f.name, key,
                     "'" + f.ref[k] + "' is a " + kind_name(rk) + "; " + rule[which]);
  }
  return 0;
}

}  // namespace

AcquireParams Config::acquire_params() const
{
  AcquireParams p;
  p.tool = acq_tool;
  p.targets = split_names(acq_targets);
  for (int i = 0; i < acq_nroll; i++) p.roll_deg[acq_roll_name[i]] = acq_roll_deg[i];
  p.min_area_px = acq_min_area_px;
  p.max_area_px = acq_max_area_px;
  p.min_contrast = acq_min_contrast;
  p.blur_px = blur_px;
  p.max_rms_px = acq_max_rms_px;
  p.margin_px = acq_margin_px;
  p.move_px = acq_move_px;
  p.max_move_px = acq_max_move_px;
  p.tie_px = acq_tie_px;
  p.epipolar_px = acq_epipolar_px;
  p.max_epipolar_px = acq_max_epipolar_px;
  return p;
}

TrackParams Config::track_params() const
{
  TrackParams p;
  p.edge.length_px = segment_length_px;
  p.edge.search_px = search_px;
  p.edge.blur_px = blur_px;
  p.edge.min_contrast = min_contrast;
  p.corner_gap_px = corner_gap_px;
  p.line_length_px = line_length_px;
  p.predictor = predictor;
  p.max_jump_px = max_jump_px;
  p.reacquire_search_px = reacquire_search_px;
  p.predict_hold_s = predict_hold_s;
  p.predicted_sigma_px = predicted_sigma_px;
  p.epipolar_band_px = epipolar_band_px;
  p.min_angle_deg = min_angle_deg;
  p.max_angle_change_deg = max_angle_change_deg;
  p.ok_inlier_frac = ok_inlier_frac;
  p.weak_inlier_frac = weak_inlier_frac;
  p.ok_rms_px = ok_rms_px;
  p.contrast_ratio = contrast_ratio;
  return p;
}

int config_load(const char *path, const char *const *overrides, int noverrides, Config *cfg,
                Tracker *tracker, std::string *err)
{
  Loader L;
  L.path = path ? path : "(defaults)";
  std::vector<const char *> mine, cams;
  if (split_overrides(overrides, noverrides, &mine, &cams, err) != 0) return -1;
  char buf[512];
  if (he_cfg_load(kTable, kTableN, cfg, path, mine.data(), (int)mine.size(), other_cb, &L, buf,
                  sizeof buf) != 0) {
    *err = buf;
    return -1;
  }
  if (cfg->weak_inlier_frac > cfg->ok_inlier_frac)
    return fail_at(err, L.path, 0, "track", "weak_inlier_frac", "must not exceed ok_inlier_frac");
  if (cfg->source == SRC_VIDEO && (!cfg->video0[0] || !cfg->video1[0]))
    return fail_at(err, L.path, 0, "tracker", "video0", "source = video needs video0 and video1");
  if (check_acquire(L, path, cfg, err) != 0) return -1;
  *tracker = Tracker(cfg->track_params());
  for (const Pending &f : L.feats)
    if (add_feature(f, L.path, tracker, err) != 0) return -1;
  for (const Pending &f : L.feats)
    if (kind_is_derived(feature_kind(f.type)) && check_refs(f, L.path, tracker, err) != 0)
      return -1;
  std::string why;
  if (tracker->resolve(&why) != 0) {
    *err = L.path + ": " + why;
    return -1;
  }
  return load_cameras(path, cams.data(), (int)cams.size(), cfg, tracker, err);
}

void config_print() { he_cfg_print(kTable, kTableN); }

}  // namespace trk
