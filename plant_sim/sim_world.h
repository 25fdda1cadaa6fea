/* sim_world.h — the whole simulated world of handeye-plant: the arm with its controller, the
 * scene (its plates, and its blocks on a table as ODE bodies in the arm's world), the gripper
 * ([sim] gripper), the two true cameras, on one simulation clock. Used by sim_main.c (which adds LCM and
 * timing) and, in-process, by the tests and the benchmark.
 *
 * Time: sim_world_time_us() counts simulated microseconds from 0; message utimes are
 * start_utime + that (start_utime = wall clock at creation, or set by the caller).
 * Ownership: messages filled by sim_world_arm_state / sim_world_truth point into the world's
 * own buffers, valid until the next call of the same function. */
#ifndef SIM_WORLD_H
#define SIM_WORLD_H
#include <stdbool.h>
#include <stdint.h>

#include "lcmtypes/handeye_arm_state_t.h"
#include "lcmtypes/handeye_sim_control_t.h"
#include "lcmtypes/handeye_sim_truth_t.h"
#include "lcmtypes/handeye_twist_t.h"
#include "sim_arm.h"
#include "sim_blocks.h"
#include "sim_camera.h"
#include "sim_cavity.h"
#include "sim_config.h"
#include "sim_ctrl.h"
#include "sim_scene.h"

typedef struct sim_world sim_world_t;

/* Loads config_path (plant.ini; NULL = defaults), then the camera and scene files it names,
 * with the --set overrides. Returns NULL with a message in err on any error. Owner destroys. */
sim_world_t *sim_world_create(const char *config_path, const char *const *overrides,
                              int noverrides, char *err, size_t errlen);
void sim_world_destroy(sim_world_t *w);   /* NULL does nothing */

const sim_config_t *sim_world_config(const sim_world_t *w);
sim_config_t *sim_world_config_mut(sim_world_t *w);
sim_arm_t *sim_world_arm(sim_world_t *w);
sim_ctrl_t *sim_world_ctrl(sim_world_t *w);
const sim_scene_t *sim_world_scene(const sim_world_t *w);
sim_camera_t *sim_world_camera(sim_world_t *w, int i);

int64_t sim_world_time_us(const sim_world_t *w);
int64_t sim_world_utime(const sim_world_t *w);     /* start_utime + simulated time */
void sim_world_set_start_utime(sim_world_t *w, int64_t utime);
int64_t sim_world_control_period_us(const sim_world_t *w);

/* One control period: controller update, then the physics steps of the period. */
void sim_world_advance(sim_world_t *w);

/* A decoded twist arriving now (see sim_ctrl_twist). */
int sim_world_twist(sim_world_t *w, const handeye_twist_t *t, char *why, size_t whylen);
/* A SIM_CONTROL request. Returns 0, or -1 with a reason (invalid request; nothing changed). */
int sim_world_sim_control(sim_world_t *w, const handeye_sim_control_t *m, char *why, size_t whylen);

/* A gripper command: close (true) or open. Returns 0, or -1 with a reason when the tool has no
 * gripper (nothing changed). */
int sim_world_gripper(sim_world_t *w, bool close, char *why, size_t whylen);
/* The blocks and the gripper (NULL when the scene has no blocks and the tool no gripper; the
 * sim_blocks queries take NULL as an empty set). Owned by the world. */
const sim_blocks_t *sim_world_blocks(const sim_world_t *w);
/* Whether the tool jammed in a cavity of the scene (the arm is held there; latched), and the
 * wall it met (may be NULL). */
bool sim_world_jammed(const sim_world_t *w, sim_cavity_contact_t *jam);

/* Tool pose from the encoders (what the arm reports) and from the ODE bodies (the truth). */
void sim_world_tool_reported(sim_world_t *w, sim_tf_t *T_WT);
void sim_world_tool_true(sim_world_t *w, sim_tf_t *T_WT);

/* Fills the messages (seq as given). */
void sim_world_arm_state(sim_world_t *w, handeye_arm_state_t *m, int64_t seq);
void sim_world_truth(sim_world_t *w, handeye_sim_truth_t *m, int64_t seq, int64_t image_seq);
/* Renders camera i at the current true state into img (width x height bytes, stride width). */
int sim_world_render(sim_world_t *w, int i, uint8_t *img);
#endif
