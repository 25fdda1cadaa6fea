#include "sim_camera.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hr/render.h"

int sim_camera_load(sim_camera_t *cam, const char *path, int index, const char *const *overrides,
                    int noverrides, char *err, size_t errlen)
{
  memset(cam, 0, sizeof *cam);
  if (he_camera_cfg_load(&cam->cfg, path, "true", index, overrides, noverrides, err, errlen) != 0)
    return -1;
  if (he_camera_cfg_pose(&cam->cfg, cam->c0, cam->R0) != 0) {
    snprintf(err, errlen, "%s: [true.camera%d]: degenerate pose (look_at = c_mm, or the axis is along up)",
             path, index);
    return -1;
  }
  sim_camera_reset(cam);
  if (sim_camera_sync(cam) != 0) {
    snprintf(err, errlen, "%s: [true.camera%d]: the camera model rejects these parameters", path, index);
    return -1;
  }
  return 0;
}

int sim_camera_sync(sim_camera_t *cam)
{
  const he_camera_cfg_t *k = &cam->cfg;
  int rc = vs_camera_init(&cam->vs, k->fx_px, k->fy_px, k->cx_px, k->cy_px, k->k1, k->k2, k->p1, k->p2,
                          cam->c, cam->R);
  if (rc == 0) memcpy(cam->R, cam->vs.R, sizeof cam->R);
  return rc;
}

void sim_camera_reset(sim_camera_t *cam)
{
  memcpy(cam->c, cam->c0, sizeof cam->c);
  memcpy(cam->R, cam->R0, sizeof cam->R);
  sim_camera_sync(cam);
}

void sim_camera_move(sim_camera_t *cam, const double dp[3], const double drot[3])
{
  /* the camera's axes turn by drot about its centre, as the config's bump */
  he_camera_turn(cam->R, cam->R, drot);
  sim_v3_add(cam->c, dp, cam->c);
  sim_camera_sync(cam);
}

int sim_camera_project(const sim_camera_t *cam, const double X[3], double uv[2])
{
  double p[2];
  if (vs_project_point(p, NULL, &cam->vs, X) != 0) return -1;
  if (vs_camera_point_to_pixel(&uv[0], &uv[1], &cam->vs, p) != 0) return -1;
  return 0;
}

typedef struct {
  int obj;
  double depth;
} draw_t;

static int by_depth_desc(const void *a, const void *b)
{
  double da = ((const draw_t *)a)->depth, db = ((const draw_t *)b)->depth;
  return da < db ? 1 : (da > db ? -1 : 0);
}

/* Painter's order: the faces seen from the front, farthest first. Returns the count. */
static int paint_order(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                       draw_t order[SIM_MAX_OBJECTS])
{
  int n = 0;
  for (int i = 0; i < scene->nobj; i++) {
    sim_tf_t T;
    sim_scene_object_pose(scene, i, T_WT, &T);
    double normal[3] = {T.R[0], T.R[3], T.R[6]}, to_cam[3];
    sim_v3_sub(cam->c, T.p, to_cam);
    if (sim_v3_dot(normal, to_cam) <= 0) continue;   /* seen from behind */
    order[n].obj = i;
    order[n].depth = sim_v3_norm(to_cam);
    n++;
  }
  qsort(order, (size_t)n, sizeof order[0], by_depth_desc);
  return n;
}

/* Object i's outline in pixels, each side cut in sub pieces (distortion bends them). Returns
 * the vertex count, or -1 if a vertex does not project. */
static int project_face(const sim_camera_t *cam, const sim_scene_t *scene, int i,
                        const sim_tf_t *T_WT, int sub, double *xy)
{
  double c[4][3];
  sim_scene_corners(scene, i, T_WT, c);
  int nv = 0;
  for (int e = 0; e < 4; e++)
    for (int s = 0; s < sub; s++) {
      double t = (double)s / sub, X[3];
      for (int d = 0; d < 3; d++) X[d] = c[e][d] + t * (c[(e + 1) % 4][d] - c[e][d]);
      if (sim_camera_project(cam, X, xy + 2 * nv) != 0) return -1;
      nv++;
    }
  return nv;
}

static void paint_occlusions(const sim_camera_t *cam, float *work, int W, int H)
{
  for (int k = 0; k < cam->nocc; k++) {
    const sim_occlusion_t *o = &cam->occ[k];
    int x0 = o->x < 0 ? 0 : o->x, y0 = o->y < 0 ? 0 : o->y;
    int x1 = o->x + o->w > W ? W : o->x + o->w, y1 = o->y + o->h > H ? H : o->y + o->h;
    for (int y = y0; y < y1; y++)
      for (int x = x0; x < x1; x++) work[y * W + x] = (float)o->grey;
  }
}

int sim_camera_render(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                      const sim_render_params_t *rp, float *work, uint8_t *img, uint64_t *rng)
{
  int W = cam->cfg.width, H = cam->cfg.height;
  int rc = hr_f32_fill(work, W, H, W, scene->background);
  if (rc) return rc;
  bool distorted = cam->cfg.k1 != 0 || cam->cfg.k2 != 0 || cam->cfg.p1 != 0 || cam->cfg.p2 != 0;
  int sub = distorted ? (rp->subdiv > 1 ? rp->subdiv : 1) : 1;
  if (sub > 64) sub = 64;
  draw_t order[SIM_MAX_OBJECTS];
  int n = paint_order(cam, scene, T_WT, order);
  double xy[2 * 4 * 64];
  for (int k = 0; k < n; k++) {
    int i = order[k].obj;
    int nv = project_face(cam, scene, i, T_WT, sub, xy);
    if (nv < 0) continue;
    double g = scene->background + rp->contrast * (scene->obj[i].grey - scene->background);
    rc = hr_f32_polygon(work, W, H, W, xy, nv, g);
    if (rc) return rc;
  }
  if (rp->blur_sigma_px > 0 && (rc = hr_f32_blur(work, W, H, W, rp->blur_sigma_px))) return rc;
  paint_occlusions(cam, work, W, H);
  if (rp->noise_sigma > 0 && (rc = hr_f32_noise(work, W, H, W, rp->noise_sigma, rng))) return rc;
  return hr_f32_to_gray8(work, W, H, W, img, W);
}
