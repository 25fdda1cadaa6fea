/* calib-accuracy: the calibration's accuracy in the shipped lab, over noise realisations, as
 * docs/figures/calib-accuracy.txt holds it ('make figures'; test_calib_accuracy checks it is
 * current and within the stated bounds).
 *
 * The lab: the TRUE cameras of config/cameras.ini as truth, the nominal ones as the start, the
 * planner's poses from the shipped home (vs_calib_plan), the tool's four corners at their
 * nominal offsets, noise sigma 0.1 px on u and v of every observation. Three cases: the
 * extrinsics alone; with the intrinsics from the planned poses alone; with the intrinsics from
 * the planned poses and the frames a 20 Hz tracker sees along the paths between them (50 mm/s,
 * 0.35 rad/s). Per case and camera: the median 1-sigma of the centre along the optical axis and
 * across it (mm) and of the rotation about the image axes and the optical axis (deg), the
 * median and worst error against the truth, the worst focal-length error, the realisations
 * with a rotation error beyond 0.2 deg, the median reprojection RMS and the iterations. The
 * output is deterministic (fixed seeds, no timings).
 *
 * Usage: calib-accuracy [--runs N]   (N realisations per case, default 100; 1..1000). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tc_scene.h"
#include "vs_calib.h"

#define DEG (M_PI / 180)
#define MAX_POSES 2048
#define MAX_OBS 20000
#define MAX_RUNS 1000
#define NOISE_PX 0.1

static vs_rig_t g_nom, g_tru;
static int g_size[2][2];
static vs_calib_pose_t g_poses[MAX_POSES];
static vs_calib_obs_t g_obs[MAX_OBS];

typedef struct {
  const char *name;
  bool intrinsics, path;
} acc_case_t;

/* Per realisation and camera. */
typedef struct {
  double sig_axis_mm, sig_across_mm, sig_tilt_deg, sig_roll_deg;
  double err_mm, err_deg, focal_pct, rms_px;
} acc_cam_t;

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(double *v, int n)
{
  qsort(v, (size_t)n, sizeof *v, cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static double worst(const double *v, int n)
{
  double m = 0;
  for (int k = 0; k < n; k++) m = fmax(m, v[k]);
  return m;
}

static int plan_home(vs_calib_plan_t *pl)
{
  vs_calib_plan_params_t pp;
  if (vs_calib_plan_params_default(&pp, &TC_HOME, &TC_X_T[0][0], TC_NPOINT) != 0) return -1;
  for (int i = 0; i < 2; i++) {
    pp.width[i] = g_size[i][0];
    pp.height[i] = g_size[i][1];
  }
  char msg[VS_CALIB_TEXT_LEN];
  int rc = vs_calib_plan(pl, &TC_HOME, &g_nom, &TC_X_T[0][0], TC_NPOINT, &pp, msg, sizeof msg);
  if (rc != 0) fprintf(stderr, "calib-accuracy: plan: %s: %s\n", vs_strerror(rc), msg);
  return rc;
}

/* One realisation of a case: cam[0..1] filled, iterations in *iters. Returns 0 or an error. */
static int realise(acc_cam_t cam[2], int *iters, const acc_case_t *c, int np, uint64_t seed)
{
  tl_rng_t rng = tl_seeded(seed);
  int no = tc_observe(g_obs, MAX_OBS, &g_tru, g_size, g_poses, np, TC_X_T, TC_NPOINT, NOISE_PX,
                      &rng);
  vs_calib_problem_t p = tc_problem(&g_nom, g_poses, np, g_obs, no);
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  o.intrinsics = c->intrinsics;
  static vs_calib_result_t res;
  int rc = vs_calib_solve(&res, &p, &o);
  if (rc != 0) {
    fprintf(stderr, "calib-accuracy: %s, seed %llu: %s: %s\n", c->name,
            (unsigned long long)seed, vs_strerror(rc), res.verdict);
    return rc;
  }
  for (int i = 0; i < 2; i++) {
    const vs_calib_sigma_t *g = &res.sigma[i];
    acc_cam_t *a = &cam[i];
    a->sig_axis_mm = g->c_C_mm[2];
    a->sig_across_mm = hypot(g->c_C_mm[0], g->c_C_mm[1]);
    a->sig_tilt_deg = hypot(g->rot_rad[0], g->rot_rad[1]) / DEG;
    a->sig_roll_deg = g->rot_rad[2] / DEG;
    tc_cam_error(&a->err_mm, &a->err_deg, &a->focal_pct, &res.rig.cam[i], &g_tru.cam[i]);
    a->focal_pct = fabs(a->focal_pct);
    a->rms_px = res.rms_px[i];
  }
  *iters = res.iterations;
  return 0;
}

/* Prints the case's rows; its poses and iterations go to info. Returns 0 or a solve's error. */
static int run_case(const acc_case_t *c, const vs_calib_plan_t *pl, int runs, char *info,
                    size_t infolen)
{
  int np = pl->npose;
  memcpy(g_poses, pl->pose, sizeof pl->pose[0] * (size_t)np);
  if (c->path)
    np = tc_path_frames(g_poses, MAX_POSES, &TC_HOME, pl->pose, pl->npose, 50, 0.35, 20);
  static acc_cam_t r[MAX_RUNS][2];
  static double col[8][MAX_RUNS];
  int it_min = 1 << 30, it_max = 0;
  for (int k = 0; k < runs; k++) {
    int it;
    int rc = realise(r[k], &it, c, np, (uint64_t)(k + 1) * 1000003);
    if (rc) return rc;
    it_min = it < it_min ? it : it_min;
    it_max = it > it_max ? it : it_max;
  }
  snprintf(info, infolen, "%s: %d poses or frames, %d realisations, %d-%d iterations", c->name,
           np, runs, it_min, it_max);
  for (int i = 0; i < 2; i++) {
    int beyond = 0;
    for (int k = 0; k < runs; k++) {
      const acc_cam_t *a = &r[k][i];
      double v[8] = {a->sig_axis_mm, a->sig_across_mm, a->sig_tilt_deg, a->sig_roll_deg,
                     a->err_mm, a->err_deg, a->focal_pct, a->rms_px};
      for (int f = 0; f < 8; f++) col[f][k] = v[f];
      beyond += a->err_deg > 0.2;
    }
    double wm = worst(col[4], runs), wd = worst(col[5], runs), wf = worst(col[6], runs);
    char focal[32] = "-";
    if (c->intrinsics) snprintf(focal, sizeof focal, "%.2f", wf);
    printf("| %s | %d | %.2f | %.2f | %.3f | %.3f | %.2f / %.2f | %.3f / %.3f | %s | %d | %.3f |\n",
           c->name, i, median(col[0], runs), median(col[1], runs), median(col[2], runs),
           median(col[3], runs), median(col[4], runs), wm, median(col[5], runs), wd, focal,
           beyond, median(col[7], runs));
  }
  return 0;
}

int main(int argc, char **argv)
{
  int runs = 100;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--runs") && i + 1 < argc) {
      char *end;
      long n = strtol(argv[++i], &end, 10);
      if (*end || n < 1 || n > MAX_RUNS) {
        fprintf(stderr, "calib-accuracy: --runs %s: want an integer 1..%d\n", argv[i], MAX_RUNS);
        return 2;
      }
      runs = (int)n;
    } else {
      fprintf(stderr, "usage: calib-accuracy [--runs N]\n");
      return 2;
    }
  }
  if (tc_rig_load(&g_nom, g_size, "nominal") || tc_rig_load(&g_tru, g_size, "true")) return 1;
  static vs_calib_plan_t pl;
  if (plan_home(&pl)) return 1;
  const acc_case_t cases[] = {
      {"extrinsics", false, false},
      {"intrinsics, planned poses", true, false},
      {"intrinsics, poses and path frames", true, true},
  };
  printf("Calibration in the shipped lab: TRUE cameras of config/cameras.ini, the nominal ones as "
         "the start, the planner's poses from home, noise %.1f px on u and v.\n", NOISE_PX);
  printf("1-sigma (from the covariance) and errors (against the truth) are per camera: median "
         "1-sigma of the centre along the optical axis and across it (mm), of the rotation about "
         "the image axes and the optical axis (deg); median / worst error of the centre (mm) and "
         "of the rotation (deg); the worst focal-length error (%%) when the intrinsics are solved; "
         "realisations with a rotation error beyond 0.2 deg; median reprojection RMS (px).\n\n");
  printf("| case | camera | sigma axis mm | sigma across mm | sigma tilt deg | sigma roll deg | "
         "error mm | error deg | focal worst %% | beyond 0.2 deg | RMS px |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  char info[3][160];
  for (int k = 0; k < 3; k++)
    if (run_case(&cases[k], &pl, runs, info[k], sizeof info[k])) return 1;
  printf("\n");
  for (int k = 0; k < 3; k++) printf("%s\n", info[k]);
  return 0;
}
