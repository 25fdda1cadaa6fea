#include "dmn_ctl.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <unistd.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "he/log.h"
#include "he/loop.h"

#define ST(x) HANDEYE_STATUS_T_STATE_##x
#define FT(x) HANDEYE_STATUS_T_FAULT_##x
#define RQ(x) HANDEYE_SKILL_REQUEST_T_##x

static const char *state_names[] = {"IDLE", "RUNNING", "CONVERGED", "DONE", "FAULT", "REJECTED",
                                    "FAILED"};
static const char *fault_names[] = {"NONE", "STALE_FEATURES", "LOST_FEATURE", "STALE_ARM",
                                    "SINGULAR", "ILL_CONDITIONED", "NONFINITE", "SHUTDOWN",
                                    "BAD_REQUEST", "TIMEOUT", "WORKSPACE", "LINE_SIGN",
                                    "TRACKER_COMMAND", "ARM_RESTARTED", "UNSTABLE_CALIBRATION"};

const char *dmn_state_name(int8_t s)
{
  return s >= 0 && (size_t)s < sizeof state_names / sizeof *state_names ? state_names[s] : "?";
}

const char *dmn_fault_name(int16_t f)
{
  return f >= 0 && (size_t)f < sizeof fault_names / sizeof *fault_names ? fault_names[f] : "?";
}

int dmn_ctl_init(dmn_ctl_t *ctl, const dmn_settings_t *set, const char *sender, char *why,
                 size_t whylen)
{
  memset(ctl, 0, sizeof *ctl);
  ctl->set = *set;
  snprintf(ctl->sps.sender, sizeof ctl->sps.sender, "%s", sender && sender[0] ? sender : "handeyed");
  ctl->skill = dmn_skill_create(set->cam, set->c.k3, set->c.k4, set->c.z_max, why, whylen);
  if (!ctl->skill) return -1;
  if (dmn_online_init(&ctl->online, &set->c.online, set->cam, why, whylen) != 0) {
    dmn_skill_destroy(ctl->skill);
    ctl->skill = NULL;
    return -1;
  }
  ctl->s.state = ST(IDLE);
  ctl->job.step = -1;
  snprintf(ctl->s.message, sizeof ctl->s.message, "idle");
  return 0;
}

void dmn_ctl_fini(dmn_ctl_t *ctl)
{
  dmn_skill_destroy(ctl->skill);
  ctl->skill = NULL;
}

void dmn_ctl_on_features(dmn_ctl_t *ctl, const handeye_features_t *m, int64_t now_mono_us,
                         int64_t now_utime)
{
  dmn_features_store(&ctl->m.feat, m, now_mono_us, now_utime);
  dmn_online_on_features(&ctl->online, m);
}

void dmn_ctl_on_arm(dmn_ctl_t *ctl, const handeye_arm_state_t *m, int64_t now_mono_us)
{
  dmn_arm_store(&ctl->m.arm, m, now_mono_us);
  dmn_online_on_arm(&ctl->online, m);
  dmn_margin_on_arm(&ctl->mg, m);
}

void dmn_ctl_set_latency(dmn_ctl_t *ctl, double latency_ms) { ctl->m.latency_ms = latency_ms; }

static bool active(const dmn_ctl_t *ctl)
{
  return ctl->s.state == ST(RUNNING) || ctl->s.state == ST(CONVERGED);
}

