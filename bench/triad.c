/* triad.c: sustained memory bandwidth, STREAM-like triad a = b + s c over
 * arrays far larger than the caches, on OMP_NUM_THREADS threads. Counts the
 * bytes the loop must move (two reads and one write, plus the write's
 * read-for-ownership) and prints the best of ten repetitions as one JSON line.
 *   eshelby_triad [MiB per array]     default 256 */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

#include "util.h"

int main(int argc, char **argv)
{
    long mib = argc > 1 ? atol(argv[1]) : 256;
    if (mib < 1 || mib > 8192) {
        fprintf(stderr, "eshelby_triad: MiB per array must be in [1, 8192], got '%s'\n", argv[1]);
        return 2;
    }
    long n = mib * (1L << 20) / (long)sizeof(double);
    double *a = util_alloc((size_t)n, sizeof(double));
    double *b = util_alloc((size_t)n, sizeof(double));
    double *c = util_alloc((size_t)n, sizeof(double));
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; i++) {
        a[i] = 0.0;
        b[i] = 1.0;
        c[i] = 2.0;
    }
    double best = 1e30, s = 3.0;
    for (int rep = 0; rep < 10; rep++) {
        double t0 = util_now();
#pragma omp parallel for schedule(static)
        for (long i = 0; i < n; i++)
            a[i] = b[i] + s * c[i];
        double t = util_now() - t0;
        best = t < best ? t : best;
    }
    double bytes = 4.0 * (double)n * sizeof(double); /* b, c read; a read for ownership, written */
    printf("{\"threads\": %d, \"mib_per_array\": %ld, \"seconds\": %.6f, \"gb_per_s\": %.3f, "
           "\"check\": %g}\n", omp_get_max_threads(), mib, best, bytes / best * 1e-9, a[n / 2]);
    util_free(a);
    util_free(b);
    util_free(c);
    return 0;
}
