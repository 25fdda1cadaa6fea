#include "tc_scene.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/camera_cfg.h"

const char *const TC_POINT_NAME[TC_NPOINT] = {"tool.bl", "tool.br", "tool.tr", "tool.tl"};
/* config/scene.ini [object.tool]: front-face centre (1.5, 0, -47) in the tool frame, normal +x,
 * width 90 along y, height 94 along z; corners bl, br, tr, tl */
const double TC_X_T[TC_NPOINT][3] = {{1.5, -45, -94}, {1.5, 45, -94}, {1.5, 45, 0}, {1.5, -45, 0}};
/* docs/plant_sim.md: home TCP (348.5, 120, 278), tool frame = W's axes */
const vs_calib_pose_t TC_HOME = {{348.5, 120, 278}, {1, 0, 0, 0}};

int tc_rig_load(vs_rig_t *rig, int size[2][2], const char *kind) {
  const char *root = getenv("HANDEYE_ROOT");
  char path[1024], err[256];
  snprintf(path, sizeof path, "%s/config/cameras.ini", root ? root : ".");
  for (int i = 0; i < 2; i++) {
    he_camera_cfg_t cfg;
    double c[3], R[9];
    if (he_camera_cfg_load(&cfg, path, kind, i, NULL, 0, err, sizeof err) ||
        he_camera_cfg_pose(&cfg, c, R)) {
      fprintf(stderr, "tc_rig_load: %s\n", err);
      return -1;
    }
    if (vs_camera_init(&rig->cam[i], cfg.fx_px, cfg.fy_px, cfg.cx_px, cfg.cy_px, cfg.k1, cfg.k2,
                       cfg.p1, cfg.p2, c, R))
      return -1;
    size[i][0] = cfg.width;
    size[i][1] = cfg.height;
  }
  return 0;
}

void tc_cam_perturb(vs_camera_t *c, const double dc[3], const double rot[3], double f) {
  double B[9], R[9];
  tl_rotvec(B, rot);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double s = 0;
      for (int k = 0; k < 3; k++) s += c->R[3 * i + k] * B[3 * j + k];
      R[3 * i + j] = s;  /* rows = axes turned by B: R B^T */
    }
  memcpy(c->R, R, sizeof R);
  for (int i = 0; i < 3; i++) c->c[i] += dc[i];
  c->fx *= f;
  c->fy *= f;
}

void tc_quat_to_R(double R[9], const double q[4]) {
  double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
  R[0] = 1 - 2 * (y * y + z * z); R[1] = 2 * (x * y - w * z);     R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z);     R[4] = 1 - 2 * (x * x + z * z); R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y);     R[7] = 2 * (y * z + w * x);     R[8] = 1 - 2 * (x * x + y * y);
}

void tc_R_to_quat(double q[4], const double R[9]) {
  /* Shepperd: the largest of w, x, y, z first */
  double t = R[0] + R[4] + R[8], d[4] = {t, R[0] - R[4] - R[8], R[4] - R[0] - R[8], R[8] - R[0] - R[4]};
  int k = 0;
  for (int i = 1; i < 4; i++)
    if (d[i] > d[k]) k = i;
  double s = sqrt(1 + d[k]) * 2;
  if (k == 0) { q[0] = s / 4; q[1] = (R[7] - R[5]) / s; q[2] = (R[2] - R[6]) / s; q[3] = (R[3] - R[1]) / s; }
  if (k == 1) { q[0] = (R[7] - R[5]) / s; q[1] = s / 4; q[2] = (R[1] + R[3]) / s; q[3] = (R[2] + R[6]) / s; }
  if (k == 2) { q[0] = (R[2] - R[6]) / s; q[1] = (R[1] + R[3]) / s; q[2] = s / 4; q[3] = (R[5] + R[7]) / s; }
  if (k == 3) { q[0] = (R[3] - R[1]) / s; q[1] = (R[2] + R[6]) / s; q[2] = (R[5] + R[7]) / s; q[3] = s / 4; }
  if (q[0] < 0)
    for (int i = 0; i < 4; i++) q[i] = -q[i];
}

