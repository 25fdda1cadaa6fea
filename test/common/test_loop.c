/* test_loop — he/loop.h on an injected clock: timers, lateness and its credit, freezes against
 * CPU contention, fd callbacks, signals. The fake poll advances the fake clock by the timeout
 * asked plus what a test injects (an overshoot, run queue delay), so nothing depends on the
 * machine's timing. */
#include "check_main.h"
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "he/loop.h"

typedef struct {
  int64_t now, run_delay;
  int64_t overshoot_us;          /* every timed wait wakes this much later than asked */
  int64_t runq_us;               /* of which the process spent this long on the run queue */
  int waits;
} fake_t;

static int64_t fake_mono(void *ctx) { return ((fake_t *)ctx)->now; }
static int64_t fake_run_delay(void *ctx) { return ((fake_t *)ctx)->run_delay; }

static int fake_poll(struct pollfd *fds, nfds_t nfds, int64_t timeout_us, void *ctx)
{
  fake_t *f = ctx;
  f->waits++;
  int r = poll(fds, nfds, 0);   /* real fds (a pipe) are seen at once, without time passing */
  if (r != 0 || timeout_us < 0) return r;
  f->now += timeout_us;
  if (timeout_us > 0) {
    f->now += f->overshoot_us;
    f->run_delay += f->runq_us;
  }
  return 0;
}

static fake_t F;                 /* the fixture's clock and loop */
static he_loop_t *L;

#define MAXREC 64
typedef struct {
  int n;
  int id[MAXREC];
  he_loop_fire_t f[MAXREC];
  int stop_after;
} rec_t;

static rec_t rec;

/* A loop on the fake clock at 1 s; the record of fires emptied, the loop stopped (rc 7) after
 * stop_after of them. */
static he_loop_t *fake_loop(fake_t *f, int stop_after)
{
  memset(f, 0, sizeof *f);
  memset(&rec, 0, sizeof rec);
  rec.stop_after = stop_after;
  f->now = 1000000;
  he_loop_clock_t c = {fake_mono, fake_run_delay, fake_poll, f};
  he_loop_t *l = he_loop_create(&c);
  ck_assert_ptr_nonnull(l);
  return l;
}

static he_loop_fire_t last_fire;

static void on_timer(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  last_fire = *f;
  if (rec.n < MAXREC) {
    rec.id[rec.n] = (int)(intptr_t)user;
    rec.f[rec.n] = *f;
  }
  if (++rec.n >= rec.stop_after) he_loop_stop(l, 7);
}

/* One iteration whose wait wakes overshoot_us late (all of it on the run queue: contention). */
static int late_wait(int64_t overshoot_us)
{
  F.overshoot_us = F.runq_us = overshoot_us;
  return he_loop_run_once(L, -1);
}

static void setup(void) { L = fake_loop(&F, 1000); }
static void teardown(void) { he_loop_destroy(L); }

START_TEST(test_loop__timers_fire_in_order_at_their_period)
{
  rec.stop_after = 9;
  he_loop_timer_cfg_t a = {.period_us = 100000}, b = {.period_us = 250000};
  ck_assert_int_eq(he_loop_add_timer(L, &a, F.now + 100000, on_timer, (void *)1), 0);
  ck_assert_int_eq(he_loop_add_timer(L, &b, F.now + 250000, on_timer, (void *)2), 1);
  ck_assert_int_eq(he_loop_run(L), 7);
  /* due together (0.5 s): the timer added first fires first */
  static const int64_t due[] = {100000, 200000, 250000, 300000, 400000, 500000, 500000, 600000,
                                700000};
  static const int ids[] = {1, 1, 2, 1, 1, 1, 2, 1, 1};
  for (int i = 0; i < 9; i++) {
    ck_assert_int_eq(rec.id[i], ids[i]);
    ck_assert_int_eq(rec.f[i].due_us, 1000000 + due[i]);
    ck_assert_int_eq(rec.f[i].late_us, 0);
    ck_assert_int_eq(rec.f[i].credit_us, 0);
  }
  ck_assert_int_eq(he_loop_stats(L)->fires, 9);
  ck_assert_int_eq(he_loop_stats(L)->late_fires, 0);
}
END_TEST

