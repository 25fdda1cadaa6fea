#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "he/loop.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <fcntl.h>
#include <unistd.h>

#include "he/log.h"
#include "he/proc.h"
#include "he/time.h"

typedef struct {
  int fd;
  he_loop_fd_fn fn;
  void *user;
  bool signals;                  /* the signal self-pipe: drain and stop */
} loop_fd_t;

typedef struct {
  he_loop_timer_cfg_t cfg;
  int64_t due_us;
  he_loop_timer_fn fn;
  void *user;
} loop_timer_t;

struct he_loop {
  he_loop_clock_t clock;
  loop_fd_t fd[HE_LOOP_MAX_FDS];
  int nfd;
  loop_timer_t timer[HE_LOOP_MAX_TIMERS];
  int ntimer;
  int64_t freeze_min_us, freeze_cap_us;
  int64_t freeze_us;             /* the credit of the last wait's freeze (0: none) */
  he_loop_hook_fn before_wait;
  void *before_wait_user;
  bool stopped;
  int rc;
  he_loop_stats_t stats;
  int schedstat_fd;              /* the system clock's /proc/self/schedstat, or -1 */
};

/* ---- the system's clocks ------------------------------------------------------------- */

static int64_t sys_mono_us(void *ctx)
{
  (void)ctx;
  return he_mono_us();
}

/* The second field of /proc/self/schedstat: ns spent on a run queue, waiting for a CPU. The
 * file stays open (ctx: its fd); it is read only around a timed wait with freeze detection on. */
static int64_t sys_run_delay_us(void *ctx)
{
  int *fd = ctx;
  if (*fd < 0) *fd = open("/proc/self/schedstat", O_RDONLY | O_CLOEXEC);
  char buf[96];
  ssize_t n = *fd >= 0 ? pread(*fd, buf, sizeof buf - 1, 0) : -1;
  if (n <= 0) return 0;
  buf[n] = 0;
  unsigned long long run_ns = 0, wait_ns = 0;
  return sscanf(buf, "%llu %llu", &run_ns, &wait_ns) == 2 ? (int64_t)(wait_ns / 1000) : 0;
}

static int sys_poll(struct pollfd *fds, nfds_t nfds, int64_t timeout_us, void *ctx)
{
  (void)ctx;
  struct timespec ts = {timeout_us / 1000000, (timeout_us % 1000000) * 1000};
  return ppoll(fds, nfds, timeout_us < 0 ? NULL : &ts, NULL);
}

/* ---- set-up ---------------------------------------------------------------------------- */

he_loop_t *he_loop_create(const he_loop_clock_t *clock)
{
  he_loop_t *l = calloc(1, sizeof *l);
  if (!l) return NULL;
  l->schedstat_fd = -1;
  if (clock) {
    l->clock = *clock;
  } else {
    l->clock.run_delay_us = sys_run_delay_us;
    l->clock.ctx = &l->schedstat_fd;
  }
  if (!l->clock.mono_us) l->clock.mono_us = sys_mono_us;
  if (!l->clock.poll) l->clock.poll = sys_poll;
  return l;
}

void he_loop_destroy(he_loop_t *loop)
{
  if (!loop) return;
  if (loop->schedstat_fd >= 0) close(loop->schedstat_fd);
  free(loop);
}

int he_loop_add_fd(he_loop_t *loop, int fd, he_loop_fd_fn fn, void *user)
{
  if (fd < 0 || loop->nfd == HE_LOOP_MAX_FDS) return -1;
  loop->fd[loop->nfd++] = (loop_fd_t){.fd = fd, .fn = fn, .user = user};
  return 0;
}

static void on_lcm(he_loop_t *loop, int fd, void *user)
{
  (void)fd;
  if (lcm_handle(user) != 0) {
    he_error("LCM receive failed");
    he_loop_stop(loop, -1);
  }
}

int he_loop_add_lcm(he_loop_t *loop, lcm_t *lcm)
{
  return he_loop_add_fd(loop, lcm_get_fileno(lcm), on_lcm, lcm);
}

