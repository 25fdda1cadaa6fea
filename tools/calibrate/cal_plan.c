/* handeye-calib-solve, plan mode: vs_calib_plan from a start pose -> pose lines and JSON. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cal_cli.h"
#include "cal_obsfile.h"
#include "cal_out.h"
#include "vs_calib.h"

static int plan_params(vs_calib_plan_params_t *p, const cal_args_t *a, const cal_cams_t *nom,
                       const vs_calib_pose_t *start, const cal_data_t *pts) {
  int rc = vs_calib_plan_params_default(p, start, &pts->X[0][0], pts->npoint);
  if (rc) return cal_input_error(a, "--start or tool points: %s", vs_strerror(rc));
  for (int i = 0; i < 2; i++) {
    p->width[i] = nom->size[i][0];
    p->height[i] = nom->size[i][1];
  }
  if (a->margin >= 0) p->margin_px = a->margin;
  if (a->max_rot_deg >= 0) p->max_rot_rad = a->max_rot_deg * M_PI / 180;
  if (a->budget > 0) p->max_time_s = a->budget;
  if (a->v > 0) p->v_mmps = a->v;
  if (a->w > 0) p->w_radps = a->w;
  if (a->poses) p->npose = a->poses;
  for (int k = 0; k < 3; k++) {
    if (a->max_trans >= 0) p->max_trans_mm[k] = a->max_trans;
    if (a->have_box) {
      p->box_min_mm[k] = a->box[2 * k];
      p->box_max_mm[k] = a->box[2 * k + 1];
      if (!(a->box[2 * k] <= a->box[2 * k + 1])) return cal_input_error(a, "--box: min above max");
    }
  }
  return 0;
}

static void print_plan(const vs_calib_plan_t *pl, const vs_calib_plan_params_t *p,
                       const cal_data_t *pts, const vs_calib_pose_t *s) {
  printf("# planned by handeye-calib-solve --plan from the start (%.3f, %.3f, %.3f) mm, "
         "q (%.9f, %.9f, %.9f, %.9f)\n", s->p_mm[0], s->p_mm[1], s->p_mm[2], s->q[0], s->q[1],
         s->q[2], s->q[3]);
  printf("# %d poses; motion time %.2f s at %g mm/s and %g rad/s; path %.1f mm and %.3f rad; least "
         "margin %.1f px in the nominal images\n", pl->npose, pl->time_s, p->v_mmps, p->w_radps,
         pl->path_mm, pl->path_rad, pl->min_margin_px);
  printf("# design: ring about the tool points' centroid moved by (%.1f, %.1f, %.1f) mm, "
         "half-extents (%.1f, %.1f, %.1f) mm, rotation amplitude %.1f deg\n", pl->centre_mm[0],
         pl->centre_mm[1], pl->centre_mm[2], pl->half_mm[0], pl->half_mm[1], pl->half_mm[2],
         pl->rot_rad * 180 / M_PI);
  char b[7][32];
  for (int j = 0; j < pts->npoint; j++)
    printf("point %s %s %s %s\n", pts->name[j], cal_g(b[0], pts->X[j][0]), cal_g(b[1], pts->X[j][1]),
           cal_g(b[2], pts->X[j][2]));
  for (int k = 0; k < pl->npose; k++) {
    const vs_calib_pose_t *q = &pl->pose[k];
    printf("pose %d %s %s %s %s %s %s %s\n", k, cal_g(b[0], q->p_mm[0]), cal_g(b[1], q->p_mm[1]),
           cal_g(b[2], q->p_mm[2]), cal_g(b[3], q->q[0]), cal_g(b[4], q->q[1]), cal_g(b[5], q->q[2]),
           cal_g(b[6], q->q[3]));
  }
}

static int plan_json(const char *path, const vs_calib_plan_t *pl, const vs_calib_plan_params_t *p,
                     const cal_data_t *pts, const vs_calib_pose_t *s) {
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  fputs("{\n  \"status\": \"ok\",\n  \"start\": {\"p_mm\": ", f);
  cal_json_vec(f, s->p_mm, 3);
  fputs(", \"q\": ", f);
  cal_json_vec(f, s->q, 4);
  fprintf(f, "},\n  \"time_s\": %.6g, \"v_mmps\": %.6g, \"w_radps\": %.6g, \"path_mm\": %.6g, "
             "\"path_rad\": %.6g, \"min_margin_px\": %.6g, \"margin_px\": %.6g,\n  \"centre_mm\": ",
          pl->time_s, p->v_mmps, p->w_radps, pl->path_mm, pl->path_rad, pl->min_margin_px, p->margin_px);
  cal_json_vec(f, pl->centre_mm, 3);
  fputs(", \"half_mm\": ", f);
  cal_json_vec(f, pl->half_mm, 3);
  fprintf(f, ", \"rot_rad\": %.6g,\n  \"points\": [", pl->rot_rad);
  for (int j = 0; j < pts->npoint; j++) {
    fputs(j ? ", {\"name\": " : "{\"name\": ", f);
    cal_json_str(f, pts->name[j]);
    fputs(", \"offset_mm\": ", f);
    cal_json_vec(f, pts->X[j], 3);
    fputc('}', f);
  }
  fputs("],\n  \"poses\": [\n", f);
  for (int k = 0; k < pl->npose; k++) {
    fprintf(f, "    {\"id\": %d, \"p_mm\": ", k);
    cal_json_vec(f, pl->pose[k].p_mm, 3);
    fputs(", \"q\": ", f);
    cal_json_vec(f, pl->pose[k].q, 4);
    fputs(k + 1 < pl->npose ? "},\n" : "}\n", f);
  }
  fputs("  ]\n}\n", f);
  return fclose(f) ? -1 : 0;
}

int cal_run_plan(const cal_args_t *a) {
  cal_cams_t nom;
  cal_data_t pts;
  char err[1024];
  int rc = cal_cams_load(&nom, a, a->cameras, "nominal");
  if (rc) return rc;
  if (a->points ? cal_points_load(&pts, a->points, err, sizeof err)
                : cal_points_from_scene(&pts, a->scene, "tool", err, sizeof err))
    return cal_input_error(a, "%s", err);
  vs_calib_pose_t s;
  const double *q = a->start + 3;
  double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (fabs(qn - 1) > 1e-6) {
    rc = cal_input_error(a, "--start: quaternion norm %.9g is not 1 (within 1e-6)", qn);
    goto out_points;
  }
  for (int k = 0; k < 3; k++) s.p_mm[k] = a->start[k];
  for (int k = 0; k < 4; k++) s.q[k] = q[k] / qn;
  vs_calib_plan_params_t p;
  if ((rc = plan_params(&p, a, &nom, &s, &pts))) goto out_points;
  static vs_calib_plan_t pl;
  char msg[VS_CALIB_TEXT_LEN];
  int vr = vs_calib_plan(&pl, &s, &nom.rig, &pts.X[0][0], pts.npoint, &p, msg, sizeof msg);
  if (vr == VS_E_NO_SOLUTION) {
    fprintf(stderr, "handeye-calib-solve: no plan: %s\n", msg);
    FILE *f = a->json ? fopen(a->json, "w") : NULL;
    if (f) {
      fputs("{\"status\": \"no_plan\", \"message\": ", f);
      cal_json_str(f, msg);
      fputs("}\n", f);
      fclose(f);
    }
    rc = CAL_EXIT_REFUSED;
  } else if (vr) {
    rc = cal_input_error(a, "plan: %s: %s", vs_strerror(vr), msg);
  } else {
    print_plan(&pl, &p, &pts, &s);
    if (a->json && plan_json(a->json, &pl, &p, &pts, &s)) {
      fprintf(stderr, "handeye-calib-solve: %s: cannot write\n", a->json);
      rc = CAL_EXIT_INPUT;
    }
  }
out_points:
  cal_data_fini(&pts);
  return rc;
}