START_TEST(test_loop__lateness_is_recorded_and_credit_capped)
{
  rec.stop_after = 3;
  he_loop_timer_cfg_t a = {.period_us = 100000, .late_cap_us = 30000};
  he_loop_add_timer(L, &a, F.now + 100000, on_timer, NULL);
  ck_assert_int_eq(late_wait(20000), 0);          /* 20 ms late: within the cap */
  ck_assert_int_eq(rec.f[0].late_us, 20000);
  ck_assert_int_eq(rec.f[0].credit_us, 20000);
  ck_assert_int_eq(rec.f[0].missed, 0);
  ck_assert_int_eq(late_wait(250000), 0);         /* 250 ms late: over the cap */
  ck_assert_int_eq(rec.f[1].due_us, 1200000);
  ck_assert_int_eq(rec.f[1].late_us, 250000);
  ck_assert_int_eq(rec.f[1].credit_us, 30000);
  ck_assert_int_eq(rec.f[1].missed, 2);           /* 1.3 and 1.4 were skipped */
  ck_assert_int_eq(he_loop_timer_due(L, 0), 1500000);
  ck_assert_int_eq(he_loop_stats(L)->late_max_us, 250000);
  ck_assert_int_eq(he_loop_stats(L)->late_fires, 2);
  /* whatever the lateness, the fire's credit is min(late, cap) */
  rec.stop_after = 1000;
  for (int64_t late = 0; late < 1000000; late += 7919) {
    int n = rec.n;
    late_wait(late);
    ck_assert_int_eq(rec.n, n + 1);
    ck_assert_int_eq(last_fire.late_us, late);
    ck_assert_int_le(last_fire.credit_us, 30000);
    ck_assert_int_eq(last_fire.credit_us, late < 30000 ? late : 30000);
  }
  /* the credit is never above its cap, whatever the lateness */
  for (int64_t late = 0; late < 2000000; late += 7919) {
    ck_assert_int_le(he_loop_age_at_due(500000, late, 30000), 500000);
    ck_assert_int_ge(he_loop_age_at_due(500000, late, 30000), 500000 - 30000);
  }
  ck_assert_int_eq(he_loop_age_at_due(INT64_MAX, 10, 30000), INT64_MAX);
  ck_assert_int_eq(he_loop_age_at_due(100, -5, 30000), 100);
}
END_TEST

START_TEST(test_loop__catch_up_and_resync)
{
  rec.stop_after = 100;
  he_loop_timer_cfg_t a = {.period_us = 10000, .catch_up = true, .resync_us = 100000};
  he_loop_add_timer(L, &a, F.now + 10000, on_timer, NULL);
  F.overshoot_us = 30000;             /* 30 ms late: three fires back to back catch up */
  he_loop_run_once(L, -1);
  F.overshoot_us = 0;
  he_loop_run_once(L, -1);
  he_loop_run_once(L, -1);
  ck_assert_int_eq(rec.n, 3);
  ck_assert_int_eq(rec.f[1].due_us, 1020000);
  ck_assert_int_eq(rec.f[2].due_us, 1030000);
  ck_assert_int_eq(rec.f[2].late_us, 10000);
  ck_assert(!rec.f[0].resynced);
  he_loop_run_once(L, -1);            /* on time again */
  ck_assert_int_eq(rec.f[3].late_us, 0);
  F.overshoot_us = 150000;            /* beyond resync_us: the schedule restarts from now */
  he_loop_run_once(L, -1);
  ck_assert_int_eq(rec.n, 5);
  ck_assert(rec.f[4].resynced);
  ck_assert_int_eq(rec.f[4].late_us, 150000);
  ck_assert_int_eq(he_loop_timer_due(L, 0), rec.f[4].now_us + 10000);
  ck_assert_int_eq(he_loop_stats(L)->resyncs, 1);
}
END_TEST

START_TEST(test_loop__a_stall_is_a_freeze_capped_contention_is_not)
{
  rec.stop_after = 100;
  he_loop_set_freeze(L, 40000, 150000);
  he_loop_timer_cfg_t a = {.period_us = 100000, .late_cap_us = 100000};
  he_loop_add_timer(L, &a, F.now + 100000, on_timer, NULL);
  static const struct {
    int64_t overshoot_us, runq_us;   /* the wait wakes this late, this much of it runnable */
    int64_t freeze_us, freezes;      /* the fire's freeze credit, freezes so far */
  } wait[] = {
      {120000, 120000, 0, 0},        /* CPU contention, all on the run queue: no freeze */
      {30000, 10000, 0, 0},          /* a 20 ms stall, below freeze_min: ordinary lateness */
      {90000, 0, 90000, 1},          /* a true stall, never runnable meanwhile: in full */
      {400000, 50000, 150000, 2},    /* a 350 ms stall: credited up to the cap */
      {0, 0, 0, 2},                  /* on time again */
  };
  for (int i = 0; i < 5; i++) {
    F.overshoot_us = wait[i].overshoot_us;
    F.runq_us = wait[i].runq_us;
    he_loop_run_once(L, -1);
    ck_assert_int_eq(rec.n, i + 1);
    ck_assert_int_eq(rec.f[i].late_us, wait[i].overshoot_us);
    ck_assert_int_eq(rec.f[i].freeze_us, wait[i].freeze_us);
    ck_assert_int_eq(he_loop_stats(L)->freezes, wait[i].freezes);
  }
  ck_assert_int_eq(he_loop_stats(L)->frozen_us, 90000 + 150000);
}
END_TEST

