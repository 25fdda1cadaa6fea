#include "dmn_scene.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "he/camera_cfg.h"
#include "he/geom.h"

static void matvec(const double R[9], const double x[3], double y[3])
{
  for (int i = 0; i < 3; i++) y[i] = R[3 * i] * x[0] + R[3 * i + 1] * x[1] + R[3 * i + 2] * x[2];
}

int sc_rig_load(vs_rig_t *rig, const char *path, double shift_mm, double rot_deg)
{
  char err[512];
  for (int i = 0; i < 2; i++) {
    he_camera_cfg_t cfg;
    double c[3], R[9];
    if (he_camera_cfg_load(&cfg, path, "nominal", i, NULL, 0, err, sizeof err) != 0 ||
        he_camera_cfg_pose(&cfg, c, R) != 0) {
      fprintf(stderr, "sc_rig_load: %s\n", err);
      return -1;
    }
    if (i == 1 && (shift_mm != 0 || rot_deg != 0)) {
      double d = shift_mm / sqrt(3.0);
      c[0] += d; c[1] += d; c[2] -= d;
      /* camera rotated about the vertical: R_new = R Rz^T (rows are camera axes in W) */
      double r[3] = {0, 0, rot_deg * M_PI / 180.0};
      he_camera_turn(R, R, r);
    }
    if (vs_camera_init(&rig->cam[i], cfg.fx_px, cfg.fy_px, cfg.cx_px, cfg.cy_px, cfg.k1, cfg.k2,
                       cfg.p1, cfg.p2, c, R) != 0)
      return -1;
  }
  return 0;
}

static int add(sc_scene_t *s, const char *name, int8_t kind, bool tool, int a, int b)
{
  if (s->nf == SC_MAX_FEATURES) return -1;
  sc_feature_t *f = &s->f[s->nf++];
  snprintf(f->name, sizeof f->name, "%s", name);
  f->kind = kind;
  f->tool = tool;
  f->a = a;
  f->b = b;
  f->status = HANDEYE_FEATURE_T_STATUS_OK;
  return s->nf - 1;
}

int sc_add_point(sc_scene_t *s, const char *name, bool tool, int idx)
{
  return add(s, name, HANDEYE_FEATURE_T_KIND_POINT, tool, idx, idx);
}

int sc_add_setpoint(sc_scene_t *s, const char *name, bool tool, int a, int b, double d1, double d2)
{
  int i = add(s, name, HANDEYE_FEATURE_T_KIND_POINT, tool, a, b);
  if (i < 0) return -1;
  s->f[i].setpoint = true;
  s->f[i].d1 = d1;
  s->f[i].d2 = d2;
  return i;
}

int sc_set_setpoint(sc_scene_t *s, const char *name, double d1, double d2, const char *sender,
                    int64_t seq)
{
  for (int i = 0; i < s->nf; i++)
    if (s->f[i].setpoint && !strcmp(s->f[i].name, name)) {
      s->f[i].d1 = d1;
      s->f[i].d2 = d2;
      snprintf(s->f[i].cmd_sender, sizeof s->f[i].cmd_sender, "%s", sender ? sender : "");
      s->f[i].cmd_seq = seq;
      return 0;
    }
  return -1;
}

int sc_find(const sc_scene_t *s, const char *name)
{
  for (int i = 0; i < s->nf; i++)
    if (!strcmp(s->f[i].name, name)) return i;
  return -1;
}

int sc_add_line(sc_scene_t *s, const char *name, bool tool, int a, int b)
{
  return add(s, name, HANDEYE_FEATURE_T_KIND_LINE, tool, a, b);
}

static int pixel(const vs_camera_t *cam, const double X[3], double *u, double *v)
{
  double p[2];
  if (vs_project_point(p, NULL, cam, X) != 0) return -1;
  return vs_camera_point_to_pixel(u, v, cam, p) == 0 ? 0 : -1;
}

