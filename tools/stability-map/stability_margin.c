/* stability-margin: the stability margin of a skill for a pair of true and assumed cameras
 * (eq. 26: vs_stability_eigs, vs_margin_of_eigs), the offline counterpart of the daemon's live
 * margin (STATUS margin). Cameras: [true.camera0/1] (with their bumps) and [nominal.camera0/1]
 * of --cameras FILE. Goal: the point --point (W, mm; default 350 0 170); the line skills' lines
 * run through it in fixed directions (docs/libvs.md). JSON on stdout; exit 0, 2 on bad input. */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/camera_cfg.h"
#include "vs.h"

static const char *const KIND_NAME[] = {"position", "pose", "align", "align_point", "gamma",
                                        "hold"};

static int rig_load(vs_rig_t *rig, const char *path, const char *kind)
{
  for (int i = 0; i < 2; i++) {
    he_camera_cfg_t c;
    char err[256];
    double ctr[3], R[9];
    if (he_camera_cfg_load(&c, path, kind, i, NULL, 0, err, sizeof err) != 0) {
      fprintf(stderr, "stability-margin: %s\n", err);
      return -1;
    }
    if (he_camera_cfg_pose(&c, ctr, R) != 0 ||
        vs_camera_init(&rig->cam[i], c.fx_px, c.fy_px, c.cx_px, c.cy_px, c.k1, c.k2, c.p1, c.p2,
                       ctr, R) != 0) {
      fprintf(stderr, "stability-margin: %s: %s.camera%d: bad camera\n", path, kind, i);
      return -1;
    }
  }
  return 0;
}

/* The goal: every point at P; L and M through P in fixed directions, S and T on them. */
static void goal_at(vs_geometry_t *g, const double P[3])
{
  const double lv[3] = {0.25, 0.3, 0.92}, mv[3] = {0.3, 0.6, -0.74};
  double nl = sqrt(lv[0] * lv[0] + lv[1] * lv[1] + lv[2] * lv[2]);
  double nm = sqrt(mv[0] * mv[0] + mv[1] * mv[1] + mv[2] * mv[2]);
  memset(g, 0, sizeof *g);
  for (int i = 0; i < 3; i++) {
    g->target[0][i] = g->tool[i] = g->a[i] = g->line_d[0][i] = g->line_d[1][i] = P[i];
    g->target[1][i] = P[i] + 80 * lv[i] / nl;
    g->target[2][i] = P[i] + 70 * mv[i] / nm;
    g->line_v[0][i] = lv[i] / nl;
    g->line_v[1][i] = mv[i] / nm;
  }
}

int main(int argc, char **argv)
{
  const char *path = NULL;
  int kind = VS_SKILL_POSITION;
  double P[3] = {350, 0, 170}, lines[12], targets[9];
  bool have_lines = false, have_targets = false;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--cameras") && i + 1 < argc) {
      path = argv[++i];
    } else if (!strcmp(argv[i], "--skill") && i + 1 < argc) {
      const char *s = argv[++i];
      kind = -1;
      for (int k = 0; k < 5; k++)
        if (!strcmp(s, KIND_NAME[k])) kind = k;
      if (kind < 0) {
        fprintf(stderr, "stability-margin: unknown skill '%s'\n", s);
        return 2;
      }
    } else if (!strcmp(argv[i], "--point") && i + 3 < argc) {
      for (int k = 0; k < 3; k++) P[k] = atof(argv[++i]);
    } else if (!strcmp(argv[i], "--lines") && i + 12 < argc) {
      for (int k = 0; k < 12; k++) lines[k] = atof(argv[++i]);
      have_lines = true;
    } else if (!strcmp(argv[i], "--targets") && i + 9 < argc) {
      for (int k = 0; k < 9; k++) targets[k] = atof(argv[++i]);
      have_targets = true;
    } else {
      fprintf(stderr, "usage: stability-margin --cameras FILE [--skill position|pose|align|"
                      "align_point|gamma] [--point X Y Z] [--lines LD LV MD MV] [--targets P S "
                      "T]\n");
      return 2;
    }
  }
  vs_rig_t tru, cal;
  if (!path || rig_load(&tru, path, "true") || rig_load(&cal, path, "nominal")) return 2;
  vs_geometry_t goal;
  goal_at(&goal, P);
  if (have_targets) {
    memcpy(goal.target, targets, sizeof targets);
    memcpy(goal.tool, targets, 3 * sizeof *targets);
  }
  if (have_lines) {
    for (int j = 0; j < 2; j++) {
      memcpy(goal.line_d[j], lines + 6 * j, 3 * sizeof *lines);
      double *v = goal.line_v[j], n;
      memcpy(v, lines + 6 * j + 3, 3 * sizeof *lines);
      n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      if (!(n > 0)) {
        fprintf(stderr, "stability-margin: --lines: a zero direction\n");
        return 2;
      }
      for (int k = 0; k < 3; k++) v[k] /= n;
    }
  }
  double re[6], im[6];
  int n = 0;
  int rc = vs_stability_eigs(re, im, &n, (vs_skill_kind_t)kind, &tru, &cal, &goal, 0);
  if (rc) {
    printf("{\"skill\": \"%s\", \"point_mm\": [%.3f, %.3f, %.3f], \"error\": \"%s\"}\n",
           KIND_NAME[kind], P[0], P[1], P[2], vs_strerror(rc));
    return 1;
  }
  double m = vs_margin_of_eigs(re, im, n);
  printf("{\"skill\": \"%s\", \"point_mm\": [%.3f, %.3f, %.3f], \"margin\": %.6f, "
         "\"stable\": %s, \"eigenvalues\": [", KIND_NAME[kind], P[0], P[1], P[2], m,
         m > 0 ? "true" : "false");
  for (int i = 0; i < n; i++) printf("%s[%.6f, %.6f]", i ? ", " : "", re[i], im[i]);
  printf("]}\n");
  return 0;
}
