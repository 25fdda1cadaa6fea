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
#ifdef __SSE2__
#include <emmintrin.h>
#endif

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

/* Blur: the kernel is symmetric, so each output is k[0] x[i] + sum over t = 1..rad of
 * k[t] (x[i - t] + x[i + t]): rad + 1 products instead of 2 rad + 1, and no division. Both
 * passes run along rows, the vertical one combining whole rows of the horizontal pass's output
 * (the rows at j - t and j + t, clamped at the borders), so every load is contiguous and four
 * pixels go through SSE2 at once; a column walk would touch a new cache line per pixel. */
#define BLUR_RAD_MAX 350   /* ceil(3.5 x the largest sigma, 100 px) */

/* y[m] = k[0] c[m] + sum_{t=1..rad} k[t] (lo[t][m] + hi[t][m]), m in [0, n). */
static void blur_sym(float *restrict y, const float *c, const float *const *lo,
                     const float *const *hi, const float *k, int rad, int n)
{
  int m = 0;
#ifdef __SSE2__
  const __m128 k0 = _mm_set1_ps(k[0]);
  for (; m + 8 <= n; m += 8) {   /* two vectors a tap: the tap's weight and rows loaded once */
    __m128 a = _mm_mul_ps(k0, _mm_loadu_ps(c + m)), b = _mm_mul_ps(k0, _mm_loadu_ps(c + m + 4));
    for (int t = 1; t <= rad; t++) {
      const __m128 kt = _mm_set1_ps(k[t]);
      const float *l = lo[t] + m, *h = hi[t] + m;
      a = _mm_add_ps(a, _mm_mul_ps(kt, _mm_add_ps(_mm_loadu_ps(l), _mm_loadu_ps(h))));
      b = _mm_add_ps(b, _mm_mul_ps(kt, _mm_add_ps(_mm_loadu_ps(l + 4), _mm_loadu_ps(h + 4))));
    }
    _mm_storeu_ps(y + m, a);
    _mm_storeu_ps(y + m + 4, b);
  }
  for (; m + 4 <= n; m += 4) {
    __m128 a = _mm_mul_ps(k0, _mm_loadu_ps(c + m));
    for (int t = 1; t <= rad; t++)
      a = _mm_add_ps(a, _mm_mul_ps(_mm_set1_ps(k[t]),
                                   _mm_add_ps(_mm_loadu_ps(lo[t] + m), _mm_loadu_ps(hi[t] + m))));
    _mm_storeu_ps(y + m, a);
  }
#endif
  for (; m < n; m++) {
    float a = k[0] * c[m];
    for (int t = 1; t <= rad; t++) a += k[t] * (lo[t][m] + hi[t][m]);
    y[m] = a;
  }
}

static int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* y[i] for i in [i0, i1) of a row x of n floats, its borders replicated. */
static void blur_clamped(float *restrict y, const float *x, int n, const float *k, int rad,
                         int i0, int i1)
{
  for (int i = i0; i < i1; i++) {
    float a = k[0] * x[i];
    for (int t = 1; t <= rad; t++) a += k[t] * (x[clampi(i - t, 0, n - 1)] + x[clampi(i + t, 0, n - 1)]);
    y[i] = a;
  }
}

/* One row, borders replicated: x -> y (n floats each). */
static void blur_row(float *restrict y, const float *x, int n, const float *k, int rad)
{
  const float *lo[BLUR_RAD_MAX + 1], *hi[BLUR_RAD_MAX + 1];
  int in0 = rad < n ? rad : n, in1 = n - rad > in0 ? n - rad : in0;   /* [in0, in1) needs no clamp */
  blur_clamped(y, x, n, k, rad, 0, in0);
  if (in1 > in0) {
    for (int t = 1; t <= rad; t++) {
      lo[t] = x + in0 - t;
      hi[t] = x + in0 + t;
    }
    blur_sym(y + in0, x + in0, lo, hi, k, rad, in1 - in0);
  }
  blur_clamped(y, x, n, k, rad, in1, n);
}

