/* dmn_ctl.h — the controller proper, without LCM: inputs (features, arm state, requests) go
 * in, one control cycle at a time produces the twist, the STATUS and tracker setpoint
 * commands. It owns the state machine, the safety triggers and the clamps.
 *
 * A cycle reads as its phases (dmn_ctl.c): read (the cycle's outputs start as a zero twist on
 * the newest inputs), check (setpoints sent and resent until the tracker applied them,
 * freshness, workspace, timeout, the stale hold), step (an open-loop offset move, or the skill:
 * started once its setpoints are applied, then run on the newest features), limit (speed and
 * acceleration clamps; then the convergence test), publish (the twist, STATUS). With
 * control.delay_compensation on (dynamic mode), the step's skill acts on the feature error
 * predicted at the moment its twist takes effect: the capture time of the newest frame, the
 * twists published since (dmn_history_t) and control.actuation_delay_ms give the motion the
 * error has not seen yet (dmn_skill_cycle's dq). Each phase
 * keeps its own state in dmn_ctl_t; configuration, state and measurements are separate.
 *
 * States (status_t.STATE_*): IDLE -> RUNNING -> CONVERGED (single skill, within tolerance for
 * the dwell; keeps servoing) | DONE (task or move finished) | FAILED (timeout) | FAULT (a
 * safety trigger) | REJECTED (a refused request). FAULT, FAILED and REJECTED latch: zero twist
 * until a new request or CMD_CLEAR. Every cycle whose state is not RUNNING/CONVERGED commands
 * zero.
 *
 * dmn_ctl_t is caller-owned and large (keep it static or heap-allocated once); no allocation
 * after dmn_ctl_init. */
#ifndef DMN_CTL_H
#define DMN_CTL_H
#include <stdbool.h>
#include <stdint.h>

#include "dmn_config.h"
#include "dmn_features.h"
#include "dmn_grip.h"
#include "dmn_secondary.h"
#include "dmn_online.h"
#include "dmn_margin.h"
#include "dmn_skill.h"
#include "dmn_task.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_status_t.h"
#include "lcmtypes/handeye_tracker_command_t.h"
#include "lcmtypes/handeye_twist_t.h"

#define DMN_MAX_SETPOINT_NAMES 8
#define DMN_MSG_MAX 256

/* The time of one cycle, from the loop. */
typedef struct {
  int64_t mono_us;               /* monotonic now, us */
  int64_t utime;                 /* wall clock now (replay: the log's), us since the epoch */
  int64_t credit_us;             /* the loop's lateness credit for this cycle (he/loop.h, >= 0):
                                  * inputs are judged at the due time, each input's credit
                                  * capped at its own staleness bound (a host that froze every
                                  * process froze the sources too; a dead tracker still trips
                                  * within 2 bounds) */
} dmn_tick_t;

typedef struct {
  bool publish_twist;            /* false only while an offset move is under way */
  handeye_twist_t twist;
  handeye_status_t status;       /* arrays point into the dmn_ctl_t: valid until the next cycle */
  int ncmds;
  handeye_tracker_command_t cmd[DMN_STEP_MAX_SETPOINTS];
  bool publish_gripper;          /* a gripper step's command (copy) is due */
  handeye_gripper_command_t gripper;
} dmn_ctl_out_t;

/* Measurements: what came in, and what the last cycle measured. */
typedef struct {
  dmn_features_t feat;
  dmn_arm_t arm;
  double latency_ms;             /* image capture -> publish of the last twist, ms */
  double compute_us;             /* the last cycle's compute time, us */
  int64_t rejected_features, rejected_arm, rejected_requests;
} dmn_meas_t;

/* A tracker setpoint the daemon sets (Figure 6), across steps. */
typedef struct {
  char name[DMN_NAME_MAX];
  bool known;                    /* the daemon has set it at least once */
  double d1, d2;                 /* value now in force */
  double from_d1, from_d2;       /* ramp start */
  double to_d1, to_d2;           /* ramp end: the step's value */
  int64_t final_seq;             /* seq of the command carrying the step's value (0 = not yet) */
  int64_t final_sent_mono;       /* when it was first sent */
  int copies;                    /* copies of it sent */
} dmn_sp_state_t;

