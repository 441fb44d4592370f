/* timestep.h: velocity-Verlet integration of grains and walls (SPEC 4). */
#ifndef ESH_TIMESTEP_H
#define ESH_TIMESTEP_H

#include "sim.h"

/* Advances the simulation by nsteps steps of s->m.dt. The forces must be
 * current on entry (sim_start) and are current on return. */
void timestep_run(sim *s, long nsteps);

#endif