__attribute__((format(printf, 4, 5))) static void enter(dmn_ctl_t *ctl, int8_t state,
                                                        int16_t fault, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(ctl->s.message, sizeof ctl->s.message, fmt, ap);
  va_end(ap);
  bool changed = state != ctl->s.state || fault != ctl->s.fault;
  ctl->s.state = state;
  ctl->s.fault = fault;
  if (state != ST(RUNNING)) ctl->wait.holding = false;   /* a step's start may hold */
  if (fault != FT(NONE)) ctl->s.faults++;
  if (changed) {
    if (fault != FT(NONE))
      he_warn("%s %s: %s", dmn_state_name(state), dmn_fault_name(fault), ctl->s.message);
    else
      he_info("%s: %s", dmn_state_name(state), ctl->s.message);
  }
  if (!active(ctl)) {
    ctl->off.pending = ctl->off.waiting = false;
    memset(ctl->lim.v_mmps, 0, sizeof ctl->lim.v_mmps);
    memset(ctl->lim.w_radps, 0, sizeof ctl->lim.w_radps);
  }
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static double period_s(const dmn_ctl_t *ctl) { return 1.0 / ctl->set.c.rate_hz; }

static int64_t feature_bound_us(const dmn_ctl_t *ctl)
{
  return dmn_feature_bound_us(&ctl->set.c);
}

static bool is_move(const dmn_step_t *st) { return st->skill == RQ(SKILL_MOVE); }

static bool is_grip(const dmn_step_t *st) { return st->gripper != 0; }

/* Steps that need no features: the open-loop move and the gripper. */
static bool needs_features(const dmn_step_t *st) { return !is_move(st) && !is_grip(st); }

/* The step with the daemon's defaults filled in. */
static void effective_step(const dmn_ctl_t *ctl, const dmn_step_t *st, dmn_step_t *eff)
{
  const dmn_config_t *c = &ctl->set.c;
  *eff = *st;
  if (!eff->k1_adaptive_set && eff->k1 <= 0 && c->k1_adaptive[2] > 0) {
    memcpy(eff->k1_adaptive, c->k1_adaptive, sizeof eff->k1_adaptive);
    eff->k1_adaptive_set = true;
  }
  if (eff->k1_adaptive_set && eff->k1_adaptive[2] > 0) eff->k1 = eff->k1_adaptive[0];
  else memset(eff->k1_adaptive, 0, sizeof eff->k1_adaptive);
  if (eff->k1 <= 0) eff->k1 = c->k1;
  if (eff->tolerance_px <= 0) eff->tolerance_px = c->tolerance_px;
  if (eff->dwell_s < 0) eff->dwell_s = c->dwell_s;
  if (eff->timeout_s <= 0) eff->timeout_s = c->timeout_s;
}

static dmn_sp_state_t *sp_find(dmn_ctl_t *ctl, const char *name, bool create)
{
  for (int i = 0; i < ctl->sps.n; i++)
    if (!strcmp(ctl->sps.sp[i].name, name)) return &ctl->sps.sp[i];
  if (!create || ctl->sps.n == DMN_MAX_SETPOINT_NAMES) return NULL;
  dmn_sp_state_t *s = &ctl->sps.sp[ctl->sps.n++];
  memset(s, 0, sizeof *s);
  snprintf(s->name, sizeof s->name, "%s", name);
  return s;
}

/* ---- step set-up ---------------------------------------------------------------------- */

/* Gains, the approach flag and the roles a step needs. Returns 0 or FAULT_BAD_REQUEST. */
static int check_step_request(const dmn_ctl_t *ctl, const dmn_step_t *eff, char *why,
                              size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  if (is_grip(eff)) return 0;   /* no skill, no gains: the parser checked it */
  if (eff->k1 > c->request_max_k1) {
    snprintf(why, whylen, "k1 %g is above the limit %g", eff->k1, c->request_max_k1);
    return FT(BAD_REQUEST);
  }
  if (eff->k1_adaptive[2] > 0 && eff->k1_adaptive[1] > c->request_max_k1) {
    snprintf(why, whylen, "k1_adaptive LINF %g is above the limit %g", eff->k1_adaptive[1],
             c->request_max_k1);
    return FT(BAD_REQUEST);
  }
  if (eff->k2 > c->request_max_k2) {
    snprintf(why, whylen, "k2 %g is above the limit %g", eff->k2, c->request_max_k2);
    return FT(BAD_REQUEST);
  }
  if (eff->approach && eff->skill != RQ(SKILL_POSE)) {
    snprintf(why, whylen, "approach is only for the pose skill");
    return FT(BAD_REQUEST);
  }
  if (!dmn_skill_known(eff->skill)) {
    snprintf(why, whylen, "unknown skill %d", eff->skill);
    return FT(BAD_REQUEST);
  }
  unsigned need = dmn_skill_roles(eff->skill);
  for (int r = 0; r < DMN_NROLES; r++)
    if ((need & (1u << r)) && !eff->role[r][0]) {
      snprintf(why, whylen, "skill %s needs a feature for role %s", dmn_skill_name(eff->skill),
               dmn_role_name((dmn_role_t)r));
      return FT(BAD_REQUEST);
    }
  return 0;
}

/* The role features against the newest frame: they exist and have the right kind; lost in
 * both cameras is refused only when refuse_lost (a new request), else left to the start. */
static int check_roles(const dmn_ctl_t *ctl, const dmn_step_t *eff, bool refuse_lost, char *why,
                       size_t whylen)
{
  unsigned need = dmn_skill_roles(eff->skill);
  for (int r = 0; r < DMN_NROLES; r++) {
    if (!(need & (1u << r))) continue;
    char names[2][DMN_NAME_MAX];
    dmn_role_split(eff->role[r], names[0], names[1]);
    if (strchr(eff->role[r], '@') && !dmn_role_is_line((dmn_role_t)r)) {
      snprintf(why, whylen, "role %s: LINE@POINT is for the line roles L and M only",
               dmn_role_name((dmn_role_t)r));
      return FT(BAD_REQUEST);
    }
    for (int k = 0; k < 2; k++) {
      if (!names[k][0]) continue;
      const dmn_feature_t *f = dmn_features_find(&ctl->m.feat, names[k]);
      if (!f) {
        snprintf(why, whylen, "unknown feature '%s' for role %s", names[k],
                 dmn_role_name((dmn_role_t)r));
        return FT(BAD_REQUEST);
      }
      bool line = f->kind == HANDEYE_FEATURE_T_KIND_LINE;
      bool want_line = k == 0 && dmn_role_is_line((dmn_role_t)r);
      if (line != want_line) {
        snprintf(why, whylen, "feature '%s' for role %s is a %s, the role needs a %s",
                 names[k], dmn_role_name((dmn_role_t)r), line ? "line" : "point",
                 line ? "point" : "line");
        return FT(BAD_REQUEST);
      }
      if (refuse_lost && !dmn_feature_seen(f, 0) && !dmn_feature_seen(f, 1)) {
        snprintf(why, whylen, "feature '%s' for role %s is lost", names[k],
                 dmn_role_name((dmn_role_t)r));
        return FT(LOST_FEATURE);
      }
    }
  }
  return 0;
}

/* The offset move to send: one STATIC twist of g seconds that moves the TCP by t_mm and turns
 * it by r_rad (rotation vector) about a_mm. */
static void offset_move(dmn_ctl_t *ctl, double g, const double t_mm[3], const double r_rad[3],
                        const double a_mm[3])
{
  handeye_twist_t *tw = &ctl->off.twist;
  memset(tw, 0, sizeof *tw);
  tw->mode = HANDEYE_TWIST_T_MODE_STATIC;
  tw->granularity_s = g;
  for (int k = 0; k < 3; k++) {
    tw->v_mmps[k] = t_mm[k] / g;
    tw->w_radps[k] = r_rad[k] / g;
    tw->a_mm[k] = a_mm[k];
  }
  ctl->off.pending = true;
  ctl->off.waiting = false;
}

/* A move step: one STATIC twist of the TCP by move_mm / rotate_rad about it, within the limits,
 * the workspace and the speed limits. Returns 0 or a FAULT_*. */
static int move_prepare(dmn_ctl_t *ctl, const dmn_step_t *eff, int64_t now, char *why,
                        size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  if (dmn_arm_age_us(&ctl->m.arm, now) > (int64_t)(c->arm_stale_ms * 1e3)) {
    snprintf(why, whylen, ctl->m.arm.valid ? "move: arm state is stale"
                                           : "move: no arm state received yet");
    return FT(STALE_ARM);
  }
  double t = norm3(eff->move_mm), r = norm3(eff->rotate_rad);
  if (t > c->move_max_mm || r > c->move_max_deg * M_PI / 180) {
    snprintf(why, whylen, "move of %.1f mm and %.1f deg exceeds limits.move_max_mm %.0f / "
             "move_max_deg %.0f", t, r * 180 / M_PI, c->move_max_mm, c->move_max_deg);
    return FT(BAD_REQUEST);
  }
  double goal[3];
  for (int k = 0; k < 3; k++) {
    goal[k] = ctl->m.arm.tool_p_mm[k] + eff->move_mm[k];
    if (goal[k] < c->workspace_min_mm[k] || goal[k] > c->workspace_max_mm[k]) {
      snprintf(why, whylen, "move would take the tool to (%.1f, %.1f, %.1f) mm, outside the "
               "workspace", ctl->m.arm.tool_p_mm[0] + eff->move_mm[0],
               ctl->m.arm.tool_p_mm[1] + eff->move_mm[1], ctl->m.arm.tool_p_mm[2] + eff->move_mm[2]);
      return FT(WORKSPACE);
    }
  }
  double g = fmax(0.3, fmax(t / c->v_max_mmps, r / c->w_max_radps));
  if (g > 10.0) {   /* twist_t validation: a static move lasts at most 10 s */
    snprintf(why, whylen, "move would take %.1f s (> 10 s at the speed limits)", g);
    return FT(BAD_REQUEST);
  }
  offset_move(ctl, g, eff->move_mm, eff->rotate_rad, ctl->m.arm.tool_p_mm);
  return 0;
}

/* A step without features: the move's offset move, or the gripper's command. Returns 0 or a
 * FAULT_*. */
static int open_loop_begin(dmn_ctl_t *ctl, const dmn_step_t *eff, int64_t now, char *why,
                           size_t whylen)
{
  ctl->job.eff = *eff;
  if (is_move(eff)) return move_prepare(ctl, eff, now, why, whylen);
  return dmn_grip_begin(&ctl->grip, eff->gripper, &ctl->m.arm, why, whylen) ? FT(BAD_REQUEST) : 0;
}

/* The skill's estimators on the current features, then the Appendix B approach if asked. */
static int skill_start(dmn_ctl_t *ctl, char *why, size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  const dmn_step_t *eff = &ctl->job.eff;
  double dt = c->mode == DMN_MODE_STATIC ? c->granularity_s : period_s(ctl);
  dmn_skill_set_schedule(ctl->skill, eff->k1_adaptive);
  dmn_secondary_reset(&ctl->sec);
  int rc = dmn_skill_start(ctl->skill, eff, &ctl->m.feat, eff->k1, eff->k2, eff->kd,
                           c->lost_gain, dt, c->cond_max, c->sigma_min, why, whylen);
  if (rc != 0) return rc;
  ctl->run.skill_started = true;
  dmn_margin_stop(&ctl->mg);
  if (!eff->approach) return 0;
  double t[3], r[3], a[3];
  rc = dmn_skill_approach(ctl->skill, &ctl->m.feat, t, r, a, why, whylen);
  if (rc != 0) return rc;
  /* the offset move as one static twist, slow enough for both speed limits */
  double g = fmax(1.0, fmax(norm3(t) / c->v_max_mmps, norm3(r) / c->w_max_radps));
  if (g > 10.0) {
    snprintf(why, whylen, "approach move of %.0f mm and %.0f deg would take %.1f s (> 10 s at "
             "the speed limits)", norm3(t), norm3(r) * 180 / M_PI, g);
    return FT(BAD_REQUEST);
  }
  offset_move(ctl, g, t, r, a);
  he_info("request %d: open-loop approach move (%.1f mm, %.2f deg) over %.2f s", ctl->job.id,
          norm3(t), norm3(r) * 180 / M_PI, g);
  return 0;
}

/* Jump steps wait for the tracker to apply their setpoints before the skill starts; ramps
 * start from the value in force, so the skill runs while they move. */
static bool waits_for_setpoints(const dmn_step_t *eff)
{
  return eff->nsetpoints > 0 && !(eff->ramp_s > 0);
}

/* Inputs stale (again): the settle of a resume starts over, and a hold begins at since unless
 * one is on. Returns true when it began one. */
static bool hold_begin(dmn_wait_t *w, int64_t since, int16_t fault)
{
  w->fresh_since_mono = 0;
  if (w->holding) return false;
  w->holding = true;
  w->hold_since_mono = since;
  w->hold_fault = fault;
  w->holds++;
  return true;
}

/* A request that finds an input stale by past_us beyond its bound: with safety.stale_hold_ms
 * and past_us within it, the request is taken and waits in the hold that began when the input
 * went stale (the check phase resumes it on fresh inputs, or latches the fault when the hold
 * runs out), as a running step would; a lossy link does not refuse a request for one late
 * frame. Returns true when held. */
static bool hold_at_start(dmn_ctl_t *ctl, int16_t fault, int64_t past_us, int64_t now,
                          const char *why)
{
  double hold_ms = ctl->set.c.stale_hold_ms;
  if (!(hold_ms > 0) || past_us > (int64_t)(hold_ms * 1e3)) return false;
  hold_begin(&ctl->wait, now - past_us, fault);
  he_warn("request %d: HOLD %s at the start: %s; zero twist, FAULT %.0f ms after the bound "
          "without fresh inputs", ctl->job.id, dmn_fault_name(fault), why, hold_ms);
  return true;
}

/* Checks a step against the current inputs and begins it at now. refuse_lost: a new request
 * (a role feature lost in both cameras is refused; a single skill without setpoints starts at
 * once, so that a singular start is refused too). Returns 0, or a FAULT_* with why. */
static int step_begin(dmn_ctl_t *ctl, const dmn_step_t *st, int64_t now, bool refuse_lost,
                      char *why, size_t whylen)
{
  dmn_step_t eff;
  effective_step(ctl, st, &eff);
  int rc = check_step_request(ctl, &eff, why, whylen);
  if (rc) return rc;
  memset(&ctl->run, 0, sizeof ctl->run);
  memset(&ctl->sk, 0, sizeof ctl->sk);
  ctl->off.pending = ctl->off.waiting = false;
  ctl->wait.lost_since_mono = 0;
  ctl->wait.holding = false;
  ctl->wait.fresh_since_mono = 0;
  ctl->run.start_mono = now;
  ctl->run.ramp_start_mono = now;
  ctl->run.ramp_end_mono = now + (eff.ramp_s > 0 ? (int64_t)(eff.ramp_s * 1e6) : 0);
  ctl->run.ramping = eff.ramp_s > 0;
  if (!needs_features(&eff)) return open_loop_begin(ctl, &eff, now, why, whylen);
  int64_t age = dmn_features_age_us(&ctl->m.feat, now), bound = feature_bound_us(ctl);
  if (age > bound) {
    snprintf(why, whylen, ctl->m.feat.valid ? "features are stale (%.0f ms old)"
                                            : "no features received yet", (double)age / 1e3);
    if (!ctl->m.feat.valid || !hold_at_start(ctl, FT(STALE_FEATURES), age - bound, now, why))
      return FT(STALE_FEATURES);
  }
  if ((rc = check_roles(ctl, &eff, refuse_lost, why, whylen))) return rc;
  for (int i = 0; i < eff.nsetpoints; i++)
    if (!sp_find(ctl, eff.setpoint[i].name, true)) {
      snprintf(why, whylen, "more than %d setpoint features", DMN_MAX_SETPOINT_NAMES);
      return FT(BAD_REQUEST);
    }
  const dmn_config_t *c = &ctl->set.c;
  int64_t aage = dmn_arm_age_us(&ctl->m.arm, now), abound = (int64_t)(c->arm_stale_ms * 1e3);
  if (c->require_arm && aage > abound) {
    snprintf(why, whylen, ctl->m.arm.valid ? "arm state is stale" : "no arm state received yet");
    if (!ctl->m.arm.valid || !hold_at_start(ctl, FT(STALE_ARM), aage - abound, now, why))
      return FT(STALE_ARM);
  }
  /* setpoint changes: ramp from the value in force (a jump the first time) */
  for (int i = 0; i < eff.nsetpoints; i++) {
    dmn_sp_state_t *s = sp_find(ctl, eff.setpoint[i].name, false);
    s->from_d1 = s->known ? s->d1 : eff.setpoint[i].d1;
    s->from_d2 = s->known ? s->d2 : eff.setpoint[i].d2;
    s->to_d1 = eff.setpoint[i].d1;
    s->to_d2 = eff.setpoint[i].d2;
    s->known = true;
    s->final_seq = 0;
    s->copies = 0;
  }
  ctl->job.eff = eff;
  if (!waits_for_setpoints(&eff) && refuse_lost) {
    /* a new request starts at once (a singular start is refused); a feature seen in one
     * camera only is waited for in the cycle */
    rc = skill_start(ctl, why, whylen);
    return rc == FT(LOST_FEATURE) ? 0 : rc;
  }
  return 0;
}

/* Starts ctl->job.task from step 0. Returns 0 or -1 (state REJECTED). */
static int task_start(dmn_ctl_t *ctl, int32_t id, int64_t now)
{
  char why[200];
  ctl->job.id = id;
  ctl->job.arm_restarts = ctl->m.arm.restarts;
  ctl->job.rep = 0;
  ctl->job.step = 0;
  int rc = step_begin(ctl, &ctl->job.task.step[0], now, true, why, sizeof why);
  if (rc != 0) {
    ctl->m.rejected_requests++;
    enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: %s", id, why);
    return -1;
  }
  const dmn_step_t *e = &ctl->job.eff;
  if (ctl->job.is_task)
    enter(ctl, ST(RUNNING), FT(NONE), "request %d: task '%s' step 1/%d '%s' (%s)", id,
          ctl->job.task.name, ctl->job.task.nsteps, e->name, dmn_skill_name(e->skill));
  else if (is_move(e))
    enter(ctl, ST(RUNNING), FT(NONE), "request %d: move (%.1f, %.1f, %.1f) mm, rotation "
          "(%.2f, %.2f, %.2f) deg", id, e->move_mm[0], e->move_mm[1], e->move_mm[2],
          e->rotate_rad[0] * 180 / M_PI, e->rotate_rad[1] * 180 / M_PI,
          e->rotate_rad[2] * 180 / M_PI);
  else
    enter(ctl, ST(RUNNING), FT(NONE), "request %d: skill %s", id, dmn_skill_name(e->skill));
  return 0;
}

/* ---- requests --------------------------------------------------------------------------- */

static int refuse(dmn_ctl_t *ctl, const char *fmt, const char *a, int id)
{
  char why[200];
  snprintf(why, sizeof why, fmt, a);
  ctl->m.rejected_requests++;
  enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: %s", id, why);
  return -1;
}

/* A CMD_SKILL or CMD_MOVE request as a one-step task. */
static int one_step_request(dmn_ctl_t *ctl, const handeye_skill_request_t *m, int64_t now)
{
  dmn_step_t *st = &ctl->job.task.step[0];
  memset(&ctl->job.task, 0, sizeof ctl->job.task);
  ctl->job.task.repeat = 1;
  ctl->job.task.nsteps = 1;
  snprintf(ctl->job.task.name, sizeof ctl->job.task.name, "%s",
           m->command == RQ(CMD_MOVE) ? "move" : "skill");
  if (m->command == RQ(CMD_MOVE)) {
    st->skill = RQ(SKILL_MOVE);
    memcpy(st->move_mm, m->move_mm, sizeof st->move_mm);
    memcpy(st->rotate_rad, m->move_rot_rad, sizeof st->rotate_rad);
    st->dwell_s = -1.0;
    st->timeout_s = m->timeout_s;
    ctl->job.is_task = false;
    return task_start(ctl, m->id, now);
  }
  if (m->skill == RQ(SKILL_MOVE)) return refuse(ctl, "%s", "a move is CMD_MOVE, not a skill", m->id);
  st->skill = m->skill;
  const char *names[DMN_NROLES] = {m->p, m->s, m->t, m->l, m->m, m->x};
  for (int r = 0; r < DMN_NROLES; r++) {
    const char *nm = names[r] ? names[r] : "";
    if (strlen(nm) >= DMN_NAME_MAX)
      return refuse(ctl, "name for role %s is too long", dmn_role_name((dmn_role_t)r), m->id);
    snprintf(st->role[r], DMN_NAME_MAX, "%s", nm);
  }
  if (!(m->k1 >= 0 && m->k2 >= 0 && m->kd >= 0 && m->tolerance_px >= 0 && m->dwell_s >= 0 &&
        m->timeout_s >= 0))
    return refuse(ctl, "%s", "negative or non-finite gain, tolerance, dwell or timeout", m->id);
  st->k1 = m->k1;
  st->k2 = m->k2;
  st->kd = m->kd;
  st->tolerance_px = m->tolerance_px;
  st->dwell_s = m->dwell_s > 0 ? m->dwell_s : -1.0;
  st->timeout_s = m->timeout_s;
  st->approach = m->approach;
  ctl->job.is_task = false;
  return task_start(ctl, m->id, now);
}

/* CMD_SET_CAMERAS: the cameras file's text (its [nominal.camera0/1]) becomes the
 * calibration; a running skill goes on from re-initialised estimates. The text is read through
 * a private temporary file with the camera file loader (one parser, one set of checks). */
static int set_cameras(dmn_ctl_t *ctl, int32_t id, const char *text)
{
  char path[] = "/tmp/handeyed-cameras-XXXXXX", err[512];
  he_camera_cfg_t cam[2];
  int fd = mkstemp(path);
  if (fd < 0) return refuse(ctl, "cannot write a temporary file: %s", strerror(errno), id);
  FILE *f = fdopen(fd, "w");
  size_t n = text ? strlen(text) : 0;
  bool wrote = f && fwrite(text ? text : "", 1, n, f) == n;
  if (f) fclose(f);
  else close(fd);
  int rc = wrote ? 0 : -1;
  for (int i = 0; i < 2 && rc == 0; i++)
    rc = he_camera_cfg_load(&cam[i], path, "nominal", i, NULL, 0, err, sizeof err);
  unlink(path);
  if (!wrote) return refuse(ctl, "%s", "cannot write a temporary file", id);
  if (rc == 0) rc = dmn_skill_set_cameras(ctl->skill, cam, err, sizeof err);
  if (rc == 0) rc = dmn_online_set_file(&ctl->online, cam, err, sizeof err);
  if (rc != 0) return refuse(ctl, "cameras: %.180s", err, id);
  ctl->set.cam[0] = cam[0];
  ctl->set.cam[1] = cam[1];
  he_info("request %d: new calibration in use (camera 0 at (%.1f, %.1f, %.1f) mm, camera 1 at "
          "(%.1f, %.1f, %.1f) mm)", id, cam[0].c_mm[0], cam[0].c_mm[1], cam[0].c_mm[2],
          cam[1].c_mm[0], cam[1].c_mm[1], cam[1].c_mm[2]);
  snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: new calibration in use", id);
  return 0;
}

int dmn_ctl_on_request(dmn_ctl_t *ctl, const handeye_skill_request_t *m, int64_t now_mono_us)
{
  char err[320];
  if (m->id <= 0) {
    ctl->m.rejected_requests++;
    enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request refused: id %d is not > 0", m->id);
    return -1;
  }
  switch (m->command) {
  case RQ(CMD_STOP):
    ctl->job.id = m->id;
    enter(ctl, ST(IDLE), FT(NONE), "stopped by request %d", m->id);
    return 0;
  case RQ(CMD_CLEAR):
    if (ctl->s.state == ST(FAULT) || ctl->s.state == ST(FAILED) || ctl->s.state == ST(REJECTED) ||
        ctl->s.state == ST(DONE)) {
      ctl->job.id = m->id;
      enter(ctl, ST(IDLE), FT(NONE), "cleared by request %d", m->id);
    }
    return 0;
  case RQ(CMD_SKILL):
  case RQ(CMD_MOVE):
    return one_step_request(ctl, m, now_mono_us);
  case RQ(CMD_SET_CAMERAS):
    return set_cameras(ctl, m->id, m->task_text);
  case RQ(CMD_TASK):
    if (dmn_task_parse(&ctl->job.task, m->task_text, "task", err, sizeof err) != 0) {
      ctl->m.rejected_requests++;
      enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: %s", m->id, err);
      return -1;
    }
    ctl->job.is_task = true;
    return task_start(ctl, m->id, now_mono_us);
  default:
    ctl->m.rejected_requests++;
    enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: unknown command %d", m->id,
          m->command);
    return -1;
  }
}

