#include "sim_scene.h"

#include <stdio.h>
#include <string.h>

#include "he/config.h"

static const char *corner_names[4] = {"bl", "br", "tr", "tl"};
/* edges as (from, to) corner pairs */
static const struct { const char *name; int a, b; } edges[4] = {
    {"bottom", SIM_BL, SIM_BR}, {"right", SIM_BR, SIM_TR}, {"top", SIM_TL, SIM_TR}, {"left", SIM_BL, SIM_TL}};

typedef struct {
  sim_scene_t *s;
  unsigned seen[SIM_MAX_OBJECTS];   /* bit per key, to find missing and repeated ones */
} load_ctx_t;

enum { K_ATTACH, K_WIDTH, K_HEIGHT, K_THICK, K_ORIGIN, K_RPY, K_GREY, K_NAMED, K_COUNT };
static const char *obj_keys[K_COUNT] = {"attach", "width_mm", "height_mm", "thickness_mm",
                                        "origin_mm", "rpy_deg", "grey", "named"};

static int find_or_add(sim_scene_t *s, const char *name, char *why, size_t whylen)
{
  for (int i = 0; i < s->nobj; i++)
    if (!strcmp(s->obj[i].name, name)) return i;
  if (s->nobj >= SIM_MAX_OBJECTS) {
    snprintf(why, whylen, "more than %d objects", SIM_MAX_OBJECTS);
    return -1;
  }
  size_t n = strlen(name);
  if (n == 0 || n >= SIM_NAME_MAX) {
    snprintf(why, whylen, "object name must be 1..%d characters", SIM_NAME_MAX - 1);
    return -1;
  }
  for (size_t k = 0; k < n; k++) {
    char ch = name[k];
    if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_')) {
      snprintf(why, whylen, "object name '%s': use letters, digits and _", name);
      return -1;
    }
  }
  sim_object_t *o = &s->obj[s->nobj];
  memset(o, 0, sizeof *o);
  snprintf(o->name, sizeof o->name, "%s", name);
  o->grey = 220;
  o->named = true;
  o->thickness_mm = 3;
  return s->nobj++;
}

static int set_attach(sim_object_t *o, const char *value, char *why, size_t whylen)
{
  if (!strcmp(value, "world")) o->attach = SIM_ATTACH_WORLD;
  else if (!strcmp(value, "tool")) o->attach = SIM_ATTACH_TOOL;
  else {
    snprintf(why, whylen, "'%s' is not world or tool", value);
    return -1;
  }
  return 0;
}

/* width_mm, height_mm, thickness_mm in (0, 2000] mm; grey in [0, 255]. */
static int set_number(sim_object_t *o, int k, const char *value, char *why, size_t whylen)
{
  double v;
  if (he_cfg_parse_double(value, &v) != 0) {
    snprintf(why, whylen, "'%s' is not a number", value);
    return -1;
  }
  if (k == K_GREY ? (v < 0 || v > 255) : (v <= 0 || v > 2000)) {
    snprintf(why, whylen, "%g is out of range %s", v, k == K_GREY ? "[0, 255]" : "(0, 2000] mm");
    return -1;
  }
  if (k == K_WIDTH) o->width_mm = v;
  else if (k == K_HEIGHT) o->height_mm = v;
  else if (k == K_THICK) o->thickness_mm = v;
  else o->grey = v;
  return 0;
}

/* origin_mm, rpy_deg: three numbers, each within 1e5. */
static int set_vec3(sim_object_t *o, int k, const char *value, char *why, size_t whylen)
{
  double *dst = k == K_ORIGIN ? o->origin_mm : o->rpy_deg;
  if (he_cfg_parse_doubles(value, dst, 3) != 0) {
    snprintf(why, whylen, "'%s' is not three numbers", value);
    return -1;
  }
  for (int i = 0; i < 3; i++)
    if (!(dst[i] > -1e5 && dst[i] < 1e5)) {
      snprintf(why, whylen, "value %g out of range", dst[i]);
      return -1;
    }
  return 0;
}

