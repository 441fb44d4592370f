/* latency.c: the time of a load whose address is not known in advance, by the
 * size of the memory it falls in: what the step loop's scattered reads (the
 * partner's data in pass 1, the pair forces in pass 2a) pay once their data
 * leave a cache level. One pointer chase through a random cycle over the
 * cache lines of S MiB (each load's address comes from the previous one: the
 * latency), and K chases through the same buffer side by side (K independent
 * loads in flight: how many the core overlaps). Memory from util_alloc, so
 * with the huge pages the step loop's large arrays get. One thread; prints
 * one JSON line per size.
 * With --pingpong, two threads instead hand one cache line back and forth:
 * the time of one hand-over is what a line written by one core and read by
 * the other costs (the pair forces and grains at the boundary between two
 * threads' shares, at every pass). With --region, the time of one empty
 * parallel region with one barrier inside, the synchronisation each step of
 * the loop pays (forces.c), on OMP_NUM_THREADS threads.
 *   eshelby_latency [MiB ...]     default 1 2 4 8 16 32 64 128 256
 *   eshelby_latency --pingpong
 *   eshelby_latency --region */
#include <omp.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

#define LINE 64
#define CHAINS 8

/* A random cycle through the n lines (Sattolo's algorithm, a fixed seed). */
static void make_cycle(uint64_t *buf, long n)
{
    long *perm = util_alloc((size_t)n, sizeof(long));
    for (long k = 0; k < n; k++)
        perm[k] = k;
    uint64_t st = 0x9E3779B97F4A7C15u;
    for (long k = n - 1; k > 0; k--) {
        st ^= st << 13, st ^= st >> 7, st ^= st << 17;
        long j = (long)(st % (uint64_t)k);
        long t = perm[k];
        perm[k] = perm[j];
        perm[j] = t;
    }
    const long step = LINE / (long)sizeof(uint64_t);
    for (long k = 0; k < n; k++)
        buf[perm[k] * step] = (uint64_t)(perm[(k + 1) % n] * step);
    util_free(perm);
}

/* ns per load of `chains` chases side by side, `loads` loads in all. */
static double chase(const uint64_t *buf, long n, int chains, long loads)
{
    uint64_t at[CHAINS];
    const long step = LINE / (long)sizeof(uint64_t);
    for (int c = 0; c < chains; c++)
        at[c] = (uint64_t)((n / chains * c) * step); /* any lines: all lie on the one cycle */
    const long rounds = loads / chains;
    double t0 = util_now();
    for (long r = 0; r < rounds; r++)
        for (int c = 0; c < chains; c++)
            at[c] = buf[at[c]];
    double t = util_now() - t0;
    uint64_t sum = 0;
    for (int c = 0; c < chains; c++)
        sum += at[c];
    if (sum == UINT64_MAX) /* keeps the loads */
        printf("#\n");
    return t / (double)(rounds * chains) * 1e9;
}

/* ns per hand-over of one line between two threads, best of five runs. */
static int pingpong(void)
{
    static _Alignas(64) _Atomic long turn;
    const long rounds = 1000000;
    double best = 1e30;
    for (int rep = 0; rep < 5; rep++) {
        atomic_store(&turn, 0);
        double t = 0.0;
#pragma omp parallel num_threads(2)
        {
            const long me = omp_get_thread_num();
#pragma omp barrier
            double t0 = util_now();
            for (long k = me; k < 2 * rounds; k += 2) {
                while (atomic_load_explicit(&turn, memory_order_acquire) != k)
                    ;
                atomic_store_explicit(&turn, k + 1, memory_order_release);
            }
            if (me == 0)
                t = util_now() - t0;
        }
        double ns = t / (2.0 * (double)rounds) * 1e9;
        best = ns < best ? ns : best;
    }
    printf("{\"pingpong_ns_per_handover\": %.1f, \"threads\": 2}\n", best);
    return 0;
}

/* us per empty parallel region with a barrier inside, best of five runs. */
static int region(void)
{
    const int rounds = 100000;
    double best = 1e30;
    static _Atomic long sink;
    for (int rep = 0; rep < 5; rep++) {
        double t0 = util_now();
        for (int k = 0; k < rounds; k++) {
#pragma omp parallel
            {
                atomic_fetch_add_explicit(&sink, 1, memory_order_relaxed);
#pragma omp barrier
            }
        }
        double us = (util_now() - t0) / rounds * 1e6;
        best = us < best ? us : best;
    }
    printf("{\"region_us\": %.2f, \"threads\": %d}\n", best, omp_get_max_threads());
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "--pingpong") == 0)
        return pingpong();
    if (argc == 2 && strcmp(argv[1], "--region") == 0)
        return region();
    static const long fallback[] = {1, 2, 4, 8, 16, 32, 64, 128, 256};
    int count = argc > 1 ? argc - 1 : (int)(sizeof fallback / sizeof fallback[0]);
    for (int a = 0; a < count; a++) {
        long mib = argc > 1 ? atol(argv[a + 1]) : fallback[a];
        if (mib < 1 || mib > 8192) {
            fprintf(stderr, "eshelby_latency: MiB must be in [1, 8192], got '%s'\n", argv[a + 1]);
            return 2;
        }
        long n = mib * (1L << 20) / LINE;
        uint64_t *buf = util_alloc((size_t)(n * (LINE / (long)sizeof(uint64_t))), sizeof(uint64_t));
        make_cycle(buf, n);
        const long loads = 20000000;
        chase(buf, n, 1, n < loads ? n : loads); /* warm the pages and the TLB */
        double one = chase(buf, n, 1, loads), many = chase(buf, n, CHAINS, loads);
        printf("{\"mib\": %ld, \"ns_per_load\": %.2f, \"chains\": %d, \"ns_per_load_chains\": %.2f}\n",
               mib, one, CHAINS, many);
        fflush(stdout);
        util_free(buf);
    }
    return 0;
}
