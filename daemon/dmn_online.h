/* dmn_online.h — online calibration: each camera's extrinsics refined while the daemon runs,
 * from the tool points it tracks (FEATURES) at the places the arm says they are (ARM_STATE's
 * tool pose at the frame's capture time, interpolated, applied to the points' offsets in the
 * tool frame). Never from the simulator's truth.
 *
 * Per camera, a sliding window of frames (each frame: the tool points seen by that camera, at
 * their W places) is solved by vs_calib_online_solve (6 parameters, fixed-size, a bounded
 * number of iterations: one camera per control cycle, after the cycle's twist). A camera whose
 * newest frame disagrees with the calibration in use by more than jump_px more than the frame
 * before (the camera was knocked) starts a new window with that frame. The solution becomes a
 * candidate; it replaces the calibration in use (for the next cycle: dmn_online_take) only when
 *   - the window holds at least min_frames frames and the solve's condition number (column-
 *     scaled Jacobian) is below cond_max and at most 1.1 x that of the calibration in use on
 *     the same window (better conditioned, within rounding),
 *   - its RMS on the window is below the calibration in use's by at least min_drop_px;
 * and each switch moves the camera at most max_step_mm and max_step_deg towards it (a longer
 * way takes several switches). After a switch, the next check_frames frames of that camera are
 * scored under the new and the previous camera: when the new one's RMS is above the previous
 * one's by more than rollback_px, the previous camera is put back (a rollback). Every switch
 * and rollback is logged (one line each) and counted.
 *
 * dmn_online_t is caller-owned and fixed-size; nothing allocates. */
#ifndef DMN_ONLINE_H
#define DMN_ONLINE_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "he/camera_cfg.h"
#include "lcmtypes/handeye_arm_state_t.h"
#include "lcmtypes/handeye_calibration_t.h"
#include "lcmtypes/handeye_features_t.h"
#include "vs.h"
#include "vs_calib_online.h"

#define DMN_ONLINE_POINTS 4          /* tool points used (online.points) */
#define DMN_ONLINE_WINDOW 64         /* frames per camera window at most */
#define DMN_ONLINE_ARM_HISTORY 32    /* ARM_STATE poses kept for the interpolation */
#define DMN_ONLINE_PENDING 4         /* frames waiting for the arm pose at their capture */
#define DMN_ONLINE_NAME_MAX 64

/* [online] keys (config/handeyed.ini, docs/daemon.md). */
typedef struct {
  bool enabled;
  char points[4 * DMN_ONLINE_NAME_MAX];  /* the tool points' feature names, blank-separated */
  double offsets_mm[3 * DMN_ONLINE_POINTS];  /* their offsets in the tool frame, mm */
  int window_frames;           /* frames per window */
  int min_frames;              /* frames before a candidate counts */
  double min_move_mm;          /* a frame joins the window once the tool moved this far (or
                                * turned 0.01 rad) from the last one, mm */
  double jump_px;              /* a new window when a frame's RMS jumps by this, px */
  double cond_max;             /* candidates above this condition number are refused */
  double min_drop_px;          /* the RMS must drop by at least this, px */
  double max_step_mm;          /* the most a switch moves a camera centre, mm */
  double max_step_deg;         /* ... and turns it, degrees */
  int check_frames;            /* frames scored after a switch before it is kept */
  double rollback_px;          /* rolled back when the new RMS is above the old by this, px */
  double huber_px;             /* the solve's Huber threshold, px */
  int max_iter;                /* the solve's iterations per cycle at most */
  double max_gap_ms;           /* ARM_STATEs further apart than this are not interpolated, ms */
} dmn_online_cfg_t;

