/* Test 6b: grain B is dragged tangentially round grain A on a circle, so the
 * overlap, and so the normal load, stays fixed. While the spring is loading, |F_t| < mu F_n and F_t is
 * the spring-dashpot value; once sliding, |F_t| = mu F_n to 1e-12 and opposes
 * the motion; on reversal the contact sticks again, then slides the other way. */
#include <math.h>

#include "check.h"
#include "forces.h"

int main(void)
{
    params p = params_default();
    p.gravity = 0.0;
    p.mu = 0.5;
    sim s;
    check_two_grains(&s, &p);

    double r = s.g.r[0], delta = 1e-3 * r, v = 0.02, D = 2.0 * r - delta, theta = 0.0;
    int a = 0, b = 1; /* slots of ids 0 and 1 before sim_start */
    s.g.x[a] = 0.0;
    s.g.y[a] = 0.0;
    s.g.x[b] = 0.0;
    s.g.y[b] = 2.0 * r - delta;
    sim_start(&s);
    int slot[2];
    check_slots(&s.g, slot);
    a = slot[0];
    b = slot[1];

    const double fn = s.m.kn * delta, lim = p.mu * fn, dt = s.m.dt;
    const double meff = 0.25, damp = s.m.gt * meff * v;
    int n_stick = 0, n_slide = 0, n_restick = 0, n_reslide = 0;
    double xi = 0.0; /* expected spring, along +x */
    for (int it = 0; it < 400; it++) {
        double dir = it < 200 ? 1.0 : -1.0; /* drag along +x, then back */
        theta += dir * v * dt / D;
        double mx = cos(theta), my = -sin(theta); /* direction of the drag */
        s.g.x[b] = D * sin(theta);
        s.g.y[b] = D * cos(theta);
        s.g.vx[b] = dir * v * mx;
        s.g.vy[b] = dir * v * my;
        forces_compute(&s);
        double ft = s.g.fx[b] * mx + s.g.fy[b] * my; /* along the drag */
        double fny = s.g.fx[b] * sin(theta) + s.g.fy[b] * cos(theta);
        CHECK(fabs(fny - fn) <= 1e-9 * fn, "normal force %.12g, expected %.12g", fny, fn);
        xi += dir * v * dt;
        double trial = -s.m.kt * xi - dir * damp;
        if (fabs(trial) < lim) {
            CHECK(fabs(ft) < lim, "step %d: sticking but |F_t| = %.12g >= mu F_n = %.12g", it, fabs(ft), lim);
            CHECK(fabs(ft - trial) <= 1e-6 * lim, "step %d: F_t = %.12g, spring-dashpot %.12g", it, ft, trial);
            if (dir > 0) n_stick++; else n_restick++;
        } else {
            CHECK(fabs(fabs(ft) - lim) <= 1e-12 * lim, "step %d: sliding |F_t| = %.15g != mu F_n = %.15g", it, fabs(ft), lim);
            CHECK(ft * dir < 0.0, "step %d: friction does not oppose the motion", it);
            xi = -copysign(lim, trial) / s.m.kt;
            if (dir > 0) n_slide++; else n_reslide++;
        }
    }
    printf("  steps sticking %d, sliding %d; after reversal sticking %d, sliding %d\n", n_stick, n_slide,
           n_restick, n_reslide);
    CHECK(n_stick > 5 && n_slide > 5 && n_restick > 5 && n_reslide > 5, "all four regimes must be seen");
    sim_destroy(&s);
    return check_exit("test_friction");
}
