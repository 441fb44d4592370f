/* cells_group_shares (cells.h): in a jammed packing of N = 7680 grains (eight
 * grain chunks of the step loop, a 63 x 63 cell grid) and for teams of 2, 3
 * and 4 threads, the grouped order is exactly the stable partition of the
 * Morton order that its definition gives, recomputed here by brute force over
 * every pair of grains in neighbouring cells:
 *   1. each thread's share holds the same grains as before, at the same size;
 *   2. in it, the grains next to a lower share come first, then those next to
 *      none, then those next to higher shares only, each group in Morton order;
 *   3. every grain with a neighbour-list partner (closer than r_i + r_j + skin)
 *      in another share is at one of its share's ends (not in the middle group);
 *   4. those grains fill at most two thirds of the cache lines (8 grains)
 *      they fill in the Morton order: the point of the grouping (about half
 *      measured).
 * And nothing moves for one thread, or for a packing of one chunk. */
#include <stdlib.h>

#include "cells.h"
#include "check.h"
#include "forces.h"
#include "share.h"

#define N 7680

/* Share of the step loop's grain chunks holding storage position p. */
static int share_of(int p, int nt)
{
    const int nc = (N + FORCES_GRAIN_CHUNK - 1) / FORCES_GRAIN_CHUNK;
    int t = 0;
    while (t + 1 < nt && p >= FORCES_GRAIN_CHUNK * share_first(nc, t + 1, nt))
        t++;
    return t;
}

/* Distinct cache lines of 8 grains holding the flagged positions. */
static int lines(const int *flag, int n)
{
    int count = 0;
    for (int l = 0; l * 8 < n; l++) {
        int any = 0;
        for (int p = 8 * l; p < n && p < 8 * l + 8; p++)
            any |= flag[p];
        count += any;
    }
    return count;
}

static void check_team(const sim *s, const cells *morton, int nt)
{
    const grains *g = &s->g;
    const int n = g->n;
    cells c = *morton;
    c.order = util_alloc((size_t)n, sizeof(int));
    memcpy(c.order, morton->order, (size_t)n * sizeof(int));
    cells_group_shares(&c, n, nt, FORCES_GRAIN_CHUNK);

    /* The groups by brute force, and the grains with list partners across. */
    int *cx = util_alloc((size_t)n, sizeof(int)), *cy = util_alloc((size_t)n, sizeof(int));
    int *group = util_alloc((size_t)n, sizeof(int)), *cross = util_alloc((size_t)n, sizeof(int));
    for (int p = 0; p < n; p++) {
        const int i = morton->order[p];
        cells_locate(morton, g->x[i], g->y[i], &cx[p], &cy[p]);
    }
    for (int p = 0; p < n; p++) {
        int lower = 0, higher = 0, t = share_of(p, nt);
        cross[p] = 0;
        for (int o = 0; o < n; o++) {
            int u = share_of(o, nt);
            if (u == t || abs(cx[o] - cx[p]) > 1 || abs(cy[o] - cy[p]) > 1)
                continue;
            lower |= u < t;
            higher |= u > t;
            const int i = morton->order[p], j = morton->order[o];
            const double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i];
            const double rc = g->r[i] + g->r[j] + s->m.skin;
            cross[p] |= dx * dx + dy * dy < rc * rc;
        }
        group[p] = lower ? 0 : (higher ? 2 : 1);
    }

    int *want = util_alloc((size_t)n, sizeof(int)), *cross_after = util_alloc((size_t)n, sizeof(int));
    int same_shares = 1, middle_cross = 0, o = 0;
    for (int t = 0; t < nt; t++) {
        int p0 = o;
        for (int e = 0; e < 3; e++)
            for (int p = 0; p < n; p++)
                if (share_of(p, nt) == t && group[p] == e) {
                    want[o] = morton->order[p];
                    cross_after[o] = cross[p];
                    middle_cross += e == 1 && cross[p];
                    o++;
                }
        for (int p = p0; p < o; p++)
            same_shares &= share_of(p, nt) == t;
    }
    int differ = 0, moved = 0;
    for (int p = 0; p < n; p++) {
        differ += c.order[p] != want[p];
        moved += c.order[p] != morton->order[p];
    }
    int before = lines(cross, n), after = lines(cross_after, n);
    printf("  %d threads: %d grains moved, %d not where the definition puts them; grains with "
           "partners across: %d in the middle groups, on %d cache lines (%d in Morton order)\n",
           nt, moved, differ, middle_cross, after, before);
    CHECK(same_shares && o == n, "%d threads: the shares must keep their sizes", nt);
    CHECK(moved > 0, "%d threads: the grouping must move grains", nt);
    CHECK(differ == 0, "%d threads: %d grains out of the stable partition", nt, differ);
    CHECK(middle_cross == 0, "%d threads: %d grains with partners across in the middle", nt,
          middle_cross);
    CHECK(3 * after <= 2 * before, "%d threads: %d cache lines against %d in Morton order", nt, after,
          before);
    util_free(cross_after);
    util_free(want);
    util_free(cross);
    util_free(group);
    util_free(cy);
    util_free(cx);
    util_free(c.order);
}

/* Whether cells_group_shares leaves the order of n grains for nt threads. */
static int unchanged(const cells *morton, int n, int nt)
{
    cells c = *morton;
    c.order = util_alloc((size_t)n, sizeof(int));
    memcpy(c.order, morton->order, (size_t)n * sizeof(int));
    cells_group_shares(&c, n, nt, FORCES_GRAIN_CHUNK);
    int same = memcmp(c.order, morton->order, (size_t)n * sizeof(int)) == 0;
    util_free(c.order);
    return same;
}

int main(void)
{
    sim s;
    check_jammed(&s, N, 21);
    cells morton;
    cells_init(&morton);
    CHECK(cells_build(&morton, &s.g, 2.0 * s.m.r_max + s.m.skin) == 0, "the grains must bin");
    printf("  %d grains, %d x %d cells, %d grain chunks\n", N, morton.nx, morton.ny,
           (N + FORCES_GRAIN_CHUNK - 1) / FORCES_GRAIN_CHUNK);
    for (int nt = 2; nt <= 4; nt++)
        check_team(&s, &morton, nt);
    /* A packing of one chunk: every grain in thread 0's share. */
    sim s1;
    check_jammed(&s1, FORCES_GRAIN_CHUNK, 22);
    cells one_chunk;
    cells_init(&one_chunk);
    CHECK(cells_build(&one_chunk, &s1.g, 2.0 * s1.m.r_max + s1.m.skin) == 0, "the grains must bin");
    int one = unchanged(&morton, N, 1), small = unchanged(&one_chunk, FORCES_GRAIN_CHUNK, 4);
    printf("  one thread: %s; %d grains (one chunk) on 4 threads: %s\n", one ? "unchanged" : "MOVED",
           FORCES_GRAIN_CHUNK, small ? "unchanged" : "MOVED");
    CHECK(one, "one thread: the order must not change");
    CHECK(small, "one chunk: the order must not change");
    cells_destroy(&one_chunk);
    sim_destroy(&s1);
    cells_destroy(&morton);
    sim_destroy(&s);
    return check_exit("test_cells");
}
