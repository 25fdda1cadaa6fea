/* test_validate — he/validate.h: every message type round-trips; truncated payloads, wrong
 * fingerprints, huge or negative length fields, NaN/inf, out-of-range enums and overlong strings
 * are all rejected cleanly, with a reason naming the field. Every payload handed to a decoder
 * lives in a malloc'd buffer of exactly its length, so the sanitizer build catches any over-read.
 * The link wraps malloc (-Wl,--wrap=malloc) to record the largest single allocation made by the
 * decoders, so "no huge allocation" is measured rather than assumed. */
#include "check_main.h"
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "he/validate.h"

/* ---- malloc wrap: largest single request since the last reset ---------------------------- */
void *__real_malloc(size_t n);
void *__wrap_malloc(size_t n);
static size_t g_max_malloc;
/* The largest allocation of the last decode_copy, measured around the decoder alone: Check's
 * assertions allocate copies of the source path (their size grows with the checkout's depth),
 * so nothing but the code under test may run between the reset and the reading. */
static size_t g_decode_malloc;
void *__wrap_malloc(size_t n)
{
  if (n > g_max_malloc) g_max_malloc = n;
  return __real_malloc(n);
}

/* ---- valid messages ---------------------------------------------------------------------- */
typedef union {
  handeye_stereo_image_t stereo_image;
  handeye_features_t features;
  handeye_twist_t twist;
  handeye_arm_state_t arm_state;
  handeye_skill_request_t skill_request;
  handeye_status_t status;
  handeye_heartbeat_t heartbeat;
  handeye_sim_truth_t sim_truth;
  handeye_sim_control_t sim_control;
  handeye_tracker_command_t tracker_command;
  handeye_ack_t ack;
  handeye_gripper_command_t gripper_command;
  handeye_calibration_t calibration;
} any_t;

enum { T_STEREO, T_FEATURES, T_TWIST, T_ARM, T_SKILL, T_STATUS, T_HEARTBEAT, T_TRUTH, T_SIMCTL, T_TRKCMD,
       T_ACK, T_GRIPCMD, T_CALIB, NTYPES };

/* Backing storage of the variable parts (rebuilt by every make_*). */
static uint8_t img_data[2][10 * 6];
static handeye_feature_t feats[70];
static char feat_names[70][24];
static double joints_q[16], joints_qd[16];
static double st_error[12];
static char *st_pnames[10], *st_lnames[6];
static double st_pts_rows[10][3], st_dirs_rows[6][3];
static double *st_pts[10], *st_dirs[6];
static char st_pname_buf[10][24], st_lname_buf[6][24];
static char *hb_names[20];
static char hb_name_buf[20][24];
static int64_t hb_values[20];
static char *tr_pnames[70], *tr_lnames[70];
static char tr_pname_buf[70][24], tr_lname_buf[70][24];
static double tr_pts_rows[70][3], tr_ld_rows[70][3], tr_lv_rows[70][3];
static double *tr_pts[70], *tr_ld[70], *tr_lv[70];
static char long_str[HE_TASK_MAX + 8];
static char empty[] = "";

static void make_stereo(any_t *a)
{
  handeye_stereo_image_t *m = &a->stereo_image;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 7;
  m->source = "plant_sim";
  for (int i = 0; i < 2; i++) {
    handeye_camera_image_t *im = &m->images[i];
    im->camera = (int8_t)i;
    im->width = 8;
    im->height = 6;
    im->stride = 10;
    im->pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
    im->size = 60;
    for (int k = 0; k < 60; k++) img_data[i][k] = (uint8_t)(k * 3 + i);
    im->data = img_data[i];
  }
}

static void make_features_n(any_t *a, int n)
{
  handeye_features_t *m = &a->features;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 42;
  m->process_us = 900;
  m->nfeatures = n;
  m->features = feats;
  for (int i = 0; i < n; i++) {
    handeye_feature_t *f = &feats[i];
    memset(f, 0, sizeof *f);
    snprintf(feat_names[i], sizeof feat_names[i], "target.f%d", i);
    f->name = feat_names[i];
    f->kind = (int8_t)(i % 2);
    for (int c = 0; c < 2; c++) {
      f->status[c] = HANDEYE_FEATURE_T_STATUS_OK;
      f->u_px[c] = 100.5 + i + c;
      f->v_px[c] = 200.25 - i;
      f->nx[c] = 0.6;
      f->ny[c] = 0.8;
      f->d_px[c] = 10.0 * i;
      f->sigma_px[c] = 0.05;
    }
    f->cmd_sender = i == 1 ? "handeyed:77" : empty;   /* one commanded, the others not */
    f->cmd_seq = i == 1 ? 12 : 0;
  }
}

static void make_features(any_t *a) { make_features_n(a, 3); }

static void make_twist(any_t *a)
{
  handeye_twist_t *m = &a->twist;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 3;
  m->image_utime = 1699999999950000;
  m->mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
  m->v_mmps[0] = 10;
  m->v_mmps[1] = -5;
  m->v_mmps[2] = 1;
  m->w_radps[0] = 0.01;
  m->w_radps[1] = 0.02;
  m->w_radps[2] = -0.03;
  m->a_mm[0] = 350;
  m->a_mm[2] = 170;
  m->granularity_s = 0.3;
}

static void make_arm_n(any_t *a, int n)
{
  handeye_arm_state_t *m = &a->arm_state;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 11;
  m->njoints = n;
  for (int i = 0; i < n; i++) {
    joints_q[i] = 0.1 * i;
    joints_qd[i] = -0.01 * i;
  }
  m->q_rad = joints_q;
  m->qd_radps = joints_qd;
  m->tool_p_mm[0] = 400;
  m->tool_p_mm[2] = 300;
  m->tool_q[0] = 1;
  m->mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
  m->state = HANDEYE_ARM_STATE_T_STATE_MOVING;
  m->move_done = 0;
  m->last_twist_utime = 1699999999900000;
  m->twists_accepted = 100;
  m->twists_rejected = 2;
}

static void make_arm(any_t *a) { make_arm_n(a, 6); }

static void make_skill(any_t *a)
{
  handeye_skill_request_t *m = &a->skill_request;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->sender = "handeye-cli:1:ab";
  m->seq = 3;
  m->id = 5;
  m->command = HANDEYE_SKILL_REQUEST_T_CMD_SKILL;
  m->skill = HANDEYE_SKILL_REQUEST_T_SKILL_POSITION;
  m->p = "target.tl";
  m->s = "tool.bl";
  m->t = empty;
  m->l = empty;
  m->m = empty;
  m->x = empty;
  m->k1 = 0.5;
  m->tolerance_px = 0.5;
  m->dwell_s = 1;
  m->timeout_s = 30;
  m->approach = 1;
  m->task_text = "position target.tl tool.bl\n";
  m->move_mm[0] = 5;
  m->move_rot_rad[2] = 0.1;
}

static void make_status_n(any_t *a, int ne, int np, int nl)
{
  handeye_status_t *m = &a->status;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 99;
  m->image_utime = 1699999999950000;
  m->request_id = 5;
  m->state = HANDEYE_STATUS_T_STATE_RUNNING;
  m->fault = HANDEYE_STATUS_T_FAULT_NONE;
  m->skill = HANDEYE_SKILL_REQUEST_T_SKILL_POSE;
  m->step = 0;
  m->nsteps = 2;
  m->step_name = "approach";
  m->nerror = ne;
  for (int i = 0; i < ne; i++) st_error[i] = 0.001 * (i + 1);
  m->error = st_error;
  m->error_norm = 0.01;
  m->error_px = 3.5;
  m->cond_j = 12;
  m->sigma_min = 0.1;
  m->npoints = np;
  m->point_names = st_pnames;
  m->points_mm = st_pts;
  for (int i = 0; i < np; i++) {
    snprintf(st_pname_buf[i], sizeof st_pname_buf[i], "target.p%d", i);
    st_pnames[i] = st_pname_buf[i];
    st_pts[i] = st_pts_rows[i];
    st_pts_rows[i][0] = 350;
    st_pts_rows[i][1] = 10.0 * i;
    st_pts_rows[i][2] = 100;
  }
  m->nlines = nl;
  m->line_names = st_lnames;
  m->line_dirs = st_dirs;
  for (int i = 0; i < nl; i++) {
    snprintf(st_lname_buf[i], sizeof st_lname_buf[i], "target.l%d", i);
    st_lnames[i] = st_lname_buf[i];
    st_dirs[i] = st_dirs_rows[i];
    st_dirs_rows[i][0] = 0;
    st_dirs_rows[i][1] = 1;
    st_dirs_rows[i][2] = 0;
  }
  m->twist_v_mmps[0] = 1;
  m->twist_w_radps[2] = 0.01;
  m->latency_ms = 40;
  m->compute_us = 120;
  m->rejected_features = 1;
  m->missing = "tool.bl@cam0";
  m->message = "running";
}

static void make_status(any_t *a) { make_status_n(a, 3, 2, 2); }

static void make_heartbeat_n(any_t *a, int n)
{
  handeye_heartbeat_t *m = &a->heartbeat;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 12;
  m->process = "handeyed";
  m->pid = 1234;
  m->health = HANDEYE_HEARTBEAT_T_HEALTH_WARN;
  m->detail = "stale features";
  m->ncounters = n;
  m->counter_names = hb_names;
  m->counter_values = hb_values;
  for (int i = 0; i < n; i++) {
    snprintf(hb_name_buf[i], sizeof hb_name_buf[i], "counter%d", i);
    hb_names[i] = hb_name_buf[i];
    hb_values[i] = 1000 + i;
  }
}

