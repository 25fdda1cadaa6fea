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

/* One face to paint: a scene object (box < 0) or face f (axis f / 2, side f % 2) of box. */
typedef struct {
  int obj, box, face;
  double depth;
} draw_t;

#define MAX_DRAW (SIM_MAX_OBJECTS + 6 * SIM_MAX_BOXES)

static int by_depth_desc(const void *a, const void *b)
{
  double da = ((const draw_t *)a)->depth, db = ((const draw_t *)b)->depth;
  return da < db ? 1 : (da > db ? -1 : 0);
}

/* The scene's faces seen from the front. Returns the count added at order[n]. */
static int scene_faces(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                       draw_t *order)
{
  int n = 0;
  for (int i = 0; i < scene->nobj; i++) {
    sim_tf_t T;
    sim_scene_object_pose(scene, i, T_WT, &T);
    double normal[3] = {T.R[0], T.R[3], T.R[6]}, to_cam[3];
    sim_v3_sub(cam->c, T.p, to_cam);
    if (sim_v3_dot(normal, to_cam) <= 0) continue;   /* seen from behind */
    order[n] = (draw_t){.obj = i, .box = -1, .face = 0, .depth = sim_v3_norm(to_cam)};
    n++;
  }
  return n;
}

/* Face f of box b: its outward normal and centre in W. */
static void box_face(const sim_box_t *b, int f, double normal[3], double centre[3])
{
  int a = f / 2;
  double side = f % 2 ? -1 : 1;
  for (int d = 0; d < 3; d++) {
    normal[d] = side * b->T.R[3 * d + a];
    centre[d] = b->T.p[d] + normal[d] * b->half_mm[a];
  }
}

/* The boxes' faces seen from the front (back faces culled). Returns the count. */
static int box_faces(const sim_camera_t *cam, const sim_box_t *box, int nbox, draw_t *order)
{
  int n = 0;
  for (int i = 0; i < nbox; i++)
    for (int f = 0; f < 6; f++) {
      double normal[3], centre[3], to_cam[3];
      box_face(&box[i], f, normal, centre);
      sim_v3_sub(cam->c, centre, to_cam);
      if (sim_v3_dot(normal, to_cam) <= 0) continue;
      order[n] = (draw_t){.obj = -1, .box = i, .face = f, .depth = sim_v3_norm(to_cam)};
      n++;
    }
  return n;
}

/* Face f's corners in order around it. */
static void box_face_corners(const sim_box_t *b, int f, double c[4][3])
{
  double normal[3], centre[3];
  box_face(b, f, normal, centre);
  int a = f / 2, u = (a + 1) % 3, v = (a + 2) % 3;
  static const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
  for (int k = 0; k < 4; k++)
    for (int d = 0; d < 3; d++)
      c[k][d] = centre[d] + su[k] * b->half_mm[u] * b->T.R[3 * d + u] +
                sv[k] * b->half_mm[v] * b->T.R[3 * d + v];
}

static double box_face_grey(const sim_box_t *b, int f)
{
  static const double shade[6] = {0.85, 0.85, 0.7, 0.7, 1.0, 0.6};   /* +x -x +y -y +z -z */
  return b->grey * shade[f];
}

/* A quadrilateral's outline in pixels, each side cut in sub pieces (distortion bends them).
 * Returns the vertex count, or -1 if a vertex does not project. */
static int project_quad(const sim_camera_t *cam, const double c[4][3], int sub, double *xy)
{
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

/* Paints face k of the order; a face that does not project is left out. */
static int paint_face(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                      const sim_box_t *box, const draw_t *d, const sim_render_params_t *rp, int sub,
                      float *work)
{
  int W = cam->cfg.width, H = cam->cfg.height;
  double c[4][3], grey, xy[2 * 4 * 64];
  if (d->box < 0) {
    sim_scene_corners(scene, d->obj, T_WT, c);
    grey = scene->obj[d->obj].grey;
  } else {
    box_face_corners(&box[d->box], d->face, c);
    grey = box_face_grey(&box[d->box], d->face);
  }
  int nv = project_quad(cam, (const double(*)[3])c, sub, xy);
  if (nv < 0) return 0;
  double g = scene->background + rp->contrast * (grey - scene->background);
  return hr_f32_polygon(work, W, H, W, xy, nv, g);
}

int sim_camera_render_boxes(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                            const sim_box_t *box, int nbox, const sim_render_params_t *rp,
                            float *work, uint8_t *img, uint64_t *rng)
{
  if (nbox < 0 || nbox > SIM_MAX_BOXES || (nbox > 0 && !box)) return HR_EINVAL;
  int W = cam->cfg.width, H = cam->cfg.height;
  int rc = hr_f32_fill(work, W, H, W, scene->background);
  if (rc) return rc;
  bool distorted = cam->cfg.k1 != 0 || cam->cfg.k2 != 0 || cam->cfg.p1 != 0 || cam->cfg.p2 != 0;
  int sub = distorted ? (rp->subdiv > 1 ? rp->subdiv : 1) : 1;
  if (sub > 64) sub = 64;
  draw_t order[MAX_DRAW];
  int n = scene_faces(cam, scene, T_WT, order);
  n += box_faces(cam, box, nbox, order + n);
  qsort(order, (size_t)n, sizeof order[0], by_depth_desc);   /* painter's order: farthest first */
  for (int k = 0; k < n; k++)
    if ((rc = paint_face(cam, scene, T_WT, box, &order[k], rp, sub, work))) return rc;
  if (rp->blur_sigma_px > 0 && (rc = hr_f32_blur(work, W, H, W, rp->blur_sigma_px))) return rc;
  paint_occlusions(cam, work, W, H);
  if (rp->noise_sigma > 0 && (rc = hr_f32_noise(work, W, H, W, rp->noise_sigma, rng))) return rc;
  return hr_f32_to_gray8(work, W, H, W, img, W);
}

int sim_camera_render(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                      const sim_render_params_t *rp, float *work, uint8_t *img, uint64_t *rng)
{
  return sim_camera_render_boxes(cam, scene, T_WT, NULL, 0, rp, work, img, rng);
}
