/* Check runner for render/ (hrender): exact coverage, edge positions, compositing, blur (against
 * a straightforward reference, and allocation-free with the caller's workspace: malloc is
 * wrapped with -Wl,--wrap=malloc), noise statistics (mean, variance, shape, independence per
 * pixel and per frame), quantising, argument checks. */
#include "check_main.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hr/render.h"

/* malloc wrapped: calls so far */
void *__real_malloc(size_t n);
void *__wrap_malloc(size_t n);
static long g_mallocs;
void *__wrap_malloc(size_t n) { return g_mallocs++, __real_malloc(n); }

enum { W = 64, H = 48 };

static double poly_area(const double *xy, int n)
{
  double a = 0.0;
  for (int k = 0; k < n; k++) {
    int m = (k + 1) % n;
    a += xy[2 * k] * xy[2 * m + 1] - xy[2 * m] * xy[2 * k + 1];
  }
  return fabs(0.5 * a);
}

static double cov_sum(const double *xy, int n, double *minc, double *maxc)
{
  static double cov[W * H];
  memset(cov, 0, sizeof cov);
  ck_assert_int_eq(hr_polygon_coverage(cov, W, H, xy, n), HR_OK);
  double s = 0.0, lo = 1e9, hi = -1e9;
  for (int k = 0; k < W * H; k++) {
    s += cov[k];
    if (cov[k] < lo) lo = cov[k];
    if (cov[k] > hi) hi = cov[k];
  }
  if (minc) *minc = lo;
  if (maxc) *maxc = hi;
  return s;
}

START_TEST(test_render__coverage_sums_to_area)
{
  /* triangle, rotated square, hexagon, a non-convex "L" and a star-shaped simple polygon, in
   * both orientations, with vertices at arbitrary sub-pixel positions */
  double tri[] = {3.3, 4.1, 40.7, 9.25, 17.05, 39.9};
  double sq[8], hex[12], star[20];
  for (int k = 0; k < 4; k++) {
    sq[2 * k] = 30.2 + 12.0 * cos(0.3 + k * M_PI / 2);
    sq[2 * k + 1] = 22.7 + 12.0 * sin(0.3 + k * M_PI / 2);
  }
  for (int k = 0; k < 6; k++) {
    hex[2 * k] = 31.1 + 15.3 * cos(0.1 + k * M_PI / 3);
    hex[2 * k + 1] = 23.4 + 15.3 * sin(0.1 + k * M_PI / 3);
  }
  for (int k = 0; k < 10; k++) {
    double r = (k % 2) ? 7.1 : 18.3;
    star[2 * k] = 32.17 + r * cos(0.05 + k * M_PI / 5);
    star[2 * k + 1] = 23.61 + r * sin(0.05 + k * M_PI / 5);
  }
  double ell[] = {5.5, 5.25, 30.1, 5.25, 30.1, 15.7, 14.3, 15.7, 14.3, 40.2, 5.5, 40.2};
  const double *polys[] = {tri, sq, hex, star, ell};
  int ns[] = {3, 4, 6, 10, 6};
  for (int p = 0; p < 5; p++) {
    for (int rev = 0; rev < 2; rev++) {
      double v[20];
      for (int k = 0; k < ns[p]; k++) {
        int src = rev ? ns[p] - 1 - k : k;
        v[2 * k] = polys[p][2 * src];
        v[2 * k + 1] = polys[p][2 * src + 1];
      }
      double lo, hi;
      double s = cov_sum(v, ns[p], &lo, &hi);
      ck_assert_msg(fabs(s - poly_area(v, ns[p])) < 1e-9, "polygon %d rev %d: sum %.12f area %.12f",
                    p, rev, s, poly_area(v, ns[p]));
      ck_assert_msg(lo > -1e-12 && hi < 1.0 + 1e-12, "polygon %d: coverage out of [0,1]", p);
    }
  }
}
END_TEST

