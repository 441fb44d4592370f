#include "packing.h"

#include <math.h>

#include "forces.h"
#include "rng.h"
#include "timestep.h"

void packing_random(sim *s, double phi)
{
    grains *g = &s->g;
    double side = sqrt(1.0 / phi); /* grain area is 1 */
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++) {
        uint64_t id = (uint64_t)g->id[i];
        double r = g->r[i];
        g->x[i] = r + (side - 2.0 * r) * rng_uniform(s->p.seed, RNG_POS_X, id);
        g->y[i] = r + (side - 2.0 * r) * rng_uniform(s->p.seed, RNG_POS_Y, id);
        g->vx[i] = g->vy[i] = g->w[i] = 0.0;
    }
    sim_setup_walls(s);
    s->walls[WALL_LEFT].pos = 0.0;
    s->walls[WALL_BOTTOM].pos = 0.0;
    s->walls[WALL_RIGHT].pos = side;
    s->walls[WALL_TOP].pos = side;
    for (int k = 0; k < WALL_COUNT; k++)
        s->walls[k].vel = 0.0;
    sim_start(s);
}

void packing_relax(sim *s, long nsteps, double damp, int pressure_walls)
{
    params keep = s->p;
    s->p.mu = 0.0;
    s->p.damp_global = damp;
    /* Walls as stiff as grains: soft walls would let grains squeeze through
     * while the overlaps of the random placement are large. */
    for (int k = 0; k < WALL_COUNT; k++) {
        s->walls[k].mode = WALL_FIXED;
        s->walls[k].vel = 0.0;
        s->walls[k].k = s->m.kn;
    }
    if (pressure_walls) {
        s->walls[WALL_RIGHT].mode = WALL_PRESSURE;
        s->walls[WALL_TOP].mode = WALL_PRESSURE;
    }
    forces_compute(s);
    timestep_run(s, nsteps);

    s->p = keep;
    sim_setup_walls(s);
    forces_compute(s);
}

void packing_make(sim *s, long nsteps)
{
    packing_random(s, 0.845);
    /* Overdamped (half the contact frequency of two mean grains) between fixed
     * walls, to take out the large overlaps of the random placement. */
    double omega = sqrt(s->p.kn * 2.0 * s->g.n);
    packing_relax(s, 1000, 0.5 * omega, 0);
    packing_relax(s, nsteps, 100.0, 1);
}
