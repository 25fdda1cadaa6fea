#include "sim_world.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/log.h"
#include "he/time.h"
#include "he/validate.h"

#define MAX_PTS 64

struct sim_world {
  sim_config_t cfg;
  sim_scene_t scene;
  sim_blocks_scene_t bscene;    /* the scene's [table] and [block.NAME] sections */
  sim_blocks_t *blocks;         /* NULL: no blocks and no gripper (nothing to step) */
  sim_cavities_t *cavities;     /* NULL: the scene has no [cavity.NAME] */
  sim_cavity_contact_t jam;     /* the wall the tool met (jammed) */
  bool jammed;                  /* latched: the arm is held where the tool met a wall */
  char jam_none[1];             /* "" for SIM_TRUTH's tool_jam_wall */
  sim_camera_t cam[2];
  sim_arm_t *arm;
  sim_ctrl_t ctrl;
  int64_t t_us;
  int64_t start_utime;
  int64_t freeze_until_us;      /* 0 = frozen until unfreeze (when frozen) */
  int substeps;
  float *work;
  uint64_t rng;
  /* message storage */
  double q[SIM_NJ], qd[SIM_NJ];
  char pnames[MAX_PTS][SIM_FULLNAME_MAX], lnames[MAX_PTS][SIM_FULLNAME_MAX];
  char *pname_ptr[MAX_PTS], *lname_ptr[MAX_PTS];
  double pts[MAX_PTS][3], ld[MAX_PTS][3], lv[MAX_PTS][3];
  double *pts_ptr[MAX_PTS], *ld_ptr[MAX_PTS], *lv_ptr[MAX_PTS];
  char *bname_ptr[SIM_MAX_BLOCKS];
  double bp[SIM_MAX_BLOCKS][3], bq[SIM_MAX_BLOCKS][4];
  double *bp_ptr[SIM_MAX_BLOCKS], *bq_ptr[SIM_MAX_BLOCKS];
};

/* The blocks of the scene file and the gripper of [sim] gripper, in the arm's world, the palm
 * at the true tool pose. Neither: nothing is built. */
static int world_blocks(sim_world_t *w, char *err, size_t errlen)
{
  if (sim_blocks_load(&w->bscene, w->cfg.scene_path, err, errlen) != 0) return -1;
  bool grip = w->cfg.gripper == SIM_GRIPPER_PARALLEL;
  if (w->bscene.nblocks == 0 && !grip) return 0;
  sim_tf_t T_WT;
  sim_arm_true_tool(w->arm, &T_WT, NULL, NULL);
  w->blocks = sim_blocks_create(sim_arm_world(w->arm), &w->bscene, grip ? &w->cfg.grip : NULL, &T_WT);
  if (!w->blocks) {
    snprintf(err, errlen, "%s: invalid blocks or [gripper] parameters (see the log)", w->cfg.scene_path);
    return -1;
  }
  for (int i = 0; i < SIM_MAX_BLOCKS; i++) {
    w->bname_ptr[i] = w->bscene.block[i].name;
    w->bp_ptr[i] = w->bp[i];
    w->bq_ptr[i] = w->bq[i];
  }
  return 0;
}

/* The scene's cavities, tested against the tool's plate every physics step. */
static int world_cavities(sim_world_t *w, char *err, size_t errlen)
{
  sim_cavities_scene_t cs;
  if (sim_cavities_load(&cs, w->cfg.scene_path, err, errlen) != 0) return -1;
  w->cavities = sim_cavities_create(&cs, &w->scene, err, errlen);
  if (!w->cavities && cs.ncav > 0) {
    char why[200];
    snprintf(why, sizeof why, "%s", err);
    snprintf(err, errlen, "%s: %s", w->cfg.scene_path, why);
    return -1;
  }
  return 0;
}

