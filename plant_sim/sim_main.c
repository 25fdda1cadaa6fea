/* handeye-plant — the simulated arm, scene and stereo cameras (DESIGN.md §1).
 *
 * Subscribes HANDEYE_TWIST, HANDEYE_SIM_CONTROL and HANDEYE_GRIPPER_COMMAND; publishes HANDEYE_ARM_STATE, HANDEYE_SIM_TRUTH
 * and HANDEYE_IMAGES (unless headless) at their configured rates on the simulation clock, and
 * HANDEYE_HEARTBEAT at 4 Hz. Runs in real time (or at [sim] speed); headless it runs at
 * headless_speed (0 = as fast as possible). SIGINT/SIGTERM: the arm is brought to rest, then
 * exit 0. */
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "he/channels.h"
#include "he/log.h"
#include "he/loop.h"
#include "he/proc.h"
#include "he/time.h"
#include "he/cmdseq.h"
#include "he/validate.h"
#include "sim_budget.h"
#include "sim_frame.h"
#include "sim_world.h"

static const char usage[] =
    "usage: handeye-plant [--config FILE] [--lcm-url URL] [--set SECTION.KEY=VALUE]...\n"
    "                     [--print-config] [--help] [--version]\n"
    "  Simulated 6-DOF arm, scene and stereo cameras. Config: config/plant.ini (sections sim,\n"
    "  gripper, arm, control, camera), the camera file it names ([true.cameraN]) and the scene file.\n"
    "  --set sim.headless=true runs without images, faster than real time.\n"
    "  --print-config lists every plant.ini key with its range and default.\n";

typedef struct {
  sim_world_t *w;
  int64_t log_every;
  int64_t decode_errors, sim_controls, sim_controls_rejected;
  lcm_t *lcm;
  char ch_ack[HE_CHANNEL_NAME_MAX];
  he_cmdseq_t cmds;            /* SIM_CONTROL applied at most once, in order per sender */
  char ch_grip[HE_CHANNEL_NAME_MAX];
  int64_t gripper_commands, gripper_commands_rejected;
  he_cmdseq_t grip_cmds;       /* GRIPPER_COMMAND: the same, its own target */
} app_t;

static int extra_opt(int argc, char **argv, int i, void *user)
{
  (void)argc;
  if (!strcmp(argv[i], "--print-config")) {
    *(int *)user = 1;
    return 1;
  }
  return 0;
}

static void on_twist(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
  (void)ch;
  app_t *app = user;
  sim_ctrl_t *c = sim_world_ctrl(app->w);
  handeye_twist_t t;
  char why[256];
  if (he_decode_twist(rb->data, rb->data_size, &t, why, sizeof why) != 0) {
    sim_ctrl_reject(c);
    if (c->rejected <= 10 || c->rejected % 100 == 0)
      he_warn("twist rejected (%lld so far): %s; stopping the arm", (long long)c->rejected, why);
    return;
  }
  int r = sim_world_twist(app->w, &t, why, sizeof why);
  if (r == SIM_TWIST_REJECTED && (c->rejected <= 10 || c->rejected % 100 == 0))
    he_warn("twist seq %lld rejected (%lld so far): %s; stopping the arm", (long long)t.seq,
            (long long)c->rejected, why);
  handeye_twist_t_decode_cleanup(&t);
}