static void make_heartbeat(any_t *a) { make_heartbeat_n(a, 3); }

static void make_truth_n(any_t *a, int np, int nl)
{
  handeye_sim_truth_t *m = &a->sim_truth;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 8;
  m->image_seq = -1;
  m->tool_jam_wall = "";
  m->tool_p_mm[0] = 400;
  m->tool_q[0] = 1;
  m->npoints = np;
  m->point_names = tr_pnames;
  m->points_mm = tr_pts;
  for (int i = 0; i < np; i++) {
    snprintf(tr_pname_buf[i], sizeof tr_pname_buf[i], "target.c%d", i);
    tr_pnames[i] = tr_pname_buf[i];
    tr_pts[i] = tr_pts_rows[i];
    tr_pts_rows[i][0] = 350;
    tr_pts_rows[i][1] = i;
    tr_pts_rows[i][2] = 50;
  }
  m->nlines = nl;
  m->line_names = tr_lnames;
  m->line_d_mm = tr_ld;
  m->line_v = tr_lv;
  for (int i = 0; i < nl; i++) {
    snprintf(tr_lname_buf[i], sizeof tr_lname_buf[i], "target.e%d", i);
    tr_lnames[i] = tr_lname_buf[i];
    tr_ld[i] = tr_ld_rows[i];
    tr_lv[i] = tr_lv_rows[i];
    tr_ld_rows[i][0] = 350;
    tr_ld_rows[i][1] = -45;
    tr_ld_rows[i][2] = 50;
    tr_lv_rows[i][0] = 0;
    tr_lv_rows[i][1] = 0.6;
    tr_lv_rows[i][2] = 0.8;
  }
  for (int c = 0; c < 2; c++) {
    m->cam_c_mm[c][0] = 1000;
    m->cam_c_mm[c][1] = c ? -125 : 125;
    m->cam_c_mm[c][2] = 200;
    m->cam_q[c][0] = 0.5;
    m->cam_q[c][1] = 0.5;
    m->cam_q[c][2] = -0.5;
    m->cam_q[c][3] = 0.5;
    m->cam_fx_px[c] = c ? 727.3 : 1136.4;
    m->cam_fy_px[c] = m->cam_fx_px[c];
    m->cam_cx_px[c] = 319.5;
    m->cam_cy_px[c] = 239.5;
  }
}

static char *tr_bnames[1] = {"a"};
static double tr_bp_rows[1][3], tr_bq_rows[1][4];
static double *tr_bp[1] = {tr_bp_rows[0]}, *tr_bq[1] = {tr_bq_rows[0]};

/* One block, held by a gripper. */
static void make_truth(any_t *a)
{
  make_truth_n(a, 4, 2);
  handeye_sim_truth_t *m = &a->sim_truth;
  m->nblocks = 1;
  m->block_names = tr_bnames;
  m->block_p_mm = tr_bp;
  m->block_q = tr_bq;
  static const double p[3] = {330, -100, 40}, q[4] = {0.9961947, 0, 0, 0.0871557};   /* 10 deg yaw */
  memcpy(tr_bp_rows[0], p, sizeof p);
  memcpy(tr_bq_rows[0], q, sizeof q);
  m->gripper_present = 1;
  m->gripper_p_mm[0] = 330;
  m->gripper_p_mm[2] = 50;
  m->gripper_q[0] = 1;
  m->gripper_width_mm = 39.8;
  m->gripper_holding = 0;
}

static void make_simctl(any_t *a)
{
  handeye_sim_control_t *m = &a->sim_control;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->sender = "handeye-perturb:2:cd";
  m->seq = 1;
  m->id = 9;
  m->command = HANDEYE_SIM_CONTROL_T_CMD_MOVE_CAMERA;
  m->camera = 1;
  m->dp_mm[0] = 21;
  m->drot_rad[2] = 0.0436;
  m->rect_px[2] = 10;
  m->rect_px[3] = 10;
  m->value = 0;
}

static void make_trkcmd(any_t *a)
{
  handeye_tracker_command_t *m = &a->tracker_command;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->sender = "handeye-view:3:ef";
  m->seq = 40;
  m->id = 3;
  m->command = HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER;
  m->name = "target.tl";
  m->camera = 0;
  m->x_px[0] = 300;
  m->y_px[0] = 200;
  m->angle_rad[0] = 0;
  m->angle_rad[1] = 1.5708;
}

static void make_gripcmd(any_t *a)
{
  handeye_gripper_command_t *m = &a->gripper_command;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->sender = "handeye-gripper:4:ab";
  m->seq = 2;
  m->id = 1;
  m->command = HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE;
}

static void make_ack(any_t *a)
{
  handeye_ack_t *m = &a->ack;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->process = "handeye-tracker";
  m->channel = "HANDEYE_TRACKER_COMMAND";
  m->sender = "handeye-view:3:ef";
  m->seq = 40;
  m->result = HANDEYE_ACK_T_RESULT_APPLIED;
  m->message = "corner target.tl camera 0 placed";
}

static void make_calib(any_t *a)
{
  handeye_calibration_t *m = &a->calibration;
  memset(m, 0, sizeof *m);
  m->utime = 1700000000000000;
  m->seq = 12;
  m->online = 1;
  const double R[9] = {0, 1, 0, 0, 0, -1, -1, 0, 0};
  for (int i = 0; i < 2; i++) {
    m->width[i] = 640;
    m->height[i] = 480;
    m->fx_px[i] = m->fy_px[i] = i ? 727.3 : 1136.4;
    m->cx_px[i] = 319.5;
    m->cy_px[i] = 239.5;
    m->c_mm[i][0] = 1000;
    m->c_mm[i][1] = i ? 125 : -125;
    m->c_mm[i][2] = 200;
    memcpy(m->R[i], R, sizeof R);
    m->drift_mm[i] = 21.2 * i;
    m->rms_px[i] = 0.01;
    m->cond[i] = 420;
    m->window[i] = 40;
    m->updates[i] = 2 * i;
  }
  m->event = "camera 1: switch 2";
}

/* ---- per-type operations ----------------------------------------------------------------- */
typedef struct {
  const char *name;
  void (*make)(any_t *);
  int (*encode)(void *buf, int maxlen, const any_t *m);
  int (*size)(const any_t *m);
  int (*decode)(const void *buf, size_t len, any_t *out, char *why, size_t whylen);
  int (*validate)(const any_t *m, char *why, size_t whylen);
  void (*cleanup)(any_t *m);
} type_ops_t;

#define OPS(nm, type, field)                                                                                 \
  static int enc_##nm(void *b, int max, const any_t *m) { return handeye_##type##_encode(b, 0, max, &m->field); } \
  static int sz_##nm(const any_t *m) { return handeye_##type##_encoded_size(&m->field); }                   \
  static int dec_##nm(const void *b, size_t l, any_t *o, char *w, size_t wl)                                  \
  {                                                                                                           \
    return he_decode_##nm(b, l, &o->field, w, wl);                                                            \
  }                                                                                                           \
  static int val_##nm(const any_t *m, char *w, size_t wl) { return he_validate_##nm(&m->field, w, wl); }     \
  static void cln_##nm(any_t *m) { handeye_##type##_decode_cleanup(&m->field); }

OPS(stereo_image, stereo_image_t, stereo_image)
OPS(features, features_t, features)
OPS(twist, twist_t, twist)
OPS(arm_state, arm_state_t, arm_state)
OPS(skill_request, skill_request_t, skill_request)
OPS(status, status_t, status)
OPS(heartbeat, heartbeat_t, heartbeat)
OPS(sim_truth, sim_truth_t, sim_truth)
OPS(sim_control, sim_control_t, sim_control)
OPS(tracker_command, tracker_command_t, tracker_command)
OPS(ack, ack_t, ack)
OPS(gripper_command, gripper_command_t, gripper_command)
OPS(calibration, calibration_t, calibration)

#define T(nm, mk) {#nm "_t", mk, enc_##nm, sz_##nm, dec_##nm, val_##nm, cln_##nm}
static const type_ops_t types[NTYPES] = {
    T(stereo_image, make_stereo), T(features, make_features), T(twist, make_twist),
    T(arm_state, make_arm),       T(skill_request, make_skill), T(status, make_status),
    T(heartbeat, make_heartbeat), T(sim_truth, make_truth),    T(sim_control, make_simctl),
    T(tracker_command, make_trkcmd), T(ack, make_ack), T(gripper_command, make_gripcmd),
    T(calibration, make_calib)};

/* Encodes *m into a fresh malloc'd buffer of exactly its size. */
static uint8_t *encode(int t, const any_t *m, size_t *len)
{
  int n = types[t].size(m);
  ck_assert_int_gt(n, 8);
  uint8_t *b = malloc((size_t)n);
  ck_assert_ptr_nonnull(b);
  ck_assert_int_eq(types[t].encode(b, n, m), n);
  *len = (size_t)n;
  return b;
}

/* The valid sample of type t in *m, encoded (the caller frees the buffer). */
static uint8_t *make_encoded(int t, any_t *m, size_t *len)
{
  types[t].make(m);
  return encode(t, m, len);
}

