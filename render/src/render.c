/* Exact-coverage polygon renderer (see hr/render.h).
 *
 * Coverage of pixel i in row strip [y0, y1] by a polygon P: by Green's theorem,
 *   area(P ∩ strip ∩ {x > L}) - area(P ∩ strip ∩ {x > R}) = s * sum over edges of
 *   -∫ clamp(R - x(y), 0, 1) dy   (edge pieces clipped to the strip; horizontal clip edges
 * have dy = 0 and add nothing), with s = +1 or -1 from the polygon's orientation. Along one
 * edge piece x is linear in y, so the integral is dy times the mean of the clamp over
 * [xl, xr], which has a closed form. Pixels wholly right of the piece get the full dy; that
 * part goes into a difference array and is prefix-summed, so each edge costs only the pixels
 * it crosses. */
#include "hr/render.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

/* G(t) = ∫_0^t clamp(s, 0, 1) ds */
static double ramp_int(double t)
{
  if (t <= 0.0) return 0.0;
  if (t < 1.0) return 0.5 * t * t;
  return t - 0.5;
}

typedef struct {
  int r0, r1, c0, c1;   /* bbox in pixels, inclusive */
  int bw;               /* c1 - c0 + 1 */
  double *acc;          /* (r1 - r0 + 1) rows of (bw + 1): coverage after finish */
} cov_t;

static bool poly_ok(const double *xy, int n)
{
  if (!xy || n < 3) return false;
  for (int k = 0; k < 2 * n; k++)
    if (!isfinite(xy[k]) || fabs(xy[k]) > 1e7) return false;
  return true;
}

/* Adds the contribution of edge piece (xa, ya)-(xb, yb), already inside strip row r, with
 * signed height dy, to acc row `row` (bw + 1 entries, column offset c0). */
static void piece_add(double *row, int c0, int bw, double xa, double xb, double dy)
{
  double xl = xa < xb ? xa : xb, xr = xa < xb ? xb : xa;
  int k0 = (int)floor(xl + 0.5) - c0;
  int k1 = (int)floor(xr + 0.5) - c0;
  /* pixels wholly right of the piece: g = 1 */
  int kf = k1 + 1 < 0 ? 0 : k1 + 1;
  if (kf <= bw - 1) row[kf] += dy;
  int ka = k0 < 0 ? 0 : k0, kb = k1 > bw - 1 ? bw - 1 : k1;
  double span = xr - xl;
  for (int k = ka; k <= kb; k++) {
    double L = (double)(k + c0) - 0.5;   /* left boundary of pixel */
    double meanh;
    if (span > 1e-9)
      meanh = (ramp_int(xr - L) - ramp_int(xl - L)) / span;
    else {
      double t = 0.5 * (xl + xr) - L;
      meanh = t <= 0.0 ? 0.0 : (t >= 1.0 ? 1.0 : t);
    }
    /* g = 1 - h; the difference array carries the constant part, so undo it locally */
    row[k] += dy * (1.0 - meanh);
    row[k + 1] -= dy * (1.0 - meanh);
  }
}

/* Twice the signed area of the polygon and its bounding box. */
static double poly_bounds(const double *xy, int n, double *xmin, double *xmax, double *ymin,
                          double *ymax)
{
  double area2 = 0.0;
  *xmin = *xmax = xy[0];
  *ymin = *ymax = xy[1];
  for (int k = 0; k < n; k++) {
    double x = xy[2 * k], y = xy[2 * k + 1];
    double xn = xy[2 * ((k + 1) % n)], yn = xy[2 * ((k + 1) % n) + 1];
    area2 += x * yn - xn * y;
    if (x < *xmin) *xmin = x;
    if (x > *xmax) *xmax = x;
    if (y < *ymin) *ymin = y;
    if (y > *ymax) *ymax = y;
  }
  return area2;
}

