/* packing.h: quick dense packings for benchmarks and tests.
 *
 * Not the paper's preparation protocol (a gas compressed slowly, PHYSICS 5):
 * grains are placed at random, overlapping, in a square box at packing
 * fraction 0.845; heavily damped (overdamped) frictionless dynamics between
 * fixed walls removes the large overlaps; FIRE energy minimisation with
 * affine box rescaling then brings the static packing to Love pressure p0
 * (coordination about 4, packing fraction about 0.84). */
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

/* A jammed, compressed packing between fixed walls as stiff as grains:
 * packing_random at 0.845, then `nsteps` overdamped frictionless steps
 * (coordination about 4, Love pressure some tens of p0). */
void packing_jammed(sim *s, long nsteps);

/* Minimises the elastic energy at fixed walls by FIRE (Bitzek et al. 2006),
 * frictionless, until the largest net force on a grain is below ftol
 * [p0 L0] or maxit iterations have run. Returns the iterations used. All
 * global sums are reproducible, so the result is the same for any thread
 * count. */
long packing_fire(sim *s, double ftol, long maxit);

/* Brings a jammed packing to Love pressure p0, within ptol relative, by
 * affine expansion or compression of the box, each followed by
 * packing_fire(ftol, maxit). Returns the final pressure [p0]. */
double packing_at_pressure(sim *s, double ptol, double ftol, long maxit);

/* Scales grain positions and the top and right walls by f about the origin,
 * where the fixed bottom and left walls meet: an affine compression (f < 1)
 * or expansion of the box and its contents. */
void packing_scale_box(sim *s, double f);

/* The whole recipe: packing_jammed(500); packing_at_pressure (within 10%)
 * with FIRE to
 * ftol times the typical contact force at p0 (p0 2 r_mean), at most maxit
 * iterations a pass; then nsteps damped steps with the top and right walls
 * under pressure p0. */
void packing_make(sim *s, double ftol, long maxit, long nsteps);

#endif
