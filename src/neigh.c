#include "neigh.h"

#include <limits.h>
#include <string.h>

#include "util.h"

void neigh_init(neigh *nl, int n)
{
    memset(nl, 0, sizeof *nl);
    nl->n = n;
    nl->start = util_alloc((size_t)n + 1, sizeof(int));
    nl->in_start = util_alloc((size_t)n + 1, sizeof(int));
    nl->h_start = util_alloc((size_t)n + 1, sizeof(int));
    nl->ell = util_alloc((size_t)n * NEIGH_ELL, sizeof(int));
}

void neigh_destroy(neigh *nl)
{
    util_free(nl->start);
    util_free(nl->nb);
    util_free(nl->own);
    util_free(nl->xix);
    util_free(nl->xiy);
    util_free(nl->rol);
    util_free(nl->meff);
    util_free(nl->reff);
    util_free(nl->pfx);
    util_free(nl->pfy);
    util_free(nl->pto); /* ptp is its second half */
    util_free(nl->in_start);
    util_free(nl->in_slot);
    util_free(nl->ell);
    util_free(nl->h_start);
    util_free(nl->h_partner);
    util_free(nl->h_xix);
    util_free(nl->h_xiy);
    util_free(nl->h_rol);
    memset(nl, 0, sizeof *nl);
}

static void reserve(neigh *nl, int need)
{
    if (need <= nl->cap)
        return;
    long want = need + (long)need / 4 + 64;
    if (2 * want > INT_MAX) /* pass 2 indexes the torque block (2 cap) with ints */
        util_die("a neighbour list of %d pairs is more than this build can index", need);
    int cap = (int)want;
    size_t old = (size_t)nl->cap;
    nl->nb = util_realloc(nl->nb, 0, (size_t)cap, sizeof(int));
    nl->own = util_realloc(nl->own, 0, (size_t)cap, sizeof(int));
    nl->in_slot = util_realloc(nl->in_slot, 0, (size_t)cap, sizeof(int));
    nl->xix = util_realloc(nl->xix, old, (size_t)cap, sizeof(double));
    nl->xiy = util_realloc(nl->xiy, old, (size_t)cap, sizeof(double));
    nl->rol = util_realloc(nl->rol, old, (size_t)cap, sizeof(double));
    nl->meff = util_realloc(nl->meff, 0, (size_t)cap, sizeof(double));
    nl->reff = util_realloc(nl->reff, 0, (size_t)cap, sizeof(double));
    nl->pfx = util_realloc(nl->pfx, 0, (size_t)cap, sizeof(double));
    nl->pfy = util_realloc(nl->pfy, 0, (size_t)cap, sizeof(double));
    nl->pto = util_realloc(nl->pto, 0, 2 * (size_t)cap, sizeof(double));
    nl->ptp = nl->pto + cap;
    nl->cap = cap;
}

void neigh_reserve_history(neigh *nl, int count)
{
    if (count <= nl->h_cap)
        return;
    int cap = count + count / 4 + 64;
    util_free(nl->h_partner);
    util_free(nl->h_xix);
    util_free(nl->h_xiy);
    util_free(nl->h_rol);
    nl->h_partner = util_alloc((size_t)cap, sizeof(int));
    nl->h_xix = util_alloc((size_t)cap, sizeof(double));
    nl->h_xiy = util_alloc((size_t)cap, sizeof(double));
    nl->h_rol = util_alloc((size_t)cap, sizeof(double));
    nl->h_cap = cap;
}

/* Whether slot s holds a spring to keep: a touching pair's. */
static int live(const neigh *nl, int s)
{
    return nl->xix[s] != 0.0 || nl->xiy[s] != 0.0 || nl->rol[s] != 0.0;
}

void neigh_save_history(neigh *nl, const grains *g)
{
    int n = nl->n;
    int *hs = nl->h_start;
    memset(hs, 0, ((size_t)n + 1) * sizeof(int));
    if (nl->npairs == 0)
        return;
    /* Count live springs per owner id. */
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        int c = 0;
        for (int s = nl->start[i]; s < nl->start[i + 1]; s++)
            c += live(nl, s);
        hs[g->id[i] + 1] = c;
    }
    util_scan(hs, n);
    int total = hs[n];
    neigh_reserve_history(nl, total);
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        int h = hs[g->id[i]];
        for (int s = nl->start[i]; s < nl->start[i + 1]; s++) {
            if (live(nl, s)) {
                nl->h_partner[h] = g->id[nl->nb[s]];
                nl->h_xix[h] = nl->xix[s];
                nl->h_xiy[h] = nl->xiy[s];
                nl->h_rol[h] = nl->rol[s];
                h++;
            }
        }
    }
}