static void on_sim_control(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
  (void)ch;
  app_t *app = user;
  handeye_sim_control_t m;
  char why[256];
  app->sim_controls++;
  if (he_decode_sim_control(rb->data, rb->data_size, &m, why, sizeof why) != 0) {
    app->sim_controls_rejected++;
    he_warn("SIM_CONTROL rejected: %s", why);
    return;
  }
  /* one target: a sender's commands apply in its order (a late copy of an older one never
   * runs after a newer one; a camera move is relative, so never twice) */
  he_cmd_verdict_t v = he_cmdseq_accept(&app->cmds, m.sender, m.seq, NULL, 0);
  int8_t result = he_cmd_verdict_result(v);
  snprintf(why, sizeof why, "%s", he_cmd_verdict_name(v));
  if (v == HE_CMD_APPLY && sim_world_sim_control(app->w, &m, why, sizeof why) != 0) {
    app->sim_controls_rejected++;
    result = HANDEYE_ACK_T_RESULT_REFUSED;
    he_warn("SIM_CONTROL %s/%lld command %d rejected: %s", m.sender, (long long)m.seq,
            m.command, why);
  } else if (v == HE_CMD_APPLY) {
    snprintf(why, sizeof why, "applied command %d", m.command);
  }
  he_cmd_ack(app->lcm, app->ch_ack, "handeye-plant", HE_CHANNEL_SIM_CONTROL, m.sender, m.seq,
             result, why);
  handeye_sim_control_t_decode_cleanup(&m);
}

static void on_gripper_command(const lcm_recv_buf_t *rb, const char *ch, void *user)
{
  (void)ch;
  app_t *app = user;
  handeye_gripper_command_t m;
  char why[256];
  app->gripper_commands++;
  int rc = he_decode_gripper_command(rb->data, rb->data_size, &m, why, sizeof why);
  if (rc != 0) {
    app->gripper_commands_rejected++;
    he_warn("GRIPPER_COMMAND rejected: %s", why);
    /* a command whose identity survived decoding hears why it was refused */
    if (rc == HE_EINVAL && handeye_gripper_command_t_decode(rb->data, 0, (int)rb->data_size, &m) > 0) {
      if (m.sender && m.sender[0] && m.seq > 0)
        he_cmd_ack(app->lcm, app->ch_ack, "handeye-plant", HE_CHANNEL_GRIPPER_COMMAND, m.sender, m.seq,
                   HANDEYE_ACK_T_RESULT_REFUSED, why);
      handeye_gripper_command_t_decode_cleanup(&m);
    }
    return;
  }
  he_cmd_verdict_t v = he_cmdseq_accept(&app->grip_cmds, m.sender, m.seq, NULL, 0);
  int8_t result = he_cmd_verdict_result(v);
  bool close = m.command == HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE;
  snprintf(why, sizeof why, "%s", he_cmd_verdict_name(v));
  if (v == HE_CMD_APPLY && sim_world_gripper(app->w, close, why, sizeof why) != 0) {
    app->gripper_commands_rejected++;
    result = HANDEYE_ACK_T_RESULT_REFUSED;
    he_warn("GRIPPER_COMMAND %s/%lld rejected: %s", m.sender, (long long)m.seq, why);
  } else if (v == HE_CMD_APPLY) {
    snprintf(why, sizeof why, "gripper %s", close ? "closing" : "opening");
  }
  he_cmd_ack(app->lcm, app->ch_ack, "handeye-plant", HE_CHANNEL_GRIPPER_COMMAND, m.sender, m.seq,
             result, why);
  handeye_gripper_command_t_decode_cleanup(&m);
}

/* behind real time by more than this: the world paused, resume from now (not by racing):
 * two frame periods at 20 Hz. */
#define SIM_RESYNC_US 100000

/* A slot of the frame-delay ring: a rendered frame, held as the message it is sent as. */
typedef struct {
  int64_t utime;               /* capture time */
  sim_frame_t msg;
} frame_t;

/* The process: the world, its buses and what it publishes when. */
typedef struct {
  app_t app;
  sim_world_t *w;
  const sim_config_t *cfg;
  lcm_t *lcm, *lcm_img;
  char ch_twist[HE_CHANNEL_NAME_MAX], ch_ctl[HE_CHANNEL_NAME_MAX], ch_state[HE_CHANNEL_NAME_MAX],
      ch_truth[HE_CHANNEL_NAME_MAX], ch_img[HE_CHANNEL_NAME_MAX];
  bool render;
  bool wall_clock;   /* real time (speed 1): message stamps follow the wall clock */
  frame_t ring[SIM_MAX_DELAY_FRAMES + 1];
  int64_t next_state, next_truth, next_img;
  int64_t state_seq, truth_seq, img_seq, last_img_seq, frames_rendered;
  sim_budget_t budget;   /* render + publish against the frame period */
  he_heartbeat_t hb;
  int c_acc, c_rej, c_busy, c_dm, c_frames, c_ctl, c_ctlrej, c_simms, c_freezes, c_frozen;
  int c_late, c_over;
  int c_grip, c_griprej;
} plant_t;