/* Decodes a copy of buf[0..len) held in its own exact-size allocation (so over-reads trip ASan). */
static int decode_copy(int t, const uint8_t *buf, size_t len, any_t *out, char *why, size_t wl)
{
  uint8_t *c = malloc(len ? len : 1);
  ck_assert_ptr_nonnull(c);
  if (len) memcpy(c, buf, len);
  why[0] = 0;
  g_max_malloc = 0;
  int rc = types[t].decode(c, len, out, why, wl);
  g_decode_malloc = g_max_malloc;
  free(c);
  return rc;
}

static uint32_t get_u32(const uint8_t *b, size_t off)
{
  return ((uint32_t)b[off] << 24) | ((uint32_t)b[off + 1] << 16) | ((uint32_t)b[off + 2] << 8) | b[off + 3];
}

static void put_u32(uint8_t *b, size_t off, uint32_t v)
{
  b[off] = (uint8_t)(v >> 24);
  b[off + 1] = (uint8_t)(v >> 16);
  b[off + 2] = (uint8_t)(v >> 8);
  b[off + 3] = (uint8_t)v;
}

/* ---- round trip -------------------------------------------------------------------------- */
START_TEST(test_validate__valid_message_round_trips)
{
  int t = _i;
  any_t m, out;
  char why[256];
  types[t].make(&m);
  ck_assert_msg(types[t].validate(&m, why, sizeof why) == 0, "%s: valid message rejected: %s", types[t].name, why);
  size_t len;
  uint8_t *b = encode(t, &m, &len);
  int rc = decode_copy(t, b, len, &out, why, sizeof why);
  ck_assert_msg(rc == HE_OK, "%s: decode of a valid payload failed (%d): %s", types[t].name, rc, why);
  size_t len2;
  uint8_t *b2 = encode(t, &out, &len2);
  ck_assert_uint_eq(len2, len);
  ck_assert_msg(memcmp(b, b2, len) == 0, "%s: re-encoded bytes differ", types[t].name);
  types[t].cleanup(&out);
  free(b);
  free(b2);
}
END_TEST

/* ---- truncation -------------------------------------------------------------------------- */
START_TEST(test_validate__truncated_payloads_rejected)
{
  int t = _i;
  any_t m, out;
  char why[256];
  size_t len;
  uint8_t *b = make_encoded(t, &m, &len);
  for (size_t l = 0; l < len; l++) {
    int rc = decode_copy(t, b, l, &out, why, sizeof why);
    ck_assert_msg(rc == HE_EDECODE, "%s: truncated to %zu of %zu bytes: rc %d (%s)", types[t].name, l, len, rc, why);
    ck_assert_msg(why[0] != 0, "%s: no reason for a truncated payload", types[t].name);
  }
  /* one byte too many is not a message either */
  uint8_t *longer = calloc(len + 1, 1);
  memcpy(longer, b, len);
  ck_assert_int_eq(decode_copy(t, longer, len + 1, &out, why, sizeof why), HE_EDECODE);
  ck_assert_ptr_nonnull(strstr(why, "trailing"));
  free(longer);
  free(b);
}
END_TEST

/* ---- fingerprint ------------------------------------------------------------------------- */
START_TEST(test_validate__wrong_fingerprint_rejected)
{
  int t = _i;
  any_t m, out;
  char why[256];
  size_t len;
  uint8_t *b = make_encoded(t, &m, &len);
  for (int k = 0; k < 8; k++) {
    b[k] ^= 0x10;
    int rc = decode_copy(t, b, len, &out, why, sizeof why);
    ck_assert_msg(rc == HE_EDECODE, "%s: fingerprint byte %d altered: rc %d", types[t].name, k, rc);
    ck_assert_msg(strstr(why, "fingerprint"), "%s: reason '%s' does not name the fingerprint", types[t].name, why);
    b[k] ^= 0x10;
  }
  /* every other type's valid payload is refused by this type's decoder */
  for (int u = 0; u < NTYPES; u++) {
    if (u == t) continue;
    any_t o;
    types[u].make(&o);
    size_t l2;
    uint8_t *b2 = encode(u, &o, &l2);
    ck_assert_msg(decode_copy(t, b2, l2, &out, why, sizeof why) == HE_EDECODE, "%s decoder took a %s",
                  types[t].name, types[u].name);
    free(b2);
  }
  free(b);
}
END_TEST

/* ---- length fields ----------------------------------------------------------------------- */
typedef struct {
  const char *field;
  size_t off;      /* byte offset of the int32 length/count field in the valid encoding */
  uint32_t value;  /* what it holds there (checked, so the offsets cannot silently drift) */
  int is_string;   /* 1: a string's length (incl. the NUL); 0: an array count */
} lenfield_t;

static size_t slen(const char *s) { return 4 + strlen(s) + 1; }

/* The length and count fields of each type's valid message, located by the .lcm layout. */
static int length_fields(int t, const any_t *a, lenfield_t *f)
{
  int n = 0;
  size_t o;
  switch (t) {
  case T_STEREO: {
    const handeye_stereo_image_t *m = &a->stereo_image;
    f[n++] = (lenfield_t){"source", 24, (uint32_t)strlen(m->source) + 1, 1};
    o = 24 + slen(m->source);
    f[n++] = (lenfield_t){"images[0].size", o + 14, (uint32_t)m->images[0].size, 0};
    o += 18 + (size_t)m->images[0].size;
    f[n++] = (lenfield_t){"images[1].size", o + 14, (uint32_t)m->images[1].size, 0};
    break;
  }
  case T_FEATURES: {
    const handeye_feature_t *ft = a->features.features;
    f[n++] = (lenfield_t){"nfeatures", 32, (uint32_t)a->features.nfeatures, 0};
    f[n++] = (lenfield_t){"features[0].name", 36, (uint32_t)strlen(ft[0].name) + 1, 1};
    o = 36 + slen(ft[0].name) + 3 + 96;
    f[n++] = (lenfield_t){"features[0].cmd_sender", o, (uint32_t)strlen(ft[0].cmd_sender) + 1, 1};
    o += slen(ft[0].cmd_sender) + 8;
    f[n++] = (lenfield_t){"features[1].name", o, (uint32_t)strlen(ft[1].name) + 1, 1};
    o += slen(ft[1].name) + 3 + 96;
    f[n++] = (lenfield_t){"features[1].cmd_sender", o, (uint32_t)strlen(ft[1].cmd_sender) + 1, 1};
    break;
  }
  case T_ARM:
    f[n++] = (lenfield_t){"njoints", 24, (uint32_t)a->arm_state.njoints, 0};
    break;
  case T_SKILL: {
    const handeye_skill_request_t *m = &a->skill_request;
    f[n++] = (lenfield_t){"sender", 16, (uint32_t)strlen(m->sender) + 1, 1};
    o = 16 + slen(m->sender) + 14;
    f[n++] = (lenfield_t){"p", o, (uint32_t)strlen(m->p) + 1, 1};
    o += slen(m->p);
    f[n++] = (lenfield_t){"s", o, (uint32_t)strlen(m->s) + 1, 1};
    o += slen(m->s) + slen(m->t) + slen(m->l) + slen(m->m) + slen(m->x) + 49;
    f[n++] = (lenfield_t){"task_text", o, (uint32_t)strlen(m->task_text) + 1, 1};
    break;
  }
  case T_STATUS: {
    const handeye_status_t *m = &a->status;
    f[n++] = (lenfield_t){"step_name", 48, (uint32_t)strlen(m->step_name) + 1, 1};
    o = 48 + slen(m->step_name);
    f[n++] = (lenfield_t){"nerror", o, (uint32_t)m->nerror, 0};
    o += 4 + 8 * (size_t)m->nerror + 32;
    f[n++] = (lenfield_t){"npoints", o, (uint32_t)m->npoints, 0};
    f[n++] = (lenfield_t){"point_names[0]", o + 4, (uint32_t)strlen(m->point_names[0]) + 1, 1};
    o += 4;
    for (int i = 0; i < m->npoints; i++) o += slen(m->point_names[i]);
    o += 24 * (size_t)m->npoints;
    f[n++] = (lenfield_t){"nlines", o, (uint32_t)m->nlines, 0};
    o += 4;
    for (int i = 0; i < m->nlines; i++) o += slen(m->line_names[i]);
    o += 24 * (size_t)m->nlines + 64 + 24;
    f[n++] = (lenfield_t){"missing", o, (uint32_t)strlen(m->missing) + 1, 1};
    o += slen(m->missing);
    f[n++] = (lenfield_t){"message", o, (uint32_t)strlen(m->message) + 1, 1};
    break;
  }
  case T_HEARTBEAT: {
    const handeye_heartbeat_t *m = &a->heartbeat;
    f[n++] = (lenfield_t){"process", 24, (uint32_t)strlen(m->process) + 1, 1};
    o = 24 + slen(m->process) + 5;
    f[n++] = (lenfield_t){"detail", o, (uint32_t)strlen(m->detail) + 1, 1};
    o += slen(m->detail);
    f[n++] = (lenfield_t){"ncounters", o, (uint32_t)m->ncounters, 0};
    f[n++] = (lenfield_t){"counter_names[0]", o + 4, (uint32_t)strlen(m->counter_names[0]) + 1, 1};
    break;
  }
  case T_TRUTH: {
    const handeye_sim_truth_t *m = &a->sim_truth;
    f[n++] = (lenfield_t){"npoints", 88, (uint32_t)m->npoints, 0};
    f[n++] = (lenfield_t){"point_names[0]", 92, (uint32_t)strlen(m->point_names[0]) + 1, 1};
    o = 92;
    for (int i = 0; i < m->npoints; i++) o += slen(m->point_names[i]);
    o += 24 * (size_t)m->npoints;
    f[n++] = (lenfield_t){"nlines", o, (uint32_t)m->nlines, 0};
    f[n++] = (lenfield_t){"line_names[0]", o + 4, (uint32_t)strlen(m->line_names[0]) + 1, 1};
    break;
  }
  case T_TRKCMD: {
    const handeye_tracker_command_t *m = &a->tracker_command;
    f[n++] = (lenfield_t){"sender", 16, (uint32_t)strlen(m->sender) + 1, 1};
    o = 16 + slen(m->sender) + 13;
    f[n++] = (lenfield_t){"name", o, (uint32_t)strlen(m->name) + 1, 1};
    break;
  }
  case T_SIMCTL:
    f[n++] = (lenfield_t){"sender", 16, (uint32_t)strlen(a->sim_control.sender) + 1, 1};
    break;
  case T_GRIPCMD:
    f[n++] = (lenfield_t){"sender", 16, (uint32_t)strlen(a->gripper_command.sender) + 1, 1};
    break;
  case T_CALIB: /* utime seq online width height, 50 doubles, window updates rollbacks */
    f[n++] = (lenfield_t){"event", 8 + 17 + 16 + 400 + 8 + 32,
                          (uint32_t)strlen(a->calibration.event) + 1, 1};
    break;
  case T_ACK: {
    const handeye_ack_t *m = &a->ack;
    f[n++] = (lenfield_t){"process", 16, (uint32_t)strlen(m->process) + 1, 1};
    o = 16 + slen(m->process);
    f[n++] = (lenfield_t){"channel", o, (uint32_t)strlen(m->channel) + 1, 1};
    o += slen(m->channel);
    f[n++] = (lenfield_t){"sender", o, (uint32_t)strlen(m->sender) + 1, 1};
    o += slen(m->sender) + 9;
    f[n++] = (lenfield_t){"message", o, (uint32_t)strlen(m->message) + 1, 1};
    break;
  }
  default: /* twist_t has no variable-length field */
    break;
  }
  return n;
}

