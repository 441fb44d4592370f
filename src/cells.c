#include "cells.h"

#include <math.h>
#include <string.h>

#include "share.h"
#include "util.h"

void cells_init(cells *c) { memset(c, 0, sizeof *c); }

void cells_destroy(cells *c)
{
    util_free(c->start);
    util_free(c->order);
    util_free(c->key);
    memset(c, 0, sizeof *c);
}

/* Sorts a short run of ints ascending (cells hold a handful of grains). */
static void sort_small(int *a, int len)
{
    for (int i = 1; i < len; i++) {
        int v = a[i], k = i - 1;
        while (k >= 0 && a[k] > v) {
            a[k + 1] = a[k];
            k--;
        }
        a[k + 1] = v;
    }
}

int cells_build(cells *c, const grains *g, double h_min)
{
    int n = g->n;
    double xlo = INFINITY, ylo = INFINITY, xhi = -INFINITY, yhi = -INFINITY;
    int nonfinite = 0; /* fmin and fmax pass NaN over */
#pragma omp parallel for schedule(static) reduction(min : xlo, ylo) reduction(max : xhi, yhi) \
    reduction(+ : nonfinite)
    for (int i = 0; i < n; i++) {
        nonfinite += !isfinite(g->x[i] + g->y[i]);
        xlo = fmin(xlo, g->x[i]);
        xhi = fmax(xhi, g->x[i]);
        ylo = fmin(ylo, g->y[i]);
        yhi = fmax(yhi, g->y[i]);
    }
    c->extent[0] = xlo;
    c->extent[1] = xhi;
    c->extent[2] = ylo;
    c->extent[3] = yhi;
    /* The grid's size, in double (no overflow) and NaN-safe. The Morton key
     * space is a power of two squared, held in an int: at most 8192 cells a
     * side (2^26 keys, 256 MiB of offsets). A packing fills about one cell in
     * two per grain, the thinnest gas prepare makes (phi 0.05) some 16: more
     * than CELLS_PER_GRAIN per grain means that grains have flown apart (and
     * would make every rebuild clear a grid far larger than the grains). */
    double nxd = floor((xhi - xlo) / h_min) + 1.0, nyd = floor((yhi - ylo) / h_min) + 1.0;
    if (nonfinite || !(nxd <= CELLS_SIDE_MAX && nyd <= CELLS_SIDE_MAX) ||
        !(nxd * nyd <= CELLS_PER_GRAIN * (double)n + CELLS_SLACK))
        return -1;
    c->h = h_min;
    c->xlo = xlo;
    c->ylo = ylo;
    c->nx = (int)nxd;
    c->ny = (int)nyd;
    int side = 1;
    while (side < c->nx || side < c->ny)
        side *= 2;
    c->nkey = side * side;

    if (c->cap_key < c->nkey + 1) {
        util_free(c->start);
        c->start = util_alloc((size_t)c->nkey + 1, sizeof(int));
        c->cap_key = c->nkey + 1;
    }
    if (c->cap_n < n) {
        util_free(c->order);
        util_free(c->key);
        c->order = util_alloc((size_t)n, sizeof(int));
        c->key = util_alloc((size_t)n, sizeof(int));
        c->cap_n = n;
    }
    int *start = c->start, *key = c->key, *order = c->order;
    memset(start, 0, ((size_t)c->nkey + 1) * sizeof(int));

    /* Count grains per cell (integer atomics: exact, order-free). */
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        int cx, cy;
        cells_locate(c, g->x[i], g->y[i], &cx, &cy);
        int k = (int)cells_morton((uint32_t)cx, (uint32_t)cy);
        key[i] = k;
#pragma omp atomic update
        start[k + 1]++;
    }
    util_scan(start, c->nkey);

    /* Scatter with atomic cursors, then sort each cell by storage index so the
     * result does not depend on which thread got there first. */
    int *cursor = util_alloc((size_t)c->nkey, sizeof(int));
    memcpy(cursor, start, (size_t)c->nkey * sizeof(int));
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        int pos;
#pragma omp atomic capture
        pos = cursor[key[i]]++;
        order[pos] = i;
    }
    util_free(cursor);
#pragma omp parallel for schedule(static)
    for (int k = 0; k < c->nkey; k++)
        sort_small(order + start[k], start[k + 1] - start[k]);
    return 0;
}

/* The bits of one coordinate of a Morton key: cells_morton's inverse. */
static uint32_t morton_coordinate(uint32_t k)
{
    uint32_t v = 0;
    for (int b = 0; b < 16; b++)
        v |= ((k >> (2 * b)) & 1u) << b;
    return v;
}

void cells_group_shares(cells *c, int n, int nt, int chunk)
{
    const int nc = (n + chunk - 1) / chunk;
    if (nt < 2 || nc < 2)
        return;
    int *first = util_alloc((size_t)nt + 1, sizeof(int)); /* each share's first grain */
    for (int t = 0; t <= nt; t++)
        first[t] = share_first_item(n, chunk, t, nt);
    int *share = util_alloc((size_t)n, sizeof(int)), *edge = util_alloc((size_t)n, sizeof(int));
    for (int t = 0; t < nt; t++)
        for (int p = first[t]; p < first[t + 1]; p++)
            share[p] = t;
    const int *start = c->start, *order = c->order, *key = c->key;
    /* edge[p]: 0 next to a lower share, 2 next to higher ones only, 1 inside.
     * A cell's grains are consecutive in the curve, so the shares present in
     * it run from that of its first grain to that of its last. */
#pragma omp parallel for schedule(static)
    for (int p = 0; p < n; p++) {
        const uint32_t k = (uint32_t)key[order[p]];
        const int cx = (int)morton_coordinate(k), cy = (int)morton_coordinate(k >> 1);
        const int t = share[p];
        int lower = 0, higher = 0;
        for (int qy = cy - 1; qy <= cy + 1; qy++)
            for (int qx = cx - 1; qx <= cx + 1; qx++) {
                if (qx < 0 || qy < 0 || qx >= c->nx || qy >= c->ny)
                    continue;
                const int q = (int)cells_morton((uint32_t)qx, (uint32_t)qy);
                if (start[q] == start[q + 1])
                    continue;
                lower |= share[start[q]] < t;
                higher |= share[start[q + 1] - 1] > t;
            }
        edge[p] = lower ? 0 : (higher ? 2 : 1);
    }
    int *grouped = util_alloc((size_t)n, sizeof(int));
#pragma omp parallel for schedule(static)
    for (int t = 0; t < nt; t++) {
        int o = first[t];
        for (int e = 0; e < 3; e++)
            for (int p = first[t]; p < first[t + 1]; p++)
                if (edge[p] == e)
                    grouped[o++] = order[p];
    }
    memcpy(c->order, grouped, (size_t)n * sizeof(int));
    util_free(grouped);
    util_free(edge);
    util_free(share);
    util_free(first);
}
