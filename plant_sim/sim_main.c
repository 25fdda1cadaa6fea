/* handeye-plant — the simulated arm, scene and stereo cameras (DESIGN.md §1).
 *
 * Subscribes HANDEYE_TWIST and HANDEYE_SIM_CONTROL; publishes HANDEYE_ARM_STATE, HANDEYE_SIM_TRUTH
 * and HANDEYE_IMAGES (unless headless) at their configured rates on the simulation clock, and
 * HANDEYE_HEARTBEAT at 4 Hz. Runs in real time (or at [sim] speed); headless it runs at
 * headless_speed (0 = as fast as possible). SIGINT/SIGTERM: the arm is brought to rest, then
 * exit 0. */
#include <errno.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "he/channels.h"
#include "he/log.h"
#include "he/proc.h"
#include "he/time.h"
#include "he/cmdseq.h"
#include "he/validate.h"
#include "lcmtypes/handeye_stereo_image_t.h"
#include "sim_world.h"

static const char usage[] =
    "usage: handeye-plant [--config FILE] [--lcm-url URL] [--set SECTION.KEY=VALUE]...\n"
    "                     [--print-config] [--help] [--version]\n"
    "  Simulated 6-DOF arm, scene and stereo cameras. Config: config/plant.ini (sections sim, arm,\n"
    "  control, camera), the camera file it names ([true.cameraN]) and the scene file.\n"
    "  --set sim.headless=true runs without images, faster than real time.\n"
    "  --print-config lists every plant.ini key with its range and default.\n";

