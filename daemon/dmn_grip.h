/* dmn_grip.h — a task's gripper step (`gripper open|close`, docs/daemon.md "Task files"): the
 * command to the tool's gripper (gripper_command_t on HANDEYE_GRIPPER_COMMAND), resent with the
 * same (sender, seq) until an ARM_STATE shows it taken, and the test of its end on ARM_STATE:
 * close is done when the fingers are closed at rest (on a block, or shut: gripper_closed), open
 * when they have stopped moving apart for DMN_GRIP_REST_S (at their stop: fully open). The arm
 * stands still meanwhile (zero twist); the step's timeout fails it. A STOP or a fault ends the
 * resending only: the gripper keeps its last command.
 *
 * dmn_grip_t is caller-owned (inside dmn_ctl_t); no allocation. */
#ifndef DMN_GRIP_H
#define DMN_GRIP_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dmn_features.h"
#include "lcmtypes/handeye_gripper_command_t.h"

#define DMN_GRIP_REST_S 0.15     /* open: the width unchanged (<= DMN_GRIP_REST_MM) this long */
#define DMN_GRIP_REST_MM 0.01

typedef struct {
  int8_t command;                /* gripper_command_t.CMD_* of the step, 0 = none */
  int64_t seq;                   /* this daemon's gripper command seq (> 0 once sent) */
  int64_t sent_utime;            /* utime of the command (its copies carry the same) */
  int64_t arm_seen;              /* dmn_arm_t.received when the last copy went out */
  int copies;
  bool taken;                    /* an ARM_STATE after the command shows it */
  double last_width_mm;          /* open: the width on the last ARM_STATE, and since when */
  int64_t rest_utime;            /*   (its arm utime) it has not changed; 0 = moving */
  int64_t last_arm_utime;
} dmn_grip_t;

/* The command word of a task file ("open", "close") as gripper_command_t.CMD_*; -1 if neither.
 * dmn_grip_name: "open", "close" or "?". */
int dmn_grip_parse(const char *word);
const char *dmn_grip_name(int8_t command);

/* Begins a gripper step with command (CMD_OPEN or CMD_CLOSE) on the arm state arm. Returns 0,
 * or -1 with why (no arm state, or a tool without a gripper). */
int dmn_grip_begin(dmn_grip_t *g, int8_t command, const dmn_arm_t *arm, char *why, size_t whylen);

/* One cycle of the step at utime (wall clock, us): fills *cmd (sender: the daemon's command
 * sender id, kept by the caller while cmd is published) and sets *publish when a copy is due;
 * returns true once the gripper reached the commanded state. */
bool dmn_grip_cycle(dmn_grip_t *g, const dmn_arm_t *arm, const char *sender, int64_t utime,
                    handeye_gripper_command_t *cmd, bool *publish);

#endif
