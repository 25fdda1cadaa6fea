/* stability-map: local stability of the closed loop under camera rotation error (4.1, eq. 26,
 * Figure 5) over the x-z plane, for the 2-D positioning problem and the 6-DOF pose problem,
 * written as CSV; the numeric check of the 2-D map's boundary against eq. 27-30; and the
 * margin of the discrete loop with a delay, with and without delay compensation. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stab2d_check.h"
#include "vs.h"

static const char *HELP =
    "usage: stability-map [--dth RAD] [--step S] [--out FILE.csv] [--check] [--delay D] [--help]\n"
    "\n"
    "Maps local stability of the closed loop e' = M e, M = -J(S, C*) J^-1(S^, C) (eq. 26), over\n"
    "the x-z plane in units of half the baseline (cameras at x = -1 and +1, z = 0, calibrated\n"
    "parallel, looking along +z). The TRUE cameras are turned by dth about y, camera 1 (x = -1)\n"
    "by +dth and camera 2 by -dth: dth > 0 = the cameras verge more than calibrated ('pointed\n"
    "together', Figure 5 left), dth < 0 = apart (right).\n"
    "  2d:   the report's 2-D problem (vs_stability_2d): stable iff Det M > 0 and Tr M < 0.\n"
    "  6dof: the pose skill (beta, a = L_d) in 3-D with 1 unit = 150 mm, L_d = M_d = P at the\n"
    "        grid point, L_v = (1, 1, 0), M_v = (-1, 1, 0), S = P + 100 L_v, T = P + 100 M_v (mm),\n"
    "        stable iff every eigenvalue of J^+(C) J(C*) has a positive real part.\n"
    "CSV columns: problem,x,z,stable,det,trace (6dof: det = min Re lambda, trace = max |Im|);\n"
    "stable = 1, 0, or -1 where undefined (behind a true camera, on the baseline).\n"
    "--dth RAD   camera rotation error (default 0.3; |dth| < 1.2)\n"
    "--step S    grid step (default 0.05; 0.005..0.5)\n"
    "--out FILE  CSV output (default stdout)\n"
    "--check     only the numeric check: the 2-D map's boundary vs eq. 27-30 (eq. 29 corrected,\n"
    "            see docs/libvs.md) within the grid step; exit 1 if it fails.\n"
    "--delay D   only the delayed discrete loop: the pose skill at (x, z) = (0, 1) under the\n"
    "            rotation error dth, capture -> effect D control periods (0..32, may be\n"
    "            fractional): the spectral radius of the closed loop (error + the last ceil(D)\n"
    "            commands, vs_stability_delay_radius) against the gain k1 T without and with\n"
    "            delay compensation, and the largest stable k1 T both ways (also for an exact\n"
    "            calibration); exit 1 if compensation does not raise the margin.\n";

static int fail(const char *m) {
  fprintf(stderr, "stability-map: %s\n", m);
  return 2;
}

static void rig3(vs_rig_t *rig, double th1, double th2) {
  double th[2] = {th1, th2};
  for (int i = 0; i < 2; i++) {
    double c[3] = {i == 0 ? -150 : 150, 0, 0}, a = th[i];
    /* optical axis (sin a, 0, cos a): rows x = (cos a, 0, -sin a), y = (0, 1, 0), z */
    double R[9] = {cos(a), 0, -sin(a), 0, 1, 0, sin(a), 0, cos(a)};
    vs_camera_init_unit(&rig->cam[i], c, R);
  }
}

typedef struct {
  double dth, step;
  const char *out;
  int check;
  double delay;                  /* < 0: no --delay */
} args_t;

/* Fills a; returns -1 to go on, or the exit code. */
static int parse_args(args_t *a, int argc, char **argv) {
  char *end;
  int c;
  static struct option lo[] = {{"dth", required_argument, 0, 'd'}, {"step", required_argument, 0, 's'},
                               {"out", required_argument, 0, 'o'}, {"check", no_argument, 0, 'c'},
                               {"delay", required_argument, 0, 'D'},
                               {"help", no_argument, 0, 'h'},      {0, 0, 0, 0}};
  while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
    switch (c) {
      case 'd':
        a->dth = strtod(optarg, &end);
        if (*end || !(fabs(a->dth) < 1.2) || a->dth == 0) return fail("--dth: radians, 0 < |dth| < 1.2");
        break;
      case 's':
        a->step = strtod(optarg, &end);
        if (*end || !(a->step >= 0.005 && a->step <= 0.5)) return fail("--step: 0.005..0.5");
        break;
      case 'o': a->out = optarg; break;
      case 'c': a->check = 1; break;
      case 'D':
        a->delay = strtod(optarg, &end);
        if (*end || !(a->delay >= 0 && a->delay <= VS_DELAY_MAX)) return fail("--delay: periods, 0..32");
        break;
      case 'h': fputs(HELP, stdout); return 0;
      default: fputs(HELP, stderr); return 2;
    }
  }
  if (optind < argc) return fail("unexpected argument");
  return -1;
}

/* --check: the 2-D map's boundary against eq. 27-30. */
static int run_check(double dth, double step) {
  stab2d_result_t r;
  stab2d_check(&r, dth, step);
  int ok = r.max_dist_stab <= step && r.max_dist <= step && r.n_stab_edges > 0;
  printf("dth %g step %g: %d stability-edge cells, max distance from eq. 27-32 %.4f; %d det M "
         "sign changes, max distance from eq. 27-30 %.4f: %s\n",
         dth, step, r.n_stab_edges, r.max_dist_stab, r.n_boundary, r.max_dist, ok ? "OK" : "FAIL");
  return ok ? 0 : 1;
}

