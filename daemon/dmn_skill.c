#include "dmn_skill.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_status_t.h"
#include "vs.h"

#define FT(x) HANDEYE_STATUS_T_FAULT_##x
#define NKINDS 6

struct dmn_skill {
  vs_rig_t rig;
  vs_skill_t *vs[NKINDS];        /* one per kind, created once: nothing allocates later */
  vs_skill_params_t prm;         /* the defaults (estimator gains, z_max) */
  vs_skill_params_t run;         /* those of the running step (gains, clamps) */
  double fx[2];                  /* focal lengths of the nominal cameras, px */
  int kind;                      /* vs_skill_kind_t of the running skill, -1 none */
  double dt_s;
  double cond_max, sigma_min;
  /* role features of the running step, resolved by name each cycle */
  char p[DMN_NAME_MAX], s[DMN_NAME_MAX], t[DMN_NAME_MAX], x[DMN_NAME_MAX];
  char l[DMN_NAME_MAX], m[DMN_NAME_MAX];
  char lpt[DMN_NAME_MAX], mpt[DMN_NAME_MAX];   /* explicit "line@point" points, "" = none */
  vs_twist_t prev;
  bool have_prev;
  double sched[3];               /* adaptive gain of the next start: l0, linf (1/s), slope
                                    (1/s per px); slope 0 = fixed k1 */
  double J[VS_MAX_ROWS * 6];     /* the last good cycle's Jacobian (about its twist's a) */
  int jrows;                     /* its rows, 0 = none (no good cycle since the start) */
  unsigned jvalid;               /* its observed rows */
};

static int kind_of(int8_t skill)
{
  switch (skill) {
  case HANDEYE_SKILL_REQUEST_T_SKILL_POSITION: return VS_SKILL_POSITION;
  case HANDEYE_SKILL_REQUEST_T_SKILL_POSE: return VS_SKILL_POSE;
  case HANDEYE_SKILL_REQUEST_T_SKILL_ALIGN: return VS_SKILL_ALIGN;
  case HANDEYE_SKILL_REQUEST_T_SKILL_ALIGN_POINT: return VS_SKILL_ALIGN_POINT;
  case HANDEYE_SKILL_REQUEST_T_SKILL_GAMMA: return VS_SKILL_GAMMA;
  case HANDEYE_SKILL_REQUEST_T_SKILL_HOLD: return VS_SKILL_HOLD;
  default: return -1;
  }
}

/* The fault a libvs code stands for. */
static int16_t fault_of(int code, double sigma_min, double sigma_bound)
{
  switch (code) {
  case VS_E_NONFINITE: return FT(NONFINITE);
  case VS_E_SIGN: return FT(LINE_SIGN);
  case VS_E_SINGULAR: return sigma_min <= sigma_bound ? FT(SINGULAR) : FT(ILL_CONDITIONED);
  case VS_E_BASELINE:
  case VS_E_EPIPOLAR:
  case VS_E_LINE_OF_SIGHT:
  case VS_E_BEHIND:
  case VS_E_DEGENERATE: return FT(SINGULAR);
  case VS_E_UNOBSERVED: return FT(LOST_FEATURE);
  case VS_E_ARG:
  default: return FT(BAD_REQUEST);
  }
}

/* The libvs rig of two camera configs, and their larger focal lengths. */
static int rig_of(vs_rig_t *rig, double fx[2], const he_camera_cfg_t cam[2], char *why,
                  size_t whylen)
{
  for (int i = 0; i < 2; i++) {
    double c[3], R[9];
    if (he_camera_cfg_pose(&cam[i], c, R) != 0) {
      snprintf(why, whylen, "nominal camera %d: degenerate pose", i);
      return -1;
    }
    int rc = vs_camera_init(&rig->cam[i], cam[i].fx_px, cam[i].fy_px, cam[i].cx_px,
                            cam[i].cy_px, cam[i].k1, cam[i].k2, cam[i].p1, cam[i].p2, c, R);
    if (rc != 0) {
      snprintf(why, whylen, "nominal camera %d: %s", i, vs_strerror(rc));
      return -1;
    }
    fx[i] = cam[i].fx_px > cam[i].fy_px ? cam[i].fx_px : cam[i].fy_px;
  }
  return 0;
}

