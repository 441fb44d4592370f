#include "sim.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "forces.h"
#include "rsum.h"
#include "util.h"

void sim_init(sim *s, const params *p)
{
    memset(s, 0, sizeof *s);
    s->p = *p;
    grains_init(&s->g, p->n);
    grains_make_radii(&s->g, p->seed, p->r_ratio);
    cells_init(&s->c);
    neigh_init(&s->nl, p->n);
}

void sim_destroy(sim *s)
{
    grains_destroy(&s->g);
    cells_destroy(&s->c);
    neigh_destroy(&s->nl);
    memset(s, 0, sizeof *s);
}

int sim_derive(sim *s, char *msg, int len)
{
    const params *p = &s->p;
    const grains *g = &s->g;
    model *m = &s->m;
    if (g->n < 2) {
        snprintf(msg, (size_t)len, "grains.n = %d is out of range [2, 67108864]", g->n);
        return -1;
    }
    /* Mean and largest radius; the two smallest masses set the time step. */
    /* The sum is exact so that r_mean does not depend on the storage order. */
    rsum rtot;
    rsum_zero(&rtot);
    double rmax = 0.0, m1 = INFINITY, m2 = INFINITY;
    for (int i = 0; i < g->n; i++) {
        double mi = 1.0 / g->im[i];
        rsum_add(&rtot, g->r[i]);
        rmax = fmax(rmax, g->r[i]);
        if (mi < m1) {
            m2 = m1;
            m1 = mi;
        } else if (mi < m2) {
            m2 = mi;
        }
    }
    m->r_mean = rsum_value(&rtot) / g->n;
    m->r_max = rmax;
    m->kn = p->kn;
    m->kt = p->kt_ratio * p->kn;
    m->t_c = ESH_PI * sqrt(m1 * m2 / (m1 + m2) / p->kn);
    m->dt = p->c_dt * m->t_c;
    /* Restitution e_n holds for two grains of the mean mass M0 / N. */
    double m_mean = 1.0 / g->n;
    m->gn = params_gamma_from_restitution(p->e_n, p->kn, 0.5 * m_mean);
    m->gt = p->gt_ratio * m->gn;
    m->k_wall = p->kn / sqrt((double)g->n);
    m->skin = p->skin * m->r_mean;
    if (!(p->c_dt > 0.0 && p->c_dt <= 0.1)) {
        snprintf(msg, (size_t)len,
                 "numerics.c_dt = %g is out of range (0, 0.1]: dt must not exceed t_c / 10", p->c_dt);
        return -1;
    }
    return 0;
}

void sim_setup_walls(sim *s)
{
    const params *p = &s->p;
    const model *m = &s->m;
    for (int k = 0; k < WALL_COUNT; k++) {
        wall *w = &s->walls[k];
        w->k = m->k_wall;
        w->zeta = p->wall_zeta;
        w->grainlike = 0;
        w->gamma = 0.0;
        w->mode = WALL_FIXED;
        w->mass = p->wall_mass;
        w->pressure = p->pressure;
        w->vel = 0.0;
    }
    /* The mobile right wall: as stiff as a grain, damped like a grain contact. */
    wall *rw = &s->walls[WALL_RIGHT];
    rw->mode = WALL_PRESSURE;
    rw->k = m->kn;
    rw->grainlike = 1;
    rw->gamma = m->gn;
    wall *tw = &s->walls[WALL_TOP];
    tw->mode = p->top_mode;
    if (tw->mode == WALL_VELOCITY)
        tw->vel = -p->top_speed;
}

double sim_ext_scale(const sim *s, double t)
{
    double u = t - s->ext_t0;
    if (u <= 0.0)
        return 0.0;
    if (u >= s->ext_ramp)
        return 1.0;
    return 0.5 * (1.0 - cos(ESH_PI * u / s->ext_ramp));
}

void sim_rebuild(sim *s)
{
    neigh_save_history(&s->nl, &s->g);
    sim_rebuild_from_history(s);
}

void sim_rebuild_from_history(sim *s)
{
    grains *g = &s->g;
    double reach = 2.0 * s->m.r_max + s->m.skin;
    cells_build(&s->c, g, reach);
    if (s->p.reorder) {
        grains_permute(g, s->c.order);
        cells_build(&s->c, g, reach);
    }
    neigh_build(&s->nl, g, &s->c, s->m.skin);
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++) {
        g->x0[i] = g->x[i];
        g->y0[i] = g->y[i];
    }
}

void sim_start(sim *s)
{
    sim_rebuild(s);
    forces_compute(s);
}