/* The pose problem at grid point (x, z): L_d = M_d = P, S = P + 100 L_v, T = P + 100 M_v. */
static void pose_geometry(vs_geometry_t *g, double x, double z) {
  memset(g, 0, sizeof *g);
  double P[3] = {150 * x, 0, 150 * z}, lv[3] = {M_SQRT1_2, M_SQRT1_2, 0}, mv[3] = {-M_SQRT1_2, M_SQRT1_2, 0};
  for (int j = 0; j < 3; j++) {
    g->target[0][j] = P[j];
    g->target[1][j] = P[j] + 100 * lv[j];
    g->target[2][j] = P[j] + 100 * mv[j];
    g->line_d[0][j] = g->line_d[1][j] = g->a[j] = P[j];
    g->line_v[0][j] = lv[j];
    g->line_v[1][j] = mv[j];
  }
}

/* One 6dof row: stable iff every eigenvalue has a positive real part (-1: undefined). */
static void write_6dof(FILE *f, const vs_rig_t *tru, const vs_rig_t *cal, double x, double z) {
  vs_geometry_t g;
  pose_geometry(&g, x, z);
  double re[6], im[6];
  int ne, st;
  double mre = 0, mim = 0;
  if (vs_stability_eigs(re, im, &ne, VS_SKILL_POSE, tru, cal, &g, 0) || ne == 0) {
    st = -1;
  } else {
    mre = re[0];
    for (int j = 0; j < ne; j++) {
      if (re[j] < mre) mre = re[j];
      if (fabs(im[j]) > mim) mim = fabs(im[j]);
    }
    st = mre > 0;
  }
  fprintf(f, "6dof,%.4f,%.4f,%d,%.6g,%.6g\n", x, z, st, mre, mim);
}

/* --delay: the margin of the delayed loop of the pose skill, with and without compensation. */
static int run_delay(double dth, double delay) {
  vs_rig_t tru, cal;
  rig3(&tru, dth, -dth);
  rig3(&cal, 0, 0);
  vs_geometry_t g;
  pose_geometry(&g, 0, 1);
  double re[6], im[6];
  int n;
  if (vs_stability_eigs(re, im, &n, VS_SKILL_POSE, &tru, &cal, &g, 0) || n == 0)
    return fail("the pose problem at (0, 1) is undefined for this dth");
  printf("pose skill at (x, z) = (0, 1), true cameras turned by %+g / %+g rad; capture -> effect "
         "%g control periods\neigenvalues of J^+(C) J(C*):", dth, -dth, delay);
  for (int i = 0; i < n; i++) printf(" %.4f%+.4fi", re[i], im[i]);
  printf("\n  k1 T   rho uncompensated   rho compensated\n");
  for (int i = 1; i <= 20; i++) {
    double gk = 0.1 * i, r0, r1;
    vs_stability_delay_radius(&r0, re, im, n, gk, delay, false);
    vs_stability_delay_radius(&r1, re, im, n, gk, delay, true);
    printf("  %4.2f   %8.4f%s   %8.4f%s\n", gk, r0, r0 < 1 ? "         " : " unstable", r1,
           r1 < 1 ? "" : " unstable");
  }
  const double one_re[1] = {1}, one_im[1] = {0};
  double g0, g1, e0, e1;
  vs_stability_delay_margin(&g0, re, im, n, delay, false);
  vs_stability_delay_margin(&g1, re, im, n, delay, true);
  vs_stability_delay_margin(&e0, one_re, one_im, 1, delay, false);
  vs_stability_delay_margin(&e1, one_re, one_im, 1, delay, true);
  printf("largest stable k1 T: uncompensated %.4f, compensated %.4f (exact calibration: %.4f, "
         "%.4f)\n", g0, g1, e0, e1);
  return delay > 0 && !(g1 > g0) ? 1 : 0;
}

static void write_map(FILE *f, double dth, double step) {
  fprintf(f, "problem,x,z,stable,det,trace\n");
  vs_cam2d_t tc, cc;
  stab2d_setup(&tc, &cc, dth);
  vs_rig_t tru, cal;
  rig3(&tru, dth, -dth);
  rig3(&cal, 0, 0);
  int n = (int)lround(6 / step);
  for (int i = 0; i <= n; i++)
    for (int k = 1; k <= n; k++) {
      double x = -3 + i * step, z = k * step;
      double M[4];
      int s = vs_stability_2d(M, &tc, &cc, x, z);
      fprintf(f, "2d,%.4f,%.4f,%d,%.6g,%.6g\n", x, z, s < 0 ? -1 : s, M[0] * M[3] - M[1] * M[2], M[0] + M[3]);
      write_6dof(f, &tru, &cal, x, z);
    }
}

int main(int argc, char **argv) {
  args_t a = {.dth = 0.3, .step = 0.05, .out = NULL, .check = 0, .delay = -1};
  int rc = parse_args(&a, argc, argv);
  if (rc >= 0) return rc;
  if (a.check) return run_check(a.dth, a.step);
  if (a.delay >= 0) return run_delay(a.dth, a.delay);
  FILE *f = a.out ? fopen(a.out, "w") : stdout;
  if (!f) return fail("cannot open --out file");
  write_map(f, a.dth, a.step);
  if (a.out) fclose(f);
  return 0;
}
