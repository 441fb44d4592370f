/* The static response of a triangular crystal of equal disks against the
 * continuum solution for the crystal's moduli.
 *
 * The crystal: rows of equal disks at spacing a, each contact compressed by
 * an overlap that carries some p0, between the four walls (check_lattice);
 * springs unloaded, so that no contact is at the Coulomb limit. The inclusion at its centre is
 * the default one (same code as the twin runs).
 *
 * Its moduli. Under a homogeneous strain e every disk of a Bravais lattice is
 * equivalent, so the displacement is affine and, by the lattice's inversion
 * symmetry, no disk turns (the torques sum_c r kT (t . e b) cancel over the
 * six neighbours). A bond of length a along n then stretches by a n.e.n and
 * slips by a t.e.n, with energy (a^2 / 2)(kN (n.e.n)^2 + kT (t.e.n)^2).
 * Three bonds per disk, on a cell of area A = (sqrt 3 / 2) a^2, and the
 * averages over the three directions (60 degrees apart) of cos^2 2phi and
 * sin^2 2phi, 1/2, give the energy density
 *   W = (3 a^2 / 2A) [kN (e_v / 2)^2 + (kN + kT) gamma^2 / 2],
 * e_v = e_xx + e_yy, gamma^2 = ((e_xx - e_yy) / 2)^2 + e_xy^2. An isotropic
 * 2-D medium has W = (lambda + mu) e_v^2 / 2 + 2 mu gamma^2, hence, with
 * 3 a^2 / A = 2 sqrt 3,
 *   lambda + mu = (sqrt 3 / 2) kN,  mu = (sqrt 3 / 4)(kN + kT),
 *   lambda = (sqrt 3 / 4)(kN - kT)
 * (kT = 0: the central-force lattice's lambda = mu = sqrt 3 kN / 4). The
 * pre-stress adds terms of order p0 / kN, 5e-4 here.
 *
 * The continuum solution: each force F* of the inclusion is a point force at
 * its grain's centre in an infinite plane (Kelvin's solution, tension
 * positive, x from the force to the field point):
 *   sigma_ij = -(1 / (2 pi r^2)) [ (mu / (lambda + 2mu)) (F_i x_j + F_j x_i
 *              - delta_ij F.x) + 2 ((lambda + mu) / (lambda + 2mu)) (F.x) x_i x_j / r^2 ];
 * the per-grain Love stress, compression positive, is -sigma / phi. Both
 * fields go through the same analysis (PHYSICS 8) on the same grains:
 * b_4 within 5%, b_4 of each radial class inside the fit annulus within 5%
 * (the r^-2 amplitude), and the band angles of both within 45 +- 0.5 degrees.
 * The annulus, 0.1 < r < 0.25 L0, keeps twice R from the inclusion and
 * 0.3 L0 from the walls, whose soft, frictionless support the infinite plane
 * lacks. */
#include "analyze.h"
#include "check.h"
#include "inclusion.h"
#include "moduli.h"
#include "solve.h"
#include "stiffness.h"

/* Kelvin's point-force stress (tension positive) at x from the force F. */
static void kelvin(double lam, double mu, double fx, double fy, double x, double y, double out[3])
{
    const double r2 = x * x + y * y, fd = fx * x + fy * y;
    const double c1 = mu / (lam + 2.0 * mu), c2 = 2.0 * (lam + mu) / (lam + 2.0 * mu);
    const double pre = -1.0 / (2.0 * ESH_PI * r2);
    out[0] += pre * (c1 * (2.0 * fx * x - fd) + c2 * fd * x * x / r2);
    out[1] += pre * (c1 * (2.0 * fy * y - fd) + c2 * fd * y * y / r2);
    out[2] += pre * (c1 * (fx * y + fy * x) + c2 * fd * x * y / r2);
}