START_TEST(test_validate__huge_length_fields_rejected)
{
  int t = _i;
  any_t m, out;
  char why[256];
  size_t len;
  uint8_t *b = make_encoded(t, &m, &len);
  lenfield_t f[16];
  int n = length_fields(t, &m, f);
  if (t == T_TWIST) ck_assert_int_eq(n, 0);
  else ck_assert_int_gt(n, 0);
  static const uint32_t bad[] = {0x7fffffffu, 0x80000000u, 0xffffffffu, 0xfffffff0u, 0x00010000u, 0x01000000u};
  for (int i = 0; i < n; i++) {
    ck_assert_msg(f[i].off + 4 <= len && get_u32(b, f[i].off) == f[i].value,
                  "%s.%s: test offset %zu does not hold %u", types[t].name, f[i].field, f[i].off, f[i].value);
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
      put_u32(b, f[i].off, bad[k]);
      int rc = decode_copy(t, b, len, &out, why, sizeof why);
      ck_assert_msg(rc == HE_EDECODE, "%s.%s = 0x%08x: rc %d (%s)", types[t].name, f[i].field, bad[k], rc, why);
      char want[96];
      snprintf(want, sizeof want, "%s.%s", types[t].name, f[i].field);
      ck_assert_msg(strstr(why, want), "reason '%s' does not name %s", why, want);
      /* the copy of the payload is the only allocation allowed */
      ck_assert_msg(g_decode_malloc <= len, "%s.%s = 0x%08x: allocated %zu bytes", types[t].name, f[i].field,
                    bad[k], g_decode_malloc);
    }
    put_u32(b, f[i].off, f[i].value);
  }
  /* a string length of 0 (no room for the NUL), and a string whose NUL is replaced */
  for (int i = 0; i < n; i++) {
    if (!f[i].is_string) continue;
    put_u32(b, f[i].off, 0);
    ck_assert_int_eq(decode_copy(t, b, len, &out, why, sizeof why), HE_EDECODE);
    put_u32(b, f[i].off, f[i].value);
    b[f[i].off + 4 + f[i].value - 1] = 'A';
    ck_assert_msg(decode_copy(t, b, len, &out, why, sizeof why) == HE_EDECODE, "%s.%s without NUL accepted",
                  types[t].name, f[i].field);
    ck_assert_ptr_nonnull(strstr(why, "NUL"));
    b[f[i].off + 4 + f[i].value - 1] = 0;
  }
  /* restored: valid again */
  ck_assert_int_eq(decode_copy(t, b, len, &out, why, sizeof why), HE_OK);
  types[t].cleanup(&out);
  free(b);
}
END_TEST

/* ---- NaN and inf ------------------------------------------------------------------------- */
typedef struct {
  int type;
  const char *field; /* as it appears in the reason */
  void (*set)(any_t *, double);
} dfield_t;

#define DSET(fn, expr)                      \
  static void fn(any_t *a, double v)        \
  {                                         \
    expr = v;                               \
  }
DSET(d_ft_u, a->features.features[1].u_px[1])
DSET(d_ft_v, a->features.features[1].v_px[0])
DSET(d_ft_nx, a->features.features[1].nx[1])
DSET(d_ft_ny, a->features.features[1].ny[0])
DSET(d_ft_d, a->features.features[1].d_px[1])
DSET(d_ft_s, a->features.features[1].sigma_px[0])
DSET(d_tw_v, a->twist.v_mmps[1])
DSET(d_tw_w, a->twist.w_radps[2])
DSET(d_tw_a, a->twist.a_mm[0])
DSET(d_tw_g, a->twist.granularity_s)
DSET(d_arm_q, a->arm_state.q_rad[2])
DSET(d_arm_qd, a->arm_state.qd_radps[0])
DSET(d_arm_p, a->arm_state.tool_p_mm[1])
DSET(d_arm_quat, a->arm_state.tool_q[3])
DSET(d_arm_v, a->arm_state.tool_v_mmps[0])
DSET(d_arm_w, a->arm_state.tool_w_radps[2])
DSET(d_sk_k1, a->skill_request.k1)
DSET(d_sk_k2, a->skill_request.k2)
DSET(d_sk_kd, a->skill_request.kd)
DSET(d_sk_tol, a->skill_request.tolerance_px)
DSET(d_sk_dw, a->skill_request.dwell_s)
DSET(d_sk_to, a->skill_request.timeout_s)
DSET(d_sk_mv, a->skill_request.move_mm[1])
DSET(d_sk_rot, a->skill_request.move_rot_rad[2])
DSET(d_st_err, a->status.error[1])
DSET(d_st_en, a->status.error_norm)
DSET(d_st_epx, a->status.error_px)
DSET(d_st_cond, a->status.cond_j)
DSET(d_st_smin, a->status.sigma_min)
DSET(d_st_pts, a->status.points_mm[1][2])
DSET(d_st_dirs, a->status.line_dirs[0][1])
DSET(d_st_tv, a->status.twist_v_mmps[0])
DSET(d_st_tw, a->status.twist_w_radps[1])
DSET(d_st_lat, a->status.latency_ms)
DSET(d_st_cmp, a->status.compute_us)
DSET(d_tr_p, a->sim_truth.tool_p_mm[0])
DSET(d_tr_q, a->sim_truth.tool_q[1])
DSET(d_tr_pts, a->sim_truth.points_mm[1][0])
DSET(d_tr_ld, a->sim_truth.line_d_mm[0][2])
DSET(d_tr_lv, a->sim_truth.line_v[1][1])
DSET(d_tr_cc, a->sim_truth.cam_c_mm[1][0])
DSET(d_tr_cq, a->sim_truth.cam_q[0][2])
DSET(d_tr_fx, a->sim_truth.cam_fx_px[1])
DSET(d_tr_fy, a->sim_truth.cam_fy_px[0])
DSET(d_tr_cx, a->sim_truth.cam_cx_px[1])
DSET(d_tr_cy, a->sim_truth.cam_cy_px[0])
DSET(d_sc_dp, a->sim_control.dp_mm[2])
DSET(d_sc_dr, a->sim_control.drot_rad[0])
DSET(d_sc_val, a->sim_control.value)
DSET(d_tr_bp, a->sim_truth.block_p_mm[0][1])
DSET(d_tr_bq, a->sim_truth.block_q[0][3])
DSET(d_tr_gp, a->sim_truth.gripper_p_mm[2])
DSET(d_tr_gq, a->sim_truth.gripper_q[0])
DSET(d_tr_gw, a->sim_truth.gripper_width_mm)
DSET(d_arm_gw, a->arm_state.gripper_width_mm)
DSET(d_tc_x, a->tracker_command.x_px[1])
DSET(d_tc_y, a->tracker_command.y_px[0])
DSET(d_tc_a, a->tracker_command.angle_rad[1])
DSET(d_tc_d1, a->tracker_command.d1)
DSET(d_tc_d2, a->tracker_command.d2)
DSET(d_cal_fx, a->calibration.fx_px[1])
DSET(d_cal_c, a->calibration.c_mm[1][2])
DSET(d_cal_R, a->calibration.R[0][4])
DSET(d_cal_rms, a->calibration.rms_px[0])

