#include "dmn_ctl.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "he/log.h"
#include "he/time.h"

#define ST(x) HANDEYE_STATUS_T_STATE_##x
#define FT(x) HANDEYE_STATUS_T_FAULT_##x
#define RQ(x) HANDEYE_SKILL_REQUEST_T_##x

static const char *state_names[] = {"IDLE", "RUNNING", "CONVERGED", "DONE", "FAULT", "REJECTED",
                                    "FAILED"};
static const char *fault_names[] = {"NONE", "STALE_FEATURES", "LOST_FEATURE", "STALE_ARM",
                                    "SINGULAR", "ILL_CONDITIONED", "NONFINITE", "SHUTDOWN",
                                    "BAD_REQUEST", "TIMEOUT", "WORKSPACE", "LINE_SIGN"};

const char *dmn_state_name(int8_t s)
{
  return s >= 0 && (size_t)s < sizeof state_names / sizeof *state_names ? state_names[s] : "?";
}

const char *dmn_fault_name(int16_t f)
{
  return f >= 0 && (size_t)f < sizeof fault_names / sizeof *fault_names ? fault_names[f] : "?";
}

int dmn_ctl_init(dmn_ctl_t *ctl, const dmn_settings_t *set, char *why, size_t whylen)
{
  memset(ctl, 0, sizeof *ctl);
  ctl->set = *set;
  ctl->skill = dmn_skill_create(set->cam, set->c.k3, set->c.k4, set->c.z_max, why, whylen);
  if (!ctl->skill) return -1;
  ctl->state = ST(IDLE);
  ctl->step = -1;
  snprintf(ctl->message, sizeof ctl->message, "idle");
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
  dmn_features_store(&ctl->feat, m, now_mono_us, now_utime);
}

void dmn_ctl_on_arm(dmn_ctl_t *ctl, const handeye_arm_state_t *m, int64_t now_mono_us)
{
  dmn_arm_store(&ctl->arm, m, now_mono_us);
}

void dmn_ctl_set_latency(dmn_ctl_t *ctl, double latency_ms) { ctl->latency_ms = latency_ms; }

