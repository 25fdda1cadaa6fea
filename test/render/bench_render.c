/* bench_render — hrender's figures (BENCH lines, tools/hetools/bench.py), per 640x480 image,
 * the median of 200 images drawn into one pair of buffers (as plant_sim draws, reusing its
 * own), the scene that of bench_tracker's stereo frames (two rectangles, grey 160 on 100):
 *   render.scene_640x480_ms          background and two polygons on the float canvas;
 *   render.noise_quantise_640x480_ms noise sigma 2 (hr_f32_noise) and hr_f32_to_gray8;
 *   render.blur_640x480_ms           a Gaussian blur of sigma 1 px (hr_f32_blur_ws, its
 *                                    workspace the bench's own, as plant_sim's);
 * each read against the memcpy of one 640x480 image timed in the same run. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "bench_baseline.h"
#include "hr/render.h"

enum { W = 640, H = 480, FRAMES = 200 };

static double now_ms(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static int cmp_d(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

/* The corners of a w x h rectangle centred at (cx, cy), turned by rot rad. */
static void rect(double xy[8], double cx, double cy, double w, double h, double rot)
{
  const double sx[4] = {-0.5, 0.5, 0.5, -0.5}, sy[4] = {-0.5, -0.5, 0.5, 0.5};
  double c = cos(rot), s = sin(rot);
  for (int k = 0; k < 4; k++) {
    xy[2 * k] = cx + c * sx[k] * w - s * sy[k] * h;
    xy[2 * k + 1] = cy + s * sx[k] * w + c * sy[k] * h;
  }
}

int main(void)
{
  float *f = malloc(sizeof(float) * W * H), *ws = malloc(sizeof(float) * W * H);
  uint8_t *img = malloc(W * H);
  static double t_scene[FRAMES], t_noise[FRAMES], t_blur[FRAMES];
  if (!f || !ws || !img || bench_baseline_memcpy_640x480(1) < 0) {
    fprintf(stderr, "bench_render: out of memory\n");
    return 1;
  }
  uint64_t rng = 1000;
  for (int k = 0; k < FRAMES; k++) {
    double tgt[8], tool[8], ph = k * 0.157;
    int cam = k % 2;
    rect(tgt, 300.0 + 20 * cam, 300, 90.0 - 20 * cam, 94.0 - 20 * cam, 0.03);
    rect(tool, 320.0 + 3 * sin(ph) + 20 * cam, 150 + 2 * cos(ph), 90.0 - 20 * cam,
         94.0 - 20 * cam, -0.05);
    double t0 = now_ms();
    int rc = hr_f32_fill(f, W, H, W, 100.0);
    rc |= hr_f32_polygon(f, W, H, W, tgt, 4, 160.0) | hr_f32_polygon(f, W, H, W, tool, 4, 160.0);
    double t1 = now_ms();
    rc |= hr_f32_blur_ws(f, W, H, W, 1.0, ws, (size_t)W * H);
    double t2 = now_ms();
    rc |= hr_f32_noise(f, W, H, W, 2.0, &rng) | hr_f32_to_gray8(f, W, H, W, img, W);
    double t3 = now_ms();
    if (rc) {
      fprintf(stderr, "bench_render: rendering failed (%d)\n", rc);
      return 1;
    }
    t_scene[k] = t1 - t0;
    t_blur[k] = t2 - t1;
    t_noise[k] = t3 - t2;
  }
  qsort(t_scene, FRAMES, sizeof t_scene[0], cmp_d);
  qsort(t_noise, FRAMES, sizeof t_noise[0], cmp_d);
  qsort(t_blur, FRAMES, sizeof t_blur[0], cmp_d);
  printf("BENCH render.scene_640x480_ms %.3f ms baseline=" BENCH_BASE_MEMCPY_IMAGE "\n",
         t_scene[FRAMES / 2]);
  printf("BENCH render.noise_quantise_640x480_ms %.3f ms baseline=" BENCH_BASE_MEMCPY_IMAGE "\n",
         t_noise[FRAMES / 2]);
  printf("BENCH render.blur_640x480_ms %.3f ms baseline=" BENCH_BASE_MEMCPY_IMAGE "\n",
         t_blur[FRAMES / 2]);
  free(f);
  free(ws);
  free(img);
  return 0;
}
