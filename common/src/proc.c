#include "he/proc.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/channels.h"
#include "he/time.h"
#include "lcmtypes/handeye_heartbeat_t.h"

/* a is option name, as "--opt" or "--opt=value" (keylen: the part before '='). */
static bool opt_is(const char *a, size_t keylen, const char *name)
{
  return keylen == strlen(name) && !strncmp(a, name, keylen);
}

/* The value of the option argv[*i]: after its '=', else the next entry (*i moves on). NULL,
 * with the error printed, if there is none. */
static const char *opt_value(int argc, char **argv, int *i, const char *eq, const char *process,
                             const char *usage)
{
  if (eq) return eq + 1;
  if (*i + 1 < argc) return argv[++*i];
  fprintf(stderr, "%s: option %s needs a value\n%s", process, argv[*i], usage);
  return NULL;
}

/* --config, --lcm-url or --set (name) with its value. Returns 0, or -1 (printed). */
static int common_value(he_args_t *args, const char *name, const char *val, const char *process)
{
  if (!strcmp(name, "--config")) {
    args->config_path = val;
  } else if (!strcmp(name, "--lcm-url")) {
    if (!*val) {
      fprintf(stderr, "%s: --lcm-url is empty\n", process);
      return -1;
    }
    args->lcm_url = val;
  } else if (!strchr(val, '=') || !strchr(val, '.')) {
    fprintf(stderr, "%s: --set %s: expected SECTION.KEY=VALUE\n", process, val);
    return -1;
  } else if (args->noverrides >= HE_MAX_OVERRIDES) {
    fprintf(stderr, "%s: more than %d --set options\n", process, HE_MAX_OVERRIDES);
    return -1;
  } else {
    args->overrides[args->noverrides++] = val;
  }
  return 0;
}

int he_args_parse(he_args_t *args, int argc, char **argv, const char *process,
                  const char *default_config, const char *usage,
                  he_args_extra_fn extra, void *user)
{
  memset(args, 0, sizeof *args);
  args->config_path = default_config;
  args->lcm_url = getenv("LCM_DEFAULT_URL");
  if (!args->lcm_url || !*args->lcm_url) args->lcm_url = HE_DEFAULT_LCM_URL;
  static const char *const with_value[] = {"--config", "--lcm-url", "--set"};

  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    /* accept both "--opt value" and "--opt=value" */
    const char *eq = strchr(a, '=');
    size_t keylen = eq ? (size_t)(eq - a) : strlen(a);
    if (opt_is(a, keylen, "--help") || opt_is(a, keylen, "-h")) {
      fputs(usage, stdout);
      return 1;
    }
    if (opt_is(a, keylen, "--version")) {
      printf("%s %s\n", process, HE_VERSION);
      return 1;
    }
    const char *name = NULL;
    for (size_t k = 0; k < sizeof with_value / sizeof *with_value; k++)
      if (opt_is(a, keylen, with_value[k])) name = with_value[k];
    if (name) {
      const char *val = opt_value(argc, argv, &i, eq, process, usage);
      if (!val || common_value(args, name, val, process) != 0) return -1;
      continue;
    }
    int used = extra ? extra(argc, argv, i, user) : 0;
    if (used <= 0) {
      fprintf(stderr, "%s: unknown option '%s' (see --help)\n", process, a);
      return -1;
    }
    args->nextra++;
    i += used - 1;
  }
  return 0;
}

int he_main_start(he_args_t *args, int argc, char **argv, const char *process,
                  const char *default_config, const char *usage, he_args_extra_fn extra,
                  void *user, he_log_level_t level)
{
  int r = he_args_parse(args, argc, argv, process, default_config, usage, extra, user);
  if (r != 0) return r > 0 ? 0 : 2;
  he_log_init(process, level);
  return -1;
}

int he_args_replay(int argc, char **argv, int i, const char **in, const char **out)
{
  if (strcmp(argv[i], "--replay") != 0 || i + 2 >= argc) return 0;
  *in = argv[i + 1];
  *out = argv[i + 2];
  return 3;
}

static int g_sigpipe[2] = {-1, -1};
static volatile sig_atomic_t g_stop = 0;

static void on_signal(int sig)
{
  int saved = errno;
  g_stop = 1;
  unsigned char b = (unsigned char)sig;
  if (g_sigpipe[1] >= 0) {
    ssize_t r = write(g_sigpipe[1], &b, 1);
    (void)r;
  }
  errno = saved;
}

int he_signals_init(void)
{
  if (g_sigpipe[0] >= 0) return g_sigpipe[0];
  if (pipe2(g_sigpipe, O_NONBLOCK | O_CLOEXEC) != 0) return -1;
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  if (sigaction(SIGINT, &sa, NULL) != 0 || sigaction(SIGTERM, &sa, NULL) != 0) return -1;
  signal(SIGPIPE, SIG_IGN);
  return g_sigpipe[0];
}

bool he_signals_stop_requested(void) { return g_stop != 0; }

int he_signals_drain(void)
{
  int last = 0;
  unsigned char buf[16];
  ssize_t r;
  if (g_sigpipe[0] < 0) return 0;
  while ((r = read(g_sigpipe[0], buf, sizeof buf)) > 0) last = buf[r - 1];
  return last;
}

int he_heartbeat_init(he_heartbeat_t *hb, lcm_t *lcm, const char *prefix, const char *process)
{
  memset(hb, 0, sizeof *hb);
  hb->lcm = lcm;
  if (he_channel_name(hb->channel, sizeof hb->channel, prefix, HE_CHANNEL_HEARTBEAT) != 0)
    return -1;
  snprintf(hb->process, sizeof hb->process, "%s", process);
  hb->pid = (int32_t)getpid();
  hb->health = HANDEYE_HEARTBEAT_T_HEALTH_OK;
  return 0;
}

int he_heartbeat_counter(he_heartbeat_t *hb, const char *name)
{
  if (hb->ncounters >= HE_HB_MAX_COUNTERS) return -1;
  hb->counter_names[hb->ncounters] = name;
  hb->counter_values[hb->ncounters] = 0;
  return hb->ncounters++;
}

int he_heartbeat_publish(he_heartbeat_t *hb)
{
  handeye_heartbeat_t m;
  memset(&m, 0, sizeof m);
  m.utime = he_utime_now();
  m.seq = hb->seq++;
  m.process = hb->process;
  m.pid = hb->pid;
  m.health = hb->health;
  m.detail = hb->detail;
  m.ncounters = hb->ncounters;
  m.counter_names = (char **)hb->counter_names;
  m.counter_values = hb->counter_values;
  return handeye_heartbeat_t_publish(hb->lcm, hb->channel, &m) == 0 ? 0 : -1;
}

int he_lcm_handle_timeout(lcm_t *lcm, int signal_fd, int timeout_ms)
{
  struct pollfd fds[2];
  int nfds = 0;
  fds[nfds].fd = lcm_get_fileno(lcm);
  fds[nfds++].events = POLLIN;
  if (signal_fd >= 0) {
    fds[nfds].fd = signal_fd;
    fds[nfds++].events = POLLIN;
  }
  int r = poll(fds, (nfds_t)nfds, timeout_ms);
  if (r < 0) return errno == EINTR ? 0 : -1;
  if (nfds == 2 && (fds[1].revents & POLLIN)) he_signals_drain();
  if (fds[0].revents & POLLIN) return lcm_handle(lcm) == 0 ? 1 : -1;
  return 0;
}
