/* he/cmdseq.h — at-most-once, never-backwards application of commands (DESIGN.md 2).
 *
 * Every command (skill_request_t, tracker_command_t, sim_control_t) carries a sender id and a
 * sequence number that the sender increases for each new command and keeps for its copies.
 * A receiver asks he_cmdseq_accept() about each copy it receives, naming the targets the
 * command acts on (a feature and camera for the tracker; one fixed target for the daemon and
 * the plant). It remembers, per (sender, target), the newest seq it applied:
 *   HE_CMD_APPLY       apply it now (it is remembered as applied);
 *   HE_CMD_DUPLICATE   this (sender, seq) was applied to every target already: do not apply;
 *   HE_CMD_SUPERSEDED  a newer command of this sender was applied to one of the targets: do not
 *                      apply (a late copy must never undo a newer command).
 * Commands of different senders are not ordered against each other (last applied wins).
 * The table is fixed-size (HE_CMDSEQ_SLOTS (sender, target) pairs); when full, the pair used
 * least recently is forgotten. Caller-owned, no allocation. */
#ifndef HE_CMDSEQ_H
#define HE_CMDSEQ_H
#include <stdint.h>

#include <lcm/lcm.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HE_CMDSEQ_SLOTS 256
#define HE_CMDSEQ_KEY_MAX 64       /* sender and target each at most 63 chars (longer: cut) */

typedef enum { HE_CMD_APPLY = 0, HE_CMD_DUPLICATE = 1, HE_CMD_SUPERSEDED = 2 } he_cmd_verdict_t;

typedef struct {
  char sender[HE_CMDSEQ_KEY_MAX];
  char target[HE_CMDSEQ_KEY_MAX];
  int64_t seq;                     /* newest applied */
  uint64_t used;                   /* LRU stamp; 0 = free slot */
} he_cmdseq_slot_t;

typedef struct {
  he_cmdseq_slot_t slot[HE_CMDSEQ_SLOTS];
  uint64_t clock;
} he_cmdseq_t;

/* Empties the table. */
void he_cmdseq_init(he_cmdseq_t *t);

/* The verdict on a copy of command (sender, seq) acting on targets[0..ntargets-1] (ntargets
 * >= 1; NULL or "" is one target named ""). SUPERSEDED if any target has a newer seq of this
 * sender, DUPLICATE if every target has exactly this seq, else APPLY (and the seq is recorded
 * for every target). */
he_cmd_verdict_t he_cmdseq_accept(he_cmdseq_t *t, const char *sender, int64_t seq,
                                  const char *const *targets, int ntargets);

/* The newest seq applied from sender to any target (0 if none is remembered). */
int64_t he_cmdseq_newest(const he_cmdseq_t *t, const char *sender);

/* "applied", "duplicate", "superseded" (ack_t.message words). */
const char *he_cmd_verdict_name(he_cmd_verdict_t v);

/* Publishes a handeye_ack_t on ack_channel (the prefixed HANDEYE_ACK): process = the receiver's
 * name, cmd_channel = the command's channel without prefix, (sender, seq) from the command,
 * result = ack_t.RESULT_*, message (NULL = ""; cut to 255 chars). Returns 0 or -1 (LCM). */
int he_cmd_ack(lcm_t *lcm, const char *ack_channel, const char *process, const char *cmd_channel,
               const char *sender, int64_t seq, int8_t result, const char *message);

/* ack_t.RESULT_* for a verdict. */
int8_t he_cmd_verdict_result(he_cmd_verdict_t v);

#ifdef __cplusplus
}
#endif
#endif
