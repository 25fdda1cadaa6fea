/* sim_camera.h — the simulated cameras: true pinhole + distortion model (config/cameras.ini
 * [true.cameraN], the model documented there), their current (possibly moved) poses, and the
 * image renderer (hrender's exact-coverage polygons, then blur, noise, occlusions).
 *
 * Projection: libvs's camera model (vs_project_point, vs_camera_point_to_pixel): P' = R (P - c)
 * (eq. 1), x = P'x/P'z, y = P'y/P'z, OpenCV distortion (k1, k2, p1, p2), u = fx x + cx,
 * v = fy y + cy; pixel origin at the centre of the top-left pixel. */
#ifndef SIM_CAMERA_H
#define SIM_CAMERA_H
#include <stdbool.h>
#include <stdint.h>

#include "he/camera_cfg.h"
#include "sim_scene.h"
#include "vs.h"

#define SIM_MAX_OCCLUSIONS 8
#define SIM_MAX_BOXES 16

/* A solid box drawn in the images (a block, a finger, the palm): T maps the box's centre frame
 * (axes along its edges) to W, half its edge lengths along x, y, z (mm), and its grey. Each face
 * seen from the front is painted with grey times a shade of its axis (+z 1, -z 0.6, +-x 0.85,
 * +-y 0.7), so that the edges between faces show. */
typedef struct {
  sim_tf_t T;
  double half_mm[3];
  double grey;
} sim_box_t;

typedef struct {
  int x, y, w, h;              /* px */
  double grey;
} sim_occlusion_t;

typedef struct {
  he_camera_cfg_t cfg;         /* intrinsics and configured pose */
  double c0[3], R0[9];         /* configured true pose (after the bump) */
  double c[3], R[9];           /* current pose: c in W (mm), R world -> camera, row-major */
  vs_camera_t vs;              /* the same camera as libvs's model (the one camera model) */
  int nocc;
  sim_occlusion_t occ[SIM_MAX_OCCLUSIONS];
} sim_camera_t;

typedef struct {
  double noise_sigma;          /* Gaussian noise, grey levels */
  double blur_sigma_px;        /* Gaussian blur, px (0 = none) */
  double contrast;             /* object grey = background + contrast * (grey - background) */
  int subdiv;                  /* edge subdivisions when the lens has distortion */
} sim_render_params_t;

/* Loads camera index of path ([true.cameraN]); overrides as he_camera_cfg_load. 0 or -1 + err. */
int sim_camera_load(sim_camera_t *cam, const char *path, int index, const char *const *overrides,
                    int noverrides, char *err, size_t errlen);
/* Projects the point X (W, mm). Returns 0 and the pixel uv, or -1 if X is not in front. */
int sim_camera_project(const sim_camera_t *cam, const double X[3], double uv[2]);
/* Moves the camera by dp (W, mm) and turns it by drot (rotation vector, W, rad, about its centre). */
void sim_camera_move(sim_camera_t *cam, const double dp[3], const double drot[3]);
void sim_camera_reset(sim_camera_t *cam);
/* Rebuilds cam->vs from the intrinsics and the current c, R. Returns 0 or a VS_E_* code. */
int sim_camera_sync(sim_camera_t *cam);

/* Renders the scene with the tool at T_WT into img (width x height bytes, stride = width).
 * work: float scratch of width * height. rng: the noise stream. Returns 0, or a negative hrender
 * code. */
int sim_camera_render(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                      const sim_render_params_t *rp, float *work, uint8_t *img, uint64_t *rng);
/* The same with nbox solid boxes (at most SIM_MAX_BOXES; more is HR_EINVAL): their faces seen
 * from the front and the scene's faces painted together, farthest first (the distance from the
 * camera to the face's centre). nbox 0 renders exactly as sim_camera_render. */
int sim_camera_render_boxes(const sim_camera_t *cam, const sim_scene_t *scene, const sim_tf_t *T_WT,
                            const sim_box_t *box, int nbox, const sim_render_params_t *rp,
                            float *work, uint8_t *img, uint64_t *rng);
#endif
