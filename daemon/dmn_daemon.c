#include "dmn_daemon.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <lcm/eventlog.h>

#include "he/cmdseq.h"
#include "he/log.h"
#include "he/loop.h"
#include "he/time.h"
#include "he/validate.h"

/* Logs the first bad message of a channel and then every 100th: one line per event, not a
 * flood when a peer goes mad. */
static void log_reject(const char *channel, int64_t count, const char *why)
{
  if (count == 1 || count % 100 == 0)
    he_warn("rejected message %lld on %s: %s", (long long)count, channel, why);
}

/* The HEARTBEAT counters, registered in this order (their indices). */
enum { HB_CYCLES, HB_REJECTED, HB_FAULTS, HB_HOLDS, HB_FREEZES, HB_FROZEN_MS };
static const char *const hb_names[] = {"cycles", "rejected_messages", "faults", "stale_holds",
                                       "freezes", "frozen_ms"};

/* An input read ahead in replay, applied once the log clock reaches it. */
struct dmn_replay_msg {
  int kind;                      /* 0 features, 1 arm state, 2 request */
  int64_t t;                     /* recorded arrival, us since the epoch */
  void *data;
  uint32_t size;
};

/* The daemon's clocks: the system's, or in replay the log's (one clock for both). */
static int64_t clock_mono(const dmn_daemon_t *d) { return d->replay ? d->replay_now : he_mono_us(); }
static int64_t clock_utime(const dmn_daemon_t *d) { return d->replay ? d->replay_now : he_utime_now(); }

/* FEATURES and ARM_STATE: decoded, validated, stored at their arrival on the daemon's clock. */
static void on_input(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
  dmn_daemon_t *d = user;
  bool feat = !strcmp(channel, d->ch_features);
  union {
    handeye_features_t f;
    handeye_arm_state_t a;
  } m;
  char why[256];
  int rc = feat ? he_decode_features(rbuf->data, rbuf->data_size, &m.f, why, sizeof why)
                : he_decode_arm_state(rbuf->data, rbuf->data_size, &m.a, why, sizeof why);
  if (rc != 0) {
    log_reject(channel, feat ? ++d->ctl.m.rejected_features : ++d->ctl.m.rejected_arm, why);
    return;
  }
  if (feat) {
    dmn_ctl_on_features(&d->ctl, &m.f, clock_mono(d), clock_utime(d));
    handeye_features_t_decode_cleanup(&m.f);
    if (d->loop && d->ctl.set.c.trigger == DMN_TRIGGER_FRAME)
      he_loop_timer_at(d->loop, d->frame_timer, he_loop_now(d->loop));
  } else {
    dmn_ctl_on_arm(&d->ctl, &m.a, clock_mono(d));
    handeye_arm_state_t_decode_cleanup(&m.a);
  }
}

static void on_skill(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
  dmn_daemon_t *d = user;
  handeye_skill_request_t m;
  char why[256];
  if (he_decode_skill_request(rbuf->data, rbuf->data_size, &m, why, sizeof why) != 0) {
    log_reject(channel, d->ctl.m.rejected_requests + 1, why);
    dmn_ctl_refuse(&d->ctl, why);  /* a malformed request stops the arm (DESIGN.md 5) */
    return;
  }
  /* one target: a sender's requests apply in its order, each at most once (a late copy of
   * a skill request must never restart what a newer STOP stopped) */
  he_cmd_verdict_t v = he_cmdseq_accept(&d->cmds, m.sender, m.seq, NULL, 0);
  int8_t result = he_cmd_verdict_result(v);
  const char *what = he_cmd_verdict_name(v);
  if (v == HE_CMD_APPLY) {
    if (dmn_ctl_on_request(&d->ctl, &m, clock_mono(d)) != 0) result = HANDEYE_ACK_T_RESULT_REFUSED;
    what = d->ctl.s.message;
  }
  if (!d->replay &&
      he_cmd_ack(d->lcm, d->ch_ack, "handeyed", HE_CHANNEL_SKILL, m.sender, m.seq, result, what))
    d->publish_errors++;
  handeye_skill_request_t_decode_cleanup(&m);
}