static int set_key(sim_object_t *o, int k, const char *value, char *why, size_t whylen)
{
  switch (k) {
  case K_ATTACH: return set_attach(o, value, why, whylen);
  case K_WIDTH: case K_HEIGHT: case K_THICK: case K_GREY:
    return set_number(o, k, value, why, whylen);
  case K_ORIGIN: case K_RPY: return set_vec3(o, k, value, why, whylen);
  case K_NAMED:
    if (he_cfg_parse_bool(value, &o->named) != 0) {
      snprintf(why, whylen, "'%s' is not a boolean", value);
      return -1;
    }
    return 0;
  }
  return -1;
}

static int other(void *user, const char *section, const char *key, const char *value, int line,
                 char *why, size_t whylen)
{
  (void)line;
  load_ctx_t *ctx = user;
  /* the physical part of the scene, read by sim_blocks_load */
  if (!strcmp(section, "table") || !strncmp(section, "block.", 6) || !strncmp(section, "cavity.", 7))
    return 0;
  if (strncmp(section, "object.", 7)) {
    snprintf(why, whylen, "unknown section (expected [scene], [object.NAME], [table], [block.NAME] "
             "or [cavity.NAME])");
    return -1;
  }
  int i = find_or_add(ctx->s, section + 7, why, whylen);
  if (i < 0) return -1;
  for (int k = 0; k < K_COUNT; k++)
    if (!strcmp(key, obj_keys[k])) {
      if (ctx->seen[i] & (1u << k)) {
        snprintf(why, whylen, "given twice");
        return -1;
      }
      ctx->seen[i] |= 1u << k;
      return set_key(&ctx->s->obj[i], k, value, why, whylen);
    }
  snprintf(why, whylen, "unknown key");
  return -1;
}

int sim_scene_load(sim_scene_t *s, const char *path, const char *const *overrides, int noverrides,
                   char *err, size_t errlen)
{
  memset(s, 0, sizeof *s);
  static const he_cfg_entry_t table[] = {
      {"scene", "background", HE_CFG_DOUBLE, 0, 255, "40", offsetof(sim_scene_t, background), 0,
       NULL, "image background, grey levels"},
  };
  load_ctx_t ctx = {.s = s};
  const char *mine[HE_CFG_MAX_OVERRIDES], *objs[HE_CFG_MAX_OVERRIDES];
  int nmine = he_cfg_overrides_pick(overrides, noverrides, "scene", mine, HE_CFG_MAX_OVERRIDES);
  int nobjs = he_cfg_overrides_pick(overrides, noverrides, "object.*", objs, HE_CFG_MAX_OVERRIDES);
  if (nmine < 0 || nobjs < 0) {
    snprintf(err, errlen, "--set: more than %d overrides of the scene", HE_CFG_MAX_OVERRIDES);
    return -1;
  }
  if (he_cfg_load(table, 1, s, path, mine, nmine, other, &ctx, err, errlen) != 0) return -1;
  /* object overrides: object.NAME.KEY=VALUE */
  for (int i = 0; i < nobjs; i++) {
    char buf[256], why[200];
    snprintf(buf, sizeof buf, "%s", objs[i] + 7);
    char *eq = strchr(buf, '='), *dot = strchr(buf, '.');
    if (!eq || !dot || dot > eq) {
      snprintf(err, errlen, "--set %s: expected object.NAME.KEY=VALUE", objs[i]);
      return -1;
    }
    *eq = *dot = '\0';
    int o = -1;
    for (int k = 0; k < s->nobj; k++)
      if (!strcmp(s->obj[k].name, buf)) o = k;
    int k;
    for (k = 0; k < K_COUNT; k++)
      if (!strcmp(dot + 1, obj_keys[k])) break;
    if (o < 0 || k == K_COUNT) {
      snprintf(err, errlen, "--set %s: unknown %s", objs[i], o < 0 ? "object" : "key");
      return -1;
    }
    if (set_key(&s->obj[o], k, eq + 1, why, sizeof why) != 0) {
      snprintf(err, errlen, "--set %s: %s", objs[i], why);
      return -1;
    }
    ctx.seen[o] |= 1u << k;
  }
  const unsigned required = (1u << K_ATTACH) | (1u << K_WIDTH) | (1u << K_HEIGHT) | (1u << K_ORIGIN);
  for (int i = 0; i < s->nobj; i++) {
    if ((ctx.seen[i] & required) != required) {
      snprintf(err, errlen, "%s: [object.%s]: attach, width_mm, height_mm and origin_mm are required",
               path ? path : "(no file)", s->obj[i].name);
      return -1;
    }
    sim_object_t *o = &s->obj[i];
    double rpy[3];
    for (int k = 0; k < 3; k++) rpy[k] = o->rpy_deg[k] * M_PI / 180;
    sim_rpy_to_R(rpy, o->T_parent.R);
    memcpy(o->T_parent.p, o->origin_mm, sizeof o->T_parent.p);
  }
  return 0;
}

