/* he/loop.h — the event loop every handeye process runs on: file descriptors (LCM's, others),
 * timers on the monotonic clock, SIGINT/SIGTERM through the self-pipe of he/proc.h, and the
 * lateness bookkeeping of every timer fire (how late it ran, the credit a caller may give for
 * it, and whether the wait before it was a stall of the whole host).
 *
 * One iteration: the hook before the wait, poll() until the earliest timer is due (or an fd is
 * readable), then one callback per readable fd, then every timer that is due, earliest first.
 * Nothing allocates after he_loop_create; a callback may add, arm or disarm timers and stop the
 * loop.
 *
 * Lateness: a fire's late_us is now - due, where due is the timer's first expiry not served on
 * time. Its credit_us is late_us capped at the timer's late_cap_us (the lateness a caller may
 * excuse: an input's age judged at the due time, never by more than the cap).
 *
 * Freeze: a wake-up after the wait later than asked by stall_us = the overshoot less the time
 * the process spent runnable but not running meanwhile (its run queue delay, from
 * /proc/self/schedstat): CPU contention makes a process wait on the run queue, a host that
 * stopped every process does not. A stall of at least freeze_min_us is a freeze; its credit is
 * the stall capped at freeze_cap_us. Ordinary lateness is never counted as a freeze.
 *
 * The loop is caller-owned through he_loop_create / he_loop_destroy (heap); not thread-safe. */
#ifndef HE_LOOP_H
#define HE_LOOP_H
#include <lcm/lcm.h>
#include <poll.h>
#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HE_LOOP_MAX_FDS 8
#define HE_LOOP_MAX_TIMERS 8
#define HE_LOOP_NEVER INT64_MAX          /* a disarmed timer's due time */

typedef struct he_loop he_loop_t;

/* The clocks and the wait, injectable for tests (he_loop_create(NULL): the system's). */
typedef struct {
  int64_t (*mono_us)(void *ctx);        /* monotonic now, us */
  int64_t (*run_delay_us)(void *ctx);   /* time runnable but not running so far, us; may be NULL
                                         * (then every overshoot counts as a stall) */
  int (*poll)(struct pollfd *fds, nfds_t nfds, int64_t timeout_us, void *ctx);  /* poll(2)
                                         * semantics, timeout_us < 0: no timeout */
  void *ctx;
} he_loop_clock_t;

/* One timer fire. */
typedef struct {
  int64_t due_us;                       /* the expiry served (first one not served on time) */
  int64_t now_us;                       /* when the callback runs */
  int64_t late_us;                      /* now - due, >= 0 */
  int64_t credit_us;                    /* late_us capped at the timer's late_cap_us */
  int64_t missed;                       /* periods skipped (skip timers) */
  bool resynced;                        /* late by more than resync_us: the timer's schedule
                                         * restarts from now (late_us is the gap dropped) */
  int64_t freeze_us;                    /* freeze credit of the wait before this fire, capped
                                         * (0: no freeze) */
} he_loop_fire_t;

typedef void (*he_loop_fd_fn)(he_loop_t *loop, int fd, void *user);
typedef void (*he_loop_timer_fn)(he_loop_t *loop, const he_loop_fire_t *fire, void *user);
typedef void (*he_loop_hook_fn)(he_loop_t *loop, void *user);

/* How a periodic timer keeps its schedule. period_us 0: a one-shot (armed by he_loop_timer_at)
 * unless catch_up, then it fires on every iteration. */
typedef struct {
  int64_t period_us;
  bool catch_up;                        /* false: skip the missed periods (one fire, the next
                                         * expiry after now, like a timerfd); true: fire once per
                                         * period, back to back, until on time again */
  int64_t resync_us;                    /* late by more than this: restart the schedule from
                                         * now (0 = never) */
  int64_t late_cap_us;                  /* cap of the lateness credit (0 = no credit) */
} he_loop_timer_cfg_t;