int sc_features(sc_scene_t *s, handeye_features_t *m, int64_t utime, int64_t seq)
{
  memset(m, 0, sizeof *m);
  m->utime = utime;
  m->seq = seq;
  m->nfeatures = s->nf;
  m->features = s->msgf;
  for (int i = 0; i < s->nf; i++) {
    const sc_feature_t *f = &s->f[i];
    handeye_feature_t *o = &s->msgf[i];
    memset(o, 0, sizeof *o);
    s->names[i] = (char *)f->name;
    o->name = s->names[i];
    o->cmd_sender = (char *)f->cmd_sender;
    o->cmd_seq = f->cmd_sender[0] ? f->cmd_seq : 0;
    o->kind = f->kind;
    const double (*pts)[3] = f->tool ? (const double (*)[3])s->tool : (const double (*)[3])s->target;
    for (int c = 0; c < 2; c++) {
      o->status[c] = f->lost_cam[c] ? HANDEYE_FEATURE_T_STATUS_LOST : f->status;
      o->sigma_px[c] = 0.05;
      double ua, va;
      if (pixel(&s->rig.cam[c], pts[f->a], &ua, &va) != 0) return -1;
      o->u_px[c] = ua;
      o->v_px[c] = va;
      if (f->setpoint) {
        double ub, vb;
        if (pixel(&s->rig.cam[c], pts[f->b], &ub, &vb) != 0) return -1;
        double du = ub - ua, dv = vb - va;
        o->u_px[c] = ua + f->d2 * du + f->d1 * -dv;
        o->v_px[c] = va + f->d2 * dv + f->d1 * du;
        continue;
      }
      if (f->kind == HANDEYE_FEATURE_T_KIND_LINE) {
        double ub, vb;
        if (pixel(&s->rig.cam[c], pts[f->b], &ub, &vb) != 0) return -1;
        double th = atan2(vb - va, ub - ua);    /* direction a -> b in the image */
        o->nx[c] = cos(th + M_PI / 2);
        o->ny[c] = sin(th + M_PI / 2);
        o->d_px[c] = o->nx[c] * ua + o->ny[c] * va;
      }
    }
  }
  return 0;
}

void sc_tool_move(sc_scene_t *s, const double r[3], const double c_in[3], const double t[3])
{
  const double c[3] = {c_in[0], c_in[1], c_in[2]};   /* c_in may be one of the tool points */
  double R[9], Rt[9];
  he_so3_exp(R, r);
  if (!s->R_set) {
    memset(s->R_tool, 0, sizeof s->R_tool);
    s->R_tool[0] = s->R_tool[4] = s->R_tool[8] = 1;
    s->R_set = true;
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      Rt[i * 3 + j] = R[i * 3] * s->R_tool[j] + R[i * 3 + 1] * s->R_tool[3 + j] +
                      R[i * 3 + 2] * s->R_tool[6 + j];
  memcpy(s->R_tool, Rt, sizeof Rt);
  for (int i = 0; i < s->ntool; i++) {
    double d[3] = {s->tool[i][0] - c[0], s->tool[i][1] - c[1], s->tool[i][2] - c[2]}, y[3];
    matvec(R, d, y);
    for (int k = 0; k < 3; k++) s->tool[i][k] = c[k] + y[k] + t[k];
  }
}

void sc_robot_step(sc_scene_t *s, const double v[3], const double w[3], const double a[3],
                   double dt)
{
  double r[3] = {w[0] * dt, w[1] * dt, w[2] * dt};
  double t[3] = {v[0] * dt, v[1] * dt, v[2] * dt};
  sc_tool_move(s, r, a, t);
  if (s->w_drift[0] == 0 && s->w_drift[1] == 0 && s->w_drift[2] == 0) return;
  double rd[3], zero[3] = {0, 0, 0};
  for (int k = 0; k < 3; k++) rd[k] = s->w_drift[k] * dt;
  sc_tool_move(s, rd, s->tool[0], zero);
}

void sc_delay_init(sc_delay_t *dl, int d)
{
  memset(dl, 0, sizeof *dl);
  dl->d = d < 0 ? 0 : d > SC_DELAY_MAX ? SC_DELAY_MAX : d;
}

void sc_delay_step(sc_scene_t *s, sc_delay_t *dl, const handeye_twist_t *tw, double dt)
{
  int slot = dl->n % (SC_DELAY_MAX + 1);
  memset(dl->v[slot], 0, sizeof dl->v[slot]);
  memset(dl->w[slot], 0, sizeof dl->w[slot]);
  memset(dl->a[slot], 0, sizeof dl->a[slot]);
  if (tw) {
    memcpy(dl->v[slot], tw->v_mmps, sizeof dl->v[slot]);
    memcpy(dl->w[slot], tw->w_radps, sizeof dl->w[slot]);
    memcpy(dl->a[slot], tw->a_mm, sizeof dl->a[slot]);
  }
  dl->n++;
  if (dl->n <= dl->d) return;   /* nothing commanded d cycles ago yet */
  int old = (dl->n - 1 - dl->d) % (SC_DELAY_MAX + 1);
  sc_robot_step(s, dl->v[old], dl->w[old], dl->a[old], dt);
}

int sc_position_lab(sc_scene_t *s, const char *cameras_path, double shift_mm, double rot_deg,
                    const double tool[3], const double target[3])
{
  memset(s, 0, sizeof *s);
  int rc = sc_rig_load(&s->rig, cameras_path, shift_mm, rot_deg);
  s->ntool = s->ntarget = 1;
  memcpy(s->tool[0], tool, sizeof s->tool[0]);
  memcpy(s->target[0], target, sizeof s->target[0]);
  sc_add_point(s, "tool.bl", true, 0);
  sc_add_point(s, "target.tr", false, 0);
  return rc;
}

void sc_pose_request(handeye_skill_request_t *q)
{
  q->skill = HANDEYE_SKILL_REQUEST_T_SKILL_POSE;
  q->p = "target.p";
  q->s = "target.s";
  q->t = "target.t";
  q->l = "tool.l";
  q->m = "tool.m";
}

void sc_arm_state(const sc_scene_t *s, handeye_arm_state_t *m, int64_t utime, int64_t seq,
                  bool move_done, int64_t last_twist_utime)
{
  memset(m, 0, sizeof *m);
  m->utime = utime;
  m->seq = seq;
  m->njoints = 0;
  memcpy(m->tool_p_mm, s->tool[0], sizeof m->tool_p_mm);
  m->tool_q[0] = 1;
  if (s->R_set) he_R_to_quat(m->tool_q, s->R_tool);
  m->mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
  m->state = HANDEYE_ARM_STATE_T_STATE_MOVING;
  m->move_done = move_done;
  m->last_twist_utime = last_twist_utime;
}

double sc_dist(const double a[3], const double b[3])
{
  return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
              (a[2] - b[2]) * (a[2] - b[2]));
}

