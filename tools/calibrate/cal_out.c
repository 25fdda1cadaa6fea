#include "cal_out.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/camera_cfg.h"

const char *cal_g(char buf[32], double v) {
  for (int p = 15; p <= 17; p++) {
    snprintf(buf, 32, "%.*g", p, v);
    if (strtod(buf, NULL) == v) break;
  }
  return buf;
}

static void write_vec(FILE *f, const char *key, const double v[3]) {
  char a[32], b[32], c[32];
  fprintf(f, "%s = %s, %s, %s\n", key, cal_g(a, v[0]), cal_g(b, v[1]), cal_g(c, v[2]));
}

static void write_cam(FILE *f, int i, const vs_camera_t *c, const int size[2]) {
  const double *R = c->R;
  double look[3], up[3];
  for (int a = 0; a < 3; a++) {
    look[a] = c->c[a] + 1000 * R[6 + a];  /* c + 1000 z */
    up[a] = -R[3 + a];                    /* -y */
  }
  fprintf(f, "[nominal.camera%d]\nwidth = %d\nheight = %d\n", i, size[0], size[1]);
  const char *keys[8] = {"fx_px", "fy_px", "cx_px", "cy_px", "k1", "k2", "p1", "p2"};
  const double vals[8] = {c->fx, c->fy, c->cx, c->cy, c->k1, c->k2, c->p1, c->p2};
  char b[32];
  for (int k = 0; k < 8; k++) fprintf(f, "%s = %s\n", keys[k], cal_g(b, vals[k]));
  write_vec(f, "c_mm", c->c);
  write_vec(f, "look_at_mm", look);
  write_vec(f, "up", up);
}

/* Reloads path and compares with rig; 0 or -1 with a message. */
static int verify(const char *path, const vs_rig_t *rig, const int size[2][2], char *err, size_t errlen) {
  for (int i = 0; i < 2; i++) {
    he_camera_cfg_t cfg;
    double c[3], R[9];
    if (he_camera_cfg_load(&cfg, path, "nominal", i, NULL, 0, err, errlen)) return -1;
    if (he_camera_cfg_pose(&cfg, c, R)) {
      snprintf(err, errlen, "%s: camera %d: degenerate pose on reload", path, i);
      return -1;
    }
    const vs_camera_t *v = &rig->cam[i];
    double dR = 0, dc = 0;
    for (int a = 0; a < 9; a++) dR = fmax(dR, fabs(R[a] - v->R[a]));
    for (int a = 0; a < 3; a++) dc = fmax(dc, fabs(c[a] - v->c[a]));
    bool same = cfg.fx_px == v->fx && cfg.fy_px == v->fy && cfg.cx_px == v->cx &&
                cfg.cy_px == v->cy && cfg.k1 == v->k1 && cfg.k2 == v->k2 && cfg.p1 == v->p1 &&
                cfg.p2 == v->p2 && cfg.width == size[i][0] && cfg.height == size[i][1];
    if (!(dR <= 1e-9) || !(dc <= 1e-9) || !same) {
      snprintf(err, errlen, "%s: camera %d does not reload to the solution (|dR| %.3g, |dc| %.3g mm%s)",
               path, i, dR, dc, same ? "" : ", intrinsics differ");
      return -1;
    }
  }
  return 0;
}

int cal_write_cameras(const char *path, const vs_rig_t *rig, const int size[2][2],
                      const char *const *comments, int ncomments, char *err, size_t errlen) {
  char tmp[4096];
  if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp) {
    snprintf(err, errlen, "%s: path too long", path);
    return -1;
  }
  FILE *f = fopen(tmp, "w");
  if (!f) {
    snprintf(err, errlen, "%s: cannot write: %s", tmp, strerror(errno));
    return -1;
  }
  for (int k = 0; k < ncomments; k++) fprintf(f, "# %s\n", comments[k]);
  for (int i = 0; i < 2; i++) {
    fputc('\n', f);
    write_cam(f, i, &rig->cam[i], size[i]);
  }
  if (fclose(f) != 0) {
    snprintf(err, errlen, "%s: write failed: %s", tmp, strerror(errno));
    goto out_remove;
  }
  if (verify(tmp, rig, size, err, errlen)) goto out_remove;
  if (rename(tmp, path) != 0) {
    snprintf(err, errlen, "%s: cannot rename to %s: %s", tmp, path, strerror(errno));
    goto out_remove;
  }
  return 0;
out_remove:
  remove(tmp);
  return -1;
}

void cal_json_str(FILE *f, const char *s) {
  fputc('"', f);
  for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
    if (*p == '"' || *p == '\\') fprintf(f, "\\%c", *p);
    else if (*p < 0x20) fprintf(f, "\\u%04x", *p);
    else fputc(*p, f);
  }
  fputc('"', f);
}

void cal_json_vec(FILE *f, const double *v, int n) {
  fputc('[', f);
  char b[32];
  for (int k = 0; k < n; k++) fprintf(f, "%s%s", k ? ", " : "", cal_g(b, v[k]));
  fputc(']', f);
}
