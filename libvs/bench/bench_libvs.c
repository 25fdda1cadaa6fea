/* bench_libvs: per-cycle compute time of vs_skill_step (estimation + Jacobian + solve) per skill,
 * median and 99th percentile over 1e5 cycles, lab rig, observations with noise. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_baseline.h"
#include "vs.h"

#define NCYC 100000

static double now_us(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}
static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

int main(void) {
  vs_rig_t rig;
  const double c[2][3] = {{1000, -125, 200}, {1000, 125, 200}}, look[3] = {350, 0, 170}, up[3] = {0, 0, 1};
  for (int i = 0; i < 2; i++) {
    double R[9];
    vs_camera_look_at(R, c[i], look, up);
    vs_camera_init_unit(&rig.cam[i], c[i], R);
  }
  vs_geometry_t g;
  memset(&g, 0, sizeof g);
  const double P[3] = {350, 0, 170}, lv[3] = {0.25, 0.3, 0.92}, mv[3] = {0.3, 0.6, -0.74};
  double nl = sqrt(lv[0] * lv[0] + lv[1] * lv[1] + lv[2] * lv[2]), nm = sqrt(mv[0] * mv[0] + mv[1] * mv[1] + mv[2] * mv[2]);
  for (int i = 0; i < 3; i++) {
    g.target[0][i] = P[i];
    g.target[1][i] = P[i] + 80 * lv[i] / nl;
    g.target[2][i] = P[i] + 70 * mv[i] / nm;
    g.line_d[0][i] = g.line_d[1][i] = P[i] + (i == 1 ? 4 : 2);
    g.line_v[0][i] = lv[i] / nl;
    g.line_v[1][i] = mv[i] / nm;
    g.tool[i] = P[i] + 5;
  }
  static double t[NCYC];
  const vs_skill_kind_t kinds[] = {VS_SKILL_POSITION, VS_SKILL_POSE, VS_SKILL_ALIGN, VS_SKILL_GAMMA};
  const char *names[] = {"position", "pose", "align", "gamma"};
  int failed = 0;
  bench_baseline_qr16x6();
  for (int k = 0; k < 4; k++) {
    vs_skill_params_t p;
    vs_skill_params_default(&p);
    vs_skill_t *s = vs_skill_create(kinds[k], &rig, &p, NULL);
    if (!s) return 1;
    vs_obs_t o0, o;
    if (vs_observe(&o0, &rig, &g, kinds[k])) return 1;
    vs_twist_t prev = {{0.1, 0, 0}, {0, 0.001, 0}, {350, 0, 170}};
    vs_skill_out_t out;
    double J[VS_MAX_ROWS * 6];
    uint64_t st = 88172645463325252ull;
    int bad = 0;
    for (int n = 0; n < NCYC; n++) {
      o = o0;
      st ^= st << 13; st ^= st >> 7; st ^= st << 17;
      o.tool.x[0][0] += ((double)(st >> 11) / 9007199254740992.0 - 0.5) * 1e-5;
      o.line_pt[0].x[1][1] += ((double)(st >> 11) / 9007199254740992.0 - 0.5) * 1e-5;
      double t0 = now_us();
      int rc = vs_skill_step(&out, J, s, &o, &prev, 0.1);
      t[n] = now_us() - t0;
      if (rc) bad++;
    }
    qsort(t, NCYC, sizeof t[0], cmp);
    printf("BENCH vs.%s_cycle_us_median %.2f us baseline=" BENCH_BASE_QR16X6 "\n",
           names[k], t[NCYC / 2]);
    printf("BENCH vs.%s_cycle_us_p99 %.2f us baseline=" BENCH_BASE_QR16X6 "\n",
           names[k], t[NCYC * 99 / 100]);
    if (bad) {
      fprintf(stderr, "bench_libvs: error: %s: %d of %d cycles returned an error: the timing "
              "is not of a working cycle\n", names[k], bad, NCYC);
      failed = 1;
    }
    vs_skill_destroy(s);
  }
  return failed;
}
