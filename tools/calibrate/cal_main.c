/* handeye-calib-solve: calibration of both cameras by tracking the arm (the report's 5) on
 * libvs's solver (vs_calib.h), and the planner of its poses. docs/libvs.md, "Calibration". */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cal_cli.h"
#include "cal_out.h"
#include "he/camera_cfg.h"
#include "vs_calib.h"

static const char *HELP =
    "usage: handeye-calib-solve OBSFILE --cameras FILE [--intrinsics] [--fix-tool] [--truth FILE]\n"
    "                           [--out FILE] [--json FILE] [--max-rms PX] [--huber PX] [--reject PX]\n"
    "       handeye-calib-solve --plan --start PX PY PZ QW QX QY QZ --cameras FILE\n"
    "                           [--points FILE | --scene FILE] [--margin PX] [--box X0 X1 Y0 Y1 Z0 Z1]\n"
    "                           [--max-trans MM] [--max-rot DEG] [--poses N] [--budget S]\n"
    "                           [--speed MMPS RADPS] [--json FILE]\n"
    "\n"
    "Solves both cameras (centre and rotation; with --intrinsics also fx, fy, cx, cy, k1) and the\n"
    "tool point offsets (unless --fix-tool) from tool points tracked at known arm poses, starting\n"
    "from the [nominal.cameraN] sections of --cameras (config/cameras.ini format). OBSFILE lines:\n"
    "  point NAME X Y Z                 nominal tool point offset, tool frame, mm\n"
    "  pose ID PX PY PZ QW QX QY QZ     TCP in W (mm) and tool -> W quaternion (arm_state_t)\n"
    "  obs ID NAME CAM U V              point NAME seen by camera CAM (0 or 1) at pose ID, px\n"
    "  # comments; lines in any order.\n"
    "Prints per camera the reprojection RMS and the condition, and the verdict on observability.\n"
    "  --out FILE     write the solved cameras as [nominal.camera0/1] in config/cameras.ini's\n"
    "                 format, only when the solve is observable, converged and every RMS <= --max-rms\n"
    "  --truth FILE   a cameras file whose [true.cameraN] are the truth: print the errors against it\n"
    "  --json FILE    a machine-readable report (also on refusal and on bad input)\n"
    "  --max-rms PX   the largest reprojection RMS that is written (default 1)\n"
    "  --huber PX     Huber threshold (default 1); --reject PX: outlier threshold (default 5, 0 off)\n"
    "\n"
    "--plan prints planned poses from --start as 'pose' lines, with the tool points as 'point'\n"
    "lines (an observation file's first lines): tool points from --points FILE (its point lines)\n"
    "or the corners of [object.tool] of --scene FILE (default config/scene.ini). Defaults: margin\n"
    "30 px, 24 poses, a 15 s budget at 50 mm/s and 0.35 rad/s (--speed), max-trans 100 mm per\n"
    "axis, max-rot 20 deg, the box of the tool at the start grown by 100 mm in x and y, 200 mm up\n"
    "and 30 mm down.\n"
    "\n"
    "Exit: 0 written (or planned); 1 refused (not observable, not converged, RMS above --max-rms,\n"
    "no plan: the reason on stderr); 2 bad input (the message names file:line).\n";

int cal_input_error(const cal_args_t *a, const char *fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  fprintf(stderr, "handeye-calib-solve: %s\n", msg);
  FILE *f = a && a->json ? fopen(a->json, "w") : NULL;
  if (f) {
    fputs("{\"status\": \"bad_input\", \"message\": ", f);
    cal_json_str(f, msg);
    fputs("}\n", f);
    fclose(f);
  }
  return CAL_EXIT_INPUT;
}

int cal_cams_load(cal_cams_t *c, const cal_args_t *a, const char *path, const char *kind) {
  for (int i = 0; i < 2; i++) {
    he_camera_cfg_t cfg;
    double cc[3], R[9];
    char err[512];
    if (he_camera_cfg_load(&cfg, path, kind, i, NULL, 0, err, sizeof err))
      return cal_input_error(a, "%s", err);
    if (he_camera_cfg_pose(&cfg, cc, R))
      return cal_input_error(a, "%s: [%s.camera%d]: look_at_mm = c_mm, or the axis parallel to up",
                             path, kind, i);
    int rc = vs_camera_init(&c->rig.cam[i], cfg.fx_px, cfg.fy_px, cfg.cx_px, cfg.cy_px, cfg.k1,
                            cfg.k2, cfg.p1, cfg.p2, cc, R);
    if (rc) return cal_input_error(a, "%s: [%s.camera%d]: %s", path, kind, i, vs_strerror(rc));
    c->size[i][0] = cfg.width;
    c->size[i][1] = cfg.height;
  }
  return 0;
}

static bool num(const char *t, double *out) {
  char *end;
  errno = 0;
  double v = t ? strtod(t, &end) : 0;
  if (!t || end == t || *end || errno || !isfinite(v)) return false;
  *out = v;
  return true;
}

