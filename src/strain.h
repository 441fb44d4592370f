/* strain.h: macroscopic strain by linear regression with reference updates (PHYSICS 5).
 *
 * u = x - x_ref for every grain; the strain increment eps_yy is minus the
 * slope of the least-squares line of u_y against y_ref over all grains (eps_xx
 * likewise with u_x on x_ref), so that compression is positive. When an
 * increment reaches ref_increment in magnitude it is added to the running
 * total and the current state becomes the new reference: the total follows
 * the packing through rearrangements that one fixed reference would blur. */
#ifndef ESH_STRAIN_H
#define ESH_STRAIN_H

#include "grains.h"

typedef struct {
    int n;
    double *xr, *yr;    /* reference positions, by id [L0] */
    double sum_xx;      /* strain accumulated up to the current reference */
    double sum_yy;
    double inc_xx;      /* increment since the reference, at the last measure */
    double inc_yy;
    long renewals;      /* reference updates so far */
} strain;

void strain_init(strain *e, int n);
void strain_destroy(strain *e);

/* Makes the current positions the reference and the totals zero. */
void strain_reset(strain *e, const grains *g);

/* Measures the increment since the reference; renews the reference when
 * max(|inc_xx|, |inc_yy|) >= ref_increment. Reproducible sums: the result does
 * not depend on thread count or storage order. */
void strain_measure(strain *e, const grains *g, double ref_increment);

/* Total strains, compression positive. */
static inline double strain_xx(const strain *e) { return e->sum_xx + e->inc_xx; }
static inline double strain_yy(const strain *e) { return e->sum_yy + e->inc_yy; }

/* Minus the least-squares slope of u against q over n points (q, u by id
 * arrays of positions and displacements); exposed for tests. */
double strain_slope(const double *q, const double *u, int n);

#endif