/* The request being served: a task, or one skill or move as a one-step task. */
typedef struct {
  int32_t id;                    /* request id (0 = none) */
  bool is_task;
  dmn_task_t task;
  int step, rep;
  int64_t arm_restarts;          /* dmn_arm_t.restarts when it began */
  dmn_step_t eff;                /* the current step with the daemon's defaults filled in */
} dmn_job_t;

/* Progress of the current step. */
typedef struct {
  int64_t start_mono;
  int64_t within_since_mono;     /* 0 = not within tolerance */
  int64_t ramp_start_mono, ramp_end_mono;
  bool ramping;                  /* setpoints are moving (integrator reset when they stop) */
  bool skill_started;            /* estimators initialised (jump steps: after the tracker
                                  * applied the setpoints) */
  int64_t settle_utime;          /* static mode: frames must be captured after this */
} dmn_run_t;

/* An open-loop offset move (a move step, the Appendix B approach, a static-mode command):
 * one STATIC twist, resent until the arm reports it, then wait for move_done. */
typedef struct {
  bool pending;                  /* computed, not sent yet */
  bool waiting;                  /* sent: waiting for the arm to finish it */
  handeye_twist_t twist;         /* as sent (copies have the same utime and seq) */
  int64_t deadline_mono;
  int copies;
  int64_t arm_seen;              /* ARM_STATEs received when the last copy went out */
} dmn_offset_t;

/* Waiting with zero twist for inputs to come back. */
typedef struct {
  bool holding;                  /* stale features / arm state, within safety.stale_hold_ms */
  int64_t hold_since_mono;
  int16_t hold_fault;
  int64_t holds;                 /* holds begun since the start */
  int64_t fresh_since_mono;      /* a hold's inputs fresh again since then (0 = not yet) */
  int64_t lost_since_mono;       /* a needed feature unobserved since then (0 = none) */
} dmn_wait_t;

/* The state machine. */
typedef struct {
  int8_t state;                  /* status_t.STATE_* */
  int16_t fault;                 /* status_t.FAULT_* */
  char message[DMN_MSG_MAX];
  int64_t faults;                /* faults entered since the start */
} dmn_ctl_state_t;

/* The setpoint phase: the tracker setpoints this daemon sets, and its command identity. */
typedef struct {
  char sender[DMN_NAME_MAX];     /* this daemon's command sender id ("handeyed:<pid>") */
  int64_t cmd_seq;               /* its last command seq */
  int n;
  dmn_sp_state_t sp[DMN_MAX_SETPOINT_NAMES];
} dmn_setpoints_t;

/* The limit phase: the last commanded twist (the acceleration clamp, the estimators'
 * feed-forward). */
typedef struct {
  double v_mmps[3], w_radps[3];
} dmn_limit_t;

/* Delay compensation: the twists this controller published, newest last, each in force from its
 * publish time until the next (a STOP or static twist records zero: the static mode's frames
 * are captured after its moves end, and an offset move restarts the skill). The motion
 * commanded between a frame's capture and the moment the new twist takes effect is their
 * integral over [capture - actuation delay, now]: the motion the arm makes over [capture,
 * now + actuation delay]. */
#define DMN_TWIST_HISTORY 64

typedef struct {
  int64_t mono_us;               /* published at, monotonic */
  double v0_mmps[3];             /* velocity of the point at the W origin, u + a x w, W */
  double w_radps[3];             /* angular velocity, W */
} dmn_twist_rec_t;

typedef struct {
  int n, next;                   /* records held; slot of the next one */
  dmn_twist_rec_t r[DMN_TWIST_HISTORY];
} dmn_history_t;

/* The publish phase: sequence numbers, and status_t's row pointers into the skill output. */
typedef struct {
  int64_t twist_seq, status_seq;
  char *point_names[DMN_MAX_POINTS];
  char *line_names[DMN_MAX_LINES];
  double *point_rows[DMN_MAX_POINTS];   /* status_t's double** rows */
  double *line_rows[DMN_MAX_LINES];
} dmn_publish_t;

