#include "stress.h"

#include <math.h>
#include <string.h>

#include "forces.h"
#include "rsum.h"
#include "util.h"

/* Adds one contact's F (x) n r_k to a grain's sum (n = b / |b|). */
static void add_contact(double acc[3], double fx, double fy, double nx, double ny, double rk)
{
    acc[0] += fx * nx * rk;
    acc[1] += fy * ny * rk;
    acc[2] += 0.5 * (fx * ny + fy * nx) * rk;
}

void stress_grains(const sim *s, double *out)
{
    const grains *g = &s->g;
    const neigh *nl = &s->nl;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++) {
        double acc[3] = {0.0, 0.0, 0.0};
        const double ri = g->r[i];
        /* Walls: b points from the centre to the wall, outward. */
        for (int k = 0; k < WALL_COUNT; k++) {
            double f = forces_wall_push(s, k, i);
            if (f > 0.0) {
                double o = -walls_sign(k); /* outward direction along the axis */
                if (walls_axis(k))
                    add_contact(acc, 0.0, o * f, 0.0, o, ri);
                else
                    add_contact(acc, o * f, 0.0, o, 0.0, ri);
            }
        }
        /* Pairs owned by i (by partner id), then those where i is the partner
         * (by owner id): the order of the force sums. */
        for (int sl = nl->start[i]; sl < nl->start[i + 1]; sl++) {
            int j = nl->nb[sl];
            double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i], rs = ri + g->r[j];
            double d2 = dx * dx + dy * dy;
            if (!(d2 < rs * rs))
                continue;
            double inv = 1.0 / sqrt(d2);
            add_contact(acc, nl->pfx[sl], nl->pfy[sl], dx * inv, dy * inv, ri);
        }
        for (int e = nl->in_start[i]; e < nl->in_start[i + 1]; e++) {
            int sl = nl->in_slot[e], o = nl->own[sl];
            double dx = g->x[i] - g->x[o], dy = g->y[i] - g->y[o], rs = ri + g->r[o];
            double d2 = dx * dx + dy * dy;
            if (!(d2 < rs * rs))
                continue;
            double inv = 1.0 / sqrt(d2);
            add_contact(acc, nl->pfx[sl], nl->pfy[sl], dx * inv, dy * inv, ri);
        }
        double area = ESH_PI * ri * ri;
        int id = g->id[i];
        for (int c = 0; c < 3; c++)
            out[3 * id + c] = acc[c] / area;
    }
}

void stress_love(const sim *s, const double *grain_stress, double out[3])
{
    const grains *g = &s->g;
    rsum tot[3];
    for (int c = 0; c < 3; c++)
        rsum_zero(&tot[c]);
    /* Serial and by id: a handful of operations per grain. */
    for (int i = 0; i < g->n; i++) {
        double a = ESH_PI * g->r[i] * g->r[i];
        for (int c = 0; c < 3; c++)
            rsum_add(&tot[c], grain_stress[3 * g->id[i] + c] * a);
    }
    double area = sim_width(s) * sim_height(s);
    for (int c = 0; c < 3; c++)
        out[c] = rsum_value(&tot[c]) / area;
}

void stress_contacts_init(stress_contacts *c) { memset(c, 0, sizeof *c); }

void stress_contacts_destroy(stress_contacts *c)
{
    util_free(c->i);
    util_free(c->j);
    util_free(c->fn);
    util_free(c->ft);
    util_free(c->xi);
    util_free(c->theta);
    memset(c, 0, sizeof *c);
}

void stress_contacts_collect(const sim *s, stress_contacts *c)
{
    const grains *g = &s->g;
    const neigh *nl = &s->nl;
    int *at = grains_index_of_ids(g), *owner, *slot;
    long total = neigh_touching(nl, g, at, &owner, &slot);
    if (total > c->cap) {
        long cap = total + total / 4 + 64;
        stress_contacts_destroy(c);
        c->i = util_alloc((size_t)cap, sizeof(int));
        c->j = util_alloc((size_t)cap, sizeof(int));
        c->fn = util_alloc((size_t)cap, sizeof(double));
        c->ft = util_alloc((size_t)cap, sizeof(double));
        c->xi = util_alloc((size_t)cap, sizeof(double));
        c->theta = util_alloc((size_t)cap, sizeof(double));
        c->cap = cap;
    }
    c->n = total;
#pragma omp parallel for schedule(static)
    for (long e = 0; e < total; e++) {
        int sl = slot[e], i = at[owner[e]], j = nl->nb[sl];
        double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i];
        double inv = 1.0 / sqrt(dx * dx + dy * dy), nx = dx * inv, ny = dy * inv;
        c->i[e] = owner[e];
        c->j[e] = g->id[j];
        c->fn[e] = nl->pfx[sl] * nx + nl->pfy[sl] * ny;
        c->ft[e] = -nl->pfx[sl] * ny + nl->pfy[sl] * nx;
        c->xi[e] = -nl->xix[sl] * ny + nl->xiy[sl] * nx;
        c->theta[e] = nl->rol[sl];
    }
    util_free(owner);
    util_free(slot);
    util_free(at);
}
