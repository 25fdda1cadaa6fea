// trk_acquire.h — acquisition of the plates' corners from images alone (docs/tracker.md,
// "Acquisition from images"): from one stereo pair and the NOMINAL calibration (which may be
// centimetres and degrees wrong), find every planar plate (a convex quadrilateral, bright on a
// darker surround or a dark hole in a brighter one), its corners to sub-pixel accuracy, the
// same plate in both cameras, and from a second pair taken after the arm jogged a few mm, which
// plate is the tool (it moved) and which are targets (static). Each plate is then named from
// the [acquire] config, and its corners bl, br, tr, tl from the image geometry.
//
// Pixel frame: origin at the centre of the top-left pixel, u right, v down (trk_edge.h).
// Angles in the image are atan2(dv, du), rad. Corners of an AcqQuad are stored in the order of
// positive signed area in (u, v), i.e. clockwise on the screen; side k runs from corner k to
// corner k + 1 (mod 4), and its normal n = t rotated by +90° points into the quad.
//
// Algorithm (per image): a 3x3 Gaussian, thresholds from the histogram (Otsu, then Otsu within
// each of its two classes when they hold two grey levels of their own), contours with their
// holes (cv::findContours, RETR_CCOMP), cv::approxPolyDP to convex quadrilaterals of plausible
// area (or a polygon cut by the image border with four real sides left: its hidden corners are
// extrapolated; with three, the border line stands in for the fourth; those corners are cut),
// then per side the tracker's edge fit (trk_edge.h: area rule per row, robust line fit, the
// polarity of the quad) over the side less its ends, each corner the intersection of its two
// sides, three times, then once more from the parts of the sides near each corner (a side
// curved by lens distortion). Quads found at several thresholds are merged. Between the
// cameras: an assignment (branch and bound over all one-to-one matchings) scored on the
// epipolar distance of the nominal calibration relative to the other matches (a wrong
// calibration shifts every match alike), its absolute value (loosely), relative size and
// shape, corner order and image direction of the sides, and left-to-right / top-to-bottom
// order; unmatched quads cost a fixed penalty. Between the pairs: a quad whose corners moved
// by more than move_px in either camera is moving.
//
// Ownership: everything is returned by value in caller-owned structs; images are views, not
// kept. Nothing here is used in a control cycle (it allocates).
#ifndef TRK_ACQUIRE_H
#define TRK_ACQUIRE_H
#include <map>
#include <string>
#include <vector>

#include "trk_edge.h"
#include "vs.h"