void dmn_ctl_refuse(dmn_ctl_t *ctl, const char *why)
{
  ctl->m.rejected_requests++;
  enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "malformed request refused: %s", why);
}

/* ---- phase: setpoints ------------------------------------------------------------------- */

static handeye_tracker_command_t *sp_command(dmn_ctl_t *ctl, dmn_ctl_out_t *out,
                                            const dmn_sp_state_t *s, int64_t seq, int64_t utime)
{
  if (out->ncmds >= DMN_STEP_MAX_SETPOINTS) return NULL;
  handeye_tracker_command_t *c = &out->cmd[out->ncmds++];
  memset(c, 0, sizeof *c);
  c->utime = utime;
  c->sender = ctl->sps.sender;
  c->seq = seq;
  c->id = (int32_t)(seq & 0x7fffffff);
  c->command = HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT;
  c->name = (char *)s->name;
  c->camera = -1;
  c->d1 = s->d1;
  c->d2 = s->d2;
  return c;
}

static bool sp_applied(const dmn_ctl_t *ctl, const dmn_sp_state_t *s)
{
  return s->final_seq > 0 &&
         dmn_feature_applied(dmn_features_find(&ctl->m.feat, s->name), ctl->sps.sender, s->final_seq);
}

/* Every setpoint of the step applied by the tracker (FEATURES show its command). */
static bool setpoints_applied(dmn_ctl_t *ctl)
{
  for (int i = 0; i < ctl->job.eff.nsetpoints; i++) {
    const dmn_sp_state_t *s = sp_find(ctl, ctl->job.eff.setpoint[i].name, false);
    if (s && !sp_applied(ctl, s)) return false;
  }
  return true;
}