int dmn_skill_set_cameras(dmn_skill_t *sk, const he_camera_cfg_t cam[2], char *why,
                          size_t whylen)
{
  vs_rig_t rig;
  double fx[2];
  if (rig_of(&rig, fx, cam, why, whylen) != 0) return -1;
  for (int k = 0; k < NKINDS; k++) {
    int rc = vs_skill_set_rig(sk->vs[k], &rig);
    if (rc != 0) {   /* rig_of checked what libvs checks: restore the old one everywhere */
      for (int j = 0; j < k; j++) vs_skill_set_rig(sk->vs[j], &sk->rig);
      snprintf(why, whylen, "libvs refused the cameras: %s", vs_strerror(rc));
      return -1;
    }
  }
  sk->rig = rig;
  sk->fx[0] = fx[0];
  sk->fx[1] = fx[1];
  sk->have_prev = false;
  return 0;
}

dmn_skill_t *dmn_skill_create(const he_camera_cfg_t cam[2], double k3, double k4, double z_max,
                              char *why, size_t whylen)
{
  dmn_skill_t *sk = calloc(1, sizeof *sk);
  if (!sk) {
    snprintf(why, whylen, "out of memory for the skill runner");
    return NULL;
  }
  if (rig_of(&sk->rig, sk->fx, cam, why, whylen) != 0) {
    free(sk);
    return NULL;
  }
  vs_skill_params_default(&sk->prm);
  sk->prm.k3 = k3;
  sk->prm.k4 = k4;
  if (z_max > 0) sk->prm.z_max = z_max;
  for (int k = 0; k < NKINDS; k++) {
    int err = 0;
    sk->vs[k] = vs_skill_create((vs_skill_kind_t)k, &sk->rig, &sk->prm, &err);
    if (!sk->vs[k]) {
      snprintf(why, whylen, "libvs skill %d: %s", k, vs_strerror(err));
      dmn_skill_destroy(sk);
      return NULL;
    }
  }
  sk->kind = -1;
  return sk;
}

void dmn_skill_destroy(dmn_skill_t *sk)
{
  if (!sk) return;
  for (int k = 0; k < NKINDS; k++) vs_skill_destroy(sk->vs[k]);
  free(sk);
}

/* Adds "NAME@camK" to the list of missing role features (once). */
static void note_missing(char *list, size_t n, const char *name, int cam)
{
  char item[DMN_NAME_MAX + 8];
  snprintf(item, sizeof item, "%s@cam%d", name, cam);
  size_t len = strlen(list), il = strlen(item);
  for (const char *p = strstr(list, item); p; p = strstr(p + 1, item))
    if ((p == list || p[-1] == ' ') && (p[il] == ' ' || p[il] == '\0')) return;
  if (len + il + 2 > n) return;
  snprintf(list + len, n - len, "%s%s", len ? " " : "", item);
}

/* A point observation: converted where the tracker sees it, lost[] where it does not (a
 * feature missing from the frame is lost in both cameras). */
/* Whether camera c sees f; if not, marks it lost and notes it in missing. */
static bool seen_in(const dmn_feature_t *f, int c, unsigned char lost[2], const char *name,
                    char *missing)
{
  if (dmn_feature_seen(f, c)) return true;
  lost[c] = 1;
  note_missing(missing, sizeof ((dmn_skill_out_t *)0)->missing, name, c);
  return false;
}

/* The feature `name` of `kind` in unit focal where camera c sees it: out[c] is a point's x[c]
 * (2) or a line's l[c] (3), lost[c] where it is not seen. *fp is the feature, NULL when the
 * frame lacks it; a feature of another kind is a bad request. */