/* Visits the grains j within reach of grain i with id[j] > id[i]. */
#define FOR_NEIGHBOURS(c, g, i, reach_skin, BODY)                                                  \
    do {                                                                                           \
        int cx_, cy_;                                                                              \
        cells_locate((c), (g)->x[i], (g)->y[i], &cx_, &cy_);                                       \
        double xi_ = (g)->x[i], yi_ = (g)->y[i], ri_ = (g)->r[i];                                  \
        int idi_ = (g)->id[i];                                                                     \
        for (int qy_ = cy_ - 1; qy_ <= cy_ + 1; qy_++) {                                           \
            if (qy_ < 0 || qy_ >= (c)->ny)                                                         \
                continue;                                                                          \
            for (int qx_ = cx_ - 1; qx_ <= cx_ + 1; qx_++) {                                       \
                if (qx_ < 0 || qx_ >= (c)->nx)                                                     \
                    continue;                                                                      \
                int k_ = (int)cells_morton((uint32_t)qx_, (uint32_t)qy_);                          \
                for (int p_ = (c)->start[k_]; p_ < (c)->start[k_ + 1]; p_++) {                     \
                    int j = (c)->order[p_];                                                        \
                    if ((g)->id[j] <= idi_)                                                        \
                        continue;                                                                  \
                    double dx_ = (g)->x[j] - xi_, dy_ = (g)->y[j] - yi_;                           \
                    double rc_ = ri_ + (g)->r[j] + (reach_skin);                                   \
                    if (dx_ * dx_ + dy_ * dy_ < rc_ * rc_) {                                       \
                        BODY                                                                       \
                    }                                                                              \
                }                                                                                  \
            }                                                                                      \
        }                                                                                          \
    } while (0)

/* Sorts a row's partners by id (rows hold a few entries: insertion sort). */
static void sort_row_by_id(int *nb, int len, const int *id)
{
    for (int a = 1; a < len; a++) {
        int v = nb[a], k = a - 1;
        while (k >= 0 && id[nb[k]] > id[v]) {
            nb[k + 1] = nb[k];
            k--;
        }
        nb[k + 1] = v;
    }
}

/* Sorts incidence slots by the id of their owner. */
static void sort_slots_by_owner_id(int *slots, int len, const int *own, const int *id)
{
    for (int a = 1; a < len; a++) {
        int v = slots[a], k = a - 1;
        while (k >= 0 && id[own[slots[k]]] > id[own[v]]) {
            slots[k + 1] = slots[k];
            k--;
        }
        slots[k + 1] = v;
    }
}

