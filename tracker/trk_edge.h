// trk_edge.h — the primitive: an edge segment tracked in the style of the report's system (§5):
// a segment of `length_px` along the predicted edge, searched ±`search_px` perpendicular to it,
// one sub-pixel edge position per image row (or column) it crosses, a robust line fit, and the
// edge's orientation and polarity carried from frame to frame.
//
// Pixel frame: origin at the centre of the top-left pixel, u (x) right, v (y) down; pixel (i, j)
// covers [i-0.5, i+0.5] x [j-0.5, j+0.5] (lcmtypes/feature_t.lcm, render/include/hr/render.h).
//
// Sub-pixel estimate: an edge more vertical than horizontal is sampled along image rows, one
// more horizontal along columns, so no interpolation is needed. In each row the crossing is
// found at the maximum of a [-1 -1 0 1 1] derivative and then measured by the area rule
//   x_edge = kb + 0.5 - sum_{m=ka}^{kb} (p_m - A) / (B - A)
// with A, B the grey levels on either side (medians over the whole segment). For an
// area-sampled straight edge this is exact at any slope and under any symmetric blur, as long
// as the window ka..kb holds the whole transition; it is linear in the pixels, so noise averages
// out along the segment. The first pass uses a window of +-(2 + 2.5 blur_px) around the
// derivative maximum; two more passes use the smallest window that holds the fitted line's
// crossing of the row, widened by 0.25 + 2.5 blur_px on each side (every pixel in the window
// adds its noise, only the partly covered ones carry the position).
//
// Unblurred images (blur_px = 0, pixel_fit): the third pass is replaced by a refinement on the
// pixels: Gauss–Newton on the line of the exact-coverage model p = A + (B - A) c, c the area of
// the pixel on the B side, over the pixels the line crosses in the inlier rows (the grey levels
// from the first pass). It weights every pixel by the information it carries, the maximum
// likelihood estimate under Gaussian noise, and so approaches the Cramér–Rao bound of the
// segment's pixels (docs/tracker.md); the fit's sigma is then its covariance.
#ifndef TRK_EDGE_H
#define TRK_EDGE_H
#include <cstddef>
#include <cstdint>

namespace trk {

// A GRAY8 image view; not owned.
struct Image {
  const uint8_t *data = nullptr;
  int width = 0, height = 0, stride = 0;
  int at(int x, int y) const { return data[(std::size_t)y * (std::size_t)stride + (std::size_t)x]; }
};

struct EdgeParams {
  double length_px = 20.0;     // segment length along the edge
  double search_px = 10.0;     // search half-width perpendicular to the predicted edge
  double blur_px = 0.0;        // expected blur sigma of the images: widens the area-rule window
  double max_turn_rad = 0.26;  // a fit turned further than this from the prediction is rejected
  double min_contrast = 20.0;  // grey levels: weaker edges are not found
  bool pixel_fit = true;       // unblurred images (blur_px = 0): the line refined on its pixels
};

struct EdgeFit {
  bool found = false;
  double px = 0, py = 0;       // point of the fitted line nearest the predicted centre, px
  double tx = 1, ty = 0;       // unit direction, oriented like the prediction
  int polarity = 0;            // sign of (grey on the +n side - grey on the -n side), n = t rotated +90°
  double contrast = 0;         // |B - A|, grey levels
  int nsamples = 0;            // rows/columns sampled
  int ninliers = 0;            // samples kept by the robust fit
  double rms_px = 0;           // rms residual of the inliers, px
  double sigma_d_px = 0;       // 1-sigma of the line's offset at px, py from the residuals
  double sigma_theta = 0;      // 1-sigma of the direction, rad
};

// Fits the edge near the segment centred at (cx, cy) with direction theta (rad, pixel frame).
// polarity: +1/-1 to accept only that polarity, 0 to take the stronger one. search_px overrides
// p.search_px when > 0. Never allocates. Returns the fit (found = false when too few samples
// were usable); all outputs are finite.
EdgeFit edge_fit(const Image &img, const EdgeParams &p, double cx, double cy, double theta,
                 int polarity, double search_px);

// Intersection of the lines through (p1, t1) and (p2, t2). Returns false if they are parallel
// within sin(angle) < 1e-6.
bool line_intersect(double p1x, double p1y, double t1x, double t1y, double p2x, double p2y,
                    double t2x, double t2y, double *x, double *y);

}  // namespace trk
#endif