static int feature_obs(const dmn_feature_t **fp, double *const out[2], unsigned char lost[2],
                       int kind, const dmn_skill_t *sk, const dmn_features_t *fs,
                       const char *name, char *missing, char *why, size_t whylen)
{
  const dmn_feature_t *f = *fp = dmn_features_find(fs, name);
  bool point = kind == HANDEYE_FEATURE_T_KIND_POINT;
  if (f && f->kind != kind) {
    snprintf(why, whylen, "feature '%s' is not a %s", name, point ? "point" : "line");
    return FT(BAD_REQUEST);
  }
  for (int c = 0; c < 2; c++) {
    if (!seen_in(f, c, lost, name, missing)) continue;
    const vs_camera_t *cam = &sk->rig.cam[c];
    int rc = point ? vs_camera_pixel_to_point(out[c], cam, f->u_px[c], f->v_px[c])
                   : vs_camera_pixel_line_to_line(out[c], cam, f->u_px[c], f->v_px[c],
                                                  f->nx[c], f->ny[c], f->d_px[c]);
    if (rc != 0) {
      snprintf(why, whylen, "feature '%s' camera %d: %s", name, c, vs_strerror(rc));
      return rc == VS_E_NONFINITE ? FT(NONFINITE) : FT(BAD_REQUEST);
    }
  }
  return 0;
}

static int point_obs(vs_point_obs_t *o, const dmn_skill_t *sk, const dmn_features_t *fs,
                     const char *name, char *missing, char *why, size_t whylen)
{
  const dmn_feature_t *f;
  return feature_obs(&f, (double *const[2]){o->x[0], o->x[1]}, o->lost,
                     HANDEYE_FEATURE_T_KIND_POINT, sk, fs, name, missing, why, whylen);
}

/* A line observation and the images of a point on it: the named point if given, else the
 * image intersection with the other line (other may be NULL), else the line's own reference
 * point projected onto it. */
static int line_obs(vs_line_obs_t *o, vs_point_obs_t *pt, const dmn_skill_t *sk,
                    const dmn_features_t *fs, const char *name, const char *ptname,
                    const vs_line_obs_t *other, char *missing, char *why, size_t whylen)
{
  const dmn_feature_t *f;
  int rc = feature_obs(&f, (double *const[2]){o->l[0], o->l[1]}, o->lost,
                       HANDEYE_FEATURE_T_KIND_LINE, sk, fs, name, missing, why, whylen);
  if (rc != 0) return rc;
  if (!pt) return 0;
  if (ptname && ptname[0]) return point_obs(pt, sk, fs, ptname, missing, why, whylen);
  for (int c = 0; c < 2; c++) {
    pt->lost[c] = o->lost[c] || (other && other->lost[c]);
    if (o->lost[c]) continue;
    if (other && !other->lost[c] && vs_line_intersect(pt->x[c], o->l[c], other->l[c]) == 0)
      continue;
    double p[2];
    rc = vs_camera_pixel_to_point(p, &sk->rig.cam[c], f->u_px[c], f->v_px[c]);
    if (rc == 0) rc = vs_line_foot(pt->x[c], o->l[c], p);
    if (rc != 0) {
      snprintf(why, whylen, "feature '%s' camera %d reference point: %s", name, c,
               vs_strerror(rc));
      return FT(BAD_REQUEST);
    }
  }
  return 0;
}

/* The observations of the running skill; missing (size of dmn_skill_out_t.missing) lists
 * the role features not seen, per camera. */
static int gather(vs_obs_t *obs, const dmn_skill_t *sk, const dmn_features_t *fs, char *missing,
                  char *why, size_t whylen)
{
  int rc = 0;
  char *ms = missing;
  memset(obs, 0, sizeof *obs);
  missing[0] = '\0';
  switch (sk->kind) {
  case VS_SKILL_POSITION:
    if ((rc = point_obs(&obs->target[0], sk, fs, sk->p, ms, why, whylen))) return rc;
    return point_obs(&obs->tool, sk, fs, sk->s, ms, why, whylen);
  case VS_SKILL_HOLD:
    return point_obs(&obs->tool, sk, fs, sk->s, ms, why, whylen);
  case VS_SKILL_POSE:
  case VS_SKILL_GAMMA:
    if ((rc = point_obs(&obs->target[0], sk, fs, sk->p, ms, why, whylen))) return rc;
    if ((rc = point_obs(&obs->target[1], sk, fs, sk->s, ms, why, whylen))) return rc;
    if ((rc = point_obs(&obs->target[2], sk, fs, sk->t, ms, why, whylen))) return rc;
    if ((rc = line_obs(&obs->line[0], NULL, sk, fs, sk->l, NULL, NULL, ms, why, whylen)))
      return rc;
    if ((rc = line_obs(&obs->line[1], NULL, sk, fs, sk->m, NULL, NULL, ms, why, whylen)))
      return rc;
    if ((rc = line_obs(&obs->line[0], &obs->line_pt[0], sk, fs, sk->l, sk->lpt, &obs->line[1],
                       ms, why, whylen)))
      return rc;
    return line_obs(&obs->line[1], &obs->line_pt[1], sk, fs, sk->m, sk->mpt, &obs->line[0], ms,
                    why, whylen);
  case VS_SKILL_ALIGN:
  case VS_SKILL_ALIGN_POINT:
    if ((rc = point_obs(&obs->target[0], sk, fs, sk->p, ms, why, whylen))) return rc;
    if ((rc = point_obs(&obs->target[1], sk, fs, sk->s, ms, why, whylen))) return rc;
    if ((rc = line_obs(&obs->line[0], &obs->line_pt[0], sk, fs, sk->l, sk->lpt, NULL, ms, why,
                       whylen)))
      return rc;
    if (sk->kind == VS_SKILL_ALIGN_POINT)
      return point_obs(&obs->tool, sk, fs, sk->x, ms, why, whylen);
    return 0;
  default:
    snprintf(why, whylen, "no skill running");
    return FT(BAD_REQUEST);
  }
}

