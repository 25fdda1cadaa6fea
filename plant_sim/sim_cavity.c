#include "sim_cavity.h"

#include <ode/ode.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/config.h"
#include "he/log.h"

static const char *wall_names[SIM_CAVITY_WALLS] = {"front", "back", "left", "right", "floor"};

struct sim_cavities {
  int ncav;
  sim_cavities_scene_t s;
  int plate[SIM_MAX_CAVITIES];                      /* the tool plate's index in the scene */
  dGeomID wall[SIM_MAX_CAVITIES][SIM_CAVITY_WALLS]; /* static boxes, mm */
  dGeomID tool[SIM_MAX_CAVITIES];                   /* the plate's box, placed per test */
  const sim_scene_t *scene;
};

/* ---------------- the scene file ---------------- */

enum { K_MOUTH, K_RPY, K_SIZE, K_WALL, K_TOOL, K_COUNT };
static const char *cav_keys[K_COUNT] = {"mouth_mm", "rpy_deg", "size_mm", "wall_mm", "tool"};
static const unsigned required = (1u << K_MOUTH) | (1u << K_SIZE);

typedef struct {
  sim_cavities_scene_t *s;
  unsigned seen[SIM_MAX_CAVITIES];
} load_ctx_t;

static int cav_index(sim_cavities_scene_t *s, const char *name, char *why, size_t whylen)
{
  for (int i = 0; i < s->ncav; i++)
    if (!strcmp(s->cav[i].name, name)) return i;
  size_t n = strlen(name);
  if (n == 0 || n >= SIM_NAME_MAX ||
      strspn(name, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != n) {
    snprintf(why, whylen, "cavity name must be 1..%d letters, digits or _", SIM_NAME_MAX - 1);
    return -1;
  }
  if (s->ncav >= SIM_MAX_CAVITIES) {
    snprintf(why, whylen, "more than %d cavities", SIM_MAX_CAVITIES);
    return -1;
  }
  sim_cavity_params_t *p = &s->cav[s->ncav];
  memset(p, 0, sizeof *p);
  snprintf(p->name, sizeof p->name, "%s", name);
  p->wall_mm = 20;
  snprintf(p->tool, sizeof p->tool, "tool");
  return s->ncav++;
}

/* n numbers of value into dst, mouth_mm anywhere in ±1e5, sizes in (0, 1000]. */
static int parse_nums(const char *value, double *dst, int n, bool size, char *why, size_t whylen)
{
  double v[3];
  if (he_cfg_parse_doubles(value, v, (size_t)n) != 0) {
    snprintf(why, whylen, "'%s' is not %s", value, n == 1 ? "a number" : "three numbers");
    return -1;
  }
  for (int i = 0; i < n; i++)
    if (size ? !(v[i] > 0 && v[i] <= 1000) : !(v[i] >= -1e5 && v[i] <= 1e5)) {
      snprintf(why, whylen, "%g is out of range %s", v[i], size ? "(0, 1000]" : "[-100000, 100000]");
      return -1;
    }
  memcpy(dst, v, (size_t)n * sizeof v[0]);
  return 0;
}

static int cav_set(sim_cavity_params_t *p, int k, const char *value, char *why, size_t whylen)
{
  switch (k) {
  case K_MOUTH: return parse_nums(value, p->mouth_mm, 3, false, why, whylen);
  case K_RPY: return parse_nums(value, p->rpy_deg, 3, false, why, whylen);
  case K_SIZE: return parse_nums(value, p->size_mm, 3, true, why, whylen);
  case K_WALL: return parse_nums(value, &p->wall_mm, 1, true, why, whylen);
  default:
    if (strlen(value) == 0 || strlen(value) >= SIM_NAME_MAX) {
      snprintf(why, whylen, "'%s' is not a plate name", value);
      return -1;
    }
    snprintf(p->tool, sizeof p->tool, "%s", value);
    return 0;
  }
}

static int cav_section(void *user, const char *section, const char *key, const char *value,
                       int line, char *why, size_t whylen)
{
  (void)line;
  load_ctx_t *ctx = user;
  if (strncmp(section, "cavity.", 7)) return 0;   /* sim_scene's, sim_blocks' */
  int i = cav_index(ctx->s, section + 7, why, whylen);
  if (i < 0) return -1;
  for (int k = 0; k < K_COUNT; k++)
    if (!strcmp(key, cav_keys[k])) {
      if (ctx->seen[i] & (1u << k)) {
        snprintf(why, whylen, "given twice");
        return -1;
      }
      ctx->seen[i] |= 1u << k;
      return cav_set(&ctx->s->cav[i], k, value, why, whylen);
    }
  snprintf(why, whylen, "unknown key");
  return -1;
}

int sim_cavities_load(sim_cavities_scene_t *s, const char *path, char *err, size_t errlen)
{
  memset(s, 0, sizeof *s);
  load_ctx_t ctx = {.s = s};
  if (he_cfg_load(NULL, 0, s, path, NULL, 0, cav_section, &ctx, err, errlen) != 0) return -1;
  for (int i = 0; i < s->ncav; i++)
    for (int k = 0; k < K_COUNT; k++)
      if ((required & (1u << k)) && !(ctx.seen[i] & (1u << k))) {
        snprintf(err, errlen, "%s: [cavity.%s] %s: required", path, s->cav[i].name, cav_keys[k]);
        return -1;
      }
  return 0;
}

/* ---------------- the walls ---------------- */

/* Sets geom g's pose to T (mm). */
static void geom_set_pose(dGeomID g, const sim_tf_t *T)
{
  dMatrix3 R;
  for (int r = 0; r < 3; r++) {
    for (int k = 0; k < 3; k++) R[4 * r + k] = T->R[3 * r + k];
    R[4 * r + 3] = 0;
  }
  dGeomSetRotation(g, R);
  dGeomSetPosition(g, T->p[0], T->p[1], T->p[2]);
}

/* A static box from lo to hi in the cavity's frame (T_WC: C in W, mm). */
static dGeomID box_between(const sim_tf_t *T_WC, const double lo[3], const double hi[3])
{
  dGeomID g = dCreateBox(0, hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
  const double c_C[3] = {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  sim_tf_t T = *T_WC;
  sim_tf_apply(T_WC, c_C, T.p);
  geom_set_pose(g, &T);
  return g;
}

/* The five walls around the opening [± gap/2] x [± width/2] x [−depth, 0] of C: the lips in
 * front (+x) and behind (−x) span the whole width and depth with the side walls and the floor
 * between them. */
static void make_walls(const sim_cavity_params_t *p, dGeomID wall[SIM_CAVITY_WALLS])
{
  sim_tf_t C;
  double rpy[3];
  for (int k = 0; k < 3; k++) rpy[k] = p->rpy_deg[k] * M_PI / 180;
  sim_rpy_to_R(rpy, C.R);
  memcpy(C.p, p->mouth_mm, sizeof C.p);
  const double gx = p->size_mm[0] / 2, wy = p->size_mm[1] / 2, d = p->size_mm[2], t = p->wall_mm;
  const double bot = -d - t, y0 = -wy - t, y1 = wy + t;
  wall[0] = box_between(&C, (double[]){gx, y0, bot}, (double[]){gx + t, y1, 0});
  wall[1] = box_between(&C, (double[]){-gx - t, y0, bot}, (double[]){-gx, y1, 0});
  wall[2] = box_between(&C, (double[]){-gx, y0, -d}, (double[]){gx, -wy, 0});
  wall[3] = box_between(&C, (double[]){-gx, wy, -d}, (double[]){gx, y1, 0});
  wall[4] = box_between(&C, (double[]){-gx, y0, bot}, (double[]){gx, y1, -d});
}

static int tool_plate(const sim_scene_t *scene, const char *name)
{
  for (int i = 0; i < scene->nobj; i++)
    if (!strcmp(scene->obj[i].name, name) && scene->obj[i].attach == SIM_ATTACH_TOOL) return i;
  return -1;
}

sim_cavities_t *sim_cavities_create(const sim_cavities_scene_t *s, const sim_scene_t *scene,
                                    char *err, size_t errlen)
{
  if (errlen) err[0] = '\0';
  if (s->ncav == 0) return NULL;
  sim_cavities_t *c = calloc(1, sizeof *c);
  if (!c) {
    snprintf(err, errlen, "out of memory");
    return NULL;
  }
  c->s = *s;
  c->scene = scene;
  for (int i = 0; i < s->ncav; i++) {
    const sim_cavity_params_t *p = &s->cav[i];
    c->plate[i] = tool_plate(scene, p->tool);
    if (c->plate[i] < 0) {
      snprintf(err, errlen, "[cavity.%s] tool: no plate [object.%s] attached to the tool", p->name,
               p->tool);
      sim_cavities_destroy(c);
      return NULL;
    }
    const sim_object_t *o = &scene->obj[c->plate[i]];
    double th = o->thickness_mm > 0 ? o->thickness_mm : 0.01;
    make_walls(p, c->wall[i]);
    c->tool[i] = dCreateBox(0, th, o->width_mm, o->height_mm);
    c->ncav = i + 1;
  }
  return c;
}

void sim_cavities_destroy(sim_cavities_t *c)
{
  if (!c) return;
  for (int i = 0; i < c->ncav; i++) {
    for (int k = 0; k < SIM_CAVITY_WALLS; k++) dGeomDestroy(c->wall[i][k]);
    dGeomDestroy(c->tool[i]);
  }
  free(c);
}

/* Places cavity i's tool box at the plate's pose: its centre half the thickness behind the
 * front face. */
static void place_tool(sim_cavities_t *c, int i, const sim_tf_t *T_WT)
{
  const sim_object_t *o = &c->scene->obj[c->plate[i]];
  sim_tf_t T;
  sim_scene_object_pose(c->scene, c->plate[i], T_WT, &T);
  double th = o->thickness_mm > 0 ? o->thickness_mm : 0.01;
  for (int k = 0; k < 3; k++) T.p[k] -= T.R[3 * k] * th / 2;
  geom_set_pose(c->tool[i], &T);
}

bool sim_cavities_contact(sim_cavities_t *c, const sim_tf_t *T_WT, sim_cavity_contact_t *out)
{
  if (!c) return false;
  double deepest = SIM_CAVITY_TOL_MM;
  int wi = -1, wk = -1;
  for (int i = 0; i < c->ncav; i++) {
    place_tool(c, i, T_WT);
    for (int k = 0; k < SIM_CAVITY_WALLS; k++) {
      dContactGeom cg[8];
      int n = dCollide(c->tool[i], c->wall[i][k], 8, cg, sizeof cg[0]);
      for (int j = 0; j < n; j++)
        if (cg[j].depth > deepest) {
          deepest = cg[j].depth;
          wi = i;
          wk = k;
        }
    }
  }
  if (wi < 0) return false;
  if (out) {
    snprintf(out->wall, sizeof out->wall, "%s.%s", c->s.cav[wi].name, wall_names[wk]);
    out->depth_mm = deepest;
  }
  return true;
}