/* The setpoint commands of this cycle: a ramp's current value (a new command each cycle),
 * then the step's value, resent (same seq) every cycle until the tracker shows it applied.
 * Returns FAULT_TRACKER_COMMAND (why filled) when that takes longer than setpoint_ack_s. */
static int16_t phase_setpoints(dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out,
                               char *why, size_t whylen)
{
  const int64_t now = tk->mono_us;
  for (int i = 0; i < ctl->job.eff.nsetpoints; i++) {
    dmn_sp_state_t *s = sp_find(ctl, ctl->job.eff.setpoint[i].name, false);
    if (!s) continue;
    if (now < ctl->run.ramp_end_mono) {
      double f = (double)(now - ctl->run.ramp_start_mono) /
                 (double)(ctl->run.ramp_end_mono - ctl->run.ramp_start_mono);
      s->d1 = s->from_d1 + f * (s->to_d1 - s->from_d1);
      s->d2 = s->from_d2 + f * (s->to_d2 - s->from_d2);
      sp_command(ctl, out, s, ++ctl->sps.cmd_seq, tk->utime);
      continue;
    }
    s->d1 = s->to_d1;
    s->d2 = s->to_d2;
    if (s->final_seq == 0) {
      s->final_seq = ++ctl->sps.cmd_seq;
      s->final_sent_mono = now;
    } else if (sp_applied(ctl, s)) {
      continue;
    } else if ((double)(now - s->final_sent_mono) > ctl->set.c.setpoint_ack_s * 1e6) {
      snprintf(why, whylen, "the tracker did not apply setpoint '%s' (d1 %g, d2 %g) within "
               "%.1f s (%d copies sent)", s->name, s->d1, s->d2, ctl->set.c.setpoint_ack_s,
               s->copies);
      return FT(TRACKER_COMMAND);
    }
    if (sp_command(ctl, out, s, s->final_seq, tk->utime)) s->copies++;
  }
  return FT(NONE);
}

