// handeye-tracker — process skeleton: joins LCM, publishes HEARTBEAT at 1 Hz, exits 0 on
// SIGINT/SIGTERM.
#include <lcm/lcm.h>

#include "he/log.h"
#include "he/proc.h"

static const char usage[] =
    "usage: handeye-tracker [--config FILE] [--lcm-url URL] [--set SECTION.KEY=VALUE]... [--help] [--version]\n";

int main(int argc, char **argv)
{
  he_args_t args;
  int r = he_args_parse(&args, argc, argv, "handeye-tracker", nullptr, usage, nullptr, nullptr);
  if (r != 0) return r > 0 ? 0 : 2;
  he_log_init("handeye-tracker", HE_LOG_INFO);

  int sigfd = he_signals_init();
  lcm_t *lcm = lcm_create(args.lcm_url);
  if (sigfd < 0 || !lcm) {
    he_error("cannot join LCM at %s", args.lcm_url);
    return 1;
  }
  he_heartbeat_t hb;
  he_heartbeat_init(&hb, lcm, nullptr, "handeye-tracker");
  he_info("started, LCM %s", args.lcm_url);
  while (!he_signals_stop_requested()) {
    he_heartbeat_poll(&hb);
    if (he_lcm_handle_timeout(lcm, sigfd, 100) < 0) break;
  }
  he_info("stopping");
  lcm_destroy(lcm);
  return 0;
}
