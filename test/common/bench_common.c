/* bench_common — time of decode + validation on realistic payloads: he_decode_features
 * (pre-scan + LCM decode + validation) + cleanup of a features_t with 32 features, and of a
 * 640x480 stereo_image_t both in place (he_view_stereo_image, as the tracker receives images:
 * common.decode_validate_stereo640x480_us_median) and through the LCM decoder's copy
 * (he_decode_stereo_image + cleanup: ..._copy_...).
 * Prints "BENCH <name> <value> <unit>" lines (median over many runs, wall clock). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_baseline.h"
#include "he/validate.h"

static double now_us(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

static int cmp_d(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(double *v, int n)
{
  qsort(v, (size_t)n, sizeof *v, cmp_d);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

#define RUNS_MAX 5000
static double t[RUNS_MAX];

/* One decode + cleanup of buf[0..len); returns he_decode_<type>'s code (why: the reason). */
typedef int (*decode_fn)(const void *buf, size_t len, char *why, size_t whylen);

static int dec_features(const void *buf, size_t len, char *why, size_t whylen)
{
  handeye_features_t o;
  int rc = he_decode_features(buf, len, &o, why, whylen);
  if (rc == 0) handeye_features_t_decode_cleanup(&o);
  return rc;
}

static int dec_stereo(const void *buf, size_t len, char *why, size_t whylen)
{
  handeye_stereo_image_t o;
  int rc = he_decode_stereo_image(buf, len, &o, why, whylen);
  if (rc == 0) handeye_stereo_image_t_decode_cleanup(&o);
  return rc;
}

/* In place: nothing to clean up. The volatile read keeps the view from being optimised away. */
static int view_stereo(const void *buf, size_t len, char *why, size_t whylen)
{
  handeye_stereo_image_t o;
  int rc = he_view_stereo_image(buf, len, &o, why, whylen);
  if (rc == 0) (void)*(volatile const uint8_t *)o.images[1].data;
  return rc;
}

/* Times runs decodes of buf[0..len) into t[]. Returns 0, or 1 (the reason printed) when one
 * fails. */
static int time_decodes(decode_fn dec, const void *buf, int len, int runs, const char *what)
{
  char why[256];
  for (int r = 0; r < runs; r++) {
    double t0 = now_us();
    if (dec(buf, (size_t)len, why, sizeof why) != 0) {
      fprintf(stderr, "bench_common: %s decode failed: %s\n", what, why);
      return 1;
    }
    t[r] = now_us() - t0;
  }
  return 0;
}

static int bench_features(void)
{
  enum { N = 32 };
  handeye_feature_t f[N];
  char names[N][24];
  memset(f, 0, sizeof f);
  for (int i = 0; i < N; i++) {
    snprintf(names[i], sizeof names[i], "obj%d.c%d", i / 4, i % 4);
    f[i].name = names[i];
    f[i].cmd_sender = "";
    f[i].kind = (int8_t)(i % 2);
    for (int c = 0; c < 2; c++) {
      f[i].u_px[c] = 100 + i;
      f[i].v_px[c] = 200 - i;
      f[i].nx[c] = 0.6;
      f[i].ny[c] = 0.8;
      f[i].d_px[c] = i;
      f[i].sigma_px[c] = 0.05;
    }
  }
  handeye_features_t m = {.utime = 1, .seq = 1, .process_us = 100, .nfeatures = N, .features = f};
  int len = handeye_features_t_encoded_size(&m);
  void *buf = malloc((size_t)len);
  handeye_features_t_encode(buf, 0, len, &m);
  int runs = RUNS_MAX;
  if (time_decodes(dec_features, buf, len, runs, "features") != 0) return 1;
  printf("BENCH common.decode_validate_features32_us_median %.2f us baseline=" BENCH_BASE_QR16X6 "\n",
         median(t, runs));
  printf("BENCH common.features32_payload_bytes %d bytes\n", len);
  free(buf);
  return 0;
}

static int bench_stereo(void)
{
  enum { W = 640, H = 480 };
  handeye_stereo_image_t m = {.utime = 1, .seq = 1, .source = "bench"};
  uint8_t *px[2];
  for (int i = 0; i < 2; i++) {
    px[i] = malloc(W * H);
    for (int k = 0; k < W * H; k++) px[i][k] = (uint8_t)(k * 7 + i);
    m.images[i] = (handeye_camera_image_t){.camera = (int8_t)i, .width = W, .height = H, .stride = W,
                                           .pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8, .size = W * H,
                                           .data = px[i]};
  }
  int len = handeye_stereo_image_t_encoded_size(&m);
  void *buf = malloc((size_t)len);
  handeye_stereo_image_t_encode(buf, 0, len, &m);
  int runs = 1000;
  if (time_decodes(view_stereo, buf, len, RUNS_MAX, "stereo (in place)") != 0) return 1;
  printf("BENCH common.decode_validate_stereo640x480_us_median %.3f us baseline=" BENCH_BASE_MEMCPY_STEREO
         "\n", median(t, RUNS_MAX));
  if (time_decodes(dec_stereo, buf, len, runs, "stereo (copy)") != 0) return 1;
  printf("BENCH common.decode_copy_validate_stereo640x480_us_median %.1f us baseline=" BENCH_BASE_MEMCPY_STEREO
         "\n", median(t, runs));
  free(buf);
  free(px[0]);
  free(px[1]);
  return 0;
}

int main(void)
{
  bench_baseline_qr16x6();
  if (bench_baseline_memcpy_640x480(2) < 0) return 1;
  if (bench_features() || bench_stereo()) return 1;
  return 0;
}
