/* timestep.h: velocity-Verlet integration of grains and walls (PHYSICS 4). */
#ifndef ESH_TIMESTEP_H
#define ESH_TIMESTEP_H

#include "sim.h"

/* Advances the simulation by nsteps steps of s->m.dt. The forces must be
 * current on entry (sim_start) and are current on return. Checks the state
 * (health.h) whenever the step count reaches a multiple of proto.check_every.
 * Returns 0, or the kind of s->fault when a check or a neighbour rebuild
 * failed: the run stops there, mid-step, and must not go on. */
int timestep_run(sim *s, long nsteps);

#endif
