/* Test 6h: the state after 1000 steps of a frictional packing with walls
 * (mobile right wall under p0, top wall moving) is bitwise identical for 1, 2,
 * 3 and 4 threads, from the packing's generation on. */
#include <omp.h>

#include "check.h"
#include "timestep.h"

static void run(sim *s, int threads)
{
    omp_set_num_threads(threads);
    check_packing(s, 1500, 21, 0.6, 0);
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

int main(void)
{
    sim ref;
    run(&ref, 1);
    printf("  1 thread: %ld rebuilds, right wall at %.12f\n", ref.nl.rebuilds, ref.walls[WALL_RIGHT].pos);
    CHECK(ref.nl.rebuilds >= 3, "the run must rebuild the list");
    for (int t = 2; t <= 4; t++) {
        sim s;
        run(&s, t);
        int diff = check_state_diff(&ref, &s);
        printf("  %d threads: %d grains or walls differ from 1 thread\n", t, diff);
        CHECK(diff == 0, "%d threads: %d grains or walls differ", t, diff);
        sim_destroy(&s);
    }
    sim_destroy(&ref);
    return check_exit("test_threads");
}
