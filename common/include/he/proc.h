/* he/proc.h — what every handeye process does the same way: its command line, its signals,
 * its heartbeat. The event loop they run on is he/loop.h.
 *
 * Command line (all three executables): --config FILE, --lcm-url URL, --set SECTION.KEY=VALUE
 * (repeatable, overrides a config key), --help, --version; anything else is an error. */
#ifndef HE_PROC_H
#define HE_PROC_H
#include <stdbool.h>
#include <stdint.h>
#include <lcm/lcm.h>

#include "he/log.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HE_VERSION "0.1.0"
#define HE_MAX_OVERRIDES 64
#define HE_DEFAULT_LCM_URL "udpm://239.255.76.67:7667?ttl=0"

typedef struct {
  const char *config_path;                  /* --config, or the default given to he_args_parse */
  const char *lcm_url;                      /* --lcm-url, else $LCM_DEFAULT_URL, else the default */
  const char *overrides[HE_MAX_OVERRIDES];  /* --set values, "section.key=value", argv-owned */
  int noverrides;
  int nextra;                               /* options the process's own parser took */
} he_args_t;

/* Process-specific extra option: called for each argv entry he_args_parse does not know.
 * Returns the number of argv entries consumed (1 to 3), or 0 if the option is unknown. */
typedef int (*he_args_extra_fn)(int argc, char **argv, int i, void *user);

/* The --replay IN OUT option of a process's extra parser: returns 3 (IN and OUT set, argv-owned)
 * if argv[i] is --replay with two values, else 0. */
int he_args_replay(int argc, char **argv, int i, const char **in, const char **out);

/* Parses the common options. usage is printed by --help (and after an error).
 * Returns 0 to go on, 1 when the process should exit 0 (--help, --version printed),
 * -1 on a bad option (a message naming it was printed to stderr; exit 2). */
int he_args_parse(he_args_t *args, int argc, char **argv, const char *process,
                  const char *default_config, const char *usage,
                  he_args_extra_fn extra, void *user);

/* The start of a process's main: he_args_parse, then he_log_init(process, level). Returns -1
 * to go on, else the status main returns (0 after --help or --version, 2 on a bad option). */
int he_main_start(he_args_t *args, int argc, char **argv, const char *process,
                  const char *default_config, const char *usage, he_args_extra_fn extra,
                  void *user, he_log_level_t level);

/* Installs SIGINT/SIGTERM handlers that write to a self-pipe (and SIGPIPE ignored). Returns the
 * read end of the pipe (non-blocking) to put in poll(), or -1 on failure. Call once. */
int he_signals_init(void);
/* true once SIGINT or SIGTERM arrived. */
bool he_signals_stop_requested(void);
/* Drains the self-pipe; returns the last signal number read (0 if none). */
int he_signals_drain(void);

/* Heartbeat publisher (HANDEYE_HEARTBEAT). Caller-owned struct. Each process publishes it from
 * a timer of its event loop (he/loop.h) every HE_HEARTBEAT_PERIOD_US: 4 Hz, since the supervisor
 * calls a process hung after hang_timeout_s without one, and on a lossy network (a datagram in
 * three lost) a 1 Hz heartbeat is missing for 3 s several times an hour; sixteen in a row are
 * not (a 4 s bound at 4 Hz). */
#define HE_HEARTBEAT_PERIOD_US 250000
#define HE_HB_MAX_COUNTERS 16
typedef struct {
  lcm_t *lcm;                               /* not owned */
  char channel[64];
  char process[32];
  int32_t pid;
  int64_t seq;
  int8_t health;                            /* handeye_heartbeat_t HEALTH_* */
  char detail[256];
  int ncounters;
  const char *counter_names[HE_HB_MAX_COUNTERS];  /* static strings, not copied */
  int64_t counter_values[HE_HB_MAX_COUNTERS];
} he_heartbeat_t;

/* prefix: channel prefix (may be NULL). Returns 0, or -1 if the channel name is invalid. */
int he_heartbeat_init(he_heartbeat_t *hb, lcm_t *lcm, const char *prefix, const char *process);
/* Registers a counter; returns its index, or -1 if full. */
int he_heartbeat_counter(he_heartbeat_t *hb, const char *name);
/* Publishes now. Returns 0 or -1. */
int he_heartbeat_publish(he_heartbeat_t *hb);

/* For tests and tools that only receive (the processes run he/loop.h): one lcm_handle if the
 * LCM fd becomes readable within timeout_ms. Returns 1 if a message was handled, 0 on timeout or
 * a signal, -1 on LCM error. Also drains the signal pipe. */
int he_lcm_handle_timeout(lcm_t *lcm, int signal_fd, int timeout_ms);

#ifdef __cplusplus
}
#endif
#endif
