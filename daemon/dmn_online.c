#include "dmn_online.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "he/geom.h"
#include "he/log.h"

#define DEG (M_PI / 180.0)

static double now_us(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec / 1e3;
}

static int camera_of(vs_camera_t *out, const he_camera_cfg_t *c)
{
  double cc[3], R[9];
  if (he_camera_cfg_pose(c, cc, R) != 0) return -1;
  return vs_camera_init(out, c->fx_px, c->fy_px, c->cx_px, c->cy_px, c->k1, c->k2, c->p1, c->p2,
                        cc, R) == 0 ? 0 : -1;
}

static int parse_names(dmn_online_t *o, char *why, size_t whylen)
{
  char buf[sizeof o->cfg.points];
  snprintf(buf, sizeof buf, "%s", o->cfg.points);
  int n = 0;
  for (char *save = NULL, *t = strtok_r(buf, " \t,", &save); t; t = strtok_r(NULL, " \t,", &save)) {
    if (n == DMN_ONLINE_POINTS || strlen(t) >= DMN_ONLINE_NAME_MAX) {
      n = -1;
      break;
    }
    snprintf(o->names[n++], DMN_ONLINE_NAME_MAX, "%s", t);
  }
  if (n != DMN_ONLINE_POINTS) {
    snprintf(why, whylen, "[online] points: '%s' is not %d feature names", o->cfg.points,
             DMN_ONLINE_POINTS);
    return -1;
  }
  return 0;
}

static void cam_reset(dmn_online_cam_t *c, const vs_camera_t *file)
{
  memset(c, 0, sizeof *c);
  c->in_use = c->file = c->prev = *file;
  c->rms_px = -1;
}

int dmn_online_set_file(dmn_online_t *o, const he_camera_cfg_t cam[2], char *why, size_t whylen)
{
  vs_camera_t v[2];
  for (int i = 0; i < 2; i++)
    if (camera_of(&v[i], &cam[i]) != 0) {
      snprintf(why, whylen, "online: camera %d: degenerate or invalid camera", i);
      return -1;
    }
  for (int i = 0; i < 2; i++) {
    o->base[i] = cam[i];
    cam_reset(&o->cam[i], &v[i]);
  }
  o->changed = false;
  return 0;
}

int dmn_online_init(dmn_online_t *o, const dmn_online_cfg_t *cfg, const he_camera_cfg_t cam[2],
                    char *why, size_t whylen)
{
  memset(o, 0, sizeof *o);
  o->cfg = *cfg;
  if (parse_names(o, why, whylen) != 0) return -1;
  return dmn_online_set_file(o, cam, why, whylen);
}

/* ---- inputs ------------------------------------------------------------------------------ */

void dmn_online_on_arm(dmn_online_t *o, const handeye_arm_state_t *m)
{
  if (!o->cfg.enabled) return;
  if (o->arm_n > 0) {
    int last = (o->arm_next + DMN_ONLINE_ARM_HISTORY - 1) % DMN_ONLINE_ARM_HISTORY;
    if (m->utime <= o->arm[last].utime) o->arm_n = 0;   /* time went back: a restart */
  }
  dmn_online_pose_t *p = &o->arm[o->arm_next];
  p->utime = m->utime;
  memcpy(p->p_mm, m->tool_p_mm, sizeof p->p_mm);
  memcpy(p->q, m->tool_q, sizeof p->q);
  o->arm_next = (o->arm_next + 1) % DMN_ONLINE_ARM_HISTORY;
  if (o->arm_n < DMN_ONLINE_ARM_HISTORY) o->arm_n++;
}

static int point_index(const dmn_online_t *o, const char *name)
{
  for (int j = 0; j < DMN_ONLINE_POINTS; j++)
    if (!strcmp(o->names[j], name)) return j;
  return -1;
}

void dmn_online_on_features(dmn_online_t *o, const handeye_features_t *m)
{
  if (!o->cfg.enabled) return;
  if (o->pend_n == DMN_ONLINE_PENDING) {   /* the oldest never got a pose: dropped */
    memmove(&o->pend[0], &o->pend[1], (DMN_ONLINE_PENDING - 1) * sizeof o->pend[0]);
    o->pend_n--;
    o->frames_unposed++;
  }
  dmn_online_pending_t *f = &o->pend[o->pend_n];
  memset(f, 0, sizeof *f);
  f->utime = m->utime;
  for (int k = 0; k < m->nfeatures; k++) {
    const handeye_feature_t *x = &m->features[k];
    int j = x->kind == HANDEYE_FEATURE_T_KIND_POINT ? point_index(o, x->name) : -1;
    for (int i = 0; i < 2 && j >= 0; i++) {
      if (x->status[i] != HANDEYE_FEATURE_T_STATUS_OK) continue;
      f->point[i][f->n[i]] = j;
      f->uv[i][f->n[i]][0] = x->u_px[i];
      f->uv[i][f->n[i]][1] = x->v_px[i];
      f->n[i]++;
    }
  }
  if (f->n[0] + f->n[1] > 0) o->pend_n++;
}

