/* sim_budget.h — the frame budget: whether rendering and publishing a stereo frame fits in the
 * frame period in real time (1 / ([sim] image_hz x [sim] speed)), and when to say that it does
 * not.
 *
 * A frame is late when its render + publish took longer than the period on the monotonic clock
 * (the process was not given the CPU, or the work is too much), and over budget when its CPU
 * time alone did (the plant cannot render at this rate on this machine, however idle). The
 * plant warns about over-budget frames, at most once per warn_every_us, each warning naming the
 * rate, the period and the worst times since the previous one; late frames it counts (the event
 * loop already reports falling behind real time). Bookkeeping only: the caller measures, so the
 * decision is tested without timing. */
#ifndef SIM_BUDGET_H
#define SIM_BUDGET_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* One warning per this at most: 10 s. */
#define SIM_BUDGET_WARN_EVERY_US 10000000

typedef struct {
  int image_hz;
  double speed;                /* real-time factor */
  int64_t period_us;           /* 1e6 / (image_hz speed), real time */
  int64_t warn_every_us;
  int64_t frames, late, over;  /* frames recorded; late (wall); over budget (CPU) */
  int64_t over_unwarned;       /* over-budget frames since the last warning, this one included */
  int64_t worst_wall_us, worst_cpu_us;   /* of the over-budget frames since the last warning */
  bool warned;                 /* a warning was given, at last_warn_us */
  int64_t last_warn_us;
} sim_budget_t;

/* image_hz > 0, speed > 0 (the simulation's real-time factor); warn_every_us >= 0 (0: warn about
 * every over-budget frame). */
void sim_budget_init(sim_budget_t *b, int image_hz, double speed, int64_t warn_every_us);

/* Records one frame whose render + publish took wall_us on the monotonic clock and cpu_us of
 * the process's CPU time, recorded at monotonic time now_us. Returns true when the caller is to
 * warn now (the text from sim_budget_warning): the frame is over budget and no warning was
 * given within warn_every_us before now_us (the warning counts as given at now_us). */
bool sim_budget_frame(sim_budget_t *b, int64_t wall_us, int64_t cpu_us, int64_t now_us);

/* The warning for the frame just recorded (one line, into buf of len bytes), and the start of
 * the next rate-limit interval: the worst times and the count since the last warning reset. */
void sim_budget_warning(sim_budget_t *b, char *buf, size_t len);
#endif
