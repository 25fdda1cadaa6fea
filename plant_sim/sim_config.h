/* sim_config.h — handeye-plant's own configuration (config/plant.ini): the simulation's rates
 * and files, the gripper, the arm, its controller and the image settings. Angles are degrees in the file
 * (the user's edge) and radians in sim_config_t after sim_config_load. */
#ifndef SIM_CONFIG_H
#define SIM_CONFIG_H
#include <stdbool.h>
#include <stddef.h>

#include "sim_arm.h"
#include "sim_blocks.h"
#include "sim_camera.h"
#include "sim_ctrl.h"

#define SIM_MAX_DELAY_FRAMES 10

enum { SIM_GRIPPER_NONE = 0, SIM_GRIPPER_PARALLEL = 1 };   /* [sim] gripper */

typedef struct {
  /* [sim] */
  bool headless;               /* no rendering, run at headless_speed */
  bool publish_truth;          /* HANDEYE_SIM_TRUTH on (scoring only; nothing controls with it) */
  double speed;                /* real-time factor when rendering (1 = real time) */
  double headless_speed;       /* real-time factor when headless (0 = as fast as possible) */
  int physics_hz;
  int image_hz, state_hz, truth_hz;
  char channel_prefix[33];
  char cameras_path[256];
  char scene_path[256];
  char source[64];
  char images_lcm_url[256];    /* HANDEYE_IMAGES on this LCM URL; "" = the bus (--lcm-url) */
  int seed;
  int gripper;                 /* SIM_GRIPPER_*: the tool's gripper */
  /* [gripper] (used when gripper is SIM_GRIPPER_PARALLEL) */
  sim_gripper_params_t grip;
  /* [arm] (converted to rad / mm in arm) */
  double axis[SIM_NJ * 3], point_mm[SIM_NJ * 3], tool0_mm[3];
  double mass_kg[SIM_NJ], fmax_nm[SIM_NJ], vmax_dps[SIM_NJ], amax_dps2[SIM_NJ];
  double qmin_deg[SIM_NJ], qmax_deg[SIM_NJ], home_deg[SIM_NJ];
  double gravity_mmps2;
  double backlash_deg;
  sim_arm_params_t arm;
  /* [control] */
  double deadman_ms;
  double err_clamp_deg;
  double done_tol_deg;
  sim_ctrl_params_t ctrl;
  /* [camera] */
  sim_render_params_t render;
  int frame_delay;
} sim_config_t;

/* Loads path (NULL = built-in defaults only) and the overrides that belong to plant.ini
 * (sections sim, gripper, arm, control, camera; others are left to the cameras and scene loaders).
 * Returns 0, or -1 with a message naming file, line and key in err. */
int sim_config_load(sim_config_t *c, const char *path, const char *const *overrides,
                    int noverrides, char *err, size_t errlen);
/* Prints every key with its type, range, default and help. */
void sim_config_print(void);
#endif