/* ---- phase: check ----------------------------------------------------------------------- */

static bool outside_workspace(const dmn_ctl_t *ctl)
{
  if (!ctl->m.arm.valid) return false;
  for (int k = 0; k < 3; k++)
    if (ctl->m.arm.tool_p_mm[k] < ctl->set.c.workspace_min_mm[k] ||
        ctl->m.arm.tool_p_mm[k] > ctl->set.c.workspace_max_mm[k])
      return true;
  return false;
}

/* Safety triggers checked before the step runs. Returns FAULT_* or NONE with why. */
static int16_t check_inputs(dmn_ctl_t *ctl, const dmn_tick_t *tk, char *why, size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  const int64_t now = tk->mono_us;
  if (needs_features(&ctl->job.eff)) {
    int64_t bound = feature_bound_us(ctl);
    int64_t age = he_loop_age_at_due(dmn_features_age_us(&ctl->m.feat, now), tk->credit_us, bound);
    if (age > bound) {
      snprintf(why, whylen, "features are %.0f ms old (bound %.0f ms: %d frames at %g Hz%s)",
               age / 1e3, bound / 1e3, c->feature_stale_frames, c->feature_rate_hz,
               c->feature_stale_min_ms * 1e3 >= (double)bound ? ", raised to feature_stale_min_ms"
                                                             : "");
      return FT(STALE_FEATURES);
    }
  }
  if (ctl->m.arm.restarts != ctl->job.arm_restarts) {
    snprintf(why, whylen, "the arm restarted (ARM_STATE seq %lld after %lld): its motion "
             "state is unknown", (long long)ctl->m.arm.seq, (long long)ctl->m.arm.restart_prev_seq);
    return FT(ARM_RESTARTED);
  }
  if (c->require_arm || !needs_features(&ctl->job.eff)) {
    int64_t abound = (int64_t)(c->arm_stale_ms * 1e3);
    int64_t aage = he_loop_age_at_due(dmn_arm_age_us(&ctl->m.arm, now), tk->credit_us, abound);
    if (aage > abound) {
      snprintf(why, whylen, "arm state is %.0f ms old (bound %.0f ms)",
               aage == INT64_MAX ? INFINITY : aage / 1e3, c->arm_stale_ms);
      return FT(STALE_ARM);
    }
  }
  if (outside_workspace(ctl)) {
    snprintf(why, whylen, "tool at (%.1f, %.1f, %.1f) mm is outside the workspace",
             ctl->m.arm.tool_p_mm[0], ctl->m.arm.tool_p_mm[1], ctl->m.arm.tool_p_mm[2]);
    return FT(WORKSPACE);
  }
  if ((double)(now - ctl->run.start_mono) > ctl->job.eff.timeout_s * 1e6 && is_grip(&ctl->job.eff)) {
    snprintf(why, whylen, "gripper %s not reached within %.1f s (width %.1f mm, %s)",
             dmn_grip_name(ctl->job.eff.gripper), ctl->job.eff.timeout_s,
             ctl->m.arm.gripper_width_mm, ctl->grip.taken ? "command taken" : "command not taken");
    return FT(TIMEOUT);
  }
  if ((double)(now - ctl->run.start_mono) > ctl->job.eff.timeout_s * 1e6) {
    snprintf(why, whylen, "step did not converge within %.1f s (error %.2f px, tolerance "
             "%.2f px)", ctl->job.eff.timeout_s, ctl->sk.error_px, ctl->job.eff.tolerance_px);
    return FT(TIMEOUT);
  }
  return FT(NONE);
}

/* ---- phase: check, the stale hold ----------------------------------------------------- */

/* safety.stale_hold_ms: a stale input (features or arm) starts a hold instead of a fault:
 * NONE is returned while it lasts (the cycle commands zero: wait.holding), the stale fault once
 * it ran out (why says so). Any other fault, or none, ends a hold; none resumes the step. */
static int16_t check_hold(dmn_ctl_t *ctl, int64_t now, int16_t fault, char *why, size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  dmn_wait_t *w = &ctl->wait;
  bool stale = fault == FT(STALE_FEATURES) || fault == FT(STALE_ARM);
  if (stale && c->stale_hold_ms > 0) {
    int64_t hold_us = (int64_t)(c->stale_hold_ms * 1e3);
    if (hold_begin(w, now, fault))
      he_warn("HOLD %s: %s; zero twist, FAULT after %.0f ms without fresh inputs",
              dmn_fault_name(fault), why, c->stale_hold_ms);
    if (now - w->hold_since_mono > hold_us) {
      size_t n = strlen(why);
      snprintf(why + n, whylen - n, " (no fresh inputs within the %.0f ms hold)",
               c->stale_hold_ms);
      return fault;
    }
    snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: holding (zero twist): %.150s; "
             "FAULT in %.0f ms without fresh inputs", ctl->job.id, why,
             (double)(hold_us - (now - w->hold_since_mono)) / 1e3);
    return FT(NONE);
  }
  if (w->holding && fault == FT(NONE) && c->hold_resume_ms > 0) {
    /* fresh again: hold on for hold_resume_ms, so that what was sent into the outage (a STOP
     * republished every 10 ms) lands before the arm moves again */
    if (!w->fresh_since_mono) w->fresh_since_mono = now;
    double left_ms = c->hold_resume_ms - (double)(now - w->fresh_since_mono) / 1e3;
    if (left_ms > 0) {
      snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: inputs fresh again: "
               "resuming in %.0f ms (zero twist)", ctl->job.id, left_ms);
      return FT(NONE);
    }
  }
  if (w->holding) {
    /* the dwell goes on through a hold: the arm stood still (zero twist) where the error was
     * within tolerance, and the first fresh frame says whether it still is */
    w->holding = false;
    w->fresh_since_mono = 0;
    if (fault == FT(NONE)) {
      double held_ms = (double)(now - w->hold_since_mono) / 1e3;
      he_info("request %d: fresh inputs after a %.0f ms hold (%s): resumed", ctl->job.id,
              held_ms, dmn_fault_name(w->hold_fault));
      snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: resumed after a %.0f ms hold "
               "(%s)", ctl->job.id, held_ms, dmn_fault_name(w->hold_fault));
    }
  }
  return fault;
}

/* ---- phase: step ------------------------------------------------------------------------ */

/* A step converged: next step, next repetition, or done. */
static void step_done(dmn_ctl_t *ctl, int64_t now)
{
  dmn_job_t *j = &ctl->job;
  if (!j->is_task) {
    if (is_move(&j->eff))
      enter(ctl, ST(DONE), FT(NONE), "request %d: move done", j->id);
    else if (ctl->s.state != ST(CONVERGED))
      enter(ctl, ST(CONVERGED), FT(NONE), "request %d: converged, error %.3f px (stereo "
            "residual %.3f px)", j->id, ctl->sk.error_px, ctl->sk.residual_px);
    return;
  }
  he_info("task '%s' rep %d/%d step %d/%d '%s' converged (error %.3f px, stereo residual "
          "%.3f px)", j->task.name, j->rep + 1, j->task.repeat, j->step + 1, j->task.nsteps,
          j->eff.name, ctl->sk.error_px, ctl->sk.residual_px);
  int next = j->step + 1;
  if (next == j->task.nsteps) {
    next = 0;
    if (++j->rep == j->task.repeat) {
      enter(ctl, ST(DONE), FT(NONE), "request %d: task '%s' done (%d step%s x %d)", j->id,
            j->task.name, j->task.nsteps, j->task.nsteps == 1 ? "" : "s", j->task.repeat);
      return;
    }
  }
  char why[200];
  double done_px = ctl->sk.error_px, done_s = (double)(now - ctl->run.start_mono) / 1e6;
  j->step = next;
  int rc = step_begin(ctl, &j->task.step[next], now, false, why, sizeof why);
  if (rc != 0) {
    enter(ctl, ST(FAULT), (int16_t)rc, "task '%s' step %d '%s': %s", j->task.name, next + 1,
          j->task.step[next].name, why);
    return;
  }
  snprintf(ctl->s.message, sizeof ctl->s.message, "task '%s' rep %d/%d step %d/%d '%s' (%s); "
           "previous step done: %.2f px in %.1f s", j->task.name, j->rep + 1, j->task.repeat,
           next + 1, j->task.nsteps, j->eff.name, dmn_skill_name(j->eff.skill), done_px, done_s);
}

