/* timestep.c: one velocity-Verlet (kick-drift-kick) step.
 *
 * Step order:
 *   1. half kick of grains and pressure-controlled walls with the old forces;
 *   2. drift: positions by a full step; walls moved by their velocity;
 *      largest grain displacement since the last list build measured;
 *   3. if it exceeds skin/2: rebuild the neighbour list (and reorder);
 *   4. forces at the new positions (and half-step velocities);
 *   5. second half kick with the new forces;
 *   6. every proto.check_every steps, the health checks (health.h).
 * Within timestep_run, 4 and 5 and the next step's 1 and 2 for the grains
 * share one pass over memory (forces_step); the arithmetic is the same.
 * Forces that depend on velocity (dashpots, friction, rolling) see the
 * half-step velocity, as in LAMMPS's granular pair styles. */
#include "timestep.h"

#include <omp.h>

#include "forces.h"

/* External load minus grain push on a pressure-controlled wall, as the
 * acceleration along its outward axis [L0/T0^2]. */
static double wall_accel(const sim *s, int k)
{
    const wall *w = &s->walls[k];
    double length = walls_axis(k) ? sim_width(s) : sim_height(s);
    /* Extra damping during preparation acts on the walls as on the grains. */
    double vout = -walls_sign(k) * w->vel;
    return (w->force - w->pressure * length) / w->mass - s->proto.damp_global * vout;
}

static void walls_kick(sim *s, double h)
{
    for (int k = 0; k < WALL_COUNT; k++) {
        wall *w = &s->walls[k];
        if (w->mode == WALL_PRESSURE)
            w->vel += h * -walls_sign(k) * wall_accel(s, k);
    }
}

/* Half kick, drift, and the largest squared displacement since the last build. */
static double kick_drift(grains *g, double h, double dt)
{
    double d2max = 0.0;
#pragma omp parallel reduction(max : d2max)
    {
        int t = omp_get_thread_num(), nt = omp_get_num_threads();
        int a = (int)((long)g->n * t / nt), b = (int)((long)g->n * (t + 1) / nt);
        if (b > a)
            d2max = grains_kick_drift(g, a, b, g->fx + a, g->fy + a, g->tq + a, h, dt, 1);
    }
    return d2max;
}

int timestep_run(sim *s, long nsteps)
{
    const double dt = s->m.dt, h = 0.5 * dt;
    const double half_skin2 = 0.25 * s->m.skin * s->m.skin;
    const long every = s->proto.check_every;
    if (nsteps <= 0)
        return 0;
    walls_kick(s, h);
    double d2max = kick_drift(&s->g, h, dt);
    for (long it = 0; it < nsteps; it++) {
        int last = it == nsteps - 1;
        for (int k = 0; k < WALL_COUNT; k++)
            if (s->walls[k].mode != WALL_FIXED)
                s->walls[k].pos += dt * s->walls[k].vel;
        if (d2max > half_skin2 && sim_rebuild(s))
            return s->fault.kind;
        /* Closing half kick; unless this is the last step, the next step's
         * opening half kick and drift too, in the same pass. */
        d2max = forces_step(s, last ? FORCES_KICK : FORCES_KICK_DRIFT, h);
        walls_kick(s, h);
        s->step++;
        s->t += dt;
        if (!last)
            walls_kick(s, h);
        if (every > 0 && s->step % every == 0 && health_check(s, &s->fault))
            return s->fault.kind;
    }
    return 0;
}
