#include "sim_budget.h"

#include <math.h>
#include <stdio.h>

void sim_budget_init(sim_budget_t *b, int image_hz, double speed, int64_t warn_every_us)
{
  *b = (sim_budget_t){.image_hz = image_hz, .speed = speed,
                      .period_us = llround(1e6 / (image_hz * speed)),
                      .warn_every_us = warn_every_us};
}

bool sim_budget_frame(sim_budget_t *b, int64_t wall_us, int64_t cpu_us, int64_t now_us)
{
  b->frames++;
  if (wall_us > b->period_us) b->late++;
  if (cpu_us <= b->period_us) return false;
  b->over++;
  b->over_unwarned++;
  if (wall_us > b->worst_wall_us) b->worst_wall_us = wall_us;
  if (cpu_us > b->worst_cpu_us) b->worst_cpu_us = cpu_us;
  if (b->warned && now_us - b->last_warn_us < b->warn_every_us) return false;
  b->warned = true;
  b->last_warn_us = now_us;
  return true;
}

void sim_budget_warning(sim_budget_t *b, char *buf, size_t len)
{
  snprintf(buf, len,
           "rendering and publishing a stereo frame takes %.1f ms of CPU (%.1f ms wall), more "
           "than the %.1f ms frame period of [sim] image_hz = %d at speed %g: the plant cannot "
           "render at this rate (%lld frames over budget since the last warning, %lld of %lld "
           "in all; frames go out late and the simulation falls behind real time)",
           b->worst_cpu_us / 1e3, b->worst_wall_us / 1e3, b->period_us / 1e3, b->image_hz,
           b->speed,
           (long long)b->over_unwarned, (long long)b->over, (long long)b->frames);
  b->over_unwarned = 0;
  b->worst_wall_us = b->worst_cpu_us = 0;
}