static const dfield_t dfields[] = {
    {T_FEATURES, "features_t.features[1].u_px[1]", d_ft_u},
    {T_FEATURES, "features_t.features[1].v_px[0]", d_ft_v},
    {T_FEATURES, "features_t.features[1].nx[1]", d_ft_nx},
    {T_FEATURES, "features_t.features[1].ny[0]", d_ft_ny},
    {T_FEATURES, "features_t.features[1].d_px[1]", d_ft_d},
    {T_FEATURES, "features_t.features[1].sigma_px[0]", d_ft_s},
    {T_TWIST, "twist_t.v_mmps[1]", d_tw_v},
    {T_TWIST, "twist_t.w_radps[2]", d_tw_w},
    {T_TWIST, "twist_t.a_mm[0]", d_tw_a},
    {T_TWIST, "twist_t.granularity_s", d_tw_g},
    {T_ARM, "arm_state_t.q_rad[2]", d_arm_q},
    {T_ARM, "arm_state_t.qd_radps[0]", d_arm_qd},
    {T_ARM, "arm_state_t.tool_p_mm[1]", d_arm_p},
    {T_ARM, "arm_state_t.tool_q[3]", d_arm_quat},
    {T_ARM, "arm_state_t.tool_v_mmps[0]", d_arm_v},
    {T_ARM, "arm_state_t.tool_w_radps[2]", d_arm_w},
    {T_SKILL, "skill_request_t.k1", d_sk_k1},
    {T_SKILL, "skill_request_t.move_mm[1]", d_sk_mv},
    {T_SKILL, "skill_request_t.move_rot_rad[2]", d_sk_rot},
    {T_SKILL, "skill_request_t.k2", d_sk_k2},
    {T_SKILL, "skill_request_t.kd", d_sk_kd},
    {T_SKILL, "skill_request_t.tolerance_px", d_sk_tol},
    {T_SKILL, "skill_request_t.dwell_s", d_sk_dw},
    {T_SKILL, "skill_request_t.timeout_s", d_sk_to},
    {T_STATUS, "status_t.error[1]", d_st_err},
    {T_STATUS, "status_t.error_norm", d_st_en},
    {T_STATUS, "status_t.error_px", d_st_epx},
    {T_STATUS, "status_t.cond_j", d_st_cond},
    {T_STATUS, "status_t.sigma_min", d_st_smin},
    {T_STATUS, "status_t.points_mm[1][2]", d_st_pts},
    {T_STATUS, "status_t.line_dirs[0][1]", d_st_dirs},
    {T_STATUS, "status_t.twist_v_mmps[0]", d_st_tv},
    {T_STATUS, "status_t.twist_w_radps[1]", d_st_tw},
    {T_STATUS, "status_t.latency_ms", d_st_lat},
    {T_STATUS, "status_t.compute_us", d_st_cmp},
    {T_TRUTH, "sim_truth_t.tool_p_mm[0]", d_tr_p},
    {T_TRUTH, "sim_truth_t.tool_q[1]", d_tr_q},
    {T_TRUTH, "sim_truth_t.points_mm[1][0]", d_tr_pts},
    {T_TRUTH, "sim_truth_t.line_d_mm[0][2]", d_tr_ld},
    {T_TRUTH, "sim_truth_t.line_v[1][1]", d_tr_lv},
    {T_TRUTH, "sim_truth_t.cam_c_mm[1][0]", d_tr_cc},
    {T_TRUTH, "sim_truth_t.cam_q[0][2]", d_tr_cq},
    {T_TRUTH, "sim_truth_t.cam_fx_px[1]", d_tr_fx},
    {T_TRUTH, "sim_truth_t.cam_fy_px[0]", d_tr_fy},
    {T_TRUTH, "sim_truth_t.cam_cx_px[1]", d_tr_cx},
    {T_TRUTH, "sim_truth_t.cam_cy_px[0]", d_tr_cy},
    {T_TRUTH, "sim_truth_t.block_p_mm[0][1]", d_tr_bp},
    {T_TRUTH, "sim_truth_t.block_q[0][3]", d_tr_bq},
    {T_TRUTH, "sim_truth_t.gripper_p_mm[2]", d_tr_gp},
    {T_TRUTH, "sim_truth_t.gripper_q[0]", d_tr_gq},
    {T_TRUTH, "sim_truth_t.gripper_width_mm", d_tr_gw},
    {T_ARM, "arm_state_t.gripper_width_mm", d_arm_gw},
    {T_SIMCTL, "sim_control_t.dp_mm[2]", d_sc_dp},
    {T_SIMCTL, "sim_control_t.drot_rad[0]", d_sc_dr},
    {T_SIMCTL, "sim_control_t.value", d_sc_val},
    {T_TRKCMD, "tracker_command_t.x_px[1]", d_tc_x},
    {T_TRKCMD, "tracker_command_t.y_px[0]", d_tc_y},
    {T_TRKCMD, "tracker_command_t.angle_rad[1]", d_tc_a},
    {T_TRKCMD, "tracker_command_t.d1", d_tc_d1},
    {T_TRKCMD, "tracker_command_t.d2", d_tc_d2},
    {T_CALIB, "calibration_t.fx_px[1]", d_cal_fx},
    {T_CALIB, "calibration_t.c_mm[1][2]", d_cal_c},
    {T_CALIB, "calibration_t.R[0][4]", d_cal_R},
    {T_CALIB, "calibration_t.rms_px[0]", d_cal_rms},
};
#define NDFIELDS ((int)(sizeof dfields / sizeof dfields[0]))

START_TEST(test_validate__nonfinite_doubles_rejected)
{
  const dfield_t *d = &dfields[_i];
  static const struct {
    double v;
    const char *word;
  } bad[] = {{NAN, "nan"}, {INFINITY, "inf"}, {-INFINITY, "-inf"}};
  for (size_t k = 0; k < 3; k++) {
    any_t m, out;
    char why[256], want[128];
    types[d->type].make(&m);
    d->set(&m, bad[k].v);
    snprintf(want, sizeof want, "%s is %s", d->field, bad[k].word);
    ck_assert_int_eq(types[d->type].validate(&m, why, sizeof why), HE_EINVAL);
    ck_assert_msg(strcmp(why, want) == 0, "validate: reason '%s', want '%s'", why, want);
    size_t len;
    uint8_t *b = encode(d->type, &m, &len);
    ck_assert_int_eq(decode_copy(d->type, b, len, &out, why, sizeof why), HE_EINVAL);
    ck_assert_msg(strcmp(why, want) == 0, "decode: reason '%s', want '%s'", why, want);
    free(b);
  }
}
END_TEST

/* Every type with doubles has at least one entry above. */
START_TEST(test_validate__every_double_type_is_covered)
{
  for (int t = 0; t < NTYPES; t++) {
    int n = 0;
    for (int i = 0; i < NDFIELDS; i++) n += dfields[i].type == t;
    if (t == T_STEREO || t == T_HEARTBEAT || t == T_ACK || t == T_GRIPCMD) ck_assert_int_eq(n, 0);
    else ck_assert_msg(n > 0, "%s has no NaN case", types[t].name);
  }
}
END_TEST

/* ---- enums ------------------------------------------------------------------------------- */
typedef struct {
  int type;
  const char *field;
  void (*set)(any_t *, int);
  int bad;
} efield_t;

#define ESET(fn, expr)             \
  static void fn(any_t *a, int v)  \
  {                                \
    expr = (int8_t)v;              \
  }
ESET(e_im_fmt, a->stereo_image.images[0].pixelformat)
ESET(e_im_cam, a->stereo_image.images[1].camera)
ESET(e_ft_kind, a->features.features[0].kind)
ESET(e_ft_status, a->features.features[1].status[1])
ESET(e_tw_mode, a->twist.mode)
ESET(e_arm_mode, a->arm_state.mode)
ESET(e_arm_state, a->arm_state.state)
ESET(e_arm_done, a->arm_state.move_done)
ESET(e_sk_cmd, a->skill_request.command)
ESET(e_sk_skill, a->skill_request.skill)
ESET(e_sk_appr, a->skill_request.approach)
ESET(e_st_state, a->status.state)
ESET(e_st_skill, a->status.skill)
ESET(e_hb_health, a->heartbeat.health)
ESET(e_sc_cmd, a->sim_control.command)
ESET(e_sc_cam, a->sim_control.camera)
ESET(e_tc_cmd, a->tracker_command.command)
ESET(e_tc_cam, a->tracker_command.camera)
ESET(e_ack_result, a->ack.result)
ESET(e_gc_cmd, a->gripper_command.command)
ESET(e_arm_gpres, a->arm_state.gripper_present)
ESET(e_arm_gclosed, a->arm_state.gripper_closed)
ESET(e_tr_gpres, a->sim_truth.gripper_present)
ESET(e_tr_jammed, a->sim_truth.tool_jammed)
static void e_arm_ghold(any_t *a, int v) { a->arm_state.gripper_holding = v; }
static void e_tr_ghold(any_t *a, int v) { a->sim_truth.gripper_holding = v; }
static void e_st_fault(any_t *a, int v) { a->status.fault = (int16_t)v; }
static void e_st_mcam(any_t *a, int v) { a->status.margin_camera = (int8_t)v; }
static void e_tr_iseq(any_t *a, int v) { a->sim_truth.image_seq = v; }