/* The offset move (move step, approach, static mode): send it, resend the same twist until an
 * ARM_STATE shows it taken, then wait for move_done. Returns true while the move owns the
 * cycle (out->publish_twist says whether to publish), false once it is done or there is none;
 * *fault is set when it took too long. */
static bool phase_offset(dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out,
                         int16_t *fault, char *why, size_t whylen)
{
  dmn_offset_t *o = &ctl->off;
  const dmn_arm_t *arm = &ctl->m.arm;
  const dmn_config_t *c = &ctl->set.c;
  *fault = FT(NONE);
  if (o->pending) {
    o->pending = false;
    o->waiting = true;
    o->twist.utime = tk->utime;
    o->twist.seq = ctl->pub.twist_seq++;
    o->twist.image_utime = ctl->m.feat.valid ? ctl->m.feat.utime : 0;
    o->deadline_mono = tk->mono_us + (int64_t)((o->twist.granularity_s + c->static_wait_s) * 1e6);
    o->copies = 1;
    o->arm_seen = arm->received;
    out->twist = o->twist;
    out->publish_twist = true;
    return true;
  }
  if (!o->waiting) return false;
  out->publish_twist = false;
  bool taken = arm->last_twist_utime == o->twist.utime;
  if (taken && arm->move_done && arm->received > o->arm_seen) {
    o->waiting = false;
    if (ctl->run.settle_utime < arm->utime) ctl->run.settle_utime = arm->utime;
    return false;
  }
  if (tk->mono_us > o->deadline_mono) {
    snprintf(why, whylen, "offset move not done in time (static_wait_s %.1f s after its %.2f s; "
             "%d copies sent, %s)", c->static_wait_s, o->twist.granularity_s, o->copies,
             taken ? "taken by the arm" : "never taken by the arm");
    *fault = FT(STALE_ARM);
    return true;
  }
  /* an arm state since the last copy that does not show it: the copy was lost */
  if (!taken && arm->received > o->arm_seen) {
    o->arm_seen = arm->received;
    o->copies++;
    out->twist = o->twist;
    out->publish_twist = true;
  }
  return true;
}

/* Speed and acceleration clamps on the skill's twist (static: speed only). */
static void phase_limit(dmn_ctl_t *ctl, double v[3], double w[3])
{
  const dmn_config_t *c = &ctl->set.c;
  static const double zero[3];
  bool stat = c->mode == DMN_MODE_STATIC;
  double dt = period_s(ctl);
  double dv = stat ? 0 : c->a_max_mmps2 * dt, dw = stat ? 0 : c->alpha_max_radps2 * dt;
  struct { double *x; const double *prev; double max, dmax; } q[2] = {
      {v, stat ? zero : ctl->lim.v_mmps, c->v_max_mmps, dv},
      {w, stat ? zero : ctl->lim.w_radps, c->w_max_radps, dw}};
  for (int k = 0; k < 2; k++) {
    double n = norm3(q[k].x);
    if (n > q[k].max)
      for (int i = 0; i < 3; i++) q[k].x[i] *= q[k].max / n;
    if (q[k].dmax > 0) {
      double d[3] = {q[k].x[0] - q[k].prev[0], q[k].x[1] - q[k].prev[1], q[k].x[2] - q[k].prev[2]};
      double nd = norm3(d);
      if (nd > q[k].dmax)
        for (int i = 0; i < 3; i++) q[k].x[i] = q[k].prev[i] + d[i] * q[k].dmax / nd;
    }
  }
}

/* Convergence on frames taken after the setpoints settled, with every row observed. */
static void phase_converge(dmn_ctl_t *ctl, int64_t now)
{
  bool settled = now >= ctl->run.ramp_end_mono && setpoints_applied(ctl) && !ctl->sk.degraded;
  if (settled && ctl->sk.error_px <= ctl->job.eff.tolerance_px) {
    if (!ctl->run.within_since_mono) ctl->run.within_since_mono = now;
    if ((double)(now - ctl->run.within_since_mono) >= ctl->job.eff.dwell_s * 1e6)
      step_done(ctl, now);
    return;
  }
  ctl->run.within_since_mono = 0;
  if (ctl->s.state == ST(CONVERGED))
    enter(ctl, ST(RUNNING), FT(NONE), "request %d: error %.3f px left the tolerance",
          ctl->job.id, ctl->sk.error_px);
}

/* A needed feature unobserved: zero twist, and FAULT_LOST_FEATURE after the wait. */
static void lost_wait(dmn_ctl_t *ctl, int64_t now, const char *why)
{
  const dmn_config_t *c = &ctl->set.c;
  if (!ctl->wait.lost_since_mono) {
    ctl->wait.lost_since_mono = now;
    he_warn("request %d: waiting up to %.1f s for the tracker: %s", ctl->job.id,
            c->feature_lost_wait_s, why);
  }
  double waited = (double)(now - ctl->wait.lost_since_mono) / 1e6;
  if (waited > c->feature_lost_wait_s) {
    enter(ctl, ST(FAULT), FT(LOST_FEATURE), "%s (not re-acquired within %.1f s)", why,
          c->feature_lost_wait_s);
    return;
  }
  snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: waiting for the tracker (zero "
           "twist, %.1f s left): %.180s", ctl->job.id, c->feature_lost_wait_s - waited, why);
}

/* ---- delay compensation ------------------------------------------------------------- */

void dmn_history_motion(const dmn_history_t *h, int64_t t0, int64_t t1, double dq[6])
{
  memset(dq, 0, 6 * sizeof *dq);
  int first = (h->next - h->n + DMN_TWIST_HISTORY) % DMN_TWIST_HISTORY;
  for (int i = 0; i < h->n; i++) {
    const dmn_twist_rec_t *r = &h->r[(first + i) % DMN_TWIST_HISTORY];
    int64_t from = r->mono_us > t0 ? r->mono_us : t0;
    int64_t to = t1;
    if (i + 1 < h->n) {
      int64_t end = h->r[(first + i + 1) % DMN_TWIST_HISTORY].mono_us;
      if (end < to) to = end;
    }
    if (to <= from) continue;
    double dt = (double)(to - from) / 1e6;
    for (int k = 0; k < 3; k++) {
      dq[k] += r->v0_mmps[k] * dt;
      dq[3 + k] += r->w_radps[k] * dt;
    }
  }
}

/* Records the twist the cycle publishes (STOP and static: zero motion, see dmn_history_t). */
static void history_record(dmn_ctl_t *ctl, const dmn_tick_t *tk, const dmn_ctl_out_t *out)
{
  if (!out->publish_twist) return;
  dmn_history_t *h = &ctl->hist;
  dmn_twist_rec_t *r = &h->r[h->next];
  memset(r, 0, sizeof *r);
  r->mono_us = tk->mono_us;
  const handeye_twist_t *tw = &out->twist;
  if (tw->mode == HANDEYE_TWIST_T_MODE_DYNAMIC) {
    const double *u = tw->v_mmps, *w = tw->w_radps, *a = tw->a_mm;
    double axw[3] = {a[1] * w[2] - a[2] * w[1], a[2] * w[0] - a[0] * w[2],
                     a[0] * w[1] - a[1] * w[0]};
    for (int k = 0; k < 3; k++) {
      r->v0_mmps[k] = u[k] + axw[k];
      r->w_radps[k] = w[k];
    }
  }
  h->next = (h->next + 1) % DMN_TWIST_HISTORY;
  if (h->n < DMN_TWIST_HISTORY) h->n++;
}

