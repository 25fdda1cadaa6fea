// Frame checks and OpenCV sources (see trk_source.h).
#include "trk_source.h"

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace trk {

const char kFramesFile[] = "frames.txt";

namespace {

// One integer token at *p (after blanks); advances *p. False if there is none or it overflows.
bool parse_int64(const char **p, int64_t *out)
{
  while (**p == ' ' || **p == '\t') (*p)++;
  if (!**p) return false;
  char *end = nullptr;
  errno = 0;
  long long v = strtoll(*p, &end, 10);
  if (end == *p || errno == ERANGE || (*end && *end != ' ' && *end != '\t')) return false;
  *p = end;
  *out = (int64_t)v;
  return true;
}

}  // namespace

int frames_load(const std::string &path, std::vector<int64_t> *seqs, std::vector<int64_t> *utimes,
                std::string *err)
{
  seqs->clear();
  utimes->clear();
  std::ifstream in(path);
  if (!in) {
    *err = path + ": cannot be read";
    return -1;
  }
  std::string line;
  int n = 0;
  auto bad = [&](const std::string &why) {
    *err = path + ":" + std::to_string(n) + ": " + why;
    return -1;
  };
  while (std::getline(in, line)) {
    n++;
    size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
      line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const char *p = line.c_str();
    int64_t seq, utime;
    if (!parse_int64(&p, &seq) || !parse_int64(&p, &utime) || *p)
      return bad("expected 'seq utime' (two integers), got '" + line + "'");
    if (seq < 0) return bad("seq " + std::to_string(seq) + " is negative");
    if (utime <= 0)
      return bad("utime " + std::to_string(utime) + " is not a capture time (us > 0)");
    if (!seqs->empty() && seq <= seqs->back())
      return bad("seq " + std::to_string(seq) + " does not follow the previous frame's " +
                 std::to_string(seqs->back()));
    if (!utimes->empty() && utime < utimes->back())
      return bad("utime " + std::to_string(utime) + " is before the previous frame's " +
                 std::to_string(utimes->back()));
    seqs->push_back(seq);
    utimes->push_back(utime);
  }
  if (in.bad()) {
    *err = path + ": read error";
    return -1;
  }
  return 0;
}

std::string frame_check_image(FrameCheck *fc, const uint8_t *data, int width, int height,
                              int stride, long size)
{
  char buf[160];
  if (!data || width <= 0 || height <= 0 || width > 4096 || height > 4096 || stride < width) {
    snprintf(buf, sizeof buf, "bad geometry %dx%d stride %d", width, height, stride);
    return buf;
  }
  if (size != (long)stride * height) {
    snprintf(buf, sizeof buf, "truncated: %ld bytes for %d rows of stride %d", size, height, stride);
    return buf;
  }
  if ((fc->width && width != fc->width) || (fc->height && height != fc->height)) {
    snprintf(buf, sizeof buf, "wrong size %dx%d, expected %dx%d", width, height, fc->width,
             fc->height);
    return buf;
  }
  if (width < 32 || height < 32) {
    snprintf(buf, sizeof buf, "image %dx%d too small to track (32x32 at least)", width, height);
    return buf;
  }
  // blank (all black, all white, any flat frame): subsample every 4th pixel of every 4th row
  int lo = 255, hi = 0;
  for (int y = 0; y < height; y += 4) {
    const uint8_t *row = data + (size_t)y * (size_t)stride;
    for (int x = 0; x < width; x += 4) lo = std::min(lo, (int)row[x]), hi = std::max(hi, (int)row[x]);
  }
  if (hi - lo < fc->min_range) {
    snprintf(buf, sizeof buf, "blank frame (grey %d..%d)", lo, hi);
    return buf;
  }
  if (!fc->width) fc->width = width;
  if (!fc->height) fc->height = height;
  return "";
}

std::string frame_check_stereo(FrameCheck *fc, const handeye_stereo_image_t *m, Image img[2])
{
  for (int k = 0; k < 2; k++) {
    const handeye_camera_image_t &ci = m->images[k];
    if (ci.camera != k) return "images[" + std::to_string(k) + "] is from camera " + std::to_string(ci.camera);
    if (ci.pixelformat != HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8)
      return "camera " + std::to_string(k) + ": pixel format " + std::to_string(ci.pixelformat) + " is not GRAY8";
    std::string why = frame_check_image(fc, ci.data, ci.width, ci.height, ci.stride, ci.size);
    if (!why.empty()) return "camera " + std::to_string(k) + ": " + why;
    img[k].data = ci.data;
    img[k].width = ci.width;
    img[k].height = ci.height;
    img[k].stride = ci.stride;
  }
  return "";
}

int VideoSource::reopen(Stream &s, std::string *err)
{
  s.pos = 0;
  if (s.folder) return 0;
  s.cap.release();
  bool ok = camera_ ? s.cap.open(std::stoi(s.path)) : s.cap.open(s.path);
  if (!ok || !s.cap.isOpened()) {
    *err = (camera_ ? "camera device " : "video file ") + s.path + " does not open";
    return -1;
  }
  return 0;
}

int VideoSource::open(const Config &cfg, std::string *err)
{
  namespace fs = std::filesystem;
  camera_ = cfg.source == SRC_CAMERA;
  loop_ = cfg.loop;
  for (int k = 0; k < 2; k++) {
    Stream &s = st_[k];
    s = Stream();
    s.path = camera_ ? std::to_string(k ? cfg.camera1 : cfg.camera0) : std::string(k ? cfg.video1 : cfg.video0);
    if (!camera_) {
      std::error_code ec;
      if (!fs::exists(s.path, ec)) {
        *err = "video" + std::to_string(k) + " '" + s.path + "' does not exist";
        return -1;
      }
      if (fs::is_directory(s.path, ec)) {
        s.folder = true;
        for (auto &e : fs::directory_iterator(s.path, ec)) {
          std::string ext = e.path().extension().string();
          std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
          if (ext == ".png" || ext == ".pgm" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
              ext == ".tif" || ext == ".tiff" || ext == ".ppm")
            s.files.push_back(e.path().string());
        }
        std::sort(s.files.begin(), s.files.end());
        if (s.files.empty()) {
          *err = "video" + std::to_string(k) + " folder '" + s.path + "' holds no images";
          return -1;
        }
      }
    }
    if (reopen(s, err) != 0) return -1;
  }
  return open_times(err);
}

// The rule: two image folders in one parent folder that holds kFramesFile are timed by it.
int VideoSource::open_times(std::string *err)
{
  namespace fs = std::filesystem;
  times_path_.clear();
  seqs_.clear();
  utimes_.clear();
  frames_ = seq_ = utime_ = 0;
  if (camera_ || !st_[0].folder || !st_[1].folder) return 0;
  fs::path dir[2], file[2];
  bool has[2];
  for (int k = 0; k < 2; k++) {
    std::error_code ec;
    dir[k] = fs::canonical(st_[k].path, ec).parent_path();
    file[k] = dir[k] / kFramesFile;
    has[k] = !ec && fs::exists(file[k], ec);
  }
  if (!has[0] && !has[1]) return 0;
  int k = has[0] ? 0 : 1;
  if (dir[0] != dir[1]) {
    *err = file[k].string() + " is beside video" + std::to_string(k) + " only: video0 and video1 "
           "must be folders in the same folder for their frames file";
    return -1;
  }
  if (loop_) {
    *err = file[k].string() + ": loop = true would repeat its seqs and capture times";
    return -1;
  }
  std::vector<int64_t> seqs, utimes;
  if (frames_load(file[k].string(), &seqs, &utimes, err) != 0) return -1;
  for (int c = 0; c < 2; c++)
    if (st_[c].files.size() != seqs.size()) {
      *err = file[k].string() + ": " + std::to_string(seqs.size()) + " frames for " +
             std::to_string(st_[c].files.size()) + " images in video" + std::to_string(c) + " '" +
             st_[c].path + "'";
      return -1;
    }
  seqs_ = std::move(seqs);
  utimes_ = std::move(utimes);
  times_path_ = file[k].string();
  return 0;
}

int VideoSource::read(Stream &s, std::string *why)
{
  cv::Mat m;
  if (s.folder) {
    if (s.pos >= s.files.size()) return 0;
    const std::string &f = s.files[s.pos++];
    m = cv::imread(f, cv::IMREAD_UNCHANGED);
    if (m.empty()) {
      *why = f + ": not a readable image";
      return -1;
    }
  } else {
    if (!s.cap.read(m) || m.empty()) return 0;
  }
  if (m.depth() != CV_8U) {
    *why = s.path + ": not an 8-bit image";
    return -1;
  }
  if (m.channels() == 3) cv::cvtColor(m, s.grey, cv::COLOR_BGR2GRAY);
  else if (m.channels() == 4) cv::cvtColor(m, s.grey, cv::COLOR_BGRA2GRAY);
  else if (m.channels() == 1) s.grey = m.isContinuous() ? m : m.clone();
  else {
    *why = s.path + ": unsupported channel count";
    return -1;
  }
  return 1;
}

int VideoSource::next(FrameCheck *fc, Image img[2], std::string *why)
{
  int r[2];
  std::string w[2];
  for (int k = 0; k < 2; k++) r[k] = read(st_[k], &w[k]);
  if ((r[0] == 0 || r[1] == 0) && loop_ && !camera_) {
    std::string err;
    for (int k = 0; k < 2; k++)
      if (reopen(st_[k], &err) != 0) {
        *why = err;
        return -1;
      }
    for (int k = 0; k < 2; k++) r[k] = read(st_[k], &w[k]);
  }
  if (r[0] == 0 || r[1] == 0) return 0;
  frames_++;
  if (timed()) {
    // folders of as many images as the file has lines, no loop (open_times)
    assert((size_t)frames_ <= seqs_.size());
    seq_ = seqs_[(size_t)frames_ - 1];
    utime_ = utimes_[(size_t)frames_ - 1];
  } else {
    seq_++;
  }
  for (int k = 0; k < 2; k++)
    if (r[k] < 0) {
      *why = "camera " + std::to_string(k) + ": " + w[k];
      return -1;
    }
  for (int k = 0; k < 2; k++) {
    const cv::Mat &g = st_[k].grey;
    std::string e = frame_check_image(fc, g.data, g.cols, g.rows, (int)g.step[0],
                                      (long)g.step[0] * g.rows);
    if (!e.empty()) {
      *why = "camera " + std::to_string(k) + ": " + e;
      return -1;
    }
    img[k].data = g.data;
    img[k].width = g.cols;
    img[k].height = g.rows;
    img[k].stride = (int)g.step[0];
  }
  return 1;
}

}  // namespace trk