/* Adds edge k (its pieces in the rows r0..r1 of the bbox) to c->acc; s is the orientation. */
static void edge_add(cov_t *c, const double *xy, int n, int k, double s)
{
  double xa = xy[2 * k], ya = xy[2 * k + 1];
  double xb = xy[2 * ((k + 1) % n)], yb = xy[2 * ((k + 1) % n) + 1];
  if (ya == yb) return;
  double sgn = yb > ya ? 1.0 : -1.0;
  double ylo = ya < yb ? ya : yb, yhi = ya < yb ? yb : ya;
  double dxdy = (xb - xa) / (yb - ya);
  int ja = (int)floor(ylo + 0.5), jb = (int)floor(yhi + 0.5);
  if (ja < c->r0) ja = c->r0;
  if (jb > c->r1) jb = c->r1;
  for (int j = ja; j <= jb; j++) {
    double y0 = j - 0.5 > ylo ? j - 0.5 : ylo;
    double y1 = j + 0.5 < yhi ? j + 0.5 : yhi;
    if (y1 <= y0) continue;
    /* x at the clip heights, computed from the nearer endpoint for accuracy */
    double x0 = xa + (y0 - ya) * dxdy, x1 = xa + (y1 - ya) * dxdy;
    piece_add(c->acc + (size_t)(j - c->r0) * (size_t)(c->bw + 1), c->c0, c->bw, x0, x1,
              s * sgn * (y1 - y0));
  }
}

/* The difference array of each row to coverage. */
static void rows_prefix_sum(cov_t *c)
{
  for (int j = 0; j <= c->r1 - c->r0; j++) {
    double *row = c->acc + (size_t)j * (size_t)(c->bw + 1), run = 0.0;
    for (int k = 0; k < c->bw; k++) {
      run += row[k];
      row[k] = run;
    }
  }
}

/* Computes the coverage of the polygon over its bbox clipped to the image. Returns 0 (with
 * c->acc == NULL if nothing is inside), or HR_E*. */
static int cov_compute(cov_t *c, int width, int height, const double *xy, int n)
{
  memset(c, 0, sizeof *c);
  if (width <= 0 || height <= 0 || !poly_ok(xy, n)) return HR_EINVAL;
  double xmin, xmax, ymin, ymax;
  double area2 = poly_bounds(xy, n, &xmin, &xmax, &ymin, &ymax);
  if (area2 == 0.0) return HR_OK;
  double s = area2 > 0.0 ? -1.0 : 1.0;  /* coverage = -s_orient * sum ∫ g dy */
  int r0 = (int)floor(ymin + 0.5), r1 = (int)floor(ymax + 0.5);
  int c0 = (int)floor(xmin + 0.5), c1 = (int)floor(xmax + 0.5);
  r0 = r0 < 0 ? 0 : r0;
  r1 = r1 > height - 1 ? height - 1 : r1;
  c0 = c0 < 0 ? 0 : c0;
  c1 = c1 > width - 1 ? width - 1 : c1;
  if (r0 > r1 || c0 > c1) return HR_OK;
  cov_t t = {.r0 = r0, .r1 = r1, .c0 = c0, .c1 = c1, .bw = c1 - c0 + 1};
  t.acc = calloc((size_t)(r1 - r0 + 1) * (size_t)(t.bw + 1), sizeof *t.acc);
  if (!t.acc) return HR_ENOMEM;
  for (int k = 0; k < n; k++) edge_add(&t, xy, n, k, s);
  rows_prefix_sum(&t);
  *c = t;
  return HR_OK;
}

static inline double cov_at(const cov_t *c, int j, int i)
{
  double v = c->acc[(size_t)(j - c->r0) * (size_t)(c->bw + 1) + (size_t)(i - c->c0)];
  return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
}

int hr_polygon_coverage(double *cov, int width, int height, const double *xy, int n)
{
  if (!cov) return HR_EINVAL;
  cov_t c;
  int r = cov_compute(&c, width, height, xy, n);
  if (r != HR_OK || !c.acc) return r;
  for (int j = c.r0; j <= c.r1; j++)
    for (int i = c.c0; i <= c.c1; i++)
      cov[(size_t)j * (size_t)width + (size_t)i] +=
          c.acc[(size_t)(j - c.r0) * (size_t)(c.bw + 1) + (size_t)(i - c.c0)];
  free(c.acc);
  return HR_OK;
}

