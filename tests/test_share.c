/* share.h, the chunk hand-out of the step loop's two passes: a thread takes
 * its own run front to back and then steals the others' from the back, in a
 * fixed order (checked on one thread, step by step); and under a real team of
 * 1 to 4 threads, one of them slowed down, and a team smaller than the runs,
 * every chunk is handed out exactly once. Runs set from given first chunks
 * (share_init_at), one of them empty, are handed out in the same order. */
#include <omp.h>

#include "check.h"
#include "share.h"

/* Chunks taken by thread t of nt until none is left, into out; their count. */
static int drain(share_run *runs, int t, int nt, int *out)
{
    int k = 0;
    for (int c; (c = share_next(runs, t, nt)) >= 0;)
        out[k++] = c;
    return k;
}

static void check_sequence_at(int nt, const int *first, int nc, int t, const int *want, int nwant,
                              const char *what)
{
    share_run runs[8];
    int got[64];
    if (first)
        share_init_at(runs, nt, first);
    else
        share_init(runs, nt, nc);
    int k = drain(runs, t, nt, got);
    int same = k == nwant;
    for (int q = 0; same && q < k; q++)
        same = got[q] == want[q];
    printf("  %-52s %d chunks, %s\n", what, k, same ? "in the expected order" : "DIFFERENT");
    CHECK(same, "%s: %d chunks taken, expected %d in a fixed order", what, k, nwant);
}

static void check_sequence(int nt, int nc, int t, const int *want, int nwant, const char *what)
{
    check_sequence_at(nt, NULL, nc, t, want, nwant, what);
}

/* A team of `team` threads drains runs set for nt threads over nc chunks,
 * thread 0 slowed down; returns the number of chunks not taken exactly once. */
static int exactly_once(int nt, int team, int nc, int *stolen)
{
    share_run *runs = util_alloc((size_t)nt, sizeof(share_run));
    int *taken = util_alloc((size_t)nc * (size_t)team, sizeof(int));
    int *count = util_alloc((size_t)team, sizeof(int));
    int *hits = util_alloc((size_t)nc, sizeof(int));
    share_init(runs, nt, nc);
#pragma omp parallel num_threads(team)
    {
        int t = omp_get_thread_num(), k = 0;
        int *mine = taken + (size_t)t * (size_t)nc;
        for (int c; (c = share_next(runs, t, nt)) >= 0;) {
            mine[k++] = c;
            if (t == 0) /* a slow core: the others should take over its run */
                for (volatile int spin = 0; spin < 2000; spin++)
                    ;
        }
        count[t] = k;
    }
    *stolen = 0;
    for (int t = 0; t < team; t++)
        for (int k = 0; k < count[t]; k++) {
            int c = taken[(size_t)t * (size_t)nc + (size_t)k];
            hits[c]++;
            long lo = (long)nc * t / nt, hi = (long)nc * (t + 1) / nt;
            *stolen += c < lo || c >= hi;
        }
    int bad = 0;
    for (int c = 0; c < nc; c++)
        bad += hits[c] != 1;
    util_free(runs);
    util_free(taken);
    util_free(count);
    util_free(hits);
    return bad;
}

int main(void)
{
    /* Runs of 3 threads over 10 chunks: [0,3), [3,6), [6,10). */
    check_sequence(3, 10, 2, (const int[]){6, 7, 8, 9, 2, 1, 0, 5, 4, 3}, 10,
                   "thread 2 of 3: own run, then 0's and 1's from the back");
    check_sequence(3, 10, 0, (const int[]){0, 1, 2, 5, 4, 3, 9, 8, 7, 6}, 10,
                   "thread 0 of 3: own run, then 1's and 2's from the back");
    check_sequence(1, 5, 0, (const int[]){0, 1, 2, 3, 4}, 5, "one thread: in order");
    check_sequence(4, 2, 0, (const int[]){0, 1}, 2,
                   "fewer chunks than threads: 2 runs of 4 empty");
    check_sequence(2, 0, 1, (const int[]){0}, 0, "no chunks");
    /* Runs set from their first chunks (forces.c's pass 1): [0,3), none, [3,7). */
    check_sequence_at(3, (const int[]){0, 3, 3, 7}, 7, 1, (const int[]){6, 5, 4, 3, 2, 1, 0}, 7,
                      "runs at 0, 3, 3, 7, thread 1: 2's and 0's from the back");
    check_sequence_at(3, (const int[]){0, 3, 3, 7}, 7, 2, (const int[]){3, 4, 5, 6, 2, 1, 0}, 7,
                      "runs at 0, 3, 3, 7, thread 2: own run, then 0's from the back");

    const int nc = 200000;
    for (int nt = 1; nt <= 4; nt++)
        for (int team = nt; team >= 1 && team >= nt - 1; team--) {
            int stolen;
            int bad = exactly_once(nt, team, nc, &stolen);
            printf("  runs for %d threads, a team of %d: %d of %d chunks not taken exactly once "
                   "(%d taken outside their owner's run)\n",
                   nt, team, bad, nc, stolen);
            CHECK(bad == 0, "runs for %d threads, team of %d: %d chunks not taken exactly once", nt,
                  team, bad);
        }
    return check_exit("test_share");
}
