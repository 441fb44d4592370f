/* ensemble.c: per-bin ensemble means, the realisations' spread, and the
 * bootstrap of the pooled fit (ensemble.h). Every sum runs in realisation
 * order, so the result is a pure function of the inputs and the seed. */
#include "ensemble.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rng.h"
#include "util.h"

/* Mean and standard error of the finite v[i], i < n; their count in *m. */
static void mean_sem(const double *v, int n, double *mean, double *sem, int *m)
{
    double s = 0.0;
    int c = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(v[i])) {
            s += v[i];
            c++;
        }
    *m = c;
    *mean = c ? s / c : NAN;
    *sem = NAN;
    if (c >= 2) {
        double q = 0.0;
        for (int i = 0; i < n; i++)
            if (isfinite(v[i])) {
                double d = v[i] - *mean;
                q += d * d;
            }
        *sem = sqrt(q / (c - 1)) / sqrt((double)c);
    }
}

/* Per-bin means and standard errors over k realisations of nbin bins each:
 * their band-fit bin means, or with `collapse` their collapse profiles. */
static void per_bin(const analyze_result *alone, int k, int nbin, int collapse, double *mean,
                    double *sem, int *n)
{
    double *col = util_alloc((size_t)k, sizeof(double));
    for (int i = 0; i < nbin; i++) {
        for (int j = 0; j < k; j++)
            col[j] = collapse ? alone[j].profiles[i] : alone[j].fit_values[i];
        mean_sem(col, k, mean + i, sem + i, n + i);
    }
    util_free(col);
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double ensemble_quantile(const double *v, int n, double p)
{
    if (n < 1)
        return NAN;
    double h = (n - 1) * p;
    int i = (int)floor(h);
    if (i >= n - 1)
        return v[n - 1];
    return v[i] + (h - i) * (v[i + 1] - v[i]);
}

/* The interval of the m values v (sorted here). */
static ensemble_ci interval(double *v, int m)
{
    qsort(v, (size_t)m, sizeof(double), by_value);
    ensemble_ci c = {ensemble_quantile(v, m, 0.16), ensemble_quantile(v, m, 0.84),
                     ensemble_quantile(v, m, 0.025), ensemble_quantile(v, m, 0.975), NAN};
    if (m >= 2) {
        double s = 0.0, q = 0.0;
        for (int i = 0; i < m; i++)
            s += v[i];
        s /= m;
        for (int i = 0; i < m; i++)
            q += (v[i] - s) * (v[i] - s);
        c.sd = sqrt(q / (m - 1));
    }
    return c;
}

/* Statistics kept per resample: a_1..a_K, b_1..b_K, the four band angles,
 * their mean. */
enum { STAT_A = 0, STAT_B = ANALYZE_KMAX, STAT_ANGLE = 2 * ANALYZE_KMAX, STAT_MEAN = STAT_ANGLE + 4,
       NSTAT };

static void bootstrap(const analyze_result *alone, int k, ensemble *e)
{
    const int nb = e->nb, at_centres = alone[0].o.at_centres;
    double *sum = util_alloc((size_t)nb, sizeof(double));
    int *cnt = util_alloc((size_t)nb, sizeof(int));
    double *bas = util_alloc((size_t)nb * ANALYZE_NCOL, sizeof(double));
    double *values = util_alloc((size_t)nb, sizeof(double));
    double *centres = util_alloc((size_t)nb, sizeof(double));
    double *stat = util_alloc((size_t)NSTAT * (size_t)e->resamples, sizeof(double));
    fourier_grid grid;
    fourier_grid_init(&grid, ANALYZE_KMAX);
    int m = 0;
    for (int r = 0; r < e->resamples; r++) {
        memset(sum, 0, (size_t)nb * sizeof *sum);
        memset(cnt, 0, (size_t)nb * sizeof *cnt);
        memset(bas, 0, (size_t)nb * ANALYZE_NCOL * sizeof *bas);
        for (int j = 0; j < k; j++) {
            uint64_t idx = (uint64_t)r * (uint64_t)k + (uint64_t)j;
            int pick = (int)(rng_uniform(e->seed, RNG_BOOTSTRAP, idx) * k);
            const analyze_result *p = alone + (pick < k ? pick : k - 1);
            for (int i = 0; i < nb; i++) {
                sum[i] += p->fit_sum[i];
                cnt[i] += p->fit_counts[i];
            }
            for (size_t i = 0; i < (size_t)nb * ANALYZE_NCOL; i++)
                bas[i] += p->fit_basis_sum[i];
        }
        double a0, a[ANALYZE_KMAX], b[ANALYZE_KMAX], resid;
        if (!analyze_fit_sums(sum, cnt, bas, nb, at_centres, values, centres, &a0, a, b, &resid)) {
            e->failed++;
            continue;
        }
        fourier_bands bands;
        fourier_band_angles_grid(&grid, a0, a, b, &bands);
        double *s = stat + (size_t)m * NSTAT;
        for (int q = 0; q < ANALYZE_KMAX; q++) {
            s[STAT_A + q] = a[q];
            s[STAT_B + q] = b[q];
        }
        for (int q = 0; q < 4; q++)
            s[STAT_ANGLE + q] = bands.angle_deg[q];
        s[STAT_MEAN] = bands.mean_deg;
        m++;
    }
    double *col = util_alloc((size_t)m + 1, sizeof(double));
    for (int c = 0; c < NSTAT; c++) {
        for (int i = 0; i < m; i++)
            col[i] = stat[(size_t)i * NSTAT + c];
        ensemble_ci ci = interval(col, m);
        if (c < STAT_B)
            e->a[c - STAT_A] = ci;
        else if (c < STAT_ANGLE)
            e->b[c - STAT_B] = ci;
        else if (c < STAT_MEAN)
            e->angle[c - STAT_ANGLE] = ci;
        else
            e->mean_angle = ci;
    }
    fourier_grid_free(&grid);
    util_free(col);
    util_free(stat);
    util_free(centres);
    util_free(values);
    util_free(bas);
    util_free(cnt);
    util_free(sum);
}

int ensemble_run(const analyze_result *alone, int k, int resamples, uint64_t seed, ensemble *e,
                 char *err, int errlen)
{
    memset(e, 0, sizeof *e);
    if (k < 2 || resamples < 1) {
        snprintf(err, (size_t)errlen, "an ensemble needs two realisations or more and one "
                                      "resample or more (got %d and %d)", k, resamples);
        return -1;
    }
    const analyze_opts *o = &alone[0].o;
    for (int j = 1; j < k; j++)
        if (alone[j].o.bins != o->bins || alone[j].o.class_bins != o->class_bins ||
            alone[j].o.at_centres != o->at_centres || alone[j].nclass != alone[0].nclass) {
            snprintf(err, (size_t)errlen, "realisation %d was analysed with other options", j);
            return -1;
        }
    e->k = k;
    e->nb = o->bins;
    e->nclass = alone[0].nclass;
    e->cb = o->class_bins;
    e->resamples = resamples;
    e->seed = seed;
    size_t ncb = (size_t)e->nclass * (size_t)e->cb;
    e->centres = util_alloc((size_t)e->nb, sizeof(double));
    e->mean = util_alloc((size_t)e->nb, sizeof(double));
    e->sem = util_alloc((size_t)e->nb, sizeof(double));
    e->n = util_alloc((size_t)e->nb, sizeof(int));
    e->class_mean = util_alloc(ncb, sizeof(double));
    e->class_sem = util_alloc(ncb, sizeof(double));
    e->class_n = util_alloc(ncb, sizeof(int));
    memcpy(e->centres, alone[0].fit_centres, (size_t)e->nb * sizeof(double));
    per_bin(alone, k, e->nb, 0, e->mean, e->sem, e->n);
    per_bin(alone, k, (int)ncb, 1, e->class_mean, e->class_sem, e->class_n);

    double *col = util_alloc((size_t)k, sizeof(double));
    for (int j = 0; j < k; j++)
        col[j] = alone[j].fit_ok ? alone[j].bands.mean_deg : NAN;
    mean_sem(col, k, &e->band_mean, &e->band_sem, &e->n_ok);
    for (int j = 0; j < k; j++)
        col[j] = alone[j].fit_ok ? alone[j].b4 : NAN;
    int n_b4;
    mean_sem(col, k, &e->b4_mean, &e->b4_sem, &n_b4);
    util_free(col);

    bootstrap(alone, k, e);
    return 0;
}

void ensemble_free(ensemble *e)
{
    util_free(e->centres);
    util_free(e->mean);
    util_free(e->sem);
    util_free(e->n);
    util_free(e->class_mean);
    util_free(e->class_sem);
    util_free(e->class_n);
    memset(e, 0, sizeof *e);
}
