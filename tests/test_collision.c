/* Test 6a: a head-on collision of two grains of the mean mass, for e_n from
 * 0.5 to 0.95, at the default step (c_dt = 1/50) and a fine one (1/200).
 *
 * What the model should give. The overlap delta obeys delta'' = -w0^2 delta -
 * g delta' (w0^2 = kN / m_eff, g = gamma_n, decay b = g / 2, frequency wd^2 =
 * w0^2 - b^2) while F_n = m_eff (w0^2 delta + g delta') > 0. The clamp F_n >= 0
 * ends the contact at t*, when F_n reaches 0 with delta still > 0: wd t* = pi -
 * atan2(2 b wd, w0^2 - 2 b^2), and there delta' = -U exp(-b t*) for an approach
 * speed U exactly (Schwager and Poeschel, Phys. Rev. E 75, 051304, 2007), so
 *   e = exp(-b t*),  overlap lasting t* + 2 b / w0^2.
 * gamma_n comes from params_gamma_from_restitution, which inverts e_n =
 * exp(-pi b / wd), the restitution without the clamp; the clamp raises e above
 * e_n by 0.2% at e_n = 0.9 and by 10% at e_n = 0.5. That is the model, not the
 * time step: the fine step converges to it, not to e_n.
 *
 * What the integrator gives. Velocity Verlet with the force seen at the
 * half-step velocity (timestep.c) is, for the overlap and the half-step rate
 * u, the map u(n+1/2) = u(n-1/2) - dt (w0^2 delta(n) + g u(n-1/2)),
 * delta(n+1) = delta(n) + dt u(n+1/2). Its matrix has determinant 1 - g dt and
 * trace 2 - w0^2 dt^2 - g dt, so its eigenvalues are r exp(+-i th) with r^2 =
 * 1 - g dt, 2 r cos th = 2 - w0^2 dt^2 - g dt, and the overlap at the steps is
 * that of the continuous oscillator with decay b' = -ln(r) / dt and frequency
 * wd' = th / dt: b' = b (1 + b dt + O(dt^2)), a bias of first order in dt.
 * Its clamp (F_n = 0 at a step) is crossed where the force is near 0, which
 * costs O(dt^2). Its start costs O(dt): the first kick in contact stands for
 * the half step either side of its step, while the overlap began s dt before
 * that step (s in (0, 1], from the overlaps before and after), so it misses
 * (s > 1/2) or adds (s < 1/2) a time (s - 1/2) dt of the dashpot's force g U.
 * Hence, with e' the formula above for (b', wd'),
 *   e_dt = e' (1 + g dt (s - 1/2)) + O((w0 dt)^2),
 * and the overlap lasts as the formula gives for (b', wd'), + O((w0 dt)^2).
 *
 * Checks, for each e_n, step and entry phase s = 0.25, 0.75: the restitution
 * against e_dt within 0.25 (w0 dt)^2 (over e_n in [0.5, 0.95] and s in (0, 1]
 * the neglected terms reach 0.15 (w0 dt)^2 at most); the overlap's duration
 * against that of (b', wd') within 0.05 (w0 dt)^2 (0.02 at most), its ends
 * interpolated linearly; the restitution and the duration against the
 * continuous ones within g dt, the scale of the first-order bias, so 4 times
 * closer at the fine step; and gamma_n against e_n without the clamp within 1e-12. w0 dt = pi
 * c_dt for grains of equal mass: 0.25 (w0 dt)^2 is 1e-3 at the default step,
 * 6e-5 at the fine one. */
#include <math.h>

#include "check.h"
#include "timestep.h"

/* The clamped spring-dashpot of decay b and frequency wd: restitution, and in
 * *duration the time from first overlap until the grains part. */
static double clamped_restitution(double b, double wd, double *duration)
{
    const double w02 = b * b + wd * wd;
    const double t_end = (ESH_PI - atan2(2.0 * b * wd, w02 - 2.0 * b * b)) / wd;
    *duration = t_end + 2.0 * b / w02;
    return exp(-b * t_end);
}

