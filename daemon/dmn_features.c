#include "dmn_features.h"

#include <stdio.h>
#include <string.h>

void dmn_features_store(dmn_features_t *fs, const handeye_features_t *m, int64_t now_mono_us,
                        int64_t now_utime)
{
  int n = m->nfeatures < 0 ? 0 : m->nfeatures;
  if (n > DMN_MAX_FEATURES) n = DMN_MAX_FEATURES;
  fs->valid = true;
  fs->utime = m->utime;
  fs->seq = m->seq;
  fs->arrival_mono_us = now_mono_us;
  fs->transit_us = now_utime > m->utime ? now_utime - m->utime : 0;
  fs->received++;
  fs->n = n;
  for (int i = 0; i < n; i++) {
    const handeye_feature_t *s = &m->features[i];
    dmn_feature_t *d = &fs->f[i];
    snprintf(d->name, sizeof d->name, "%s", s->name ? s->name : "");
    d->kind = s->kind;
    for (int c = 0; c < 2; c++) {
      d->status[c] = s->status[c];
      d->u_px[c] = s->u_px[c];
      d->v_px[c] = s->v_px[c];
      d->nx[c] = s->nx[c];
      d->ny[c] = s->ny[c];
      d->d_px[c] = s->d_px[c];
      d->sigma_px[c] = s->sigma_px[c];
    }
    snprintf(d->cmd_sender, sizeof d->cmd_sender, "%s", s->cmd_sender ? s->cmd_sender : "");
    d->cmd_seq = s->cmd_seq;
  }
}

const dmn_feature_t *dmn_features_find(const dmn_features_t *fs, const char *name)
{
  if (!fs->valid) return NULL;
  for (int i = 0; i < fs->n; i++)
    if (!strcmp(fs->f[i].name, name)) return &fs->f[i];
  return NULL;
}

int64_t dmn_features_age_us(const dmn_features_t *fs, int64_t now_mono_us)
{
  if (!fs->valid) return INT64_MAX;
  return now_mono_us - fs->arrival_mono_us + fs->transit_us;
}

bool dmn_feature_usable(const dmn_feature_t *f)
{
  return f && f->status[0] != HANDEYE_FEATURE_T_STATUS_LOST &&
         f->status[1] != HANDEYE_FEATURE_T_STATUS_LOST;
}

bool dmn_feature_seen(const dmn_feature_t *f, int cam)
{
  return f && f->status[cam] != HANDEYE_FEATURE_T_STATUS_LOST;
}

bool dmn_feature_applied(const dmn_feature_t *f, const char *sender, int64_t seq)
{
  return f && !strcmp(f->cmd_sender, sender) && f->cmd_seq >= seq;
}

void dmn_arm_store(dmn_arm_t *arm, const handeye_arm_state_t *m, int64_t now_mono_us)
{
  if (arm->valid && m->seq < arm->seq) {
    arm->restarts++;
    arm->restart_prev_seq = arm->seq;
  }
  arm->seq = m->seq;
  arm->valid = true;
  arm->arrival_mono_us = now_mono_us;
  arm->utime = m->utime;
  arm->received++;
  memcpy(arm->tool_p_mm, m->tool_p_mm, sizeof arm->tool_p_mm);
  memcpy(arm->tool_q, m->tool_q, sizeof arm->tool_q);
  arm->state = m->state;
  arm->move_done = m->move_done;
  arm->last_twist_utime = m->last_twist_utime;
  arm->gripper_present = m->gripper_present;
  arm->gripper_width_mm = m->gripper_width_mm;
  arm->gripper_close_cmd = m->gripper_close_cmd;
  arm->gripper_closed = m->gripper_closed;
}

int64_t dmn_arm_age_us(const dmn_arm_t *arm, int64_t now_mono_us)
{
  return arm->valid ? now_mono_us - arm->arrival_mono_us : INT64_MAX;
}
