/* Test 6a: a head-on collision of two grains of the mean mass. The measured
 * restitution must equal e_n and the contact duration pi / omega_d (linear
 * spring-dashpot) within 1%. The clamp F_n >= 0 ends the contact slightly
 * early and raises e by a relative O(zeta^2): 0.3% at the default e_n = 0.9,
 * 10% at e_n = 0.5, so the check covers the weakly damped range of SPEC 2. */
#include <math.h>

#include "check.h"
#include "forces.h"
#include "timestep.h"

static void collide(double e_n)
{
    params p = params_default();
    p.e_n = e_n;
    p.gravity = 0.0;
    p.c_roll = 0.0;
    p.c_dt = 1.0 / 200.0;
    sim s;
    check_two_grains(&s, &p);
    double r = s.g.r[0], v0 = 0.01;
    s.g.x[0] = -r - 0.3 * v0 * 50 * s.m.dt;
    s.g.x[1] = r + 0.3 * v0 * 50 * s.m.dt;
    s.g.y[0] = s.g.y[1] = 0.0;
    s.g.vx[0] = v0;
    s.g.vx[1] = -v0;
    sim_start(&s);

    /* Overlap before and after each step; its zero crossings, interpolated
     * linearly, give the start and end of the contact. */
    double t_on = -1.0, t_off = -1.0;
    double prev = 2.0 * r - fabs(s.g.x[1] - s.g.x[0]);
    for (long it = 0; it < 100000 && t_off < 0.0; it++) {
        double t0 = s.t;
        timestep_run(&s, 1);
        double ov = 2.0 * r - fabs(s.g.x[1] - s.g.x[0]);
        if (prev <= 0.0 && ov > 0.0)
            t_on = t0 + s.m.dt * (-prev) / (ov - prev);
        if (prev > 0.0 && ov <= 0.0)
            t_off = t0 + s.m.dt * prev / (prev - ov);
        prev = ov;
    }
    /* Grain slots may have been reordered: the approach speed is symmetric. */
    double vrel = fabs(s.g.vx[1] - s.g.vx[0]);
    double e_meas = vrel / (2.0 * v0);

    double meff = 0.25;
    double w0 = sqrt(s.m.kn / meff), zeta = s.m.gn / (2.0 * w0);
    double t_c = ESH_PI / (w0 * sqrt(1.0 - zeta * zeta));
    printf("e_n = %g: contact from t = %.6g to %.6g\n", e_n, t_on, t_off);
    CHECK(t_on >= 0.0 && t_off > t_on, "no complete contact seen");
    CHECK_REL(e_meas, e_n, 0.01, "restitution");
    CHECK_REL(t_off - t_on, t_c, 0.01, "contact duration");
    sim_destroy(&s);
}

int main(void)
{
    collide(0.9);
    collide(0.95);
    return check_exit("test_collision");
}
