/* sim_control.h: SIM_CONTROL commands for the plant's tests (test_plant, test_plant_lcm). */
#ifndef TEST_PLANT_SIM_CONTROL_H
#define TEST_PLANT_SIM_CONTROL_H
#include <string.h>

#include "lcmtypes/handeye_sim_control_t.h"

/* A SIM_CONTROL command from sender (seq 1) for camera, every other field zero. */
static inline handeye_sim_control_t tp_sim_control(const char *sender, int8_t command, int8_t camera)
{
  handeye_sim_control_t c;
  memset(&c, 0, sizeof c);
  c.sender = (char *)sender;
  c.seq = 1;
  c.command = command;
  c.camera = camera;
  return c;
}

#endif