typedef struct {
  sim_world_t *w;
  int64_t log_every;
  int64_t decode_errors, sim_controls, sim_controls_rejected;
  lcm_t *lcm;
  char ch_ack[HE_CHANNEL_NAME_MAX];
  he_cmdseq_t cmds;            /* SIM_CONTROL applied at most once, in order per sender */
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

/* Handles LCM traffic until the monotonic deadline (us), or only what is pending when
 * deadline <= now. Returns -1 on an LCM error. */
static int serve_until(lcm_t *lcm, int sigfd, int64_t deadline_us)
{
  for (int guard = 0; guard < 1000; guard++) {
    if (he_signals_stop_requested()) return 0;
    int64_t left = deadline_us - he_mono_us();
    if (left < 0) left = 0;
    struct pollfd fds[2] = {{lcm_get_fileno(lcm), POLLIN, 0}, {sigfd, POLLIN, 0}};
    struct timespec ts = {left / 1000000, (left % 1000000) * 1000};
    int r = ppoll(fds, 2, &ts, NULL);
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    if (fds[1].revents & POLLIN) he_signals_drain();
    if (fds[0].revents & POLLIN) {
      if (lcm_handle(lcm) != 0) return -1;
      continue;
    }
    if (r == 0) return 0;
  }
  return 0;
}

/* behind real time by more than this: the world paused, resume from now (not by racing). Two
 * frame periods at 20 Hz; measured on the shared 2-core CI VM: stalls of 100-250 ms of single
 * processes every few seconds, even at low load. */
#define SIM_RESYNC_US 100000

typedef struct {
  int64_t utime;
  uint8_t *img[2];
} frame_t;

int main(int argc, char **argv)
{
  int print_cfg = 0;
  he_args_t args;
  int r = he_args_parse(&args, argc, argv, "handeye-plant", "config/plant.ini", usage, extra_opt, &print_cfg);
  if (r != 0) return r > 0 ? 0 : 2;
  if (print_cfg) {
    sim_config_print();
    return 0;
  }
  he_log_init("handeye-plant", HE_LOG_INFO);

  int rc = 1;
  char err[512];
  static app_t app;
  frame_t ring[SIM_MAX_DELAY_FRAMES + 1];
  memset(ring, 0, sizeof ring);
  lcm_t *lcm = NULL, *lcm_img = NULL;
  app.w = sim_world_create(args.config_path, args.overrides, args.noverrides, err, sizeof err);
  if (!app.w) {
    he_error("configuration: %s", err);
    fprintf(stderr, "handeye-plant: %s\n", err);
    return 2;
  }
  sim_world_t *w = app.w;
  const sim_config_t *cfg = sim_world_config(w);
  char ch_twist[HE_CHANNEL_NAME_MAX], ch_ctl[HE_CHANNEL_NAME_MAX], ch_state[HE_CHANNEL_NAME_MAX],
      ch_truth[HE_CHANNEL_NAME_MAX], ch_img[HE_CHANNEL_NAME_MAX];
  const char *pf = cfg->channel_prefix;
  if (he_channel_name(ch_twist, sizeof ch_twist, pf, HE_CHANNEL_TWIST) ||
      he_channel_name(ch_ctl, sizeof ch_ctl, pf, HE_CHANNEL_SIM_CONTROL) ||
      he_channel_name(ch_state, sizeof ch_state, pf, HE_CHANNEL_ARM_STATE) ||
      he_channel_name(ch_truth, sizeof ch_truth, pf, HE_CHANNEL_SIM_TRUTH) ||
      he_channel_name(ch_img, sizeof ch_img, pf, HE_CHANNEL_IMAGES) ||
      he_channel_name(app.ch_ack, sizeof app.ch_ack, pf, HE_CHANNEL_ACK)) {
    he_error("configuration: [sim] channel_prefix '%s' is invalid (<= %d of [A-Za-z0-9_])", pf,
             HE_CHANNEL_PREFIX_MAX);
    goto out_world;
  }
  int sigfd = he_signals_init();
  lcm = lcm_create(args.lcm_url);
  if (sigfd < 0 || !lcm) {
    he_error("cannot join LCM at %s", args.lcm_url);
    goto out_world;
  }
  /* images on a bus of their own: only their receivers (the tracker) get 600 KB a frame;
   * publish-only, so this instance never opens a receive socket */
  if (cfg->images_lcm_url[0]) {
    lcm_img = lcm_create(cfg->images_lcm_url);
    if (!lcm_img) {
      he_error("cannot join the images LCM URL %s ([sim] images_lcm_url)", cfg->images_lcm_url);
      goto out_lcm;
    }
  }
  app.lcm = lcm;
  he_cmdseq_init(&app.cmds);
  lcm_subscribe(lcm, ch_twist, on_twist, &app);
  lcm_subscribe(lcm, ch_ctl, on_sim_control, &app);

  const bool render = !cfg->headless;
  const int W0 = sim_world_camera(w, 0)->cfg.width, H0 = sim_world_camera(w, 0)->cfg.height;
  const int W1 = sim_world_camera(w, 1)->cfg.width, H1 = sim_world_camera(w, 1)->cfg.height;
  if (render)
    for (int k = 0; k <= SIM_MAX_DELAY_FRAMES; k++) {
      ring[k].img[0] = malloc((size_t)W0 * H0);
      ring[k].img[1] = malloc((size_t)W1 * H1);
      if (!ring[k].img[0] || !ring[k].img[1]) {
        he_error("out of memory for the image ring");
        goto out_lcm;
      }
    }

  he_heartbeat_t hb;
  he_heartbeat_init(&hb, lcm, pf, "handeye-plant");
  int c_acc = he_heartbeat_counter(&hb, "twists_accepted");
  int c_rej = he_heartbeat_counter(&hb, "twists_rejected");
  int c_busy = he_heartbeat_counter(&hb, "twists_busy");
  int c_dm = he_heartbeat_counter(&hb, "deadman_trips");
  int c_frames = he_heartbeat_counter(&hb, "frames");
  int c_ctl = he_heartbeat_counter(&hb, "sim_controls");
  int c_ctlrej = he_heartbeat_counter(&hb, "sim_controls_rejected");
  int c_simms = he_heartbeat_counter(&hb, "sim_time_ms");

  double speed = cfg->headless ? cfg->headless_speed : cfg->speed;
  he_info("started: LCM %s, images on %s, %s, speed %s%g, control %g Hz, physics %d Hz", args.lcm_url,
          lcm_img ? cfg->images_lcm_url : "the same bus", render ? "rendering" : "headless", speed > 0 ? "" : "max ", speed, cfg->ctrl.rate_hz,
          cfg->physics_hz);

  const int64_t period = sim_world_control_period_us(w);
  int64_t next_state = 0, next_truth = 0, next_img = 0;
  int64_t state_seq = 0, truth_seq = 0, img_seq = 0, last_img_seq = -1, frames_rendered = 0;
  int64_t wall0 = he_mono_us();
  sim_world_set_start_utime(w, he_utime_now());
  const sim_ctrl_t *ctrl = sim_world_ctrl(w);

  while (!he_signals_stop_requested()) {
    int64_t t = sim_world_time_us(w);
    if (t >= next_state) {
      handeye_arm_state_t m;
      sim_world_arm_state(w, &m, state_seq++);
      handeye_arm_state_t_publish(lcm, ch_state, &m);
      next_state += 1000000 / cfg->state_hz;
    }
    if (render && t >= next_img) {
      frame_t *f = &ring[frames_rendered % (SIM_MAX_DELAY_FRAMES + 1)];
      f->utime = sim_world_utime(w);
      if (sim_world_render(w, 0, f->img[0]) || sim_world_render(w, 1, f->img[1])) {
        he_error("rendering failed");
        goto out_lcm;
      }
      frames_rendered++;
      int64_t k = frames_rendered - 1 - cfg->frame_delay;
      if (k >= 0) {
        frame_t *pub = &ring[k % (SIM_MAX_DELAY_FRAMES + 1)];
        handeye_stereo_image_t si;
        memset(&si, 0, sizeof si);
        si.utime = pub->utime;   /* the capture time, however late it is sent */
        si.seq = img_seq;
        si.source = (char *)cfg->source;
        for (int i = 0; i < 2; i++) {
          const sim_camera_t *cam = sim_world_camera(w, i);
          handeye_camera_image_t *ci = &si.images[i];
          ci->camera = (int8_t)i;
          ci->width = cam->cfg.width;
          ci->height = cam->cfg.height;
          ci->stride = cam->cfg.width;
          ci->pixelformat = HANDEYE_CAMERA_IMAGE_T_FORMAT_GRAY8;
          ci->size = cam->cfg.width * cam->cfg.height;
          ci->data = pub->img[i];
        }
        handeye_stereo_image_t_publish(lcm_img ? lcm_img : lcm, ch_img, &si);
        last_img_seq = img_seq++;
      }
      next_img += 1000000 / cfg->image_hz;
    }
    if (t >= next_truth && cfg->publish_truth) {
      handeye_sim_truth_t m;
      sim_world_truth(w, &m, truth_seq++, last_img_seq);
      handeye_sim_truth_t_publish(lcm, ch_truth, &m);
      next_truth += 1000000 / cfg->truth_hz;
    }
    hb.counter_values[c_acc] = ctrl->accepted;
    hb.counter_values[c_rej] = ctrl->rejected;
    hb.counter_values[c_busy] = ctrl->busy;
    hb.counter_values[c_dm] = ctrl->deadman_trips;
    hb.counter_values[c_frames] = img_seq;
    hb.counter_values[c_ctl] = app.sim_controls;
    hb.counter_values[c_ctlrej] = app.sim_controls_rejected;
    hb.counter_values[c_simms] = t / 1000;
    hb.health = ctrl->state == HANDEYE_ARM_STATE_T_STATE_FROZEN ? HANDEYE_HEARTBEAT_T_HEALTH_WARN
                                                                 : HANDEYE_HEARTBEAT_T_HEALTH_OK;
    snprintf(hb.detail, sizeof hb.detail, "state %d mode %d sim %.1f s%s", ctrl->state, ctrl->mode,
             t / 1e6, render ? "" : " headless");
    he_heartbeat_poll(&hb);

    sim_world_advance(w);
    int64_t deadline = speed > 0 ? wall0 + (int64_t)(sim_world_time_us(w) / speed) : 0;
    if (speed > 0 && he_mono_us() - deadline > SIM_RESYNC_US) {
      /* stalled (suspended, overloaded, a VM whose vCPU was descheduled): do not race through
       * the backlog, resume from now. Racing would publish frames stamped in the past (the
       * daemon sees them as stale) and apply the twists of the gap all at once. */
      int64_t lag = he_mono_us() - deadline;
      wall0 += lag;
      deadline += lag;
      /* message stamps stay on the wall clock */
      sim_world_set_start_utime(w, sim_world_utime(w) - sim_world_time_us(w) + lag);
      he_warn("fell %.0f ms behind real time: resuming from now", lag / 1e3);
    }
    if (serve_until(lcm, sigfd, deadline) < 0) {
      he_error("LCM receive failed");
      goto out_lcm;
    }
  }

  /* shutdown: bring the arm to rest (at most 1 s of simulated braking), report, leave */
  he_info("stop requested: bringing the arm to rest");
  {
    handeye_twist_t stop;
    memset(&stop, 0, sizeof stop);
    stop.mode = HANDEYE_TWIST_T_MODE_STOP;
    stop.utime = sim_world_utime(w);
    sim_world_twist(w, &stop, err, sizeof err);
    for (int k = 0; k < 1000000 / period; k++) {
      sim_world_advance(w);
      double m[SIM_NJ], md[SIM_NJ], mx = 0;
      sim_arm_link_q(sim_world_arm(w), m, md);
      for (int i = 0; i < SIM_NJ; i++) mx = fabs(md[i]) > mx ? fabs(md[i]) : mx;
      if (mx < 1e-3) break;
    }
    handeye_arm_state_t m;
    sim_world_arm_state(w, &m, state_seq++);
    handeye_arm_state_t_publish(lcm, ch_state, &m);
  }
  he_info("stopped after %.1f s simulated, %lld frames", sim_world_time_us(w) / 1e6, (long long)img_seq);
  rc = 0;
out_lcm:
  for (int k = 0; k <= SIM_MAX_DELAY_FRAMES; k++) {
    free(ring[k].img[0]);
    free(ring[k].img[1]);
  }
  if (lcm_img) lcm_destroy(lcm_img);
  lcm_destroy(lcm);
out_world:
  sim_world_destroy(w);
  return rc;
}