static const efield_t efields[] = {
    {T_STEREO, "stereo_image_t.images[0].pixelformat", e_im_fmt, 2},
    {T_STEREO, "stereo_image_t.images[0].pixelformat", e_im_fmt, 0},
    {T_STEREO, "stereo_image_t.images[1].camera", e_im_cam, 0},
    {T_FEATURES, "features_t.features[0].kind", e_ft_kind, 2},
    {T_FEATURES, "features_t.features[1].status[1]", e_ft_status, 3},
    {T_FEATURES, "features_t.features[1].status[1]", e_ft_status, -1},
    {T_TWIST, "twist_t.mode", e_tw_mode, 3},
    {T_TWIST, "twist_t.mode", e_tw_mode, -1},
    {T_ARM, "arm_state_t.mode", e_arm_mode, 3},
    {T_ARM, "arm_state_t.state", e_arm_state, 6},
    {T_ARM, "arm_state_t.move_done", e_arm_done, 2},
    {T_SKILL, "skill_request_t.command", e_sk_cmd, 0},
    {T_SKILL, "skill_request_t.command", e_sk_cmd, 7},
    {T_SKILL, "skill_request_t.skill", e_sk_skill, 8},
    {T_SKILL, "skill_request_t.skill", e_sk_skill, -1},
    {T_SKILL, "skill_request_t.approach", e_sk_appr, 2},
    {T_STATUS, "status_t.state", e_st_state, 7},
    {T_STATUS, "status_t.fault", e_st_fault, 15},
    {T_STATUS, "status_t.fault", e_st_fault, -1},
    {T_STATUS, "status_t.margin_camera", e_st_mcam, 2},
    {T_STATUS, "status_t.margin_camera", e_st_mcam, -2},
    {T_STATUS, "status_t.skill", e_st_skill, 8},
    {T_HEARTBEAT, "heartbeat_t.health", e_hb_health, 3},
    {T_HEARTBEAT, "heartbeat_t.health", e_hb_health, -1},
    {T_TRUTH, "sim_truth_t.image_seq", e_tr_iseq, -2},
    {T_SIMCTL, "sim_control_t.command", e_sc_cmd, 0},
    {T_SIMCTL, "sim_control_t.command", e_sc_cmd, 11},
    {T_SIMCTL, "sim_control_t.camera", e_sc_cam, 2},
    {T_SIMCTL, "sim_control_t.camera", e_sc_cam, -2},
    {T_TRKCMD, "tracker_command_t.command", e_tc_cmd, 0},
    {T_TRKCMD, "tracker_command_t.command", e_tc_cmd, 5},
    {T_TRKCMD, "tracker_command_t.camera", e_tc_cam, 2},
    {T_ACK, "ack_t.result", e_ack_result, 4},
    {T_ACK, "ack_t.result", e_ack_result, -1},
    {T_GRIPCMD, "gripper_command_t.command", e_gc_cmd, 0},
    {T_GRIPCMD, "gripper_command_t.command", e_gc_cmd, 3},
    {T_ARM, "arm_state_t.gripper_present", e_arm_gpres, 2},
    {T_ARM, "arm_state_t.gripper_closed", e_arm_gclosed, 3},
    {T_ARM, "arm_state_t.gripper_holding", e_arm_ghold, -2},
    {T_ARM, "arm_state_t.gripper_holding", e_arm_ghold, 8},
    {T_TRUTH, "sim_truth_t.gripper_present", e_tr_gpres, 2},
    {T_TRUTH, "sim_truth_t.gripper_holding", e_tr_ghold, 1},
    {T_TRUTH, "sim_truth_t.gripper_holding", e_tr_ghold, -2},
    {T_TRUTH, "sim_truth_t.tool_jammed", e_tr_jammed, 2},
};
#define NEFIELDS ((int)(sizeof efields / sizeof efields[0]))

START_TEST(test_validate__out_of_range_enums_rejected)
{
  const efield_t *e = &efields[_i];
  any_t m, out;
  char why[256], want[128];
  types[e->type].make(&m);
  e->set(&m, e->bad);
  snprintf(want, sizeof want, "%s = %d", e->field, e->bad);
  ck_assert_int_eq(types[e->type].validate(&m, why, sizeof why), HE_EINVAL);
  ck_assert_msg(strstr(why, want), "validate: reason '%s' lacks '%s'", why, want);
  size_t len;
  uint8_t *b = encode(e->type, &m, &len);
  ck_assert_int_eq(decode_copy(e->type, b, len, &out, why, sizeof why), HE_EINVAL);
  ck_assert_msg(strstr(why, want), "decode: reason '%s' lacks '%s'", why, want);
  free(b);
}
END_TEST

/* ---- strings ----------------------------------------------------------------------------- */
typedef struct {
  int type;
  const char *field;
  void (*set)(any_t *, char *);
  size_t max;
} sfield_t;

#define SSET(fn, expr)                \
  static void fn(any_t *a, char *s)   \
  {                                   \
    expr = s;                         \
  }
SSET(s_im_src, a->stereo_image.source)
SSET(s_ft_name, a->features.features[1].name)
SSET(s_sk_p, a->skill_request.p)
SSET(s_sk_x, a->skill_request.x)
SSET(s_sk_task, a->skill_request.task_text)
SSET(s_st_step, a->status.step_name)
SSET(s_st_pn, a->status.point_names[1])
SSET(s_st_ln, a->status.line_names[0])
SSET(s_st_msg, a->status.message)
SSET(s_hb_proc, a->heartbeat.process)
SSET(s_hb_det, a->heartbeat.detail)
SSET(s_hb_cn, a->heartbeat.counter_names[1])
SSET(s_tr_pn, a->sim_truth.point_names[0])
SSET(s_tr_ln, a->sim_truth.line_names[1])
SSET(s_tc_name, a->tracker_command.name)

static const sfield_t sfields[] = {
    {T_STEREO, "stereo_image_t.source", s_im_src, HE_NAME_MAX},
    {T_FEATURES, "features_t.features[1].name", s_ft_name, HE_NAME_MAX},
    {T_SKILL, "skill_request_t.p", s_sk_p, HE_NAME_MAX},
    {T_SKILL, "skill_request_t.x", s_sk_x, HE_NAME_MAX},
    {T_SKILL, "skill_request_t.task_text", s_sk_task, HE_TASK_MAX},
    {T_STATUS, "status_t.step_name", s_st_step, HE_TEXT_MAX},
    {T_STATUS, "status_t.point_names[1]", s_st_pn, HE_NAME_MAX},
    {T_STATUS, "status_t.line_names[0]", s_st_ln, HE_NAME_MAX},
    {T_STATUS, "status_t.message", s_st_msg, HE_TEXT_MAX},
    {T_HEARTBEAT, "heartbeat_t.process", s_hb_proc, HE_NAME_MAX},
    {T_HEARTBEAT, "heartbeat_t.detail", s_hb_det, HE_TEXT_MAX},
    {T_HEARTBEAT, "heartbeat_t.counter_names[1]", s_hb_cn, HE_NAME_MAX},
    {T_TRUTH, "sim_truth_t.point_names[0]", s_tr_pn, HE_NAME_MAX},
    {T_TRUTH, "sim_truth_t.line_names[1]", s_tr_ln, HE_NAME_MAX},
    {T_TRKCMD, "tracker_command_t.name", s_tc_name, HE_NAME_MAX},
};
#define NSFIELDS ((int)(sizeof sfields / sizeof sfields[0]))

START_TEST(test_validate__overlong_strings_rejected)
{
  const sfield_t *s = &sfields[_i];
  any_t m, out;
  char why[256], want[128];
  size_t len;
  /* exactly at the bound: accepted (a unique filler so name-uniqueness holds) */
  memset(long_str, 'q', s->max);
  long_str[s->max] = 0;
  types[s->type].make(&m);
  s->set(&m, long_str);
  ck_assert_msg(types[s->type].validate(&m, why, sizeof why) == 0, "%s of %zu chars rejected: %s", s->field,
                s->max, why);
  uint8_t *b = encode(s->type, &m, &len);
  ck_assert_msg(decode_copy(s->type, b, len, &out, why, sizeof why) == 0, "decode: %s", why);
  types[s->type].cleanup(&out);
  free(b);
  /* one more: rejected by both paths */
  memset(long_str, 'q', s->max + 1);
  long_str[s->max + 1] = 0;
  types[s->type].make(&m);
  s->set(&m, long_str);
  snprintf(want, sizeof want, "%s is longer than %zu chars", s->field, s->max);
  ck_assert_int_eq(types[s->type].validate(&m, why, sizeof why), HE_EINVAL);
  ck_assert_msg(strcmp(why, want) == 0, "validate: reason '%s', want '%s'", why, want);
  b = encode(s->type, &m, &len);
  ck_assert_int_eq(decode_copy(s->type, b, len, &out, why, sizeof why), HE_EINVAL);
  ck_assert_msg(strstr(why, want), "decode: reason '%s', want '%s'", why, want);
  free(b);
}
END_TEST

/* ---- structure and bounds ---------------------------------------------------------------- */
typedef struct {
  int type;
  void (*mutate)(any_t *);
  const char *want; /* substring of the reason */
  int encodable;    /* 1: also checked through encode + decode */
} smut_t;

