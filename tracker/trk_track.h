// trk_track.h — named features over a stereo pair: corners (two edge segments and their
// intersection), long lines, and the derived features of the report: setpoints (§5.2, Figure 6)
// and lines through two tracked points (§3.3). One Tracker per process; it owns its features.
//
// Setpoint (Figure 6): s = c1 + d2 (c2 - c1) + d1 p, with p = (c2 - c1) rotated by +90° in the
// image frame, p = (-(c2 - c1).v, (c2 - c1).u): |p| = |c2 - c1|, p ⟂ (c2 - c1). With u right
// and v down, +90° turns right into down: for c1 = target.tl, c2 = target.tr, d1 > 0 moves the
// setpoint down the target's face and d1 < 0 above its top edge.
//
// Lines (feature_t.lcm): direction t at angle theta, unit normal n = (cos(theta + pi/2),
// sin(theta + pi/2)) = (-t.v, t.u), offset d = n . x for every x on the line; (u, v) of the
// feature is a reference point on the line. A tracked line's direction is the one it was
// placed with (segment start -> end), carried continuously; a line through two points runs
// from p1 to p2 and its reference point is p1.
//
// Midline (the centreline of a shaft between its two sides, §3.3's lines from a part's edges):
// the line midway between two lines l1, l2 (tracked lines or line2), the bisector of their
// directions. With l2 turned to run the way l1 does (n2 -> -n2, d2 -> -d2 when t1 . t2 < 0),
// n = (n1 + n2) / |n1 + n2|, d = (d1 + d2) / |n1 + n2|: the points equally far from both, on
// opposite sides. Its direction is l1's side of the bisector, its reference point the midpoint
// of l1's and l2's reference points projected onto it, its sigma the offsets' errors
// sqrt(s1^2 + s2^2) / |n1 + n2|; WEAK or LOST as the worse of its inputs.
//
// Intersection: the point where two lines l1, l2 (tracked lines, line2 or midlines) cross, e.g.
// a centreline with a part's end edge. Lines map to lines under a camera's projection, so the
// image intersection is the image of the 3-D intersection (a midpoint of a projected segment is
// not the image of the segment's midpoint). Its sigma sqrt(s1^2 + s2^2) / sin(angle between
// them); LOST when they are within 5 degrees of parallel, or as the worse of its inputs.
//
// Status per camera: OK (both segments found, >= ok_inlier_frac of their rows fitted, rms <=
// ok_rms_px), WEAK (>= weak_inlier_frac; or a derived feature computed from a predicted
// input), LOST (not found, contrast or polarity changed, corner angle out of bounds or jumped,
// outside the image, or never placed).
//
// Tracking, per frame (docs/tracker.md "How it tracks"):
// - Prediction on time: velocities in px/s from the frames' capture times, so a gap of missing
//   frames predicts as far ahead as the time elapsed; a predicted displacement is capped at
//   max_jump_px.
// - A corner whose arm fit fails re-places that arm's segment along the other arm's fitted
//   line (the corner lies on it) and retries; a line re-places its segment along itself.
// - A corner not found is searched for the same frame (predictor on) and every frame after:
//   at the prediction from its tracked siblings (corners whose names share the prefix before
//   the last '.'), along the epipolar line of its position in the other camera (set_cameras),
//   in windows along its last velocity's path, and around its last good position; every
//   candidate passes the same checks, and both its edges must end at it (not a T-junction). A
//   corner whose sibling prediction is outside the image is LOST "outside the image" and is
//   searched again when the prediction re-enters.
// - A setpoint or line2 whose input corner is lost in one camera (tracked in the other) is
//   computed from that input's sibling prediction, WEAK, for at most predict_hold_s; a midline
//   takes its lines' status.
#ifndef TRK_TRACK_H
#define TRK_TRACK_H
#include <cstdint>
#include <string>
#include <vector>

#include "lcmtypes/handeye_features_t.h"
#include "lcmtypes/handeye_tracker_command_t.h"
#include "trk_edge.h"
#include "vs.h"

