/* dmn_scene.h — test scaffolding for handeyed: true cameras (possibly off the daemon's
 * calibration), known 3-D points projected to pixel features (no images), and a small
 * integrator robot that moves its tool points by the commanded twist. */
#ifndef DMN_SCENE_H
#define DMN_SCENE_H
#include <stdbool.h>
#include <stdint.h>

#include "lcmtypes/handeye_arm_state_t.h"
#include "lcmtypes/handeye_features_t.h"
#include "lcmtypes/handeye_skill_request_t.h"
#include "lcmtypes/handeye_twist_t.h"
#include "vs.h"

#define SC_MAX_FEATURES 16

typedef struct {
  char name[64];
  int8_t kind;                   /* feature_t.KIND_* */
  int a, b;                      /* point index (KIND_POINT: a); line: directed a -> b */
  bool tool;                     /* indices into the tool points (else the target points) */
  int8_t status;                 /* feature_t.STATUS_* to report in both cameras */
  bool setpoint;                 /* a Figure 6 setpoint: s = c1 + d2 (c2 - c1) + d1 p in each image,
                                    c1 = point a, c2 = point b, p = (c2 - c1) rotated +90 deg
                                    (v down): p = (-(dv), du) */
  double d1, d2;
  bool lost_cam[2];              /* reported LOST in that camera only (status elsewhere) */
  char cmd_sender[64];           /* the last command applied to it (as the tracker reports) */
  int64_t cmd_seq;
} sc_feature_t;

typedef struct {
  vs_rig_t rig;                  /* TRUE cameras (what the images come from) */
  int ntool, ntarget;
  double tool[8][3];             /* tool points, W, mm (moved by the robot) */
  double target[8][3];           /* W-fixed points, mm */
  bool R_set;                    /* R_tool holds the tool's rotation (false: identity) */
  double R_tool[9];              /* the tool's rotation since the scene was built (every
                                    sc_tool_move), W, row-major: ARM_STATE's tool_q */
  double w_drift[3];             /* rad/s, W: the robot turns the tool by this on top of every
                                    sc_robot_step, about the first tool point (an arm that
                                    does not hold the tool's orientation exactly); 0 = none */
  int nf;
  sc_feature_t f[SC_MAX_FEATURES];
  /* message storage */
  handeye_feature_t msgf[SC_MAX_FEATURES];
  char *names[SC_MAX_FEATURES];
} sc_scene_t;

/* The nominal cameras of config/cameras.ini (path) as a rig, then, if shift_mm or rot_deg is
 * non-zero, camera 1 moved by shift_mm along (1, 1, -1)/sqrt(3) and rotated by rot_deg about
 * the vertical through its centre. Returns 0 or -1. */
int sc_rig_load(vs_rig_t *rig, const char *cameras_path, double shift_mm, double rot_deg);

int sc_add_point(sc_scene_t *s, const char *name, bool tool, int idx);
int sc_add_line(sc_scene_t *s, const char *name, bool tool, int a, int b);
/* A setpoint feature (as the tracker's) from points c1 = a and c2 = b. */
int sc_add_setpoint(sc_scene_t *s, const char *name, bool tool, int a, int b, double d1, double d2);
/* Applies a CMD_SET_SETPOINT (as the tracker would, recording its sender and seq on the
 * feature): returns 0, -1 if no such setpoint. */
int sc_set_setpoint(sc_scene_t *s, const char *name, double d1, double d2, const char *sender,
                    int64_t seq);
/* The index of the feature called name, or -1. */
int sc_find(const sc_scene_t *s, const char *name);

/* Fills m with the scene's features seen by the true cameras (pixels); m's arrays point into
 * s. Returns 0, or -1 if a projection failed (point behind a camera). */
int sc_features(sc_scene_t *s, handeye_features_t *m, int64_t utime, int64_t seq);

/* Moves the tool points by the twist for dt seconds (exact rigid motion about a). */
void sc_robot_step(sc_scene_t *s, const double v_mmps[3], const double w_radps[3],
                   const double a_mm[3], double dt);

/* A delay line of d control cycles between the twists and the motion: the robot moves by the
 * twist pushed d pushes before (zero until then). */
#define SC_DELAY_MAX 16
typedef struct {
  int d, n;                      /* delay, cycles (0..SC_DELAY_MAX); twists pushed */
  double v[SC_DELAY_MAX + 1][3], w[SC_DELAY_MAX + 1][3], a[SC_DELAY_MAX + 1][3];
} sc_delay_t;

/* Clears the line, delay d cycles (clamped to 0..SC_DELAY_MAX). */
void sc_delay_init(sc_delay_t *dl, int d);
/* Pushes the twist commanded this cycle (NULL: zero) and moves the tool by the one commanded d
 * cycles ago for dt seconds (sc_robot_step). */
void sc_delay_step(sc_scene_t *s, sc_delay_t *dl, const handeye_twist_t *tw, double dt);

/* Rotates the tool points by the rotation vector r (rad) about c, then translates by t. */
void sc_tool_move(sc_scene_t *s, const double r[3], const double c[3], const double t[3]);

/* The pose scene of the skill tests and the bench: tool corner A = (350, -20, 160) with lines
 * tool.l (A -> A + 60 L) and tool.m (A -> A + 60 M), L = (0, 0.6, 0.8), M = (0, -0.8, 0.6);
 * target points target.p, target.s on the goal L (15 and 45 mm from A), target.t on the goal M
 * (30 mm); the tool then moved by rotation r (rad, about A) and translation t (mm); the tool
 * corner named tool_point. s->rig is left as it is (load it first). Returns 0, or -1 when a
 * name does not fit. */
int sc_pose_lab(sc_scene_t *s, const double r[3], const double t[3], const char *tool_point);

/* The position scene: s cleared, its rig loaded from cameras_path (shift_mm, rot_deg as
 * sc_rig_load), one tool point tool.bl at tool and one target point target.tr at target.
 * Returns sc_rig_load's code. */
int sc_position_lab(sc_scene_t *s, const char *cameras_path, double shift_mm, double rot_deg,
                    const double tool[3], const double target[3]);

/* q asks for the pose skill on sc_pose_lab's names: p, s, t = target.p, target.s, target.t;
 * l, m = tool.l, tool.m (the rest of q as it is). */
void sc_pose_request(handeye_skill_request_t *q);

/* An arm state with the tool origin at tool point 0. */
void sc_arm_state(const sc_scene_t *s, handeye_arm_state_t *m, int64_t utime, int64_t seq,
                  bool move_done, int64_t last_twist_utime);

double sc_dist(const double a[3], const double b[3]);
/* Distance of X from the line through A and B. */
double sc_point_line_dist(const double X[3], const double A[3], const double B[3]);
/* Angle between directions (B - A) and (D - C), degrees, sign-insensitive. */
double sc_angle_deg(const double A[3], const double B[3], const double C[3], const double D[3]);

#endif