double sc_point_line_dist(const double X[3], const double A[3], const double B[3])
{
  double d[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]};
  double x[3] = {X[0] - A[0], X[1] - A[1], X[2] - A[2]};
  double c[3] = {x[1] * d[2] - x[2] * d[1], x[2] * d[0] - x[0] * d[2], x[0] * d[1] - x[1] * d[0]};
  return sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) / sc_dist(A, B);
}

double sc_angle_deg(const double A[3], const double B[3], const double C[3], const double D[3])
{
  double u[3] = {B[0] - A[0], B[1] - A[1], B[2] - A[2]};
  double v[3] = {D[0] - C[0], D[1] - C[1], D[2] - C[2]};
  double dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  double cr[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  double ang = atan2(sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]), fabs(dot));
  return ang * 180.0 / M_PI;
}

int sc_pose_lab(sc_scene_t *s, const double r[3], const double t[3], const char *tool_point)
{
  static const double L[3] = {0, 0.6, 0.8}, M[3] = {0, -0.8, 0.6}, A[3] = {350, -20, 160};
  s->ntool = 3;
  s->ntarget = 3;
  for (int k = 0; k < 3; k++) {
    s->tool[0][k] = A[k];
    s->tool[1][k] = A[k] + 60 * L[k];
    s->tool[2][k] = A[k] + 60 * M[k];
    s->target[0][k] = A[k] + 15 * L[k];
    s->target[1][k] = A[k] + 45 * L[k];
    s->target[2][k] = A[k] + 30 * M[k];
  }
  sc_tool_move(s, r, A, t);
  if (sc_add_line(s, "tool.l", true, 0, 1) < 0 || sc_add_line(s, "tool.m", true, 0, 2) < 0 ||
      sc_add_point(s, tool_point, true, 0) < 0 || sc_add_point(s, "target.p", false, 0) < 0 ||
      sc_add_point(s, "target.s", false, 1) < 0 || sc_add_point(s, "target.t", false, 2) < 0)
    return -1;
  return 0;
}
