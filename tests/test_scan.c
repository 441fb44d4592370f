/* util_scan, the threaded prefix sum behind the cell grid and the neighbour
 * list, equals the serial sum exactly for 1 to 4 threads, on a size large
 * enough to take its threaded path. */
#include <omp.h>

#include "check.h"

int main(void)
{
    const int n = 300001;
    int *ref = util_alloc((size_t)n + 1, sizeof(int)), *a = util_alloc((size_t)n + 1, sizeof(int));
    for (int k = 1; k <= n; k++)
        ref[k] = (int)(rng_bits(1, 99, (uint64_t)k) % 7);
    int *counts = util_alloc((size_t)n + 1, sizeof(int));
    memcpy(counts, ref, ((size_t)n + 1) * sizeof(int));
    for (int k = 0; k < n; k++)
        ref[k + 1] += ref[k];
    for (int t = 1; t <= 4; t++) {
        omp_set_num_threads(t);
        memcpy(a, counts, ((size_t)n + 1) * sizeof(int));
        util_scan(a, n);
        int bad = memcmp(a, ref, ((size_t)n + 1) * sizeof(int)) != 0;
        printf("  %d threads: total %d (expected %d), %s\n", t, a[n], ref[n], bad ? "DIFFERS" : "equal");
        CHECK(!bad, "%d threads: prefix sum differs from the serial one", t);
    }
    util_free(ref);
    util_free(a);
    util_free(counts);
    return check_exit("test_scan");
}
