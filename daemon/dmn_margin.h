/* dmn_margin.h — the live stability margin of the running skill (vs_margin_*, eq. 26 from the
 * observed motion): each control cycle pairs the change of the skill's error since the last
 * cycle with the arm's measured motion between the two frames' capture times (ARM_STATE's tool
 * pose, interpolated at the capture times), and the calibrated Jacobian of the last cycle.
 * Below safety.margin_slow the twist is scaled by margin / margin_slow; at or below
 * safety.margin_stop the caller stops the arm with FAULT_UNSTABLE_CALIBRATION.
 *
 * dmn_margin_t is caller-owned and fixed-size; nothing here allocates. */
#ifndef DMN_MARGIN_H
#define DMN_MARGIN_H
#include <stdbool.h>
#include <stdint.h>

#include "dmn_skill.h"
#include "lcmtypes/handeye_arm_state_t.h"
#include "vs.h"

#define DMN_MARGIN_ARM_RING 64     /* ARM_STATEs kept: 3.2 s at 20 Hz */

typedef struct {
  int64_t utime;                   /* time of the joint reading, us since the epoch */
  double p_mm[3];                  /* tool origin, W */
  double R[9];                     /* tool orientation, W, row-major */
} dmn_arm_pose_t;

typedef struct {
  vs_margin_t est;
  bool on;                         /* a skill runs and the estimator is set up for it */
  int n_arm, next_arm;
  dmn_arm_pose_t arm[DMN_MARGIN_ARM_RING];
  bool have_prev;                  /* the last cycle's sample start is held */
  int64_t prev_utime;              /* capture time of its frame */
  int rows;
  unsigned prev_valid;
  double prev_e[DMN_MAX_ERROR], prev_J[DMN_MAX_ERROR * 6], prev_a[3];
  vs_margin_out_t out;             /* the last estimate */
  bool valid;                      /* out has at least safety.margin_samples samples */
  double min_margin;               /* the lowest valid margin of the running step */
} dmn_margin_t;

/* Starts the estimator for a skill kind (vs_skill_kind_t) with a window of `window` samples;
 * drops the samples of the last skill. Keeps the arm poses. */
void dmn_margin_start(dmn_margin_t *mg, int kind, int window);
/* Stops it (a step ends or starts: its loop matrix is another one; the next cycle starts it
 * again): the published margin is 1 with camera -1. */
void dmn_margin_stop(dmn_margin_t *mg);
/* Keeps a validated ARM_STATE's tool pose. */
void dmn_margin_on_arm(dmn_margin_t *mg, const handeye_arm_state_t *m);
/* One control cycle: the skill's output sk of the frame captured at image_utime (us since the
 * epoch); starts the estimator (window samples) if it is off. sampling false (setpoints moving:
 * the error changes without the arm) only restarts the sample pairing. Then updates the
 * estimate; valid once it holds min_samples samples. */
void dmn_margin_cycle(dmn_margin_t *mg, const dmn_skill_out_t *sk, int64_t image_utime,
                      bool sampling, int min_samples, int window);
/* The twist scale of the current estimate: 1, or margin / slow below slow (at least 0). */
double dmn_margin_scale(const dmn_margin_t *mg, double slow);
/* The published margin and camera (1 and -1 without a valid estimate). */
double dmn_margin_value(const dmn_margin_t *mg);
int dmn_margin_camera(const dmn_margin_t *mg);

#endif