START_TEST(test_render__exact_pixel_values)
{
  static double cov[W * H];
  /* a unit square on pixel (10, 7) covers exactly that pixel */
  double a[] = {9.5, 6.5, 10.5, 6.5, 10.5, 7.5, 9.5, 7.5};
  memset(cov, 0, sizeof cov);
  hr_polygon_coverage(cov, W, H, a, 4);
  for (int k = 0; k < W * H; k++) ck_assert(fabs(cov[k] - (k == 7 * W + 10 ? 1.0 : 0.0)) < 1e-12);
  /* shifted by half a pixel each way: four quarters */
  double b[] = {10, 7, 11, 7, 11, 8, 10, 8};
  memset(cov, 0, sizeof cov);
  hr_polygon_coverage(cov, W, H, b, 4);
  ck_assert(fabs(cov[7 * W + 10] - 0.25) < 1e-12 && fabs(cov[8 * W + 11] - 0.25) < 1e-12);
  ck_assert(fabs(cov[7 * W + 11] - 0.25) < 1e-12 && fabs(cov[8 * W + 10] - 0.25) < 1e-12);
  /* a right triangle cutting pixel (20, 20) along its diagonal: half */
  double c[] = {19.5, 19.5, 20.5, 19.5, 20.5, 20.5};
  memset(cov, 0, sizeof cov);
  hr_polygon_coverage(cov, W, H, c, 3);
  ck_assert(fabs(cov[20 * W + 20] - 0.5) < 1e-12);
}
END_TEST

START_TEST(test_render__clipped_to_image)
{
  /* a rectangle hanging over the top-left corner: only the part inside the image counts */
  double r[] = {-10.0, -20.0, 12.3, -20.0, 12.3, 8.8, -10.0, 8.8};
  double s = cov_sum(r, 4, NULL, NULL);
  ck_assert_msg(fabs(s - (12.3 + 0.5) * (8.8 + 0.5)) < 1e-9, "sum %.12f", s);
  /* entirely outside: nothing */
  double o[] = {-30, -30, -10, -30, -10, -10};
  ck_assert(fabs(cov_sum(o, 3, NULL, NULL)) < 1e-12);
}
END_TEST

START_TEST(test_render__edge_position_exact)
{
  /* a slanted straight edge x = e0 + t y (left half-plane filled); in every row the coverage
   * sum is x_edge(row centre) + 0.5 exactly (the edge is linear across the row) */
  static double cov[W * H];
  const double e0 = 20.37, t = 0.2113;
  double hp[] = {-5.0, -0.5, e0 + t * -0.5, -0.5, e0 + t * (H - 0.5), H - 0.5, -5.0, H - 0.5};
  memset(cov, 0, sizeof cov);
  ck_assert_int_eq(hr_polygon_coverage(cov, W, H, hp, 4), HR_OK);
  for (int j = 0; j < H; j++) {
    double s = 0.0;
    for (int i = 0; i < W; i++) s += cov[j * W + i];
    ck_assert_msg(fabs((s - 0.5) - (e0 + t * j)) < 1e-9, "row %d: %.12f vs %.12f", j, s - 0.5,
                  e0 + t * j);
  }
  /* the same edge in GRAY8, dark 40 and bright 240 (contrast 200): recovered to within the
   * quantisation (each of <= 3 partial pixels rounds by <= 0.5 level = 0.0025 px) */
  static uint8_t img[W * H];
  ck_assert_int_eq(hr_gray8_fill(img, W, H, W, 40), HR_OK);
  ck_assert_int_eq(hr_gray8_polygon(img, W, H, W, hp, 4, 240), HR_OK);
  for (int j = 0; j < H; j++) {
    double s = 0.0;
    for (int i = 0; i < W; i++) s += (img[j * W + i] - 40) / 200.0;
    ck_assert_msg(fabs((s - 0.5) - (e0 + t * j)) < 0.0076, "gray8 row %d: %.5f vs %.5f", j,
                  s - 0.5, e0 + t * j);
  }
}
END_TEST