static int fd_calls;
static void on_fd(he_loop_t *l, int fd, void *user)
{
  char b[16];
  ck_assert_int_gt(read(fd, b, sizeof b), 0);
  fd_calls++;
  if (user) he_loop_stop(l, 3);
}

static int one_shots;
static void on_one_shot(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  (void)user;
  (void)f;
  one_shots++;
  ck_assert_int_eq(he_loop_timer_due(l, 0), HE_LOOP_NEVER);   /* disarmed after firing */
}

START_TEST(test_loop__fd_callbacks_run_and_one_shots_fire_once)
{
  fake_t f;
  he_loop_t *l = fake_loop(&f, 1000);
  int p[2];
  ck_assert_int_eq(pipe(p), 0);
  fd_calls = one_shots = 0;
  ck_assert_int_eq(he_loop_add_fd(l, p[0], on_fd, NULL), 0);
  he_loop_timer_cfg_t once = {0};
  he_loop_add_timer(l, &once, f.now + 5000, on_one_shot, NULL);
  ck_assert_int_eq(write(p[1], "x", 1), 1);
  he_loop_run_once(l, 0);
  ck_assert_int_eq(fd_calls, 1);
  ck_assert_int_eq(one_shots, 0);
  he_loop_run_once(l, -1);                      /* nothing readable: waits for the one-shot */
  ck_assert_int_eq(one_shots, 1);
  ck_assert_int_eq(f.now, 1005000);
  he_loop_run_once(l, 20000);                   /* disarmed: only the wait cap ends the wait */
  ck_assert_int_eq(one_shots, 1);
  ck_assert_int_eq(f.now, 1025000);
  he_loop_timer_at(l, 0, f.now + 1000);         /* re-armed */
  he_loop_run_once(l, -1);
  ck_assert_int_eq(one_shots, 2);
  /* an fd callback stops the loop with its rc */
  he_loop_t *l2 = fake_loop(&f, 1000);
  he_loop_add_fd(l2, p[0], on_fd, (void *)1);
  ck_assert_int_eq(write(p[1], "y", 1), 1);
  ck_assert_int_eq(he_loop_run(l2), 3);
  ck_assert_int_eq(fd_calls, 2);
  he_loop_destroy(l2);
  he_loop_destroy(l);
  close(p[0]);
  close(p[1]);
}
END_TEST

static void raise_term(he_loop_t *l, const he_loop_fire_t *f, void *user)
{
  (void)l;
  (void)f;
  (void)user;
  raise(SIGTERM);
}

START_TEST(test_loop__a_signal_stops_the_loop)
{
  he_loop_t *l = he_loop_create(NULL);          /* the system's clock and poll */
  ck_assert_int_eq(he_loop_add_signals(l), 0);
  memset(&rec, 0, sizeof rec);
  rec.stop_after = 1000;
  he_loop_timer_cfg_t tick = {.period_us = 1000};
  he_loop_add_timer(l, &tick, he_loop_now(l) + 1000, on_timer, NULL);
  he_loop_timer_cfg_t once = {0};
  he_loop_add_timer(l, &once, he_loop_now(l) + 20000, raise_term, NULL);
  ck_assert_int_eq(he_loop_run(l), 0);
  ck_assert_int_gt(rec.n, 0);                  /* the tick ran until then... */
  int n = rec.n;
  ck_assert_int_eq(he_loop_run_once(l, 0), 1); /* ...and the loop stays stopped */
  ck_assert_int_eq(rec.n, n);
  he_loop_destroy(l);
}
END_TEST

static const he_check_opts_t fake_opts = {setup, teardown, 0};
#define FAKE (&fake_opts)

void he_check_suites(SRunner *sr)
{
  const he_check_case_t cases[] = {
      {"loop", "timers", test_loop__timers_fire_in_order_at_their_period, 0, FAKE},
      {"loop", "lateness", test_loop__lateness_is_recorded_and_credit_capped, 0, FAKE},
      {"loop", "catch_up", test_loop__catch_up_and_resync, 0, FAKE},
      {"loop", "freeze", test_loop__a_stall_is_a_freeze_capped_contention_is_not, 0, FAKE},
      {"loop", "fds", test_loop__fd_callbacks_run_and_one_shots_fire_once, 0, NULL},
      {"loop", "signals", test_loop__a_signal_stops_the_loop, 0, NULL},
  };
  he_check_add(sr, cases, HE_NCASES(cases));
}