/* Camera of each error row (for the pixel size of the error). */
static int row_camera(const dmn_skill_t *sk, int row)
{
  if (sk->kind == VS_SKILL_POSITION || sk->kind == VS_SKILL_HOLD) return row < 2 ? 0 : 1;
  if (sk->kind == VS_SKILL_ALIGN_POINT && row == 4) return sk->prm.xcam;
  return row & 1;
}

static const char *names_pt[VS_NPT] = {"", "", "", "", "", ""};

/* The part of e the regulator can act on, J J+ e (vs_error_split): convergence is judged on it,
 * the rest is the stereo residual. With rows missing, or J singular, the raw error is judged. */
static void consistent_error(double ec[VS_MAX_ROWS], const dmn_skill_t *sk,
                             const vs_skill_out_t *vo, const double *J)
{
  vs_error_split_t sp;
  memcpy(ec, vo->e, sizeof(double) * (size_t)vo->rows);
  if (vo->rows_valid != (1u << vo->rows) - 1) return;   /* not judged for convergence */
  if (vs_error_split(&sp, (vs_skill_kind_t)sk->kind, J, vo->e, vo->rows) == 0)
    memcpy(ec, sp.e_c, sizeof(double) * (size_t)vo->rows);
}

static void fill_out(dmn_skill_out_t *out, const dmn_skill_t *sk, const vs_skill_out_t *vo,
                     const double *J)
{
  out->nerror = vo->rows > DMN_MAX_ERROR ? DMN_MAX_ERROR : vo->rows;
  out->rows = vo->rows;
  out->kind = sk->kind;
  memcpy(out->J, J, sizeof(double) * 6 * (size_t)out->nerror);
  out->rows_valid = vo->rows_valid;
  out->degraded = vo->rows_valid != (1u << vo->rows) - 1;
  double ec[VS_MAX_ROWS];
  consistent_error(ec, sk, vo, J);
  double px = 0, rpx = 0;
  for (int i = 0; i < out->nerror; i++) {
    out->error[i] = vo->e[i];
    double e = fabs(ec[i]) * sk->fx[row_camera(sk, i)];
    double r = fabs(vo->e[i] - ec[i]) * sk->fx[row_camera(sk, i)];
    if (e > px) px = e;
    if (r > rpx) rpx = r;
  }
  out->residual_px = rpx;
  out->error_norm = vo->e_norm;
  out->error_px = px;
  out->cond_j = vo->cond > 1e300 ? 1e300 : vo->cond;
  out->sigma_min = vo->sigma_min;
  memcpy(out->v_mmps, vo->twist.u, sizeof out->v_mmps);
  memcpy(out->w_radps, vo->twist.w, sizeof out->w_radps);
  memcpy(out->a_mm, vo->twist.a, sizeof out->a_mm);
  /* estimated points and lines, with the feature names they belong to */
  const char *slot_name[VS_NPT] = {names_pt[0], names_pt[1], names_pt[2], names_pt[3],
                                   names_pt[4], names_pt[5]};
  slot_name[VS_PT_TARGET0] = sk->p;
  slot_name[VS_PT_TARGET1] = sk->s;
  slot_name[VS_PT_TARGET2] = sk->t;
  slot_name[VS_PT_TOOL] = sk->kind == VS_SKILL_ALIGN_POINT ? sk->x : sk->s;
  slot_name[VS_PT_LINE0] = sk->lpt[0] ? sk->lpt : sk->l;
  slot_name[VS_PT_LINE1] = sk->mpt[0] ? sk->mpt : sk->m;
  out->npoints = 0;
  for (int k = 0; k < VS_NPT && out->npoints < DMN_MAX_POINTS; k++) {
    if (!(vo->pt_valid & (1u << k))) continue;
    out->point_names[out->npoints] = slot_name[k];
    memcpy(out->points_mm[out->npoints], vo->pt[k], sizeof out->points_mm[0]);
    out->npoints++;
  }
  out->nlines = 0;
  const char *line_name[2] = {sk->l, sk->m};
  for (int k = 0; k < 2; k++) {
    if (!(vo->dir_valid & (1u << k))) continue;
    out->line_names[out->nlines] = line_name[k];
    memcpy(out->line_dirs[out->nlines], vo->dir[k], sizeof out->line_dirs[0]);
    out->nlines++;
  }
}

