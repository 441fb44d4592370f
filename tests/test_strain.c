/* Strain regression (PHYSICS 5): (1) an imposed affine stretch u = (a x + c,
 * b y + d) is recovered exactly (1e-12 relative), whatever the translation
 * and the storage order; (2) the running total with reference renewals is
 * the sum, over renewal segments, of each segment's stretch measured from its
 * own reference; (3) the result does not depend on the thread count. */
#include <omp.h>

#include "check.h"
#include "strain.h"

static void place(grains *g, uint64_t seed)
{
    for (int i = 0; i < g->n; i++) {
        g->x[i] = 0.05 + 1.0 * rng_uniform(seed, RNG_POS_X, (uint64_t)g->id[i]);
        g->y[i] = 0.05 + 1.1 * rng_uniform(seed, RNG_POS_Y, (uint64_t)g->id[i]);
    }
}

/* Stretches positions about (x0, y0) by (1 + a, 1 + b), then translates. */
static void stretch(grains *g, double a, double b, double tx, double ty)
{
    for (int i = 0; i < g->n; i++) {
        g->x[i] = g->x[i] + a * (g->x[i] - 0.3) + tx;
        g->y[i] = g->y[i] + b * (g->y[i] - 0.7) + ty;
    }
}

static void affine_exact(void)
{
    grains g;
    grains_init(&g, 4000);
    grains_make_radii(&g, 3, 1.5);
    place(&g, 3);
    strain e;
    strain_init(&e, g.n);
    strain_reset(&e, &g);
    /* Compression positive: a stretch of +a along x is eps_xx = -a. */
    stretch(&g, 3.1e-4, -7.3e-4, 2e-3, -5e-3);
    strain_measure(&e, &g, 1.0);
    CHECK_REL(strain_xx(&e), -3.1e-4, 1e-12, "eps_xx of an imposed stretch");
    CHECK_REL(strain_yy(&e), 7.3e-4, 1e-12, "eps_yy of an imposed stretch");
    /* Reversing the storage order changes nothing, bit for bit. */
    double exx = strain_xx(&e), eyy = strain_yy(&e);
    int *perm = util_alloc((size_t)g.n, sizeof(int));
    for (int i = 0; i < g.n; i++)
        perm[i] = g.n - 1 - i;
    grains_permute(&g, perm);
    strain_measure(&e, &g, 1.0);
    CHECK(strain_xx(&e) == exx && strain_yy(&e) == eyy, "storage order changed the strain");
    util_free(perm);
    strain_destroy(&e);
    grains_destroy(&g);
}

/* Steps of known stretch with renewals every 1e-5: the expected total is
 * accumulated segment by segment, each segment's strain being the product of
 * its stretches minus one. */
static double renewals(int threads, long *nrenew)
{
    omp_set_num_threads(threads);
    grains g;
    grains_init(&g, 3000);
    grains_make_radii(&g, 5, 1.5);
    place(&g, 5);
    strain e;
    strain_init(&e, g.n);
    strain_reset(&e, &g);
    double expect = 0.0, seg = 1.0;
    const double ref = 1e-5;
    for (int k = 0; k < 40; k++) {
        double b = -(1.0 + 0.5 * (k % 3)) * 1e-6; /* shortening along y */
        stretch(&g, 0.0, b, 0.0, 1e-7 * k);
        seg *= 1.0 + b;
        strain_measure(&e, &g, ref);
        if (fabs(seg - 1.0) >= ref) { /* this measure renewed the reference */
            expect += -(seg - 1.0);
            seg = 1.0;
        }
    }
    expect += -(seg - 1.0);
    CHECK_REL(strain_yy(&e), expect, 1e-9, "eps_yy accumulated over renewals");
    CHECK(fabs(strain_xx(&e)) < 1e-15, "eps_xx = %g without stretch along x", strain_xx(&e));
    *nrenew = e.renewals;
    double r = strain_yy(&e);
    strain_destroy(&e);
    grains_destroy(&g);
    return r;
}

int main(void)
{
    affine_exact();
    long n1, n2;
    double e1 = renewals(1, &n1), e2 = renewals(2, &n2);
    printf("  renewals: %ld; eps_yy on 1 and 2 threads: %.17g %.17g\n", n1, e1, e2);
    CHECK(n1 >= 4, "only %ld renewals", n1);
    CHECK(e1 == e2 && n1 == n2, "thread count changed the strain");
    return check_exit("test_strain");
}