namespace trk {

enum Kind {
  KIND_CORNER = 0,
  KIND_LINE = 1,
  KIND_SETPOINT = 2,
  KIND_LINE2 = 3,
  KIND_MIDLINE = 4,
  KIND_INTERSECTION = 5,
};
enum Status { ST_OK = 0, ST_WEAK = 1, ST_LOST = 2 };
// Why a slot is LOST (LR_NONE while OK or WEAK).
enum LostReason {
  LR_NONE = 0,
  LR_NOT_PLACED = 1,   // no initial position (config or command)
  LR_NOT_FOUND = 2,    // not found where it was searched, or a candidate failed the checks
  LR_OUTSIDE = 3,      // its prediction is outside the image
  LR_INPUT_LOST = 4,   // derived: an input is lost (and not predicted)
  LR_INCONSISTENT = 5, // it moved unlike its siblings (an occluder's edge or a touching
                       //   plate's corner took it): not trusted, searched at their prediction
};
constexpr int kMaxFeatures = 64;  // features_t.MAX_FEATURES
constexpr int kMaxSiblings = 8;   // siblings per corner used for its prediction (more: ignored)

const char *kind_name(int kind);
// Setpoint, line2, midline, intersection: computed from other features, never placed.
bool kind_is_derived(int kind);
// "not placed", "not found", "outside the image", "input lost", "inconsistent with its
// siblings", or "" for LR_NONE. Static.
const char *lost_reason_name(int reason);

struct TrackParams {
  EdgeParams edge;                   // segment length, search, window, min contrast
  double corner_gap_px = 2.0;        // segments start this far from the corner along each arm
  double line_length_px = 60.0;      // default length of a long line segment
  bool predictor = true;             // constant-velocity prediction of every primitive
  double max_jump_px = 100.0;        // cap on a predicted displacement from the last position
  double frame_period_s = 0.05;      // process() without a capture time: frames this far apart
  double reacquire_search_px = 30.0; // search half-width of a window while lost
  double predict_hold_s = 1.0;       // a lost primitive's velocity, and a derived feature's
                                     // predicted input, are used this long after its last good
                                     // frame
  double predicted_sigma_px = 1.0;   // 1-sigma added (in quadrature) to a predicted input
  double epipolar_band_px = 40.0;    // search half-width about the nominal epipolar line
  double min_angle_deg = 20.0;       // corner arms at least this far from parallel
  double max_angle_change_deg = 15.0;// per frame: arm rotation, and change of the corner angle
  double ok_inlier_frac = 0.8;
  double weak_inlier_frac = 0.5;
  double ok_rms_px = 0.6;
  double contrast_ratio = 2.0;       // contrast must stay within [ref / r, ref * r]
};

// A sibling's position and arm directions in the frame its corner was last good.
struct SiblingRef {
  int feature = -1;      // index in the Tracker
  double x = 0, y = 0;   // px
  double ang[2] = {0, 0};// rad
};

struct CamState {
  bool placed = false;   // has an initial position (config or command)
  bool fresh = false;    // placed, not yet tracked: first search uses search_px, not reacquire
  int status = ST_LOST;
  int reason = LR_NOT_PLACED; // why LOST (LR_NONE otherwise)
  double x = 0, y = 0;   // corner / line reference point, px (the last good one while lost)
  double ang[2] = {0, 0};// corner arm directions leaving the corner / line direction ang[0], rad
  int pol[2] = {0, 0};   // tracked polarities (0 = not yet known)
  double ref_contrast[2] = {0, 0};
  double vx = 0, vy = 0; // velocity, px/s
  bool have_v = false;
  bool tracked = false;  // found at least once since placed
  int64_t t_good = 0;    // capture time of the last good frame, us
  int lost_frames = 0;   // consecutive frames lost
  double length = 0;     // line segment length, px
  double sigma = 0;      // px
  double tx = 1, ty = 0; // line direction (unit) for output
  // siblings in the frame this corner was last good (their positions then)
  int nref = 0;
  SiblingRef ref[kMaxSiblings];
  // this frame's prediction from the siblings (valid while lost and predicted)
  bool pred = false;
  double pred_x = 0, pred_y = 0, pred_sigma = 0;  // px
};

struct Feature {
  std::string name;
  int kind = KIND_CORNER;
  bool in_cam[2] = {true, true};
  CamState cam[2];
  std::string ref[2];    // setpoint c1, c2; line2 p1, p2; midline and intersection l1, l2
  int iref[2] = {-1, -1};
  double d1 = 0, d2 = 0; // setpoint coefficients
  std::string cmd_sender;// the last command applied to it (feature_t.cmd_sender, cmd_seq)
  int64_t cmd_seq = 0;
  int nsib = 0;          // corners sharing the name's prefix before its last '.'
  int sib[kMaxSiblings] = {};
};

class Tracker {
 public:
  explicit Tracker(const TrackParams &p = TrackParams()) : p_(p) { feats_.reserve(kMaxFeatures); }
  TrackParams &params() { return p_; }