static int plant_channels(plant_t *p)
{
  const char *pf = p->cfg->channel_prefix;
  if (he_channel_name(p->ch_twist, sizeof p->ch_twist, pf, HE_CHANNEL_TWIST) ||
      he_channel_name(p->ch_ctl, sizeof p->ch_ctl, pf, HE_CHANNEL_SIM_CONTROL) ||
      he_channel_name(p->ch_state, sizeof p->ch_state, pf, HE_CHANNEL_ARM_STATE) ||
      he_channel_name(p->ch_truth, sizeof p->ch_truth, pf, HE_CHANNEL_SIM_TRUTH) ||
      he_channel_name(p->ch_img, sizeof p->ch_img, pf, HE_CHANNEL_IMAGES) ||
      he_channel_name(p->app.ch_ack, sizeof p->app.ch_ack, pf, HE_CHANNEL_ACK) ||
      he_channel_name(p->app.ch_grip, sizeof p->app.ch_grip, pf, HE_CHANNEL_GRIPPER_COMMAND)) {
    he_error("configuration: [sim] channel_prefix '%s' is invalid (<= %d of [A-Za-z0-9_])", pf,
             HE_CHANNEL_PREFIX_MAX);
    return -1;
  }
  return 0;
}

/* The buses: control and state on url; images on a bus of their own when configured (only
 * their receivers, the tracker, get 600 KB a frame; publish-only, so this instance never
 * opens a receive socket). */
static int plant_lcm(plant_t *p, const char *url)
{
  p->lcm = lcm_create(url);
  if (!p->lcm) {
    he_error("cannot join LCM at %s", url);
    return -1;
  }
  if (p->cfg->images_lcm_url[0]) {
    p->lcm_img = lcm_create(p->cfg->images_lcm_url);
    if (!p->lcm_img) {
      he_error("cannot join the images LCM URL %s ([sim] images_lcm_url)", p->cfg->images_lcm_url);
      return -1;
    }
  }
  p->app.lcm = p->lcm;
  he_cmdseq_init(&p->app.cmds);
  lcm_subscribe(p->lcm, p->ch_twist, on_twist, &p->app);
  lcm_subscribe(p->lcm, p->ch_ctl, on_sim_control, &p->app);
  he_cmdseq_init(&p->app.grip_cmds);
  lcm_subscribe(p->lcm, p->app.ch_grip, on_gripper_command, &p->app);
  return 0;
}

/* The frames rendered but not yet sent ([camera] frame_delay), each slot its own message. */
static int plant_ring(plant_t *p)
{
  if (!p->render) return 0;
  int width[2], height[2];
  for (int i = 0; i < 2; i++) {
    width[i] = sim_world_camera(p->w, i)->cfg.width;
    height[i] = sim_world_camera(p->w, i)->cfg.height;
  }
  char err[256];
  for (int k = 0; k <= SIM_MAX_DELAY_FRAMES; k++)
    if (sim_frame_init(&p->ring[k].msg, p->cfg->source, width, height, err, sizeof err) != 0) {
      he_error("the image ring: %s", err);
      return -1;
    }
  return 0;
}