/* The table rows of [online] for a config struct T holding a dmn_online_cfg_t named online. */
#define DMN_ONLINE_ROW(T, type, key, lo, hi, def, size, help) \
  {"online", #key, type, lo, hi, def, offsetof(T, online.key), size, NULL, help}
#define DMN_ONLINE_CFG_ROWS(T)                                                                   \
  DMN_ONLINE_ROW(T, HE_CFG_BOOL, enabled, 0, 0, "false", 0,                                      \
      "refine the cameras' extrinsics online from the tracked tool points and the arm's pose"),  \
  DMN_ONLINE_ROW(T, HE_CFG_STRING, points, 0, 0, "tool.bl tool.br tool.tr tool.tl",             \
      sizeof(((T *)0)->online.points), "the 4 tool points' feature names, blank-separated"),    \
  DMN_ONLINE_ROW(T, HE_CFG_VEC, offsets_mm, -1e4, 1e4,                                           \
      "1.5, -45, -94, 1.5, 45, -94, 1.5, 45, 0, 1.5, -45, 0", 3 * DMN_ONLINE_POINTS,              \
      "their offsets in the tool frame, x y z per point, mm (config/scene.ini [object.tool])"),  \
  DMN_ONLINE_ROW(T, HE_CFG_INT, window_frames, 8, DMN_ONLINE_WINDOW, "40", 0,                    \
      "frames in a camera's sliding window"),                                                    \
  DMN_ONLINE_ROW(T, HE_CFG_INT, min_frames, 3, DMN_ONLINE_WINDOW, "8", 0,                        \
      "frames in the window before a solution may replace the calibration"),                     \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, min_move_mm, 0, 100, "1", 0,                                  \
      "a frame joins the window once the tool moved this far (or turned 0.01 rad), mm"),         \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, jump_px, 0.1, 1000, "3", 0,                                   \
      "a camera's newest frame this much worse than the one before starts a new window, px"),    \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, cond_max, 1, 1e12, "1e4", 0,                                  \
      "a solution above this condition number (column-scaled Jacobian) is refused"),             \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, min_drop_px, 0, 100, "0.3", 0,                                \
      "a solution replaces the calibration only when its window RMS is this much lower, px"),    \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, max_step_mm, 0.01, 1000, "15", 0,                             \
      "the most one switch moves a camera's centre, mm"),                                        \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, max_step_deg, 0.001, 90, "3", 0,                              \
      "the most one switch turns a camera, degrees"),                                            \
  DMN_ONLINE_ROW(T, HE_CFG_INT, check_frames, 1, DMN_ONLINE_WINDOW, "4", 0,                      \
      "frames after a switch on which the new camera is compared with the previous one"),        \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, rollback_px, 0, 100, "0.2", 0,                                \
      "the switch is rolled back when the new camera's RMS on them is above the old's by this"), \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, huber_px, 0.01, 100, "2", 0,                                  \
      "Huber threshold of the solve, px"),                                                       \
  DMN_ONLINE_ROW(T, HE_CFG_INT, max_iter, 1, 100, "15", 0,                                       \
      "Levenberg-Marquardt iterations of one solve at most (one camera per cycle)"),             \
  DMN_ONLINE_ROW(T, HE_CFG_DOUBLE, max_gap_ms, 1, 10000, "120", 0,                               \
      "ARM_STATEs further apart than this are not interpolated to a frame's capture, ms")

/* One camera's frame: the tool points it saw, at their W places. */
typedef struct {
  int n;
  vs_calib_online_obs_t o[DMN_ONLINE_POINTS];
  double p_mm[3], q[4];        /* the tool pose it was seen at */
  double rms_in_use_px;        /* its RMS under the calibration in use when it came */
} dmn_online_frame_t;

typedef struct {
  int n, next;                 /* frames held; slot of the next */
  dmn_online_frame_t f[DMN_ONLINE_WINDOW];
} dmn_online_window_t;

