/* sim_scene.h — the objects the cameras see (config/scene.ini): flat rectangular plates, each
 * fixed in the world or held by the tool, each with named corners and edges.
 *
 * A plate's frame: origin at the centre of its front face, x = the face normal (towards the
 * cameras), y = width (left to right as the cameras see it), z = height (bottom to top). Its
 * corners are <name>.bl, .br, .tr, .tl (W positions in mm at the front face) and its edges
 * <name>.bottom (bl->br), .right (br->tr), .top (tl->tr), .left (bl->tl). Only the front face is
 * rendered (the 3 mm thickness of a disk is below a pixel at the lab's distances). */
#ifndef SIM_SCENE_H
#define SIM_SCENE_H
#include <stdbool.h>
#include <stddef.h>

#include "sim_math.h"

#define SIM_MAX_OBJECTS 16
#define SIM_NAME_MAX 32

enum { SIM_ATTACH_WORLD = 0, SIM_ATTACH_TOOL = 1 };
enum { SIM_BL = 0, SIM_BR = 1, SIM_TR = 2, SIM_TL = 3 };   /* corner order: counter-clockwise seen from +x */

typedef struct {
  char name[SIM_NAME_MAX];
  int attach;                  /* SIM_ATTACH_* */
  double width_mm, height_mm, thickness_mm;
  double origin_mm[3];         /* front-face centre in the parent frame (W or tool), mm */
  double rpy_deg[3];           /* orientation in the parent frame: Rz(yaw) Ry(pitch) Rx(roll), deg */
  double grey;                 /* face brightness, grey levels */
  bool named;                  /* publish its corners and edges in SIM_TRUTH */
  sim_tf_t T_parent;           /* derived from origin_mm, rpy_deg */
} sim_object_t;

typedef struct {
  double background;           /* image background, grey levels */
  int nobj;
  sim_object_t obj[SIM_MAX_OBJECTS];
} sim_scene_t;

/* Loads path ([scene] background plus one [object.NAME] section per plate; overrides
 * "scene.KEY=V" or "object.NAME.KEY=V"). The sections [table] and [block.NAME] belong to
 * sim_blocks_load and are skipped. Returns 0, or -1 with a message naming file, line
 * and key in err. */
int sim_scene_load(sim_scene_t *s, const char *path, const char *const *overrides, int noverrides,
                   char *err, size_t errlen);

/* World pose of object i given the tool pose T_WT. */
void sim_scene_object_pose(const sim_scene_t *s, int i, const sim_tf_t *T_WT, sim_tf_t *T_WO);
/* The four front-face corners of object i in W (mm), order SIM_BL, SIM_BR, SIM_TR, SIM_TL. */
void sim_scene_corners(const sim_scene_t *s, int i, const sim_tf_t *T_WT, double c[4][3]);
/* Finds a named point ("target.tr") at the pose T_WT: 0 and its W position, or -1. */
int sim_scene_point(const sim_scene_t *s, const char *name, const sim_tf_t *T_WT, double p[3]);

/* All named points / lines (corners and edges of named objects): fills up to max entries and
 * returns the count. Names are written into names[k] (SIM_NAME_MAX * 2 chars each). */
#define SIM_FULLNAME_MAX (2 * SIM_NAME_MAX)
int sim_scene_points(const sim_scene_t *s, const sim_tf_t *T_WT, char names[][SIM_FULLNAME_MAX],
                     double p[][3], int max);
int sim_scene_lines(const sim_scene_t *s, const sim_tf_t *T_WT, char names[][SIM_FULLNAME_MAX],
                    double d[][3], double v[][3], int max);
#endif
