/* Test 6d: the neighbour list equals the brute-force O(N^2) set of pairs
 * closer than r_i + r_j + skin, for random polydisperse configurations, with
 * and without Morton reordering, and still contains every touching pair after
 * many steps of a dense flowing system (between rebuilds it may hold more). */
#include <stdlib.h>

#include "check.h"
#include "timestep.h"

/* Pair key by ids, lower first. */
static long long key(int a, int b, int n) { return a < b ? (long long)a * n + b : (long long)b * n + a; }

static int cmp_ll(const void *p, const void *q)
{
    long long a = *(const long long *)p, b = *(const long long *)q;
    return (a > b) - (a < b);
}

/* Sorted id-pair keys of the list, and of the brute-force set within `reach`
 * beyond contact; returns the number of mismatches (missing + extra). With
 * superset != 0, extra list pairs are allowed. */
static int compare(const sim *s, double reach, int superset, const char *what)
{
    const grains *g = &s->g;
    const neigh *nl = &s->nl;
    int n = g->n;
    long long *lk = util_alloc((size_t)nl->npairs, sizeof(long long));
    for (int i = 0; i < n; i++)
        for (int sl = nl->start[i]; sl < nl->start[i + 1]; sl++) {
            CHECK(g->id[nl->nb[sl]] > g->id[i], "%s: pair not owned by its lower id", what);
            if (sl > nl->start[i])
                CHECK(g->id[nl->nb[sl]] > g->id[nl->nb[sl - 1]], "%s: row not sorted by id", what);
            lk[sl] = key(g->id[i], g->id[nl->nb[sl]], n);
        }
    qsort(lk, (size_t)nl->npairs, sizeof(long long), cmp_ll);
    long cap = 16L * n, nb = 0;
    long long *bk = util_alloc((size_t)cap, sizeof(long long));
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i], rc = g->r[i] + g->r[j] + reach;
            if (dx * dx + dy * dy < rc * rc) {
                if (nb == cap)
                    util_die("too many brute-force pairs");
                bk[nb++] = key(g->id[i], g->id[j], n);
            }
        }
    qsort(bk, (size_t)nb, sizeof(long long), cmp_ll);
    int missing = 0, extra = 0;
    long a = 0, b = 0;
    while (a < nl->npairs || b < nb) {
        if (b == nb || (a < nl->npairs && lk[a] < bk[b])) {
            extra++;
            a++;
        } else if (a == nl->npairs || bk[b] < lk[a]) {
            missing++;
            b++;
        } else {
            a++;
            b++;
        }
    }
    printf("  %-44s list %d pairs, brute force %ld: missing %d, extra %d\n", what, nl->npairs, nb,
           missing, extra);
    CHECK(missing == 0, "%s: %d pairs missing from the list", what, missing);
    if (!superset)
        CHECK(extra == 0, "%s: %d pairs in the list beyond reach", what, extra);
    util_free(lk);
    util_free(bk);
    return missing + (superset ? 0 : extra);
}

static void random_config(int n, uint64_t seed, int reorder, double phi)
{
    params p = params_default();
    p.n = n;
    p.seed = seed;
    p.reorder = reorder;
    p.top_mode = WALL_FIXED;
    sim s;
    sim_init(&s, &p);
    char msg[256];
    CHECK(sim_derive(&s, msg, sizeof msg) == 0, "%s", msg);
    packing_random(&s, phi);
    char what[128];
    snprintf(what, sizeof what, "random n=%d seed=%llu reorder=%d phi=%.2f", n, (unsigned long long)seed,
             reorder, phi);
    compare(&s, s.m.skin, 0, what);
    sim_destroy(&s);
}

int main(void)
{
    for (uint64_t seed = 1; seed <= 3; seed++)
        for (int reorder = 0; reorder <= 1; reorder++)
            random_config(700 + 300 * (int)seed, seed, reorder, seed == 2 ? 0.3 : 0.8);

    /* A dense frictional packing, shaken: after each block of steps the list
     * must still hold every touching pair; right after a rebuild it must equal
     * the brute-force set. */
    sim s;
    check_packing(&s, 1500, 4, 0.6, 0);
    check_shake(&s, 5, 1.0, 0.0);
    long rebuilds0 = s.nl.rebuilds;
    for (int block = 0; block < 6; block++) {
        timestep_run(&s, 500);
        compare(&s, 0.0, 1, "after steps: touching pairs in list");
    }
    printf("  rebuilds during the run: %ld\n", s.nl.rebuilds - rebuilds0);
    CHECK(s.nl.rebuilds - rebuilds0 >= 5, "the run must rebuild the list several times");
    sim_rebuild(&s);
    compare(&s, s.m.skin, 0, "after a rebuild of the flowing packing");
    sim_destroy(&s);
    return check_exit("test_neighbors");
}