/* The motion the newest frame has not seen when this cycle's twist takes effect: the twists
 * published over [capture - actuation delay, now] into dq. Returns dq, or NULL when the
 * compensation is off (or in static mode, whose frames follow its moves). */
static const double *unseen_motion(const dmn_ctl_t *ctl, int64_t now, double dq[6])
{
  const dmn_config_t *c = &ctl->set.c;
  if (!c->delay_compensation || c->mode == DMN_MODE_STATIC || !ctl->m.feat.valid) return NULL;
  int64_t capture = ctl->m.feat.arrival_mono_us - ctl->m.feat.transit_us;
  dmn_history_motion(&ctl->hist, capture - (int64_t)(c->actuation_delay_ms * 1e3), now, dq);
  return dq;
}

/* The step's skill starts once the tracker applied the step's setpoints (jump steps). Returns
 * true when the skill runs this cycle (false: waiting, a fault entered, or the approach move
 * goes first, next cycle). */
static bool step_start(dmn_ctl_t *ctl, int64_t now)
{
  char why[200];
  const dmn_job_t *j = &ctl->job;
  if (waits_for_setpoints(&j->eff) && !setpoints_applied(ctl)) {
    snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: step '%s': waiting for the "
             "tracker to apply its setpoints", j->id, j->eff.name);
    return false;
  }
  int rc = skill_start(ctl, why, sizeof why);
  if (rc == FT(LOST_FEATURE)) {
    lost_wait(ctl, now, why);
    return false;
  }
  if (rc != 0) {
    enter(ctl, ST(FAULT), (int16_t)rc, "step '%s' cannot start: %s", j->eff.name, why);
    return false;
  }
  ctl->wait.lost_since_mono = 0;
  snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: rep %d/%d step %d/%d '%.40s' (%s) "
           "started", j->id, j->rep + 1, j->task.repeat, j->step + 1, j->task.nsteps,
           j->eff.name, dmn_skill_name(j->eff.skill));
  return !ctl->off.pending;
}

/* The live stability margin on this cycle's sample (dmn_margin.h); false when it went to or
 * below safety.margin_stop and the arm is stopped. */
static bool margin_check(dmn_ctl_t *ctl, int64_t now)
{
  const dmn_config_t *c = &ctl->set.c;
  /* the error changes by the arm's motion alone: not while setpoints move or a new one has
   * not reached the frames yet */
  bool sampling = c->mode == DMN_MODE_DYNAMIC && !ctl->run.ramping &&
                  now >= ctl->run.ramp_end_mono && setpoints_applied(ctl);
  dmn_margin_cycle(&ctl->mg, &ctl->sk, ctl->m.feat.utime, sampling, c->margin_samples,
                   c->margin_window);
  const vs_margin_out_t *o = &ctl->mg.out;
  if (!ctl->mg.valid || o->margin > c->margin_stop) return true;
  enter(ctl, ST(FAULT), FT(UNSTABLE_CALIBRATION), "step '%.40s': stability margin %.2f <= %.2f "
        "(%d samples): the calibration is outside the skill's stability region; camera %d's "
        "model disagrees most (prediction residual %.2f, camera %d %.2f)", ctl->job.eff.name,
        o->margin, c->margin_stop, o->samples, o->camera, o->disagree[o->camera],
        1 - o->camera, o->disagree[1 - o->camera]);
  return false;
}

/* The skill's cycle on the newest features: its twist in v, w. Returns false when there is none
 * this cycle (waiting for the start, a frame or the tracker, or a fault entered). */
static bool step_skill(dmn_ctl_t *ctl, int64_t now, double v[3], double w[3])
{
  const dmn_config_t *c = &ctl->set.c;
  if (!ctl->run.skill_started && !step_start(ctl, now)) return false;
  /* static mode computes the next move only on a frame captured after the last one ended */
  if (c->mode == DMN_MODE_STATIC && ctl->run.settle_utime > 0 &&
      ctl->m.feat.utime <= ctl->run.settle_utime)
    return false;
  if (ctl->run.ramping && now >= ctl->run.ramp_end_mono) {
    ctl->run.ramping = false;
    dmn_skill_reset_integrator(ctl->skill);
  }
  double dq[6];
  dmn_skill_cycle(ctl->skill, &ctl->m.feat, ctl->lim.v_mmps, ctl->lim.w_radps,
                  unseen_motion(ctl, now, dq), c->cond_max, c->sigma_min, &ctl->sk);
  if (ctl->sk.fault == FT(LOST_FEATURE)) {
    lost_wait(ctl, now, ctl->sk.why);
    return false;
  }
  if (ctl->sk.fault != FT(NONE)) {
    enter(ctl, ST(FAULT), ctl->sk.fault, "%s", ctl->sk.why);
    return false;
  }
  if (ctl->wait.lost_since_mono) {
    he_info("request %d: servoing again after %.2f s (%s)", ctl->job.id,
            (double)(now - ctl->wait.lost_since_mono) / 1e6,
            ctl->sk.degraded ? "some rows still missing" : "every row observed");
    ctl->wait.lost_since_mono = 0;
  }
  if (!margin_check(ctl, now)) return false;
  double g = dmn_margin_scale(&ctl->mg, c->margin_slow);
  for (int k = 0; k < 3; k++) {
    v[k] = g * ctl->sk.v_mmps[k];
    w[k] = g * ctl->sk.w_radps[k];
  }
  dmn_secondary_apply(&ctl->sec, ctl->skill, &ctl->m.arm, c->secondary_orientation_gain, v, w);
  bool finite = true;
  for (int k = 0; k < 3; k++)
    finite = finite && isfinite(v[k]) && isfinite(w[k]) && isfinite(ctl->sk.a_mm[k]);
  if (!finite)
    enter(ctl, ST(FAULT), FT(NONFINITE), "non-finite twist from skill %s",
          dmn_skill_name(ctl->job.eff.skill));
  return finite;
}

/* The limited twist as the cycle's command: the dynamic twist tw, or in static mode the next
 * offset move; it is the last commanded twist from now on. */
static void step_command(dmn_ctl_t *ctl, const double v[3], const double w[3],
                         handeye_twist_t *tw)
{
  if (ctl->set.c.mode == DMN_MODE_STATIC) {
    handeye_twist_t *o = &ctl->off.twist;
    memset(o, 0, sizeof *o);
    o->mode = HANDEYE_TWIST_T_MODE_STATIC;
    o->granularity_s = ctl->set.c.granularity_s;
    tw = o;
    ctl->off.pending = true;
  } else {
    tw->mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
  }
  memcpy(tw->v_mmps, v, sizeof tw->v_mmps);
  memcpy(tw->w_radps, w, sizeof tw->w_radps);
  memcpy(tw->a_mm, ctl->sk.a_mm, sizeof tw->a_mm);
  memcpy(ctl->lim.v_mmps, v, sizeof ctl->lim.v_mmps);
  memcpy(ctl->lim.w_radps, w, sizeof ctl->lim.w_radps);
  if (ctl->sk.degraded)
    snprintf(ctl->s.message, sizeof ctl->s.message, "request %d: step '%.40s': servoing on the "
             "rows observed; missing %.150s", ctl->job.id, ctl->job.eff.name, ctl->sk.missing);
}

/* ---- phase: publish --------------------------------------------------------------------- */

/* status_t's named rows (char ** and double **) pointing into the skill's output arrays: n
 * names and rows of 3. */
static void status_rows(char **names, double **rows, const char *const *src_names,
                        const double (*src_rows)[3], int n)
{
  for (int i = 0; i < n; i++) {
    names[i] = (char *)src_names[i];
    rows[i] = (double *)src_rows[i];
  }
}