void sim_scene_object_pose(const sim_scene_t *s, int i, const sim_tf_t *T_WT, sim_tf_t *T_WO)
{
  const sim_object_t *o = &s->obj[i];
  if (o->attach == SIM_ATTACH_TOOL) sim_tf_mul(T_WT, &o->T_parent, T_WO);
  else *T_WO = o->T_parent;
}

void sim_scene_corners(const sim_scene_t *s, int i, const sim_tf_t *T_WT, double c[4][3])
{
  const sim_object_t *o = &s->obj[i];
  sim_tf_t T;
  sim_scene_object_pose(s, i, T_WT, &T);
  double w = o->width_mm / 2, h = o->height_mm / 2;
  const double local[4][3] = {{0, -w, -h}, {0, w, -h}, {0, w, h}, {0, -w, h}};
  for (int k = 0; k < 4; k++) sim_tf_apply(&T, local[k], c[k]);
}

int sim_scene_point(const sim_scene_t *s, const char *name, const sim_tf_t *T_WT, double p[3])
{
  for (int i = 0; i < s->nobj; i++) {
    size_t n = strlen(s->obj[i].name);
    if (strncmp(name, s->obj[i].name, n) || name[n] != '.') continue;
    for (int k = 0; k < 4; k++)
      if (!strcmp(name + n + 1, corner_names[k])) {
        double c[4][3];
        sim_scene_corners(s, i, T_WT, c);
        memcpy(p, c[k], sizeof c[k]);
        return 0;
      }
  }
  return -1;
}

/* The first named object from *i on, its corners c in W. Returns false when none is left. */
static bool next_named(const sim_scene_t *s, const sim_tf_t *T_WT, int *i, double c[4][3])
{
  for (; *i < s->nobj; (*i)++)
    if (s->obj[*i].named) {
      sim_scene_corners(s, *i, T_WT, c);
      return true;
    }
  return false;
}

int sim_scene_points(const sim_scene_t *s, const sim_tf_t *T_WT, char names[][SIM_FULLNAME_MAX],
                     double p[][3], int max)
{
  int n = 0;
  double c[4][3];
  for (int i = 0; next_named(s, T_WT, &i, c); i++)
    for (int k = 0; k < 4 && n < max; k++, n++) {
      snprintf(names[n], SIM_FULLNAME_MAX, "%s.%s", s->obj[i].name, corner_names[k]);
      memcpy(p[n], c[k], sizeof c[k]);
    }
  return n;
}

int sim_scene_lines(const sim_scene_t *s, const sim_tf_t *T_WT, char names[][SIM_FULLNAME_MAX],
                    double d[][3], double v[][3], int max)
{
  int n = 0;
  double c[4][3];
  for (int i = 0; next_named(s, T_WT, &i, c); i++)
    for (int k = 0; k < 4 && n < max; k++, n++) {
      snprintf(names[n], SIM_FULLNAME_MAX, "%s.%s", s->obj[i].name, edges[k].name);
      memcpy(d[n], c[edges[k].a], sizeof d[n]);
      sim_v3_sub(c[edges[k].b], c[edges[k].a], v[n]);
      sim_v3_scale(1 / sim_v3_norm(v[n]), v[n], v[n]);
    }
  return n;
}