int hr_f32_blur_ws(float *img, int width, int height, int stride, double sigma_px, float *ws,
                   size_t ws_floats)
{
  if (!dims_ok(img, width, height, stride) || !isfinite(sigma_px) || sigma_px < 0.0 ||
      sigma_px > 100.0)
    return HR_EINVAL;
  if (sigma_px == 0.0) return HR_OK;
  if (!ws || ws_floats < (size_t)width * (size_t)height) return HR_EINVAL;
  int rad = (int)ceil(3.5 * sigma_px);
  float k[BLUR_RAD_MAX + 1];
  double sum = 0.0;
  for (int t = -rad; t <= rad; t++) sum += exp(-0.5 * t * t / (sigma_px * sigma_px));
  for (int t = 0; t <= rad; t++) k[t] = (float)(exp(-0.5 * t * t / (sigma_px * sigma_px)) / sum);
  /* rows: img -> ws */
  for (int j = 0; j < height; j++)
    blur_row(ws + (size_t)j * (size_t)width, img + (size_t)j * (size_t)stride, width, k, rad);
  /* columns, a row at a time: ws -> img */
  const float *lo[BLUR_RAD_MAX + 1], *hi[BLUR_RAD_MAX + 1];
  for (int j = 0; j < height; j++) {
    for (int t = 1; t <= rad; t++) {
      lo[t] = ws + (size_t)clampi(j - t, 0, height - 1) * (size_t)width;
      hi[t] = ws + (size_t)clampi(j + t, 0, height - 1) * (size_t)width;
    }
    blur_sym(img + (size_t)j * (size_t)stride, ws + (size_t)j * (size_t)width, lo, hi, k, rad,
             width);
  }
  return HR_OK;
}

int hr_f32_blur(float *img, int width, int height, int stride, double sigma_px)
{
  if (!dims_ok(img, width, height, stride) || !isfinite(sigma_px) || sigma_px < 0.0 ||
      sigma_px > 100.0)
    return HR_EINVAL;
  if (sigma_px == 0.0) return HR_OK;
  size_t n = (size_t)width * (size_t)height;
  float *ws = malloc(n * sizeof *ws);
  if (!ws) return HR_ENOMEM;
  int r = hr_f32_blur_ws(img, width, height, stride, sigma_px, ws, n);
  free(ws);
  return r;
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

/* Image noise: counter-based, so every pixel's draw is a function of (frame key, pixel index)
 * alone: pixels independent of each other and of the order they are visited in, and one call
 * independent of the next (a new key). The hash is wyrand's (a 64 x 64 -> 128 bit product of a
 * Weyl counter, high ^ low half), which passes BigCrush and PractRand as a stream. Its 8 bytes
 * are 8 independent uniforms on 0..255 (mean 127.5, variance (256^2 - 1) / 12 = 5461.25), and
 * their sum is the Irwin-Hall approximation of a normal: mean 1020, variance 8 x 5461.25 =
 * 43690 exactly, range +-4.88 sd, excess kurtosis -0.15. A Box-Muller pair per two pixels (a
 * log, a sqrt, a sine and a cosine) costs over ten times as much; a table of normal samples
 * repeats itself and is a cache miss per pixel. The byte sums are one SSE2 psadbw per two
 * pixels. The frame key is a splitmix64 output of the caller's state, not the state itself:
 * wyrand's outputs at nearby counters are correlated, and seeds 1 and 2 must not give related
 * frames. */
#define NOISE_WEYL 0xa0761d6478bd642full
#define NOISE_WYMUL 0xe7037ed1a0b428dbull
#define NOISE_SUM_MEAN 1020
#define NOISE_SUM_VAR 43690.0

static inline uint64_t noise_hash(uint64_t c)
{
  __uint128_t t = (__uint128_t)c * (c ^ NOISE_WYMUL);
  return (uint64_t)(t >> 64) ^ (uint64_t)t;
}

static inline int noise_byte_sum(uint64_t h)
{
  uint64_t t = (h & 0x00FF00FF00FF00FFull) + ((h >> 8) & 0x00FF00FF00FF00FFull);
  t = (t & 0x0000FFFF0000FFFFull) + ((t >> 16) & 0x0000FFFF0000FFFFull);
  return (int)((uint32_t)t + (uint32_t)(t >> 32));
}

/* Adds the noise of row pixels [i0, n) whose counters follow *c, scale s per sum unit. */
static void noise_row_tail(float *row, int i0, int n, float s, uint64_t *c)
{
  for (int i = i0; i < n; i++)
    row[i] += s * (float)(noise_byte_sum(noise_hash(*c += NOISE_WEYL)) - NOISE_SUM_MEAN);
}

#ifdef __SSE2__
/* Four pixels at a time; the same sums and the same float operations as noise_row_tail. */
static void noise_row(float *row, int n, float s, uint64_t *c)
{
  const __m128i zero = _mm_setzero_si128(), mean = _mm_set1_epi32(NOISE_SUM_MEAN);
  const __m128 vs = _mm_set1_ps(s);
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    uint64_t h0 = noise_hash(*c += NOISE_WEYL), h1 = noise_hash(*c += NOISE_WEYL);
    uint64_t h2 = noise_hash(*c += NOISE_WEYL), h3 = noise_hash(*c += NOISE_WEYL);
    /* psadbw: the byte sum of each 64-bit half, in its low 16 bits */
    __m128i s01 = _mm_sad_epu8(_mm_set_epi64x((long long)h1, (long long)h0), zero);
    __m128i s23 = _mm_sad_epu8(_mm_set_epi64x((long long)h3, (long long)h2), zero);
    __m128i sums = _mm_castps_si128(_mm_shuffle_ps(_mm_castsi128_ps(s01), _mm_castsi128_ps(s23),
                                                   _MM_SHUFFLE(2, 0, 2, 0)));
    __m128 z = _mm_mul_ps(vs, _mm_cvtepi32_ps(_mm_sub_epi32(sums, mean)));
    _mm_storeu_ps(row + i, _mm_add_ps(_mm_loadu_ps(row + i), z));
  }
  noise_row_tail(row, i, n, s, c);
}
#else
static void noise_row(float *row, int n, float s, uint64_t *c)
{
  noise_row_tail(row, 0, n, s, c);
}
#endif