/* Counters over the loop's life. */
typedef struct {
  int64_t iterations;
  int64_t fires;                        /* timer callbacks run */
  int64_t late_fires;                   /* fires with late_us > 0 */
  int64_t late_max_us;                  /* largest late_us of a fire */
  int64_t resyncs;
  int64_t freezes;                      /* waits that overshot by >= freeze_min_us of stall */
  int64_t frozen_us;                    /* sum of the capped freeze credits */
} he_loop_stats_t;

/* clock NULL: CLOCK_MONOTONIC, /proc/self/schedstat and ppoll. Returns NULL if out of memory. */
he_loop_t *he_loop_create(const he_loop_clock_t *clock);
/* Frees the loop (not the fds). NULL does nothing. */
void he_loop_destroy(he_loop_t *loop);

/* Calls fn whenever fd is readable. Returns 0, or -1 when full. */
int he_loop_add_fd(he_loop_t *loop, int fd, he_loop_fd_fn fn, void *user);

/* Watches an LCM instance (not owned): one lcm_handle per wake-up that finds it readable; an LCM
 * error is logged and stops the loop (he_loop_run returns -1). Returns 0, or -1 when full. */
int he_loop_add_lcm(he_loop_t *loop, lcm_t *lcm);

/* Handles every LCM message already waiting, without blocking (before a cycle that must see
 * all of them). Returns the number handled, or -1 on an LCM error. */
int he_lcm_drain(lcm_t *lcm);

/* Installs the SIGINT/SIGTERM handlers (he_signals_init) and watches their pipe: a signal
 * stops the loop (he_loop_run returns 0). Returns 0 or -1. */
int he_loop_add_signals(he_loop_t *loop);

/* Adds a timer; the first expiry is at first_due_us (monotonic us; HE_LOOP_NEVER: disarmed).
 * Returns its id (>= 0), or -1 when full or cfg is invalid. */
int he_loop_add_timer(he_loop_t *loop, const he_loop_timer_cfg_t *cfg, int64_t first_due_us,
                      he_loop_timer_fn fn, void *user);
/* Sets a timer's next expiry (HE_LOOP_NEVER disarms it). */
void he_loop_timer_at(he_loop_t *loop, int id, int64_t due_us);
/* The timer's next expiry (HE_LOOP_NEVER when disarmed). */
int64_t he_loop_timer_due(const he_loop_t *loop, int id);

/* Freeze detection: a stall of at least min_us is a freeze, credited at most cap_us. Off (0, 0)
 * until set. The processes use HE_LOOP_FREEZE_MIN_US / HE_LOOP_FREEZE_CAP_US: a stall above
 * every scheduling delay of a loaded host, and at most one staleness bound of the daemon (a
 * process stopped for longer has failed, whatever stopped it). */
#define HE_LOOP_FREEZE_MIN_US 40000
#define HE_LOOP_FREEZE_CAP_US 250000
void he_loop_set_freeze(he_loop_t *loop, int64_t min_us, int64_t cap_us);

/* fn runs at the start of every iteration, before the wait (to re-arm deadline timers). */
void he_loop_set_before_wait(he_loop_t *loop, he_loop_hook_fn fn, void *user);

/* Stops the loop after the current callback; he_loop_run returns rc. */
void he_loop_stop(he_loop_t *loop, int rc);

/* Runs iterations until he_loop_stop or a signal. Returns the rc given to he_loop_stop, 0 after
 * a signal, -1 if poll failed. */
int he_loop_run(he_loop_t *loop);
/* One iteration, waiting at most max_wait_us (< 0: until a timer or an fd). Returns 1 if the
 * loop is stopped, 0 to go on, -1 if poll failed. */
int he_loop_run_once(he_loop_t *loop, int64_t max_wait_us);

/* The loop's monotonic now, us. */
int64_t he_loop_now(const he_loop_t *loop);
const he_loop_stats_t *he_loop_stats(const he_loop_t *loop);

/* An age judged at the due time: age less the credit, the credit capped at cap_us; INT64_MAX
 * (never) stays. */
int64_t he_loop_age_at_due(int64_t age_us, int64_t credit_us, int64_t cap_us);

#ifdef __cplusplus
}
#endif
#endif