int dmn_daemon_init(dmn_daemon_t *d, const dmn_settings_t *set, lcm_t *lcm, char *why,
                    size_t whylen)
{
  memset(d, 0, sizeof *d);
  d->lcm = lcm;
  const char *pf = set->c.channel_prefix;
  struct { char *out; const char *base; } ch[] = {
      {d->ch_features, HE_CHANNEL_FEATURES}, {d->ch_arm, HE_CHANNEL_ARM_STATE},
      {d->ch_skill, HE_CHANNEL_SKILL},       {d->ch_twist, HE_CHANNEL_TWIST},
      {d->ch_status, HE_CHANNEL_STATUS},     {d->ch_tracker, HE_CHANNEL_TRACKER_COMMAND},
      {d->ch_ack, HE_CHANNEL_ACK},           {d->ch_grip, HE_CHANNEL_GRIPPER_COMMAND},
      {d->ch_calibration, HE_CHANNEL_CALIBRATION}};
  for (size_t i = 0; i < sizeof ch / sizeof ch[0]; i++)
    if (he_channel_name(ch[i].out, HE_CHANNEL_NAME_MAX, pf, ch[i].base) != 0) {
      snprintf(why, whylen, "[daemon] channel_prefix '%s' gives an invalid channel name", pf);
      return -1;
    }
  char sender[DMN_NAME_MAX];
  snprintf(sender, sizeof sender, "handeyed:%d", (int)getpid());
  he_cmdseq_init(&d->cmds);
  if (dmn_ctl_init(&d->ctl, set, sender, why, whylen) != 0) return -1;
  dmn_gate_init(&d->gate, &d->ctl.set.c);
  if (he_heartbeat_init(&d->hb, lcm, pf, "handeyed") != 0) {
    snprintf(why, whylen, "heartbeat channel name invalid");
    goto fail_ctl;
  }
  for (size_t i = 0; i < sizeof hb_names / sizeof hb_names[0]; i++)
    he_heartbeat_counter(&d->hb, hb_names[i]);
  d->sub[0] = lcm_subscribe(lcm, d->ch_features, on_input, d);
  d->sub[1] = lcm_subscribe(lcm, d->ch_arm, on_input, d);
  d->sub[2] = lcm_subscribe(lcm, d->ch_skill, on_skill, d);
  if (!d->sub[0] || !d->sub[1] || !d->sub[2]) {
    snprintf(why, whylen, "cannot subscribe to the input channels");
    goto fail_sub;
  }
  return 0;

fail_sub:
  for (int i = 0; i < 3; i++)
    if (d->sub[i]) lcm_unsubscribe(lcm, d->sub[i]);
fail_ctl:
  dmn_ctl_fini(&d->ctl);
  return -1;
}

void dmn_daemon_fini(dmn_daemon_t *d)
{
  for (int i = 0; i < 3; i++)
    if (d->sub[i]) lcm_unsubscribe(d->lcm, d->sub[i]);
  for (int i = 0; i < d->rq_n; i++) free(d->rq[i].data);
  free(d->rq);
  d->rq = NULL;
  d->rq_n = d->rq_cap = 0;
  dmn_ctl_fini(&d->ctl);
}

/* CALIBRATION: once a second (every rate_hz cycles), and after an online switch or rollback. */
static void publish_calibration(dmn_daemon_t *d)
{
  const dmn_online_t *on = &d->ctl.online;
  int64_t events = 0;
  for (int i = 0; i < 2; i++) events += on->cam[i].updates + on->cam[i].rollbacks;
  int64_t every = (int64_t)d->ctl.set.c.rate_hz;
  if (events == d->calibration_events && d->cycles % (every > 0 ? every : 1) != 0) return;
  d->calibration_events = events;
  handeye_calibration_t m;
  dmn_online_message(on, clock_utime(d), ++d->calibration_seq, &m);
  if (handeye_calibration_t_publish(d->lcm, d->ch_calibration, &m) != 0) d->publish_errors++;
}

