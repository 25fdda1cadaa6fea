/* sim_ode.h — the plant's boundary with ODE: a body's pose to and from sim_tf_t (W, mm; ODE
 * works in metres). Header-only, used by sim_arm.c and sim_blocks.c. */
#ifndef SIM_ODE_H
#define SIM_ODE_H
#include <ode/ode.h>

#include "sim_math.h"

#define SIM_ODE_M_PER_MM 1e-3

/* Places body b at T (mm). */
static inline void sim_ode_body_set_pose(dBodyID b, const sim_tf_t *T)
{
  dMatrix3 R;
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) R[4 * i + j] = T->R[3 * i + j];
    R[4 * i + 3] = 0;
  }
  dBodySetRotation(b, R);
  dBodySetPosition(b, T->p[0] * SIM_ODE_M_PER_MM, T->p[1] * SIM_ODE_M_PER_MM,
                   T->p[2] * SIM_ODE_M_PER_MM);
}

/* Body b's pose (mm) into T. */
static inline void sim_ode_body_pose(dBodyID b, sim_tf_t *T)
{
  const dReal *R = dBodyGetRotation(b), *x = dBodyGetPosition(b);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) T->R[3 * i + j] = R[4 * i + j];
    T->p[i] = x[i] / SIM_ODE_M_PER_MM;
  }
}
#endif