typedef struct {
  dmn_settings_t set;            /* configuration (copied at init; CMD_SET_CAMERAS replaces the
                                  * cameras) */
  dmn_meas_t m;                  /* measurements */
  dmn_ctl_state_t s;             /* state */
  dmn_job_t job;                 /* the request, its step and the step's progress */
  dmn_run_t run;
  dmn_offset_t off;
  dmn_grip_t grip;               /* a gripper step */
  dmn_wait_t wait;               /* holds, lost features (the check phase) */
  dmn_skill_t *skill;            /* the step phase: the skills and their last output */
  dmn_skill_out_t sk;
  dmn_secondary_t sec;           /* the secondary task in the skill's free directions */
  dmn_setpoints_t sps;
  dmn_limit_t lim;
  dmn_history_t hist;            /* the published twists (delay compensation) */
  dmn_margin_t mg;               /* the live stability margin of the running step */
  dmn_publish_t pub;
  dmn_online_t online;           /* online calibration: refines set.cam between cycles */
} dmn_ctl_t;

/* Initialises ctl with loaded settings (copied); sender = the id of the tracker commands this
 * controller sends (he/cmdseq.h). Returns 0, or -1 with a reason in why. */
int dmn_ctl_init(dmn_ctl_t *ctl, const dmn_settings_t *set, const char *sender, char *why,
                 size_t whylen);
void dmn_ctl_fini(dmn_ctl_t *ctl);

/* Inputs: validated messages (the caller counts decode failures into m.rejected_*). */
void dmn_ctl_on_features(dmn_ctl_t *ctl, const handeye_features_t *m, int64_t now_mono_us,
                         int64_t now_utime);
void dmn_ctl_on_arm(dmn_ctl_t *ctl, const handeye_arm_state_t *m, int64_t now_mono_us);
/* Handles a request (skill, task, move, stop, clear) at now_mono_us. Returns 0 if accepted, -1
 * if refused (state REJECTED, the reason in the message; rejected_requests counted). The
 * caller decides at-most-once delivery (he/cmdseq.h) before calling. */
int dmn_ctl_on_request(dmn_ctl_t *ctl, const handeye_skill_request_t *m, int64_t now_mono_us);

/* A request that could not even be decoded: counted, state REJECTED (zero twist). */
void dmn_ctl_refuse(dmn_ctl_t *ctl, const char *why);

/* One control cycle at tick: the phases above. Fills out (twist, status, tracker commands). */
void dmn_ctl_cycle(dmn_ctl_t *ctl, const dmn_tick_t *tick, dmn_ctl_out_t *out);

/* The work between cycles, after a cycle's outputs are published: the online calibration's
 * step (dmn_online_step: one camera's bounded solve; a switch takes effect in the next
 * cycle). Nothing when [online] is off. */
void dmn_ctl_between(dmn_ctl_t *ctl);

/* Shutdown: latches FAULT_SHUTDOWN and fills out with a zero twist and the last status. */
void dmn_ctl_shutdown(dmn_ctl_t *ctl, const dmn_tick_t *tick, dmn_ctl_out_t *out);

/* The monotonic time (us) at which the newest features become stale (age > the bound, no late
 * credit) while a skill that needs them runs (RUNNING, CONVERGED); INT64_MAX when nothing moves
 * or there are no features. The loop runs a cycle then instead of at the next tick (DESIGN.md
 * 5: a dead tracker stops the arm within the bound, not the bound + a control period). */
int64_t dmn_ctl_stale_deadline(const dmn_ctl_t *ctl);

/* The tool's motion (dq[0..2]: displacement of the point at the W origin, mm; dq[3..5]:
 * rotation vector, rad; W) commanded by the published twists over [t0_mono_us, t1_mono_us]
 * (the newest stays in force past its time; before the oldest held nothing counts). */
void dmn_history_motion(const dmn_history_t *h, int64_t t0_mono_us, int64_t t1_mono_us,
                        double dq[6]);

/* Sets the measured latency (image capture -> twist publish) of the last twist, ms. */
void dmn_ctl_set_latency(dmn_ctl_t *ctl, double latency_ms);

/* Name of a status_t.STATE_* / FAULT_* value. */
const char *dmn_state_name(int8_t state);
const char *dmn_fault_name(int16_t fault);

#endif