sim_world_t *sim_world_create(const char *config_path, const char *const *overrides,
                              int noverrides, char *err, size_t errlen)
{
  sim_world_t *w = calloc(1, sizeof *w);
  if (!w) {
    snprintf(err, errlen, "out of memory");
    return NULL;
  }
  if (sim_config_load(&w->cfg, config_path, overrides, noverrides, err, errlen) != 0) goto fail;
  if (sim_scene_load(&w->scene, w->cfg.scene_path, overrides, noverrides, err, errlen) != 0) goto fail;
  for (int i = 0; i < 2; i++)
    if (sim_camera_load(&w->cam[i], w->cfg.cameras_path, i, overrides, noverrides, err, errlen) != 0)
      goto fail;
  w->arm = sim_arm_create(&w->cfg.arm);
  if (!w->arm) {
    snprintf(err, errlen, "%s: [arm]: invalid arm parameters (see the log)", config_path ? config_path : "(defaults)");
    goto fail;
  }
  sim_arm_set_backlash(w->arm, w->cfg.backlash_deg * M_PI / 180);
  if (world_blocks(w, err, errlen) != 0) goto fail;
  if (world_cavities(w, err, errlen) != 0) goto fail;
  sim_ctrl_init(&w->ctrl, &w->cfg.ctrl, sim_arm_params(w->arm));
  w->substeps = w->cfg.physics_hz / (int)w->cfg.ctrl.rate_hz;
  int npx = w->cam[0].cfg.width * w->cam[0].cfg.height, n1 = w->cam[1].cfg.width * w->cam[1].cfg.height;
  w->work = malloc(sizeof(float) * (size_t)(npx > n1 ? npx : n1));
  if (!w->work) {
    snprintf(err, errlen, "out of memory");
    goto fail;
  }
  w->rng = (uint64_t)w->cfg.seed * 0x9E3779B97F4A7C15ull + 1;
  w->start_utime = he_utime_now();
  for (int i = 0; i < MAX_PTS; i++) {
    w->pname_ptr[i] = w->pnames[i];
    w->lname_ptr[i] = w->lnames[i];
    w->pts_ptr[i] = w->pts[i];
    w->ld_ptr[i] = w->ld[i];
    w->lv_ptr[i] = w->lv[i];
  }
  /* the controller takes its reference from the first reading */
  double m[SIM_NJ], qd[SIM_NJ];
  sim_arm_motor_q(w->arm, m, NULL);
  sim_ctrl_update(&w->ctrl, 0, m, false, qd);
  sim_arm_command(w->arm, qd);
  return w;
fail:
  sim_world_destroy(w);
  return NULL;
}

void sim_world_destroy(sim_world_t *w)
{
  if (!w) return;
  sim_blocks_destroy(w->blocks);   /* its bodies live in the arm's world */
  sim_cavities_destroy(w->cavities);
  sim_arm_destroy(w->arm);
  free(w->work);
  free(w);
}

const sim_config_t *sim_world_config(const sim_world_t *w) { return &w->cfg; }
sim_config_t *sim_world_config_mut(sim_world_t *w) { return &w->cfg; }
sim_arm_t *sim_world_arm(sim_world_t *w) { return w->arm; }
sim_ctrl_t *sim_world_ctrl(sim_world_t *w) { return &w->ctrl; }
const sim_scene_t *sim_world_scene(const sim_world_t *w) { return &w->scene; }
sim_camera_t *sim_world_camera(sim_world_t *w, int i) { return &w->cam[i]; }
int64_t sim_world_time_us(const sim_world_t *w) { return w->t_us; }
int64_t sim_world_utime(const sim_world_t *w) { return w->start_utime + w->t_us; }
void sim_world_set_start_utime(sim_world_t *w, int64_t utime) { w->start_utime = utime; }
int64_t sim_world_control_period_us(const sim_world_t *w) { return (int64_t)(1e6 / w->cfg.ctrl.rate_hz + 0.5); }

/* The tool's plate inside a cavity's wall after a step: the arm is held there from now on (a
 * jam: the motion into the wall stops; the arm is driven, not pushed back by the contact). */
static void check_cavities(sim_world_t *w)
{
  if (!w->cavities || w->jammed) return;
  sim_tf_t T_WT;
  sim_arm_true_tool(w->arm, &T_WT, NULL, NULL);
  if (!sim_cavities_contact(w->cavities, &T_WT, &w->jam)) return;
  w->jammed = true;
  sim_arm_set_frozen(w->arm, true);
  w->freeze_until_us = 0;
  he_warn("the tool jammed: its plate is %.3f mm inside the wall %s with the tool at (%.2f, %.2f, "
          "%.2f) mm; the arm is held there", w->jam.depth_mm, w->jam.wall, T_WT.p[0], T_WT.p[1],
          T_WT.p[2]);
}