__attribute__((format(printf, 4, 5))) static void enter(dmn_ctl_t *ctl, int8_t state,
                                                        int16_t fault, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(ctl->message, sizeof ctl->message, fmt, ap);
  va_end(ap);
  bool changed = state != ctl->state || fault != ctl->fault;
  ctl->state = state;
  ctl->fault = fault;
  ctl->holding = false;
  if (fault != FT(NONE)) ctl->faults++;
  if (changed) {
    if (fault != FT(NONE))
      he_warn("%s %s: %s", dmn_state_name(state), dmn_fault_name(fault), ctl->message);
    else
      he_info("%s: %s", dmn_state_name(state), ctl->message);
  }
  if (state != ST(RUNNING) && state != ST(CONVERGED)) {
    ctl->static_waiting = false;
    memset(ctl->v_mmps, 0, sizeof ctl->v_mmps);
    memset(ctl->w_radps, 0, sizeof ctl->w_radps);
  }
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static double period_s(const dmn_ctl_t *ctl) { return 1.0 / ctl->set.c.rate_hz; }

static int64_t feature_bound_us(const dmn_ctl_t *ctl)
{
  return (int64_t)(ctl->set.c.feature_stale_frames * 1e6 / ctl->set.c.feature_rate_hz);
}

/* The features' age at the cycle's scheduled time: the daemon's own lateness (late_us) is
 * credited, at most one bound (dmn_ctl.h). */
static int64_t feature_age_us(const dmn_ctl_t *ctl, int64_t now)
{
  int64_t age = dmn_features_age_us(&ctl->feat, now);
  int64_t late = ctl->late_us > 0 ? ctl->late_us : 0, bound = feature_bound_us(ctl);
  if (age != INT64_MAX) age -= late < bound ? late : bound;
  return age;
}

/* The step with the daemon's defaults filled in. */
static void effective_step(const dmn_ctl_t *ctl, const dmn_step_t *st, dmn_step_t *eff)
{
  const dmn_config_t *c = &ctl->set.c;
  *eff = *st;
  if (eff->k1 <= 0) eff->k1 = c->k1;
  if (eff->tolerance_px <= 0) eff->tolerance_px = c->tolerance_px;
  if (eff->dwell_s < 0) eff->dwell_s = c->dwell_s;
  if (eff->timeout_s <= 0) eff->timeout_s = c->timeout_s;
}

static dmn_sp_state_t *sp_find(dmn_ctl_t *ctl, const char *name, bool create)
{
  for (int i = 0; i < ctl->nsp; i++)
    if (!strcmp(ctl->sp[i].name, name)) return &ctl->sp[i];
  if (!create || ctl->nsp == DMN_MAX_SETPOINT_NAMES) return NULL;
  dmn_sp_state_t *s = &ctl->sp[ctl->nsp++];
  memset(s, 0, sizeof *s);
  snprintf(s->name, sizeof s->name, "%s", name);
  return s;
}

/* Checks a step against the current inputs and starts it. Returns 0, or a FAULT_* code with
 * the reason in why. */
static int step_begin(dmn_ctl_t *ctl, const dmn_step_t *st, int64_t now, char *why,
                      size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  dmn_step_t eff;
  effective_step(ctl, st, &eff);
  if (eff.k1 > c->request_max_k1) {
    snprintf(why, whylen, "k1 %g is above the limit %g", eff.k1, c->request_max_k1);
    return FT(BAD_REQUEST);
  }
  if (eff.k2 > c->request_max_k2) {
    snprintf(why, whylen, "k2 %g is above the limit %g", eff.k2, c->request_max_k2);
    return FT(BAD_REQUEST);
  }
  if (eff.approach && eff.skill != RQ(SKILL_POSE)) {
    snprintf(why, whylen, "approach is only for the pose skill");
    return FT(BAD_REQUEST);
  }
  unsigned need = dmn_skill_roles(eff.skill);
  if (!need) {
    snprintf(why, whylen, "unknown skill %d", eff.skill);
    return FT(BAD_REQUEST);
  }
  for (int r = 0; r < DMN_NROLES; r++) {
    if (!(need & (1u << r))) continue;
    if (!eff.role[r][0]) {
      snprintf(why, whylen, "skill %s needs a feature for role %s", dmn_skill_name(eff.skill),
               dmn_role_name((dmn_role_t)r));
      return FT(BAD_REQUEST);
    }
  }
  if (feature_age_us(ctl, now) > feature_bound_us(ctl)) {
    snprintf(why, whylen, ctl->feat.valid ? "features are stale (%.0f ms old)"
                                          : "no features received yet",
             (double)feature_age_us(ctl, now) / 1e3);
    return FT(STALE_FEATURES);
  }
  for (int r = 0; r < DMN_NROLES; r++) {
    if (!(need & (1u << r))) continue;
    char names[2][DMN_NAME_MAX];
    dmn_role_split(eff.role[r], names[0], names[1]);
    if (strchr(eff.role[r], '@') && !dmn_role_is_line((dmn_role_t)r)) {
      snprintf(why, whylen, "role %s: LINE@POINT is for the line roles L and M only",
               dmn_role_name((dmn_role_t)r));
      return FT(BAD_REQUEST);
    }
    for (int k = 0; k < 2; k++) {
      if (!names[k][0]) continue;
      const dmn_feature_t *f = dmn_features_find(&ctl->feat, names[k]);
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
      if (!dmn_feature_usable(f)) {
        snprintf(why, whylen, "feature '%s' for role %s is lost", names[k],
                 dmn_role_name((dmn_role_t)r));
        return FT(LOST_FEATURE);
      }
    }
  }
  for (int i = 0; i < eff.nsetpoints; i++) {
    dmn_sp_state_t *s = sp_find(ctl, eff.setpoint[i].name, true);
    if (!s) {
      snprintf(why, whylen, "more than %d setpoint features", DMN_MAX_SETPOINT_NAMES);
      return FT(BAD_REQUEST);
    }
  }
  if (c->require_arm && dmn_arm_age_us(&ctl->arm, now) > (int64_t)(c->arm_stale_ms * 1e3)) {
    snprintf(why, whylen, ctl->arm.valid ? "arm state is stale" : "no arm state received yet");
    return FT(STALE_ARM);
  }
  double dt = c->mode == DMN_MODE_STATIC ? c->granularity_s : period_s(ctl);
  int rc = dmn_skill_start(ctl->skill, &eff, &ctl->feat, eff.k1, eff.k2, eff.kd, dt,
                           c->cond_max, c->sigma_min, why, whylen);
  if (rc != 0) return rc;

  /* setpoint changes: ramp from the value in force (a jump the first time) */
  bool ramp = eff.ramp_s > 0;
  for (int i = 0; i < eff.nsetpoints; i++) {
    dmn_sp_state_t *s = sp_find(ctl, eff.setpoint[i].name, false);
    s->from_d1 = s->known ? s->d1 : eff.setpoint[i].d1;
    s->from_d2 = s->known ? s->d2 : eff.setpoint[i].d2;
    s->to_d1 = eff.setpoint[i].d1;
    s->to_d2 = eff.setpoint[i].d2;
    s->known = true;
    s->resend = 3;
  }
  ctl->approach_pending = false;
  if (eff.approach) {
    double t[3], r[3], a[3];
    rc = dmn_skill_approach(ctl->skill, &ctl->feat, t, r, a, why, whylen);
    if (rc != 0) return rc;
    /* the offset move as one static twist, slow enough for both speed limits */
    double g = fmax(1.0, fmax(norm3(t) / c->v_max_mmps, norm3(r) / c->w_max_radps));
    if (g > 10.0) {   /* twist_t validation: a static move lasts at most 10 s */
      snprintf(why, whylen, "approach move of %.0f mm and %.0f deg would take %.1f s (> 10 s at "
               "the speed limits)", norm3(t), norm3(r) * 180 / M_PI, g);
      return FT(BAD_REQUEST);
    }
    for (int k = 0; k < 3; k++) {
      ctl->approach_v[k] = t[k] / g;
      ctl->approach_w[k] = r[k] / g;
      ctl->approach_a[k] = a[k];
    }
    ctl->approach_g = g;
    ctl->approach_pending = true;
  }
  ctl->eff = eff;
  ctl->step_start_mono = now;
  ctl->within_since_mono = 0;
  ctl->ramp_start_mono = now;
  ctl->ramp_end_mono = now + (ramp ? (int64_t)(eff.ramp_s * 1e6) : 0);
  ctl->ramping = ramp;
  ctl->settle_utime =
      eff.nsetpoints > 0 ? (ctl->clock_utime ? ctl->clock_utime : he_utime_now()) : 0;
  ctl->static_waiting = false;
  return 0;
}

/* Starts ctl->task from step 0. Returns 0 or -1 (state REJECTED). */
static int task_start(dmn_ctl_t *ctl, int32_t id, int64_t now)
{
  char why[200];
  ctl->request_id = id;
  ctl->rep = 0;
  ctl->step = 0;
  int rc = step_begin(ctl, &ctl->task.step[0], now, why, sizeof why);
  if (rc != 0) {
    ctl->rejected_requests++;
    enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: %s", id, why);
    return -1;
  }
  if (ctl->is_task)
    enter(ctl, ST(RUNNING), FT(NONE), "request %d: task '%s' step 1/%d '%s' (%s)", id,
          ctl->task.name, ctl->task.nsteps, ctl->eff.name, dmn_skill_name(ctl->eff.skill));
  else
    enter(ctl, ST(RUNNING), FT(NONE), "request %d: skill %s", id, dmn_skill_name(ctl->eff.skill));
  return 0;
}

int dmn_ctl_on_request(dmn_ctl_t *ctl, const handeye_skill_request_t *m, int64_t now_mono_us)
{
  char err[320];
  if (m->id <= 0) {
    ctl->rejected_requests++;
    enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request refused: id %d is not > 0", m->id);
    return -1;
  }
  switch (m->command) {
  case RQ(CMD_STOP):
    ctl->request_id = m->id;
    enter(ctl, ST(IDLE), FT(NONE), "stopped by request %d", m->id);
    return 0;
  case RQ(CMD_CLEAR):
    if (ctl->state == ST(FAULT) || ctl->state == ST(FAILED) || ctl->state == ST(REJECTED) ||
        ctl->state == ST(DONE)) {
      ctl->request_id = m->id;
      enter(ctl, ST(IDLE), FT(NONE), "cleared by request %d", m->id);
    }
    return 0;
  case RQ(CMD_SKILL): {
    dmn_step_t *st = &ctl->task.step[0];
    memset(&ctl->task, 0, sizeof ctl->task);
    ctl->task.repeat = 1;
    ctl->task.nsteps = 1;
    snprintf(ctl->task.name, sizeof ctl->task.name, "skill");
    st->skill = m->skill;
    const char *names[DMN_NROLES] = {m->p, m->s, m->t, m->l, m->m, m->x};
    for (int r = 0; r < DMN_NROLES; r++) {
      const char *nm = names[r] ? names[r] : "";
      if (strlen(nm) >= DMN_NAME_MAX) {
        ctl->rejected_requests++;
        enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: name for role %s longer "
              "than %d chars", m->id, dmn_role_name((dmn_role_t)r), DMN_NAME_MAX - 1);
        return -1;
      }
      snprintf(st->role[r], DMN_NAME_MAX, "%s", nm);
    }
    if (!(m->k1 >= 0 && m->k2 >= 0 && m->kd >= 0 && m->tolerance_px >= 0 && m->dwell_s >= 0 &&
          m->timeout_s >= 0)) {
      ctl->rejected_requests++;
      enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: negative or non-finite "
            "gain, tolerance, dwell or timeout", m->id);
      return -1;
    }
    st->k1 = m->k1;
    st->k2 = m->k2;
    st->kd = m->kd;
    st->tolerance_px = m->tolerance_px;
    st->dwell_s = m->dwell_s > 0 ? m->dwell_s : -1.0;
    st->timeout_s = m->timeout_s;
    st->approach = m->approach;
    ctl->is_task = false;
    return task_start(ctl, m->id, now_mono_us);
  }
  case RQ(CMD_TASK):
    if (dmn_task_parse(&ctl->task, m->task_text, "task", err, sizeof err) != 0) {
      ctl->rejected_requests++;
      enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: %s", m->id, err);
      return -1;
    }
    ctl->is_task = true;
    return task_start(ctl, m->id, now_mono_us);
  default:
    ctl->rejected_requests++;
    enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "request %d refused: unknown command %d", m->id,
          m->command);
    return -1;
  }
}

