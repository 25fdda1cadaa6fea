// view_draw.h — the operator's window's picture: a header line (rates, costs), both cameras
// side by side, the tracked features over them (green ok, yellow weak, red lost at their last
// position; setpoints as diamonds; lines across the image), the running skill's role features
// (magenta rings, the position skill's S -> P arrow), the corner just placed and the proposal in
// the other camera with its epipolar curve, and two status lines. Drawn without anti-aliasing,
// so every mark has exactly its colour (the tests read them back).
#ifndef VIEW_DRAW_H
#define VIEW_DRAW_H
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "view_bus.h"
#include "view_pick.h"

namespace view {

// Where things are in the window, px. Camera c's image is at (origin_x(c), header), scaled by
// scale: image pixel (u, v) is at window (origin_x(c) + (u + 0.5) scale - 0.5, header + ...).
struct Layout {
  int w = 640, h = 480;          // camera image size, px
  double scale = 1.0;
  int header = 22, gap = 4, footer = 44;
  int iw() const { return (int)std::lround(w * scale); }
  int ih() const { return (int)std::lround(h * scale); }
  int width() const { return 2 * iw() + gap; }
  int height() const { return header + ih() + footer; }
  int origin_x(int cam) const { return cam == 0 ? 0 : iw() + gap; }
  cv::Point2d to_window(int cam, double u, double v) const
  {
    return {origin_x(cam) + (u + 0.5) * scale - 0.5, header + (v + 0.5) * scale - 0.5};
  }
  // The camera under window pixel (x, y) and the image position there; -1 if none.
  int camera_at(int x, int y, double *u, double *v) const;
};

extern const cv::Scalar kOk, kWeak, kLost, kRole, kPlaced, kProposal, kCurve;

// Both grey images (either may be empty: drawn black) into the canvas (made Layout-sized).
void draw_images(cv::Mat *canvas, const Layout &L, const cv::Mat grey[2]);
// The features of the newest FEATURES, and the status' role features over them.
void draw_features(cv::Mat *canvas, const Layout &L, const std::vector<FeatView> &feats,
                   const std::vector<std::string> &setpoints, const StatusView &st);
void draw_pick(cv::Mat *canvas, const Layout &L, const Placed &placed, const Proposal &prop);
// The header line and up to two status lines (text, colour).
void draw_text(cv::Mat *canvas, const Layout &L, const std::string &header,
               const std::vector<std::pair<std::string, cv::Scalar>> &lines);

// "RUNNING", "POSITION", "STALE_FEATURES", ... (status_t / skill_request_t names).
const char *state_name(int s);
const char *skill_name(int s);
const char *fault_name(int f);

}  // namespace view
#endif
