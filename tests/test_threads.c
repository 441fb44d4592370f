/* Test 6h: the state after 1000 steps of a frictional packing with walls
 * (mobile right wall under 10 p0, top wall moving) is bitwise identical for
 * 1, 2, 3 and 4 threads, from the packing's generation on: every grain, and
 * every wall's position, velocity, force and contact count.
 *
 * The force loop shares the grains out among its threads in chunks of
 * FORCES_GRAIN_CHUNK (forces.h), so a wall's force is a sum of several
 * threads' partials only when the grains touching it lie in several chunks.
 * The grains on the right wall and on the top wall (after the Morton reorder
 * of the last rebuild) must lie in at least three chunks each, or the test
 * would not see a wall-force sum whose bits depend on how the grains are
 * split. N = 7680 gives eight chunks and a cell grid of 63 x 63, just under
 * the Morton curve's 64: its halves cut the right and top edges, whose grains
 * then lie in four and three chunks. (At N = 8192 the grid is 65 x 65, and the
 * last column and row alone, so every grain on those walls, come last on the
 * curve, in one chunk.) FIRE is cut at 2000 iterations to keep the test
 * short: the packing is jammed but need not be at rest, since it is shaken.
 * A team of several threads stores the grains in another order than one
 * thread (cells_group_shares groups each thread's share by its edges), and the
 * test checks that it does: the bits must not depend on that order either. */
#include <omp.h>

#include "check.h"
#include "forces.h"
#include "timestep.h"

#define N 7680
#define FIRE_ITERATIONS 2000
#define MIN_CHUNKS 3

static void run(sim *s, int threads)
{
    omp_set_num_threads(threads);
    check_jammed(s, N, 21);
    packing_fire(s, check_ftol(s), FIRE_ITERATIONS);
    s->proto.mu = 0.6;
    check_shake(s, 2, 0.4, 0.0);
    sim_setup_walls(s);
    s->walls[WALL_TOP].mode = WALL_VELOCITY;
    s->walls[WALL_TOP].vel = -0.01;
    /* Keep the jammed box's pressure on the mobile wall. */
    s->walls[WALL_RIGHT].pressure = 10.0;
    sim_start(s);
    s->nl.rebuilds = 0; /* count the rebuilds of the run alone */
    timestep_run(s, 1000);
}

/* Number of the force loop's grain chunks that hold a grain touching wall w. */
static int wall_chunks(const sim *s, int w)
{
    int chunks = 0, last = -1;
    for (int i = 0; i < s->g.n; i++)
        if (forces_wall_push(s, w, i) > 0.0 && i / FORCES_GRAIN_CHUNK != last) {
            last = i / FORCES_GRAIN_CHUNK;
            chunks++;
        }
    return chunks;
}

int main(void)
{
    sim ref;
    run(&ref, 1);
    printf("  1 thread: %ld rebuilds, right wall at %.12f\n", ref.nl.rebuilds, ref.walls[WALL_RIGHT].pos);
    CHECK(ref.nl.rebuilds >= 3, "the run must rebuild the list");
    const int chunks = (N + FORCES_GRAIN_CHUNK - 1) / FORCES_GRAIN_CHUNK;
    for (int w = WALL_RIGHT; w <= WALL_TOP; w++) {
        const char *name = w == WALL_RIGHT ? "right" : "top";
        int c = wall_chunks(&ref, w);
        printf("  %s wall: %d grains touching it, in %d of the %d grain chunks\n", name,
               ref.walls[w].contacts, c, chunks);
        CHECK(c >= MIN_CHUNKS, "the %s wall's grains lie in %d < %d grain chunks", name, c, MIN_CHUNKS);
    }
    for (int t = 2; t <= 4; t++) {
        sim s;
        run(&s, t);
        int diff = check_state_diff(&ref, &s), moved = 0;
        for (int i = 0; i < N; i++)
            moved += s.g.id[i] != ref.g.id[i];
        printf("  %d threads: %d grains or walls differ from 1 thread; %d grains stored elsewhere\n",
               t, diff, moved);
        CHECK(diff == 0, "%d threads: %d grains or walls differ", t, diff);
        CHECK(moved > 0, "%d threads: the grains must be stored in another order", t);
        sim_destroy(&s);
    }
    sim_destroy(&ref);
    return check_exit("test_threads");
}
