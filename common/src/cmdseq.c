#include "he/cmdseq.h"

#include "he/time.h"
#include "lcmtypes/handeye_ack_t.h"

#include <stdbool.h>
#include <stdio.h>
#include <string.h>

void he_cmdseq_init(he_cmdseq_t *t) { memset(t, 0, sizeof *t); }

static bool key_is(const he_cmdseq_slot_t *s, const char *sender, const char *target)
{
  return s->used && !strncmp(s->sender, sender, HE_CMDSEQ_KEY_MAX - 1) &&
         !strncmp(s->target, target, HE_CMDSEQ_KEY_MAX - 1);
}

static he_cmdseq_slot_t *find(he_cmdseq_t *t, const char *sender, const char *target)
{
  for (int i = 0; i < HE_CMDSEQ_SLOTS; i++)
    if (key_is(&t->slot[i], sender, target)) return &t->slot[i];
  return NULL;
}

/* A free slot, else the least recently used one (forgotten). */
static he_cmdseq_slot_t *claim(he_cmdseq_t *t, const char *sender, const char *target)
{
  he_cmdseq_slot_t *best = &t->slot[0];
  for (int i = 0; i < HE_CMDSEQ_SLOTS; i++) {
    if (!t->slot[i].used) { best = &t->slot[i]; break; }
    if (t->slot[i].used < best->used) best = &t->slot[i];
  }
  snprintf(best->sender, sizeof best->sender, "%s", sender);
  snprintf(best->target, sizeof best->target, "%s", target);
  best->seq = 0;
  best->used = ++t->clock;
  return best;
}

he_cmd_verdict_t he_cmdseq_accept(he_cmdseq_t *t, const char *sender, int64_t seq,
                                  const char *const *targets, int ntargets)
{
  static const char *const none[1] = {""};
  if (!sender) sender = "";
  if (!targets || ntargets < 1) {
    targets = none;
    ntargets = 1;
  }
  bool all_same = true;
  for (int i = 0; i < ntargets; i++) {
    const char *tg = targets[i] ? targets[i] : "";
    he_cmdseq_slot_t *s = find(t, sender, tg);
    int64_t have = s ? s->seq : 0;
    if (have > seq) {
      if (s) s->used = ++t->clock;
      return HE_CMD_SUPERSEDED;
    }
    if (have != seq) all_same = false;
  }
  if (all_same) return HE_CMD_DUPLICATE;
  for (int i = 0; i < ntargets; i++) {
    const char *tg = targets[i] ? targets[i] : "";
    he_cmdseq_slot_t *s = find(t, sender, tg);
    if (!s) s = claim(t, sender, tg);
    s->seq = seq;
    s->used = ++t->clock;
  }
  return HE_CMD_APPLY;
}

int64_t he_cmdseq_newest(const he_cmdseq_t *t, const char *sender)
{
  int64_t best = 0;
  for (int i = 0; i < HE_CMDSEQ_SLOTS; i++)
    if (t->slot[i].used && !strncmp(t->slot[i].sender, sender, HE_CMDSEQ_KEY_MAX - 1) &&
        t->slot[i].seq > best)
      best = t->slot[i].seq;
  return best;
}

const char *he_cmd_verdict_name(he_cmd_verdict_t v)
{
  switch (v) {
  case HE_CMD_APPLY: return "applied";
  case HE_CMD_DUPLICATE: return "duplicate";
  case HE_CMD_SUPERSEDED: return "superseded";
  }
  return "?";
}

int8_t he_cmd_verdict_result(he_cmd_verdict_t v)
{
  switch (v) {
  case HE_CMD_APPLY: return HANDEYE_ACK_T_RESULT_APPLIED;
  case HE_CMD_DUPLICATE: return HANDEYE_ACK_T_RESULT_DUPLICATE;
  case HE_CMD_SUPERSEDED: return HANDEYE_ACK_T_RESULT_SUPERSEDED;
  }
  return HANDEYE_ACK_T_RESULT_REFUSED;
}

int he_cmd_ack(lcm_t *lcm, const char *ack_channel, const char *process, const char *cmd_channel,
               const char *sender, int64_t seq, int8_t result, const char *message)
{
  char msg[256];
  snprintf(msg, sizeof msg, "%s", message ? message : "");
  handeye_ack_t a;
  memset(&a, 0, sizeof a);
  a.utime = he_utime_now();
  a.process = (char *)process;
  a.channel = (char *)cmd_channel;
  a.sender = (char *)(sender ? sender : "");
  a.seq = seq;
  a.result = result;
  a.message = msg;
  return handeye_ack_t_publish(lcm, ack_channel, &a) == 0 ? 0 : -1;
}