/* One ODE step of the arm's world; the blocks and the gripper move in it, the palm following
 * the arm's true tool pose. */
static void physics_step(sim_world_t *w, double dt)
{
  if (!w->blocks) {
    sim_arm_step(w->arm, dt);
    check_cavities(w);
    return;
  }
  sim_tf_t T_WT;
  sim_arm_true_tool(w->arm, &T_WT, NULL, NULL);
  sim_blocks_palm(w->blocks, &T_WT);
  sim_blocks_prepare(w->blocks, dt);
  sim_arm_step(w->arm, dt);
  sim_blocks_finish(w->blocks);
  check_cavities(w);
}

void sim_world_advance(sim_world_t *w)
{
  if (w->jammed) sim_arm_set_frozen(w->arm, true);   /* an UNFREEZE does not free a jam */
  if (sim_arm_frozen(w->arm) && w->freeze_until_us > 0 && w->t_us >= w->freeze_until_us) {
    sim_arm_set_frozen(w->arm, false);
    he_info("arm unfrozen (freeze time over)");
  }
  double m[SIM_NJ], qd[SIM_NJ];
  sim_arm_motor_q(w->arm, m, NULL);
  sim_ctrl_update(&w->ctrl, w->t_us, m, sim_arm_frozen(w->arm), qd);
  sim_arm_command(w->arm, qd);
  double dt = 1.0 / w->cfg.physics_hz;
  for (int i = 0; i < w->substeps; i++) physics_step(w, dt);
  w->t_us += sim_world_control_period_us(w);
}

int sim_world_gripper(sim_world_t *w, bool close, char *why, size_t whylen)
{
  if (w->cfg.gripper != SIM_GRIPPER_PARALLEL) {
    snprintf(why, whylen, "the tool has no gripper ([sim] gripper = none)");
    return -1;
  }
  sim_blocks_grip(w->blocks, close);
  he_info("gripper %s", close ? "closing" : "opening");
  return 0;
}

const sim_blocks_t *sim_world_blocks(const sim_world_t *w) { return w->blocks; }

bool sim_world_jammed(const sim_world_t *w, sim_cavity_contact_t *jam)
{
  if (jam && w->jammed) *jam = w->jam;
  return w->jammed;
}

int sim_world_twist(sim_world_t *w, const handeye_twist_t *t, char *why, size_t whylen)
{
  return sim_ctrl_twist(&w->ctrl, t, w->t_us, why, whylen);
}

/* CMD_OCCLUDE on camera cam (-1 = both). */
static int occlude(sim_world_t *w, const handeye_sim_control_t *m, int cam, char *why,
                   size_t whylen)
{
  bool sane = true;
  for (int k = 0; k < 4; k++) sane = sane && m->rect_px[k] > -100000 && m->rect_px[k] < 100000;
  if (!sane || m->rect_px[2] <= 0 || m->rect_px[3] <= 0 || !(m->value >= 0 && m->value <= 255)) {
    snprintf(why, whylen, "occlusion needs |rect_px| < 100000, width, height > 0 and value (grey) in [0, 255]");
    return -1;
  }
  for (int i = 0; i < 2; i++) {
    if (cam != -1 && cam != i) continue;
    if (w->cam[i].nocc >= SIM_MAX_OCCLUSIONS) {
      snprintf(why, whylen, "camera %d already has %d occlusions", i, SIM_MAX_OCCLUSIONS);
      return -1;
    }
  }
  for (int i = 0; i < 2; i++) {
    if (cam != -1 && cam != i) continue;
    sim_occlusion_t *o = &w->cam[i].occ[w->cam[i].nocc++];
    o->x = m->rect_px[0]; o->y = m->rect_px[1]; o->w = m->rect_px[2]; o->h = m->rect_px[3];
    o->grey = m->value;
  }
  he_info("occlusion %dx%d at (%d, %d) on camera %d", m->rect_px[2], m->rect_px[3], m->rect_px[0],
          m->rect_px[1], cam);
  return 0;
}

/* The commands on the cameras: MOVE_CAMERA (camera 0 or 1), RESET_CAMERAS, OCCLUDE and
 * CLEAR_OCCLUSION (0, 1 or -1 = both). */