START_TEST(test_render__later_polygons_occlude)
{
  static float f[W * H];
  ck_assert_int_eq(hr_f32_fill(f, W, H, W, 10.0), HR_OK);
  double big[] = {5, 5, 50, 5, 50, 40, 5, 40};
  double small[] = {20.25, 10.25, 30.75, 10.25, 30.75, 20.75, 20.25, 20.75};
  hr_f32_polygon(f, W, H, W, big, 4, 200.0);
  hr_f32_polygon(f, W, H, W, small, 4, 100.0);
  ck_assert(fabs(f[15 * W + 25] - 100.0f) < 1e-4);     /* inside the small one */
  ck_assert(fabs(f[30 * W + 10] - 200.0f) < 1e-4);     /* inside the big one only */
  ck_assert(fabs(f[2 * W + 2] - 10.0f) < 1e-4);        /* background */
  /* the small square's left column is 0.25 inside it (x 20.25..20.5): 0.75*200 + 0.25*100 */
  ck_assert(fabs(f[15 * W + 20] - 175.0f) < 1e-3);
}
END_TEST

START_TEST(test_render__blur_and_noise)
{
  static float f[W * H];
  static uint8_t a[W * H], b[W * H];
  /* blur keeps a constant image constant and a step's mean level */
  hr_f32_fill(f, W, H, W, 77.0);
  ck_assert_int_eq(hr_f32_blur(f, W, H, W, 1.3), HR_OK);
  for (int k = 0; k < W * H; k++) ck_assert(fabs(f[k] - 77.0f) < 1e-3);
  double half[] = {-1, -1, 31.5, -1, 31.5, H, -1, H};
  hr_f32_fill(f, W, H, W, 0.0);
  hr_f32_polygon(f, W, H, W, half, 4, 100.0);
  hr_f32_blur(f, W, H, W, 2.0);
  ck_assert(fabs(f[20 * W + 31] + f[20 * W + 32] - 100.0f) < 1e-3);  /* symmetric about 31.5 */
  ck_assert(f[20 * W + 31] < 99.0f && f[20 * W + 29] > f[20 * W + 31]);
  /* noise: seeded, repeatable, right sigma, clamped */
  uint64_t s1 = 42, s2 = 42;
  hr_gray8_fill(a, W, H, W, 128);
  hr_gray8_fill(b, W, H, W, 128);
  ck_assert_int_eq(hr_gray8_noise(a, W, H, W, 8.0, &s1), HR_OK);
  ck_assert_int_eq(hr_gray8_noise(b, W, H, W, 8.0, &s2), HR_OK);
  ck_assert(memcmp(a, b, sizeof a) == 0);
  double m = 0, v = 0;
  for (int k = 0; k < W * H; k++) m += a[k];
  m /= W * H;
  for (int k = 0; k < W * H; k++) v += (a[k] - m) * (a[k] - m);
  v = sqrt(v / (W * H - 1));
  ck_assert_msg(fabs(m - 128.0) < 0.5 && fabs(v - 8.0) < 0.4, "mean %.3f sd %.3f", m, v);
  hr_gray8_fill(a, W, H, W, 250);
  hr_gray8_noise(a, W, H, W, 30.0, &s1);
  int n255 = 0;
  for (int k = 0; k < W * H; k++) n255 += a[k] == 255;
  ck_assert(n255 > W * H / 4);   /* clamped at white, not wrapped to black */
  for (int k = 0; k < W * H; k++) ck_assert(a[k] > 100);
}
END_TEST

/* ---------------- blur against a reference ----------------
 * The reference is the direct form of the same blur: the full kernel of 2 rad + 1 taps over a
 * border-replicated copy of each row, then of each column, summed in tap order. */
