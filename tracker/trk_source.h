// trk_source.h — where stereo frames come from, and the checks every frame passes before it is
// tracked. HANDEYE_IMAGES arrive through the LCM handler in trk_main.cpp; this module reads the
// other two kinds of source with OpenCV: a pair of video files or image folders (recorded
// footage), or two live cameras by device index. A bad frame is reported and skipped.
// Image folders recorded by `tools/handeye record-video` come with a frames file (frames.txt in
// the folder that holds both: one "seq utime" line per stereo pair, in the images' name order):
// the pairs then carry the recorded seq and capture time instead of a count and the clock.
#ifndef TRK_SOURCE_H
#define TRK_SOURCE_H
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "lcmtypes/handeye_stereo_image_t.h"
#include "trk_config.h"
#include "trk_edge.h"

namespace trk {

// Size the tracker expects; width/height 0 = take the first good frame's size and keep it.
struct FrameCheck {
  int width = 640, height = 480;
  double min_range = 10.0;  // grey levels: max - min below this = blank frame
};

// Checks one GRAY8 image. Returns "" if it may be tracked, else the reason ("wrong size 320x240,
// expected 640x480", "blank (all 0)", ...). Locks fc's size on the first good image when 0.
std::string frame_check_image(FrameCheck *fc, const uint8_t *data, int width, int height,
                              int stride, long size);

// Checks a decoded (and he_decode-validated) stereo pair: two images, cameras 0 and 1 in order,
// GRAY8, size == stride * height, expected size, not blank. Fills img[2] with views into m.
std::string frame_check_stereo(FrameCheck *fc, const handeye_stereo_image_t *m, Image img[2]);

// Two OpenCV streams (video files, image folders or devices) read as stereo pairs.
class VideoSource {
 public:
  // Opens the source of cfg (SRC_VIDEO or SRC_CAMERA). Two image folders in one folder that
  // holds kFramesFile read it (frames_load). Returns 0, or -1 with a reason in *err (missing
  // file, empty folder, device that does not open, a bad frames file naming file:line, a frames
  // file whose lines are not one per pair of images, a frames file with `loop`).
  int open(const Config &cfg, std::string *err);
  // Reads the next pair. Returns 1 (img[] valid until the next call), 0 at the end of a
  // recording (after `loop` restarts, if set), or -1 for a bad frame (reason in *why; the
  // caller counts and skips it). Each pair read, bad or not, takes the next seq.
  int next(FrameCheck *fc, Image img[2], std::string *why);
  // The last pair's seq: its frames file line's, else 1 for the first pair read, +1 per pair.
  int64_t seq() const { return seq_; }
  // True when the pairs carry recorded times (a frames file was read).
  bool timed() const { return !times_path_.empty(); }
  // The last pair's capture time from the frames file, us since the epoch (timed() only).
  int64_t utime() const { return utime_; }
  // Pairs read so far (bad ones included).
  int64_t frames() const { return frames_; }
  // The frames file read, "" if none.
  const std::string &times_path() const { return times_path_; }

 private:
  struct Stream {
    std::string path;
    bool folder = false;
    std::vector<std::string> files;
    size_t pos = 0;
    cv::VideoCapture cap;
    cv::Mat grey;
  };
  int read(Stream &s, std::string *why);
  int reopen(Stream &s, std::string *err);
  int open_times(std::string *err);
  Stream st_[2];
  bool loop_ = false, camera_ = false;
  int64_t seq_ = 0, utime_ = 0, frames_ = 0;
  std::string times_path_;
  std::vector<int64_t> seqs_, utimes_;   // per pair, from the frames file
};

// The frames file's name, in the folder that holds the two image folders.
extern const char kFramesFile[];

// Reads a frames file: per line "seq utime" (two integers: seq >= 0 increasing, utime > 0 in us
// since the epoch, not decreasing), '#' comments and blank lines ignored. Fills seqs and utimes
// (one entry per frame line). Returns 0, or -1 with "PATH:LINE: reason" in *err (a file that
// does not open: "PATH: reason").
int frames_load(const std::string &path, std::vector<int64_t> *seqs, std::vector<int64_t> *utimes,
                std::string *err);

}  // namespace trk
#endif
