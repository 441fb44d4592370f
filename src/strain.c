#include "strain.h"

#include <math.h>

#include "rsum.h"
#include "util.h"

void strain_init(strain *e, int n)
{
    e->n = n;
    e->xr = util_alloc((size_t)n, sizeof(double));
    e->yr = util_alloc((size_t)n, sizeof(double));
    e->sum_xx = e->sum_yy = e->inc_xx = e->inc_yy = 0.0;
    e->renewals = 0;
}

void strain_destroy(strain *e)
{
    util_free(e->xr);
    util_free(e->yr);
    e->xr = e->yr = 0;
}

static void set_reference(strain *e, const grains *g)
{
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++) {
        e->xr[g->id[i]] = g->x[i];
        e->yr[g->id[i]] = g->y[i];
    }
}

void strain_reset(strain *e, const grains *g)
{
    set_reference(e, g);
    e->sum_xx = e->sum_yy = e->inc_xx = e->inc_yy = 0.0;
    e->renewals = 0;
}

/* Exact (fixed-point) sum of f(k) over k, threaded. */
#define RSUM_LOOP(result, n, term)                                                         \
    do {                                                                                   \
        rsum tot_;                                                                         \
        rsum_zero(&tot_);                                                                  \
        _Pragma("omp parallel")                                                            \
        {                                                                                  \
            rsum part_;                                                                    \
            rsum_zero(&part_);                                                             \
            _Pragma("omp for schedule(static)") for (int k = 0; k < (n); k++)             \
                rsum_add(&part_, (term));                                                  \
            _Pragma("omp critical") rsum_merge(&tot_, &part_);                             \
        }                                                                                  \
        if (tot_.bad)                                                                      \
            util_die("strain: a position is not finite");                                  \
        (result) = rsum_value(&tot_);                                                      \
    } while (0)

/* Two passes (means, then centred moments) keep the slope accurate when the
 * displacements are mostly a translation. */
static double slope(const double *q, const double *qr, int n, int displaced)
{
    double sq, su, sqq, squ;
    RSUM_LOOP(sq, n, qr[k]);
    RSUM_LOOP(su, n, displaced ? q[k] - qr[k] : q[k]);
    double mq = sq / n, mu = su / n;
    RSUM_LOOP(sqq, n, (qr[k] - mq) * (qr[k] - mq));
    RSUM_LOOP(squ, n, (qr[k] - mq) * ((displaced ? q[k] - qr[k] : q[k]) - mu));
    return -squ / sqq;
}

double strain_slope(const double *q, const double *u, int n) { return slope(u, q, n, 0); }

void strain_measure(strain *e, const grains *g, double ref_increment)
{
    int n = g->n;
    double *x = util_alloc((size_t)n, sizeof(double));
    double *y = util_alloc((size_t)n, sizeof(double));
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; i++) {
        x[g->id[i]] = g->x[i];
        y[g->id[i]] = g->y[i];
    }
    e->inc_xx = slope(x, e->xr, n, 1);
    e->inc_yy = slope(y, e->yr, n, 1);
    util_free(x);
    util_free(y);
    if (fabs(e->inc_xx) >= ref_increment || fabs(e->inc_yy) >= ref_increment) {
        e->sum_xx += e->inc_xx;
        e->sum_yy += e->inc_yy;
        e->inc_xx = e->inc_yy = 0.0;
        e->renewals++;
        set_reference(e, g);
    }
}
