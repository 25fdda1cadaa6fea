/* sim_cavity.h — slots as static walls the held tool plate cannot pass: a cavity of the scene
 * ([cavity.NAME]) is an open box cut into solid matter, its mouth a rectangle in the x-y plane of
 * its frame C, entered along −z of C (C = W turned by rpy_deg: downwards when not turned). Five
 * static ODE box geoms surround it (front and back lips, left and right walls, the floor); the
 * tool's plate (a [object.NAME] attached to the tool, a
 * box of its width, height and thickness behind its front face) is tested against them at the
 * arm's true tool pose. The arm is driven, not pushed by contacts: a penetration is reported as
 * a jam and the caller (sim_world) stops the arm there (docs/plant_sim.md, "Cavities").
 *
 * Frames and units: W, mm (ODE's collision tests run on the mm values; no body is made). */
#ifndef SIM_CAVITY_H
#define SIM_CAVITY_H
#include <stdbool.h>
#include <stddef.h>

#include "sim_math.h"
#include "sim_scene.h"   /* SIM_NAME_MAX, SIM_FULLNAME_MAX, the tool's plate */

#define SIM_MAX_CAVITIES 4
#define SIM_CAVITY_WALLS 5          /* front, back, left, right, floor */
#define SIM_CAVITY_TOL_MM 0.01      /* a penetration deeper than this is a contact */

typedef struct {
  char name[SIM_NAME_MAX];
  double mouth_mm[3];    /* centre of the mouth (the cavity's top face): C's origin, W, mm */
  double rpy_deg[3];     /* C's orientation in W: Rz(yaw) Ry(pitch) Rx(roll), deg (default 0) */
  double size_mm[3];     /* the opening along x (gap), y (width) and its depth down z of C, mm,
                            each in (0, 1000] */
  double wall_mm;        /* thickness of the solid around it, mm, (0, 1000] (default 20) */
  char tool[SIM_NAME_MAX];   /* the tool plate that collides with it (default "tool") */
} sim_cavity_params_t;

/* A scene file's cavities: one [cavity.NAME] section each. */
typedef struct {
  int ncav;
  sim_cavity_params_t cav[SIM_MAX_CAVITIES];
} sim_cavities_scene_t;

/* Loads the [cavity.NAME] sections of path (keys mouth_mm, size_mm required; rpy_deg, wall_mm,
 * tool).
 * Every other section is skipped (sim_scene's and sim_blocks'); an unknown key, a value out of
 * range or given twice, a missing key is an error. Returns 0, or -1 with a message naming file,
 * section and key in err. */
int sim_cavities_load(sim_cavities_scene_t *s, const char *path, char *err, size_t errlen);

typedef struct sim_cavities sim_cavities_t;

/* The walls of every cavity of s, each tested against its tool plate of scene (which must
 * exist and be attached to the tool). Returns NULL with a message in err when a plate is
 * missing, or when s has no cavity (nothing to test: err is then ""). Owner destroys. */
sim_cavities_t *sim_cavities_create(const sim_cavities_scene_t *s, const sim_scene_t *scene,
                                    char *err, size_t errlen);
void sim_cavities_destroy(sim_cavities_t *c);   /* NULL does nothing */

typedef struct {
  char wall[SIM_FULLNAME_MAX];   /* "CAVITY.WALL", e.g. "slot.left" */
  double depth_mm;               /* the deepest penetration found, mm */
} sim_cavity_contact_t;

/* Tests the tool plates at the tool pose T_WT against every wall. Returns true, with the wall
 * penetrated deepest in out (may be NULL), when a plate is inside a wall by more than
 * SIM_CAVITY_TOL_MM; false for NULL c. */
bool sim_cavities_contact(sim_cavities_t *c, const sim_tf_t *T_WT, sim_cavity_contact_t *out);
#endif