static void fill_status(dmn_ctl_t *ctl, int64_t now_utime, const handeye_twist_t *tw,
                        handeye_status_t *s)
{
  const dmn_skill_out_t *k = &ctl->sk;
  const dmn_job_t *j = &ctl->job;
  memset(s, 0, sizeof *s);
  s->utime = now_utime;
  s->seq = ctl->pub.status_seq++;
  s->image_utime = ctl->m.feat.valid ? ctl->m.feat.utime : 0;
  s->request_id = j->id;
  s->state = ctl->s.state;
  s->fault = ctl->s.fault;
  bool on = j->id > 0 && j->task.nsteps > 0 && j->step >= 0;
  s->skill = on ? j->eff.skill : RQ(SKILL_NONE);
  s->step = on && j->is_task ? j->step : -1;
  s->nsteps = on && j->is_task ? j->task.nsteps : 0;
  s->step_name = on && j->is_task ? (char *)j->eff.name : "";
  s->nerror = k->nerror;
  s->error = (double *)k->error;
  s->error_norm = k->error_norm;
  s->error_px = k->error_px;
  s->cond_j = k->cond_j;
  s->sigma_min = k->sigma_min;
  s->npoints = k->npoints;
  s->point_names = ctl->pub.point_names;
  s->points_mm = ctl->pub.point_rows;
  status_rows(s->point_names, s->points_mm, k->point_names, k->points_mm, k->npoints);
  s->nlines = k->nlines;
  s->line_names = ctl->pub.line_names;
  s->line_dirs = ctl->pub.line_rows;
  status_rows(s->line_names, s->line_dirs, k->line_names, k->line_dirs, k->nlines);
  memcpy(s->twist_v_mmps, tw->v_mmps, sizeof s->twist_v_mmps);
  memcpy(s->twist_w_radps, tw->w_radps, sizeof s->twist_w_radps);
  s->latency_ms = ctl->m.latency_ms;
  s->compute_us = ctl->m.compute_us;
  s->rejected_features = ctl->m.rejected_features;
  s->rejected_arm = ctl->m.rejected_arm;
  s->rejected_requests = ctl->m.rejected_requests;
  s->missing = active(ctl) ? (char *)k->missing : "";
  s->message = ctl->s.message;
  s->margin = dmn_margin_value(&ctl->mg);   /* the running or the last skill's */
  s->margin_camera = (int8_t)dmn_margin_camera(&ctl->mg);
}

/* The twist of the cycle: an offset move's (phase_offset chose whether to publish), the
 * skill's, or zero: always when nothing runs or a hold is on; while a step waits (setpoints,
 * a lost feature) zero in dynamic mode, nothing in static mode between its moves. */
static void phase_publish(dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out,
                          bool offset_cycle)
{
  handeye_twist_t *tw = &out->twist;
  bool moving = active(ctl) && !ctl->wait.holding;
  if (!moving || offset_cycle) {
    if (!moving) {
      int64_t iu = tw->image_utime;
      memset(tw, 0, sizeof *tw);
      tw->utime = tk->utime;
      tw->image_utime = iu;
      tw->mode = HANDEYE_TWIST_T_MODE_STOP;
      out->publish_twist = true;
      memset(ctl->lim.v_mmps, 0, sizeof ctl->lim.v_mmps);
      memset(ctl->lim.w_radps, 0, sizeof ctl->lim.w_radps);
    }
  } else if (tw->mode == HANDEYE_TWIST_T_MODE_STOP) {
    out->publish_twist = ctl->set.c.mode != DMN_MODE_STATIC;
    memset(ctl->lim.v_mmps, 0, sizeof ctl->lim.v_mmps);
    memset(ctl->lim.w_radps, 0, sizeof ctl->lim.w_radps);
  }
  if (out->publish_twist && !(moving && offset_cycle)) tw->seq = ctl->pub.twist_seq++;
  fill_status(ctl, tk->utime, tw, &out->status);
}

/* Nanosecond monotonic clock for the compute time (he_mono_us is too coarse for it). */
static double mono_ns(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

/* ---- the cycle -------------------------------------------------------------------------- */

/* Read: the cycle's outputs start as a zero twist stamped now, on the newest frame. */
static void phase_read(const dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out)
{
  handeye_twist_t *tw = &out->twist;
  memset(tw, 0, sizeof *tw);
  out->ncmds = 0;
  out->publish_twist = true;
  out->publish_gripper = false;
  tw->utime = tk->utime;
  tw->image_utime = ctl->m.feat.valid ? ctl->m.feat.utime : 0;
  tw->mode = HANDEYE_TWIST_T_MODE_STOP;
}

/* Check: the setpoints (sent, and applied in time), freshness and the other safety triggers,
 * the stale hold. Returns true when the step may run (no fault entered, no hold). */
static bool phase_check(dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out)
{
  char why[256];
  int16_t fault = phase_setpoints(ctl, tk, out, why, sizeof why);
  if (fault == FT(NONE)) fault = check_inputs(ctl, tk, why, sizeof why);
  fault = check_hold(ctl, tk->mono_us, fault, why, sizeof why);
  if (fault != FT(NONE)) {
    enter(ctl, fault == FT(TIMEOUT) ? ST(FAILED) : ST(FAULT), fault, "%s", why);
    return false;
  }
  return !ctl->wait.holding;
}

/* Step, limit: the offset move under way, a move step's end, or the skill's twist clamped and
 * commanded (then the convergence test). Returns true when the offset move owns the cycle. */
static bool phase_step(dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out)
{
  char why[256];
  int16_t fault;
  bool offset = phase_offset(ctl, tk, out, &fault, why, sizeof why);
  if (fault != FT(NONE)) {
    enter(ctl, ST(FAULT), fault, "%s", why);
    return offset;
  }
  if (offset) return true;
  if (is_move(&ctl->job.eff)) {
    step_done(ctl, tk->mono_us);
    return false;
  }
  if (is_grip(&ctl->job.eff)) {   /* zero twist while the fingers move */
    if (dmn_grip_cycle(&ctl->grip, &ctl->m.arm, ctl->sps.sender, tk->utime, &out->gripper,
                       &out->publish_gripper))
      step_done(ctl, tk->mono_us);
    return false;
  }
  double v[3], w[3];
  if (step_skill(ctl, tk->mono_us, v, w)) {
    phase_limit(ctl, v, w);
    step_command(ctl, v, w, &out->twist);
    phase_converge(ctl, tk->mono_us);
  }
  if (ctl->off.pending && active(ctl))   /* static mode: this cycle's move */
    offset = phase_offset(ctl, tk, out, &fault, why, sizeof why);
  return offset;
}

/* The online calibration's step; a refined calibration is used from the next cycle on (the
 * skills' estimates start again from it, as with CMD_SET_CAMERAS). */
void dmn_ctl_between(dmn_ctl_t *ctl)
{
  if (!dmn_online_step(&ctl->online)) return;
  he_camera_cfg_t cam[2];
  char err[160];
  dmn_online_take(&ctl->online, cam);
  if (dmn_skill_set_cameras(ctl->skill, cam, err, sizeof err) != 0) {
    he_warn("online calibration: not used: %s", err);
    return;
  }
  ctl->set.cam[0] = cam[0];
  ctl->set.cam[1] = cam[1];
}

void dmn_ctl_cycle(dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out)
{
  double t0 = mono_ns();
  bool offset_cycle = false;
  phase_read(ctl, tk, out);
  if (active(ctl) && phase_check(ctl, tk, out)) offset_cycle = phase_step(ctl, tk, out);
  ctl->m.compute_us = (mono_ns() - t0) / 1e3;
  phase_publish(ctl, tk, out, offset_cycle);
  history_record(ctl, tk, out);
}

void dmn_ctl_shutdown(dmn_ctl_t *ctl, const dmn_tick_t *tk, dmn_ctl_out_t *out)
{
  enter(ctl, ST(FAULT), FT(SHUTDOWN), "shutting down: zero twist");
  dmn_ctl_cycle(ctl, tk, out);
  out->ncmds = 0;
}

int64_t dmn_ctl_stale_deadline(const dmn_ctl_t *ctl)
{
  if (!active(ctl) || !ctl->m.feat.valid || !needs_features(&ctl->job.eff)) return INT64_MAX;
  return ctl->m.feat.arrival_mono_us - ctl->m.feat.transit_us + feature_bound_us(ctl) + 1;
}
