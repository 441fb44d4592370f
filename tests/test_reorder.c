/* Test 6e: storage order never changes results. Two copies of a dense
 * frictional packing, one Morton-reordered at every list rebuild and one never
 * reordered, shaken and run 2000 steps with the walls active, end bitwise
 * identical grain by grain (matched by id), walls included. */
#include "check.h"
#include "timestep.h"

static void run(sim *s, int reorder)
{
    check_packing(s, 1200, 11, 0.6, 0);
    s->p.reorder = reorder;
    /* Shuffle storage order so the never-reordered run starts far from Morton. */
    if (!reorder) {
        int n = s->g.n;
        int *perm = util_alloc((size_t)n, sizeof(int));
        for (int k = 0; k < n; k++)
            perm[k] = (int)((k * 7919L) % n);
        grains_permute(&s->g, perm);
        util_free(perm);
    }
    check_shake(s, 9, 0.6, 0.0);
    sim_setup_walls(s);
    s->walls[WALL_TOP].mode = WALL_VELOCITY;
    s->walls[WALL_TOP].vel = -0.01;
    sim_start(s);
    s->nl.rebuilds = 0; /* count the rebuilds of the run alone */
    timestep_run(s, 2000);
}

int main(void)
{
    sim a, b;
    run(&a, 1);
    run(&b, 0);
    int moved = 0;
    for (int i = 0; i < b.g.n; i++)
        moved += b.g.id[i] != a.g.id[i];
    printf("  rebuilds: %ld (reordered) and %ld; grains at different slots: %d of %d\n", a.nl.rebuilds,
           b.nl.rebuilds, moved, a.g.n);
    CHECK(a.nl.rebuilds >= 5, "the run must rebuild (and reorder) several times");
    CHECK(moved > a.g.n / 2, "the two storage orders must differ");
    int diff = check_state_diff(&a, &b);
    printf("  grains or walls differing in any bit: %d\n", diff);
    CHECK(diff == 0, "%d grains or walls differ between storage orders", diff);
    sim_destroy(&a);
    sim_destroy(&b);
    return check_exit("test_reorder");
}
