#include "dmn_grip.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define GC(x) HANDEYE_GRIPPER_COMMAND_T_CMD_##x

int dmn_grip_parse(const char *word)
{
  if (!strcmp(word, "open")) return GC(OPEN);
  if (!strcmp(word, "close")) return GC(CLOSE);
  return -1;
}

const char *dmn_grip_name(int8_t command)
{
  return command == GC(OPEN) ? "open" : command == GC(CLOSE) ? "close" : "?";
}

int dmn_grip_begin(dmn_grip_t *g, int8_t command, const dmn_arm_t *arm, char *why, size_t whylen)
{
  int64_t seq = g->seq;
  memset(g, 0, sizeof *g);
  g->seq = seq;
  if (command != GC(OPEN) && command != GC(CLOSE)) {
    snprintf(why, whylen, "gripper: unknown command %d", command);
    return -1;
  }
  if (!arm->valid) {
    snprintf(why, whylen, "gripper %s: no arm state received yet", dmn_grip_name(command));
    return -1;
  }
  if (!arm->gripper_present) {
    snprintf(why, whylen, "gripper %s: the tool has no gripper (ARM_STATE gripper_present "
             "false)", dmn_grip_name(command));
    return -1;
  }
  g->command = command;
  return 0;
}

/* Open: the width has not changed for DMN_GRIP_REST_S of arm time, commanded open. */
static bool open_at_rest(dmn_grip_t *g, const dmn_arm_t *arm)
{
  if (arm->utime == g->last_arm_utime) return g->rest_utime && arm->utime - g->rest_utime >=
                                                                  (int64_t)(DMN_GRIP_REST_S * 1e6);
  bool still = g->last_arm_utime && fabs(arm->gripper_width_mm - g->last_width_mm) <= DMN_GRIP_REST_MM;
  if (!still) g->rest_utime = 0;
  else if (!g->rest_utime) g->rest_utime = g->last_arm_utime;
  g->last_width_mm = arm->gripper_width_mm;
  g->last_arm_utime = arm->utime;
  return g->rest_utime && arm->utime - g->rest_utime >= (int64_t)(DMN_GRIP_REST_S * 1e6);
}

bool dmn_grip_cycle(dmn_grip_t *g, const dmn_arm_t *arm, const char *sender, int64_t utime,
                    handeye_gripper_command_t *cmd, bool *publish)
{
  bool close = g->command == GC(CLOSE);
  *publish = false;
  if (!g->copies) {
    g->seq++;
    g->sent_utime = utime;
    g->arm_seen = arm->received;
    g->copies = 1;
    *publish = true;
  } else if (!g->taken && arm->received > g->arm_seen) {
    /* an arm state since the last copy: taken when it shows the command, else resend */
    if (arm->gripper_close_cmd == close) {
      g->taken = true;
    } else {
      g->arm_seen = arm->received;
      g->copies++;
      *publish = true;
    }
  }
  if (*publish) {
    memset(cmd, 0, sizeof *cmd);
    cmd->utime = g->sent_utime;
    cmd->sender = (char *)sender;
    cmd->seq = g->seq;
    cmd->id = (int32_t)(g->seq & 0x7fffffff);
    cmd->command = g->command;
  }
  if (!g->taken || arm->gripper_close_cmd != close) return false;
  return close ? arm->gripper_closed : open_at_rest(g, arm);
}