static int camera_command(sim_world_t *w, const handeye_sim_control_t *m, char *why,
                          size_t whylen)
{
  int cam = m->camera;
  bool one = cam == 0 || cam == 1, any = one || cam == -1;
  switch (m->command) {
  case HANDEYE_SIM_CONTROL_T_CMD_MOVE_CAMERA:
    if (!one) break;
    sim_camera_move(&w->cam[cam], m->dp_mm, m->drot_rad);
    he_info("camera %d moved by (%.1f, %.1f, %.1f) mm, rotation (%.4f, %.4f, %.4f) rad", cam,
            m->dp_mm[0], m->dp_mm[1], m->dp_mm[2], m->drot_rad[0], m->drot_rad[1], m->drot_rad[2]);
    return 0;
  case HANDEYE_SIM_CONTROL_T_CMD_RESET_CAMERAS:
    for (int i = 0; i < 2; i++) sim_camera_reset(&w->cam[i]);
    he_info("cameras back at their configured true poses");
    return 0;
  case HANDEYE_SIM_CONTROL_T_CMD_OCCLUDE:
    if (!any) break;
    return occlude(w, m, cam, why, whylen);
  case HANDEYE_SIM_CONTROL_T_CMD_CLEAR_OCCLUSION:
    if (!any) break;
    for (int i = 0; i < 2; i++)
      if (cam == -1 || cam == i) w->cam[i].nocc = 0;
    he_info("occlusions cleared on camera %d", cam);
    return 0;
  }
  snprintf(why, whylen, "command %d: camera %d is not allowed", m->command, cam);
  return -1;
}

/* v in [0, hi]; else why says "<what> v outside [0, hi] <unit>". */
static bool value_ok(double v, double hi, const char *what, const char *unit, char *why,
                     size_t whylen)
{
  if (v >= 0 && v <= hi) return true;
  snprintf(why, whylen, "%s %g outside [0, %g] %s", what, v, hi, unit);
  return false;
}

/* The commands on the arm and the images: SET_NOISE, FREEZE_ARM, UNFREEZE_ARM, SET_BACKLASH,
 * SET_DELAY, SET_TRUTH. */
static int setting_command(sim_world_t *w, const handeye_sim_control_t *m, char *why,
                           size_t whylen)
{
  double v = m->value;
  switch (m->command) {
  case HANDEYE_SIM_CONTROL_T_CMD_SET_NOISE:
    if (!value_ok(v, 100, "noise sigma", "grey levels", why, whylen)) return -1;
    w->cfg.render.noise_sigma = v;
    he_info("image noise sigma %.2f", v);
    return 0;
  case HANDEYE_SIM_CONTROL_T_CMD_FREEZE_ARM:
    if (!value_ok(v, 3600, "freeze time", "s", why, whylen)) return -1;
    sim_arm_set_frozen(w->arm, true);
    w->freeze_until_us = v > 0 ? w->t_us + (int64_t)(v * 1e6) : 0;
    he_warn("arm frozen (%s)", v > 0 ? "for a while" : "until unfreeze");
    return 0;
  case HANDEYE_SIM_CONTROL_T_CMD_UNFREEZE_ARM:
    sim_arm_set_frozen(w->arm, false);
    he_info("arm unfrozen");
    return 0;
  case HANDEYE_SIM_CONTROL_T_CMD_SET_BACKLASH:
    if (!value_ok(v, 0.2, "backlash", "rad", why, whylen)) return -1;
    sim_arm_set_backlash(w->arm, v);
    he_info("joint backlash %.4f rad", v);
    return 0;
  case HANDEYE_SIM_CONTROL_T_CMD_SET_DELAY:
    if (!(v >= 0 && v <= SIM_MAX_DELAY_FRAMES) || v != (int)v) {
      snprintf(why, whylen, "delay %g is not an integer in [0, %d] frames", v, SIM_MAX_DELAY_FRAMES);
      return -1;
    }
    w->cfg.frame_delay = (int)v;
    he_info("extra image delay %d frames", w->cfg.frame_delay);
    return 0;
  case HANDEYE_SIM_CONTROL_T_CMD_SET_TRUTH:
    w->cfg.publish_truth = v != 0;
    he_info("HANDEYE_SIM_TRUTH %s", w->cfg.publish_truth ? "on" : "off");
    return 0;
  }
  snprintf(why, whylen, "unknown command %d", m->command);
  return -1;
}

