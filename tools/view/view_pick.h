// view_pick.h — placing a tracker corner by a click (docs/tracker.md, "The operator's window").
// A click in either image snaps to the nearest detected plate corner within 10 px (trk_acquire:
// quads of the current frame), else to the strongest Shi-Tomasi corner there, refined by two
// edge fits; the corner is sent at once (CMD_INIT_CORNER) under a name: one typed before the
// click, else that of a tracked corner at that place, else the plate corner's acquisition name
// (when a plate moved since the naming reference pair, so the tool is known), else click.N.
// The same corner in the other camera is then proposed: the stereo match of its plate, else
// the detected corner nearest its epipolar curve (nominal calibration), which is drawn; a
// second click there or accept() sends it.
#ifndef VIEW_PICK_H
#define VIEW_PICK_H
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "trk_acquire.h"
#include "view_bus.h"
#include "view_cmd.h"

namespace view {

struct Placed {                 // a corner just placed, to be drawn
  bool valid = false;
  int camera = 0;
  double u = 0, v = 0, angle_rad[2] = {};
  std::string name;
};

struct Proposal {               // the corner proposed in the other camera
  bool active = false;
  int camera = 0;               // where it is proposed
  std::string name;
  bool have_point = false;      // a detected corner along the epipolar curve
  double u = 0, v = 0, angle_rad[2] = {};
  std::vector<cv::Point2d> curve;  // epipolar curve of the placed corner, px of `camera`
};

class Picker {
 public:
  // cams: nominal calibration (have_cams false: no epipolar proposals). setpoints: names of
  // point features that are not corners (never offered as names).
  void init(const vs_camera_t cams[2], bool have_cams, const trk::AcquireParams &p,
            const std::vector<std::string> &setpoints);
  // The naming reference pair (copied): the first pair, or the one at a key press.
  void reference(const cv::Mat img[2]);
  bool has_reference() const { return !ref_[0].empty(); }
  // A click at (x, y) px of camera cam in the current pair img (frame = its seq).
  void click(int cam, double x, double y, const cv::Mat img[2], int64_t frame,
             const std::vector<FeatView> &feats, Sender *tx);
  void accept(Sender *tx);       // sends the proposal's point
  void cancel() { proposal = Proposal(); }

  std::string next_name;         // typed by the operator for the next click
  Placed placed;
  Proposal proposal;
  std::string message;           // last event, for the status line
  bool error = false;
  int64_t message_us = 0;        // when (monotonic us)

 private:
  void detect(const cv::Mat img[2], int64_t frame);
  std::string name_for(int cam, const trk::AcqSnap &s, const std::vector<FeatView> &feats);
  void propose(int cam, const trk::AcqSnap &s, const std::string &name);
  void say(const std::string &m, bool err);

  vs_camera_t cams_[2];
  bool have_cams_ = false;
  trk::AcquireParams p_;
  std::vector<std::string> setpoints_;
  cv::Mat ref_[2];
  int64_t frame_ = -1;
  trk::AcqResult acq_;           // of (current, reference): quads, matches, names
  bool named_ = false;           // acq_ found the moving tool
  int clicks_ = 0;
};

}  // namespace view
#endif
