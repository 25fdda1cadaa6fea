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
  he_camera_turn(c->R, c->R, rot);
  for (int i = 0; i < 3; i++) c->c[i] += dc[i];
  c->fx *= f;
  c->fy *= f;
}

void tc_world(double P[3], const vs_calib_pose_t *pose, const double X[3]) {
  double R[9];
  he_quat_to_R(R, pose->q);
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
  double d[3];
  for (int i = 0; i < 3; i++) d[i] = a->c[i] - truth->c[i];
  *dc_mm = tl_norm(d);
  *rot_deg = he_so3_angle(a->R, truth->R) * 180 / M_PI;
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
  he_so3_log(r, M);
}

int tc_path_frames(vs_calib_pose_t *out, int max, const vs_calib_pose_t *start,
                   const vs_calib_pose_t *poses, int n, double v, double w, double hz) {
  int m = 0;
  const vs_calib_pose_t *a = start;
  for (int k = 0; k <= n; k++) {
    const vs_calib_pose_t *b = k < n ? &poses[k] : start;
    double Ra[9], Rb[9], r[3], d[3];
    he_quat_to_R(Ra, a->q);
    he_quat_to_R(Rb, b->q);
    tc_rel_rotvec(r, Ra, Rb);
    for (int i = 0; i < 3; i++) d[i] = b->p_mm[i] - a->p_mm[i];
    double T = fmax(tl_norm(d) / v, tl_norm(r) / w);
    int steps = (int)ceil(T * hz);
    for (int s = 1; s <= steps && m < max; s++) {
      double t = (double)s / steps, rt[3] = {r[0] * t, r[1] * t, r[2] * t}, B[9], R[9];
      he_so3_exp(B, rt);
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
          double sum = 0;
          for (int q = 0; q < 3; q++) sum += B[3 * i + q] * Ra[3 * q + j];
          R[3 * i + j] = sum;
        }
      for (int i = 0; i < 3; i++) out[m].p_mm[i] = a->p_mm[i] + t * d[i];
      he_R_to_quat(out[m].q, R);
      m++;
    }
    a = b;
  }
  return m;
}

vs_calib_problem_t tc_problem(const vs_rig_t *start, const vs_calib_pose_t *poses, int np,
                              const vs_calib_obs_t *obs, int no)
{
  vs_calib_problem_t p;
  memset(&p, 0, sizeof p);
  p.rig = *start;
  p.npose = np;
  p.pose = poses;
  p.npoint = TC_NPOINT;
  p.X_T_mm = &TC_X_T[0][0];
  p.point_name = TC_POINT_NAME;
  p.nobs = no;
  p.obs = obs;
  return p;
}
