/* hr/render.h — exact-coverage (area-sampled) polygon renderer for GRAY8 test and simulation
 * images (library hrender, C11, no allocation except the scratch noted below).
 *
 * Pixel frame: pixel (i, j) = column i, row j covers the square [i-0.5, i+0.5] x [j-0.5, j+0.5];
 * coordinates are in pixels with the origin at the centre of the top-left pixel, x (u) to the
 * right, y (v) down (the frame of lcmtypes/feature_t.lcm).
 *
 * A polygon's coverage of a pixel is the exact area of polygon ∩ pixel square, computed
 * analytically (Green's theorem over the edges clipped to each pixel row; no supersampling), so
 * the coverages of a polygon inside the image sum to its area to rounding (~1e-12) and an edge's
 * position is encoded exactly in the grey levels of the pixels it crosses. Filling composites
 * over the buffer: out = (1 - c) out + c grey, so later polygons occlude earlier ones.
 * Polygons: any simple polygon (convex or not, either orientation). A self-intersecting one
 * gets its winding-number-weighted coverage clamped to [0, 1].
 *
 * Two canvases: float (hr_f32_*: compose a whole scene, blur, add noise, then quantise once with
 * hr_f32_to_gray8) and GRAY8 (hr_gray8_*: compose directly, rounding after each polygon).
 * Cost: a polygon's, the pixels its edges cross plus the area of its bounding box (coverage is a
 * difference array summed along each row of the box); blur, noise and quantising, the whole
 * image. bench_tracker's render.* figures (`make bench`, build/bench.json) time a 640x480 scene.
 *
 * Functions that act return 0, or a negative HR_E* code. Buffers are caller-owned. */
#ifndef HR_RENDER_H
#define HR_RENDER_H
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
  HR_OK = 0,
  HR_EINVAL = -1,   /* bad argument: NULL buffer, size <= 0, stride < width, n < 3, non-finite */
  HR_ENOMEM = -2    /* scratch allocation failed */
};

/* Adds the exact coverage (0..1, area of polygon ∩ pixel) of the polygon to cov (width x height
 * doubles, row-major, row stride = width). xy: n vertices as x0, y0, x1, y1, ... px, n >= 3,
 * closed implicitly. Allocates scratch of (bbox rows) x (bbox columns + 1) doubles per call
 * and frees it. Returns 0 or HR_E*. */
int hr_polygon_coverage(double *cov, int width, int height, const double *xy, int n);

/* Float canvas: width x height floats, row stride `stride` floats (>= width); grey in grey
 * levels (0 = black, 255 = white; values outside are kept until quantisation). */
int hr_f32_fill(float *img, int width, int height, int stride, double grey);
int hr_f32_polygon(float *img, int width, int height, int stride, const double *xy, int n,
                   double grey);
/* Separable Gaussian blur, sigma in px (0 = no-op; < 0 or > 100: HR_EINVAL), kernel radius
 * ceil(3.5 sigma), weights exp(-t^2 / (2 sigma^2)) normalised to sum 1, borders replicated,
 * in place; the pixels between width and stride are not touched. ws: the caller's workspace of
 * ws_floats >= width x height floats (not overlapping img; HR_EINVAL if NULL or smaller),
 * overwritten. Allocates nothing. */
int hr_f32_blur_ws(float *img, int width, int height, int stride, double sigma_px, float *ws,
                   size_t ws_floats);
/* hr_f32_blur_ws with a workspace of width x height floats allocated and freed per call. */
int hr_f32_blur(float *img, int width, int height, int stride, double sigma_px);
/* Adds zero-mean noise of variance sigma^2 to each pixel, sigma in grey levels (0 = no-op): the
 * Irwin-Hall approximation of a normal, the sum of 8 uniform bytes scaled to unit variance (the
 * variance is exact; range +-4.88 sigma, excess kurtosis -0.15). Counter-based: pixel (i, j)
 * draws the hash of (frame key + j width + i), so pixels are independent of each other and the
 * result does not depend on the stride. *rng is the caller's RNG state (any value as a seed);
 * each call takes its frame key from it and advances it by one step, so successive calls give
 * independent frames and equal states give equal images. */
int hr_f32_noise(float *img, int width, int height, int stride, double sigma_grey, uint64_t *rng);
/* Clamps to 0..255 and rounds half up (floor(v + 0.5)) into out (row stride out_stride bytes);
 * NaN gives 0. */
int hr_f32_to_gray8(const float *img, int width, int height, int stride, uint8_t *out,
                    int out_stride);

/* GRAY8 canvas: width x height bytes, row stride `stride` bytes (>= width). Results are rounded
 * to the nearest level and clamped to 0..255 after each operation. */
int hr_gray8_fill(uint8_t *img, int width, int height, int stride, double grey);
int hr_gray8_polygon(uint8_t *img, int width, int height, int stride, const double *xy, int n,
                     double grey);
int hr_gray8_blur(uint8_t *img, int width, int height, int stride, double sigma_px);
int hr_gray8_noise(uint8_t *img, int width, int height, int stride, double sigma_grey,
                   uint64_t *rng);

/* One standard normal sample from the RNG state (splitmix64 + Box-Muller), advancing it by two
 * steps. */
double hr_randn(uint64_t *rng);

#ifdef __cplusplus
}
#endif
#endif