static void mu_im_size(any_t *a) { a->stereo_image.images[0].size = 59; }
static void mu_im_stride(any_t *a)
{
  a->stereo_image.images[1].stride = 7;
  a->stereo_image.images[1].size = 42;
}
static void mu_im_w0(any_t *a)
{
  a->stereo_image.images[0].width = 0;
}
static void mu_im_h(any_t *a) { a->stereo_image.images[1].height = 4097; }
static void mu_ft_dup(any_t *a) { a->features.features[2].name = a->features.features[0].name; }
static void mu_ft_empty(any_t *a) { a->features.features[1].name = empty; }
static void mu_ft_normal(any_t *a) { a->features.features[1].nx[0] = 0.9; }
static void mu_ft_sigma(any_t *a) { a->features.features[0].sigma_px[1] = -0.1; }
static void mu_ft_many(any_t *a) { make_features_n(a, 65); }
static void mu_ft_neg(any_t *a) { a->features.nfeatures = -1; }
static void mu_ft_null(any_t *a) { a->features.features = NULL; }
static void mu_tw_stop(any_t *a) { a->twist.mode = HANDEYE_TWIST_T_MODE_STOP; }
static void mu_tw_fast(any_t *a) { a->twist.v_mmps[0] = 2001; }
static void mu_tw_spin(any_t *a) { a->twist.w_radps[2] = -10.5; }
static void mu_tw_gran0(any_t *a)
{
  a->twist.mode = HANDEYE_TWIST_T_MODE_STATIC;
  a->twist.granularity_s = 0;
}
static void mu_tw_gran11(any_t *a)
{
  a->twist.mode = HANDEYE_TWIST_T_MODE_STATIC;
  a->twist.granularity_s = 11;
}
static void mu_tw_far(any_t *a) { a->twist.a_mm[1] = 2e6; }
static void mu_arm_quat(any_t *a) { a->arm_state.tool_q[1] = 0.1; }
static void mu_arm_many(any_t *a) { make_arm_n(a, 13); }
static void mu_arm_cnt(any_t *a) { a->arm_state.twists_rejected = -1; }
static void mu_sk_id(any_t *a) { a->skill_request.id = 0; }
static void mu_sk_gain(any_t *a) { a->skill_request.k1 = -1; }
static void mu_st_nerr(any_t *a) { make_status_n(a, 9, 2, 2); }
static void mu_st_step(any_t *a) { a->status.step = -2; }
static void mu_st_dup(any_t *a) { a->status.point_names[1] = a->status.point_names[0]; }
static void mu_st_nl(any_t *a) { make_status_n(a, 3, 2, 5); }
static void mu_hb_many(any_t *a) { make_heartbeat_n(a, 17); }
static void mu_hb_empty(any_t *a) { a->heartbeat.process = empty; }
static void mu_hb_pid(any_t *a) { a->heartbeat.pid = 0; }
static void mu_hb_cnull(any_t *a) { a->heartbeat.counter_names[2] = NULL; }
static void mu_tr_camq(any_t *a) { a->sim_truth.cam_q[1][0] = 0.7; }
static void mu_tr_lv(any_t *a) { a->sim_truth.line_v[0][1] = 0.7; }
static void mu_tr_fx(any_t *a) { a->sim_truth.cam_fx_px[0] = 0; }
static void mu_tr_many(any_t *a) { make_truth_n(a, 65, 2); }
static void mu_sc_delay(any_t *a)
{
  a->sim_control.command = HANDEYE_SIM_CONTROL_T_CMD_SET_DELAY;
  a->sim_control.value = 1.5;
}
static void mu_sc_rect(any_t *a) { a->sim_control.rect_px[2] = -1; }
static void mu_sc_both(any_t *a) { a->sim_control.camera = -1; }
static void mu_sc_noise(any_t *a)
{
  a->sim_control.command = HANDEYE_SIM_CONTROL_T_CMD_SET_NOISE;
  a->sim_control.value = -2;
}
static void mu_tc_empty(any_t *a) { a->tracker_command.name = empty; }
static char nl_name[] = "target\ntl", sp_name[] = "tool bl", hi_name[] = "caf\xc3\xa9";
static void mu_ft_nl(any_t *a) { a->features.features[1].name = nl_name; }
static void mu_sk_space(any_t *a) { a->skill_request.s = sp_name; }
static void mu_st_hi(any_t *a) { a->status.line_names[1] = hi_name; }
static void mu_tc_nl(any_t *a) { a->tracker_command.name = nl_name; }
static void mu_tc_both(any_t *a) { a->tracker_command.camera = -1; }
static void mu_sk_nosender(any_t *a) { a->skill_request.sender = empty; }
static void mu_sk_seq0(any_t *a) { a->skill_request.seq = 0; }
static void mu_sk_turn(any_t *a) { a->skill_request.move_rot_rad[1] = 7; }
static void mu_sc_seq(any_t *a) { a->sim_control.seq = -4; }
static void mu_gc_seq(any_t *a) { a->gripper_command.seq = 0; }
static void mu_gc_nosender(any_t *a) { a->gripper_command.sender = ""; }
static void mu_tr_bq(any_t *a) { a->sim_truth.block_q[0][0] = 0.5; }
static void mu_tr_gq(any_t *a) { a->sim_truth.gripper_q[0] = 0.5; }
static void mu_tr_gw(any_t *a) { a->sim_truth.gripper_width_mm = -1; }
static void mu_tc_sender(any_t *a) { a->tracker_command.sender = sp_name; }
static void mu_ft_cmd(any_t *a) { a->features.features[0].cmd_seq = 5; }
static void mu_ack_seq(any_t *a) { a->ack.seq = 0; }
static void mu_ack_proc(any_t *a) { a->ack.process = empty; }

static const smut_t smuts[] = {
    {T_STEREO, mu_im_size, "stereo_image_t.images[0].size = 59, must be stride*height = 60", 1},
    {T_STEREO, mu_im_stride, "stereo_image_t.images[1].stride = 7 is less than width 8", 1},
    {T_STEREO, mu_im_w0, "stereo_image_t.images[0].width = 0 is out of range", 1},
    {T_STEREO, mu_im_h, "stereo_image_t.images[1].height = 4097 is out of range", 0},
    {T_FEATURES, mu_ft_dup, "features_t.features[2].name \"target.f0\" repeats features[0]", 1},
    {T_FEATURES, mu_ft_empty, "features_t.features[1].name is empty", 1},
    {T_FEATURES, mu_ft_normal, "features_t.features[1] (line) normal", 1},
    {T_FEATURES, mu_ft_sigma, "features_t.features[0].sigma_px[1] = -0.1 is negative", 1},
    {T_FEATURES, mu_ft_many, "features_t.nfeatures = 65 exceeds its maximum 64", 1},
    {T_FEATURES, mu_ft_neg, "features_t.nfeatures = -1 is negative", 0},
    {T_FEATURES, mu_ft_null, "features_t.nfeatures = 3 but its array is NULL", 0},
    {T_TWIST, mu_tw_stop, "twist_t: MODE_STOP with nonzero velocity", 1},
    {T_TWIST, mu_tw_fast, "twist_t.v_mmps: |v| = 2001.01 exceeds 2000 mm/s", 1},
    {T_TWIST, mu_tw_spin, "twist_t.w_radps: |w| = 10.5 exceeds 10 rad/s", 1},
    {T_TWIST, mu_tw_gran0, "twist_t.granularity_s = 0 must be in (0, 10] s", 1},
    {T_TWIST, mu_tw_gran11, "twist_t.granularity_s = 11 must be in (0, 10] s", 1},
    {T_TWIST, mu_tw_far, "twist_t.a_mm[1] = 2e+06 exceeds", 1},
    {T_ARM, mu_arm_quat, "arm_state_t.tool_q is not a unit quaternion", 1},
    {T_ARM, mu_arm_many, "arm_state_t.njoints = 13 exceeds its maximum 12", 1},
    {T_ARM, mu_arm_cnt, "arm_state_t.twists_rejected = -1 is negative", 1},
    {T_SKILL, mu_sk_id, "skill_request_t.id = 0 must be > 0", 1},
    {T_SKILL, mu_sk_gain, "skill_request_t.k1 = -1 is negative", 1},
    {T_STATUS, mu_st_nerr, "status_t.nerror = 9 exceeds its maximum 8", 1},
    {T_STATUS, mu_st_step, "status_t.step = -2 is out of range", 1},
    {T_STATUS, mu_st_dup, "status_t.point_names[1] \"target.p0\" repeats status_t.point_names[0]", 1},
    {T_STATUS, mu_st_nl, "status_t.nlines = 5 exceeds its maximum 4", 1},
    {T_HEARTBEAT, mu_hb_many, "heartbeat_t.ncounters = 17 exceeds its maximum 16", 1},
    {T_HEARTBEAT, mu_hb_empty, "heartbeat_t.process is empty", 1},
    {T_HEARTBEAT, mu_hb_pid, "heartbeat_t.pid = 0 must be > 0", 1},
    {T_HEARTBEAT, mu_hb_cnull, "heartbeat_t.counter_names[2] is NULL", 0},
    {T_TRUTH, mu_tr_camq, "sim_truth_t.cam_q[1] is not a unit quaternion", 1},
    {T_TRUTH, mu_tr_lv, "sim_truth_t.line_v[0] is not a unit vector", 1},
    {T_TRUTH, mu_tr_fx, "sim_truth_t.cam_fx_px[0] = 0 must be > 0", 1},
    {T_TRUTH, mu_tr_many, "sim_truth_t.npoints = 65 exceeds its maximum 64", 1},
    {T_SIMCTL, mu_sc_delay, "sim_control_t.value = 1.5 must be a whole number", 1},
    {T_SIMCTL, mu_sc_rect, "sim_control_t.rect_px width/height (-1, 10) is negative", 1},
    {T_SIMCTL, mu_sc_both, "sim_control_t.camera = -1 (both) is not allowed", 1},
    {T_SIMCTL, mu_sc_noise, "sim_control_t.value = -2 is negative", 1},
    {T_TRKCMD, mu_tc_empty, "tracker_command_t.name is empty", 1},
    {T_TRKCMD, mu_tc_both, "tracker_command_t.camera = -1 (both) is not allowed", 1},
    {T_FEATURES, mu_ft_nl, "features_t.features[1].name has a space or non-printable char (0x0a) at 6", 1},
    {T_SKILL, mu_sk_space, "skill_request_t.s has a space or non-printable char (0x20) at 4", 1},
    {T_STATUS, mu_st_hi, "status_t.line_names[1] has a space or non-printable char (0xc3) at 3", 1},
    {T_TRKCMD, mu_tc_nl, "tracker_command_t.name has a space or non-printable char (0x0a) at 6", 1},
    {T_SKILL, mu_sk_nosender, "skill_request_t.sender is empty", 1},
    {T_SKILL, mu_sk_seq0, "skill_request_t.seq = 0 must be > 0", 1},
    {T_SKILL, mu_sk_turn, "skill_request_t.move_rot_rad[1] = 7 exceeds", 1},
    {T_SIMCTL, mu_sc_seq, "sim_control_t.seq = -4 must be > 0", 1},
    {T_GRIPCMD, mu_gc_seq, "gripper_command_t.seq = 0 must be > 0", 1},
    {T_GRIPCMD, mu_gc_nosender, "gripper_command_t.sender is empty", 1},
    {T_TRUTH, mu_tr_bq, "sim_truth_t.block_q[0] is not a unit", 1},
    {T_TRUTH, mu_tr_gq, "sim_truth_t.gripper_q is not a unit quaternion", 1},
    {T_TRUTH, mu_tr_gw, "sim_truth_t.gripper_width_mm = -1 is negative", 1},
    {T_TRKCMD, mu_tc_sender, "tracker_command_t.sender has a space or non-printable char (0x20) at 4", 1},
    {T_FEATURES, mu_ft_cmd, "features_t.features[0].cmd_seq = 5 with cmd_sender \"\" (both or neither)", 1},
    {T_ACK, mu_ack_seq, "ack_t.seq = 0 must be > 0", 1},
    {T_ACK, mu_ack_proc, "ack_t.process is empty", 1},
};
#define NSMUTS ((int)(sizeof smuts / sizeof smuts[0]))

