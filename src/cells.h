/* cells.h: a uniform cell grid over the grains, keyed along a Morton curve.
 *
 * Cells are numbered by the Morton (Z-order) code of their (cx, cy), so that
 * sorting grains by cell key also orders them along the curve: neighbouring
 * cells, and so neighbouring grains, sit close together in memory. */
#ifndef ESH_CELLS_H
#define ESH_CELLS_H

#include <stdint.h>

/* The largest grid cells_build accepts (cells.c says why): at most
 * CELLS_SIDE_MAX cells a side, and CELLS_PER_GRAIN N + CELLS_SLACK in all. */
#define CELLS_SIDE_MAX 8192
#define CELLS_PER_GRAIN 64
#define CELLS_SLACK 65536

#include "grains.h"

typedef struct {
    int nx, ny;        /* cells along x and y */
    double xlo, ylo;   /* lower-left corner of the grid [L0] */
    double h;          /* cell side [L0], at least the interaction range */
    int nkey;          /* size of the Morton key space, (2^b)^2 >= nx, ny */
    int *start;        /* nkey + 1 offsets into order[] */
    int *order;        /* grain storage indices sorted by cell key, then by index */
    int *key;          /* cell key of each grain (by storage index) */
    int cap_key;       /* allocated length of start[] */
    int cap_n;         /* allocated length of order[] and key[] */
    double extent[4];  /* the grains' xlo, xhi, ylo, yhi at the last build, also a failed one */
} cells;

void cells_init(cells *c);
void cells_destroy(cells *c);

/* Bins the grains into cells of side h_min by a counting sort. Returns 0, or
 * -1, leaving the grid as it was, when a position is not finite or the grains
 * span more cells than allowed above (c->extent says where they are). */
int cells_build(cells *c, const grains *g, double h_min);

/* Reorders c->order (the grains sorted by cell key) within each thread's
 * share of the step loop's grain chunks: nt threads, chunks of `chunk` grains,
 * thread t's share the chunks that share_first gives it (share.h). In each
 * share the grains whose cell neighbours a cell holding another share's grains
 * move to its ends, those next to a lower share first and those next to only
 * higher ones last, each group keeping its Morton order. The grains that one
 * thread writes and another reads at every step then fill a few cache lines at
 * the shares' edges, not one line each scattered along the curve. No share
 * changes size, and nothing is done for one thread. */
void cells_group_shares(cells *c, int n, int nt, int chunk);

/* Morton key of cell (cx, cy): the bits of cx and cy interleaved. */
static inline uint32_t cells_morton(uint32_t cx, uint32_t cy)
{
    uint32_t k = 0;
    for (int b = 0; b < 16; b++)
        k |= ((cx >> b) & 1u) << (2 * b) | ((cy >> b) & 1u) << (2 * b + 1);
    return k;
}

/* Cell coordinates of a point, clamped into the grid. */
static inline void cells_locate(const cells *c, double x, double y, int *cx, int *cy)
{
    int ix = (int)((x - c->xlo) / c->h);
    int iy = (int)((y - c->ylo) / c->h);
    *cx = ix < 0 ? 0 : (ix >= c->nx ? c->nx - 1 : ix);
    *cy = iy < 0 ? 0 : (iy >= c->ny ? c->ny - 1 : iy);
}

#endif