/* R = Exp(s Log(Rb Ra^T)) Ra: the rotation a fraction s of the way from Ra to Rb along the
 * geodesic (row-major; R may not alias the inputs). */
static void rot_between(double R[9], const double Ra[9], const double Rb[9], double s)
{
  double D[9], w[3];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      D[3 * r + c] = Rb[3 * r] * Ra[3 * c] + Rb[3 * r + 1] * Ra[3 * c + 1] + Rb[3 * r + 2] * Ra[3 * c + 2];
  he_so3_log(w, D);
  for (int k = 0; k < 3; k++) w[k] *= s;
  he_so3_exp(D, w);
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++)
      R[3 * r + c] = D[3 * r] * Ra[c] + D[3 * r + 1] * Ra[3 + c] + D[3 * r + 2] * Ra[6 + c];
}

/* The tool pose at utime, interpolated between the ARM_STATEs around it (the rotation along
 * the shorter arc). Returns 1 found, 0 not yet (no ARM_STATE after it), -1 never (before the
 * history, or a gap above max_gap_ms). */
static int pose_at(const dmn_online_t *o, int64_t utime, double p[3], double q[4])
{
  int64_t gap = (int64_t)(o->cfg.max_gap_ms * 1e3);
  const dmn_online_pose_t *a = NULL, *b = NULL;
  for (int k = 0; k < o->arm_n; k++) {
    const dmn_online_pose_t *x =
        &o->arm[(o->arm_next + DMN_ONLINE_ARM_HISTORY - o->arm_n + k) % DMN_ONLINE_ARM_HISTORY];
    if (x->utime <= utime) a = x;
    else if (!b) b = x;
  }
  if (!b && a && a->utime == utime) {
    memcpy(p, a->p_mm, sizeof a->p_mm);
    memcpy(q, a->q, sizeof a->q);
    return 1;
  }
  if (!b) return 0;
  if (!a || b->utime - a->utime > gap) return -1;
  double s = (double)(utime - a->utime) / (double)(b->utime - a->utime);
  double Ra[9], Rb[9], R[9];
  he_quat_to_R(Ra, a->q);
  he_quat_to_R(Rb, b->q);
  rot_between(R, Ra, Rb, s);
  for (int k = 0; k < 3; k++) p[k] = a->p_mm[k] + s * (b->p_mm[k] - a->p_mm[k]);
  he_R_to_quat(q, R);
  return 1;
}

/* ---- windows ----------------------------------------------------------------------------- */

static double frame_sq(const vs_camera_t *cam, const dmn_online_frame_t *f)
{
  double rms;
  if (vs_calib_online_rms(&rms, NULL, cam, f->o, f->n) != 0) return 1e12;
  return rms * rms * f->n;
}

static const dmn_online_frame_t *win_last(const dmn_online_window_t *w)
{
  return w->n ? &w->f[(w->next + DMN_ONLINE_WINDOW - 1) % DMN_ONLINE_WINDOW] : NULL;
}

static bool moved_enough(const dmn_online_cfg_t *cfg, const dmn_online_frame_t *last,
                         const dmn_online_frame_t *f)
{
  if (!last) return true;
  double d = 0, Ra[9], Rb[9];
  for (int k = 0; k < 3; k++) d += (f->p_mm[k] - last->p_mm[k]) * (f->p_mm[k] - last->p_mm[k]);
  he_quat_to_R(Ra, last->q);
  he_quat_to_R(Rb, f->q);
  return sqrt(d) >= cfg->min_move_mm || he_so3_angle(Ra, Rb) >= 0.01;
}

/* After a switch: the frame scored under the new and the previous camera; after check_frames
 * the switch is kept or rolled back. */
static void check_switch(dmn_online_t *o, int i, const dmn_online_frame_t *f)
{
  dmn_online_cam_t *c = &o->cam[i];
  c->check_sq_new += frame_sq(&c->in_use, f);
  c->check_sq_old += frame_sq(&c->prev, f);
  c->check_pts += f->n;
  if (++c->check_n < o->cfg.check_frames) return;
  c->checking = false;
  double rn = sqrt(c->check_sq_new / c->check_pts), ro = sqrt(c->check_sq_old / c->check_pts);
  if (rn <= ro + o->cfg.rollback_px) return;
  c->in_use = c->prev;
  c->rollbacks++;
  c->win.n = c->win.next = 0;    /* its frames chose the wrong camera: start again */
  o->changed = true;
  snprintf(o->event, sizeof o->event, "camera %d: switch rolled back (RMS %.2f px on %d new "
           "frames, %.2f px before it)", i, rn, c->check_n, ro);
  he_warn("online calibration: %s", o->event);
}

