/* Test 6g: the threaded force loop equals a naive serial all-pairs reference
 * (forces_reference: O(N^2) pair search, contact law in vector form) within
 * 1e-12 relative, for forces, torques, springs and wall forces, on a shaken
 * frictional packing whose springs are loaded and partly sliding; then again
 * with a skin wide enough that many grains have more pair terms than the
 * padded table of pass 2 holds (NEIGH_ELL), so that its other path is checked;
 * then with rolling friction (contact.mu_r = 0.3), whose springs, some at the
 * rolling limit, are compared too, and whose torques respect that limit. */
#include <math.h>
#include <omp.h>

#include "check.h"
#include "diag.h"
#include "forces.h"
#include "timestep.h"

/* Compares forces_compute with forces_reference on the state of s. */
static void compare(sim *s)
{
    int n = s->g.n, np = s->nl.npairs;
    double *fx = util_alloc((size_t)n, sizeof(double)), *fy = util_alloc((size_t)n, sizeof(double));
    double *tq = util_alloc((size_t)n, sizeof(double));
    double *xx = util_alloc((size_t)np, sizeof(double)), *xy = util_alloc((size_t)np, sizeof(double));
    double *rl = util_alloc((size_t)np, sizeof(double));
    double wf[4];
    int missing = forces_reference(s, fx, fy, tq, xx, xy, rl, wf);
    CHECK(missing == 0, "%d touching pairs missing from the list", missing);
    forces_compute(s);

    double fscale = 0.0, tscale = 0.0, xscale = 0.0, ef = 0.0, et = 0.0, ex = 0.0;
    double rscale = 0.0, er = 0.0;
    for (int i = 0; i < n; i++) {
        fscale = fmax(fscale, hypot(fx[i], fy[i]));
        tscale = fmax(tscale, fabs(tq[i]));
        ef = fmax(ef, hypot(fx[i] - s->g.fx[i], fy[i] - s->g.fy[i]));
        et = fmax(et, fabs(tq[i] - s->g.tq[i]));
    }
    for (int sl = 0; sl < np; sl++) {
        xscale = fmax(xscale, hypot(xx[sl], xy[sl]));
        ex = fmax(ex, hypot(xx[sl] - s->nl.xix[sl], xy[sl] - s->nl.xiy[sl]));
        rscale = fmax(rscale, fabs(rl[sl]));
        er = fmax(er, fabs(rl[sl] - s->nl.rol[sl]));
    }
    printf("  max force error %.2e of %.2e, torque %.2e of %.2e, spring %.2e of %.2e, rolling "
           "spring %.2e of %.2e\n", ef, fscale, et, tscale, ex, xscale, er, rscale);
    CHECK(ef <= 1e-12 * fscale, "force differs from the reference: %.3e relative", ef / fscale);
    CHECK(et <= 1e-12 * tscale, "torque differs from the reference: %.3e relative", et / tscale);
    CHECK(ex <= 1e-12 * xscale, "spring differs from the reference: %.3e relative", ex / xscale);
    CHECK(er <= 1e-12 * rscale, "rolling spring differs from the reference: %.3e of %.3e", er, rscale);
    for (int k = 0; k < WALL_COUNT; k++) {
        char what[64];
        snprintf(what, sizeof what, "force on wall %d", k);
        if (wf[k] > 0.0)
            CHECK_REL(s->walls[k].force, wf[k], 1e-12, what);
        else
            CHECK(s->walls[k].force == 0.0, "wall %d: force %g, reference 0", k, s->walls[k].force);
    }
    util_free(fx);
    util_free(fy);
    util_free(tq);
    util_free(xx);
    util_free(xy);
    util_free(rl);
}

/* Every touching pair's rolling torque kr theta is at most mu_r r_eff F_n
 * (to 1e-12); returns how many are at the limit, *elastic how many below. */
static int rolling_limit(const sim *s, int *elastic)
{
    const neigh *nl = &s->nl;
    const grains *g = &s->g;
    const double mur = s->proto.mu_r;
    int at = 0, below = 0;
    for (int sl = 0; sl < nl->npairs; sl++) {
        int i = nl->own[sl], j = nl->nb[sl];
        double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i], d = hypot(dx, dy);
        if (d >= g->r[i] + g->r[j])
            continue;
        double reff = nl->reff[sl], kr = FORCES_KR * s->m.kn * mur * mur * reff * reff;
        double fn = (nl->pfx[sl] * dx + nl->pfy[sl] * dy) / d, lim = mur * reff * fn;
        double m = kr * fabs(nl->rol[sl]);
        CHECK(m <= lim * (1.0 + 1e-12), "slot %d: rolling torque %.15g above mu_r r_eff F_n = %.15g",
              sl, m, lim);
        if (m >= lim * (1.0 - 1e-12))
            at++;
        else
            below++;
    }
    *elastic = below;
    return at;
}

int main(void)
{
    omp_set_num_threads(2);
    sim s;
    check_shaken_run(&s, 900, 13, 4, 0.3, 30.0, 300);
    diag d = diag_measure(&s);
    printf("  %d contacts, %d sliding, %d wall contacts\n", d.contacts, d.sliding, d.wall_contacts);
    CHECK(d.sliding > 10 && d.contacts - d.sliding > 10, "need both sticking and sliding contacts");
    compare(&s);

    /* A skin of 2.5 mean radii: about 15 list entries per grain. */
    s.m.skin = 2.5 * s.m.r_mean;
    sim_rebuild(&s);
    int over = 0;
    for (int i = 0; i < s.g.n; i++)
        over += s.nl.start[i + 1] - s.nl.start[i] + s.nl.in_start[i + 1] - s.nl.in_start[i] > NEIGH_ELL;
    printf("  skin 2.5: %d pairs in the list, %d of %d grains with more than %d terms\n", s.nl.npairs,
           over, s.g.n, NEIGH_ELL);
    CHECK(over > s.g.n / 2, "only %d grains exceed the padded table", over);
    compare(&s);

    /* Rolling friction on: its springs load as the shaken packing turns. */
    s.m.skin = 0.3 * s.m.r_mean;
    sim_rebuild(&s);
    s.proto.mu_r = 0.3;
    sim_start(&s);
    timestep_run(&s, 300);
    int elastic, at = rolling_limit(&s, &elastic);
    printf("  mu_r 0.3: %d contacts at the rolling limit, %d below\n", at, elastic);
    CHECK(at > 10 && elastic > 10, "need contacts both at and below the rolling limit");
    compare(&s);
    rolling_limit(&s, &elastic); /* and after the compared step */
    sim_destroy(&s);
    return check_exit("test_reference");
}