namespace trk {

// The [acquire] table and the [acquire NAME] sections of the tracker config (trk_config.h).
struct AcquireParams {
  std::string tool = "tool";                  // name of the moving plate ("" = no tool)
  std::vector<std::string> targets = {"target"};  // static plates, in the naming order
  std::map<std::string, double> roll_deg;     // per plate: in-image roll hint, deg (CCW on screen)
  double min_area_px = 80;                    // quads smaller than this are not plates, px^2
  double max_area_px = 200000;                // nor larger ones, px^2
  double min_contrast = 20;                   // weakest plate edge, grey levels
  double blur_px = 0;                         // expected image blur sigma, px
  double max_rms_px = 0.5;                    // largest rms residual of a side's line fit, px
  double margin_px = 8;                       // corners nearer the image border are not usable
  double move_px = 0.5;                       // a corner moving more between the pairs: tool
  double max_move_px = 60;                    // farther: not the same quad, px
  double tie_px = 5;                          // centroids this close in u are ordered by area
  double epipolar_px = 20;                    // spread of epipolar offsets between plates, px
  double max_epipolar_px = 150;               // a match's epipolar distance at most this, px
};

// One plate's outline in one image.
struct AcqQuad {
  double u[4] = {}, v[4] = {};   // corners, px, positive signed area order (clockwise on screen)
  bool inside[4] = {};           // corner inside the image and >= margin_px from its border
  bool cut[4] = {};              // corner beyond the image border (extrapolated from its sides,
                                 // or where a side leaves the image when the side between is
                                 // beyond it too)
  double sigma_px[4] = {};       // 1-sigma corner position from the two side fits, px
  double lp[4][2] = {}, lt[4][2] = {};  // side k: a point on it and its unit direction k -> k+1
  double area_px = 0;            // area of the quad (extrapolated corners included), px^2
  double cu = 0, cv = 0;         // mean of the four corners, px
  int polarity = 1;              // +1 brighter than its surround, -1 darker (a hole, a slot)
  bool partial = false;          // cut by the image border: some corners extrapolated
  double rms_px = 0;             // largest rms residual of its side fits, px
  double contrast = 0;           // smallest grey-level step of its sides
};

// Why an outline (or a whole quad, or a match) was not used.
struct AcqReject {
  int camera = 0;                // 0 or 1 (-1: both)
  double u = 0, v = 0;           // where, px (camera 0 for a stereo reason)
  std::string reason;
};

// A match between quad q0 of camera 0 and quad q1 of camera 1: corner k of q0 is corner
// (k + shift) % 4 of q1.
struct AcqMatch {
  int q0 = -1, q1 = -1, shift = 0;
  double epipolar_px[4] = {};    // signed distance of each corner in camera 1 from the
                                 // epipolar line of its camera-0 corner (nominal calibration)
  double epipolar_mean_px = 0;   // their mean (signed), px
  double cost = 0;               // the match's share of the assignment's cost
};

// One named corner in one camera: what CMD_INIT_CORNER needs.
struct AcqCorner {
  std::string name;              // "<object>.<bl|br|tr|tl>"
  int camera = 0;
  double u = 0, v = 0;           // px
  double angle_rad[2] = {};      // arm directions leaving the corner along the quad's sides
                                 // (bl: to br, to tl; br: bl, tr; tr: tl, br; tl: tr, bl)
  double sigma_px = 0;           // 1-sigma position, px
  bool usable = false;           // inside the image with margin (else reason says why)
  std::string reason;            // "" or why it is not usable
};

struct AcqObject {
  std::string name;              // from the config; "" = found but not named (see rejected)
  bool moving = false;
  int quad[2] = {-1, -1};        // indices into AcqResult::quads[camera]
  int shift = 0;                 // as AcqMatch
  double epipolar_px = 0;        // mean |epipolar distance| of its corners in camera 1, px
  double epipolar_signed_px = 0; // mean signed distance, px
  double motion_px[2] = {-1, -1};// largest corner motion between the pairs per camera (-1: the
                                 // quad was not found in the other pair)
  double roll_deg = 0;           // the roll hint its corners were named with
};

struct AcqResult {
  std::vector<AcqQuad> quads[2];       // quads of the primary pair, per camera
  std::vector<AcqMatch> matches;       // stereo matches of the primary pair
  std::vector<AcqObject> objects;      // named (and moving/unnamed) plates
  std::vector<AcqCorner> corners;      // 4 per named object and camera
  std::vector<AcqReject> rejected;     // diagnostics
  std::vector<std::pair<std::string, std::string>> missing;  // object name -> why not found
};

// Nominal camera of config/cameras.ini ("nominal" or "true", index 0/1) as libvs's model, and
// its image size. Returns 0 or -1 with a message naming file, line and key in *err.
int acq_camera_load(const char *path, const char *kind, int index, vs_camera_t *cam, int *width,
                    int *height, std::string *err);

// Finds the quads of one image. Appends to *quads and (reasons for outlines of at least
// min_area_px / 4 that were not quads) to *rejected with the given camera index.
void acq_detect(const Image &img, int camera, const AcquireParams &p, std::vector<AcqQuad> *quads,
                std::vector<AcqReject> *rejected);

// Matches quads of camera 0 and 1 under the nominal calibration cams[2]. Unmatched quads are
// reported in *rejected.
void acq_match(const std::vector<AcqQuad> &q0, const std::vector<AcqQuad> &q1,
               const vs_camera_t cams[2], const AcquireParams &p, std::vector<AcqMatch> *matches,
               std::vector<AcqReject> *rejected);

// The whole acquisition. primary[2] is the pair whose positions are reported (normally the
// pair after the jog: where the arm is now), other[2] the pair it is compared with to find the
// moving plate (the same pair twice: nothing moves, no tool). Returns 0, or -1 with *err when
// the input is unusable (no image, sizes differ).
int acquire(const Image primary[2], const Image other[2], const vs_camera_t cams[2],
            const AcquireParams &p, AcqResult *out, std::string *err);

// Names the four corners of quad q (camera 0) given the roll hint: returns in names[k] the
// corner name ("bl", ...) of corner k. The rule (docs/tracker.md): the bottom side is the side
// whose outward normal is nearest to the plate's image "down" (0, 1) turned by the hint
// (roll_deg counter-clockwise on the screen: down = (sin r, cos r)); bl is its end with the
// smaller coordinate along the plate's image "right" (cos r, -sin r); tl is bl's other
// neighbour, tr br's.
void acq_corner_names(const AcqQuad &q, double roll_deg, const char *names[4]);

// A corner snapped near (x, y) in img: from the quads of that image (nearest corner within
// radius_px), else the strongest Shi-Tomasi corner within radius_px with its two arms from the
// local edge directions, refined by two edge fits and their intersection. Returns 0 and *out
// (name empty; quad, corner = the quad's index and corner, or -1), or -1 with *why.
struct AcqSnap {
  double u = 0, v = 0, angle_rad[2] = {}, sigma_px = 0;
  int quad = -1, corner = -1;
};
int acq_snap(const Image &img, const std::vector<AcqQuad> &quads, double x, double y,
             double radius_px, const AcquireParams &p, AcqSnap *out, std::string *why);

// Refines a corner near (x, y) with arms leaving it at a1, a2 (rad): an edge fit along each arm
// (from gap to gap + length px) and their intersection. Returns 0 and *out, or -1 with *why.
int acq_refine_corner(const Image &img, double x, double y, double a1, double a2,
                      const AcquireParams &p, AcqSnap *out, std::string *why);

// Signed distance (px of camera 1) of (u1, v1) in camera 1 from the epipolar line of (u0, v0)
// of camera 0 under cams[2] (positive below the line). Returns 0 or a VS_E_* code.
int acq_epipolar_distance(const vs_camera_t cams[2], double u0, double v0, double u1, double v1,
                          double *d_px);

// The epipolar curve in camera `to` of pixel (u, v) of the other camera: the ray's points at
// depths 100 mm .. 10 m projected into `to` (with its distortion), n points (n >= 2), only
// those in front of the camera. Returns the number of points written to uv[2 * k].
int acq_epipolar_curve(const vs_camera_t cams[2], int to, double u, double v, int n, double *uv);

}  // namespace trk
#endif
