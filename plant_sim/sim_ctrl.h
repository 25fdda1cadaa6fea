/* sim_ctrl.h — resolved-rate control of the simulated arm (the report's "PC side", §5).
 *
 * A HANDEYE_TWIST (u of the point a and omega, W) becomes joint rates through the
 * damped-least-squares inverse of the geometric Jacobian, every control period:
 *   qd = J^+ (V_ff + kp * e),
 * V_ff the commanded TCP twist and e the pose error to a reference pose that integrates the
 * command (so velocity is tracked without drift), then joint velocity limits (uniform scaling),
 * braking before joint limits, and joint acceleration limits. Commanded twists are
 * acceleration-limited in Cartesian space too, so steps in the command are smooth.
 *
 * Modes (twist_t.MODE_*): DYNAMIC tracks the twist until the next one; the dead-man stops it
 * (decelerates to rest) when no valid twist arrives for deadman_s. STATIC turns the twist into
 * an offset: a translates by u * T and the tool turns by omega * T about a (T the twist's
 * granularity_s; the report used 0.3 s); the move runs a quintic profile over
 * max(T, what the static speed limits need) and is done when the pose is within tolerance;
 * twists that arrive while it runs are refused as busy (except STOP). STOP decelerates to rest.
 * Dead-man applies to DYNAMIC only: a static move is bounded by its own offset. A twist that fails
 * validation brings the arm to rest (state REJECTED until the next valid twist).
 *
 * Caller-owned struct; no allocation; all times on the caller's clock (us). */
#ifndef SIM_CTRL_H
#define SIM_CTRL_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "lcmtypes/handeye_twist_t.h"
#include "sim_arm.h"

typedef struct {
  double rate_hz;               /* control rate, Hz (>= 100) */
  double deadman_s;             /* dead-man bound, s */
  double lambda_m;              /* DLS damping, m */
  double kp_per_s;              /* pose feedback gain, 1/s */
  double max_v_mmps;            /* commanded TCP speed is clamped to this, mm/s */
  double max_w_radps;           /* commanded rotation rate clamp, rad/s */
  double acc_v_mmps2;           /* Cartesian acceleration limits of the command */
  double acc_w_radps2;
  double stop_acc_v_mmps2;      /* the same when stopping (STOP, dead-man, rejected twist): a */
  double stop_acc_w_radps2;     /* real arm's quick stop brakes harder than it accelerates */
  double static_max_v_mmps;     /* peak speeds of a static move */
  double static_max_w_radps;
  double max_granularity_s;     /* larger granularities are rejected, s */
  double done_tol_mm;           /* static move done: position error below this, mm */
  double done_tol_rad;          /* ... and rotation error below this, rad */
  double settle_timeout_s;      /* a static move reports done at the latest this long after its profile */
  double err_clamp_mm;          /* the reference never leads the arm by more than this, mm */
  double err_clamp_rad;
} sim_ctrl_params_t;

enum { SIM_TWIST_ACCEPTED = 0, SIM_TWIST_BUSY = 1, SIM_TWIST_DUPLICATE = 2, SIM_TWIST_REJECTED = -1 };

typedef struct {
  sim_ctrl_params_t p;
  const sim_arm_params_t *arm;   /* not owned; must outlive the controller */
  int8_t state;                  /* handeye_arm_state_t STATE_* */
  int8_t mode;                   /* twist_t MODE_* of the command being executed */
  bool move_done;
  bool deadman_armed;            /* a dynamic twist is being tracked */
  bool stopping;                 /* braking to rest at the stop deceleration */
  int64_t last_twist_us;         /* receipt time of the last accepted twist (caller clock) */
  int64_t last_twist_utime;      /* its utime field */
  int64_t last_twist_seq;        /* its seq field */
  double V_des[6];               /* commanded spatial twist (u0 = u + a x w, w), W, mm/s, rad/s */
  double V_cmd[6];               /* acceleration-limited spatial twist being executed */
  sim_tf_t ref;                  /* reference TCP pose */
  bool have_ref;
  /* static move */
  bool static_active;
  sim_tf_t s_start;
  double s_u[3], s_w[3], s_a[3]; /* offset: a moves by s_u, rotation s_w about a (mm, rad) */
  double s_dur, s_t;
  double qd_prev[SIM_NJ];
  double e_last[6];              /* last pose error (ref - actual) */
  int64_t accepted, rejected, busy, duplicates, deadman_trips;
} sim_ctrl_t;

void sim_ctrl_init(sim_ctrl_t *c, const sim_ctrl_params_t *p, const sim_arm_params_t *arm);

/* Offers a decoded twist received at now_us. Validates it (he_validate_twist plus the mode
 * rules above); returns SIM_TWIST_ACCEPTED, SIM_TWIST_BUSY (valid but a static move is running),
 * SIM_TWIST_DUPLICATE (a copy of the last accepted STATIC twist, same utime and seq: a sender
 * resends an offset move until ARM_STATE shows it, and a late copy must not move the arm twice)
 * or SIM_TWIST_REJECTED with a reason in why. */
int sim_ctrl_twist(sim_ctrl_t *c, const handeye_twist_t *t, int64_t now_us, char *why, size_t whylen);
/* A twist that could not even be decoded: counts as rejected and stops the arm. */
void sim_ctrl_reject(sim_ctrl_t *c);

/* One control period at now_us: m, md the encoder angles and rates; frozen when the motors are
 * stuck. Writes the joint rate command qd (rad/s). */
void sim_ctrl_update(sim_ctrl_t *c, int64_t now_us, const double m[SIM_NJ], bool frozen,
                     double qd[SIM_NJ]);
#endif