static void collide(double e_n, double c_dt, double s_set)
{
    params p = params_default();
    p.e_n = e_n;
    p.gravity = 0.0;
    p.c_roll = 0.0;
    p.c_dt = c_dt;
    sim s;
    check_two_grains(&s, &p);
    const double r = s.g.r[0], v0 = 0.01, dt = s.m.dt, U = 2.0 * v0;
    /* Apart by 15 steps of approach and 1 - s_set more: the first step in
     * contact overlaps by s_set U dt. */
    const double gap = (16.0 - s_set) * U * dt;
    s.g.x[0] = -r - 0.5 * gap;
    s.g.x[1] = r + 0.5 * gap;
    s.g.y[0] = s.g.y[1] = 0.0;
    s.g.vx[0] = v0;
    s.g.vx[1] = -v0;
    sim_start(&s);

    /* Overlap before and after each step; its zero crossings, interpolated
     * linearly, give the start and end of the contact, and the first step in
     * contact its phase s. */
    double t_on = -1.0, t_off = -1.0, phase = 0.0;
    double prev = 2.0 * r - fabs(s.g.x[1] - s.g.x[0]);
    for (long it = 0; it < 100000 && t_off < 0.0; it++) {
        double t0 = s.t;
        timestep_run(&s, 1);
        double ov = 2.0 * r - fabs(s.g.x[1] - s.g.x[0]);
        if (prev <= 0.0 && ov > 0.0) {
            phase = ov / (ov - prev);
            t_on = t0 + dt * (1.0 - phase);
        }
        if (prev > 0.0 && ov <= 0.0)
            t_off = t0 + dt * prev / (prev - ov);
        prev = ov;
    }
    /* Grain slots may have been reordered: the approach speed is symmetric. */
    const double e_meas = fabs(s.g.vx[1] - s.g.vx[0]) / U;

    const double meff = 0.25, w0 = sqrt(s.m.kn / meff), g = s.m.gn, b = 0.5 * g;
    const double wd = sqrt(w0 * w0 - b * b);
    double t_cont, t_dt;
    const double e_cont = clamped_restitution(b, wd, &t_cont);
    /* The map's decay and frequency, and its start's correction. */
    const double rho = sqrt(1.0 - g * dt);
    const double th = acos((2.0 - w0 * w0 * dt * dt - g * dt) / (2.0 * rho));
    const double e_dt =
        clamped_restitution(-log(rho) / dt, th / dt, &t_dt) * (1.0 + g * dt * (phase - 0.5));
    const double w0dt2 = (w0 * dt) * (w0 * dt);
    printf("e_n = %g, c_dt = 1/%g, s = %.3f: contact from t = %.6g to %.6g\n", e_n, 1.0 / c_dt,
           phase, t_on, t_off);
    CHECK(t_on >= 0.0 && t_off > t_on, "no complete contact seen");
    CHECK_REL(exp(-ESH_PI * b / wd), e_n, 1e-12, "e_n from gamma_n, without the clamp");
    CHECK_REL(e_meas, e_dt, 0.25 * w0dt2, "restitution, at this step");
    CHECK_REL(t_off - t_on, t_dt, 0.05 * w0dt2, "contact duration, at this step");
    CHECK_REL(e_meas, e_cont, g * dt, "restitution, continuous");
    CHECK_REL(t_off - t_on, t_cont, g * dt, "contact duration, continuous");
    sim_destroy(&s);
}

int main(void)
{
    const double e_n[] = {0.5, 0.6, 0.7, 0.8, 0.9, 0.95};
    const double c_dt[] = {1.0 / 50.0, 1.0 / 200.0};
    const double s[] = {0.25, 0.75};
    for (int k = 0; k < 2; k++)
        for (int i = 0; i < 6; i++)
            for (int j = 0; j < 2; j++)
                collide(e_n[i], c_dt[k], s[j]);
    return check_exit("test_collision");
}
