/* he/log.h — the one small logging module of every handeye process.
 *
 * One line per event on stderr: "2026-12-12T20:50:01.123Z handeyed INFO message".
 * Log transitions, not every tick. Thread-safe (one fprintf per line). */
#ifndef HE_LOG_H
#define HE_LOG_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { HE_LOG_DEBUG = 0, HE_LOG_INFO = 1, HE_LOG_WARN = 2, HE_LOG_ERROR = 3 } he_log_level_t;

/* Sets the process name printed on every line (copied; <= 31 chars kept) and the minimum level.
 * The level can also come from the environment: HANDEYE_LOG=debug|info|warn|error. */
void he_log_init(const char *process, he_log_level_t min_level);

/* printf-style; a trailing newline is added. */
void he_log(he_log_level_t level, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#define he_debug(...) he_log(HE_LOG_DEBUG, __VA_ARGS__)
#define he_info(...)  he_log(HE_LOG_INFO, __VA_ARGS__)
#define he_warn(...)  he_log(HE_LOG_WARN, __VA_ARGS__)
#define he_error(...) he_log(HE_LOG_ERROR, __VA_ARGS__)

#ifdef __cplusplus
}
#endif
#endif
