/* dmn_ctl.h — the controller proper, without LCM: inputs (features, arm state, requests) go
 * in, one control cycle at a time produces the twist, the STATUS and tracker setpoint
 * commands. It owns the state machine, the safety triggers and the clamps.
 *
 * States (status_t.STATE_*): IDLE -> RUNNING -> CONVERGED (single skill, within tolerance for
 * the dwell; keeps servoing) | DONE (task finished) | FAILED (timeout) | FAULT (a safety
 * trigger) | REJECTED (a refused request). FAULT, FAILED and REJECTED latch: zero twist until
 * a new request or CMD_CLEAR. Every cycle whose state is not RUNNING/CONVERGED commands zero.
 *
 * dmn_ctl_t is caller-owned and large (keep it static or heap-allocated once); no allocation
 * after dmn_ctl_init. */
#ifndef DMN_CTL_H
#define DMN_CTL_H
#include <stdbool.h>
#include <stdint.h>

#include "dmn_config.h"
#include "dmn_features.h"
#include "dmn_skill.h"
#include "dmn_task.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_status_t.h"
#include "lcmtypes/handeye_tracker_command_t.h"
#include "lcmtypes/handeye_twist_t.h"

#define DMN_MAX_SETPOINT_NAMES 8
#define DMN_MSG_MAX 256

typedef struct {
  bool publish_twist;            /* false only while a static move is under way */
  handeye_twist_t twist;
  handeye_status_t status;       /* arrays point into the dmn_ctl_t: valid until the next cycle */
  int ncmds;
  handeye_tracker_command_t cmd[DMN_STEP_MAX_SETPOINTS];
} dmn_ctl_out_t;

typedef struct {
  char name[DMN_NAME_MAX];
  bool known;                    /* the daemon has set it at least once */
  double d1, d2;                 /* value now in force */
  double from_d1, from_d2;       /* ramp start */
  double to_d1, to_d2;           /* ramp end */
  int resend;                    /* cycles left to repeat the final value */
} dmn_sp_state_t;

typedef struct {
  dmn_settings_t set;
  dmn_skill_t *skill;
  dmn_features_t feat;
  dmn_arm_t arm;

  int8_t state;
  int16_t fault;
  char message[DMN_MSG_MAX];
  int32_t request_id;
  bool is_task;
  dmn_task_t task;               /* the task running (a single skill is a 1-step task) */
  int step, rep;
  dmn_step_t eff;                /* step with defaults filled in */
  int64_t step_start_mono;
  int64_t within_since_mono;     /* 0 = not within tolerance */
  int64_t settle_utime;          /* features must be captured after this (setpoint change) */
  int64_t ramp_start_mono, ramp_end_mono;
  bool ramping;                  /* setpoints are moving (integrator reset when they stop) */
  int nsp;
  dmn_sp_state_t sp[DMN_MAX_SETPOINT_NAMES];
  int32_t cmd_id;

  /* Appendix B approach: one open-loop offset move before the closed loop */
  bool approach_pending;
  double approach_v[3], approach_w[3], approach_a[3], approach_g;

  /* static mode (and the approach move) */
  bool static_waiting;
  int64_t static_sent_utime, static_deadline_mono;

  /* last commanded twist (for the acceleration clamp and the estimator feed-forward) */
  double v_mmps[3], w_radps[3];
  int64_t twist_seq, status_seq;
  int64_t last_cycle_mono;
  /* how late this cycle started after its timer expiry, us (set by the caller before
   * dmn_ctl_cycle; 0 in-process). The staleness checks judge the inputs' age at the cycle's
   * scheduled time, crediting at most one bound: a host that froze every process for a moment
   * (measured: 100-150 ms every ~3.5 s on the 2-core CI VM, a plain sleeper included) froze the
   * sources too, and is not a stale tracker or arm. */
  int64_t late_us;

  /* stale hold (safety.stale_hold_ms > 0): the inputs went stale at hold_since_mono; zero
   * twist until they are fresh again (the skill resumes) or the hold runs out (FAULT) */
  bool holding;
  int64_t hold_since_mono;
  int16_t hold_fault;
  int64_t holds;                 /* holds begun since the start */

  dmn_skill_out_t sk;            /* last skill output */
  double compute_us;
  double latency_ms;
  int64_t rejected_features, rejected_arm, rejected_requests;
  int64_t faults;
  int64_t clock_utime;           /* replay (dmn_daemon_replay): the log's clock, us since the
                                  * epoch, read where the controller needs "now" outside a
                                  * cycle; 0 = the wall clock (he_utime_now) */
  char *point_names[DMN_MAX_POINTS];
  char *line_names[DMN_MAX_LINES];
  double *point_rows[DMN_MAX_POINTS];   /* status_t's double** rows */
  double *line_rows[DMN_MAX_LINES];
} dmn_ctl_t;

/* Initialises ctl with loaded settings (copied). Returns 0, or -1 with a reason in why. */
int dmn_ctl_init(dmn_ctl_t *ctl, const dmn_settings_t *set, char *why, size_t whylen);
void dmn_ctl_fini(dmn_ctl_t *ctl);

/* Inputs: validated messages (the caller counts decode failures into rejected_*). */
void dmn_ctl_on_features(dmn_ctl_t *ctl, const handeye_features_t *m, int64_t now_mono_us,
                         int64_t now_utime);
void dmn_ctl_on_arm(dmn_ctl_t *ctl, const handeye_arm_state_t *m, int64_t now_mono_us);
/* Handles a request (skill, task, stop, clear). Returns 0 if accepted, -1 if refused (state
 * REJECTED, the reason in the message; rejected_requests counted). */
int dmn_ctl_on_request(dmn_ctl_t *ctl, const handeye_skill_request_t *m, int64_t now_mono_us);

/* A request that could not even be decoded: counted, state REJECTED (zero twist). */
void dmn_ctl_refuse(dmn_ctl_t *ctl, const char *why);

/* One control cycle at now_mono_us / now_utime: safety checks, skill, clamps, state machine.
 * Fills out (twist, status, tracker commands). */
void dmn_ctl_cycle(dmn_ctl_t *ctl, int64_t now_mono_us, int64_t now_utime, dmn_ctl_out_t *out);

/* Shutdown: latches FAULT_SHUTDOWN and fills out with a zero twist and the last status. */
void dmn_ctl_shutdown(dmn_ctl_t *ctl, int64_t now_mono_us, int64_t now_utime,
                      dmn_ctl_out_t *out);

/* The monotonic time (us) at which the newest features become stale (age > the bound, no late
 * credit) while a skill runs (RUNNING, CONVERGED); INT64_MAX when nothing moves or there are
 * no features. The loop runs a cycle then instead of at the next tick (DESIGN.md 5: a dead
 * tracker stops the arm within the bound, not the bound + a control period). */
int64_t dmn_ctl_stale_deadline(const dmn_ctl_t *ctl);

/* Sets the measured latency (image capture -> twist publish) of the last twist, ms. */
void dmn_ctl_set_latency(dmn_ctl_t *ctl, double latency_ms);

/* Name of a status_t.STATE_* / FAULT_* value. */
const char *dmn_state_name(int8_t state);
const char *dmn_fault_name(int16_t fault);

#endif