/* One camera's online state. */
typedef struct {
  vs_camera_t in_use;          /* the calibration the controller uses */
  vs_camera_t file;            /* the calibration of the cameras file (the drift's reference) */
  vs_camera_t prev;            /* the camera before the last switch (while checking it) */
  dmn_online_window_t win;
  bool checking;               /* a switch is being checked */
  int check_n;                 /* frames scored since the switch */
  double check_sq_new, check_sq_old;   /* sums of |r|^2 over them, px^2 */
  int check_pts;
  double rms_px;               /* the calibration in use's RMS on the window, px (-1: none) */
  double cond;                 /* its condition number there (0: none) */
  double solve_us;             /* the last solve's time, us */
  int64_t updates, rollbacks, windows;  /* switches, rollbacks, windows started */
} dmn_online_cam_t;

typedef struct {
  int64_t utime;
  double p_mm[3], q[4];
} dmn_online_pose_t;

typedef struct {
  int64_t utime;
  int n[2];
  double uv[2][DMN_ONLINE_POINTS][2];
  int point[2][DMN_ONLINE_POINTS];
} dmn_online_pending_t;

typedef struct {
  dmn_online_cfg_t cfg;
  char names[DMN_ONLINE_POINTS][DMN_ONLINE_NAME_MAX];
  he_camera_cfg_t base[2];     /* the cameras file's sections (intrinsics, sizes) */
  dmn_online_cam_t cam[2];
  dmn_online_pose_t arm[DMN_ONLINE_ARM_HISTORY];
  int arm_n, arm_next;
  dmn_online_pending_t pend[DMN_ONLINE_PENDING];
  int pend_n;
  int turn;                    /* the camera solved next */
  bool changed;                /* in_use changed since dmn_online_take */
  int64_t frames, frames_unposed;
  char event[160];             /* the last switch or rollback, in words ("" = none) */
  vs_calib_online_obs_t obs[VS_CALIB_ONLINE_MAX_OBS];   /* the solve's input (scratch) */
} dmn_online_t;

/* Initialises o with the [online] keys and the cameras file's calibration. Returns 0, or -1
 * with a reason in why (point names, a camera libvs refuses). */
int dmn_online_init(dmn_online_t *o, const dmn_online_cfg_t *cfg, const he_camera_cfg_t cam[2],
                    char *why, size_t whylen);

/* A new calibration from the cameras file (CMD_SET_CAMERAS): it is in use and the drift's
 * reference; the windows start again. Returns 0, or -1 with why. */
int dmn_online_set_file(dmn_online_t *o, const he_camera_cfg_t cam[2], char *why, size_t whylen);

/* Inputs, validated (dmn_ctl's): the arm's pose, and a FEATURES frame (the tool points seen in
 * each camera, kept until the arm pose at its capture time is known). */
void dmn_online_on_arm(dmn_online_t *o, const handeye_arm_state_t *m);
void dmn_online_on_features(dmn_online_t *o, const handeye_features_t *m);

/* Between cycles: frames whose pose is known join the windows (new windows on a jump, switch
 * checks scored), then one camera is solved and a candidate may be switched to. Nothing when
 * not enabled. Returns true when the calibration in use changed (dmn_online_take). */
bool dmn_online_step(dmn_online_t *o);

/* The calibration in use as camera configs (c, look_at = c + 1000 z, up = -y: the same R), for
 * dmn_skill_set_cameras; clears the changed flag. */
void dmn_online_take(dmn_online_t *o, he_camera_cfg_t cam[2]);

/* Puts cam (a calibration from outside, e.g. a test's deliberately wrong one) in use for camera
 * i as a switch would, with the calibration before it kept for the check: the next frames roll
 * it back if it raises the residual. Returns 0, or -1 (i out of range, a camera libvs refuses). */
int dmn_online_force(dmn_online_t *o, int i, const vs_camera_t *cam);

/* The CALIBRATION message (lcmtypes/calibration_t.lcm) at utime; seq is the caller's. */
void dmn_online_message(const dmn_online_t *o, int64_t utime, int64_t seq,
                        handeye_calibration_t *m);

/* Translation (mm) and rotation (rad) between two cameras' poses. */
void dmn_online_distance(const vs_camera_t *a, const vs_camera_t *b, double *d_mm, double *r_rad);

#endif