static inline uint8_t q8(double v)
{
  if (!(v > 0.0)) return 0;   /* also NaN */
  if (v >= 255.0) return 255;
  return (uint8_t)(v + 0.5);
}

static bool dims_ok(const void *img, int width, int height, int stride)
{
  return img && width > 0 && height > 0 && stride >= width;
}

int hr_f32_fill(float *img, int width, int height, int stride, double grey)
{
  if (!dims_ok(img, width, height, stride) || !isfinite(grey)) return HR_EINVAL;
  for (int j = 0; j < height; j++)
    for (int i = 0; i < width; i++) img[(size_t)j * (size_t)stride + (size_t)i] = (float)grey;
  return HR_OK;
}

/* Blends grey into img (float or GRAY8 pixels) by the polygon's coverage. */
static int polygon_blend(void *img, bool gray8, int width, int height, int stride,
                         const double *xy, int n, double grey)
{
  if (!dims_ok(img, width, height, stride) || !isfinite(grey)) return HR_EINVAL;
  cov_t c;
  int r = cov_compute(&c, width, height, xy, n);
  if (r != HR_OK || !c.acc) return r;
  for (int j = c.r0; j <= c.r1; j++) {
    size_t row = (size_t)j * (size_t)stride;
    for (int i = c.c0; i <= c.c1; i++) {
      double a = cov_at(&c, j, i);
      if (!(a > 0.0)) continue;
      if (gray8) {
        uint8_t *p = (uint8_t *)img + row;
        p[i] = q8((1.0 - a) * p[i] + a * grey);
      } else {
        float *p = (float *)img + row;
        p[i] = (float)((1.0 - a) * p[i] + a * grey);
      }
    }
  }
  free(c.acc);
  return HR_OK;
}

int hr_f32_polygon(float *img, int width, int height, int stride, const double *xy, int n,
                   double grey)
{
  return polygon_blend(img, false, width, height, stride, xy, n, grey);
}

int hr_f32_blur(float *img, int width, int height, int stride, double sigma_px)
{
  if (!dims_ok(img, width, height, stride) || !isfinite(sigma_px) || sigma_px < 0.0 ||
      sigma_px > 100.0)
    return HR_EINVAL;
  if (sigma_px == 0.0) return HR_OK;
  int rad = (int)ceil(3.5 * sigma_px);
  float *k = malloc((size_t)(2 * rad + 1) * sizeof *k);
  float *tmp = malloc((size_t)width * (size_t)height * sizeof *tmp);
  int maxd = width > height ? width : height;
  float *line = malloc((size_t)(maxd + 2 * rad) * sizeof *line);
  if (!k || !tmp || !line) {
    free(k), free(tmp), free(line);
    return HR_ENOMEM;
  }
  double sum = 0.0;
  for (int t = -rad; t <= rad; t++) sum += exp(-0.5 * t * t / (sigma_px * sigma_px));
  for (int t = -rad; t <= rad; t++)
    k[t + rad] = (float)(exp(-0.5 * t * t / (sigma_px * sigma_px)) / sum);
  /* rows: img -> tmp */
  for (int j = 0; j < height; j++) {
    const float *src = img + (size_t)j * (size_t)stride;
    for (int i = -rad; i < width + rad; i++)
      line[i + rad] = src[i < 0 ? 0 : (i >= width ? width - 1 : i)];
    for (int i = 0; i < width; i++) {
      float a = 0.0f;
      for (int t = 0; t <= 2 * rad; t++) a += k[t] * line[i + t];
      tmp[(size_t)j * (size_t)width + (size_t)i] = a;
    }
  }
  /* columns: tmp -> img */
  for (int i = 0; i < width; i++) {
    for (int j = -rad; j < height + rad; j++)
      line[j + rad] = tmp[(size_t)(j < 0 ? 0 : (j >= height ? height - 1 : j)) * (size_t)width +
                          (size_t)i];
    for (int j = 0; j < height; j++) {
      float a = 0.0f;
      for (int t = 0; t <= 2 * rad; t++) a += k[t] * line[j + t];
      img[(size_t)j * (size_t)stride + (size_t)i] = a;
    }
  }
  free(k), free(tmp), free(line);
  return HR_OK;
}

