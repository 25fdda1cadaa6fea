#include "he/camera_cfg.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "he/config.h"

#define O(f) offsetof(he_camera_cfg_t, f)
#define CAM_ENTRIES(S)                                                                        \
  {S, "width", HE_CFG_INT, 16, 8192, NULL, O(width), 0, NULL, "image width, px"},             \
  {S, "height", HE_CFG_INT, 16, 8192, NULL, O(height), 0, NULL, "image height, px"},          \
  {S, "fx_px", HE_CFG_DOUBLE, 1, 1e5, NULL, O(fx_px), 0, NULL, "focal length x, px"},          \
  {S, "fy_px", HE_CFG_DOUBLE, 1, 1e5, NULL, O(fy_px), 0, NULL, "focal length y, px"},          \
  {S, "cx_px", HE_CFG_DOUBLE, -1e4, 1e4, NULL, O(cx_px), 0, NULL, "principal point x, px"},    \
  {S, "cy_px", HE_CFG_DOUBLE, -1e4, 1e4, NULL, O(cy_px), 0, NULL, "principal point y, px"},    \
  {S, "k1", HE_CFG_DOUBLE, -10, 10, "0", O(k1), 0, NULL, "radial distortion"},                \
  {S, "k2", HE_CFG_DOUBLE, -10, 10, "0", O(k2), 0, NULL, "radial distortion"},                \
  {S, "p1", HE_CFG_DOUBLE, -1, 1, "0", O(p1), 0, NULL, "tangential distortion"},              \
  {S, "p2", HE_CFG_DOUBLE, -1, 1, "0", O(p2), 0, NULL, "tangential distortion"},              \
  {S, "c_mm", HE_CFG_VEC, -1e5, 1e5, NULL, O(c_mm), 3, NULL, "camera centre, W, mm"},         \
  {S, "look_at_mm", HE_CFG_VEC, -1e5, 1e5, NULL, O(look_at_mm), 3, NULL, "aim point, W, mm"}, \
  {S, "up", HE_CFG_VEC, -1, 1, "0,0,1", O(up), 3, NULL, "world up direction"}

typedef struct {
  const char *section;
  char why[256];
} skip_t;

/* Sections other than the one asked for are not this caller's business. */
static int skip_other(void *user, const char *section, const char *key, const char *value,
                      int line, char *why, size_t whylen)
{
  (void)user; (void)section; (void)key; (void)value; (void)line; (void)why; (void)whylen;
  return 0;
}

int he_camera_cfg_load(he_camera_cfg_t *out, const char *path, const char *kind, int index,
                       const char *const *overrides, int noverrides, char *err, size_t errlen)
{
  bool is_true = kind && !strcmp(kind, "true");
  if (!kind || (!is_true && strcmp(kind, "nominal")) || index < 0 || index > 1) {
    snprintf(err, errlen, "camera kind must be nominal or true and index 0 or 1");
    return -1;
  }
  char sec[32];
  snprintf(sec, sizeof sec, "%s.camera%d", kind, index);
  he_cfg_entry_t table[] = {
      CAM_ENTRIES(sec),
      {sec, "bump_mm", HE_CFG_VEC, -1e4, 1e4, NULL, O(bump_mm), 3, NULL, "true only: shift, W, mm"},
      {sec, "bump_rot_deg", HE_CFG_VEC, -180, 180, NULL, O(bump_rot_deg), 3, NULL,
       "true only: rotation vector, W, deg"},
  };
  size_t n = sizeof table / sizeof table[0];
  if (!is_true) n -= 2;

  /* keep only the overrides for this section */
  const char *mine[HE_CFG_MAX_OVERRIDES];
  int nmine = he_cfg_overrides_pick(overrides, noverrides, sec, mine, HE_CFG_MAX_OVERRIDES);
  if (nmine < 0) {
    snprintf(err, errlen, "--set: more than %d overrides of [%s]", HE_CFG_MAX_OVERRIDES, sec);
    return -1;
  }

  memset(out, 0, sizeof *out);
  if (he_cfg_load(table, n, out, path, mine, nmine, skip_other, NULL, err, errlen) != 0) return -1;
  return 0;
}
#undef O

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
static void cross3(const double a[3], const double b[3], double o[3])
{
  o[0] = a[1] * b[2] - a[2] * b[1];
  o[1] = a[2] * b[0] - a[0] * b[2];
  o[2] = a[0] * b[1] - a[1] * b[0];
}

/* Rodrigues: R = I + sin(t) K + (1 - cos(t)) K^2 for the rotation vector w (rad). */
static void rotvec_matrix(const double w[3], double R[9])
{
  double t = norm3(w);
  if (t < 1e-15) {
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    memcpy(R, I, sizeof I);
    return;
  }
  double k[3] = {w[0] / t, w[1] / t, w[2] / t};
  double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
  double s = sin(t), c = 1 - cos(t);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double kk = 0;
      for (int m = 0; m < 3; m++) kk += K[i * 3 + m] * K[m * 3 + j];
      R[i * 3 + j] = (i == j) + s * K[i * 3 + j] + c * kk;
    }
}

int he_camera_cfg_pose(const he_camera_cfg_t *cfg, double c_mm[3], double R_WC[9])
{
  double z[3], x[3], y[3];
  for (int i = 0; i < 3; i++) z[i] = cfg->look_at_mm[i] - cfg->c_mm[i];
  double nz = norm3(z);
  if (nz < 1e-9) return -1;
  for (int i = 0; i < 3; i++) z[i] /= nz;
  cross3(z, cfg->up, x);
  double nx = norm3(x);
  if (nx < 1e-9) return -1;
  for (int i = 0; i < 3; i++) x[i] /= nx;
  cross3(z, x, y);
  double R0[9] = {x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]};

  /* bump: rotate the camera's axes (columns of R0^T) by B about the centre, then shift.
   * Axes a' = B a, so rows of R are (B x)^T, (B y)^T, (B z)^T: R = R0 B^T. */
  double w[3], B[9];
  for (int i = 0; i < 3; i++) w[i] = cfg->bump_rot_deg[i] * M_PI / 180.0;
  rotvec_matrix(w, B);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double s = 0;
      for (int m = 0; m < 3; m++) s += R0[i * 3 + m] * B[j * 3 + m];
      R_WC[i * 3 + j] = s;
    }
  for (int i = 0; i < 3; i++) c_mm[i] = cfg->c_mm[i] + cfg->bump_mm[i];
  return 0;
}
