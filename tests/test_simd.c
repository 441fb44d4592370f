/* The vectorised contact kernel gives the same bits in its vector lanes as in
 * its scalar remainder: the pairs of a shaken frictional packing (sticking and
 * sliding, touching and separated) evaluated in one long range and one slot at
 * a time agree exactly, forces, torques and springs. So do the vectorised
 * per-grain pair sums (pass 2a), over all grains at once and one at a time,
 * and the vectorised half kicks and drift, with the largest displacement. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "forces.h"
#include "grains.h"
#include "host.h"
#include "timestep.h"

int main(void)
{
    sim s;
    check_shaken_run(&s, 1000, 17, 6, 0.3, 30.0, 200);

    int np = s.nl.npairs;
    size_t bytes = (size_t)np * sizeof(double);
    double *keep_x = util_alloc((size_t)np, sizeof(double)), *keep_y = util_alloc((size_t)np, sizeof(double));
    memcpy(keep_x, s.nl.xix, bytes);
    memcpy(keep_y, s.nl.xiy, bytes);
    double *out[6] = {s.nl.xix, s.nl.xiy, s.nl.pfx, s.nl.pfy, s.nl.pto, s.nl.ptp};
    double *vec[6];
    forces_pairs(&s, 0, np);
    for (int a = 0; a < 6; a++) {
        vec[a] = util_alloc((size_t)np, sizeof(double));
        memcpy(vec[a], out[a], bytes);
    }
    memcpy(s.nl.xix, keep_x, bytes);
    memcpy(s.nl.xiy, keep_y, bytes);
    for (int sl = 0; sl < np; sl++)
        forces_pairs(&s, sl, sl + 1);
    int touching = 0;
    for (int sl = 0; sl < np; sl++)
        touching += s.nl.pfx[sl] != 0.0 || s.nl.pfy[sl] != 0.0;
    int diff = 0;
    for (int a = 0; a < 6; a++)
        diff += memcmp(vec[a], out[a], bytes) != 0;
    printf("  %d slots (%d touching): %d of 6 output arrays differ between vector and scalar\n", np,
           touching, diff);
    CHECK(touching > np / 2 && touching < np, "need touching and separated slots");
    CHECK(diff == 0, "vector lanes and scalar remainder disagree");

    /* The kernels with and without the AVX-512 gather instruction (host_gather()),
     * without and with the rolling spring, and the pair sums. */
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx512f")) {
        printf("  no AVX-512 here: the gather kernels cannot run, and host_gather() says %d\n",
               host_gather());
        CHECK(host_gather() == 0, "host_gather() chooses AVX-512 gathers on a CPU without AVX-512");
    } else {
        double *rol_keep = util_alloc((size_t)np, sizeof(double));
        for (int sl = 0; sl < np; sl++) /* rolling springs of both signs */
            rol_keep[sl] = 1e-4 * sin(0.37 * sl);
        int gdiff = 0;
        for (int rolling = 0; rolling <= 1; rolling++) {
            s.proto.mu_r = rolling ? 0.1 : 0.0;
            double *got[2][7];
            for (int gather = 0; gather <= 1; gather++) {
                memcpy(s.nl.xix, keep_x, bytes);
                memcpy(s.nl.xiy, keep_y, bytes);
                memcpy(s.nl.rol, rol_keep, bytes);
                s.gather = gather;
                forces_pairs(&s, 0, np);
                double *arr[7] = {s.nl.xix, s.nl.xiy, s.nl.pfx, s.nl.pfy, s.nl.pto, s.nl.ptp, s.nl.rol};
                for (int a = 0; a < 7; a++) {
                    got[gather][a] = util_alloc((size_t)np, sizeof(double));
                    memcpy(got[gather][a], arr[a], bytes);
                }
            }
            for (int a = 0; a < 7; a++) {
                gdiff += memcmp(got[0][a], got[1][a], bytes) != 0;
                util_free(got[0][a]);
                util_free(got[1][a]);
            }
        }
        s.proto.mu_r = 0.0;
        memset(s.nl.rol, 0, bytes);
        util_free(rol_keep);
        int n = s.g.n, sgdiff = 0;
        double *sg[2][3];
        for (int gather = 0; gather <= 1; gather++) {
            memcpy(s.nl.xix, keep_x, bytes);
            memcpy(s.nl.xiy, keep_y, bytes);
            s.gather = gather;
            forces_pairs(&s, 0, np);
            for (int a = 0; a < 3; a++)
                sg[gather][a] = util_alloc((size_t)n, sizeof(double));
            forces_pair_sums(&s, 0, n, sg[gather][0], sg[gather][1], sg[gather][2]);
        }
        for (int a = 0; a < 3; a++) {
            sgdiff += memcmp(sg[0][a], sg[1][a], (size_t)n * sizeof(double)) != 0;
            util_free(sg[0][a]);
            util_free(sg[1][a]);
        }
        s.gather = host_gather();
        printf("  with and without AVX-512 gathers (this host chooses %s): %d of 14 pair arrays "
               "and %d of 3 pair sums differ\n",
               host_gather() ? "them" : "none", gdiff, sgdiff);
        CHECK(gdiff == 0, "the gather kernels and the plain ones disagree");
        CHECK(sgdiff == 0, "the gather pair sums and the plain ones disagree");
        /* the arrays the checks below start from, as before */
        memcpy(s.nl.xix, keep_x, bytes);
        memcpy(s.nl.xiy, keep_y, bytes);
        forces_pairs(&s, 0, np);
    }

    int n = s.g.n;
    double *sv[3], *ss[3];
    for (int a = 0; a < 3; a++) {
        sv[a] = util_alloc((size_t)n, sizeof(double));
        ss[a] = util_alloc((size_t)n, sizeof(double));
    }
    forces_pair_sums(&s, 0, n, sv[0], sv[1], sv[2]);
    for (int i = 0; i < n; i++)
        forces_pair_sums(&s, i, i + 1, ss[0] + i, ss[1] + i, ss[2] + i);
    int sdiff = 0, nonzero = 0;
    for (int a = 0; a < 3; a++) {
        sdiff += memcmp(sv[a], ss[a], (size_t)n * sizeof(double)) != 0;
        for (int i = 0; i < n; i++)
            nonzero += sv[a][i] != 0.0;
    }
    printf("  pair sums of %d grains: %d of 3 arrays differ between vector and scalar, %d nonzero\n",
           n, sdiff, nonzero);
    CHECK(nonzero > 2 * n, "the pair sums are mostly zero");
    CHECK(sdiff == 0, "pair sums: vector lanes and scalar remainder disagree");

    /* Kicks and drift with the forces of this state, over all grains at once
     * and one grain at a time, on two copies of the grains. */
    const double h = 0.5 * s.m.dt, dt = s.m.dt;
    grains ga, gb;
    grains_init(&ga, n);
    grains_init(&gb, n);
    int kdiff = 0;
    double moved = 0.0;
    for (int kicks = 0; kicks <= 2; kicks++) { /* 0: grains_kick alone */
        grains_copy(&ga, &s.g);
        grains_copy(&gb, &s.g);
        double da = 0.0, db = 0.0;
        if (kicks == 0)
            grains_kick(&ga, 0, n, sv[0], sv[1], sv[2], h);
        else
            da = grains_kick_drift(&ga, 0, n, sv[0], sv[1], sv[2], h, dt, kicks);
        for (int i = 0; i < n; i++) {
            if (kicks == 0) {
                grains_kick(&gb, i, i + 1, sv[0] + i, sv[1] + i, sv[2] + i, h);
                continue;
            }
            double d = grains_kick_drift(&gb, i, i + 1, sv[0] + i, sv[1] + i, sv[2] + i, h, dt, kicks);
            db = d > db ? d : db;
        }
        const double *arr_a[5] = {ga.x, ga.y, ga.vx, ga.vy, ga.w}, *arr_b[5] = {gb.x, gb.y, gb.vx, gb.vy, gb.w};
        for (int a = 0; a < 5; a++)
            kdiff += memcmp(arr_a[a], arr_b[a], (size_t)n * sizeof(double)) != 0;
        kdiff += memcmp(&da, &db, sizeof da) != 0;
        for (int i = 0; i < n; i++)
            moved = fmax(moved, fabs(ga.vx[i] - s.g.vx[i]));
        if (kicks == 2)
            printf("  kicks and drift of %d grains: largest squared displacement %.6g (one at a time "
                   "%.6g), largest velocity change %.3g\n",
                   n, da, db, moved);
        CHECK(kicks == 0 || da > 0.0, "the drift moved no grain");
    }
    CHECK(moved > 0.0, "the kicks changed no velocity");
    CHECK(kdiff == 0, "kicks and drift: vector lanes and scalar remainder disagree");
    grains_destroy(&ga);
    grains_destroy(&gb);
    for (int a = 0; a < 3; a++) {
        util_free(sv[a]);
        util_free(ss[a]);
    }
    for (int a = 0; a < 6; a++)
        util_free(vec[a]);
    util_free(keep_x);
    util_free(keep_y);
    sim_destroy(&s);
    return check_exit("test_simd");
}