void dmn_ctl_refuse(dmn_ctl_t *ctl, const char *why)
{
  ctl->rejected_requests++;
  enter(ctl, ST(REJECTED), FT(BAD_REQUEST), "malformed request refused: %s", why);
}

static void zero_twist(handeye_twist_t *tw)
{
  tw->mode = HANDEYE_TWIST_T_MODE_STOP;
  memset(tw->v_mmps, 0, sizeof tw->v_mmps);
  memset(tw->w_radps, 0, sizeof tw->w_radps);
  tw->granularity_s = 0;
}


/* Clamps the magnitude of v to vmax and its change from prev to dmax. */
static void clamp3(double v[3], const double prev[3], double vmax, double dmax)
{
  double n = norm3(v);
  if (n > vmax) for (int k = 0; k < 3; k++) v[k] *= vmax / n;
  if (dmax > 0) {
    double d[3] = {v[0] - prev[0], v[1] - prev[1], v[2] - prev[2]};
    double nd = norm3(d);
    if (nd > dmax) for (int k = 0; k < 3; k++) v[k] = prev[k] + d[k] * dmax / nd;
  }
}

static void fill_status(dmn_ctl_t *ctl, int64_t now_utime, const handeye_twist_t *tw,
                        handeye_status_t *s)
{
  const dmn_skill_out_t *k = &ctl->sk;
  memset(s, 0, sizeof *s);
  s->utime = now_utime;
  s->seq = ctl->status_seq++;
  s->image_utime = ctl->feat.valid ? ctl->feat.utime : 0;
  s->request_id = ctl->request_id;
  s->state = ctl->state;
  s->fault = ctl->fault;
  bool active = ctl->request_id > 0 && ctl->task.nsteps > 0 && ctl->step >= 0;
  s->skill = active ? ctl->eff.skill : RQ(SKILL_NONE);
  s->step = active && ctl->is_task ? ctl->step : -1;
  s->nsteps = active && ctl->is_task ? ctl->task.nsteps : 0;
  s->step_name = active && ctl->is_task ? ctl->eff.name : "";
  s->nerror = k->nerror;
  s->error = (double *)k->error;
  s->error_norm = k->error_norm;
  s->error_px = k->error_px;
  s->cond_j = k->cond_j;
  s->sigma_min = k->sigma_min;
  s->npoints = k->npoints;
  for (int i = 0; i < k->npoints; i++) {
    ctl->point_names[i] = (char *)k->point_names[i];
    ctl->point_rows[i] = (double *)k->points_mm[i];
  }
  s->point_names = ctl->point_names;
  s->points_mm = ctl->point_rows;
  s->nlines = k->nlines;
  for (int i = 0; i < k->nlines; i++) {
    ctl->line_names[i] = (char *)k->line_names[i];
    ctl->line_rows[i] = (double *)k->line_dirs[i];
  }
  s->line_names = ctl->line_names;
  s->line_dirs = ctl->line_rows;
  memcpy(s->twist_v_mmps, tw->v_mmps, sizeof s->twist_v_mmps);
  memcpy(s->twist_w_radps, tw->w_radps, sizeof s->twist_w_radps);
  s->latency_ms = ctl->latency_ms;
  s->compute_us = ctl->compute_us;
  s->rejected_features = ctl->rejected_features;
  s->rejected_arm = ctl->rejected_arm;
  s->rejected_requests = ctl->rejected_requests;
  s->message = ctl->message;
}