static void publish(dmn_daemon_t *d)
{
  dmn_ctl_out_t *o = &d->out;
  for (int i = 0; i < o->ncmds; i++)
    if (handeye_tracker_command_t_publish(d->lcm, d->ch_tracker, &o->cmd[i]) != 0)
      d->publish_errors++;
  if (o->publish_gripper && handeye_gripper_command_t_publish(d->lcm, d->ch_grip, &o->gripper) != 0)
    d->publish_errors++;
  if (o->publish_twist) {
    if (handeye_twist_t_publish(d->lcm, d->ch_twist, &o->twist) != 0) d->publish_errors++;
    if (o->twist.image_utime > 0)
      dmn_ctl_set_latency(&d->ctl, (double)(clock_utime(d) - o->twist.image_utime) / 1e3);
  }
  o->status.latency_ms = d->ctl.m.latency_ms;
  if (handeye_status_t_publish(d->lcm, d->ch_status, &o->status) != 0) d->publish_errors++;
  publish_calibration(d);
}

/* One cycle now, its inputs judged credit_us earlier (the loop's capped lateness credit). */
static void daemon_cycle(dmn_daemon_t *d, int64_t credit_us)
{
  dmn_tick_t tk = {.mono_us = clock_mono(d), .utime = clock_utime(d), .credit_us = credit_us};
  dmn_ctl_cycle(&d->ctl, &tk, &d->out);
  publish(d);
  dmn_ctl_between(&d->ctl);
  d->cycles++;
}

void dmn_daemon_cycle(dmn_daemon_t *d) { daemon_cycle(d, 0); }

int dmn_daemon_drain(dmn_daemon_t *d) { return he_lcm_drain(d->lcm); }

void dmn_daemon_shutdown(dmn_daemon_t *d)
{
  dmn_tick_t tk = {.mono_us = he_mono_us(), .utime = he_utime_now(), .credit_us = 0};
  dmn_ctl_shutdown(&d->ctl, &tk, &d->out);
  publish(d);
}

static void heartbeat(dmn_daemon_t *d)
{
  const dmn_ctl_t *c = &d->ctl;
  d->hb.counter_values[HB_CYCLES] = d->cycles;
  d->hb.counter_values[HB_REJECTED] =
      c->m.rejected_features + c->m.rejected_arm + c->m.rejected_requests;
  d->hb.counter_values[HB_FAULTS] = c->s.faults;
  d->hb.counter_values[HB_HOLDS] = c->wait.holds;
  d->hb.health = c->s.state == HANDEYE_STATUS_T_STATE_FAULT ? HANDEYE_HEARTBEAT_T_HEALTH_WARN
                                                          : HANDEYE_HEARTBEAT_T_HEALTH_OK;
  int64_t age = dmn_features_age_us(&c->m.feat, he_mono_us());
  if (age == INT64_MAX)
    snprintf(d->hb.detail, sizeof d->hb.detail, "%s %s, no features: %.180s",
             dmn_state_name(c->s.state), dmn_fault_name(c->s.fault), c->s.message);
  else
    snprintf(d->hb.detail, sizeof d->hb.detail, "%s %s, features %.0f ms (%.1f frames) old: "
             "%.160s", dmn_state_name(c->s.state), dmn_fault_name(c->s.fault), age / 1e3,
             age / 1e6 * c->set.c.feature_rate_hz, c->s.message);
  he_heartbeat_publish(&d->hb);
}

/* ---- the frame trigger ------------------------------------------------------------------ */

void dmn_gate_init(dmn_gate_t *g, const dmn_config_t *c)
{
  g->period_us = (int64_t)(1e9 / c->rate_hz) / 1000;
  g->slack_us = (int64_t)(1e6 / c->feature_rate_hz) / 2;
  if (g->slack_us > g->period_us / 2) g->slack_us = g->period_us / 2;
  g->next_us = INT64_MIN;
  g->last_cycle_us = INT64_MIN;
  g->used_utime = 0;
}

