/* Test 6i: pair symmetry. For random two-grain contacts (overlap, velocities,
 * spins, loaded spring, sticking or sliding): the force on i from j is exactly
 * minus the force on j from i; the torques conserve angular momentum up to the
 * overlap lever, tau_i + tau_j + (x_j - x_i) x F_j = -delta F_t (1e-12
 * relative); and exchanging the two grains' ids (so the other one owns the
 * pair) mirrors every force and torque to 1e-14 relative. In a packing, the
 * grain forces sum to the wall forces plus gravity (1e-12 relative). */
#include <math.h>

#include "check.h"
#include "forces.h"
#include "timestep.h"

/* A two-grain system; grain data are given by id, storage follows sim_start. */
typedef struct {
    double x[2], y[2], vx[2], vy[2], w[2], r[2];
    double xi; /* spring along the tangent of the pair seen from id 0 */
} pair_state;

static void evaluate(const pair_state *ps, int swap, double f[2][3])
{
    params p = params_default();
    p.n = 2;
    p.gravity = 0.0;
    p.top_mode = WALL_FIXED;
    sim s;
    sim_init(&s, &p);
    for (int k = 0; k < 2; k++) {
        int src = swap ? 1 - k : k; /* grain id k takes the data of pair member src */
        s.g.x[k] = ps->x[src];
        s.g.y[k] = ps->y[src];
        s.g.vx[k] = ps->vx[src];
        s.g.vy[k] = ps->vy[src];
        s.g.w[k] = ps->w[src];
        s.g.r[k] = ps->r[src];
    }
    grains_set_mass(&s.g);
    char msg[256];
    sim_derive(&s, msg, sizeof msg);
    sim_setup_walls(&s);
    s.walls[WALL_LEFT].pos = s.walls[WALL_BOTTOM].pos = -10.0;
    s.walls[WALL_RIGHT].pos = s.walls[WALL_TOP].pos = 10.0;
    s.walls[WALL_RIGHT].mode = WALL_FIXED;
    sim_rebuild(&s);
    /* Load the spring: the owner is id 0; its tangent is (-ny, nx) with n from
     * id 0 to id 1, which flips with the swap, and so does the spring vector. */
    int slot[2];
    check_slots(&s.g, slot);
    int own = slot[0], oth = slot[1];
    double dx = s.g.x[oth] - s.g.x[own], dy = s.g.y[oth] - s.g.y[own], d = hypot(dx, dy);
    s.nl.xix[0] = -ps->xi * dy / d;
    s.nl.xiy[0] = ps->xi * dx / d;
    forces_compute(&s);
    for (int k = 0; k < 2; k++) {
        int src = swap ? 1 - k : k;
        f[src][0] = s.g.fx[slot[k]];
        f[src][1] = s.g.fy[slot[k]];
        f[src][2] = s.g.tq[slot[k]];
    }
    sim_destroy(&s);
}

static void random_pairs(void)
{
    int sliding = 0, worst_am = 0;
    double max_am = 0.0, max_mirror = 0.0;
    for (uint64_t k = 0; k < 200; k++) {
        pair_state ps;
        double u[12];
        for (int q = 0; q < 12; q++)
            u[q] = rng_uniform(77, (uint64_t)q + 100, k);
        ps.r[0] = 0.2 + 0.2 * u[0];
        ps.r[1] = 0.2 + 0.2 * u[1];
        double ang = 2.0 * ESH_PI * u[2], d = (ps.r[0] + ps.r[1]) * (1.0 - 0.01 * u[3]);
        ps.x[0] = 0.1 * u[4];
        ps.y[0] = 0.1 * u[5];
        ps.x[1] = ps.x[0] + d * cos(ang);
        ps.y[1] = ps.y[0] + d * sin(ang);
        for (int g = 0; g < 2; g++) {
            ps.vx[g] = u[6 + g] - 0.5;
            ps.vy[g] = u[8 + g] - 0.5;
            ps.w[g] = 20.0 * (u[10 + g] - 0.5);
        }
        ps.xi = 0.02 * (ps.r[0] + ps.r[1]) * (u[3] - 0.5) * (k % 2 ? 1.0 : 1e-3);
        double f[2][3], g2[2][3];
        evaluate(&ps, 0, f);
        evaluate(&ps, 1, g2);
        /* Overlap, and tangential force on member 1 along t = (-n_y, n_x). */
        double delta = ps.r[0] + ps.r[1] - d;
        double ft = -f[1][0] * sin(ang) + f[1][1] * cos(ang);
        CHECK(f[0][0] == -f[1][0] && f[0][1] == -f[1][1], "pair %d: F_ij != -F_ji", (int)k);
        /* Angular momentum about the origin. */
        double L = f[0][2] + f[1][2] + (ps.x[0] * f[0][1] - ps.y[0] * f[0][0]) +
                   (ps.x[1] * f[1][1] - ps.y[1] * f[1][0]);
        double scale = hypot(f[1][0], f[1][1]) * (ps.r[0] + ps.r[1]);
        double am = fabs(L - (-delta * ft)) / scale;
        if (am > max_am) {
            max_am = am;
            worst_am = (int)k;
        }
        for (int g = 0; g < 2; g++)
            for (int c = 0; c < 3; c++) {
                double sc = c < 2 ? hypot(f[g][0], f[g][1]) : scale;
                max_mirror = fmax(max_mirror, fabs(f[g][c] - g2[g][c]) / sc);
            }
        double fn = fabs(f[1][0] * cos(ang) + f[1][1] * sin(ang));
        sliding += fabs(ft) >= 0.6 * fn * (1.0 - 1e-9);
    }
    printf("  200 random pairs (%d sliding): angular momentum error %.2e (pair %d), mirror error %.2e\n",
           sliding, max_am, worst_am, max_mirror);
    CHECK(sliding > 20 && sliding < 180, "need both sticking and sliding pairs, got %d sliding", sliding);
    CHECK(max_am <= 1e-12, "torques do not balance: %.3e relative", max_am);
    CHECK(max_mirror <= 1e-14, "swapping ids changes forces by %.3e relative", max_mirror);
}

static void packing_balance(void)
{
    sim s;
    check_shaken_run(&s, 800, 3, 8, 0.3, 0.0, 200);
    double sx = 0.0, sy = 0.0, mg = 0.0, scale = 0.0;
    for (int i = 0; i < s.g.n; i++) {
        sx += s.g.fx[i];
        sy += s.g.fy[i];
        mg += s.proto.gravity / s.g.im[i];
        scale += hypot(s.g.fx[i], s.g.fy[i]);
    }
    double wx = s.walls[WALL_LEFT].force - s.walls[WALL_RIGHT].force;
    double wy = s.walls[WALL_BOTTOM].force - s.walls[WALL_TOP].force - mg;
    double err = hypot(sx - wx, sy - wy) / (s.walls[WALL_RIGHT].force + s.walls[WALL_TOP].force);
    printf("  packing: sum of grain forces (%.6e, %.6e), walls + gravity (%.6e, %.6e), rel error %.2e\n",
           sx, sy, wx, wy, err);
    CHECK(err <= 1e-12, "internal forces do not cancel: %.3e relative", err);
    sim_destroy(&s);
}

int main(void)
{
    random_pairs();
    packing_balance();
    return check_exit("test_symmetry");
}