static int16_t check_conditioning(const dmn_skill_t *sk, const vs_skill_out_t *vo, char *why,
                                  size_t whylen)
{
  if (vo->sigma_min <= sk->sigma_min) {
    snprintf(why, whylen, "J is singular (sigma_min %.3g <= %.3g)", vo->sigma_min, sk->sigma_min);
    return FT(SINGULAR);
  }
  if (vo->cond > sk->cond_max) {
    snprintf(why, whylen, "cond(J) %.3g is above the bound %.3g", vo->cond, sk->cond_max);
    return FT(ILL_CONDITIONED);
  }
  return FT(NONE);
}

int dmn_skill_start(dmn_skill_t *sk, const dmn_step_t *st, const dmn_features_t *fs,
                    double k1, double k2, double kd, double lost_gain, double dt_s,
                    double cond_max, double sigma_min, char *why, size_t whylen)
{
  int kind = kind_of(st->skill);
  if (kind < 0) {
    snprintf(why, whylen, "unknown skill %d", st->skill);
    return FT(BAD_REQUEST);
  }
  sk->kind = kind;
  sk->dt_s = dt_s;
  sk->cond_max = cond_max;
  sk->sigma_min = sigma_min;
  snprintf(sk->p, sizeof sk->p, "%s", st->role[DMN_ROLE_P]);
  snprintf(sk->s, sizeof sk->s, "%s", st->role[DMN_ROLE_S]);
  snprintf(sk->t, sizeof sk->t, "%s", st->role[DMN_ROLE_T]);
  snprintf(sk->x, sizeof sk->x, "%s", st->role[DMN_ROLE_X]);
  dmn_role_split(st->role[DMN_ROLE_L], sk->l, sk->lpt);
  dmn_role_split(st->role[DMN_ROLE_M], sk->m, sk->mpt);

  vs_skill_params_t prm = sk->prm;
  prm.k1 = k1;
  prm.k2 = k2;
  prm.kd = kd;
  prm.lost_gain = lost_gain;
  if (sk->sched[2] > 0) {   /* the schedule's slope per px -> per unit-focal unit */
    prm.k1 = sk->sched[0];
    prm.k1_inf = sk->sched[1];
    prm.k1_slope = sk->sched[2] * 0.5 * (sk->fx[0] + sk->fx[1]);
  }
  sk->jrows = 0;
  /* the daemon clamps speed and acceleration itself; libvs's own clamp is kept wide so
   * that its anti-windup sees the same saturation */
  prm.v_max = 1e4;
  prm.w_max = 1e2;
  prm.cond_max = cond_max > 1 ? cond_max : 1.000001;
  int rc = vs_skill_set_params(sk->vs[kind], &prm);
  if (rc != 0) {
    snprintf(why, whylen, "gains refused by libvs: %s", vs_strerror(rc));
    return FT(BAD_REQUEST);
  }
  sk->run = prm;
  vs_skill_reset(sk->vs[kind]);

  vs_obs_t obs;
  char missing[sizeof ((dmn_skill_out_t *)0)->missing];
  int f = gather(&obs, sk, fs, missing, why, whylen);
  if (f) return f;
  if (missing[0]) {
    snprintf(why, whylen, "not seen in both cameras: %s", missing);
    return FT(LOST_FEATURE);
  }
  /* a trial cycle checks that the configuration is not singular at the start */
  vs_skill_out_t vo;
  rc = vs_skill_step(&vo, NULL, sk->vs[kind], &obs, NULL, dt_s);
  vs_skill_reset(sk->vs[kind]);
  if (rc != 0) {
    snprintf(why, whylen, "at start: %s (cond(J) %.3g)", vs_strerror(rc), vo.cond);
    return fault_of(rc, vo.sigma_min, sigma_min);
  }
  int16_t c = check_conditioning(sk, &vo, why, whylen);
  if (c) return c;
  memset(&sk->prev, 0, sizeof sk->prev);
  sk->have_prev = false;
  return 0;
}