bool dmn_gate_frame(const dmn_gate_t *g, int64_t now_us, int64_t frame_utime)
{
  return frame_utime > g->used_utime && now_us >= g->next_us;
}

bool dmn_gate_tick(const dmn_gate_t *g, int64_t due_us)
{
  return g->last_cycle_us == INT64_MIN ||
         g->last_cycle_us <= due_us - g->period_us - g->slack_us;
}

/* The next frame cycle one period after this one's slot (so that the long-run rate stays at
 * most rate_hz), or after now when the slot fell behind. */
void dmn_gate_cycled(dmn_gate_t *g, int64_t now_us, int64_t frame_utime)
{
  int64_t slot = g->next_us == INT64_MIN ? INT64_MIN : g->next_us + g->period_us;
  int64_t soon = now_us + g->period_us - g->slack_us;
  g->next_us = slot > soon ? slot : soon;
  g->last_cycle_us = now_us;
  if (frame_utime > g->used_utime) g->used_utime = frame_utime;
}

/* ---- the loop: LCM, the control tick, the stale deadline, the heartbeat ----------------- */

/* Everything that arrived before a cycle counts: when the daemon was scheduled late, the newest
 * FEATURES / ARM_STATE may be queued behind others, and judging staleness on the older ones
 * would fault for nothing. Returns -1 (the loop stopped) on an LCM error. */
static int drain_or_stop(dmn_daemon_t *d, he_loop_t *l)
{
  if (dmn_daemon_drain(d) >= 0) return 0;
  he_error("LCM receive failed");
  he_loop_stop(l, -1);
  return -1;
}

/* The control rate: a late tick is judged at its due time (the loop's capped credit). */
static void on_tick(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  dmn_daemon_t *d = user;
  if (drain_or_stop(d, l) < 0) return;
  if (f->missed > 0) he_debug("control timer overran by %lld periods", (long long)f->missed);
  if (d->ctl.set.c.trigger == DMN_TRIGGER_FRAME && !dmn_gate_tick(&d->gate, f->due_us)) return;
  daemon_cycle(d, f->credit_us);
}

/* A FEATURES frame arrived: whatever else arrived counts, then one cycle if the newest frame is
 * fresh and the control rate allows it. */
static void on_frame(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  (void)f;
  dmn_daemon_t *d = user;
  if (drain_or_stop(d, l) < 0) return;
  const dmn_features_t *fs = &d->ctl.m.feat;
  int64_t now = clock_mono(d);
  if (!fs->valid || !dmn_gate_frame(&d->gate, now, fs->utime)) return;
  dmn_gate_cycled(&d->gate, now, fs->utime);
  daemon_cycle(d, 0);
}

/* dmn_ctl_stale_deadline, once per features message (INT64_MAX after its early cycle). */
static int64_t stale_deadline(const dmn_daemon_t *d)
{
  if (d->ctl.m.feat.received == d->early_for) return INT64_MAX;
  return dmn_ctl_stale_deadline(&d->ctl);
}

/* Wake up when the newest features go stale, not only at the next tick. */
static void arm_stale_timer(he_loop_t *l, void *user)
{
  dmn_daemon_t *d = user;
  he_loop_timer_at(l, d->stale_timer, stale_deadline(d));
}

/* The features went stale between ticks: whatever arrived first counts, then one cycle now
 * (it faults STALE_FEATURES: zero twist). */
static void on_stale(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  (void)f;
  dmn_daemon_t *d = user;
  if (drain_or_stop(d, l) < 0) return;
  if (stale_deadline(d) <= he_loop_now(l)) {
    d->early_for = d->ctl.m.feat.received;
    daemon_cycle(d, 0);
  }
}

