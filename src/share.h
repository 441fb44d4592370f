/* share.h: how a thread team divides a loop of chunks, with stealing.
 *
 * Each thread owns a contiguous run of the chunks, the same as a static split,
 * and takes its own from the front; when it has none left it takes the other
 * threads' remaining chunks from the back. On a machine whose cores run at
 * different speeds (a shared host, a core whose sibling is busy) a static
 * split leaves the fast thread waiting at the barrier; here it finishes the
 * slow one's work instead, and without imbalance every thread keeps exactly
 * its static run and the data it touched in the previous pass.
 *
 * The split changes no result where each chunk's work is independent of the
 * others' and the per-thread partial results combine exactly (integer sums,
 * maxima, rsum.h); that is how the step loop uses it. The atomics order the
 * hand-out of chunk indices only, never data. */
#ifndef ESH_SHARE_H
#define ESH_SHARE_H

#include <stdatomic.h>
#include <stdint.h>

/* One thread's run of chunks, front in the high half and back (exclusive) in
 * the low half of one word, so that the owner and a thief agree by one
 * compare-and-swap; padded to its own cache line. */
typedef struct {
    _Atomic uint64_t fb;
    char pad[64 - sizeof(uint64_t)];
} share_run;

/* The first of the chunks 0..nc-1 that thread t of nt owns: thread t owns
 * [share_first(nc, t, nt), share_first(nc, t + 1, nt)). */
static inline int share_first(int nc, int t, int nt) { return (int)((long)nc * t / nt); }

/* The first of n items, in chunks of `chunk`, that thread t of nt owns (n for
 * t = nt): share_first's chunk, in items. */
static inline int share_first_item(int n, int chunk, int t, int nt)
{
    const long f = (long)chunk * share_first((n + chunk - 1) / chunk, t, nt);
    return f < n ? (int)f : n;
}

/* Sets the runs of nt threads: thread t owns chunks [first[t], first[t + 1]).
 * Call from one thread before the team starts. */
static inline void share_init_at(share_run *runs, int nt, const int *first)
{
    for (int t = 0; t < nt; t++) {
        uint64_t f = (uint64_t)first[t], b = (uint64_t)first[t + 1];
        atomic_store_explicit(&runs[t].fb, f << 32 | b, memory_order_relaxed);
    }
}

/* Sets the runs of nt threads over chunks 0..nc-1, share_first's. */
static inline void share_init(share_run *runs, int nt, int nc)
{
    for (int t = 0; t < nt; t++) {
        uint64_t f = (uint64_t)share_first(nc, t, nt), b = (uint64_t)share_first(nc, t + 1, nt);
        atomic_store_explicit(&runs[t].fb, f << 32 | b, memory_order_relaxed);
    }
}

/* Takes one chunk from the front (own) or the back (stolen) of a run, or -1
 * when it is empty. */
static inline int share_take(share_run *run, int own)
{
    uint64_t v = atomic_load_explicit(&run->fb, memory_order_relaxed);
    for (;;) {
        uint64_t f = v >> 32, b = v & 0xffffffffu;
        if (f >= b)
            return -1;
        uint64_t next = own ? (f + 1) << 32 | b : f << 32 | (b - 1);
        if (atomic_compare_exchange_weak_explicit(&run->fb, &v, next, memory_order_relaxed,
                                                  memory_order_relaxed))
            return (int)(own ? f : b - 1);
    }
}

/* The next chunk for thread t of nt: its own while it has any, then the
 * others', nearest thread first; -1 when every run is empty. */
static inline int share_next(share_run *runs, int t, int nt)
{
    int c = share_take(&runs[t], 1);
    for (int k = 1; c < 0 && k < nt; k++)
        c = share_take(&runs[(t + k) % nt], 0);
    return c;
}

#endif
