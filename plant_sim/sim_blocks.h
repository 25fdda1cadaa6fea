/* sim_blocks.h — blocks and a parallel gripper as ODE physics: rigid boxes with gravity, friction
 * and contacts on a static table plane and on each other, and two finger boxes on sliders of a
 * palm whose pose is commanded kinematically (the arm's last link, or any path a test moves).
 * Grasping is by contact and friction only: nothing attaches a block to the fingers.
 *
 * Frames and units: world W (mm, rad; ODE runs in metres inside this module). A block's frame B
 * has its origin at the centre of its bottom face and its axes along the block's edges (x, y, z
 * = size_mm[0], [1], [2]; z up when it rests on its bottom face). The gripper frame G has its
 * origin midway between the fingers' inner faces, level with the fingertips; the fingers close
 * along y of G and reach up along +z of G from the tips to the palm: at the arm's q = 0 pose it
 * is the tool frame (docs/plant_sim.md, "Blocks and gripper").
 *
 * The world is the caller's (gravity and its own bodies set by the caller, e.g. the arm's
 * world); this module adds its bodies, geoms, a space and a contact joint group, and removes
 * them in sim_blocks_destroy. ODE must be initialised (dInitODE2) by the caller. The world is
 * ODE's dWorldID, struct dxWorld *, declared here rather than included, so that C++ may include
 * this header inside extern "C". */
#ifndef SIM_BLOCKS_H
#define SIM_BLOCKS_H
#include <stdbool.h>
#include <stddef.h>

#include "sim_math.h"
#include "sim_scene.h"   /* SIM_NAME_MAX */

#define SIM_MAX_BLOCKS 8

typedef struct {
  char name[SIM_NAME_MAX];
  double size_mm[3];     /* edge lengths along x, y, z of B, mm, in (0, 1000] */
  double mass_kg;        /* (0, 100] */
  double mu;             /* Coulomb friction coefficient of its faces, [0, 10] */
  double origin_mm[3];   /* start pose: B's origin (bottom-face centre) in W, mm */
  double yaw_deg;        /* start pose: rotation about W's z, deg (B's z = W's z) */
  double grey;           /* its grey in the images, [0, 255] (default 170; faces shaded) */
} sim_block_params_t;

/* A scene file's physical part: [table] height_mm, mu, and one [block.NAME] per block. */
typedef struct {
  double table_z_mm;     /* the table plane z = table_z_mm in W */
  double table_mu;
  int nblocks;
  sim_block_params_t block[SIM_MAX_BLOCKS];
} sim_blocks_scene_t;

/* Loads the [table] and [block.NAME] sections of path (keys size_mm, mass_kg, mu, origin_mm,
 * yaw_deg, grey; size_mm, mass_kg and origin_mm required). The sections [scene] and [object.NAME]
 * belong to sim_scene_load and are skipped; any other section or key is an error. Returns 0, or
 * -1 with a message naming file, line, section and key in err. */
int sim_blocks_load(sim_blocks_scene_t *s, const char *path, char *err, size_t errlen);

typedef struct {
  double finger_mm[3];   /* each finger box: x (across), y (thickness, the closing direction), z
                            (length, from the tip up to the palm), mm */
  double finger_mass_kg;
  double finger_mu;
  double max_width_mm;   /* the gap between the inner faces when fully open, mm */
  double speed_mmps;     /* each finger's drive speed, mm/s (the gap changes at twice this) */
  double force_n;        /* each finger's drive force limit, N (the squeeze on a held block) */
} sim_gripper_params_t;

/* The built-in gripper: 20 x 8 x 50 mm fingers of 20 g, mu 1, 80 mm open, 25 mm/s, 10 N. */
void sim_gripper_defaults(sim_gripper_params_t *g);

typedef struct {
  double width_mm;       /* the gap between the fingers' inner faces, mm */
  double centre_mm;      /* the gap's centre on G's y axis, mm: the fingers' drives hold the
                          * gap, not its centre, so a held block pushed sideways moves them */
  bool close_cmd;        /* the last command: true = close */
  bool closed;           /* commanded closed and the fingers at rest (on a block or shut) */
  int holding;           /* the block both fingers touch while commanded closed, or -1 */
} sim_gripper_state_t;

typedef struct sim_blocks sim_blocks_t;
struct dxWorld;

/* Builds the blocks of s at their start poses and, when g is not NULL, the gripper fully open
 * with its frame at T_WG0 (mm). Returns NULL on an invalid set (a message is logged).
 * Copies s and g. Owner destroys. */
sim_blocks_t *sim_blocks_create(struct dxWorld *world, const sim_blocks_scene_t *s,
                                const sim_gripper_params_t *g, const sim_tf_t *T_WG0);
void sim_blocks_destroy(sim_blocks_t *b);   /* NULL does nothing; before the world's destruction */

/* The palm pose (mm) to reach at the end of the next step; held until the next call. */
void sim_blocks_palm(sim_blocks_t *b, const sim_tf_t *T_WG);
/* Commands the fingers: close (true) or open (false), at the drive speed and force limit. */
void sim_blocks_grip(sim_blocks_t *b, bool close);

/* One physics step of dt_s: sim_blocks_prepare, dWorldStep, sim_blocks_finish. A world shared
 * with other bodies (the arm's) calls the two halves around its own single dWorldStep instead. */
void sim_blocks_step(sim_blocks_t *b, double dt_s);
/* Before dWorldStep: collision (contacts with the table and between bodies, contact softness
 * from dt_s), the palm's velocity towards its commanded pose, the finger drives. */
void sim_blocks_prepare(sim_blocks_t *b, double dt_s);
/* After dWorldStep: drops the step's contact joints and places the palm exactly. */
void sim_blocks_finish(sim_blocks_t *b);

int sim_blocks_count(const sim_blocks_t *b);   /* NULL: 0 */
const char *sim_blocks_name(const sim_blocks_t *b, int i);
/* Index of the block called name, or -1. */
int sim_blocks_find(const sim_blocks_t *b, const char *name);
/* Block i's pose T_WB (mm) and optional (NULL) velocity of B's origin (mm/s) and angular
 * velocity (rad/s), W. */
void sim_blocks_pose(const sim_blocks_t *b, int i, sim_tf_t *T_WB, double v_mmps[3],
                     double w_radps[3]);
/* The gripper's state and optional (NULL) palm pose T_WG. Without a gripper (or b NULL): width
 * 0, open, holding -1, T_WG the identity. */
void sim_blocks_gripper(const sim_blocks_t *b, sim_gripper_state_t *st, sim_tf_t *T_WG);
#endif
