/* dmn_features.h — the latest features by name (a copy of the last valid FEATURES message) and
 * their age on the monotonic clock, plus the latest ARM_STATE.
 *
 * Caller-owned structs; no allocation: sizes are the message bounds. */
#ifndef DMN_FEATURES_H
#define DMN_FEATURES_H
#include <stdbool.h>
#include <stdint.h>

#include "dmn_task.h"
#include "lcmtypes/handeye_arm_state_t.h"
#include "lcmtypes/handeye_features_t.h"

#define DMN_MAX_FEATURES 64      /* features_t.MAX_FEATURES */

typedef struct {
  char name[DMN_NAME_MAX];
  int8_t kind;                   /* feature_t.KIND_* */
  int8_t status[2];              /* feature_t.STATUS_* per camera */
  double u_px[2], v_px[2];       /* point position / line reference point, px */
  double nx[2], ny[2], d_px[2];  /* line: n . x = d, px */
  double sigma_px[2];
  char cmd_sender[DMN_NAME_MAX]; /* the last TRACKER_COMMAND applied to it ("", 0 = none) */
  int64_t cmd_seq;
} dmn_feature_t;

typedef struct {
  bool valid;                    /* a message has been received */
  int64_t utime;                 /* capture time of the frame, us since the epoch */
  int64_t seq;
  int64_t arrival_mono_us;       /* monotonic arrival time */
  int64_t transit_us;            /* capture -> arrival at reception (wall clock, >= 0) */
  int64_t received;              /* valid messages since start */
  int n;
  dmn_feature_t f[DMN_MAX_FEATURES];
} dmn_features_t;

typedef struct {
  bool valid;
  int64_t arrival_mono_us;
  int64_t utime;
  int64_t received;
  double tool_p_mm[3];
  double tool_q[4];              /* tool orientation, W, unit quaternion (w, x, y, z) */
  int8_t state;                  /* arm_state_t.STATE_* */
  bool move_done;
  int64_t last_twist_utime;
  int64_t seq;                   /* of the last ARM_STATE */
  int64_t restarts;              /* ARM_STATE seq went backwards: the arm process restarted */
  int64_t restart_prev_seq;      /* the seq before the last restart */
  bool gripper_present;          /* arm_state_t.gripper_*: the tool's gripper */
  double gripper_width_mm;
  bool gripper_close_cmd, gripper_closed;
} dmn_arm_t;

/* Copies a validated message in (names longer than 63 chars are cut; the validator bounds
 * them). now_mono_us: monotonic arrival time; now_utime: wall clock at arrival. */
void dmn_features_store(dmn_features_t *fs, const handeye_features_t *m, int64_t now_mono_us,
                        int64_t now_utime);
/* The feature called name, or NULL. */
const dmn_feature_t *dmn_features_find(const dmn_features_t *fs, const char *name);
/* Age of the stored frame at now_mono_us: monotonic time since arrival plus the capture ->
 * arrival transit, us (INT64_MAX if none received). */
int64_t dmn_features_age_us(const dmn_features_t *fs, int64_t now_mono_us);
/* true if the feature is tracked (not LOST) in both cameras. */
bool dmn_feature_usable(const dmn_feature_t *f);
/* true if the feature is tracked (not LOST) in camera cam (0 or 1); false for NULL. */
bool dmn_feature_seen(const dmn_feature_t *f, int cam);
/* true if the tracker applied command (sender, seq) or a newer one of that sender to the
 * feature before this frame. */
bool dmn_feature_applied(const dmn_feature_t *f, const char *sender, int64_t seq);

void dmn_arm_store(dmn_arm_t *arm, const handeye_arm_state_t *m, int64_t now_mono_us);
/* Monotonic age, us (INT64_MAX if none received). */
int64_t dmn_arm_age_us(const dmn_arm_t *arm, int64_t now_mono_us);

#endif