int sim_world_sim_control(sim_world_t *w, const handeye_sim_control_t *m, char *why, size_t whylen)
{
  if (he_validate_sim_control(m, why, whylen) != 0) return -1;
  switch (m->command) {
  case HANDEYE_SIM_CONTROL_T_CMD_MOVE_CAMERA:
  case HANDEYE_SIM_CONTROL_T_CMD_RESET_CAMERAS:
  case HANDEYE_SIM_CONTROL_T_CMD_OCCLUDE:
  case HANDEYE_SIM_CONTROL_T_CMD_CLEAR_OCCLUSION:
    return camera_command(w, m, why, whylen);
  default:
    return setting_command(w, m, why, whylen);
  }
}

void sim_world_tool_reported(sim_world_t *w, sim_tf_t *T_WT)
{
  double m[SIM_NJ];
  sim_arm_motor_q(w->arm, m, NULL);
  sim_arm_fk(sim_arm_params(w->arm), m, T_WT, NULL, NULL);
}

void sim_world_tool_true(sim_world_t *w, sim_tf_t *T_WT) { sim_arm_true_tool(w->arm, T_WT, NULL, NULL); }

void sim_world_arm_state(sim_world_t *w, handeye_arm_state_t *m, int64_t seq)
{
  memset(m, 0, sizeof *m);
  m->utime = sim_world_utime(w);
  m->seq = seq;
  m->njoints = SIM_NJ;
  sim_arm_motor_q(w->arm, w->q, w->qd);
  m->q_rad = w->q;
  m->qd_radps = w->qd;
  sim_tf_t T;
  double J[36];
  sim_arm_fk(sim_arm_params(w->arm), w->q, &T, J, NULL);
  memcpy(m->tool_p_mm, T.p, sizeof T.p);
  he_R_to_quat(m->tool_q, T.R);
  for (int r = 0; r < 6; r++) {
    double s = 0;
    for (int c = 0; c < SIM_NJ; c++) s += J[r * 6 + c] * w->qd[c];
    if (r < 3) m->tool_v_mmps[r] = s; else m->tool_w_radps[r - 3] = s;
  }
  const sim_ctrl_t *c = &w->ctrl;
  m->mode = c->mode;
  m->state = c->state;
  m->move_done = c->move_done;
  m->last_twist_utime = c->last_twist_utime;
  m->twists_accepted = c->accepted;
  m->twists_rejected = c->rejected;
  sim_gripper_state_t g;
  sim_blocks_gripper(w->blocks, &g, NULL);
  m->gripper_present = w->cfg.gripper == SIM_GRIPPER_PARALLEL;
  m->gripper_width_mm = g.width_mm;
  m->gripper_close_cmd = g.close_cmd;
  m->gripper_closed = g.closed;
  m->gripper_holding = g.holding;
}

/* The blocks' and the gripper's part of SIM_TRUTH. */
static void truth_blocks(sim_world_t *w, handeye_sim_truth_t *m)
{
  m->nblocks = sim_blocks_count(w->blocks);
  for (int i = 0; i < m->nblocks; i++) {
    sim_tf_t T;
    sim_blocks_pose(w->blocks, i, &T, NULL, NULL);
    memcpy(w->bp[i], T.p, sizeof T.p);
    he_R_to_quat(w->bq[i], T.R);
  }
  m->block_names = w->bname_ptr;
  m->block_p_mm = w->bp_ptr;
  m->block_q = w->bq_ptr;
  sim_gripper_state_t g;
  sim_tf_t T_WG;
  sim_blocks_gripper(w->blocks, &g, &T_WG);
  m->gripper_present = w->cfg.gripper == SIM_GRIPPER_PARALLEL;
  memcpy(m->gripper_p_mm, T_WG.p, sizeof T_WG.p);
  he_R_to_quat(m->gripper_q, T_WG.R);
  m->gripper_width_mm = g.width_mm;
  m->gripper_holding = g.holding;
}