/* Delay compensation: the twist of the regulator on the error predicted after the motion dq
 * (about the W origin) instead of the measured one (vs_skill_predict about the twist's centre). */
static void compensate(dmn_skill_out_t *out, const dmn_skill_t *sk, const vs_skill_out_t *vo,
                       const double *J, const double dq_W0[6])
{
  const double *a = vo->twist.a, *dw = dq_W0 + 3;
  double dq[6] = {dq_W0[0] + dw[1] * a[2] - dw[2] * a[1], dq_W0[1] + dw[2] * a[0] - dw[0] * a[2],
                  dq_W0[2] + dw[0] * a[1] - dw[1] * a[0], dw[0], dw[1], dw[2]};
  double e_pred[VS_MAX_ROWS], du[3], dwc[3];
  if (vs_skill_predict(e_pred, du, dwc, (vs_skill_kind_t)sk->kind, &sk->run, J, vo->e, vo->rows,
                       vo->rows_valid, dq) != 0)
    return;   /* the regulator inverted these rows this cycle: only a non-finite dq gets here */
  double px = 0;
  for (int i = 0; i < out->nerror; i++) {
    double e = fabs(e_pred[i]) * sk->fx[row_camera(sk, i)];
    if (e > px) px = e;
  }
  out->predicted_px = px;
  out->compensated = true;
  for (int k = 0; k < 3; k++) {
    out->v_mmps[k] += du[k];
    out->w_radps[k] += dwc[k];
  }
}

void dmn_skill_cycle(dmn_skill_t *sk, const dmn_features_t *fs, const double last_v_mmps[3],
                     const double last_w_radps[3], const double dq_W0_opt[6], double cond_max,
                     double sigma_min, dmn_skill_out_t *out)
{
  sk->cond_max = cond_max;
  sk->sigma_min = sigma_min;
  memset(out, 0, sizeof *out);
  if (sk->kind < 0) {
    out->fault = FT(BAD_REQUEST);
    snprintf(out->why, sizeof out->why, "no skill running");
    return;
  }
  vs_obs_t obs;
  int16_t f = (int16_t)gather(&obs, sk, fs, out->missing, out->why, sizeof out->why);
  if (f) {
    out->fault = f;
    return;
  }
  char missing[sizeof out->missing];
  memcpy(missing, out->missing, sizeof missing);
  /* feed-forward of what was really commanded (after the daemon's clamps) */
  vs_twist_t prev = sk->prev;
  memcpy(prev.u, last_v_mmps, sizeof prev.u);
  memcpy(prev.w, last_w_radps, sizeof prev.w);
  vs_skill_out_t vo;
  double J[VS_MAX_ROWS * 6] = {0};
  int rc = vs_skill_step(&vo, J, sk->vs[sk->kind], &obs, sk->have_prev ? &prev : NULL,
                         sk->dt_s);
  fill_out(out, sk, &vo, J);
  memcpy(out->missing, missing, sizeof out->missing);
  if (rc != 0) {
    out->fault = fault_of(rc, vo.sigma_min, sk->sigma_min);
    if (rc == VS_E_UNOBSERVED)
      snprintf(out->why, sizeof out->why, "no error row observed: %.130s", missing);
    else
      snprintf(out->why, sizeof out->why, "%s (cond(J) %.3g)", vs_strerror(rc), vo.cond);
    memset(out->v_mmps, 0, sizeof out->v_mmps);
    memset(out->w_radps, 0, sizeof out->w_radps);
    return;
  }
  out->fault = check_conditioning(sk, &vo, out->why, sizeof out->why);
  if (out->fault) {
    memset(out->v_mmps, 0, sizeof out->v_mmps);
    memset(out->w_radps, 0, sizeof out->w_radps);
    return;
  }
  if (dq_W0_opt) compensate(out, sk, &vo, J, dq_W0_opt);
  sk->prev = vo.twist;
  sk->have_prev = true;
  memcpy(sk->J, J, sizeof sk->J);
  sk->jrows = vo.rows;
  sk->jvalid = vo.rows_valid;
}