/* Setpoint commands for this cycle: the ramp's current value, then the final value a few
 * times (UDP may drop one). */
static void setpoint_cmds(dmn_ctl_t *ctl, int64_t now, int64_t now_utime, dmn_ctl_out_t *out)
{
  for (int i = 0; i < ctl->eff.nsetpoints && out->ncmds < DMN_STEP_MAX_SETPOINTS; i++) {
    dmn_sp_state_t *s = sp_find(ctl, ctl->eff.setpoint[i].name, false);
    if (!s) continue;
    double f = 1.0;
    if (now < ctl->ramp_end_mono)
      f = (double)(now - ctl->ramp_start_mono) / (double)(ctl->ramp_end_mono - ctl->ramp_start_mono);
    else if (s->resend <= 0)
      continue;
    else
      s->resend--;
    s->d1 = s->from_d1 + f * (s->to_d1 - s->from_d1);
    s->d2 = s->from_d2 + f * (s->to_d2 - s->from_d2);
    handeye_tracker_command_t *c = &out->cmd[out->ncmds++];
    memset(c, 0, sizeof *c);
    c->utime = now_utime;
    c->id = ++ctl->cmd_id;
    c->command = HANDEYE_TRACKER_COMMAND_T_CMD_SET_SETPOINT;
    c->name = s->name;
    c->camera = -1;
    c->d1 = s->d1;
    c->d2 = s->d2;
    ctl->settle_utime = now_utime;
  }
}

