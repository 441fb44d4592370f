/* Test 6c: with damping, rolling resistance and gravity off, a dense
 * frictionless box of 1000 grains between fixed walls, jammed and then
 * shaken with random velocities, conserves total energy
 * (kinetic + grain and wall springs) within 1e-3 relative over 10^4 steps at
 * the default dt, and the largest deviation shrinks about fourfold (between
 * 3 and 5.5) when dt is halved over the same time: velocity Verlet is second
 * order. */
#include <math.h>

#include "check.h"
#include "diag.h"
#include "forces.h"
#include "timestep.h"

static double total_energy(const sim *s)
{
    diag d = diag_measure(s);
    return d.ke_trans + d.ke_rot + d.pe_contacts + d.pe_walls;
}

/* Largest |E - E0| / E0 over `time` T0, stepping at c_dt, from a fixed start. */
static double max_drift(double c_dt, double *e0, long *steps)
{
    sim s;
    check_packing(&s, 1000, 7, 0.0, 0);
    s.p.e_n = 1.0;
    s.p.c_roll = 0.0;
    s.proto.gravity = 0.0;
    s.p.wall_zeta = 0.0;
    s.p.c_dt = c_dt;
    char msg[256];
    CHECK(sim_derive(&s, msg, sizeof msg) == 0, "%s", msg);
    for (int k = 0; k < WALL_COUNT; k++)
        s.walls[k].zeta = s.walls[k].gamma = 0.0;
    /* Velocities up to 0.5 L0/T0: a third of the energy is kinetic, and grains
     * travel several diameters, opening and closing many contacts. */
    double vamp = 1.0;
    check_shake(&s, 3, vamp, 0.0);
    forces_compute(&s);
    double E0 = total_energy(&s), dev = 0.0;
    long n = (long)llround(1e4 * (1.0 / 50.0) / c_dt);
    for (long k = 0; k < n; k++) {
        timestep_run(&s, 1);
        dev = fmax(dev, fabs(total_energy(&s) - E0));
    }
    *e0 = E0;
    *steps = n;
    diag d = diag_measure(&s);
    printf("  c_dt = %.4f: %ld steps, E0 = %.6e, coordination %.2f, max |dE|/E0 = %.3e\n", c_dt, n,
           E0, d.coordination, dev / E0);
    sim_destroy(&s);
    return dev / E0;
}

int main(void)
{
    double e1, e2;
    long n1, n2;
    double d1 = max_drift(1.0 / 50.0, &e1, &n1);
    double d2 = max_drift(1.0 / 100.0, &e2, &n2);
    CHECK(n1 == 10000, "default dt must run 10^4 steps, ran %ld", n1);
    CHECK(e1 == e2, "both runs must start from the same state");
    CHECK(d1 < 1e-3, "relative energy drift %.3e exceeds 1e-3", d1);
    double ratio = d1 / d2;
    printf("  deviation ratio dt / (dt/2) = %.3f (second order: 4)\n", ratio);
    CHECK(ratio > 3.0 && ratio < 5.5, "deviation ratio %.3f not about 4", ratio);
    return check_exit("test_energy");
}