void dmn_skill_set_schedule(dmn_skill_t *sk, const double k1_adaptive[3])
{
  memcpy(sk->sched, k1_adaptive, sizeof sk->sched);
}

int dmn_skill_null_project(const dmn_skill_t *sk, const double q2[6], double q[6])
{
  memset(q, 0, 6 * sizeof *q);
  if (sk->kind < 0 || sk->jrows <= 0) return -1;
  return vs_null_project(q, sk->J, sk->jrows, sk->jvalid, q2) == 0 ? 0 : -1;
}

void dmn_skill_reset_integrator(dmn_skill_t *sk)
{
  if (sk->kind >= 0) vs_skill_reset_integrator(sk->vs[sk->kind]);
}

int dmn_skill_approach(dmn_skill_t *sk, const dmn_features_t *fs, double t_mm[3],
                       double r_rad[3], double a_mm[3], char *why, size_t whylen)
{
  if (sk->kind != VS_SKILL_POSE) {
    snprintf(why, whylen, "approach is only for the pose skill");
    return FT(BAD_REQUEST);
  }
  vs_obs_t obs;
  char missing[sizeof ((dmn_skill_out_t *)0)->missing];
  int f = gather(&obs, sk, fs, missing, why, whylen);
  if (f) return f;
  double P[3], S[3], T[3], Ld[3], Md[3], Lv[3], Mv[3];
  double *pts[5] = {P, S, T, Ld, Md};
  const vs_point_obs_t *po[5] = {&obs.target[0], &obs.target[1], &obs.target[2],
                                 &obs.line_pt[0], &obs.line_pt[1]};
  for (int i = 0; i < 5; i++) {
    int rc = vs_point_triangulate(pts[i], NULL, &sk->rig, po[i]);
    if (rc != 0) {
      snprintf(why, whylen, "approach: triangulation: %s", vs_strerror(rc));
      return fault_of(rc, 0, 0);
    }
  }
  int rc = vs_line_dir_estimate(Lv, &sk->rig, &obs.line[0], Ld);
  if (rc == 0) rc = vs_line_dir_estimate(Mv, &sk->rig, &obs.line[1], Md);
  if (rc != 0) {
    snprintf(why, whylen, "approach: line direction: %s", vs_strerror(rc));
    return fault_of(rc, 0, 0);
  }
  vs_station_t cand[VS_STATION_MAX];
  int n = 0;
  rc = vs_station_solve(cand, &n, P, S, T, Ld, Lv, Md, Mv);
  if (rc != 0 || n < 1) {
    snprintf(why, whylen, "approach: %s", rc ? vs_strerror(rc) : "no candidate");
    return FT(SINGULAR);
  }
  /* the smallest rotation (candidates come sorted by angle) as a rotation vector about Ld */
  const double *R = cand[0].Rm;
  double tr = R[0] + R[4] + R[8];
  double ang = acos(fmax(-1.0, fmin(1.0, (tr - 1) / 2)));
  double ax[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};
  double s = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
  for (int k = 0; k < 3; k++) {
    r_rad[k] = s > 1e-12 ? ax[k] / s * ang : 0.0;
    t_mm[k] = cand[0].t[k];
    a_mm[k] = Ld[k];
  }
  return 0;
}