static void ref_blur(float *img, int width, int height, int stride, double sigma)
{
  int rad = (int)ceil(3.5 * sigma), maxd = width > height ? width : height;
  float *k = malloc((size_t)(2 * rad + 1) * sizeof *k);
  float *tmp = malloc((size_t)width * (size_t)height * sizeof *tmp);
  float *line = malloc((size_t)(maxd + 2 * rad) * sizeof *line);
  ck_assert(k && tmp && line);
  double sum = 0.0;
  for (int t = -rad; t <= rad; t++) sum += exp(-0.5 * t * t / (sigma * sigma));
  for (int t = -rad; t <= rad; t++) k[t + rad] = (float)(exp(-0.5 * t * t / (sigma * sigma)) / sum);
  for (int j = 0; j < height; j++) {
    const float *src = img + (size_t)j * (size_t)stride;
    for (int i = -rad; i < width + rad; i++) line[i + rad] = src[i < 0 ? 0 : (i >= width ? width - 1 : i)];
    for (int i = 0; i < width; i++) {
      float a = 0.0f;
      for (int t = 0; t <= 2 * rad; t++) a += k[t] * line[i + t];
      tmp[(size_t)j * (size_t)width + (size_t)i] = a;
    }
  }
  for (int i = 0; i < width; i++) {
    for (int j = -rad; j < height + rad; j++)
      line[j + rad] = tmp[(size_t)(j < 0 ? 0 : (j >= height ? height - 1 : j)) * (size_t)width + (size_t)i];
    for (int j = 0; j < height; j++) {
      float a = 0.0f;
      for (int t = 0; t <= 2 * rad; t++) a += k[t] * line[j + t];
      img[(size_t)j * (size_t)stride + (size_t)i] = a;
    }
  }
  free(k), free(tmp), free(line);
}

static uint64_t g_lcg = 2024;
static float rnd_grey(void)   /* 0..255, the same sequence on every run */
{
  g_lcg = g_lcg * 6364136223846793005ull + 1442695040888963407ull;
  return (float)(g_lcg >> 40) * (255.0f / 16777216.0f);
}

/* The blur of a random image (and of one with a sharp step, the image's extremes side by side)
 * against the reference, both hr_f32_blur_ws and hr_f32_blur; the pixels past width in each row
 * stay as they were. Returns the largest difference, grey levels. */
static double blur_vs_ref(int width, int height, int stride, double sigma, int step)
{
  size_t n = (size_t)stride * (size_t)height;
  float *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b), *c = malloc(n * sizeof *c);
  float *ws = malloc((size_t)width * (size_t)height * sizeof *ws);
  ck_assert(a && b && c && ws);
  for (size_t k = 0; k < n; k++) {
    int i = (int)(k % (size_t)stride);
    a[k] = i >= width ? -12345.0f : (step ? (i < width / 2 ? 0.0f : 255.0f) : rnd_grey());
  }
  memcpy(b, a, n * sizeof *a);
  memcpy(c, a, n * sizeof *a);
  ref_blur(a, width, height, stride, sigma);
  ck_assert_int_eq(hr_f32_blur_ws(b, width, height, stride, sigma, ws, (size_t)width * height), HR_OK);
  ck_assert_int_eq(hr_f32_blur(c, width, height, stride, sigma), HR_OK);
  double worst = 0;
  for (size_t k = 0; k < n; k++) {
    if ((int)(k % (size_t)stride) >= width) {
      ck_assert_msg(b[k] == -12345.0f && c[k] == -12345.0f, "%dx%d: padding at %zu written", width, height, k);
      continue;
    }
    ck_assert_msg(b[k] == c[k], "%dx%d sigma %g: hr_f32_blur differs from hr_f32_blur_ws at %zu", width,
                  height, sigma, k);
    double d = fabs((double)b[k] - a[k]);
    worst = d > worst ? d : worst;
  }
  free(a), free(b), free(c), free(ws);
  return worst;
}

/* Sizes with an interior, narrower than the kernel (every pixel a border one), one row, one
 * column, a padded stride; sigma from 0.3 (radius 2) to 10 px (radius 35). Within float
 * rounding: 2e-4 grey levels is 13 units in the last place of 255. */
