// handeye-tracker — the vision machine (report §5): stereo frames in (HANDEYE_IMAGES over LCM,
// two video files / image folders, or two live cameras), named features out (HANDEYE_FEATURES,
// pixels, per-camera status and sigma), placement and setpoints by HANDEYE_TRACKER_COMMAND,
// HEARTBEAT at 4 Hz with counters frames, dropped, features_lost. See docs/tracker.md.
#include <lcm/lcm.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "he/channels.h"
#include "he/cmdseq.h"
#include "he/log.h"
#include "he/loop.h"
#include "he/proc.h"
#include "he/time.h"
#include "he/validate.h"
#include "lcmtypes/handeye_features_t.h"
#include "trk_config.h"
#include "trk_source.h"
#include "trk_track.h"

namespace {

const char usage[] =
    "usage: handeye-tracker [--config FILE] [--lcm-url URL] [--set SECTION.KEY=VALUE]...\n"
    "                       [--print-config] [--replay IN OUT] [--help] [--version]\n"
    "  Tracks the features of FILE (default config/tracker.ini) in stereo frames and publishes\n"
    "  HANDEYE_FEATURES. --print-config lists every [tracker]/[edge]/[corner]/[line]/[track]\n"
    "  key. Feature sections: [feature NAME] type = corner|line|setpoint|line2 (docs/tracker.md).\n"
    "  --replay IN OUT: deterministic replay: every HANDEYE_IMAGES and HANDEYE_TRACKER_COMMAND of\n"
    "  the LCM log IN in its order, the FEATURES written to the log OUT (one per frame; the\n"
    "  frame's utime and seq), exit 0 at IN's end; --lcm-url is not used, no heartbeat.\n";

struct App {
  lcm_t *lcm = nullptr;
  lcm_t *out = nullptr;           // where FEATURES go (= lcm; --replay: the output log)
  int64_t out_errors = 0;
  lcm_t *lcm_img = nullptr;   // images on a bus of their own ([tracker] images_lcm_url), or null
  trk::Config cfg;
  trk::Tracker tracker;
  trk::FrameCheck fc;
  he_heartbeat_t hb;
  int c_frames = -1, c_dropped = -1, c_lost = -1, c_badcmd = -1, c_missed = -1, c_freezes = -1,
      c_frozen = -1;
  int64_t last_seq = -1;
  std::string ch_features, ch_images, ch_command, ch_ack;
  he_cmdseq_t cmds;               // at-most-once, never-backwards commands (he/cmdseq.h)
  handeye_feature_t storage[trk::kMaxFeatures];
  std::vector<int> prev_status;   // 2 per feature, for logging transitions
  std::string last_drop_reason;
  int64_t drops_since_log = 0;

  void count(int idx, int64_t add = 1) { if (idx >= 0) hb.counter_values[idx] += add; }

  void drop(const std::string &why)
  {
    count(c_dropped);
    // log the first of a run of bad frames and then every 100th, not every frame
    if (why != last_drop_reason || ++drops_since_log % 100 == 0) {
      he_warn("frame dropped: %s", why.c_str());
      last_drop_reason = why;
      drops_since_log = 0;
    }
  }