static void plant_heartbeat_init(plant_t *p)
{
  he_heartbeat_t *hb = &p->hb;
  he_heartbeat_init(hb, p->lcm, p->cfg->channel_prefix, "handeye-plant");
  p->c_acc = he_heartbeat_counter(hb, "twists_accepted");
  p->c_rej = he_heartbeat_counter(hb, "twists_rejected");
  p->c_busy = he_heartbeat_counter(hb, "twists_busy");
  p->c_dm = he_heartbeat_counter(hb, "deadman_trips");
  p->c_frames = he_heartbeat_counter(hb, "frames");
  p->c_ctl = he_heartbeat_counter(hb, "sim_controls");
  p->c_ctlrej = he_heartbeat_counter(hb, "sim_controls_rejected");
  p->c_simms = he_heartbeat_counter(hb, "sim_time_ms");
  p->c_freezes = he_heartbeat_counter(hb, "freezes");
  p->c_frozen = he_heartbeat_counter(hb, "frozen_ms");
  p->c_late = he_heartbeat_counter(hb, "frames_late");
  p->c_over = he_heartbeat_counter(hb, "frames_over_budget");
  p->c_grip = he_heartbeat_counter(hb, "gripper_commands");
  p->c_griprej = he_heartbeat_counter(hb, "gripper_commands_rejected");
}

/* The oldest frame of the ring, once frame_delay newer ones were rendered: its message, stamped
 * with its capture time however late it is sent. */
static void publish_delayed_frame(plant_t *p)
{
  int64_t k = p->frames_rendered - 1 - p->cfg->frame_delay;
  if (k < 0) return;
  frame_t *pub = &p->ring[k % (SIM_MAX_DELAY_FRAMES + 1)];
  sim_frame_stamp(&pub->msg, pub->utime, p->img_seq);
  sim_frame_publish(&pub->msg, p->lcm_img ? p->lcm_img : p->lcm, p->ch_img);
  p->last_img_seq = p->img_seq++;
}