/* The n numbers after argv[*k] (the option): true and *k on the last, or false. */
static bool nums(int argc, char **argv, int *k, double *out, int n) {
  if (*k + n >= argc) return false;
  for (int j = 0; j < n; j++)
    if (!num(argv[*k + 1 + j], &out[j])) return false;
  *k += n;
  return true;
}

/* A value option: 1 if argv[*k] is it (its checks hold: 0 < ok), -1 if it is with a bad value. */
static int value_opt(cal_args_t *a, int argc, char **argv, int *k) {
  const char *o = argv[*k];
  struct { const char *name; double *dst; double lo, hi; } tab[] = {
      {"--max-rms", &a->max_rms, 1e-9, 1e9}, {"--huber", &a->huber, 1e-9, 1e9},
      {"--reject", &a->reject, 0, 1e9},      {"--margin", &a->margin, 0, 1e4},
      {"--max-trans", &a->max_trans, 0, 1e4}, {"--max-rot", &a->max_rot_deg, 0, 90},
      {"--budget", &a->budget, 1e-9, 1e6}};
  for (size_t t = 0; t < sizeof tab / sizeof tab[0]; t++) {
    if (strcmp(o, tab[t].name)) continue;
    double v;
    if (!nums(argc, argv, k, &v, 1) || v < tab[t].lo || v > tab[t].hi) return -1;
    *tab[t].dst = v;
    return 1;
  }
  double v[7];
  if (!strcmp(o, "--poses")) {
    if (!nums(argc, argv, k, v, 1) || v[0] != floor(v[0]) || v[0] < VS_CALIB_PLAN_MIN ||
        v[0] > VS_CALIB_PLAN_MAX)
      return -1;
    a->poses = (int)v[0];
    return 1;
  }
  if (!strcmp(o, "--speed")) {
    if (!nums(argc, argv, k, v, 2) || !(v[0] > 0) || !(v[1] > 0)) return -1;
    a->v = v[0];
    a->w = v[1];
    return 1;
  }
  if (!strcmp(o, "--start")) return (a->have_start = nums(argc, argv, k, a->start, 7)) ? 1 : -1;
  if (!strcmp(o, "--box")) return (a->have_box = nums(argc, argv, k, a->box, 6)) ? 1 : -1;
  return 0;
}

/* A path or flag option: 1 if argv[*k] is one, -1 if its path is missing, 0 if not one. */
static int other_opt(cal_args_t *a, int argc, char **argv, int *k) {
  const char *o = argv[*k];
  struct { const char *name; const char **dst; } paths[] = {
      {"--cameras", &a->cameras}, {"--truth", &a->truth}, {"--out", &a->out},
      {"--json", &a->json}, {"--points", &a->points}, {"--scene", &a->scene}};
  for (size_t t = 0; t < sizeof paths / sizeof paths[0]; t++) {
    if (strcmp(o, paths[t].name)) continue;
    if (*k + 1 >= argc) return -1;
    *paths[t].dst = argv[++*k];
    return 1;
  }
  struct { const char *name; bool *dst; } flags[] = {
      {"--intrinsics", &a->intrinsics}, {"--fix-tool", &a->fix_tool}, {"--plan", &a->plan}};
  for (size_t t = 0; t < sizeof flags / sizeof flags[0]; t++)
    if (!strcmp(o, flags[t].name)) {
      *flags[t].dst = true;
      return 1;
    }
  return 0;
}

static int parse_args(cal_args_t *a, int argc, char **argv) {
  memset(a, 0, sizeof *a);
  a->max_rms = 1;
  a->huber = 1;
  a->reject = 5;
  a->scene = "config/scene.ini";
  a->margin = a->max_trans = a->max_rot_deg = a->budget = a->v = a->w = -1;
  for (int k = 1; k < argc; k++) {
    const char *o = argv[k];
    if (!strcmp(o, "--help") || !strcmp(o, "-h")) {
      fputs(HELP, stdout);
      exit(0);
    }
    if (strncmp(o, "--", 2)) {
      if (a->obsfile) return cal_input_error(a, "unexpected argument '%s'", o);
      a->obsfile = o;
      continue;
    }
    int r = value_opt(a, argc, argv, &k);
    if (!r) r = other_opt(a, argc, argv, &k);
    if (r == 0) return cal_input_error(a, "unknown option '%s' (see --help)", o);
    if (r < 0) return cal_input_error(a, "%s: missing or bad value (see --help)", o);
  }
  if (!a->cameras) return cal_input_error(a, "--cameras FILE is required");
  if (a->plan && !a->have_start) return cal_input_error(a, "--plan needs --start PX PY PZ QW QX QY QZ");
  if (a->plan && a->obsfile) return cal_input_error(a, "--plan takes no observation file");
  if (!a->plan && !a->obsfile) return cal_input_error(a, "an observation file is required (see --help)");
  return 0;
}

int main(int argc, char **argv) {
  cal_args_t a;
  int rc = parse_args(&a, argc, argv);
  if (rc) return rc;
  return a.plan ? cal_run_plan(&a) : cal_run_solve(&a);
}