static void window_add(dmn_online_t *o, int i, dmn_online_frame_t *f)
{
  dmn_online_cam_t *c = &o->cam[i];
  dmn_online_window_t *w = &c->win;
  if (c->checking) check_switch(o, i, f);   /* may roll back: then the window is empty */
  f->rms_in_use_px = sqrt(frame_sq(&c->in_use, f) / f->n);
  const dmn_online_frame_t *last = win_last(w);
  if (last && f->rms_in_use_px > last->rms_in_use_px + o->cfg.jump_px) {
    w->n = w->next = 0;          /* the camera moved: the old frames no longer hold */
    c->windows++;
    he_info("online calibration: camera %d: frame RMS jumped from %.2f to %.2f px: new window",
            i, last->rms_in_use_px, f->rms_in_use_px);
  } else if (!moved_enough(&o->cfg, last, f)) {
    return;
  }
  w->f[w->next] = *f;
  w->next = (w->next + 1) % DMN_ONLINE_WINDOW;
  if (w->n < o->cfg.window_frames) w->n++;
}

/* The pending frames whose pose is known go to the windows. */
static void frames_resolve(dmn_online_t *o)
{
  int k = 0;
  while (k < o->pend_n) {
    const dmn_online_pending_t *pf = &o->pend[k];
    double p[3], q[4], R[9];
    int r = pose_at(o, pf->utime, p, q);
    if (r == 0) break;             /* the arm has not reported past it yet */
    k++;
    if (r < 0) {
      o->frames_unposed++;
      continue;
    }
    o->frames++;
    he_quat_to_R(R, q);
    for (int i = 0; i < 2; i++) {
      dmn_online_frame_t f = {.n = pf->n[i]};
      if (f.n < 1) continue;
      memcpy(f.p_mm, p, sizeof p);
      memcpy(f.q, q, sizeof f.q);
      for (int m = 0; m < f.n; m++) {
        const double *X = &o->cfg.offsets_mm[3 * pf->point[i][m]];
        for (int a = 0; a < 3; a++)
          f.o[m].P_W_mm[a] = p[a] + R[3 * a] * X[0] + R[3 * a + 1] * X[1] + R[3 * a + 2] * X[2];
        f.o[m].u_px = pf->uv[i][m][0];
        f.o[m].v_px = pf->uv[i][m][1];
      }
      window_add(o, i, &f);
    }
  }
  memmove(&o->pend[0], &o->pend[k], (size_t)(o->pend_n - k) * sizeof o->pend[0]);
  o->pend_n -= k;
}

/* ---- the solve and the switch ------------------------------------------------------------ */

static int window_obs(const dmn_online_window_t *w, int nmax, vs_calib_online_obs_t *obs)
{
  int n = 0;
  for (int k = 0; k < w->n; k++) {
    const dmn_online_frame_t *f = &w->f[(w->next + DMN_ONLINE_WINDOW - w->n + k) % DMN_ONLINE_WINDOW];
    for (int m = 0; m < f->n && n < nmax; m++) obs[n++] = f->o[m];
  }
  return n;
}

void dmn_online_distance(const vs_camera_t *a, const vs_camera_t *b, double *d_mm, double *r_rad)
{
  double d = 0;
  for (int k = 0; k < 3; k++) d += (a->c[k] - b->c[k]) * (a->c[k] - b->c[k]);
  *d_mm = sqrt(d);
  *r_rad = he_so3_angle(a->R, b->R);
}

/* The camera a fraction s of the way from cur to cand (the centre on the line, the rotation on
 * the geodesic), s the largest in [0, 1] that moves it at most max_mm and turns it at most
 * max_rad: one fraction for both, since the data couple them (a camera moved across its axis
 * and turned to match sees nearly the same image; moving without the turn would not). */
static void bounded_step(vs_camera_t *out, const vs_camera_t *cur, const vs_camera_t *cand,
                         double max_mm, double max_rad)
{
  double d, r;
  dmn_online_distance(cur, cand, &d, &r);
  double st = d > max_mm ? max_mm / d : 1.0;
  if (r > max_rad && max_rad / r < st) st = max_rad / r;
  *out = *cur;
  for (int k = 0; k < 3; k++) out->c[k] = cur->c[k] + st * (cand->c[k] - cur->c[k]);
  rot_between(out->R, cur->R, cand->R, st);
}