void tc_world(double P[3], const vs_calib_pose_t *pose, const double X[3]) {
  double R[9];
  tc_quat_to_R(R, pose->q);
  tl_matvec(P, R, X);
  for (int i = 0; i < 3; i++) P[i] += pose->p_mm[i];
}

int tc_pixel(double *u, double *v, const vs_camera_t *cam, const double P[3]) {
  double p[2];
  int rc = vs_project_point(p, NULL, cam, P);
  return rc ? rc : vs_camera_point_to_pixel(u, v, cam, p);
}

int tc_observe(vs_calib_obs_t *obs, int max, const vs_rig_t *rig, const int size[2][2],
               const vs_calib_pose_t *poses, int npose, const double X[][3], int npoint,
               double sigma, tl_rng_t *rng) {
  int n = 0;
  for (int k = 0; k < npose; k++)
    for (int j = 0; j < npoint; j++)
      for (int i = 0; i < 2; i++) {
        double P[3], u, v;
        tc_world(P, &poses[k], X[j]);
        if (tc_pixel(&u, &v, &rig->cam[i], P)) continue;
        u += sigma * tl_gauss(rng);
        v += sigma * tl_gauss(rng);
        if (u < 0 || v < 0 || u > size[i][0] - 1 || v > size[i][1] - 1 || n >= max) continue;
        obs[n++] = (vs_calib_obs_t){k, j, i, u, v};
      }
  return n;
}

void tc_cam_error(double *dc_mm, double *rot_deg, double *focal_pct, const vs_camera_t *a,
                  const vs_camera_t *truth) {
  double d[3], tr = 0;
  for (int i = 0; i < 3; i++) d[i] = a->c[i] - truth->c[i];
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < 3; k++) tr += a->R[3 * i + k] * truth->R[3 * i + k];  /* trace(R Rt^T) */
  double cth = (tr - 1) / 2;
  *dc_mm = tl_norm(d);
  *rot_deg = acos(cth > 1 ? 1 : cth < -1 ? -1 : cth) * 180 / M_PI;
  *focal_pct = 100 * (a->fx - truth->fx) / truth->fx;
}

void tc_rel_rotvec(double r[3], const double Ra[9], const double Rb[9]) {
  double M[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double s = 0;
      for (int k = 0; k < 3; k++) s += Rb[3 * i + k] * Ra[3 * j + k];
      M[3 * i + j] = s;
    }
  double q[4];
  tc_R_to_quat(q, M);
  double sn = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]), th = 2 * atan2(sn, q[0]);
  for (int i = 0; i < 3; i++) r[i] = sn > 1e-15 ? q[1 + i] / sn * th : 0;
}

int tc_path_frames(vs_calib_pose_t *out, int max, const vs_calib_pose_t *start,
                   const vs_calib_pose_t *poses, int n, double v, double w, double hz) {
  int m = 0;
  const vs_calib_pose_t *a = start;
  for (int k = 0; k <= n; k++) {
    const vs_calib_pose_t *b = k < n ? &poses[k] : start;
    double Ra[9], Rb[9], r[3], d[3];
    tc_quat_to_R(Ra, a->q);
    tc_quat_to_R(Rb, b->q);
    tc_rel_rotvec(r, Ra, Rb);
    for (int i = 0; i < 3; i++) d[i] = b->p_mm[i] - a->p_mm[i];
    double T = fmax(tl_norm(d) / v, tl_norm(r) / w);
    int steps = (int)ceil(T * hz);
    for (int s = 1; s <= steps && m < max; s++) {
      double t = (double)s / steps, rt[3] = {r[0] * t, r[1] * t, r[2] * t}, B[9], R[9];
      tl_rotvec(B, rt);
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
          double sum = 0;
          for (int q = 0; q < 3; q++) sum += B[3 * i + q] * Ra[3 * q + j];
          R[3 * i + j] = sum;
        }
      for (int i = 0; i < 3; i++) out[m].p_mm[i] = a->p_mm[i] + t * d[i];
      tc_R_to_quat(out[m].q, R);
      m++;
    }
    a = b;
  }
  return m;
}
