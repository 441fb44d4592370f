#include "health.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>

#include "cells.h"
#include "sim.h"
#include "util.h"

static const char *const WALL_NAME[WALL_COUNT] = {"left", "bottom", "right", "top"};

/* The pair of the list with the largest overlap over the smaller radius, by
 * a serial pass (a fault is rare): fills f->id and f->value. */
static void worst_pair(const sim *s, health_fault *f)
{
    const grains *g = &s->g;
    const neigh *nl = &s->nl;
    double worst = -1.0;
    for (int sl = 0; sl < nl->npairs; sl++) {
        int i = nl->own[sl], j = nl->nb[sl];
        double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i];
        double ratio = (g->r[i] + g->r[j] - sqrt(dx * dx + dy * dy)) / fmin(g->r[i], g->r[j]);
        if (ratio > worst) {
            worst = ratio;
            f->id[0] = g->id[i] < g->id[j] ? g->id[i] : g->id[j];
            f->id[1] = g->id[i] < g->id[j] ? g->id[j] : g->id[i];
        }
    }
    f->value = worst;
}

int health_check(const sim *s, health_fault *f)
{
    const grains *g = &s->g;
    const neigh *nl = &s->nl;
    const wall *w = s->walls;
    *f = (health_fault){.kind = HEALTH_OK, .step = s->step, .t = s->t, .id = {-1, -1},
                        .wall = {-1, -1}};
    for (int k = 0; k < WALL_COUNT; k++)
        if (!isfinite(w[k].pos) || !isfinite(w[k].vel)) {
            f->kind = HEALTH_NONFINITE;
            f->wall[0] = k;
            return f->kind;
        }
    for (int a = 0; a < 2; a++) /* a = 0: left and right; 1: bottom and top */
        if (w[a + 2].pos <= w[a].pos) {
            f->kind = HEALTH_WALLS_CROSSED;
            f->wall[0] = a + 2;
            f->wall[1] = a;
            f->value = w[a + 2].pos - w[a].pos;
            return f->kind;
        }

    /* One pass over the grains: the lowest id with a non-finite value, the
     * grains' outer surfaces, and kinetic energy summed in fixed blocks, each
     * in storage order, then the blocks in order: the same bits for any
     * thread count, and no range to overflow (an exact sum has one). */
    enum { BLOCK = 4096 };
    const int nblocks = (g->n + BLOCK - 1) / BLOCK;
    double *ke = util_alloc((size_t)nblocks, sizeof(double));
    int nonfinite = INT_MAX;
    double xhi = -INFINITY, yhi = -INFINITY;
#pragma omp parallel for schedule(static) reduction(min : nonfinite) reduction(max : xhi, yhi)
    for (int b = 0; b < nblocks; b++) {
        const int i1 = (b + 1) * BLOCK < g->n ? (b + 1) * BLOCK : g->n;
        double sum = 0.0;
        for (int i = b * BLOCK; i < i1; i++) {
            double x = g->x[i], y = g->y[i];
            if (!isfinite(x + y + g->vx[i] + g->vy[i] + g->w[i])) {
                nonfinite = g->id[i] < nonfinite ? g->id[i] : nonfinite;
                continue;
            }
            xhi = fmax(xhi, x + g->r[i]);
            yhi = fmax(yhi, y + g->r[i]);
            sum += 0.5 * ((g->vx[i] * g->vx[i] + g->vy[i] * g->vy[i]) / g->im[i] +
                          g->w[i] * g->w[i] / g->ii[i]);
        }
        ke[b] = sum;
    }
    double ke_total = 0.0;
    for (int b = 0; b < nblocks; b++)
        ke_total += ke[b];
    util_free(ke);
    if (nonfinite != INT_MAX) {
        f->kind = HEALTH_NONFINITE;
        f->id[0] = nonfinite;
        return f->kind;
    }
    /* Overlaps, compared squared: d < r_i + r_j - f r_min. */
    const double fo = s->p.max_overlap;
    int over = 0;
#pragma omp parallel for schedule(static) reduction(+ : over)
    for (int sl = 0; sl < nl->npairs; sl++) {
        int i = nl->own[sl], j = nl->nb[sl];
        double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i];
        double reach = g->r[i] + g->r[j] - fo * fmin(g->r[i], g->r[j]);
        over += dx * dx + dy * dy < reach * reach;
    }
    if (over) {
        f->kind = HEALTH_OVERLAP;
        f->bound = fo;
        worst_pair(s, f);
        return f->kind;
    }

    /* A pressure wall far from every grain has flown off. */
    const int axis_wall[2] = {WALL_RIGHT, WALL_TOP};
    const double surface[2] = {xhi, yhi};
    for (int a = 0; a < 2; a++) {
        int k = axis_wall[a];
        double size = w[k].pos - w[a].pos, gap = w[k].pos - surface[a];
        if (w[k].mode == WALL_PRESSURE && gap > 0.5 * size) {
            f->kind = HEALTH_WALL_AWAY;
            f->wall[0] = k;
            f->value = gap;
            f->bound = 0.5 * size;
            return f->kind;
        }
    }

    /* Kinetic energy per grain in p0 <a>, <a> = L0^2 / N: total / p0. */
    double e = ke_total / s->p.pressure;
    if (e > s->p.max_ke) {
        f->kind = HEALTH_KINETIC;
        f->value = e;
        f->bound = s->p.max_ke;
        return f->kind;
    }
    return HEALTH_OK;
}

