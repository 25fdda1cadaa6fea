#include "sim_blocks.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/config.h"
#include "he/log.h"
#include "sim_ode.h"

#define MM 1e-3              /* mm -> m */
#define MAX_CONTACTS 8       /* per geom pair: a box on a face gives 4, box on box up to 8 */
/* Contacts are springs with dampers: k per contact point and c, turned into ERP and CFM for the
 * step's dt (ERP = dt k / (dt k + c), CFM = 1 / (dt k + c)). A 50 g block on four contacts sinks
 * 1.2 um; a 10 N squeeze on four contacts 25 um. c damps a 50 g block on four of them about
 * critically, so a dropped block settles without bouncing. */
#define CONTACT_K_NPM 1e5
#define CONTACT_C_NSPM 150
#define PAD_K_NPM 2e4
#define PAD_C_NSPM 50
#define CONTACT_SLIP 1e-5    /* (m/s)/N: a held 50 g block creeps about 1 um/s */
#define REST_MMPS 1.0        /* a finger slower than this along its slider is at rest, */
#define REST_S 0.05          /* and closed when both have been for this long */
#define FOLLOW_GAIN 0.1      /* finger 0 follows finger 1 on its slider: this part of the */
#define FOLLOW_FORCE 2       /* difference a step, with up to this many times the drive's force */

enum { TAG_TABLE = 1, TAG_BLOCK = 2, TAG_FINGER = 3 };   /* geom data: tag * 16 + index */

struct sim_blocks {
  dWorldID world;
  dSpaceID space;
  dJointGroupID contacts;
  dGeomID table;
  sim_blocks_scene_t s;
  dBodyID body[SIM_MAX_BLOCKS];
  dGeomID geom[SIM_MAX_BLOCKS];
  bool has_gripper;
  sim_gripper_params_t g;
  dBodyID palm, finger[2];
  dGeomID fgeom[2];
  dJointID slider[2];
  sim_tf_t T_cmd;            /* the palm pose to reach at the end of the step */
  bool close_cmd;
  double soft_erp, soft_cfm; /* of this step's contacts */
  double pad_erp, pad_cfm;   /* of this step's contacts with a finger */
  unsigned touch[2];         /* blocks each finger touches in this step's contacts (bit i) */
  int holding;
  double rest_s;             /* how long both fingers have been at rest on their sliders */
};

/* ---------------- the scene file ---------------- */

typedef struct {
  sim_blocks_scene_t *s;
  unsigned seen[SIM_MAX_BLOCKS];
} load_ctx_t;

enum { K_SIZE, K_MASS, K_MU, K_ORIGIN, K_YAW, K_GREY, K_COUNT };
static const char *block_keys[K_COUNT] = {"size_mm", "mass_kg", "mu", "origin_mm", "yaw_deg", "grey"};
static const unsigned required = (1u << K_SIZE) | (1u << K_MASS) | (1u << K_ORIGIN);

