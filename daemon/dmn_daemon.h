/* dmn_daemon.h — handeyed's process around the controller: LCM subscriptions with decoding
 * and validation (he_decode_*), publication of TWIST, STATUS, TRACKER_COMMAND and HEARTBEAT,
 * and the process on the event loop (he/loop.h): the LCM fd, the control tick, the stale
 * deadline, the heartbeat, SIGINT/SIGTERM.
 *
 * dmn_daemon_t is caller-owned (large: static or heap); lcm is not owned. */
#ifndef DMN_DAEMON_H
#define DMN_DAEMON_H
#include <lcm/lcm.h>
#include <stdbool.h>
#include <stdint.h>

#include "dmn_ctl.h"
#include "he/channels.h"
#include "he/cmdseq.h"
#include "he/proc.h"

/* The frame trigger ([control] trigger = frame): a cycle per fresh frame (captured after the
 * frame the last frame cycle used), at most one per control period on average, a frame up to
 * slack_us early counted on time; the tick (the watchdog) runs the cycle only when no frame
 * ran one in the last period + slack. Only frame cycles count here. */
typedef struct {
  int64_t period_us;             /* 1 / rate_hz */
  int64_t slack_us;              /* half a frame period: the jitter of a frame's arrival */
  int64_t next_us;               /* a frame before this is not cycled on (monotonic us) */
  int64_t last_cycle_us;         /* monotonic time of the last frame cycle (INT64_MIN: none) */
  int64_t used_utime;            /* capture time of the frame the last frame cycle used */
} dmn_gate_t;

void dmn_gate_init(dmn_gate_t *g, const dmn_config_t *c);
/* A frame captured at frame_utime is newest at now_us: true if a cycle runs on it now. */
bool dmn_gate_frame(const dmn_gate_t *g, int64_t now_us, int64_t frame_utime);
/* The tick due at due_us: true if it runs the cycle (the watchdog: no cycle ran lately). */
bool dmn_gate_tick(const dmn_gate_t *g, int64_t due_us);
/* A frame cycle runs at now_us on the frame captured at frame_utime. */
void dmn_gate_cycled(dmn_gate_t *g, int64_t now_us, int64_t frame_utime);

typedef struct {
  lcm_t *lcm;                    /* not owned */
  dmn_ctl_t ctl;
  dmn_ctl_out_t out;
  he_heartbeat_t hb;
  char ch_features[HE_CHANNEL_NAME_MAX], ch_arm[HE_CHANNEL_NAME_MAX],
      ch_skill[HE_CHANNEL_NAME_MAX], ch_twist[HE_CHANNEL_NAME_MAX],
      ch_status[HE_CHANNEL_NAME_MAX], ch_tracker[HE_CHANNEL_NAME_MAX],
      ch_ack[HE_CHANNEL_NAME_MAX], ch_grip[HE_CHANNEL_NAME_MAX],
      ch_calibration[HE_CHANNEL_NAME_MAX];
  he_cmdseq_t cmds;              /* requests applied at most once, in order per sender */
  lcm_subscription_t *sub[3];
  int stale_timer;               /* the loop's timer at dmn_ctl_stale_deadline */
  int frame_timer;               /* the loop's timer armed now by a FEATURES arrival */
  struct he_loop *loop;          /* while dmn_daemon_run runs (NULL: no frame trigger) */
  dmn_gate_t gate;
  int64_t early_for;             /* the features (received count) an early stale cycle ran for */
  int64_t cycles;
  int64_t publish_errors;
  int64_t calibration_seq;       /* CALIBRATION messages published */
  int64_t calibration_events;    /* online switches and rollbacks at the last one */

  /* replay (dmn_daemon_replay): the clock is the log's */
  bool replay;
  int64_t replay_now;            /* the log clock, us since the epoch */
  struct dmn_replay_msg *rq;     /* inputs read ahead of the next recorded cycle */
  int rq_n, rq_cap;
} dmn_daemon_t;

/* Subscribes. Returns 0, or -1 with a reason in why. */
int dmn_daemon_init(dmn_daemon_t *d, const dmn_settings_t *set, lcm_t *lcm, char *why,
                    size_t whylen);
void dmn_daemon_fini(dmn_daemon_t *d);

/* One control cycle now: dmn_ctl_cycle, then TRACKER_COMMANDs, TWIST, STATUS (in this order;
 * STATUS carries the twist's measured latency), and CALIBRATION (the calibration in use,
 * dmn_online.h) once a second and after every online switch or rollback; then the work
 * between cycles (dmn_ctl_between). */
void dmn_daemon_cycle(dmn_daemon_t *d);

/* Handles every LCM message already waiting, without blocking. Returns the number handled or
 * -1 on an LCM error. */
int dmn_daemon_drain(dmn_daemon_t *d);

/* The event loop (he/loop.h) until SIGINT/SIGTERM or an LCM error: the control cycle on each
 * fresh FEATURES frame at most at the rate (dmn_gate_t; [control] trigger = frame), and at the
 * rate's tick when no frame ran one (trigger = timer: at every tick; a late tick judged at its
 * due time, the lateness credited up to one staleness bound),
 * an early cycle when the features go stale between ticks, the heartbeat at 4 Hz (counters
 * cycles, rejected_messages, faults, stale_holds, freezes, frozen_ms); then publishes a zero
 * twist and a FAULT_SHUTDOWN STATUS. Returns 0 after a signal, -1 on an LCM error or if the
 * loop cannot be set up (the zero twist is still sent). */
int dmn_daemon_run(dmn_daemon_t *d);

/* Deterministic replay of the recorded LCM log at path (docs/daemon.md "Replay"), read with
 * lcm_eventlog (the file:// provider stamps messages with the wall clock, not the log's); the
 * outputs are published on d's lcm (e.g. lcm_create("file:///OUT?mode=w")). The clock is the
 * log's: an input takes effect at its recorded arrival time (the logger's stamp), and one
 * control cycle is run at the cycle time (status_t.utime) of every HANDEYE_STATUS the
 * recorded daemon published, after exactly the inputs that arrived before that time; no
 * event loop, no heartbeat, no shutdown message. Returns the number of cycles run at the end of
 * the log, or -1 with a reason in why. */
int64_t dmn_daemon_replay(dmn_daemon_t *d, const char *path, char *why, size_t whylen);

/* Publishes the zero twist and the shutdown STATUS (used by dmn_daemon_run). */
void dmn_daemon_shutdown(dmn_daemon_t *d);

#endif
