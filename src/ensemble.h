/* ensemble.h: the statistics of an ensemble of realisations of one response
 * (independent packings, inclusion centres, each analysed alone by
 * analyze_run): per angular bin the ensemble mean of g and its standard
 * error; the mean and standard error of the realisations' own band angles
 * and b_4; and bootstrap confidence intervals of the pooled fit's harmonics
 * and band angles, resampling whole realisations.
 *
 * The bootstrap: resample r draws k realisations with replacement (index j of
 * resample r from rng_uniform(seed, RNG_BOOTSTRAP, r k + j), so a seed gives
 * the same intervals on any machine), adds their band-fit bins and fits the
 * sum as the pooled analysis does (analyze_fit_sums). Intervals are the
 * percentiles of the resamples (linear between order statistics): 68% from
 * the 16th to the 84th, 95% from the 2.5th to the 97.5th. A resample whose fit
 * fails is counted and left out. */
#ifndef ESH_ENSEMBLE_H
#define ESH_ENSEMBLE_H

#include <stdint.h>

#include "analyze.h"

#define ENSEMBLE_RESAMPLES 1000 /* default resamples */
#define ENSEMBLE_SEED 1         /* default seed of the resampling */

typedef struct {
    double lo68, hi68, lo95, hi95; /* percentile intervals */
    double sd;                     /* standard deviation over the resamples */
} ensemble_ci;

typedef struct {
    int k; /* realisations */
    /* per band-fit bin (nb), over the realisations with grains in it */
    int nb;
    double *centres;   /* [nb] [deg] */
    double *mean, *sem; /* [nb] mean of their bin means of g, and its standard error
                           sd (n - 1) / sqrt(n); NaN when n < 1 (mean) or n < 2 (sem) */
    int *n;            /* [nb] realisations filling the bin */
    /* the same per collapse class and angular bin */
    int nclass, cb;
    double *class_mean, *class_sem; /* [nclass][cb] */
    int *class_n;
    /* the realisations' own fits: mean and standard error over those that succeeded */
    int n_ok;
    double band_mean, band_sem; /* of their mean band angles [deg] */
    double b4_mean, b4_sem;
    /* bootstrap of the pooled fit */
    int resamples;
    uint64_t seed;
    int failed;                              /* resamples whose fit failed */
    ensemble_ci a[ANALYZE_KMAX], b[ANALYZE_KMAX]; /* harmonics, per alpha* p0 */
    ensemble_ci angle[4];                    /* band angles to the horizontal [deg] */
    ensemble_ci mean_angle;                  /* their mean [deg] */
} ensemble;

/* The statistics of the k realisations alone[0..k-1] (analyze_run results
 * with the same options), bootstrapped with `resamples` resamples (>= 1) from
 * `seed`. Returns 0, or -1 with a message when k < 2 or the bins differ. */
int ensemble_run(const analyze_result *alone, int k, int resamples, uint64_t seed, ensemble *e,
                 char *err, int errlen);
void ensemble_free(ensemble *e);

/* The p-quantile (0 <= p <= 1) of v[0..n-1] sorted ascending, linear between
 * order statistics (v[(n - 1) p]); NaN when n = 0. */
double ensemble_quantile(const double *v, int n, double p);

#endif