/* loop tests: one run per message type, field or mutation */
static const he_check_opts_t loop_types = {NULL, NULL, NTYPES};
static const he_check_opts_t loop_dfields = {NULL, NULL, NDFIELDS};
static const he_check_opts_t loop_efields = {NULL, NULL, NEFIELDS};
static const he_check_opts_t loop_sfields = {NULL, NULL, NSFIELDS};
static const he_check_opts_t loop_smuts = {NULL, NULL, NSMUTS};
#define LOOP_TYPES (&loop_types)
#define LOOP_DFIELDS (&loop_dfields)
#define LOOP_EFIELDS (&loop_efields)
#define LOOP_SFIELDS (&loop_sfields)
#define LOOP_SMUTS (&loop_smuts)

START_TEST(test_validate__structure_and_bounds_checked)
{
  const smut_t *s = &smuts[_i];
  any_t m, out;
  char why[256];
  types[s->type].make(&m);
  s->mutate(&m);
  ck_assert_int_eq(types[s->type].validate(&m, why, sizeof why), HE_EINVAL);
  ck_assert_msg(strstr(why, s->want), "validate: reason '%s' lacks '%s'", why, s->want);
  if (!s->encodable) return;
  size_t len;
  uint8_t *b = encode(s->type, &m, &len);
  ck_assert_int_eq(decode_copy(s->type, b, len, &out, why, sizeof why), HE_EINVAL);
  ck_assert_msg(strstr(why, s->want), "decode: reason '%s' lacks '%s'", why, s->want);
  free(b);
}
END_TEST

/* ---- random corruption ------------------------------------------------------------------- */
/* Seeded random corruption of valid payloads (1-4 bytes overwritten, or cut, or both): every
 * outcome is one of the three codes, nothing crashes or over-reads (ASan), no allocation beyond
 * 1 MB, and whatever decodes also validates and re-encodes to the same length. */
static uint32_t rng_next(uint32_t *s)
{
  *s ^= *s << 13;
  *s ^= *s >> 17;
  *s ^= *s << 5;
  return *s;
}

START_TEST(test_validate__random_corruption_is_safe)
{
  int t = _i;
  any_t m, out;
  char why[256];
  size_t len;
  uint8_t *b = make_encoded(t, &m, &len);
  uint8_t *c = malloc(len);
  uint32_t seed = 0x9e3779b9u ^ (uint32_t)(t * 7919 + 1);
  int counts[3] = {0, 0, 0};
  for (int r = 0; r < 3000; r++) {
    memcpy(c, b, len);
    int nflip = 1 + (int)(rng_next(&seed) % 4);
    for (int k = 0; k < nflip; k++) c[8 + rng_next(&seed) % (len - 8)] = (uint8_t)rng_next(&seed);
    size_t l = (rng_next(&seed) % 4 == 0) ? rng_next(&seed) % (len + 1) : len;
    int rc = decode_copy(t, c, l, &out, why, sizeof why);
    ck_assert_msg(rc == HE_OK || rc == HE_EDECODE || rc == HE_EINVAL, "%s: rc %d", types[t].name, rc);
    ck_assert_msg(g_decode_malloc <= (1u << 20), "%s: allocated %zu bytes", types[t].name, g_decode_malloc);
    counts[-rc]++;
    if (rc == HE_OK) {
      ck_assert_int_eq(types[t].validate(&out, why, sizeof why), 0);
      ck_assert_int_eq(types[t].size(&out), (int)l);
      types[t].cleanup(&out);
    } else {
      ck_assert_msg(why[0] != 0, "%s: rejected without a reason", types[t].name);
    }
  }
  /* the corruption really reached both rejection paths */
  ck_assert_int_gt(counts[1], 0);
  if (t != T_STEREO) ck_assert_int_gt(counts[2], 0); /* stereo: most bytes are pixels or lengths */
  free(c);
  free(b);
}
END_TEST

/* ---- API edges --------------------------------------------------------------------------- */
START_TEST(test_validate__null_arguments_handled)
{
  char why[256];
  ck_assert_int_eq(he_validate_twist(NULL, why, sizeof why), HE_EINVAL);
  ck_assert_str_eq(why, "twist_t is NULL");
  ck_assert_int_eq(he_validate_features(NULL, NULL, 0), HE_EINVAL); /* why may be NULL */
  handeye_twist_t t;
  ck_assert_int_eq(he_decode_twist(NULL, 10, &t, why, sizeof why), HE_EDECODE);
  ck_assert_int_eq(he_decode_twist(NULL, 0, &t, why, sizeof why), HE_EDECODE);
  any_t m;
  make_twist(&m);
  size_t len;
  uint8_t *b = encode(T_TWIST, &m, &len);
  ck_assert_int_eq(he_decode_twist(b, len, NULL, why, sizeof why), HE_EINVAL);
  ck_assert_int_eq(he_decode_twist(b, len, &t, NULL, 0), HE_OK);
  ck_assert_double_eq(t.v_mmps[1], -5);
  /* the malloc wrap sees the LCM decoder's own allocations (so the huge-length checks mean something) */
  any_t f, fo;
  make_features(&f);
  size_t flen;
  uint8_t *fb = encode(T_FEATURES, &f, &flen);
  g_max_malloc = 0;
  int frc = he_decode_features(fb, flen, &fo.features, why, sizeof why);
  size_t fmax = g_max_malloc;
  ck_assert_int_eq(frc, HE_OK);
  ck_assert_uint_ge(fmax, 3 * sizeof(handeye_feature_t));
  handeye_features_t_decode_cleanup(&fo.features);
  free(fb);
  /* a short reason buffer is truncated, not overrun */
  char tiny[8];
  m.twist.v_mmps[0] = NAN;
  ck_assert_int_eq(he_validate_twist(&m.twist, tiny, sizeof tiny), HE_EINVAL);
  ck_assert_str_eq(tiny, "twist_t");
  free(b);
}
END_TEST

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"validate", "round_trip", test_validate__valid_message_round_trips, 0, LOOP_TYPES},
      {"validate", "truncated", test_validate__truncated_payloads_rejected, 0, LOOP_TYPES},
      {"validate", "fingerprint", test_validate__wrong_fingerprint_rejected, 0, LOOP_TYPES},
      {"validate", "huge_lengths", test_validate__huge_length_fields_rejected, 0, LOOP_TYPES},
      {"validate", "nonfinite", test_validate__nonfinite_doubles_rejected, 0, LOOP_DFIELDS},
      {"validate", "nonfinite", test_validate__every_double_type_is_covered, 0, NULL},
      {"validate", "enums", test_validate__out_of_range_enums_rejected, 0, LOOP_EFIELDS},
      {"validate", "strings", test_validate__overlong_strings_rejected, 0, LOOP_SFIELDS},
      {"validate", "structure", test_validate__structure_and_bounds_checked, 0, LOOP_SMUTS},
      {"validate", "random", test_validate__random_corruption_is_safe, 0, LOOP_TYPES},
      {"validate", "api", test_validate__null_arguments_handled, 0, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