void sim_world_truth(sim_world_t *w, handeye_sim_truth_t *m, int64_t seq, int64_t image_seq)
{
  memset(m, 0, sizeof *m);
  m->utime = sim_world_utime(w);
  m->seq = seq;
  m->image_seq = image_seq;
  sim_tf_t T;
  sim_arm_true_tool(w->arm, &T, NULL, NULL);
  memcpy(m->tool_p_mm, T.p, sizeof T.p);
  he_R_to_quat(m->tool_q, T.R);
  m->npoints = sim_scene_points(&w->scene, &T, w->pnames, w->pts, MAX_PTS);
  m->point_names = w->pname_ptr;
  m->points_mm = w->pts_ptr;
  m->nlines = sim_scene_lines(&w->scene, &T, w->lnames, w->ld, w->lv, MAX_PTS);
  m->line_names = w->lname_ptr;
  m->line_d_mm = w->ld_ptr;
  m->line_v = w->lv_ptr;
  for (int i = 0; i < 2; i++) {
    const sim_camera_t *c = &w->cam[i];
    memcpy(m->cam_c_mm[i], c->c, sizeof c->c);
    he_R_to_quat(m->cam_q[i], c->R);
    m->cam_fx_px[i] = c->cfg.fx_px;
    m->cam_fy_px[i] = c->cfg.fy_px;
    m->cam_cx_px[i] = c->cfg.cx_px;
    m->cam_cy_px[i] = c->cfg.cy_px;
  }
  truth_blocks(w, m);
  m->tool_jammed = w->jammed;
  m->tool_jam_wall = w->jammed ? w->jam.wall : w->jam_none;
  m->tool_jam_depth_mm = w->jammed ? w->jam.depth_mm : 0;
}

#define GRIPPER_GREY 110.0
#define PALM_MM 10.0   /* the palm's thickness above the fingers' roots, mm */

/* A box of full edges e_mm whose centre is at c_G in the frame T. */
static sim_box_t box_at(const sim_tf_t *T, const double c_G[3], const double e_mm[3], double grey)
{
  sim_box_t b = {.T = *T, .grey = grey};
  sim_tf_apply(T, c_G, b.T.p);
  for (int d = 0; d < 3; d++) b.half_mm[d] = e_mm[d] / 2;
  return b;
}

/* The solid boxes in view: every block and, with a gripper, its fingers (where they are on
 * their slides: the gap's width and centre) and its palm. Returns the count. */
static int world_boxes(const sim_world_t *w, sim_box_t box[SIM_MAX_BOXES])
{
  int n = 0, nb = sim_blocks_count(w->blocks);
  for (int i = 0; i < nb && n < SIM_MAX_BOXES; i++) {
    sim_tf_t T;
    sim_blocks_pose(w->blocks, i, &T, NULL, NULL);
    const sim_block_params_t *p = &w->bscene.block[i];
    double up[3] = {0, 0, p->size_mm[2] / 2};
    box[n++] = box_at(&T, up, p->size_mm, p->grey);
  }
  if (w->cfg.gripper != SIM_GRIPPER_PARALLEL || n + 3 > SIM_MAX_BOXES) return n;
  sim_gripper_state_t st;
  sim_tf_t G;
  sim_blocks_gripper(w->blocks, &st, &G);
  const sim_gripper_params_t *g = &w->cfg.grip;
  for (int f = 0; f < 2; f++) {
    double side = f ? 1 : -1;
    double c_G[3] = {0, st.centre_mm + side * (st.width_mm + g->finger_mm[1]) / 2,
                     g->finger_mm[2] / 2};
    box[n++] = box_at(&G, c_G, g->finger_mm, GRIPPER_GREY);
  }
  double palm[3] = {g->finger_mm[0], g->max_width_mm + 2 * g->finger_mm[1], PALM_MM};
  double c_P[3] = {0, 0, g->finger_mm[2] + PALM_MM / 2};
  box[n++] = box_at(&G, c_P, palm, GRIPPER_GREY);
  return n;
}

int sim_world_render(sim_world_t *w, int i, uint8_t *img)
{
  sim_tf_t T;
  sim_arm_true_tool(w->arm, &T, NULL, NULL);
  sim_box_t box[SIM_MAX_BOXES];
  int n = world_boxes(w, box);
  return sim_camera_render_boxes(&w->cam[i], &w->scene, &T, box, n, &w->cfg.render, w->work, img,
                                 &w->rng);
}