  // Adds a feature (no state). Returns its index, or -1 with a reason in *err (duplicate name,
  // full, bad name). Derived features are resolved by resolve().
  int add(const std::string &name, int kind, std::string *err);
  // Resolves the references of derived features (a setpoint's two corners; a line2's two
  // points, corners or setpoints; a midline's two lines, tracked lines or line2; an
  // intersection's two lines, tracked lines, line2 or midlines). Returns 0 or -1 with a reason
  // naming the feature.
  int resolve(std::string *err);
  int find(const std::string &name) const;
  Feature *get(int i) { return &feats_[i]; }
  const Feature *get(int i) const { return &feats_[i]; }
  int count() const { return (int)feats_.size(); }

  // The nominal calibration (pixel frame of each camera, W in mm) for the epipolar search of a
  // corner lost in one camera and tracked in the other; NULL = no epipolar search. Copied.
  void set_cameras(const vs_rig_t *rig);
  bool has_cameras() const { return have_rig_; }

  // Commands (tracker_command_t): return 0 or -1 with a reason. init_* create the primitive if
  // the name is new. Angles in rad, pixel frame.
  int init_corner(const std::string &name, int camera, double x, double y, double a1, double a2,
                  std::string *err);
  int init_line(const std::string &name, int camera, double x0, double y0, double x1, double y1,
                std::string *err);
  int set_setpoint(const std::string &name, double d1, double d2, std::string *err);
  int remove(const std::string &name, int camera, std::string *err);

  // Tracks every primitive in img[camera], then computes the derived features. utime: the
  // frame's capture time, us (velocities and predictions are on it; a frame not later than the
  // previous one predicts no motion).
  void process(const Image img[2], int64_t utime);
  // The same, for a frame frame_period_s after the previous one.
  void process(const Image img[2]);

  // Fills msg->features / nfeatures for the last processed frame (names point into this
  // Tracker; msg->features must hold kMaxFeatures). Returns the number of (feature, camera)
  // slots that are lost among the features configured for that camera.
  int fill(handeye_features_t *msg, handeye_feature_t *storage) const;

 private:
  struct Window;
  struct Attempt;
  void group_siblings();
  void predict(const CamState &c, double *x, double *y) const;
  bool accept(const CamState &c, const double ang_ref[2], Attempt *a) const;
  int fit_corner(const Image &img, const CamState &c, double px, double py, const double ang[2],
                 double search, Attempt *a) const;
  bool try_corner(const Image &img, const CamState &c, double px, double py,
                  const double ang_ref[2], double search, Attempt *a) const;
  bool ends_at_corner(const Image &img, const Attempt &a) const;
  void commit_corner(CamState *c, const Attempt &a);
  bool track_corner(const Image &img, CamState *c);
  void search_corner(const Image &img, int fi, int cam, bool just_failed);
  bool sibling_predict(int fi, int cam, double *x, double *y, double ang[2], double *rho,
                       bool *strong) const;
  int path_windows(const CamState &c, Window *w, int max) const;
  int epipolar_windows(int fi, int cam, const Image &img, double nx, double ny, bool near_only,
                       const double ang[2], Window *w, int max) const;
  void snapshot_siblings(int fi, int cam);
  void check_siblings(const Image img[2], bool just_failed[][2]);
  bool track_line(const Image &img, CamState *c, bool lost_search);
  bool predicted_input(int fi, int cam, double *x, double *y, double *sigma) const;
  void derive(Feature *f, int cam);
  void derive_midline(Feature *f, int cam);
  void derive_intersection(Feature *f, int cam);
  int place(const std::string &name, int kind, int camera, const CamState &c, std::string *err);
  void track_all(const Image img[2], bool just_failed[][2]);
  void search_lost(const Image img[2], bool just_failed[][2]);
  void derive_all();
  TrackParams p_;
  std::vector<Feature> feats_;
  bool groups_dirty_ = true;
  bool have_rig_ = false;
  vs_rig_t rig_{};
  int64_t now_ = 0;       // capture time of the frame being processed, us
  std::vector<CamState> prev_;  // every corner's state before this frame (2 per feature)
};

// Applies a validated HANDEYE_TRACKER_COMMAND (CMD_INIT_CORNER, CMD_INIT_LINE,
// CMD_SET_SETPOINT, CMD_REMOVE) and records its (sender, seq) on the feature. Returns 0, or -1
// with a reason in *err. On success *what says what was done, for the log. At-most-once
// delivery is the caller's (he/cmdseq.h, command_targets()).
int apply_command(Tracker *t, const handeye_tracker_command_t &cmd, std::string *what,
                  std::string *err);

}  // namespace trk
#endif