static void switch_to(dmn_online_t *o, int i, const vs_camera_t *next, const char *why)
{
  dmn_online_cam_t *c = &o->cam[i];
  c->prev = c->in_use;
  c->in_use = *next;
  c->checking = true;
  c->check_n = c->check_pts = 0;
  c->check_sq_new = c->check_sq_old = 0;
  c->updates++;
  o->changed = true;
  double d, r, fd, fr;
  dmn_online_distance(&c->prev, next, &d, &r);
  dmn_online_distance(&c->file, next, &fd, &fr);
  snprintf(o->event, sizeof o->event, "camera %d: switch %lld, moved %.2f mm %.3f deg (%s); "
           "%.1f mm %.2f deg from the file", i, (long long)c->updates, d, r / DEG, why, fd,
           fr / DEG);
  he_info("online calibration: %s", o->event);
}

/* Solves camera i's window; switches (bounded) to the solution when it is better. */
static void solve_camera(dmn_online_t *o, int i)
{
  vs_calib_online_obs_t *obs = o->obs;
  dmn_online_cam_t *c = &o->cam[i];
  int n = window_obs(&c->win, VS_CALIB_ONLINE_MAX_OBS, obs);
  if (n < 3) c->rms_px = -1;
  double t0 = now_us();
  vs_calib_online_result_t res;
  vs_calib_online_options_t opt = {.huber_px = o->cfg.huber_px, .max_iter = o->cfg.max_iter};
  bool ok = n >= 3 && vs_calib_online_rms(&c->rms_px, &c->cond, &c->in_use, obs, n) == 0 &&
            vs_calib_online_solve(&res, &c->in_use, obs, n, &opt) == 0;
  c->solve_us = now_us() - t0;
  if (!ok || c->checking || c->win.n < o->cfg.min_frames) return;
  if (!(res.cond <= o->cfg.cond_max && res.cond <= 1.1 * c->cond)) return;
  if (!(res.rms_px <= c->rms_px - o->cfg.min_drop_px)) return;
  vs_camera_t next;
  bounded_step(&next, &c->in_use, &res.cam, o->cfg.max_step_mm, o->cfg.max_step_deg * DEG);
  char why[96];
  snprintf(why, sizeof why, "window RMS %.2f -> %.2f px, cond %.0f, %d frames", c->rms_px,
           res.rms_px, res.cond, c->win.n);
  switch_to(o, i, &next, why);
}

bool dmn_online_step(dmn_online_t *o)
{
  if (!o->cfg.enabled) return false;
  frames_resolve(o);
  solve_camera(o, o->turn);
  o->turn = 1 - o->turn;
  return o->changed;
}

int dmn_online_force(dmn_online_t *o, int i, const vs_camera_t *cam)
{
  if (i < 0 || i > 1 || !cam) return -1;
  vs_camera_t v;
  if (vs_camera_init(&v, cam->fx, cam->fy, cam->cx, cam->cy, cam->k1, cam->k2, cam->p1, cam->p2,
                     cam->c, cam->R) != 0)
    return -1;
  switch_to(o, i, &v, "forced");
  return 0;
}

void dmn_online_take(dmn_online_t *o, he_camera_cfg_t cam[2])
{
  for (int i = 0; i < 2; i++) {
    const vs_camera_t *v = &o->cam[i].in_use;
    cam[i] = o->base[i];
    for (int k = 0; k < 3; k++) {
      cam[i].c_mm[k] = v->c[k];
      cam[i].look_at_mm[k] = v->c[k] + 1000.0 * v->R[6 + k];
      cam[i].up[k] = -v->R[3 + k];
      cam[i].bump_mm[k] = cam[i].bump_rot_deg[k] = 0;
    }
  }
  o->changed = false;
}

void dmn_online_message(const dmn_online_t *o, int64_t utime, int64_t seq,
                        handeye_calibration_t *m)
{
  memset(m, 0, sizeof *m);
  m->utime = utime;
  m->seq = seq;
  m->online = o->cfg.enabled;
  for (int i = 0; i < 2; i++) {
    const dmn_online_cam_t *c = &o->cam[i];
    const vs_camera_t *v = &c->in_use;
    m->width[i] = o->base[i].width;
    m->height[i] = o->base[i].height;
    m->fx_px[i] = v->fx;
    m->fy_px[i] = v->fy;
    m->cx_px[i] = v->cx;
    m->cy_px[i] = v->cy;
    m->dist[i][0] = v->k1;
    m->dist[i][1] = v->k2;
    m->dist[i][2] = v->p1;
    m->dist[i][3] = v->p2;
    memcpy(m->c_mm[i], v->c, sizeof v->c);
    memcpy(m->R[i], v->R, sizeof v->R);
    double d, r;
    dmn_online_distance(&c->file, v, &d, &r);
    m->drift_mm[i] = d;
    m->drift_deg[i] = r / DEG;
    m->rms_px[i] = c->rms_px;
    m->cond[i] = c->cond;
    m->window[i] = c->win.n;
    m->updates[i] = c->updates;
    m->rollbacks[i] = c->rollbacks;
    m->solve_us[i] = c->solve_us;
  }
  m->event = (char *)o->event;
}