START_TEST(test_render__blur_matches_reference)
{
  const struct {
    int w, h, stride;
    double sigma;
  } cases[] = {{640, 480, 640, 1.0}, {640, 480, 640, 2.5}, {37, 23, 41, 0.7}, {5, 3, 8, 1.5},
               {1, 1, 1, 3.0},       {1, 50, 1, 2.0},      {50, 1, 50, 2.0},  {9, 9, 9, 0.3},
               {64, 48, 70, 5.0},    {13, 7, 13, 10.0},    {101, 77, 101, 1.3}};
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++)
    for (int step = 0; step < 2; step++) {
      double d = blur_vs_ref(cases[c].w, cases[c].h, cases[c].stride, cases[c].sigma, step);
      ck_assert_msg(d <= 2e-4, "%dx%d (stride %d) sigma %g%s: %.3g grey levels from the reference",
                    cases[c].w, cases[c].h, cases[c].stride, cases[c].sigma, step ? " step" : "", d);
    }
}
END_TEST

/* With the caller's workspace a blur allocates nothing; a missing or short workspace is
 * refused. */
START_TEST(test_render__blur_ws_allocates_nothing)
{
  static float f[W * H], ws[W * H];
  for (int k = 0; k < W * H; k++) f[k] = rnd_grey();
  long m0 = g_mallocs;
  int rc = hr_f32_blur_ws(f, W, H, W, 1.0, ws, (size_t)W * H);
  rc |= hr_f32_blur_ws(f, W, H, W, 4.0, ws, (size_t)W * H);
  long m1 = g_mallocs;
  ck_assert_int_eq(rc, HR_OK);
  ck_assert_int_eq(m1 - m0, 0);
  ck_assert_int_eq(hr_f32_blur_ws(f, W, H, W, 1.0, NULL, (size_t)W * H), HR_EINVAL);
  ck_assert_int_eq(hr_f32_blur_ws(f, W, H, W, 1.0, ws, (size_t)W * H - 1), HR_EINVAL);
  ck_assert_int_eq(hr_f32_blur_ws(f, W, H, W, 100.5, ws, (size_t)W * H), HR_EINVAL);
  ck_assert_int_eq(hr_f32_blur_ws(f, W, H, W, 0.0, NULL, 0), HR_OK);   /* sigma 0: nothing to do */
}
END_TEST

/* ---------------- noise and quantising ----------------
 * The noise tests draw full 640x480 frames, N = 307200 samples, on a zero float canvas (the
 * noise itself, before quantising). Each estimate is held to 5 of its standard errors, so a
 * correct generator fails a bound with probability < 1e-6: the mean (se sigma / sqrt N), the
 * variance (se sigma^2 sqrt((2 + excess kurtosis) / N), at most sigma^2 sqrt(2 / N)), a
 * correlation coefficient of M pairs (se 1 / sqrt M). */
enum { NW = 640, NH = 480, NN = NW * NH };
static float nz_a[NN], nz_b[NN];

static void noise_frame(float *f, double sigma, uint64_t *rng)
{
  memset(f, 0, NN * sizeof *f);
  ck_assert_int_eq(hr_f32_noise(f, NW, NH, NW, sigma, rng), HR_OK);
}

/* Correlation coefficient of x[k] and y[k + lag] over the pairs k in [0, n - lag) whose
 * column (k mod NW) is below NW - lag_col (so a horizontal lag does not wrap rows). */
static double corr(const float *x, const float *y, int lag, int lag_col, int *pairs)
{
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int m = 0;
  for (int k = 0; k + lag < NN; k++) {
    if (k % NW >= NW - lag_col) continue;
    double a = x[k], b = y[k + lag];
    sx += a, sy += b, sxx += a * a, syy += b * b, sxy += a * b;
    m++;
  }
  *pairs = m;
  double cxy = sxy - sx * sy / m, cxx = sxx - sx * sx / m, cyy = syy - sy * sy / m;
  return cxy / sqrt(cxx * cyy);
}