static int block_index(sim_blocks_scene_t *s, const char *name, char *why, size_t whylen)
{
  for (int i = 0; i < s->nblocks; i++)
    if (!strcmp(s->block[i].name, name)) return i;
  size_t n = strlen(name);
  if (n == 0 || n >= SIM_NAME_MAX ||
      strspn(name, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") != n) {
    snprintf(why, whylen, "block name must be 1..%d letters, digits or _", SIM_NAME_MAX - 1);
    return -1;
  }
  if (s->nblocks >= SIM_MAX_BLOCKS) {
    snprintf(why, whylen, "more than %d blocks", SIM_MAX_BLOCKS);
    return -1;
  }
  sim_block_params_t *p = &s->block[s->nblocks];
  memset(p, 0, sizeof *p);
  snprintf(p->name, sizeof p->name, "%s", name);
  p->mu = 0.5;
  p->grey = 170;
  return s->nblocks++;
}

/* Parses n numbers of value into dst, each in [lo, hi] (open at lo when lo_open). */
static int parse_in(const char *value, double *dst, int n, double lo, bool lo_open, double hi,
                    char *why, size_t whylen)
{
  double v[3];
  if (he_cfg_parse_doubles(value, v, (size_t)n) != 0) {
    snprintf(why, whylen, "'%s' is not %s", value, n == 1 ? "a number" : "three numbers");
    return -1;
  }
  for (int i = 0; i < n; i++)
    if (!(lo_open ? v[i] > lo : v[i] >= lo) || !(v[i] <= hi)) {
      snprintf(why, whylen, "%g is out of range %s%g, %g]", v[i], lo_open ? "(" : "[", lo, hi);
      return -1;
    }
  memcpy(dst, v, (size_t)n * sizeof v[0]);
  return 0;
}

static int block_set(sim_block_params_t *p, int k, const char *value, char *why, size_t whylen)
{
  switch (k) {
  case K_SIZE: return parse_in(value, p->size_mm, 3, 0, true, 1000, why, whylen);
  case K_MASS: return parse_in(value, &p->mass_kg, 1, 0, true, 100, why, whylen);
  case K_MU: return parse_in(value, &p->mu, 1, 0, false, 10, why, whylen);
  case K_ORIGIN: return parse_in(value, p->origin_mm, 3, -1e5, false, 1e5, why, whylen);
  case K_YAW: return parse_in(value, &p->yaw_deg, 1, -360, false, 360, why, whylen);
  default: return parse_in(value, &p->grey, 1, 0, false, 255, why, whylen);
  }
}

static int other_section(void *user, const char *section, const char *key, const char *value,
                         int line, char *why, size_t whylen)
{
  (void)line;
  load_ctx_t *ctx = user;
  if (!strcmp(section, "scene") || !strncmp(section, "object.", 7)) return 0;   /* sim_scene's */
  if (!strncmp(section, "cavity.", 7)) return 0;                                 /* sim_cavity's */
  if (strncmp(section, "block.", 6)) {
    snprintf(why, whylen, "unknown section (expected [table], [block.NAME], [scene], [object.NAME], "
             "[cavity.NAME])");
    return -1;
  }
  int i = block_index(ctx->s, section + 6, why, whylen);
  if (i < 0) return -1;
  for (int k = 0; k < K_COUNT; k++)
    if (!strcmp(key, block_keys[k])) {
      if (ctx->seen[i] & (1u << k)) {
        snprintf(why, whylen, "given twice");
        return -1;
      }
      ctx->seen[i] |= 1u << k;
      return block_set(&ctx->s->block[i], k, value, why, whylen);
    }
  snprintf(why, whylen, "unknown key");
  return -1;
}

int sim_blocks_load(sim_blocks_scene_t *s, const char *path, char *err, size_t errlen)
{
  memset(s, 0, sizeof *s);
  static const he_cfg_entry_t table[] = {
      {"table", "height_mm", HE_CFG_DOUBLE, -1e4, 1e4, "0", offsetof(sim_blocks_scene_t, table_z_mm),
       0, NULL, "the table plane's height in W, mm"},
      {"table", "mu", HE_CFG_DOUBLE, 0, 10, "0.5", offsetof(sim_blocks_scene_t, table_mu), 0, NULL,
       "the table's friction coefficient"},
  };
  load_ctx_t ctx = {.s = s};
  if (he_cfg_load(table, sizeof table / sizeof table[0], s, path, NULL, 0, other_section, &ctx, err, errlen) != 0)
    return -1;
  for (int i = 0; i < s->nblocks; i++)
    for (int k = 0; k < K_COUNT; k++)
      if ((required & (1u << k)) && !(ctx.seen[i] & (1u << k))) {
        snprintf(err, errlen, "%s: [block.%s] %s: required", path, s->block[i].name, block_keys[k]);
        return -1;
      }
  return 0;
}

void sim_gripper_defaults(sim_gripper_params_t *g)
{
  *g = (sim_gripper_params_t){.finger_mm = {20, 8, 50}, .finger_mass_kg = 0.02, .finger_mu = 1,
                              .max_width_mm = 80, .speed_mmps = 25, .force_n = 10};
}

/* ---------------- bodies ---------------- */

static void *tag(int kind, int i) { return (void *)(intptr_t)(kind * 16 + i); }
static int tag_kind(dGeomID g) { return (int)((intptr_t)dGeomGetData(g) / 16); }
static int tag_index(dGeomID g) { return (int)((intptr_t)dGeomGetData(g) % 16); }

/* A box body of size (mm) and mass with its geom, centred at T (mm). */
static dBodyID make_box(sim_blocks_t *b, const double size_mm[3], double mass_kg,
                        const sim_tf_t *T, dGeomID *geom)
{
  dBodyID body = dBodyCreate(b->world);
  dMass m;
  dMassSetBoxTotal(&m, mass_kg, size_mm[0] * MM, size_mm[1] * MM, size_mm[2] * MM);
  dBodySetMass(body, &m);
  sim_ode_body_set_pose(body, T);
  *geom = dCreateBox(b->space, size_mm[0] * MM, size_mm[1] * MM, size_mm[2] * MM);
  dGeomSetBody(*geom, body);
  return body;
}

static bool scene_ok(const sim_blocks_scene_t *s)
{
  if (s->nblocks < 0 || s->nblocks > SIM_MAX_BLOCKS || !(s->table_mu >= 0)) {
    he_error("blocks: %d blocks (0..%d) and a table mu >= 0 needed", s->nblocks, SIM_MAX_BLOCKS);
    return false;
  }
  for (int i = 0; i < s->nblocks; i++) {
    const sim_block_params_t *p = &s->block[i];
    if (!(p->size_mm[0] > 0 && p->size_mm[1] > 0 && p->size_mm[2] > 0 && p->mass_kg > 0 && p->mu >= 0)) {
      he_error("blocks: block %s needs positive sizes and mass and a mu >= 0", p->name);
      return false;
    }
  }
  return true;
}

static bool gripper_ok(const sim_gripper_params_t *g)
{
  if (!(g->finger_mm[0] > 0 && g->finger_mm[1] > 0 && g->finger_mm[2] > 0 && g->finger_mass_kg > 0 &&
        g->finger_mu >= 0 && g->max_width_mm > 0 && g->speed_mmps > 0 && g->force_n > 0)) {
    he_error("blocks: the gripper needs positive finger sizes and mass, width, speed and force");
    return false;
  }
  return true;
}

static void make_blocks(sim_blocks_t *b)
{
  for (int i = 0; i < b->s.nblocks; i++) {
    const sim_block_params_t *p = &b->s.block[i];
    sim_tf_t T;
    double rpy[3] = {0, 0, p->yaw_deg * M_PI / 180}, up[3] = {0, 0, p->size_mm[2] / 2};
    sim_rpy_to_R(rpy, T.R);
    sim_m3_mulv(T.R, up, T.p);
    sim_v3_add(T.p, p->origin_mm, T.p);
    b->body[i] = make_box(b, p->size_mm, p->mass_kg, &T, &b->geom[i]);
    dGeomSetData(b->geom[i], tag(TAG_BLOCK, i));
  }
}

/* The palm (kinematic) at T_WG0 and the two fingers fully open on sliders that close them
 * towards G's y = 0: finger 0 on the -y side, finger 1 on the +y side. */
static void make_gripper(sim_blocks_t *b, const sim_tf_t *T_WG0)
{
  const sim_gripper_params_t *g = &b->g;
  b->palm = dBodyCreate(b->world);
  sim_ode_body_set_pose(b->palm, T_WG0);
  dBodySetKinematic(b->palm);
  b->T_cmd = *T_WG0;
  for (int f = 0; f < 2; f++) {
    double side = f ? 1 : -1;
    double c_G[3] = {0, side * (g->max_width_mm + g->finger_mm[1]) / 2, g->finger_mm[2] / 2};
    sim_tf_t T = *T_WG0;
    sim_tf_apply(T_WG0, c_G, T.p);
    b->finger[f] = make_box(b, g->finger_mm, g->finger_mass_kg, &T, &b->fgeom[f]);
    dGeomSetData(b->fgeom[f], tag(TAG_FINGER, f));
    double close_G[3] = {0, -side, 0}, close_W[3];
    sim_m3_mulv(T_WG0->R, close_G, close_W);
    b->slider[f] = dJointCreateSlider(b->world, 0);
    dJointAttach(b->slider[f], b->finger[f], b->palm);
    dJointSetSliderAxis(b->slider[f], close_W[0], close_W[1], close_W[2]);
    dJointSetSliderParam(b->slider[f], dParamLoStop, 0);
    dJointSetSliderParam(b->slider[f], dParamHiStop, g->max_width_mm / 2 * MM);
    dJointSetSliderParam(b->slider[f], dParamBounce, 0);
    dJointSetSliderParam(b->slider[f], dParamFMax, g->force_n);
  }
  dJointSetSliderParam(b->slider[0], dParamFMax, FOLLOW_FORCE * g->force_n);
}

sim_blocks_t *sim_blocks_create(struct dxWorld *world, const sim_blocks_scene_t *s,
                                const sim_gripper_params_t *g, const sim_tf_t *T_WG0)
{
  if (!scene_ok(s) || (g && !gripper_ok(g))) return NULL;
  sim_blocks_t *b = calloc(1, sizeof *b);
  if (!b) return NULL;
  b->world = world;
  b->s = *s;
  b->holding = -1;
  b->space = dHashSpaceCreate(0);
  b->contacts = dJointGroupCreate(0);
  b->table = dCreatePlane(b->space, 0, 0, 1, s->table_z_mm * MM);
  dGeomSetData(b->table, tag(TAG_TABLE, 0));
  make_blocks(b);
  if (g) {
    b->has_gripper = true;
    b->g = *g;
    make_gripper(b, T_WG0);
  }
  return b;
}

void sim_blocks_destroy(sim_blocks_t *b)
{
  if (!b) return;
  dJointGroupDestroy(b->contacts);
  if (b->has_gripper) {
    for (int f = 0; f < 2; f++) {
      dJointDestroy(b->slider[f]);
      dBodyDestroy(b->finger[f]);
    }
    dBodyDestroy(b->palm);
  }
  for (int i = 0; i < b->s.nblocks; i++) dBodyDestroy(b->body[i]);
  dSpaceDestroy(b->space);   /* and its geoms (cleanup mode on by default) */
  free(b);
}

/* ---------------- stepping ---------------- */

static double geom_mu(const sim_blocks_t *b, dGeomID g)
{
  switch (tag_kind(g)) {
  case TAG_TABLE: return b->s.table_mu;
  case TAG_BLOCK: return b->s.block[tag_index(g)].mu;
  default: return b->g.finger_mu;
  }
}

/* Which blocks each finger touches, from a colliding pair. */
static void note_touch(sim_blocks_t *b, dGeomID o1, dGeomID o2)
{
  if (tag_kind(o1) == TAG_FINGER && tag_kind(o2) == TAG_BLOCK)
    b->touch[tag_index(o1)] |= 1u << tag_index(o2);
  else if (tag_kind(o2) == TAG_FINGER && tag_kind(o1) == TAG_BLOCK)
    b->touch[tag_index(o2)] |= 1u << tag_index(o1);
}

static void near_pair(void *data, dGeomID o1, dGeomID o2)
{
  sim_blocks_t *b = data;
  if (tag_kind(o1) == TAG_FINGER && tag_kind(o2) == TAG_FINGER) return;   /* the stops part them */
  dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
  if (!b1 && !b2) return;
  dContactGeom cg[MAX_CONTACTS];
  int n = dCollide(o1, o2, MAX_CONTACTS, cg, sizeof cg[0]);
  if (n <= 0) return;
  note_touch(b, o1, o2);
  dContact c;
  memset(&c, 0, sizeof c);
  /* friction pyramid scaled by the normal force (dContactApprox1), no bounce; the friction rows
   * get a small force-dependent slip, which keeps the LCP of redundant face-on-face contacts
   * regular (without it dWorldStep's solver fails on a squeezed block) */
  c.surface.mode = dContactSoftERP | dContactSoftCFM | dContactApprox1 | dContactSlip1 | dContactSlip2;
  c.surface.slip1 = c.surface.slip2 = CONTACT_SLIP;
  c.surface.mu = sqrt(geom_mu(b, o1) * geom_mu(b, o2));
  bool pad = tag_kind(o1) == TAG_FINGER || tag_kind(o2) == TAG_FINGER;
  c.surface.soft_erp = pad ? b->pad_erp : b->soft_erp;
  c.surface.soft_cfm = pad ? b->pad_cfm : b->soft_cfm;
  for (int i = 0; i < n; i++) {
    c.geom = cg[i];
    dJointID j = dJointCreateContact(b->world, b->contacts, &c);
    dJointAttach(j, b1, b2);
  }
}

/* The palm's velocity that takes it from where it is to T_cmd in dt; the finger drives. */
static void drive_gripper(sim_blocks_t *b, double dt)
{
  sim_tf_t P;
  sim_ode_body_pose(b->palm, &P);
  double dR[9], w[3];
  sim_m3_mul_bt(b->T_cmd.R, P.R, dR);
  he_so3_log(w, dR);
  dBodySetLinearVel(b->palm, (b->T_cmd.p[0] - P.p[0]) * MM / dt, (b->T_cmd.p[1] - P.p[1]) * MM / dt,
                    (b->T_cmd.p[2] - P.p[2]) * MM / dt);
  dBodySetAngularVel(b->palm, w[0] / dt, w[1] / dt, w[2] / dt);
  /* one drive, as a parallel gripper's fingers geared together: finger 1 is driven at the
   * speed and force limit, finger 0 follows it to the same place on its slider, so the gap
   * stays centred on G (two drives that each stall on a held block at their force limit would
   * let the block and both fingers slide sideways together, free) */
  double v = (b->close_cmd ? 1 : -1) * b->g.speed_mmps * MM;
  double lag = dJointGetSliderPosition(b->slider[1]) - dJointGetSliderPosition(b->slider[0]);
  dJointSetSliderParam(b->slider[1], dParamVel, v);
  dJointSetSliderParam(b->slider[0], dParamVel, v + FOLLOW_GAIN * lag / dt);
  bool rest = true;
  for (int f = 0; f < 2; f++)
    rest = rest && fabs(dJointGetSliderPositionRate(b->slider[f])) / MM < REST_MMPS;
  b->rest_s = rest ? b->rest_s + dt : 0;
}

void sim_blocks_prepare(sim_blocks_t *b, double dt_s)
{
  double kh = dt_s * CONTACT_K_NPM;
  b->soft_erp = kh / (kh + CONTACT_C_NSPM);
  b->soft_cfm = 1 / (kh + CONTACT_C_NSPM);
  double ph = dt_s * PAD_K_NPM;
  b->pad_erp = ph / (ph + PAD_C_NSPM);
  b->pad_cfm = 1 / (ph + PAD_C_NSPM);
  b->touch[0] = b->touch[1] = 0;
  dSpaceCollide(b->space, b, near_pair);
  b->holding = -1;
  if (b->has_gripper) {
    drive_gripper(b, dt_s);
    unsigned both = b->close_cmd ? b->touch[0] & b->touch[1] : 0;
    for (int i = 0; i < b->s.nblocks && b->holding < 0; i++)
      if (both & (1u << i)) b->holding = i;
  }
}

void sim_blocks_finish(sim_blocks_t *b)
{
  dJointGroupEmpty(b->contacts);
  if (b->has_gripper) sim_ode_body_set_pose(b->palm, &b->T_cmd);
}

void sim_blocks_step(sim_blocks_t *b, double dt_s)
{
  sim_blocks_prepare(b, dt_s);
  dWorldStep(b->world, dt_s);
  sim_blocks_finish(b);
}

void sim_blocks_palm(sim_blocks_t *b, const sim_tf_t *T_WG)
{
  if (b->has_gripper) b->T_cmd = *T_WG;
}

void sim_blocks_grip(sim_blocks_t *b, bool close)
{
  if (close != b->close_cmd) b->rest_s = 0;   /* at rest from now on, not from before */
  b->close_cmd = close;
}

/* ---------------- state ---------------- */

int sim_blocks_count(const sim_blocks_t *b) { return b ? b->s.nblocks : 0; }
const char *sim_blocks_name(const sim_blocks_t *b, int i) { return b->s.block[i].name; }

int sim_blocks_find(const sim_blocks_t *b, const char *name)
{
  for (int i = 0; i < b->s.nblocks; i++)
    if (!strcmp(b->s.block[i].name, name)) return i;
  return -1;
}

void sim_blocks_pose(const sim_blocks_t *b, int i, sim_tf_t *T_WB, double v_mmps[3],
                     double w_radps[3])
{
  sim_tf_t C;
  sim_ode_body_pose(b->body[i], &C);
  double down[3] = {0, 0, -b->s.block[i].size_mm[2] / 2};
  *T_WB = C;
  sim_tf_apply(&C, down, T_WB->p);
  if (v_mmps) {
    dVector3 v;
    dBodyGetPointVel(b->body[i], T_WB->p[0] * MM, T_WB->p[1] * MM, T_WB->p[2] * MM, v);
    for (int k = 0; k < 3; k++) v_mmps[k] = v[k] / MM;
  }
  if (w_radps) {
    const dReal *w = dBodyGetAngularVel(b->body[i]);
    for (int k = 0; k < 3; k++) w_radps[k] = w[k];
  }
}

void sim_blocks_gripper(const sim_blocks_t *b, sim_gripper_state_t *st, sim_tf_t *T_WG)
{
  memset(st, 0, sizeof *st);
  st->holding = -1;
  if (T_WG) sim_tf_identity(T_WG);
  if (!b || !b->has_gripper) return;
  double s0 = dJointGetSliderPosition(b->slider[0]) / MM;
  double s1 = dJointGetSliderPosition(b->slider[1]) / MM;
  st->width_mm = b->g.max_width_mm - s0 - s1;
  st->centre_mm = (s0 - s1) / 2;   /* finger 0 closes towards +y, finger 1 towards -y */
  st->close_cmd = b->close_cmd;
  st->closed = b->close_cmd && b->rest_s >= REST_S;
  st->holding = b->holding;
  if (T_WG) sim_ode_body_pose(b->palm, T_WG);
}
