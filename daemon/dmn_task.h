/* dmn_task.h — skills and tasks as data: a skill step (which skill, which features play which
 * role, gains, tolerance, dwell, timeout, setpoint changes) and the task file format that
 * strings steps together (docs/daemon.md, "Task files").
 *
 * Everything is fixed-size; dmn_task_t is caller-owned (it is large: keep it static or inside a
 * long-lived struct, not on a small stack). */
#ifndef DMN_TASK_H
#define DMN_TASK_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define DMN_NAME_MAX 64          /* feature and step names, incl. the NUL (63 chars) */
#define DMN_TASK_MAX_STEPS 64
#define DMN_STEP_MAX_SETPOINTS 4
#define DMN_TASK_MAX_VARS 16

/* Feature roles of the report (eq. 11, sec. 3.3). */
typedef enum { DMN_ROLE_P = 0, DMN_ROLE_S, DMN_ROLE_T, DMN_ROLE_L, DMN_ROLE_M, DMN_ROLE_X,
               DMN_NROLES } dmn_role_t;

typedef struct {
  char name[DMN_NAME_MAX];       /* setpoint feature of the tracker, e.g. "target.sp" */
  double d1, d2;                 /* Figure 6: s = c1 + d2 (c2 - c1) + d1 p */
} dmn_setpoint_t;

typedef struct {
  char name[DMN_NAME_MAX];       /* step name ("" for a single skill request) */
  int8_t skill;                  /* handeye_skill_request_t SKILL_* */
  char role[DMN_NROLES][DMN_NAME_MAX];  /* feature names, "" where unused */
  double k1, k2, kd;             /* gains; 0 = the daemon's default (k1) / none (k2, kd) */
  bool k1_adaptive_set;          /* 'k1_adaptive' given: k1_adaptive replaces the daemon's */
  double k1_adaptive[3];         /* gain schedule L0, LINF (1/s), SLOPE (1/s per px) of
                                    dmn_skill_set_schedule; SLOPE > 0: k1 = L0 at the goal */
  double tolerance_px;           /* 0 = default */
  double dwell_s;                /* < 0 = default */
  double timeout_s;              /* 0 = default */
  double ramp_s;                 /* time over which the setpoints move to their new d1, d2 */
  bool approach;                 /* Appendix B open-loop approach first (pose only) */
  double move_mm[3];             /* skill move: TCP translation, W, mm */
  double rotate_rad[3];          /*   and rotation vector about the TCP, W, rad */
  int8_t gripper;                /* a gripper step: gripper_command_t CMD_OPEN / CMD_CLOSE (skill
                                  * NONE, no roles; dmn_grip.h); 0 = not one */
  int nsetpoints;
  dmn_setpoint_t setpoint[DMN_STEP_MAX_SETPOINTS];
} dmn_step_t;

typedef struct {
  char name[DMN_NAME_MAX];
  int repeat;                    /* >= 1: the steps run this many times */
  int nsteps;
  dmn_step_t step[DMN_TASK_MAX_STEPS];
} dmn_task_t;

/* The roles a skill needs (bit i = dmn_role_t i; 0 for move) and whether role i must be a line
 * feature. dmn_skill_known: skill is one of the SKILL_* a step can run (move included). */
unsigned dmn_skill_roles(int8_t skill);
bool dmn_skill_known(int8_t skill);
bool dmn_role_is_line(dmn_role_t r);
/* "position", "pose", ... for SKILL_*; "?" if unknown. */
const char *dmn_skill_name(int8_t skill);
/* Parses a skill name as written in task files; returns SKILL_* or -1. */
int dmn_skill_parse(const char *word);
/* Returns "P", "S", ... */
const char *dmn_role_name(dmn_role_t r);

/* A role value "line@point" (L, M: the line feature and a point feature on it, L_d) split in
 * two; without '@' point is "". */
void dmn_role_split(const char *role, char name[DMN_NAME_MAX], char point[DMN_NAME_MAX]);

/* Parses task text (the file format of docs/daemon.md). origin names the text in messages
 * ("config/tasks/square.task" or "request"). Every step is checked: known skill, the roles
 * it needs given, names <= 63 chars, numbers finite and in range. Returns 0, or -1 with
 * "origin:LINE: reason" in err. */
int dmn_task_parse(dmn_task_t *out, const char *text, const char *origin, char *err,
                   size_t errlen);

/* Reads and parses a task file. Returns 0 or -1 with a message in err. */
int dmn_task_load(dmn_task_t *out, const char *path, char *err, size_t errlen);

#endif