  void process(const trk::Image img[2], int64_t utime, int64_t seq)
  {
    // frames the source numbered but that never arrived (lost on the network, or bad)
    if (last_seq >= 0 && seq > last_seq + 1) count(c_missed, seq - last_seq - 1);
    last_seq = seq;
    int64_t t0 = he_mono_us();
    tracker.process(img, utime);
    handeye_features_t msg;
    memset(&msg, 0, sizeof msg);
    int lost = tracker.fill(&msg, storage);
    msg.utime = utime;
    msg.seq = seq;
    msg.process_us = he_mono_us() - t0;
    if (handeye_features_t_publish(out, ch_features.c_str(), &msg) != 0) out_errors++;
    count(c_frames);
    hb.counter_values[c_lost] = lost;
    hb.health = lost ? HANDEYE_HEARTBEAT_T_HEALTH_WARN : HANDEYE_HEARTBEAT_T_HEALTH_OK;
    snprintf(hb.detail, sizeof hb.detail, "%d features, %d feature-camera slots lost",
             msg.nfeatures, lost);
    last_drop_reason.clear();
    // transitions of (status, reason): "tool.tl camera 0: ok -> lost (outside the image)"
    static const char *names[] = {"ok", "weak", "lost"};
    prev_status.resize((size_t)2 * tracker.count(), -1);
    for (int i = 0; i < tracker.count(); i++)
      for (int k = 0; k < 2; k++) {
        const trk::Feature *f = tracker.get(i);
        if (!f->in_cam[k]) continue;
        int st = msg.features[i].status[k];
        int why = st == HANDEYE_FEATURE_T_STATUS_LOST ? f->cam[k].reason : trk::LR_NONE;
        int now = 8 * st + why;
        int &pr = prev_status[(size_t)(2 * i + k)];
        if (pr != now && !(pr == -1 && st == HANDEYE_FEATURE_T_STATUS_LOST && !f->cam[k].placed))
          he_info("%s camera %d: %s -> %s%s%s%s", f->name.c_str(), k,
                  pr < 0 ? "new" : names[pr / 8], names[st], why ? " (" : "",
                  trk::lost_reason_name(why), why ? ")" : "");
        pr = now;
      }
  }
};

void on_images(const lcm_recv_buf_t *rbuf, const char *, void *user)
{
  App *a = static_cast<App *>(user);
  handeye_stereo_image_t m;  // a view into rbuf: the pixels are tracked where they were received
  char why[256];
  if (he_view_stereo_image(rbuf->data, rbuf->data_size, &m, why, sizeof why) != HE_OK) {
    a->drop(std::string("bad HANDEYE_IMAGES message: ") + why);
    return;
  }
  trk::Image img[2];
  std::string bad = trk::frame_check_stereo(&a->fc, &m, img);
  if (bad.empty()) a->process(img, m.utime, m.seq);
  else a->drop(bad);
}

void on_command(const lcm_recv_buf_t *rbuf, const char *, void *user)
{
  App *a = static_cast<App *>(user);
  handeye_tracker_command_t m;
  char why[256];
  if (he_decode_tracker_command(rbuf->data, rbuf->data_size, &m, why, sizeof why) != HE_OK) {
    a->count(a->c_badcmd);
    he_warn("bad HANDEYE_TRACKER_COMMAND rejected: %s", why);
    return;
  }
  // the targets of a command: the feature in its camera (a setpoint: in both; camera -1: both)
  std::string tg[2];
  int ntg = 0;
  bool per_camera = m.command == HANDEYE_TRACKER_COMMAND_T_CMD_INIT_CORNER ||
                    m.command == HANDEYE_TRACKER_COMMAND_T_CMD_INIT_LINE ||
                    m.command == HANDEYE_TRACKER_COMMAND_T_CMD_REMOVE;
  for (int k = 0; k < 2; k++)
    if (!per_camera || m.camera < 0 || m.camera == k)
      tg[ntg++] = std::string(m.name) + (per_camera ? "@" + std::to_string(k) : "");
  if (!per_camera) ntg = 1;
  const char *tgp[2] = {tg[0].c_str(), tg[1].c_str()};
  he_cmd_verdict_t v = he_cmdseq_accept(&a->cmds, m.sender, m.seq, tgp, ntg);
  int8_t result = he_cmd_verdict_result(v);
  std::string what, err;
  if (v != HE_CMD_APPLY) {
    what = he_cmd_verdict_name(v);
    he_debug("command %s/%lld (%s): %s, not applied", m.sender, (long long)m.seq, m.name,
             what.c_str());
  } else if (trk::apply_command(&a->tracker, m, &what, &err) == 0) {
    he_info("command %s/%lld: %s", m.sender, (long long)m.seq, what.c_str());
  } else {
    a->count(a->c_badcmd);
    he_warn("command %s/%lld rejected: %s", m.sender, (long long)m.seq, err.c_str());
    result = HANDEYE_ACK_T_RESULT_REFUSED;
    what = err;
  }
  if (a->out == a->lcm &&
      he_cmd_ack(a->lcm, a->ch_ack.c_str(), "handeye-tracker", HE_CHANNEL_TRACKER_COMMAND,
                 m.sender, m.seq, result, what.c_str()) != 0)
    a->out_errors++;
  handeye_tracker_command_t_decode_cleanup(&m);
}

struct Extra {
  bool print_config = false;
  const char *replay_in = nullptr, *replay_out = nullptr;
};

int extra_opt(int argc, char **argv, int i, void *user)
{
  Extra *x = static_cast<Extra *>(user);
  if (!strcmp(argv[i], "--print-config")) {
    x->print_config = true;
    return 1;
  }
  return he_args_replay(argc, argv, i, &x->replay_in, &x->replay_out);
}

// Images need a large socket buffer (FIELD-NOTES): add recv_buf_size to a udpm URL lacking it.
std::string image_url(const char *url)
{
  std::string u = url;
  if (u.rfind("udpm://", 0) == 0 && u.find("recv_buf_size") == std::string::npos)
    u += (u.find('?') == std::string::npos ? "?" : "&") + std::string("recv_buf_size=4194304");
  return u;
}

// The channel names under [tracker] channel_prefix. Returns -1 if the prefix is invalid.
int set_channels(App *a)
{
  char ch[HE_CHANNEL_NAME_MAX];
  const char *pre = a->cfg.channel_prefix;
  if (he_channel_name(ch, sizeof ch, pre, HE_CHANNEL_FEATURES) != 0) {
    he_error("config: [tracker] channel_prefix '%s' is not valid ([A-Za-z0-9_], <= 32)", pre);
    return -1;
  }
  a->ch_features = ch;
  he_channel_name(ch, sizeof ch, pre, HE_CHANNEL_IMAGES);
  a->ch_images = ch;
  he_channel_name(ch, sizeof ch, pre, HE_CHANNEL_TRACKER_COMMAND);
  a->ch_command = ch;
  he_channel_name(ch, sizeof ch, pre, HE_CHANNEL_ACK);
  a->ch_ack = ch;
  return 0;
}

// The video files or cameras of [tracker] source. Returns -1 (logged) if they do not open.
int open_video(const trk::Config &cfg, trk::VideoSource *video)
{
  std::string err;
  if (video->open(cfg, &err) != 0) {
    he_error("source: %s", err.c_str());
    return -1;
  }
  if (cfg.source == trk::SRC_VIDEO)
    he_info("video: %s", video->timed() ? ("seq and capture time of each pair from " +
                                           video->times_path()).c_str()
                                        : "pairs numbered from 1, stamped with the clock when read");
  return 0;
}

// The buses: the command bus (a replay: the input log, and the output log for FEATURES), and
// the images' own bus when [tracker] images_lcm_url names one. Returns -1 (logged) on failure.
int open_buses(App *a, const he_args_t &args, const Extra &x, bool from_lcm, std::string *url,
               std::string *img_url)
{
  *url = x.replay_in ? std::string("file://") + x.replay_in + "?speed=0" : image_url(args.lcm_url);
  a->lcm = lcm_create(url->c_str());
  if (!a->lcm) {
    he_error("cannot %s %s", x.replay_in ? "read the log" : "join LCM at",
             x.replay_in ? x.replay_in : url->c_str());
    return -1;
  }
  a->out = a->lcm;
  if (x.replay_in) {
    a->out = lcm_create((std::string("file://") + x.replay_out + "?mode=w").c_str());
    if (!a->out) he_error("replay: cannot write the log %s", x.replay_out);
    return a->out ? 0 : -1;
  }
  if (from_lcm && a->cfg.images_lcm_url[0]) {
    *img_url = image_url(a->cfg.images_lcm_url);
    a->lcm_img = lcm_create(img_url->c_str());
    if (!a->lcm_img) {
      he_error("cannot join the images LCM URL %s ([tracker] images_lcm_url)", img_url->c_str());
      return -1;
    }
  }
  return 0;
}

void close_buses(App *a)
{
  if (a->out && a->out != a->lcm) lcm_destroy(a->out);
  if (a->lcm_img) lcm_destroy(a->lcm_img);
  if (a->lcm) lcm_destroy(a->lcm);
}

void init_heartbeat(App *a)
{
  he_heartbeat_init(&a->hb, a->lcm, a->cfg.channel_prefix, "handeye-tracker");
  a->c_frames = he_heartbeat_counter(&a->hb, "frames");
  a->c_dropped = he_heartbeat_counter(&a->hb, "dropped");
  a->c_lost = he_heartbeat_counter(&a->hb, "features_lost");
  a->c_badcmd = he_heartbeat_counter(&a->hb, "bad_commands");
  a->c_missed = he_heartbeat_counter(&a->hb, "seq_gaps");
  a->c_freezes = he_heartbeat_counter(&a->hb, "freezes");
  a->c_frozen = he_heartbeat_counter(&a->hb, "frozen_ms");
}

// Every message of the log in its order, as fast as it can be read: deterministic.
int run_replay(App *a, const Extra &x)
{
  while (!he_signals_stop_requested() && lcm_handle(a->lcm) == 0) {
  }
  he_info("replay: %lld frames from %s, %lld dropped, features written to %s",
          (long long)a->hb.counter_values[a->c_frames], x.replay_in,
          (long long)a->hb.counter_values[a->c_dropped], x.replay_out);
  return a->out_errors ? 1 : 0;
}

// ---------------------------------------------------------------- the live loop

struct Live {
  App *a;
  trk::VideoSource *video;        // null: frames come over LCM
};

void on_heartbeat(he_loop_t *l, const he_loop_fire_t *, void *user)
{
  App *a = static_cast<App *>(user);
  a->hb.counter_values[a->c_freezes] = he_loop_stats(l)->freezes;
  a->hb.counter_values[a->c_frozen] = he_loop_stats(l)->frozen_us / 1000;
  he_heartbeat_publish(&a->hb);
}

// The next pair of the video source, at [tracker] rate_hz.
void on_frame(he_loop_t *l, const he_loop_fire_t *, void *user)
{
  Live *lv = static_cast<Live *>(user);
  trk::Image img[2];
  std::string why;
  int64_t utime = he_utime_now();   // without a frames file: read now
  int n = lv->video->next(&lv->a->fc, img, &why);
  if (n == 0) {
    he_info("source ended after %lld frames", (long long)lv->video->frames());
    he_loop_stop(l, 0);
    return;
  }
  if (lv->video->timed()) utime = lv->video->utime();
  if (n < 0) lv->a->drop(why);
  else lv->a->process(img, utime, lv->video->seq());
}

// The buses (the command bus first: commands before the next frame), the heartbeat, the video
// source's frames (catching up by at most two periods), until a signal, the source's end (0) or
// an LCM error (1).
int run_live(App *a, trk::VideoSource *video)
{
  he_loop_t *l = he_loop_create(nullptr);
  if (!l) return 1;
  Live lv{a, video};
  int64_t now = he_loop_now(l);
  int64_t period = a->cfg.rate_hz > 0 ? (int64_t)(1e6 / a->cfg.rate_hz) : 0;
  he_loop_timer_cfg_t hb{}, frame{};
  hb.period_us = HE_HEARTBEAT_PERIOD_US;
  frame.period_us = period;
  frame.catch_up = true;
  frame.resync_us = 2 * period;
  he_loop_set_freeze(l, HE_LOOP_FREEZE_MIN_US, HE_LOOP_FREEZE_CAP_US);
  bool ok = he_loop_add_signals(l) == 0 &&
            he_loop_add_lcm(l, a->lcm) == 0 &&
            (!a->lcm_img || he_loop_add_lcm(l, a->lcm_img) == 0) &&
            he_loop_add_timer(l, &hb, now, on_heartbeat, a) >= 0 &&
            (!video || he_loop_add_timer(l, &frame, now, on_frame, &lv) >= 0);
  int rc = ok && he_loop_run(l) == 0 ? 0 : 1;
  if (!ok) he_error("cannot set up the event loop");
  he_loop_destroy(l);
  return rc;
}

}  // namespace

