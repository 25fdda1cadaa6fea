#include "he/log.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/time.h>
#include <time.h>

static char g_process[32] = "handeye";
static he_log_level_t g_min = HE_LOG_INFO;

void he_log_init(const char *process, he_log_level_t min_level)
{
  if (process) {
    strncpy(g_process, process, sizeof g_process - 1);
    g_process[sizeof g_process - 1] = '\0';
  }
  g_min = min_level;
  const char *env = getenv("HANDEYE_LOG");
  if (env) {
    if (!strcasecmp(env, "debug")) g_min = HE_LOG_DEBUG;
    else if (!strcasecmp(env, "info")) g_min = HE_LOG_INFO;
    else if (!strcasecmp(env, "warn")) g_min = HE_LOG_WARN;
    else if (!strcasecmp(env, "error")) g_min = HE_LOG_ERROR;
  }
}

void he_log(he_log_level_t level, const char *fmt, ...)
{
  static const char *names[] = {"DEBUG", "INFO", "WARN", "ERROR"};
  if (level < g_min) return;
  if ((int)level < 0 || level > HE_LOG_ERROR) level = HE_LOG_ERROR;

  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);

  struct timeval tv;
  gettimeofday(&tv, NULL);
  struct tm tm;
  gmtime_r(&tv.tv_sec, &tm);
  char stamp[32];
  strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%S", &tm);
  /* one fprintf so that lines from several threads never interleave */
  fprintf(stderr, "%s.%03ldZ %s %s %s\n", stamp, (long)(tv.tv_usec / 1000), g_process,
          names[level], msg);
}