static void on_heartbeat(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  (void)f;
  dmn_daemon_t *d = user;
  const he_loop_stats_t *st = he_loop_stats(l);
  d->hb.counter_values[HB_FREEZES] = st->freezes;
  d->hb.counter_values[HB_FROZEN_MS] = st->frozen_us / 1000;
  heartbeat(d);
}

/* The loop's timers: the tick at the control rate (skipping missed periods, its lateness
 * credited up to the larger staleness bound: dmn_ctl judges each input against its own), the
 * stale deadline (armed before every wait), the heartbeat. */
static int add_timers(dmn_daemon_t *d, he_loop_t *l)
{
  const dmn_config_t *c = &d->ctl.set.c;
  int64_t period_us = (int64_t)(1e9 / c->rate_hz) / 1000;
  int64_t fbound = dmn_feature_bound_us(c);
  int64_t abound = (int64_t)(c->arm_stale_ms * 1e3);
  he_loop_timer_cfg_t tick = {.period_us = period_us,
                              .late_cap_us = fbound > abound ? fbound : abound};
  he_loop_timer_cfg_t once = {0};
  he_loop_timer_cfg_t hb = {.period_us = HE_HEARTBEAT_PERIOD_US};
  int64_t now = he_loop_now(l);
  if (he_loop_add_timer(l, &tick, now + period_us, on_tick, d) < 0) return -1;
  d->stale_timer = he_loop_add_timer(l, &once, HE_LOOP_NEVER, on_stale, d);
  if (d->stale_timer < 0) return -1;
  d->frame_timer = he_loop_add_timer(l, &once, HE_LOOP_NEVER, on_frame, d);
  if (d->frame_timer < 0) return -1;
  if (he_loop_add_timer(l, &hb, now + period_us, on_heartbeat, d) < 0) return -1;
  he_loop_set_before_wait(l, arm_stale_timer, d);
  he_loop_set_freeze(l, HE_LOOP_FREEZE_MIN_US, HE_LOOP_FREEZE_CAP_US);
  return 0;
}

int dmn_daemon_run(dmn_daemon_t *d)
{
  int rc = -1;
  d->early_for = -1;
  dmn_gate_init(&d->gate, &d->ctl.set.c);
  he_loop_t *l = he_loop_create(NULL);
  if (!l || he_loop_add_signals(l) != 0 ||
      he_loop_add_lcm(l, d->lcm) != 0 || add_timers(d, l) != 0) {
    he_error("cannot set up the event loop");
  } else {
    d->loop = l;
    rc = he_loop_run(l);
  }
  d->loop = NULL;
  he_loop_destroy(l);
  dmn_daemon_shutdown(d);
  he_info("stopped after %lld cycles", (long long)d->cycles);
  return rc;
}

/* ---- replay --------------------------------------------------------------------------- */

static void replay_apply(dmn_daemon_t *d, const struct dmn_replay_msg *q)
{
  static void (*const handler[3])(const lcm_recv_buf_t *, const char *, void *) = {
      on_input, on_input, on_skill};
  const char *ch[3] = {d->ch_features, d->ch_arm, d->ch_skill};
  lcm_recv_buf_t rb = {.data = q->data, .data_size = q->size, .recv_utime = q->t, .lcm = d->lcm};
  d->replay_now = q->t;
  handler[q->kind](&rb, ch[q->kind], d);
}

/* Applies the queued inputs that arrived at or before t (all of them: t = INT64_MAX). */
static void replay_flush(dmn_daemon_t *d, int64_t t)
{
  int k = 0;
  while (k < d->rq_n && d->rq[k].t <= t) {
    replay_apply(d, &d->rq[k]);
    free(d->rq[k].data);
    k++;
  }
  if (k > 0 && k < d->rq_n)   /* nothing to move (and no queue yet) otherwise */
    memmove(d->rq, d->rq + k, (size_t)(d->rq_n - k) * sizeof d->rq[0]);
  d->rq_n -= k;
}

