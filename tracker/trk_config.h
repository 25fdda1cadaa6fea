// trk_config.h — config/tracker.ini: the [tracker] table (he/config.h) plus repeated
// [feature NAME] sections taken by the loader's `other` callback, and the acquisition's
// [acquire] table and [acquire NAME] sections (trk_acquire.h). docs/tracker.md lists every key.
#ifndef TRK_CONFIG_H
#define TRK_CONFIG_H
#include <string>

#include "trk_acquire.h"
#include "trk_track.h"

namespace trk {

enum SourceKind { SRC_LCM = 0, SRC_VIDEO = 1, SRC_CAMERA = 2 };

struct Config {
  // [tracker]
  int source = SRC_LCM;
  char channel_prefix[33] = "";
  char images_lcm_url[256] = "";             // HANDEYE_IMAGES from this LCM URL ("" = the bus)
  char video0[256] = "", video1[256] = "";  // video files or folders of images, per camera
  int camera0 = 0, camera1 = 1;             // device indices for source = camera
  double rate_hz = 20.0;                    // video/camera sources: frames per second (0 = fast)
  bool loop = false;                        // video source: start again at the end
  int width = 640, height = 480;            // expected image size (0 = the first frame's)
  double min_frame_range = 10.0;            // grey levels: a frame flatter than this is blank
  char cameras[256] = "";                   // camera file ([nominal.cameraN]), "" = none
  char cameras_path[512] = "";              // it, relative to the config file's folder
  // [edge], [corner], [line], [track] fill TrackParams (degrees in the file)
  double segment_length_px = 20, search_px = 10, blur_px = 0, min_contrast = 20;
  double corner_gap_px = 2, min_angle_deg = 20, max_angle_change_deg = 15;
  double line_length_px = 60;
  bool predictor = true;
  double max_jump_px = 100, predict_hold_s = 1.0, predicted_sigma_px = 1.0, epipolar_band_px = 40;
  double reacquire_search_px = 30, ok_inlier_frac = 0.8, weak_inlier_frac = 0.5, ok_rms_px = 0.6,
         contrast_ratio = 2.0;
  // [acquire] (trk_acquire.h): object names as text, as in the file
  char acq_tool[64] = "tool";
  char acq_targets[512] = "target";         // comma-separated, in the naming order
  double acq_min_area_px = 80, acq_max_area_px = 200000, acq_min_contrast = 20,
         acq_max_rms_px = 0.5, acq_margin_px = 8, acq_move_px = 0.5, acq_max_move_px = 60,
         acq_tie_px = 5, acq_epipolar_px = 20, acq_max_epipolar_px = 150;
  // [acquire NAME] roll_deg = R: in-image roll hints
  static constexpr int kMaxRoll = 16;
  int acq_nroll = 0;
  char acq_roll_name[kMaxRoll][64] = {};
  double acq_roll_deg[kMaxRoll] = {};

  TrackParams track_params() const;
  // The acquisition's parameters ([acquire], [acquire NAME], and [edge] blur_px).
  AcquireParams acquire_params() const;
};

// Loads path (NULL = defaults only) with command-line overrides ("section.key=value"; those of
// nominal.camera0/1 go to the camera file), adds its features to *tracker (which must be
// empty) and gives it the nominal calibration of [tracker] cameras (a path relative to the
// config file's folder, as handeyed's [daemon] cameras; "" = none). Returns 0, or -1 with a
// message naming file:line, section and key in *err.
int config_load(const char *path, const char *const *overrides, int noverrides, Config *cfg,
                Tracker *tracker, std::string *err);

// Prints the [tracker] table as documentation.
void config_print();

}  // namespace trk
#endif
