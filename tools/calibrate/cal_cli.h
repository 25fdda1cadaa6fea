/* cal_cli.h — the command line of handeye-calib-solve, shared by its solve and plan modes. */
#ifndef CAL_CLI_H
#define CAL_CLI_H
#include <stdbool.h>

#include "vs.h"

enum { CAL_EXIT_OK = 0, CAL_EXIT_REFUSED = 1, CAL_EXIT_INPUT = 2 };

typedef struct {
  const char *obsfile, *cameras, *truth, *out, *json, *points, *scene;
  bool intrinsics, fix_tool, plan, have_start, have_box;
  double max_rms, huber, reject;
  double start[7];        /* px py pz qw qx qy qz */
  double box[6];          /* x0 x1 y0 y1 z0 z1, mm */
  double margin, max_trans, max_rot_deg, budget, v, w;  /* < 0: default */
  int poses;              /* 0: default */
} cal_args_t;

typedef struct {
  vs_rig_t rig;
  int size[2][2];         /* (width, height) per camera */
} cal_cams_t;

/* Prints "handeye-calib-solve: <msg>" on stderr, writes {"status": "bad_input", "message"} to
 * --json when given, and returns CAL_EXIT_INPUT. */
int cal_input_error(const cal_args_t *a, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* [<kind>.camera0/1] of path (config/cameras.ini format). 0, or cal_input_error's code. */
int cal_cams_load(cal_cams_t *c, const cal_args_t *a, const char *path, const char *kind);

int cal_run_solve(const cal_args_t *a);
int cal_run_plan(const cal_args_t *a);
#endif