int main(int argc, char **argv)
{
  he_args_t args;
  Extra x;
  int st = he_main_start(&args, argc, argv, "handeye-tracker", "config/tracker.ini", usage,
                         extra_opt, &x, HE_LOG_INFO);
  if (st >= 0) return st;
  if (x.print_config) {
    trk::config_print();
    return 0;
  }

  static App a;  // large (feature storage); one per process
  std::string err;
  if (trk::config_load(args.config_path, args.overrides, args.noverrides, &a.cfg, &a.tracker,
                       &err) != 0) {
    he_error("config: %s", err.c_str());
    return 2;
  }
  a.fc.width = a.cfg.width;
  a.fc.height = a.cfg.height;
  a.fc.min_range = a.cfg.min_frame_range;
  if (set_channels(&a) != 0) return 2;
  he_cmdseq_init(&a.cmds);

  trk::VideoSource video;
  bool from_lcm = a.cfg.source == trk::SRC_LCM || x.replay_in;
  if (!from_lcm && open_video(a.cfg, &video) != 0) return 1;
  std::string url, img_url;   // (a replay reads the images from its log)
  if (he_signals_init() < 0) {
    he_error("cannot install signal handlers");
    return 1;
  }
  if (open_buses(&a, args, x, from_lcm, &url, &img_url) != 0) {
    close_buses(&a);
    return 1;
  }
  init_heartbeat(&a);
  if (from_lcm) lcm_subscribe(a.lcm_img ? a.lcm_img : a.lcm, a.ch_images.c_str(), on_images, &a);
  lcm_subscribe(a.lcm, a.ch_command.c_str(), on_command, &a);
  he_info("started: %d features, source %s%s%s, LCM %s, epipolar search %s", a.tracker.count(),
          from_lcm ? a.ch_images.c_str() : (a.cfg.source == trk::SRC_VIDEO ? "video" : "camera"),
          a.lcm_img ? " on " : "", a.lcm_img ? img_url.c_str() : "", url.c_str(),
          a.tracker.has_cameras() ? a.cfg.cameras_path : "off ([tracker] cameras empty)");
  int rc;
  if (x.replay_in) {
    rc = run_replay(&a, x);
  } else {
    rc = run_live(&a, from_lcm ? nullptr : &video);
    he_heartbeat_publish(&a.hb);
    he_info("stopping: %lld frames, %lld dropped", (long long)a.hb.counter_values[a.c_frames],
            (long long)a.hb.counter_values[a.c_dropped]);
  }
  close_buses(&a);
  return rc;
}