static int replay_queue(dmn_daemon_t *d, int kind, const lcm_eventlog_event_t *e)
{
  if (d->rq_n == d->rq_cap) {
    int cap = d->rq_cap ? 2 * d->rq_cap : 64;
    struct dmn_replay_msg *q = realloc(d->rq, (size_t)cap * sizeof *q);
    if (!q) return -1;
    d->rq = q;
    d->rq_cap = cap;
  }
  struct dmn_replay_msg *q = &d->rq[d->rq_n];
  q->data = malloc(e->datalen ? (size_t)e->datalen : 1);
  if (!q->data) return -1;
  memcpy(q->data, e->data, (size_t)e->datalen);
  q->size = (uint32_t)e->datalen;
  q->kind = kind;
  q->t = e->timestamp;
  d->rq_n++;
  return 0;
}

/* A recorded STATUS: the recorded daemon ran a cycle at its utime. */
static void replay_cycle(dmn_daemon_t *d, const lcm_eventlog_event_t *e)
{
  handeye_status_t m;
  char why[256];
  if (he_decode_status(e->data, (size_t)e->datalen, &m, why, sizeof why) != 0) {
    he_warn("replay: bad recorded %s ignored: %s", e->channel, why);
    return;
  }
  int64_t t = m.utime;
  handeye_status_t_decode_cleanup(&m);
  replay_flush(d, t);
  d->replay_now = t;
  dmn_daemon_cycle(d);
}

/* The recorded daemon's command identity: its sender id and the seq before its first
 * TRACKER_COMMAND in the log, so that the replay's setpoint commands are the recorded ones and
 * the FEATURES' cmd_sender / cmd_seq (which name them) mean the same to the replay. */
static void replay_adopt_sender(dmn_daemon_t *d, const char *path)
{
  lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
  if (!log) return;
  lcm_eventlog_event_t *e;
  while ((e = lcm_eventlog_read_next_event(log)) != NULL) {
    handeye_tracker_command_t m;
    char why[256];
    bool found = !strcmp(e->channel, d->ch_tracker) &&
                 he_decode_tracker_command(e->data, (size_t)e->datalen, &m, why, sizeof why) == 0;
    if (found) {
      snprintf(d->ctl.sps.sender, sizeof d->ctl.sps.sender, "%s", m.sender);
      d->ctl.sps.cmd_seq = m.seq - 1;
      he_info("replay: tracker commands as the recorded daemon's (%s, from seq %lld)",
              d->ctl.sps.sender, (long long)m.seq);
      handeye_tracker_command_t_decode_cleanup(&m);
    }
    lcm_eventlog_free_event(e);
    if (found) break;
  }
  lcm_eventlog_destroy(log);
}

int64_t dmn_daemon_replay(dmn_daemon_t *d, const char *path, char *why, size_t whylen)
{
  replay_adopt_sender(d, path);
  lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
  if (!log) {
    snprintf(why, whylen, "cannot read the log %s: %s", path, strerror(errno));
    return -1;
  }
  d->replay = true;
  int64_t n = 0, rc = 0;
  lcm_eventlog_event_t *e;
  while (!he_signals_stop_requested() && (e = lcm_eventlog_read_next_event(log)) != NULL) {
    int kind = !strcmp(e->channel, d->ch_features) ? 0
               : !strcmp(e->channel, d->ch_arm)    ? 1
               : !strcmp(e->channel, d->ch_skill)  ? 2
                                                   : -1;
    n++;
    if (kind >= 0 && replay_queue(d, kind, e) != 0) {
      snprintf(why, whylen, "out of memory at event %lld", (long long)n);
      rc = -1;
    } else if (kind < 0 && !strcmp(e->channel, d->ch_status)) {
      replay_cycle(d, e);
    }
    lcm_eventlog_free_event(e);
    if (rc) break;
  }
  lcm_eventlog_destroy(log);
  if (rc) return rc;
  replay_flush(d, INT64_MAX);
  return d->cycles;
}