static bool outside_workspace(const dmn_ctl_t *ctl)
{
  if (!ctl->arm.valid) return false;
  for (int k = 0; k < 3; k++)
    if (ctl->arm.tool_p_mm[k] < ctl->set.c.workspace_min_mm[k] ||
        ctl->arm.tool_p_mm[k] > ctl->set.c.workspace_max_mm[k])
      return true;
  return false;
}

/* Safety triggers checked before the skill runs. Returns FAULT_* or NONE with why. */
static int16_t check_inputs(dmn_ctl_t *ctl, int64_t now, char *why, size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  int64_t late = ctl->late_us > 0 ? ctl->late_us : 0;
  int64_t age = feature_age_us(ctl, now);
  if (age > feature_bound_us(ctl)) {
    snprintf(why, whylen, "features are %.0f ms old (bound %d frames = %.0f ms)", age / 1e3,
             c->feature_stale_frames, feature_bound_us(ctl) / 1e3);
    return FT(STALE_FEATURES);
  }
  unsigned need = dmn_skill_roles(ctl->eff.skill);
  for (int r = 0; r < DMN_NROLES; r++) {
    if (!(need & (1u << r))) continue;
    char names[2][DMN_NAME_MAX];
    dmn_role_split(ctl->eff.role[r], names[0], names[1]);
    for (int k = 0; k < 2; k++) {
      if (!names[k][0]) continue;
      const dmn_feature_t *f = dmn_features_find(&ctl->feat, names[k]);
      if (!dmn_feature_usable(f)) {
        snprintf(why, whylen, "feature '%s' (role %s) is %s", names[k],
                 dmn_role_name((dmn_role_t)r), f ? "lost" : "missing from the frame");
        return FT(LOST_FEATURE);
      }
    }
  }
  if (c->require_arm) {
    int64_t aage = dmn_arm_age_us(&ctl->arm, now);
    int64_t abound = (int64_t)(c->arm_stale_ms * 1e3);
    if (aage != INT64_MAX) aage -= late < abound ? late : abound;
    if (aage > abound) {
      snprintf(why, whylen, "arm state is %.0f ms old (bound %.0f ms)",
               aage == INT64_MAX ? INFINITY : aage / 1e3, c->arm_stale_ms);
      return FT(STALE_ARM);
    }
  }
  if (outside_workspace(ctl)) {
    snprintf(why, whylen, "tool at (%.1f, %.1f, %.1f) mm is outside the workspace",
             ctl->arm.tool_p_mm[0], ctl->arm.tool_p_mm[1], ctl->arm.tool_p_mm[2]);
    return FT(WORKSPACE);
  }
  if ((double)(now - ctl->step_start_mono) > ctl->eff.timeout_s * 1e6) {
    snprintf(why, whylen, "step did not converge within %.1f s (error %.2f px, tolerance "
             "%.2f px)", ctl->eff.timeout_s, ctl->sk.error_px, ctl->eff.tolerance_px);
    return FT(TIMEOUT);
  }
  return FT(NONE);
}

