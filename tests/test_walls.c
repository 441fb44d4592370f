/* Test 6f: walls. (1) A grain resting on the bottom wall under gravity settles
 * at overlap m g / k_wall, k_wall = walls.stiffness kN / sqrt(N), within 1e-6
 * relative, at walls.stiffness 1 and 16. (2) In a relaxed static
 * packing the force of the grains on the mobile right wall balances the
 * external load p0 H within 1e-4 relative. */
#include <math.h>

#include "check.h"
#include "diag.h"
#include "timestep.h"

static void resting_grain(double stiffness)
{
    params p = params_default();
    p.n = 2;
    p.wall_k = stiffness;
    p.top_mode = WALL_FIXED;
    sim s;
    sim_init(&s, &p);
    char msg[256];
    CHECK(sim_derive(&s, msg, sizeof msg) == 0, "%s", msg);
    sim_setup_walls(&s);
    s.walls[WALL_LEFT].pos = -10.0;
    s.walls[WALL_BOTTOM].pos = 0.0;
    s.walls[WALL_RIGHT].pos = 10.0;
    s.walls[WALL_RIGHT].mode = WALL_FIXED;
    s.walls[WALL_TOP].pos = 10.0;
    s.g.x[0] = -3.0;
    s.g.x[1] = 3.0;
    for (int i = 0; i < 2; i++)
        s.g.y[i] = s.g.r[i]; /* just touching */
    sim_start(&s);
    const double k_wall = stiffness * p.kn / sqrt(2.0);
    double tau = sqrt(1.0 / (s.g.im[0] * k_wall)); /* wall contact time scale */
    timestep_run(&s, (long)(200.0 * tau / s.m.dt));
    for (int i = 0; i < 2; i++) {
        double m = 1.0 / s.g.im[i];
        double overlap = s.g.r[i] - s.g.y[i];
        char what[64];
        snprintf(what, sizeof what, "overlap of grain %d on the bottom wall (stiffness %g)",
                 s.g.id[i], stiffness);
        CHECK_REL(overlap, m * p.gravity / k_wall, 1e-6, what);
    }
    sim_destroy(&s);
}

static void mobile_wall_balance(void)
{
    sim s;
    check_packing(&s, 400, 5, 0.6, 1);
    sim_setup_walls(&s); /* soft fixed walls, mobile right wall under p0 */
    s.walls[WALL_TOP].mode = WALL_FIXED;
    s.proto.damp_global = 20.0; /* relaxation only: damps grains and the wall */
    sim_start(&s);
    diag d;
    long steps = 0;
    do {
        timestep_run(&s, 2000);
        steps += 2000;
        d = diag_measure(&s);
    } while ((d.ke_trans + d.ke_rot) / s.g.n > 1e-12 && steps < 200000);
    double load = s.walls[WALL_RIGHT].pressure * sim_height(&s);
    printf("  relaxed after %ld steps: kinetic energy per grain %.2e, wall speed %.2e\n", steps,
           (d.ke_trans + d.ke_rot) / s.g.n, s.walls[WALL_RIGHT].vel);
    CHECK((d.ke_trans + d.ke_rot) / s.g.n <= 1e-12, "packing did not come to rest");
    CHECK_REL(s.walls[WALL_RIGHT].force, load, 1e-4, "grain force on the mobile wall / p0 H");
    sim_destroy(&s);
}

int main(void)
{
    resting_grain(1.0);
    resting_grain(16.0);
    mobile_wall_balance();
    return check_exit("test_walls");
}