int hr_f32_noise(float *img, int width, int height, int stride, double sigma_grey, uint64_t *rng)
{
  if (!dims_ok(img, width, height, stride) || !rng || !isfinite(sigma_grey) || sigma_grey < 0.0)
    return HR_EINVAL;
  if (sigma_grey == 0.0) return HR_OK;
  /* the frame's key; pixel k = j width + i draws hash(key + (k + 1) NOISE_WEYL) */
  uint64_t c = splitmix64(rng);
  float s = (float)(sigma_grey / sqrt(NOISE_SUM_VAR));
  for (int j = 0; j < height; j++) noise_row(img + (size_t)j * (size_t)stride, width, s, &c);
  return HR_OK;
}

/* Quantising: clamp to [0, 255] (NaN to 0), then round half up, floor(v + 0.5), as q8. */
static void gray8_row_tail(const float *src, uint8_t *dst, int i0, int n)
{
  for (int i = i0; i < n; i++) dst[i] = q8(src[i]);
}

#ifdef __SSE2__
/* Sixteen pixels at a time. maxps(v, 0) is 0 for a NaN v; trunc(v) and v - trunc(v) are exact
 * in float for 0 <= v <= 255, so adding (fraction >= 0.5) rounds exactly as q8 does. */
static void gray8_row(const float *src, uint8_t *dst, int n)
{
  const __m128 zero = _mm_setzero_ps(), top = _mm_set1_ps(255.0f), half = _mm_set1_ps(0.5f);
  int i = 0;
  for (; i + 16 <= n; i += 16) {
    __m128i r[4];
    for (int q = 0; q < 4; q++) {
      __m128 v = _mm_min_ps(_mm_max_ps(_mm_loadu_ps(src + i + 4 * q), zero), top);
      __m128i t = _mm_cvttps_epi32(v);
      __m128 up = _mm_cmpge_ps(_mm_sub_ps(v, _mm_cvtepi32_ps(t)), half);
      r[q] = _mm_sub_epi32(t, _mm_castps_si128(up));   /* the mask is -1 where rounding up */
    }
    __m128i lo = _mm_packs_epi32(r[0], r[1]), hi = _mm_packs_epi32(r[2], r[3]);
    _mm_storeu_si128((__m128i *)(dst + i), _mm_packus_epi16(lo, hi));
  }
  gray8_row_tail(src, dst, i, n);
}
#else
static void gray8_row(const float *src, uint8_t *dst, int n)
{
  gray8_row_tail(src, dst, 0, n);
}
#endif

int hr_f32_to_gray8(const float *img, int width, int height, int stride, uint8_t *out,
                    int out_stride)
{
  if (!dims_ok(img, width, height, stride) || !dims_ok(out, width, height, out_stride))
    return HR_EINVAL;
  for (int j = 0; j < height; j++)
    gray8_row(img + (size_t)j * (size_t)stride, out + (size_t)j * (size_t)out_stride, width);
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