START_TEST(test_render__noise_mean_variance_shape)
{
  const double sigmas[] = {5.0, 1.7};
  for (int q = 0; q < 2; q++) {
    double sigma = sigmas[q];
    uint64_t rng = 7 + (uint64_t)q;
    noise_frame(nz_a, sigma, &rng);
    double m = 0, m2 = 0, m4 = 0, worst = 0;
    for (int k = 0; k < NN; k++) m += nz_a[k];
    m /= NN;
    for (int k = 0; k < NN; k++) {
      double d = nz_a[k] - m;
      m2 += d * d;
      m4 += d * d * d * d;
      worst = fabs(nz_a[k]) > worst ? fabs(nz_a[k]) : worst;
    }
    m2 /= NN - 1;
    m4 /= NN;
    double kurt = m4 / (m2 * m2);
    ck_assert_msg(fabs(m) < 5 * sigma / sqrt(NN), "sigma %g: mean %.5f", sigma, m);
    ck_assert_msg(fabs(m2 - sigma * sigma) < 5 * sigma * sigma * sqrt(2.0 / NN),
                  "sigma %g: variance %.5f, want %.5f", sigma, m2, sigma * sigma);
    /* the documented shape: the sum of 8 uniform bytes, kurtosis 3 - 1.2 / 8 = 2.85 (se of the
     * estimate sqrt(24 / N) < 0.009), never beyond 1020 / sqrt(43690) = 4.88 sd */
    ck_assert_msg(fabs(kurt - 2.85) < 0.045, "sigma %g: kurtosis %.4f, want 2.85", sigma, kurt);
    ck_assert_msg(worst <= 4.8799 * sigma, "sigma %g: a sample at %.3f sd", sigma, worst / sigma);
  }
}
END_TEST

START_TEST(test_render__noise_uncorrelated)
{
  uint64_t rng = 12345, other = 12346;
  noise_frame(nz_a, 3.0, &rng);
  noise_frame(nz_b, 3.0, &rng);   /* the next frame of the same stream */
  int m;
  double bound;
  double r = corr(nz_a, nz_a, 1, 1, &m);
  bound = 5 / sqrt(m);
  ck_assert_msg(fabs(r) < bound, "horizontal neighbours: r = %.5f (bound %.5f)", r, bound);
  r = corr(nz_a, nz_a, NW, 0, &m);
  bound = 5 / sqrt(m);
  ck_assert_msg(fabs(r) < bound, "vertical neighbours: r = %.5f (bound %.5f)", r, bound);
  r = corr(nz_a, nz_a, NW + 1, 1, &m);
  ck_assert_msg(fabs(r) < 5 / sqrt(m), "diagonal neighbours: r = %.5f", r);
  r = corr(nz_a, nz_b, 0, 0, &m);
  bound = 5 / sqrt(m);
  ck_assert_msg(fabs(r) < bound, "successive frames, same pixel: r = %.5f (bound %.5f)", r, bound);
  r = corr(nz_a, nz_b, 1, 1, &m);
  ck_assert_msg(fabs(r) < 5 / sqrt(m), "successive frames, next pixel: r = %.5f", r);
  /* a neighbouring seed: its own frames, not a shifted copy of this stream's */
  noise_frame(nz_b, 3.0, &other);
  for (int lag = 0; lag <= 2; lag++) {
    r = corr(nz_a, nz_b, lag, lag, &m);
    ck_assert_msg(fabs(r) < 5 / sqrt(m), "seeds 12345 and 12346, lag %d: r = %.5f", lag, r);
  }
}
END_TEST

START_TEST(test_render__noise_repeatable_and_per_pixel)
{
  /* equal states give equal frames; a call advances the state one splitmix64 step */
  uint64_t s1 = 99, s2 = 99;
  noise_frame(nz_a, 2.0, &s1);
  noise_frame(nz_b, 2.0, &s2);
  ck_assert(memcmp(nz_a, nz_b, sizeof nz_a) == 0);
  ck_assert(s1 == 99 + 0x9E3779B97F4A7C15ull);
  noise_frame(nz_b, 2.0, &s2);
  ck_assert(memcmp(nz_a, nz_b, sizeof nz_a) != 0);
  /* a pixel's draw depends on its index j width + i only: the same width in a strided buffer
   * (a width that leaves a tail after the 4-pixel blocks) gives the same values and leaves the
   * padding alone */
  enum { w = 637, h = 11, st = 650 };
  static float dense[w * h], strided[st * h];
  uint64_t a = 5, b = 5;
  memset(dense, 0, sizeof dense);
  for (int k = 0; k < st * h; k++) strided[k] = -1000.0f;
  for (int j = 0; j < h; j++)
    for (int i = 0; i < w; i++) strided[j * st + i] = 0.0f;
  ck_assert_int_eq(hr_f32_noise(dense, w, h, w, 4.0, &a), HR_OK);
  ck_assert_int_eq(hr_f32_noise(strided, w, h, st, 4.0, &b), HR_OK);
  for (int j = 0; j < h; j++) {
    for (int i = 0; i < w; i++) ck_assert(strided[j * st + i] == dense[j * w + i]);
    for (int i = w; i < st; i++) ck_assert(strided[j * st + i] == -1000.0f);
  }
  /* sigma 0: nothing drawn, the state kept */
  uint64_t s0 = 3;
  ck_assert_int_eq(hr_f32_noise(dense, w, h, w, 0.0, &s0), HR_OK);
  ck_assert(s0 == 3);
}
END_TEST

