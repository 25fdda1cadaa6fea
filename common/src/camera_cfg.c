#include "he/camera_cfg.h"

#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "he/config.h"
#include "he/geom.h"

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
    snprintf(err, errlen, "camera kind '%s' index %d: the kind must be nominal or true and the "
             "index 0 or 1", kind ? kind : "(null)", index);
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

int he_camera_cfg_pose(const he_camera_cfg_t *cfg, double c_mm[3], double R_WC[9])
{
  double R0[9], w[3];
  if (he_look_at(R0, cfg->c_mm, cfg->look_at_mm, cfg->up) != 0) return -1;
  /* the bump: the camera's axes turned about its centre, then shifted */
  for (int i = 0; i < 3; i++) w[i] = cfg->bump_rot_deg[i] * M_PI / 180.0;
  he_camera_turn(R_WC, R0, w);
  for (int i = 0; i < 3; i++) c_mm[i] = cfg->c_mm[i] + cfg->bump_mm[i];
  return 0;
}