/* CPU time of this thread, us. */
static int64_t cpu_us(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* Renders the stereo frame of now into the ring and publishes the one due (frame_delay), timed
 * against the frame period. Returns -1 if rendering failed. */
static int render_frame(plant_t *p)
{
  int64_t wall0 = he_mono_us(), cpu0 = cpu_us();
  frame_t *f = &p->ring[p->frames_rendered % (SIM_MAX_DELAY_FRAMES + 1)];
  f->utime = sim_world_utime(p->w);
  if (sim_world_render(p->w, 0, f->msg.img[0]) || sim_world_render(p->w, 1, f->msg.img[1])) {
    he_error("rendering failed");
    return -1;
  }
  p->frames_rendered++;
  publish_delayed_frame(p);
  int64_t wall1 = he_mono_us();
  if (sim_budget_frame(&p->budget, wall1 - wall0, cpu_us() - cpu0, wall1)) {
    char msg[512];
    sim_budget_warning(&p->budget, msg, sizeof msg);
    he_warn("%s", msg);
  }
  return 0;
}

/* ARM_STATE, the images and SIM_TRUTH that are due at sim time t. Returns -1 if rendering
 * failed. */
static int publish_due(plant_t *p, int64_t t)
{
  const sim_config_t *cfg = p->cfg;
  if (t >= p->next_state) {
    handeye_arm_state_t m;
    sim_world_arm_state(p->w, &m, p->state_seq++);
    handeye_arm_state_t_publish(p->lcm, p->ch_state, &m);
    p->next_state += 1000000 / cfg->state_hz;
  }
  if (p->render && t >= p->next_img) {
    if (render_frame(p) != 0) return -1;
    p->next_img += 1000000 / cfg->image_hz;
  }
  if (t >= p->next_truth && cfg->publish_truth) {
    handeye_sim_truth_t m;
    sim_world_truth(p->w, &m, p->truth_seq++, p->last_img_seq);
    handeye_sim_truth_t_publish(p->lcm, p->ch_truth, &m);
    p->next_truth += 1000000 / cfg->truth_hz;
  }
  return 0;
}

/* One control period of the world, on the loop's step timer (real time / speed). */
static void on_step(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  plant_t *p = user;
  if (f->resynced) {
    /* stalled (suspended, overloaded, a VM whose vCPU was descheduled): do not race through
     * the backlog, resume from now. Racing would publish frames stamped in the past (the
     * daemon sees them as stale) and apply the twists of the gap all at once. Message stamps
     * stay on the wall clock. */
    sim_world_set_start_utime(p->w, sim_world_utime(p->w) - sim_world_time_us(p->w) + f->late_us);
    he_warn("fell %.0f ms behind real time: resuming from now", f->late_us / 1e3);
  }
  if (p->wall_clock) {
    /* A paused virtual machine can step the wall clock on resume while the monotonic clock
     * (the loop's) saw no gap: stamps would then lag the wall clock for good, and every frame
     * would be stale to the daemon. A camera stamps with the wall clock; so does the plant. */
    int64_t drift = he_utime_now() - sim_world_utime(p->w);
    if (drift > SIM_RESYNC_US || drift < -SIM_RESYNC_US) {
      sim_world_set_start_utime(p->w, sim_world_utime(p->w) - sim_world_time_us(p->w) + drift);
      he_warn("wall clock stepped %.0f ms against the simulation clock: stamps follow it",
              drift / 1e3);
    }
  }
  if (he_lcm_drain(p->lcm) < 0) {   /* a step sees every twist that arrived before it */
    he_error("LCM receive failed");
    he_loop_stop(l, -1);
    return;
  }
  if (publish_due(p, sim_world_time_us(p->w)) != 0) {
    he_loop_stop(l, -1);
    return;
  }
  sim_world_advance(p->w);
}

static void on_heartbeat(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  (void)f;
  plant_t *p = user;
  const sim_ctrl_t *ctrl = sim_world_ctrl(p->w);
  int64_t *v = p->hb.counter_values;
  int64_t t = sim_world_time_us(p->w);
  v[p->c_acc] = ctrl->accepted;
  v[p->c_rej] = ctrl->rejected;
  v[p->c_busy] = ctrl->busy;
  v[p->c_dm] = ctrl->deadman_trips;
  v[p->c_frames] = p->img_seq;
  v[p->c_ctl] = p->app.sim_controls;
  v[p->c_ctlrej] = p->app.sim_controls_rejected;
  v[p->c_simms] = t / 1000;
  v[p->c_freezes] = he_loop_stats(l)->freezes;
  v[p->c_frozen] = he_loop_stats(l)->frozen_us / 1000;
  v[p->c_late] = p->budget.late;
  v[p->c_over] = p->budget.over;
  v[p->c_grip] = p->app.gripper_commands;
  v[p->c_griprej] = p->app.gripper_commands_rejected;
  p->hb.health = ctrl->state == HANDEYE_ARM_STATE_T_STATE_FROZEN ? HANDEYE_HEARTBEAT_T_HEALTH_WARN
                                                                  : HANDEYE_HEARTBEAT_T_HEALTH_OK;
  snprintf(p->hb.detail, sizeof p->hb.detail, "state %d mode %d sim %.1f s%s", ctrl->state,
           ctrl->mode, t / 1e6, p->render ? "" : " headless");
  he_heartbeat_publish(&p->hb);
}

/* The world in real time / speed (0: a step on every iteration, as fast as possible) until a
 * signal (0) or a failure (-1). */
static int plant_run(plant_t *p, double speed)
{
  int rc = -1;
  he_loop_t *l = he_loop_create(NULL);
  int64_t period = sim_world_control_period_us(p->w);
  p->wall_clock = speed == 1.0;
  he_loop_timer_cfg_t step = {.period_us = speed > 0 ? llround((double)period / speed) : 0,
                              .catch_up = true, .resync_us = speed > 0 ? SIM_RESYNC_US : 0};
  he_loop_timer_cfg_t hb = {.period_us = HE_HEARTBEAT_PERIOD_US};
  if (l) {
    int64_t now = he_loop_now(l);
    sim_world_set_start_utime(p->w, he_utime_now());
    he_loop_set_freeze(l, HE_LOOP_FREEZE_MIN_US, HE_LOOP_FREEZE_CAP_US);
    if (he_loop_add_signals(l) == 0 && he_loop_add_lcm(l, p->lcm) == 0 &&
        he_loop_add_timer(l, &step, now, on_step, p) >= 0 &&
        he_loop_add_timer(l, &hb, now, on_heartbeat, p) >= 0)
      rc = he_loop_run(l);
    else
      he_error("cannot set up the event loop");
  }
  he_loop_destroy(l);
  return rc;
}

/* Shutdown: bring the arm to rest (at most 1 s of simulated braking), report it. */
static void plant_brake(plant_t *p)
{
  he_info("stop requested: bringing the arm to rest");
  handeye_twist_t stop;
  char err[256];
  memset(&stop, 0, sizeof stop);
  stop.mode = HANDEYE_TWIST_T_MODE_STOP;
  stop.utime = sim_world_utime(p->w);
  sim_world_twist(p->w, &stop, err, sizeof err);
  for (int k = 0; k < 1000000 / sim_world_control_period_us(p->w); k++) {
    sim_world_advance(p->w);
    double m[SIM_NJ], md[SIM_NJ], mx = 0;
    sim_arm_link_q(sim_world_arm(p->w), m, md);
    for (int i = 0; i < SIM_NJ; i++) mx = fabs(md[i]) > mx ? fabs(md[i]) : mx;
    if (mx < 1e-3) break;
  }
  handeye_arm_state_t m;
  sim_world_arm_state(p->w, &m, p->state_seq++);
  handeye_arm_state_t_publish(p->lcm, p->ch_state, &m);
}

static void plant_fini(plant_t *p)
{
  for (int k = 0; k <= SIM_MAX_DELAY_FRAMES; k++) sim_frame_fini(&p->ring[k].msg);
  if (p->lcm_img) lcm_destroy(p->lcm_img);
  if (p->lcm) lcm_destroy(p->lcm);
  sim_world_destroy(p->w);
}

int main(int argc, char **argv)
{
  int print_cfg = 0;
  he_args_t args;
  int st = he_main_start(&args, argc, argv, "handeye-plant", "config/plant.ini", usage,
                         extra_opt, &print_cfg, HE_LOG_INFO);
  if (st >= 0) return st;
  if (print_cfg) {
    sim_config_print();
    return 0;
  }

  char err[512];
  static plant_t p;
  p.last_img_seq = -1;
  p.w = p.app.w = sim_world_create(args.config_path, args.overrides, args.noverrides, err,
                                   sizeof err);
  if (!p.w) {
    he_error("configuration: %s", err);
    fprintf(stderr, "handeye-plant: %s\n", err);
    return 2;
  }
  p.cfg = sim_world_config(p.w);
  p.render = !p.cfg->headless;
  int rc = 1;
  if (plant_channels(&p) != 0 || plant_lcm(&p, args.lcm_url) != 0 || plant_ring(&p) != 0)
    goto out;
  plant_heartbeat_init(&p);
  double speed = p.cfg->headless ? p.cfg->headless_speed : p.cfg->speed;
  if (p.render) sim_budget_init(&p.budget, p.cfg->image_hz, speed, SIM_BUDGET_WARN_EVERY_US);
  he_info("started: LCM %s, images on %s, %s, speed %s%g, control %g Hz, physics %d Hz",
          args.lcm_url, p.lcm_img ? p.cfg->images_lcm_url : "the same bus",
          p.render ? "rendering" : "headless", speed > 0 ? "" : "max ", speed,
          p.cfg->ctrl.rate_hz, p.cfg->physics_hz);
  if (plant_run(&p, speed) == 0) {
    plant_brake(&p);
    he_info("stopped after %.1f s simulated, %lld frames (%lld late, %lld over budget)",
            sim_world_time_us(p.w) / 1e6, (long long)p.img_seq, (long long)p.budget.late,
            (long long)p.budget.over);
    rc = 0;
  }
out:
  plant_fini(&p);
  return rc;
}