/* safety.stale_hold_ms: a stale input (features or arm) starts a hold instead of a fault:
 * NONE is returned while it lasts (the cycle commands zero: ctl->holding), the stale fault once
 * it ran out (why says so). Any other fault, or none, ends a hold; none resumes the skill. */
static int16_t stale_hold(dmn_ctl_t *ctl, int64_t now, int16_t fault, char *why, size_t whylen)
{
  const dmn_config_t *c = &ctl->set.c;
  bool stale = fault == FT(STALE_FEATURES) || fault == FT(STALE_ARM);
  if (stale && c->stale_hold_ms > 0) {
    int64_t hold_us = (int64_t)(c->stale_hold_ms * 1e3);
    if (!ctl->holding) {
      ctl->holding = true;
      ctl->hold_since_mono = now;
      ctl->hold_fault = fault;
      ctl->holds++;
      ctl->static_waiting = false;
      he_warn("HOLD %s: %s; zero twist, FAULT after %.0f ms without fresh inputs",
              dmn_fault_name(fault), why, c->stale_hold_ms);
    }
    if (now - ctl->hold_since_mono > hold_us) {
      size_t n = strlen(why);
      snprintf(why + n, whylen - n, " (no fresh inputs within the %.0f ms hold)",
               c->stale_hold_ms);
      return fault;
    }
    snprintf(ctl->message, sizeof ctl->message, "request %d: holding (zero twist): %.150s; "
             "FAULT in %.0f ms without fresh inputs", ctl->request_id, why,
             (double)(hold_us - (now - ctl->hold_since_mono)) / 1e3);
    return FT(NONE);
  }
  if (ctl->holding) {
    ctl->holding = false;
    ctl->within_since_mono = 0;
    if (fault == FT(NONE)) {
      double held_ms = (double)(now - ctl->hold_since_mono) / 1e3;
      he_info("request %d: fresh inputs after a %.0f ms hold (%s): resumed", ctl->request_id,
              held_ms, dmn_fault_name(ctl->hold_fault));
      snprintf(ctl->message, sizeof ctl->message, "request %d: resumed after a %.0f ms hold "
               "(%s)", ctl->request_id, held_ms, dmn_fault_name(ctl->hold_fault));
    }
  }
  return fault;
}

/* A step converged: next step, next repetition, or done. */
static void step_done(dmn_ctl_t *ctl, int64_t now)
{
  if (!ctl->is_task) {
    if (ctl->state != ST(CONVERGED))
      enter(ctl, ST(CONVERGED), FT(NONE), "request %d: converged, error %.3f px (stereo "
            "residual %.3f px)", ctl->request_id, ctl->sk.error_px, ctl->sk.residual_px);
    return;
  }
  he_info("task '%s' rep %d/%d step %d/%d '%s' converged (error %.3f px, stereo residual "
          "%.3f px)", ctl->task.name, ctl->rep + 1, ctl->task.repeat, ctl->step + 1,
          ctl->task.nsteps, ctl->eff.name, ctl->sk.error_px, ctl->sk.residual_px);
  int next = ctl->step + 1;
  if (next == ctl->task.nsteps) {
    next = 0;
    if (++ctl->rep == ctl->task.repeat) {
      enter(ctl, ST(DONE), FT(NONE), "request %d: task '%s' done (%d step%s x %d)",
            ctl->request_id, ctl->task.name, ctl->task.nsteps, ctl->task.nsteps == 1 ? "" : "s",
            ctl->task.repeat);
      return;
    }
  }
  char why[200];
  double done_px = ctl->sk.error_px, done_s = (double)(now - ctl->step_start_mono) / 1e6;
  ctl->step = next;
  int rc = step_begin(ctl, &ctl->task.step[next], now, why, sizeof why);
  if (rc != 0) {
    enter(ctl, ST(FAULT), (int16_t)rc, "task '%s' step %d '%s': %s", ctl->task.name, next + 1,
          ctl->task.step[next].name, why);
    return;
  }
  snprintf(ctl->message, sizeof ctl->message, "task '%s' rep %d/%d step %d/%d '%s' (%s); "
           "previous step done: %.2f px in %.1f s", ctl->task.name, ctl->rep + 1,
           ctl->task.repeat, next + 1, ctl->task.nsteps, ctl->eff.name,
           dmn_skill_name(ctl->eff.skill), done_px, done_s);
}