int main(void)
{
    sim s;
    double a, phi;
    check_lattice(&s, 128, 148, 60.0, &a, &phi);
    const int n = s.g.n;
    char err[256];
    stiff_system S;
    CHECK(stiff_build(&S, &s, STIFF_FREE, NULL, err, sizeof err) == 0, "stiff_build: %s", err);
    printf("  crystal of %d disks, spacing %.6g L0, phi %.5f; %d kept, %ld contacts, %ld at the "
           "Coulomb limit\n", n, a, phi, S.kept, S.nlive, S.nsliding);
    CHECK(S.kept == n && S.nsliding == 0, "every disk bears force and no contact slides");
    config cf = config_default();
    inclusion inc;
    CHECK(inclusion_configure(&inc, &s, &cf, S.keep, err, sizeof err) == 0, "inclusion: %s", err);
    double *f = util_alloc((size_t)S.K.n, sizeof(double)), *u = util_alloc((size_t)S.K.n, sizeof(double));
    double fr, tr;
    CHECK(stiff_load(&S, &inc, f, &fr, &tr, err, sizeof err) == 0, "load: %s", err);
    solve_opts o = solve_opts_default();
    solve_result sr;
    CHECK(solve_static(&S.K, f, u, &o, &sr, err, sizeof err) == 0, "solve: %s", err);
    printf("  |C| = %d, residual %.2e after %d GMRES steps\n", inc.nc, sr.residual, sr.iterations);
    double *disp = util_alloc(2 * (size_t)n, sizeof(double)), *rot = util_alloc((size_t)n, sizeof(double));
    double *dfn = util_alloc((size_t)S.nc, sizeof(double)), *dft = util_alloc((size_t)S.nc, sizeof(double));
    double *ds = util_alloc(3 * (size_t)n, sizeof(double)), wdx;
    stiff_response(&S, u, disp, rot, &wdx, dfn, dft, ds);

    /* The continuum's stress change at every grain centre. */
    const double sq3 = sqrt(3.0), kn = s.m.kn, kt = s.m.kt;
    const double lam = 0.25 * sq3 * (kn - kt), mu = 0.25 * sq3 * (kn + kt);
    double *dc = util_alloc(3 * (size_t)n, sizeof(double));
    for (int k = 0; k < n; k++) {
        double acc[3] = {0.0, 0.0, 0.0};
        for (int q = 0; q < inc.nc; q++) {
            const int i = inc.in_id[q], j = inc.out_id[q];
            if (k == i || k == j)
                continue;
            kelvin(lam, mu, inc.f[2 * q], inc.f[2 * q + 1], S.x[k] - S.x[j], S.y[k] - S.y[j], acc);
            kelvin(lam, mu, -inc.f[2 * q], -inc.f[2 * q + 1], S.x[k] - S.x[i], S.y[k] - S.y[i], acc);
        }
        for (int c = 0; c < 3; c++)
            dc[3 * k + c] = -acc[c] / phi;
    }

    /* The same analysis of both. */
    analyze_response rs = {.alpha = cf.inclusion.alpha, .R = inc.R, .p0 = 1.0, .n = n};
    rs.D[0] = inc.D[0];
    rs.D[1] = rs.D[2] = inc.D[2];
    rs.D[3] = inc.D[1];
    rs.x = util_alloc((size_t)n, sizeof(double));
    rs.y = util_alloc((size_t)n, sizeof(double));
    rs.radius = S.r;
    rs.inside = util_alloc((size_t)n, 1);
    for (int k = 0; k < n; k++) {
        rs.x[k] = S.x[k] - inc.cx;
        rs.y[k] = S.y[k] - inc.cy;
        rs.inside[k] = rs.x[k] * rs.x[k] + rs.y[k] * rs.y[k] < inc.R * inc.R;
    }
    analyze_response rc = rs;
    rs.dstress = ds;
    rc.dstress = dc;
    analyze_opts ao = analyze_opts_default();
    ao.rmin = 0.1;
    ao.rmax = 0.25;
    analyze_result as, ac;
    CHECK(analyze_run(&rs, &ao, &as, err, sizeof err) == 0, "analyze (static): %s", err);
    CHECK(analyze_run(&rc, &ao, &ac, err, sizeof err) == 0, "analyze (continuum): %s", err);
    printf("  b_4: static %.5f, continuum %.5f; c_k static:", as.b4, ac.b4);
    for (int k = 0; k < ANALYZE_KMAX; k++)
        printf(" %.4f", as.c[k]);
    printf("\n");
    CHECK_REL(as.b4, ac.b4, 0.05, "b_4 of the static response");
    /* For scale (not a check): the far field of the point dipole D that the
     * response approaches as r / R grows; here r / R = 4 to 10. */
    double C[3][3] = {{lam + 2.0 * mu, lam, 0.0}, {lam, lam + 2.0 * mu, 0.0}, {0.0, 0.0, mu}};
    analyze_prediction pr;
    if (moduli_predict(C, inc.D, inc.R, cf.inclusion.alpha, 1.0, phi, &pr) == 0)
        printf("  the point dipole's far field: b_4 %.5f (the forces themselves: %.5f)\n", pr.b[3],
               ac.b4);
    for (int c = 0; c < as.nclass; c++) {
        const double lo = as.class_edges[c], hi = as.class_edges[c + 1];
        if (lo < ao.rmin - 1e-12 || hi > ao.rmax + 1e-12)
            continue;
        char what[64];
        snprintf(what, sizeof what, "b_4 of the class %.2f-%.2f L0", lo, hi);
        CHECK_REL(as.b4_class[c], ac.b4_class[c], 0.05, what);
    }
    for (int q = 0; q < 4; q++) {
        printf("  band %d: static %.3f, continuum %.3f deg\n", q + 1, as.bands.angle_deg[q],
               ac.bands.angle_deg[q]);
        CHECK(fabs(as.bands.angle_deg[q] - 45.0) <= 0.5, "static band %d at %.3f deg, not 45 +- 0.5",
              q + 1, as.bands.angle_deg[q]);
        CHECK(fabs(ac.bands.angle_deg[q] - 45.0) <= 0.5,
              "continuum band %d at %.3f deg, not 45 +- 0.5", q + 1, ac.bands.angle_deg[q]);
    }
    analyze_result_free(&as);
    analyze_result_free(&ac);
    util_free(rs.x);
    util_free(rs.y);
    util_free(rs.inside);
    util_free(dc);
    util_free(ds);
    util_free(disp);
    util_free(rot);
    util_free(dfn);
    util_free(dft);
    util_free(f);
    util_free(u);
    inclusion_destroy(&inc);
    stiff_destroy(&S);
    sim_destroy(&s);
    return check_exit("test_crystal");
}
