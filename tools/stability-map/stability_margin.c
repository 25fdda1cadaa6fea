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

typedef struct {
  const char *path;
  int kind;
  double P[3], lines[12], targets[9];
  bool have_lines, have_targets;
} args_t;

/* Reads n numbers after argv[*i] into out. */
static void numbers(double *out, int n, char **argv, int *i)
{
  for (int k = 0; k < n; k++) out[k] = atof(argv[++*i]);
}

/* The command line into a; 0, or 2 (usage printed). */
static int parse(args_t *a, int argc, char **argv)
{
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--cameras") && i + 1 < argc) {
      a->path = argv[++i];
    } else if (!strcmp(argv[i], "--skill") && i + 1 < argc) {
      const char *s = argv[++i];
      a->kind = -1;
      for (int k = 0; k < 5; k++)
        if (!strcmp(s, KIND_NAME[k])) a->kind = k;
      if (a->kind < 0) {
        fprintf(stderr, "stability-margin: unknown skill '%s'\n", s);
        return 2;
      }
    } else if (!strcmp(argv[i], "--point") && i + 3 < argc) {
      numbers(a->P, 3, argv, &i);
    } else if (!strcmp(argv[i], "--lines") && i + 12 < argc) {
      numbers(a->lines, 12, argv, &i);
      a->have_lines = true;
    } else if (!strcmp(argv[i], "--targets") && i + 9 < argc) {
      numbers(a->targets, 9, argv, &i);
      a->have_targets = true;
    } else {
      fprintf(stderr, "usage: stability-margin --cameras FILE [--skill position|pose|align|"
                      "align_point|gamma] [--point X Y Z] [--lines LD LV MD MV] [--targets P S "
                      "T]\n");
      return 2;
    }
  }
  if (!a->path) {
    fprintf(stderr, "stability-margin: --cameras FILE is required\n");
    return 2;
  }
  return 0;
}

/* The goal of a: goal_at(P), then --targets and --lines. 0, or 2 on a zero direction. */
static int goal_of(vs_geometry_t *goal, const args_t *a)
{
  goal_at(goal, a->P);
  if (a->have_targets) {
    memcpy(goal->target, a->targets, sizeof a->targets);
    memcpy(goal->tool, a->targets, 3 * sizeof *a->targets);
  }
  if (!a->have_lines) return 0;
  for (int j = 0; j < 2; j++) {
    memcpy(goal->line_d[j], a->lines + 6 * j, 3 * sizeof *a->lines);
    double *v = goal->line_v[j];
    memcpy(v, a->lines + 6 * j + 3, 3 * sizeof *a->lines);
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (!(n > 0)) {
      fprintf(stderr, "stability-margin: --lines: a zero direction\n");
      return 2;
    }
    for (int k = 0; k < 3; k++) v[k] /= n;
  }
  return 0;
}

int main(int argc, char **argv)
{
  args_t a = {.path = NULL, .kind = VS_SKILL_POSITION, .P = {350, 0, 170}};
  if (parse(&a, argc, argv)) return 2;
  vs_rig_t tru, cal;
  vs_geometry_t goal;
  if (rig_load(&tru, a.path, "true") || rig_load(&cal, a.path, "nominal") || goal_of(&goal, &a))
    return 2;
  double re[6], im[6];
  int n = 0;
  const double *P = a.P;
  int rc = vs_stability_eigs(re, im, &n, (vs_skill_kind_t)a.kind, &tru, &cal, &goal, 0);
  if (rc) {
    printf("{\"skill\": \"%s\", \"point_mm\": [%.3f, %.3f, %.3f], \"error\": \"%s\"}\n",
           KIND_NAME[a.kind], P[0], P[1], P[2], vs_strerror(rc));
    return 1;
  }
  double m = vs_margin_of_eigs(re, im, n);
  printf("{\"skill\": \"%s\", \"point_mm\": [%.3f, %.3f, %.3f], \"margin\": %.6f, "
         "\"stable\": %s, \"eigenvalues\": [", KIND_NAME[a.kind], P[0], P[1], P[2], m,
         m > 0 ? "true" : "false");
  for (int i = 0; i < n; i++) printf("%s[%.6f, %.6f]", i ? ", " : "", re[i], im[i]);
  printf("]}\n");
  return 0;
}