static uint64_t splitmix64(uint64_t *s)
{
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double hr_randn(uint64_t *rng)
{
  /* Box-Muller with u1 in (0, 1] so the log is finite */
  double u1 = ((double)(splitmix64(rng) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  double u2 = (double)(splitmix64(rng) >> 11) * (1.0 / 9007199254740992.0);
  return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

int hr_f32_noise(float *img, int width, int height, int stride, double sigma_grey, uint64_t *rng)
{
  if (!dims_ok(img, width, height, stride) || !rng || !isfinite(sigma_grey) || sigma_grey < 0.0)
    return HR_EINVAL;
  if (sigma_grey == 0.0) return HR_OK;
  /* Box-Muller, both outputs of each pair used */
  size_t total = (size_t)width * (size_t)height, k = 0;
  while (k < total) {
    double u1 = ((double)(splitmix64(rng) >> 11) + 1.0) * (1.0 / 9007199254740992.0);
    double u2 = (double)(splitmix64(rng) >> 11) * (1.0 / 9007199254740992.0);
    double r = sigma_grey * sqrt(-2.0 * log(u1)), sn, cs;
    sincos(6.283185307179586 * u2, &sn, &cs);
    for (int h = 0; h < 2 && k < total; h++, k++) {
      size_t j = k / (size_t)width, i = k % (size_t)width;
      img[j * (size_t)stride + i] += (float)(r * (h ? sn : cs));
    }
  }
  return HR_OK;
}

int hr_f32_to_gray8(const float *img, int width, int height, int stride, uint8_t *out,
                    int out_stride)
{
  if (!dims_ok(img, width, height, stride) || !dims_ok(out, width, height, out_stride))
    return HR_EINVAL;
  for (int j = 0; j < height; j++)
    for (int i = 0; i < width; i++)
      out[(size_t)j * (size_t)out_stride + (size_t)i] =
          q8(img[(size_t)j * (size_t)stride + (size_t)i]);
  return HR_OK;
}

int hr_gray8_fill(uint8_t *img, int width, int height, int stride, double grey)
{
  if (!dims_ok(img, width, height, stride) || !isfinite(grey)) return HR_EINVAL;
  uint8_t g = q8(grey);
  for (int j = 0; j < height; j++) memset(img + (size_t)j * (size_t)stride, g, (size_t)width);
  return HR_OK;
}

int hr_gray8_polygon(uint8_t *img, int width, int height, int stride, const double *xy, int n,
                     double grey)
{
  return polygon_blend(img, true, width, height, stride, xy, n, grey);
}

/* GRAY8 blur and noise go through a float copy so that rounding happens once. */
static int gray8_via_f32(uint8_t *img, int width, int height, int stride, double sigma,
                         uint64_t *rng, bool noise)
{
  if (!dims_ok(img, width, height, stride)) return HR_EINVAL;
  float *f = malloc((size_t)width * (size_t)height * sizeof *f);
  if (!f) return HR_ENOMEM;
  for (int j = 0; j < height; j++)
    for (int i = 0; i < width; i++)
      f[(size_t)j * (size_t)width + (size_t)i] = img[(size_t)j * (size_t)stride + (size_t)i];
  int r = noise ? hr_f32_noise(f, width, height, width, sigma, rng)
                : hr_f32_blur(f, width, height, width, sigma);
  if (r == HR_OK) r = hr_f32_to_gray8(f, width, height, width, img, stride);
  free(f);
  return r;
}

int hr_gray8_blur(uint8_t *img, int width, int height, int stride, double sigma_px)
{
  if (isfinite(sigma_px) && sigma_px == 0.0 && dims_ok(img, width, height, stride)) return HR_OK;
  return gray8_via_f32(img, width, height, stride, sigma_px, NULL, false);
}

int hr_gray8_noise(uint8_t *img, int width, int height, int stride, double sigma_grey,
                   uint64_t *rng)
{
  if (!rng) return HR_EINVAL;
  if (isfinite(sigma_grey) && sigma_grey == 0.0 && dims_ok(img, width, height, stride))
    return HR_OK;
  return gray8_via_f32(img, width, height, stride, sigma_grey, rng, true);
}