/* floor(v + 0.5) clamped to 0..255 in double, NaN -> 0: the quantiser's definition */
static uint8_t q_ref(float v)
{
  if (isnan(v)) return 0;
  double r = floor((double)v + 0.5);
  return (uint8_t)(r < 0 ? 0 : (r > 255 ? 255 : r));
}

START_TEST(test_render__quantise_rounds_and_clamps)
{
  const float cases[][2] = {
      {-1.0f, 0},        {NAN, 0},          {-INFINITY, 0},   {INFINITY, 255}, {-0.0f, 0},
      {0.49999997f, 0},  {0.5f, 1},         {1.4999999f, 1},  {1.5f, 2},       {2.5f, 3},
      {127.49999f, 127}, {127.5f, 128},     {254.49998f, 254}, {254.5f, 255},  {255.0f, 255},
      {255.4f, 255},     {300.0f, 255},     {1e30f, 255},     {-1e30f, 0},     {0.0f, 0},
  };
  const int nc = (int)(sizeof cases / sizeof cases[0]);
  /* each case at every position of a 37-pixel row (two 16-pixel blocks and a tail of 5) */
  enum { w = 37, st = 40 };
  static float f[w];
  static uint8_t out[2 * st];
  for (int c = 0; c < nc; c++)
    for (int pos = 0; pos < w; pos++) {
      for (int i = 0; i < w; i++) f[i] = (float)(i * 7 % 256);
      f[pos] = cases[c][0];
      memset(out, 0xAB, sizeof out);
      ck_assert_int_eq(hr_f32_to_gray8(f, w, 1, w, out, st), HR_OK);
      ck_assert_msg(out[pos] == (uint8_t)cases[c][1], "%.9g at %d -> %d, want %d",
                    (double)cases[c][0], pos, out[pos], (int)cases[c][1]);
      for (int i = w; i < 2 * st; i++) ck_assert_int_eq(out[i], 0xAB);   /* past the row */
    }
  /* a dense sweep of the range and of values a float ulp either side of each half level */
  static float sweep[NN];
  static uint8_t qs[NN];
  for (int k = 0; k < NN; k++) {
    float half = (float)(k % 600) * 0.5f - 20.0f;
    sweep[k] = k % 3 == 0 ? nextafterf(half, -1e9f) : (k % 3 == 1 ? half : nextafterf(half, 1e9f));
  }
  ck_assert_int_eq(hr_f32_to_gray8(sweep, NW, NH, NW, qs, NW), HR_OK);
  for (int k = 0; k < NN; k++)
    ck_assert_msg(qs[k] == q_ref(sweep[k]), "%.9g -> %d, want %d", (double)sweep[k], qs[k],
                  q_ref(sweep[k]));
}
END_TEST

