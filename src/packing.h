/* packing.h: quick dense packings for benchmarks and tests.
 *
 * Not the paper's preparation protocol (a gas compressed slowly, see
 * SPEC 5): grains are placed at random, overlapping, in a square box at
 * packing fraction 0.845; the overlaps are relaxed by heavily damped
 * (overdamped) frictionless dynamics between fixed walls; then the top and
 * right walls are put under pressure p0 and the packing relaxes with extra
 * viscous damping (rate 100 / T0) on grains and walls. This gives a dense
 * (packing fraction about 0.82), disordered, slowly compacting packing in
 * about ten thousand steps; it is not relaxed to a static state, which takes
 * far longer at N = 65536. */
#ifndef ESH_PACKING_H
#define ESH_PACKING_H

#include "sim.h"

/* Places the grains of an initialised sim uniformly at random (keyed by id)
 * in a square box of packing fraction phi, sets the four walls around it and
 * zero velocities, then calls sim_start. */
void packing_random(sim *s, double phi);

/* Runs nsteps frictionless steps with global damping rate `damp` [1/T0] on
 * grains and pressure walls; `pressure_walls` puts the top and right walls
 * under pressure p0, else all four walls are fixed. Restores mu, damping and
 * wall modes from s->p afterwards. */
void packing_relax(sim *s, long nsteps, double damp, int pressure_walls);

/* The whole recipe: packing_random, 1000 overdamped steps between fixed walls,
 * then nsteps damped steps under pressure p0. */
void packing_make(sim *s, long nsteps);

#endif
