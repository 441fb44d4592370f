#include "grains.h"

#include <math.h>
#include <string.h>

#include "params.h"
#include "rng.h"
#include "rsum.h"
#include "util.h"

/* The per-grain double arrays, so that permute/copy/free cannot miss one. */
#define GRAINS_DOUBLE_FIELDS(X) X(x) X(y) X(vx) X(vy) X(w) X(fx) X(fy) X(tq) X(r) X(m) X(im) X(ii) X(x0) X(y0)

void grains_init(grains *g, int n)
{
    memset(g, 0, sizeof *g);
    g->n = n;
#define ALLOC(f) g->f = util_alloc((size_t)n, sizeof(double));
    GRAINS_DOUBLE_FIELDS(ALLOC)
#undef ALLOC
    g->id = util_alloc((size_t)n, sizeof(int));
    for (int i = 0; i < n; i++)
        g->id[i] = i;
}

void grains_destroy(grains *g)
{
#define FREE(f) util_free(g->f);
    GRAINS_DOUBLE_FIELDS(FREE)
#undef FREE
    util_free(g->id);
    util_free(g->ex);
    util_free(g->ey);
    memset(g, 0, sizeof *g);
}

void grains_set_mass(grains *g)
{
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++) {
        double m = ESH_PI * g->r[i] * g->r[i];
        g->m[i] = m;
        g->im[i] = 1.0 / m;
        g->ii[i] = 2.0 / (m * g->r[i] * g->r[i]);
    }
}

void grains_make_radii(grains *g, uint64_t seed, double ratio)
{
    int n = g->n;
    /* Unscaled radii in [1, ratio]; the area is summed exactly (rsum.h), so the
     * scale factor is the same for any thread count. */
    rsum area;
    rsum_zero(&area);
#pragma omp parallel
    {
        rsum part;
        rsum_zero(&part);
#pragma omp for schedule(static)
        for (int i = 0; i < n; i++) {
            g->id[i] = i;
            g->r[i] = 1.0 + (ratio - 1.0) * rng_uniform(seed, RNG_RADIUS, (uint64_t)i);
            rsum_add(&part, ESH_PI * g->r[i] * g->r[i]);
        }
#pragma omp critical
        rsum_merge(&area, &part); /* integer sum: any order gives the same bits */
    }
    double s = 1.0 / sqrt(rsum_value(&area));
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++)
        g->r[i] *= s;
    grains_set_mass(g);
}

int *grains_index_of_ids(const grains *g)
{
    int *at = util_alloc((size_t)g->n, sizeof(int));
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++)
        at[g->id[i]] = i;
    return at;
}

void grains_permute(grains *g, const int *perm)
{
    int n = g->n;
    double *tmp = util_alloc((size_t)n, sizeof(double));
#define PERMUTE(f)                                                                                 \
    {                                                                                              \
        double *a = g->f;                                                                          \
        _Pragma("omp parallel for schedule(static)") for (int k = 0; k < n; k++) tmp[k] = a[perm[k]]; \
        g->f = tmp;                                                                                \
        tmp = a;                                                                                   \
    }
    GRAINS_DOUBLE_FIELDS(PERMUTE)
    if (g->ex) {
        PERMUTE(ex)
        PERMUTE(ey)
    }
#undef PERMUTE
    util_free(tmp);
    int *itmp = util_alloc((size_t)n, sizeof(int));
#pragma omp parallel for schedule(static)
    for (int k = 0; k < n; k++)
        itmp[k] = g->id[perm[k]];
    util_free(g->id);
    g->id = itmp;
}

/* The kick and the drift run in vector lanes on restrict pointers; each lane
 * does the scalar code's IEEE operations (no contraction into FMA), so every
 * clone gives the same bits. */
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
static void kick(int n, double *restrict vx, double *restrict vy, double *restrict w,
                 const double *restrict im, const double *restrict ii, const double *restrict fx,
                 const double *restrict fy, const double *restrict tq, double h)
{
    for (int k = 0; k < n; k++) {
        vx[k] += h * fx[k] * im[k];
        vy[k] += h * fy[k] * im[k];
        w[k] += h * tq[k] * ii[k];
    }
}

/* Squared displacements are never negative, and the bits of non-negative
 * doubles order as their values do: the maximum is taken on those bits, as
 * integers, which vectorise where a floating-point maximum would not without
 * -ffinite-math-only. */
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
static double kick_drift(int n, double *restrict x, double *restrict y, double *restrict vx,
                         double *restrict vy, double *restrict w, const double *restrict im,
                         const double *restrict ii, const double *restrict x0,
                         const double *restrict y0, const double *restrict fx,
                         const double *restrict fy, const double *restrict tq, double h, double dt,
                         int twice)
{
    int64_t top = 0;
    for (int k = 0; k < n; k++) {
        double vxk = vx[k] + h * fx[k] * im[k];
        double vyk = vy[k] + h * fy[k] * im[k];
        double wk = w[k] + h * tq[k] * ii[k];
        if (twice) {
            vxk += h * fx[k] * im[k];
            vyk += h * fy[k] * im[k];
            wk += h * tq[k] * ii[k];
        }
        w[k] = wk;
        vx[k] = vxk;
        vy[k] = vyk;
        double xk = x[k] + dt * vxk, yk = y[k] + dt * vyk;
        x[k] = xk;
        y[k] = yk;
        double ex = xk - x0[k], ey = yk - y0[k];
        double d2 = ex * ex + ey * ey;
        int64_t bits;
        memcpy(&bits, &d2, sizeof bits);
        top = bits > top ? bits : top;
    }
    double d2max;
    memcpy(&d2max, &top, sizeof d2max);
    return d2max;
}

void grains_kick(grains *g, int i0, int i1, const double *fx, const double *fy, const double *tq,
                 double h)
{
    kick(i1 - i0, g->vx + i0, g->vy + i0, g->w + i0, g->im + i0, g->ii + i0, fx, fy, tq, h);
}

double grains_kick_drift(grains *g, int i0, int i1, const double *fx, const double *fy,
                         const double *tq, double h, double dt, int kicks)
{
    return kick_drift(i1 - i0, g->x + i0, g->y + i0, g->vx + i0, g->vy + i0, g->w + i0, g->im + i0,
                      g->ii + i0, g->x0 + i0, g->y0 + i0, fx, fy, tq, h, dt, kicks == 2);
}

void grains_set_external(grains *g)
{
    if (g->ex)
        return;
    g->ex = util_alloc((size_t)g->n, sizeof(double));
    g->ey = util_alloc((size_t)g->n, sizeof(double));
    memset(g->ex, 0, (size_t)g->n * sizeof(double));
    memset(g->ey, 0, (size_t)g->n * sizeof(double));
}

void grains_copy(grains *dst, const grains *src)
{
    size_t bytes = (size_t)src->n * sizeof(double);
#define COPY(f) memcpy(dst->f, src->f, bytes);
    GRAINS_DOUBLE_FIELDS(COPY)
#undef COPY
    memcpy(dst->id, src->id, (size_t)src->n * sizeof(int));
}