/* Nanosecond monotonic clock for the compute time (he_mono_us is too coarse for it). */
static double mono_ns(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

void dmn_ctl_cycle(dmn_ctl_t *ctl, int64_t now, int64_t now_utime, dmn_ctl_out_t *out)
{
  const dmn_config_t *c = &ctl->set.c;
  double t0 = mono_ns();
  handeye_twist_t *tw = &out->twist;
  memset(tw, 0, sizeof *tw);
  out->ncmds = 0;
  out->publish_twist = true;
  tw->utime = now_utime;
  tw->image_utime = ctl->feat.valid ? ctl->feat.utime : 0;
  zero_twist(tw);
  ctl->last_cycle_mono = now;

  if (ctl->state == ST(RUNNING) || ctl->state == ST(CONVERGED)) {
    char why[200];
    setpoint_cmds(ctl, now, now_utime, out);
    int16_t fault = check_inputs(ctl, now, why, sizeof why);
    fault = stale_hold(ctl, now, fault, why, sizeof why);
    if (fault == FT(TIMEOUT)) {
      enter(ctl, ST(FAILED), fault, "%s", why);
    } else if (fault != FT(NONE)) {
      enter(ctl, ST(FAULT), fault, "%s", why);
    } else if (ctl->static_waiting) {
      /* static mode: the offset move must finish before the next one is computed */
      if (ctl->arm.move_done && ctl->arm.last_twist_utime >= ctl->static_sent_utime &&
          ctl->arm.utime > ctl->static_sent_utime) {
        ctl->static_waiting = false;
        if (ctl->settle_utime < ctl->arm.utime) ctl->settle_utime = ctl->arm.utime;
      } else if (now > ctl->static_deadline_mono) {
        enter(ctl, ST(FAULT), FT(STALE_ARM), "offset move not done in time (static_wait_s %.1f s "
              "after its duration)", c->static_wait_s);
      }
      out->publish_twist = ctl->static_waiting ? false : true;
    }
    bool run = (ctl->state == ST(RUNNING) || ctl->state == ST(CONVERGED)) &&
               !ctl->static_waiting && !ctl->holding;
    if (run && ctl->approach_pending) {
      /* Appendix B: the open-loop move first, then the closed loop from near the goal */
      ctl->approach_pending = false;
      tw->mode = HANDEYE_TWIST_T_MODE_STATIC;
      tw->granularity_s = ctl->approach_g;
      memcpy(tw->v_mmps, ctl->approach_v, sizeof tw->v_mmps);
      memcpy(tw->w_radps, ctl->approach_w, sizeof tw->w_radps);
      memcpy(tw->a_mm, ctl->approach_a, sizeof tw->a_mm);
      ctl->static_waiting = true;
      ctl->static_sent_utime = now_utime;
      ctl->static_deadline_mono = now + (int64_t)((ctl->approach_g + c->static_wait_s) * 1e6);
      run = false;
      he_info("request %d: open-loop approach move (%.1f mm, %.2f deg) over %.2f s",
              ctl->request_id, norm3(ctl->approach_v) * ctl->approach_g,
              norm3(ctl->approach_w) * ctl->approach_g * 180 / M_PI, ctl->approach_g);
    }
    /* static mode computes the next move only on a frame captured after the last one ended */
    if (run && c->mode == DMN_MODE_STATIC && ctl->feat.utime <= ctl->settle_utime &&
        ctl->settle_utime > 0 && now >= ctl->ramp_end_mono) {
      run = false;
      out->publish_twist = false;
    }
    if (run && ctl->ramping && now >= ctl->ramp_end_mono) {
      ctl->ramping = false;
      dmn_skill_reset_integrator(ctl->skill);
    }
    if (run) {
      dmn_skill_cycle(ctl->skill, &ctl->feat, ctl->v_mmps, ctl->w_radps, c->cond_max, c->sigma_min,
                      &ctl->sk);
      if (ctl->sk.fault != FT(NONE)) {
        enter(ctl, ST(FAULT), ctl->sk.fault, "%s", ctl->sk.why);
      } else {
        double v[3], w[3];
        memcpy(v, ctl->sk.v_mmps, sizeof v);
        memcpy(w, ctl->sk.w_radps, sizeof w);
        bool finite = true;
        for (int k = 0; k < 3; k++)
          finite = finite && isfinite(v[k]) && isfinite(w[k]) && isfinite(ctl->sk.a_mm[k]);
        if (!finite) {
          enter(ctl, ST(FAULT), FT(NONFINITE), "non-finite twist from skill %s",
                dmn_skill_name(ctl->eff.skill));
        } else {
          if (c->mode == DMN_MODE_STATIC) {
            static const double zero[3];
            clamp3(v, zero, c->v_max_mmps, 0);
            clamp3(w, zero, c->w_max_radps, 0);
            tw->mode = HANDEYE_TWIST_T_MODE_STATIC;
            tw->granularity_s = c->granularity_s;
            ctl->static_waiting = true;
            ctl->static_sent_utime = now_utime;
            ctl->static_deadline_mono = now + (int64_t)((c->granularity_s + c->static_wait_s) * 1e6);
          } else {
            double dt = period_s(ctl);
            clamp3(v, ctl->v_mmps, c->v_max_mmps, c->a_max_mmps2 * dt);
            clamp3(w, ctl->w_radps, c->w_max_radps, c->alpha_max_radps2 * dt);
            tw->mode = HANDEYE_TWIST_T_MODE_DYNAMIC;
          }
          memcpy(tw->v_mmps, v, sizeof v);
          memcpy(tw->w_radps, w, sizeof w);
          memcpy(tw->a_mm, ctl->sk.a_mm, sizeof tw->a_mm);
          memcpy(ctl->v_mmps, v, sizeof v);
          memcpy(ctl->w_radps, w, sizeof w);
          /* convergence counts only on frames taken after the setpoints stopped moving */
          bool settled = now >= ctl->ramp_end_mono && ctl->feat.utime > ctl->settle_utime;
          if (settled && ctl->sk.error_px <= ctl->eff.tolerance_px) {
            if (!ctl->within_since_mono) ctl->within_since_mono = now;
            if ((double)(now - ctl->within_since_mono) >= ctl->eff.dwell_s * 1e6)
              step_done(ctl, now);
          } else {
            ctl->within_since_mono = 0;
            if (ctl->state == ST(CONVERGED))
              enter(ctl, ST(RUNNING), FT(NONE), "request %d: error %.3f px left the tolerance",
                    ctl->request_id, ctl->sk.error_px);
          }
        }
      }
    }
  }
  if ((ctl->state != ST(RUNNING) && ctl->state != ST(CONVERGED)) || ctl->holding) {
    zero_twist(tw);
    out->publish_twist = true;
    memset(ctl->v_mmps, 0, sizeof ctl->v_mmps);
    memset(ctl->w_radps, 0, sizeof ctl->w_radps);
  }
  if (out->publish_twist) tw->seq = ctl->twist_seq++;
  ctl->compute_us = (mono_ns() - t0) / 1e3;
  fill_status(ctl, now_utime, tw, &out->status);
}

void dmn_ctl_shutdown(dmn_ctl_t *ctl, int64_t now_mono_us, int64_t now_utime,
                      dmn_ctl_out_t *out)
{
  enter(ctl, ST(FAULT), FT(SHUTDOWN), "shutting down: zero twist");
  dmn_ctl_cycle(ctl, now_mono_us, now_utime, out);
  out->ncmds = 0;
}

int64_t dmn_ctl_stale_deadline(const dmn_ctl_t *ctl)
{
  if ((ctl->state != ST(RUNNING) && ctl->state != ST(CONVERGED)) || !ctl->feat.valid)
    return INT64_MAX;
  return ctl->feat.arrival_mono_us - ctl->feat.transit_us + feature_bound_us(ctl) + 1;
}
