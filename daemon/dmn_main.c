/* handeyed — the controller daemon: features in, twists out, safety authority (docs/daemon.md). */
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dmn_config.h"
#include "dmn_daemon.h"
#include "dmn_task.h"
#include "he/log.h"
#include "he/proc.h"

static const char usage[] =
    "usage: handeyed [--config FILE] [--lcm-url URL] [--set SECTION.KEY=VALUE]...\n"
    "                [--help-config] [--check-task FILE] [--replay IN OUT] [--help] [--version]\n"
    "  --config FILE       configuration (default config/handeyed.ini)\n"
    "  --set S.K=V         override one key (also nominal.cameraN.KEY for the camera file)\n"
    "  --help-config       print every configuration key with its range and default\n"
    "  --check-task FILE   parse a task file, print its steps, exit 0 if valid\n"
    "  --replay IN OUT     deterministic replay: the inputs of the LCM log IN (FEATURES,\n"
    "                      ARM_STATE, SKILL) at their recorded times, one cycle at each\n"
    "                      recorded STATUS's cycle time; outputs written to the log OUT;\n"
    "                      exits 0 at IN's end (--lcm-url is not used; docs/daemon.md)\n";

typedef struct {
  bool help_config;
  const char *check_task;
  const char *replay_in, *replay_out;
} extra_t;

static int extra_opt(int argc, char **argv, int i, void *user)
{
  extra_t *x = user;
  if (!strcmp(argv[i], "--help-config")) {
    x->help_config = true;
    return 1;
  }
  if (!strcmp(argv[i], "--check-task")) {
    if (i + 1 >= argc) return 0;
    x->check_task = argv[i + 1];
    return 2;
  }
  return he_args_replay(argc, argv, i, &x->replay_in, &x->replay_out);
}

static int check_task(const char *path)
{
  static dmn_task_t task;
  char err[512];
  if (dmn_task_load(&task, path, err, sizeof err) != 0) {
    fprintf(stderr, "handeyed: %s\n", err);
    return 1;
  }
  printf("task '%s': %d step%s, repeat %d\n", task.name, task.nsteps,
         task.nsteps == 1 ? "" : "s", task.repeat);
  for (int i = 0; i < task.nsteps; i++) {
    const dmn_step_t *s = &task.step[i];
    printf("  %2d %-16s %-11s", i + 1, s->name,
           s->gripper ? (s->gripper == HANDEYE_GRIPPER_COMMAND_T_CMD_CLOSE ? "gripper close"
                                                                        : "gripper open")
                      : dmn_skill_name(s->skill));
    for (int r = 0; r < DMN_NROLES; r++)
      if (s->role[r][0]) printf(" %s=%s", dmn_role_name((dmn_role_t)r), s->role[r]);
    for (int k = 0; k < s->nsetpoints; k++)
      printf(" [%s d1=%g d2=%g]", s->setpoint[k].name, s->setpoint[k].d1, s->setpoint[k].d2);
    printf("\n");
  }
  return 0;
}

int main(int argc, char **argv)
{
  he_args_t args;
  extra_t x = {0};
  int st = he_main_start(&args, argc, argv, "handeyed", "config/handeyed.ini", usage, extra_opt,
                         &x, HE_LOG_INFO);
  if (st >= 0) return st;
  if (x.help_config) {
    dmn_config_print();
    return 0;
  }
  if (x.check_task) return check_task(x.check_task);

  static dmn_settings_t set;
  static dmn_daemon_t d;
  char err[768];
  if (dmn_settings_load(&set, args.config_path, args.overrides, args.noverrides, err,
                        sizeof err) != 0) {
    he_error("bad configuration: %s", err);
    return 2;
  }
  int rc = 1;
  if (he_signals_init() < 0) {   /* the replay stops on a signal too */
    he_error("cannot install signal handlers");
    return 1;
  }
  char url[4200];
  if (x.replay_in)   /* the outputs: a log; the inputs are read by dmn_daemon_replay */
    snprintf(url, sizeof url, "file://%s?mode=w", x.replay_out);
  else
    snprintf(url, sizeof url, "%s", args.lcm_url);
  lcm_t *lcm = lcm_create(url);
  if (!lcm) {
    if (x.replay_in) he_error("replay: cannot write the log %s", x.replay_out);
    else he_error("cannot join LCM at %s", url);
    return 1;
  }
  if (dmn_daemon_init(&d, &set, lcm, err, sizeof err) != 0) {
    he_error("cannot start: %s", err);
    goto out_lcm;
  }
  he_info("started: LCM %s, %s mode, %.1f Hz, cameras %s, prefix '%s'", url,
          set.c.mode == DMN_MODE_STATIC ? "static" : "dynamic", set.c.rate_hz,
          set.cameras_path, set.c.channel_prefix);
  if (x.replay_in) {
    int64_t n = dmn_daemon_replay(&d, x.replay_in, err, sizeof err);
    if (n < 0) he_error("replay: %s", err);
    else he_info("replay: %lld cycles from %s written to %s", (long long)n, x.replay_in,
                 x.replay_out);
    rc = n < 0 || d.publish_errors ? 1 : 0;
  } else {
    rc = dmn_daemon_run(&d) == 0 ? 0 : 1;
  }
  dmn_daemon_fini(&d);
out_lcm:
  lcm_destroy(lcm);
  return rc;
}
