/* handeye-calib-solve, solve mode: observation file -> vs_calib_solve -> report, cameras file. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "cal_cli.h"
#include "cal_obsfile.h"
#include "cal_out.h"
#include "he/geom.h"
#include "vs_calib.h"

typedef struct {
  const cal_args_t *a;
  cal_data_t d;
  cal_cams_t nom, tru;
  vs_calib_result_t res;
  int rc;                 /* of vs_calib_solve */
  double ms;
  char refused[VS_CALIB_TEXT_LEN + 128];  /* empty: accepted */
  const char *written;
} job_t;

static double now_ms(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

/* translation mm, rotation deg, focal % of a solved camera against the truth */
static void cam_error(double e[3], const vs_camera_t *s, const vs_camera_t *t) {
  double d2 = 0;
  for (int k = 0; k < 3; k++) d2 += (s->c[k] - t->c[k]) * (s->c[k] - t->c[k]);
  e[0] = sqrt(d2);
  e[1] = he_so3_angle(s->R, t->R) * 180 / M_PI;
  e[2] = 100 * (s->fx - t->fx) / t->fx;
}

/* Every observed point must be in front of its camera at the nominal calibration. */
static int check_front(job_t *j) {
  for (int t = 0; t < j->d.nobs; t++) {
    const vs_calib_obs_t *o = &j->d.obs[t];
    double r[2];
    int rc = vs_calib_residual(r, NULL, NULL, NULL, NULL, &j->nom.rig.cam[o->cam],
                               &j->d.pose[o->pose], j->d.X[o->point], o->u_px, o->v_px);
    if (rc)
      return cal_input_error(j->a, "%s:%d: obs: %s of camera %d at the nominal calibration (%s)",
                             j->a->obsfile, j->d.obs_line[t], j->d.name[o->point], o->cam,
                             vs_strerror(rc));
  }
  return 0;
}

static void solve(job_t *j) {
  vs_calib_problem_t p;
  memset(&p, 0, sizeof p);
  p.rig = j->nom.rig;
  p.npose = j->d.npose;
  p.pose = j->d.pose;
  p.npoint = j->d.npoint;
  p.X_T_mm = &j->d.X[0][0];
  p.point_name = j->d.name_ptr;
  p.nobs = j->d.nobs;
  p.obs = j->d.obs;
  vs_calib_options_t o;
  vs_calib_options_default(&o);
  o.intrinsics = j->a->intrinsics;
  o.fix_tool = j->a->fix_tool;
  o.huber_px = j->a->huber;
  o.reject_px = j->a->reject;
  double t0 = now_ms();
  j->rc = vs_calib_solve(&j->res, &p, &o);
  j->ms = now_ms() - t0;
}

static void print_report(const job_t *j) {
  const vs_calib_result_t *r = &j->res;
  const cal_args_t *a = j->a;
  printf("%s: %d poses, %d observations, %d tool points; unknowns: camera poses%s%s (%d)\n",
         a->obsfile, j->d.npose, j->d.nobs, j->d.npoint, a->intrinsics ? ", intrinsics" : "",
         a->fix_tool ? "" : ", tool offsets", r->nparam);
  printf("solve: %s, %d iterations, %.1f ms\n", vs_strerror(j->rc), r->iterations, j->ms);
  for (int i = 0; i < 2; i++) {
    const vs_camera_t *c = &r->rig.cam[i];
    printf("camera %d: reprojection RMS %.3f px over %d points (%d rejected), condition %.3g; "
           "c (%.2f, %.2f, %.2f) mm, fx %.2f fy %.2f cx %.2f cy %.2f k1 %.5f\n",
           i, r->rms_px[i], r->n_used[i], r->n_rejected[i], r->cond_cam[i], c->c[0], c->c[1],
           c->c[2], c->fx, c->fy, c->cx, c->cy, c->k1);
  }
  for (int k = 0; k < j->d.npoint && !a->fix_tool; k++)
    printf("tool point %s: (%.3f, %.3f, %.3f) mm, 1-sigma (%.3f, %.3f, %.3f) mm\n", j->d.name[k],
           r->X_T_mm[k][0], r->X_T_mm[k][1], r->X_T_mm[k][2], r->sigma_X_T_mm[k][0],
           r->sigma_X_T_mm[k][1], r->sigma_X_T_mm[k][2]);
  printf("condition %.3g (smallest relative singular value %.2e)\n", r->cond, r->sigma_rel_min);
  for (int i = 0; i < 2 && a->truth; i++) {
    double e[3];
    cam_error(e, &r->rig.cam[i], &j->tru.rig.cam[i]);
    printf("camera %d against the truth: translation %.3f mm, rotation %.4f deg, focal %+.3f %%\n",
           i, e[0], e[1], e[2]);
  }
  printf("verdict: %s\n", r->verdict);
}

/* Why the solution must not be written (empty: it may be). */
static void judge(job_t *j) {
  j->refused[0] = 0;
  if (j->rc) {
    snprintf(j->refused, sizeof j->refused, "%s: %s", vs_strerror(j->rc), j->res.verdict);
    return;
  }
  for (int i = 0; i < 2; i++)
    if (j->res.rms_px[i] > j->a->max_rms) {
      snprintf(j->refused, sizeof j->refused,
               "camera %d reprojection RMS %.3f px is above --max-rms %g px", i, j->res.rms_px[i],
               j->a->max_rms);
      return;
    }
}

static int write_cameras(job_t *j) {
  const vs_calib_result_t *r = &j->res;
  char when[64], l0[1200], l1[512], err[1024];
  time_t t = time(NULL);
  struct tm tm;
  gmtime_r(&t, &tm);
  strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
  snprintf(l0, sizeof l0, "calibrated by handeye-calib-solve at %s from %d poses (%d observations of "
           "%d tool points) in %s", when, j->d.npose, j->d.nobs, j->d.npoint, j->a->obsfile);
  snprintf(l1, sizeof l1, "solved camera poses%s%s; reprojection RMS camera 0 %.3f px (%d points), "
           "camera 1 %.3f px (%d points); condition %.3g", j->a->intrinsics ? ", fx fy cx cy k1" : "",
           j->a->fix_tool ? "" : ", tool offsets", r->rms_px[0], r->n_used[0], r->rms_px[1],
           r->n_used[1], r->cond);
  const char *lines[] = {l0, l1, "config/cameras.ini format: look_at_mm = c_mm + 1000 z and up = -y "
                                 "rebuild R (rows x, y, z) exactly"};
  if (cal_write_cameras(j->a->out, &r->rig, j->nom.size, lines, 3, err, sizeof err)) {
    fprintf(stderr, "handeye-calib-solve: %s\n", err);
    return CAL_EXIT_INPUT;
  }
  j->written = j->a->out;
  printf("wrote %s\n", j->a->out);
  return 0;
}

static void json_camera(FILE *f, const job_t *j, int i) {
  const vs_calib_result_t *r = &j->res;
  const vs_camera_t *c = &r->rig.cam[i];
  const vs_calib_sigma_t *g = &r->sigma[i];
  double look[3], up[3], rot_deg[3];
  for (int k = 0; k < 3; k++) {
    look[k] = c->c[k] + 1000 * c->R[6 + k];
    up[k] = -c->R[3 + k];
    rot_deg[k] = g->rot_rad[k] * 180 / M_PI;
  }
  fprintf(f, "    {\"camera\": %d, \"rms_px\": %.6g, \"n\": %d, \"n_rejected\": %d, \"condition\": %.6g,\n",
          i, r->rms_px[i], r->n_used[i], r->n_rejected[i], r->cond_cam[i]);
  const char *keys[8] = {"fx_px", "fy_px", "cx_px", "cy_px", "k1", "k2", "p1", "p2"};
  const double vals[8] = {c->fx, c->fy, c->cx, c->cy, c->k1, c->k2, c->p1, c->p2};
  char b[32];
  fputs("     ", f);
  for (int k = 0; k < 8; k++) fprintf(f, "\"%s\": %s, ", keys[k], cal_g(b, vals[k]));
  const struct {
    const char *before; /* separator and key */
    const double *v;
    int n;
  } vecs[] = {{"\n     \"c_mm\": ", c->c, 3},
              {", \"R\": ", c->R, 9},
              {",\n     \"look_at_mm\": ", look, 3},
              {", \"up\": ", up, 3},
              {",\n     \"sigma\": {\"c_camera_mm\": ", g->c_C_mm, 3},
              {", \"c_W_mm\": ", g->c_W_mm, 3},
              {", \"rot_deg\": ", rot_deg, 3}};
  for (size_t k = 0; k < sizeof vecs / sizeof vecs[0]; k++) {
    fputs(vecs[k].before, f);
    cal_json_vec(f, vecs[k].v, vecs[k].n);
  }
  fprintf(f, ", \"fx_px\": %.6g, \"fy_px\": %.6g, \"cx_px\": %.6g, \"cy_px\": %.6g, \"k1\": %.6g}",
          g->fx_px, g->fy_px, g->cx_px, g->cy_px, g->k1);
  if (j->a->truth) {
    double e[3];
    cam_error(e, c, &j->tru.rig.cam[i]);
    fprintf(f, ",\n     \"truth\": {\"translation_mm\": %.6g, \"rotation_deg\": %.6g, \"focal_pct\": %.6g}",
            e[0], e[1], e[2]);
  }
  fputs("}", f);
}

static const char *status_of(const job_t *j) {
  if (!j->refused[0]) return "ok";
  if (j->rc == VS_E_UNOBSERVABLE) return "unobservable";
  if (j->rc == VS_E_NOT_CONVERGED) return "not_converged";
  return "rms_too_high";
}

static int solve_json(const job_t *j) {
  FILE *f = fopen(j->a->json, "w");
  if (!f) {
    fprintf(stderr, "handeye-calib-solve: %s: cannot write\n", j->a->json);
    return -1;
  }
  const vs_calib_result_t *r = &j->res;
  fprintf(f, "{\n  \"status\": \"%s\",\n  \"code\": %d,\n  \"verdict\": ", status_of(j), j->rc);
  cal_json_str(f, r->verdict);
  fputs(",\n  \"refused\": ", f);
  if (j->refused[0]) cal_json_str(f, j->refused);
  else fputs("null", f);
  fputs(",\n  \"written\": ", f);
  if (j->written) cal_json_str(f, j->written);
  else fputs("null", f);
  fprintf(f, ",\n  \"poses\": %d, \"observations\": %d, \"points\": %d, \"nparam\": %d, "
             "\"iterations\": %d, \"time_ms\": %.3f,\n  \"intrinsics\": %s, \"fix_tool\": %s, "
             "\"cond\": %.6g, \"sigma_rel_min\": %.6g, \"s0_px\": %.6g,\n  \"cameras\": [\n",
          j->d.npose, j->d.nobs, j->d.npoint, r->nparam, r->iterations, j->ms,
          j->a->intrinsics ? "true" : "false", j->a->fix_tool ? "true" : "false", r->cond,
          r->sigma_rel_min, r->s0_px);
  for (int i = 0; i < 2; i++) {
    json_camera(f, j, i);
    fputs(i ? "\n  ],\n  \"tool\": [\n" : ",\n", f);
  }
  for (int k = 0; k < j->d.npoint; k++) {
    fputs("    {\"name\": ", f);
    cal_json_str(f, j->d.name[k]);
    fputs(", \"offset_mm\": ", f);
    cal_json_vec(f, r->X_T_mm[k], 3);
    fputs(", \"sigma_mm\": ", f);
    cal_json_vec(f, r->sigma_X_T_mm[k], 3);
    fputs(", \"nominal_mm\": ", f);
    cal_json_vec(f, j->d.X[k], 3);
    fputs(k + 1 < j->d.npoint ? "},\n" : "}\n", f);
  }
  fputs("  ]\n}\n", f);
  return fclose(f) ? -1 : 0;
}

int cal_run_solve(const cal_args_t *a) {
  static job_t j;
  memset(&j, 0, sizeof j);
  j.a = a;
  char err[1024];
  if (a->reject > 0 && a->reject <= a->huber)
    return cal_input_error(a, "--reject %g must be 0 (off) or above --huber %g", a->reject, a->huber);
  if (cal_data_load(&j.d, a->obsfile, err, sizeof err)) return cal_input_error(a, "%s", err);
  int rc = cal_cams_load(&j.nom, a, a->cameras, "nominal");
  if (!rc && a->truth) rc = cal_cams_load(&j.tru, a, a->truth, "true");
  if (!rc) rc = check_front(&j);
  if (rc) goto out_data;
  solve(&j);
  if (j.rc == VS_E_ARG || j.rc == VS_E_NONFINITE || j.rc == VS_E_CAMERA || j.rc == VS_E_BEHIND) {
    rc = cal_input_error(a, "%s: %s", a->obsfile, j.res.verdict);
    goto out_data;
  }
  print_report(&j);
  judge(&j);
  if (j.refused[0]) {
    fprintf(stderr, "handeye-calib-solve: refused%s: %s\n", a->out ? " (nothing written)" : "", j.refused);
    rc = CAL_EXIT_REFUSED;
  } else if (a->out) {
    rc = write_cameras(&j);
  }
  if (a->json && solve_json(&j)) rc = rc ? rc : CAL_EXIT_INPUT;
out_data:
  cal_data_fini(&j.d);
  return rc;
}