void health_describe(const sim *s, const health_fault *f, char *buf, int len)
{
    const params *p = &s->p;
    const wall *w = s->walls;
    const size_t n = (size_t)len;
    switch (f->kind) {
    case HEALTH_NONFINITE:
        if (f->id[0] >= 0)
            snprintf(buf, n, "grain %d has a non-finite position or velocity: the integration has "
                             "blown up. Likely causes: numerics.c_dt (%g) too large, walls.mass "
                             "(%g M0) too small, contact.kn (%g p0) far from its default",
                     f->id[0], p->c_dt, p->wall_mass, p->kn);
        else
            snprintf(buf, n, "the %s wall's position or velocity is not finite. Likely causes: "
                             "walls.mass (%g M0) too small for the time step, numerics.c_dt (%g) "
                             "too large",
                     WALL_NAME[f->wall[0]], p->wall_mass, p->c_dt);
        break;
    case HEALTH_WALLS_CROSSED:
        snprintf(buf, n, "the %s wall (at %.6g L0) has passed the %s wall (at %.6g L0). Likely "
                         "causes: walls.pressure (%g p0) too high for contact.kn (%g p0), or "
                         "walls.mass (%g M0) too small",
                 WALL_NAME[f->wall[0]], w[f->wall[0]].pos, WALL_NAME[f->wall[1]],
                 w[f->wall[1]].pos, p->pressure, p->kn, p->wall_mass);
        break;
    case HEALTH_OVERLAP:
        snprintf(buf, n, "grains %d and %d overlap by %.3g of the smaller radius (bound "
                         "numerics.max_overlap = %g). Likely causes: walls.pressure / contact.kn "
                         "(%g) too high, a loading too fast (biaxial.rate, prepare.rate), "
                         "numerics.c_dt (%g) too large",
                 f->id[0], f->id[1], f->value, f->bound, p->pressure / p->kn, p->c_dt);
        break;
    case HEALTH_WALL_AWAY:
        snprintf(buf, n, "the %s wall (under pressure) is %.4g L0 away from the outermost grain, "
                         "more than half the box (%.4g L0): it has flown off. Likely causes: "
                         "walls.mass (%g M0) too small for the time step, walls.pressure (%g p0) "
                         "too low",
                 WALL_NAME[f->wall[0]], f->value, 2.0 * f->bound, p->wall_mass, p->pressure);
        break;
    case HEALTH_KINETIC:
        snprintf(buf, n, "the kinetic energy per grain, %.4g p0 <a>, exceeds numerics.max_ke = %g "
                         "p0 <a>, more than the walls' work on the box can give: energy from a "
                         "numerical instability. Likely causes: numerics.c_dt (%g) too large, "
                         "walls.mass (%g M0) too small",
                 f->value, f->bound, p->c_dt, p->wall_mass);
        break;
    case HEALTH_SPREAD:
        snprintf(buf, n, "the grains are spread over [%g, %g] x [%g, %g] L0, more than the "
                         "neighbour grid allows (%d cells per grain, %d a side): they have flown "
                         "apart. Likely causes: contact.kn (%g p0) or numerics.c_dt (%g) unsuited "
                         "to the packing's overlaps, walls.mass (%g M0) too small, walls.pressure "
                         "(%g p0) too high",
                 f->extent[0], f->extent[1], f->extent[2], f->extent[3], CELLS_PER_GRAIN,
                 CELLS_SIDE_MAX, p->kn, p->c_dt, p->wall_mass, p->pressure);
        break;
    default:
        snprintf(buf, n, "no fault");
    }
}

void health_report(const sim *s, const char *cmd, const char *kept)
{
    char what[1024];
    health_describe(s, &s->fault, what, sizeof what);
    fprintf(stderr, "eshelby %s: stopped at step %ld (t = %.6g T0), a health check failed: %s.\n"
                    "eshelby %s: %s\n",
            cmd, s->fault.step, s->fault.t, what, cmd, kept);
}
