// trk_source.h — where stereo frames come from, and the checks every frame passes before it is
// tracked. HANDEYE_IMAGES arrive through the LCM handler in trk_main.cpp; this module reads the
// other two kinds of source with OpenCV: a pair of video files or image folders (recorded
// footage), or two live cameras by device index. A bad frame is reported and skipped.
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
  // Opens the source of cfg (SRC_VIDEO or SRC_CAMERA). Returns 0, or -1 with a reason in *err
  // (missing file, empty folder, device that does not open).
  int open(const Config &cfg, std::string *err);
  // Reads the next pair. Returns 1 (img[] valid until the next call), 0 at the end of a
  // recording (after `loop` restarts, if set), or -1 for a bad frame (reason in *why; the
  // caller counts and skips it).
  int next(FrameCheck *fc, Image img[2], std::string *why);
  int64_t seq() const { return seq_; }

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
  Stream st_[2];
  bool loop_ = false, camera_ = false;
  int64_t seq_ = 0;
};

}  // namespace trk
#endif