void neigh_build(neigh *nl, const grains *g, const cells *c, double skin)
{
    int n = g->n;
    int *start = nl->start;
    if (c->h <= 0.0)
        util_die("cell grid not built");

    double rmax = 0.0;
#pragma omp parallel for schedule(static) reduction(max : rmax)
    for (int i = 0; i < n; i++)
        rmax = g->r[i] > rmax ? g->r[i] : rmax;
    nl->r_max = rmax;

    /* Pass 1: count each row. */
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        int cnt = 0;
        FOR_NEIGHBOURS(c, g, i, skin, { cnt++; });
        start[i + 1] = cnt;
    }
    start[0] = 0;
    util_scan(start, n);
    nl->npairs = start[n];
    reserve(nl, nl->npairs + 1); /* slot npairs: the zero forces that pad ell */

    /* Pass 2: fill, sort by partner id, restore springs from the saved history. */
    int *nb = nl->nb, *own = nl->own;
    const int *hs = nl->h_start;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        int s = start[i];
        FOR_NEIGHBOURS(c, g, i, skin, {
            nb[s] = j;
            own[s] = i;
            s++;
        });
        int len = start[i + 1] - start[i];
        sort_row_by_id(nb + start[i], len, g->id);
        /* Merge with the saved springs of this owner, both sorted by partner id. */
        int a = g->id[i];
        int h = hs[a], h_end = hs[a + 1];
        for (s = start[i]; s < start[i + 1]; s++) {
            int pid = g->id[nb[s]];
            while (h < h_end && nl->h_partner[h] < pid)
                h++;
            if (h < h_end && nl->h_partner[h] == pid) {
                nl->xix[s] = nl->h_xix[h];
                nl->xiy[s] = nl->h_xiy[h];
                nl->rol[s] = nl->h_rol[h];
            } else {
                nl->xix[s] = 0.0;
                nl->xiy[s] = 0.0;
                nl->rol[s] = 0.0;
            }
            nl->pfx[s] = nl->pfy[s] = nl->pto[s] = nl->ptp[s] = 0.0;
            /* The pair's constants, computed here once instead of every step. */
            int j = nb[s];
            nl->meff[s] = 1.0 / (g->im[i] + g->im[j]);
            nl->reff[s] = g->r[i] * g->r[j] / (g->r[i] + g->r[j]);
        }
    }
    /* The history has been consumed: an unmatched saved spring belonged to a
     * pair now beyond reach, which cannot be touching. */
    memset(nl->h_start, 0, ((size_t)n + 1) * sizeof(int));

    /* Incidence lists: for each grain, the slots where it is the partner. */
    int *ins = nl->in_start;
    memset(ins, 0, ((size_t)n + 1) * sizeof(int));
#pragma omp parallel for schedule(static)
    for (int s = 0; s < nl->npairs; s++) {
#pragma omp atomic update
        ins[nb[s] + 1]++;
    }
    util_scan(ins, n);
    int *cursor = util_alloc((size_t)n, sizeof(int));
    memcpy(cursor, ins, (size_t)n * sizeof(int));
#pragma omp parallel for schedule(static)
    for (int s = 0; s < nl->npairs; s++) {
        int pos;
#pragma omp atomic capture
        pos = cursor[nb[s]]++;
        nl->in_slot[pos] = s;
    }
    util_free(cursor);
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++)
        sort_slots_by_owner_id(nl->in_slot + ins[i], ins[i + 1] - ins[i], own, g->id);

    /* The padded table of each grain's first NEIGH_ELL terms (forces.c). */
    const int pad = nl->npairs;
    nl->pfx[pad] = nl->pfy[pad] = nl->pto[pad] = nl->ptp[pad] = 0.0;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        int cnt = start[i + 1] - start[i] + ins[i + 1] - ins[i];
        for (int q = 0; q < NEIGH_ELL; q++)
            nl->ell[(size_t)q * n + i] = q < cnt ? neigh_term(nl, i, q) : pad;
    }

    nl->rebuilds++;
}

static int touching(const grains *g, int i, int j)
{
    double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i], rs = g->r[i] + g->r[j];
    return dx * dx + dy * dy < rs * rs;
}

long neigh_touching(const neigh *nl, const grains *g, const int *at, int **owner, int **slot)
{
    const int n = g->n;
    long *off = util_alloc((size_t)n + 1, sizeof(long));
    off[0] = 0;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < n; k++) {
        int i = at[k], cnt = 0;
        for (int sl = nl->start[i]; sl < nl->start[i + 1]; sl++)
            cnt += touching(g, i, nl->nb[sl]);
        off[k + 1] = cnt;
    }
    for (int k = 0; k < n; k++)
        off[k + 1] += off[k];
    const long total = off[n];
    int *own = util_alloc((size_t)total + 1, sizeof(int));
    int *sls = util_alloc((size_t)total + 1, sizeof(int));
#pragma omp parallel for schedule(static)
    for (int k = 0; k < n; k++) {
        int i = at[k];
        long e = off[k];
        for (int sl = nl->start[i]; sl < nl->start[i + 1]; sl++)
            if (touching(g, i, nl->nb[sl])) {
                own[e] = k;
                sls[e++] = sl;
            }
    }
    util_free(off);
    *owner = own;
    *slot = sls;
    return total;
}

int neigh_find(const neigh *nl, const grains *g, int i, int j)
{
    if (g->id[i] > g->id[j]) {
        int t = i;
        i = j;
        j = t;
    }
    for (int s = nl->start[i]; s < nl->start[i + 1]; s++)
        if (nl->nb[s] == j)
            return s;
    return -1;
}