int he_lcm_drain(lcm_t *lcm)
{
  int n = 0;
  struct pollfd p = {.fd = lcm_get_fileno(lcm), .events = POLLIN};
  while (poll(&p, 1, 0) > 0 && (p.revents & POLLIN)) {
    if (lcm_handle(lcm) != 0) return -1;
    n++;
  }
  return n;
}

int he_loop_add_signals(he_loop_t *loop)
{
  int fd = he_signals_init();
  if (fd < 0 || he_loop_add_fd(loop, fd, NULL, NULL) != 0) return -1;
  loop->fd[loop->nfd - 1].signals = true;
  return 0;
}

int he_loop_add_timer(he_loop_t *loop, const he_loop_timer_cfg_t *cfg, int64_t first_due_us,
                      he_loop_timer_fn fn, void *user)
{
  if (loop->ntimer == HE_LOOP_MAX_TIMERS || !fn || cfg->period_us < 0 || cfg->resync_us < 0 ||
      cfg->late_cap_us < 0)
    return -1;
  loop->timer[loop->ntimer] = (loop_timer_t){.cfg = *cfg, .due_us = first_due_us, .fn = fn,
                                             .user = user};
  return loop->ntimer++;
}

void he_loop_timer_at(he_loop_t *loop, int id, int64_t due_us)
{
  if (id >= 0 && id < loop->ntimer) loop->timer[id].due_us = due_us;
}

int64_t he_loop_timer_due(const he_loop_t *loop, int id)
{
  return id >= 0 && id < loop->ntimer ? loop->timer[id].due_us : HE_LOOP_NEVER;
}

void he_loop_set_freeze(he_loop_t *loop, int64_t min_us, int64_t cap_us)
{
  loop->freeze_min_us = min_us;
  loop->freeze_cap_us = cap_us;
}

void he_loop_set_before_wait(he_loop_t *loop, he_loop_hook_fn fn, void *user)
{
  loop->before_wait = fn;
  loop->before_wait_user = user;
}

void he_loop_stop(he_loop_t *loop, int rc)
{
  if (!loop->stopped) loop->rc = rc;
  loop->stopped = true;
}

int64_t he_loop_now(const he_loop_t *loop) { return loop->clock.mono_us(loop->clock.ctx); }

const he_loop_stats_t *he_loop_stats(const he_loop_t *loop) { return &loop->stats; }

int64_t he_loop_age_at_due(int64_t age_us, int64_t credit_us, int64_t cap_us)
{
  if (age_us == INT64_MAX) return age_us;
  int64_t c = credit_us > 0 ? credit_us : 0;
  if (cap_us < 0) cap_us = 0;
  return age_us - (c < cap_us ? c : cap_us);
}

/* ---- one iteration ----------------------------------------------------------------------- */

static int64_t earliest_due(const he_loop_t *loop)
{
  int64_t due = HE_LOOP_NEVER;
  for (int i = 0; i < loop->ntimer; i++)
    if (loop->timer[i].due_us < due) due = loop->timer[i].due_us;
  return due;
}

static int64_t run_delay(const he_loop_t *loop)
{
  return loop->clock.run_delay_us ? loop->clock.run_delay_us(loop->clock.ctx) : 0;
}

/* The wake-up's overshoot past what was asked, less the run queue delay: a stall. */
static void account_wait(he_loop_t *loop, int64_t asked_until, int64_t rd0)
{
  loop->freeze_us = 0;
  if (loop->freeze_min_us <= 0 || asked_until == HE_LOOP_NEVER) return;
  int64_t over = he_loop_now(loop) - asked_until;
  if (over <= 0) return;
  int64_t stall = over - (run_delay(loop) - rd0);
  if (stall < loop->freeze_min_us) return;
  loop->freeze_us = stall < loop->freeze_cap_us ? stall : loop->freeze_cap_us;
  loop->stats.freezes++;
  loop->stats.frozen_us += loop->freeze_us;
}

/* Waits for the fds until asked_until (HE_LOOP_NEVER: no timeout) and runs their callbacks.
 * Returns -1 if poll failed. */