START_TEST(test_render__quantised_noise_statistics)
{
  /* on a flat grey 128, sigma 3: the GRAY8 frame's mean stays 128 and its variance is sigma^2 +
   * 1/12 (rounding adds a uniform error of variance 1/12 when sigma >> 1 level) */
  static uint8_t g[NN];
  uint64_t rng = 2024;
  for (int k = 0; k < NN; k++) nz_a[k] = 128.0f;
  ck_assert_int_eq(hr_f32_noise(nz_a, NW, NH, NW, 3.0, &rng), HR_OK);
  ck_assert_int_eq(hr_f32_to_gray8(nz_a, NW, NH, NW, g, NW), HR_OK);
  double m = 0, v = 0, want = 9.0 + 1.0 / 12;
  for (int k = 0; k < NN; k++) m += g[k];
  m /= NN;
  for (int k = 0; k < NN; k++) v += (g[k] - m) * (g[k] - m);
  v /= NN - 1;
  ck_assert_msg(fabs(m - 128.0) < 5 * sqrt(want / NN), "mean %.4f", m);
  ck_assert_msg(fabs(v - want) < 5 * want * sqrt(2.0 / NN), "variance %.4f, want %.4f", v, want);
}
END_TEST

START_TEST(test_render__bad_arguments)
{
  static uint8_t img[W * H];
  static double cov[W * H];
  double tri[] = {1, 1, 10, 1, 5, 9};
  double bad[] = {1, 1, NAN, 1, 5, 9};
  uint64_t s = 1;
  ck_assert_int_eq(hr_gray8_polygon(NULL, W, H, W, tri, 3, 1), HR_EINVAL);
  ck_assert_int_eq(hr_gray8_polygon(img, W, H, W - 1, tri, 3, 1), HR_EINVAL);
  ck_assert_int_eq(hr_gray8_polygon(img, W, H, W, tri, 2, 1), HR_EINVAL);
  ck_assert_int_eq(hr_gray8_polygon(img, W, H, W, bad, 3, 1), HR_EINVAL);
  ck_assert_int_eq(hr_gray8_polygon(img, W, H, W, tri, 3, NAN), HR_EINVAL);
  ck_assert_int_eq(hr_polygon_coverage(cov, 0, H, tri, 3), HR_EINVAL);
  ck_assert_int_eq(hr_gray8_blur(img, W, H, W, -1.0), HR_EINVAL);
  ck_assert_int_eq(hr_gray8_noise(img, W, H, W, 1.0, NULL), HR_EINVAL);
  ck_assert_int_eq(hr_gray8_noise(img, W, H, W, -1.0, &s), HR_EINVAL);
  /* degenerate (zero-area) polygons draw nothing and are not an error */
  double line[] = {1, 1, 5, 5, 9, 9};
  hr_gray8_fill(img, W, H, W, 0);
  ck_assert_int_eq(hr_gray8_polygon(img, W, H, W, line, 3, 255), HR_OK);
  for (int k = 0; k < W * H; k++) ck_assert_int_eq(img[k], 0);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"render", "coverage_sums_to_area", test_render__coverage_sums_to_area, 0, NULL},
      {"render", "exact_pixel_values", test_render__exact_pixel_values, 0, NULL},
      {"render", "clipped_to_image", test_render__clipped_to_image, 0, NULL},
      {"render", "edge_position_exact", test_render__edge_position_exact, 0, NULL},
      {"render", "later_polygons_occlude", test_render__later_polygons_occlude, 0, NULL},
      {"render", "blur_and_noise", test_render__blur_and_noise, 0, NULL},
      {"render", "blur_matches_reference", test_render__blur_matches_reference, 0, NULL},
      {"render", "blur_ws_allocates_nothing", test_render__blur_ws_allocates_nothing, 0, NULL},
      {"render", "noise_mean_variance_shape", test_render__noise_mean_variance_shape, 0, NULL},
      {"render", "noise_uncorrelated", test_render__noise_uncorrelated, 0, NULL},
      {"render", "noise_repeatable_and_per_pixel", test_render__noise_repeatable_and_per_pixel, 0,
       NULL},
      {"render", "quantise_rounds_and_clamps", test_render__quantise_rounds_and_clamps, 0, NULL},
      {"render", "quantised_noise_statistics", test_render__quantised_noise_statistics, 0, NULL},
      {"render", "bad_arguments", test_render__bad_arguments, 0, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