static int wait_fds(he_loop_t *loop, int64_t asked_until)
{
  struct pollfd p[HE_LOOP_MAX_FDS];
  for (int i = 0; i < loop->nfd; i++) p[i] = (struct pollfd){.fd = loop->fd[i].fd, .events = POLLIN};
  int64_t now = he_loop_now(loop);
  int64_t timeout = asked_until == HE_LOOP_NEVER ? -1 : asked_until > now ? asked_until - now : 0;
  bool watch = loop->freeze_min_us > 0 && timeout > 0;
  int64_t rd0 = watch ? run_delay(loop) : 0;
  int r = loop->clock.poll(p, (nfds_t)loop->nfd, timeout, loop->clock.ctx);
  if (r < 0) return errno == EINTR ? 0 : -1;
  account_wait(loop, watch ? asked_until : HE_LOOP_NEVER, rd0);
  for (int i = 0; i < loop->nfd && !loop->stopped; i++) {
    if (!(p[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
    if (loop->fd[i].signals) {
      he_signals_drain();
      he_loop_stop(loop, 0);
    } else {
      loop->fd[i].fn(loop, p[i].fd, loop->fd[i].user);
    }
  }
  return 0;
}

/* The fire of a due timer, and its next expiry. */
static he_loop_fire_t fire_of(loop_timer_t *t, int64_t now)
{
  const he_loop_timer_cfg_t *c = &t->cfg;
  he_loop_fire_t f = {.due_us = t->due_us, .now_us = now, .late_us = now - t->due_us};
  f.credit_us = f.late_us < c->late_cap_us ? f.late_us : c->late_cap_us;
  if (c->resync_us > 0 && f.late_us > c->resync_us) {
    f.resynced = true;
    t->due_us = c->period_us > 0 || c->catch_up ? now + c->period_us : HE_LOOP_NEVER;
  } else if (c->period_us == 0) {
    t->due_us = c->catch_up ? now : HE_LOOP_NEVER;
  } else if (c->catch_up) {
    t->due_us += c->period_us;
  } else {
    f.missed = f.late_us / c->period_us;
    t->due_us += (f.missed + 1) * c->period_us;
  }
  return f;
}

/* Runs every due timer, earliest first, each at most once per iteration. */
static void fire_timers(he_loop_t *loop)
{
  bool fired[HE_LOOP_MAX_TIMERS] = {false};
  while (!loop->stopped) {
    int64_t now = he_loop_now(loop);
    int k = -1;
    for (int i = 0; i < loop->ntimer; i++)
      if (!fired[i] && loop->timer[i].due_us <= now &&
          (k < 0 || loop->timer[i].due_us < loop->timer[k].due_us))
        k = i;
    if (k < 0) return;
    fired[k] = true;
    loop_timer_t *t = &loop->timer[k];
    he_loop_fire_t f = fire_of(t, now);
    f.freeze_us = loop->freeze_us;
    loop->stats.fires++;
    if (f.late_us > 0) loop->stats.late_fires++;
    if (f.late_us > loop->stats.late_max_us) loop->stats.late_max_us = f.late_us;
    if (f.resynced) loop->stats.resyncs++;
    t->fn(loop, &f, t->user);
  }
}

int he_loop_run_once(he_loop_t *loop, int64_t max_wait_us)
{
  if (he_signals_stop_requested()) he_loop_stop(loop, 0);
  if (loop->stopped) return 1;
  loop->stats.iterations++;
  if (loop->before_wait) loop->before_wait(loop, loop->before_wait_user);
  int64_t until = earliest_due(loop);
  if (max_wait_us >= 0) {
    int64_t cap = he_loop_now(loop) + max_wait_us;
    if (cap < until) until = cap;
  }
  if (!loop->stopped && wait_fds(loop, until) != 0) return -1;
  fire_timers(loop);
  return loop->stopped ? 1 : 0;
}

int he_loop_run(he_loop_t *loop)
{
  int r;
  while ((r = he_loop_run_once(loop, -1)) == 0) {
  }
  return r < 0 ? -1 : loop->rc;
}
