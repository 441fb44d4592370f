/* analyze.c: the angular analysis of an inclusion's response (SPEC 8) and the
 * 2-D Eshelby theory (the summary's fields: README, "Analysing an inclusion's response").
 *
 * Pure functions first (least squares, band angles, theory, the analysis of a
 * response held in memory), then I/O (reading the response file, the JSON
 * summary) and the two commands. Sums run over grains in file order, so the
 * result is a pure function of the file. */
#define _POSIX_C_SOURCE 200809L
#include "analyze.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <hdf5.h>

#include "h5in.h"
#include "json.h"
#include "moduli.h"
#include "params.h"
#include "util.h"
#include "version.h"

#define DEG (ESH_PI / 180.0) /* radians per degree */

enum {
    NCOL_MAX = 2 * ANALYZE_KMAX + 1, /* unknowns of the largest fit */
    BINS_MAX = 36000,                /* angular bins at most (0.01 degree) */
    CLASSES_MAX = 10000,
};

/* ---- least squares ------------------------------------------------------- */

/* The fit's basis at theta: (1, sin theta, cos theta, ..., sin k theta, cos k theta). */
static void basis_at(double theta_deg, int kmax, double *row)
{
    row[0] = 1.0;
    for (int k = 1; k <= kmax; k++) {
        row[2 * k - 1] = sin(k * theta_deg * DEG);
        row[2 * k] = cos(k * theta_deg * DEG);
    }
}

/* min |A c - y| by Householder QR, A m x p row-major; A and y are overwritten.
 * QR rather than the normal equations: it works on A itself, whose condition
 * number the normal equations would square. Returns -1 when a column is
 * dependent on the others (relative 1e-10). */
static int lsq_qr(double *A, double *y, int m, int p, double *c)
{
    if (m < p)
        return -1;
    double scale = 0.0, diag[NCOL_MAX];
    for (int j = 0; j < p; j++) {
        double s = 0.0;
        for (int i = 0; i < m; i++)
            s += A[(size_t)i * p + j] * A[(size_t)i * p + j];
        scale = fmax(scale, sqrt(s));
    }
    for (int j = 0; j < p; j++) {
        double s = 0.0;
        for (int i = j; i < m; i++)
            s += A[(size_t)i * p + j] * A[(size_t)i * p + j];
        double nrm = sqrt(s);
        if (!(nrm > 1e-10 * scale))
            return -1;
        double ajj = A[(size_t)j * p + j];
        double alpha = ajj > 0.0 ? -nrm : nrm; /* the sign that avoids cancellation */
        double vj = ajj - alpha;
        double vtv = s - ajj * ajj + vj * vj;
        A[(size_t)j * p + j] = vj; /* column j below the diagonal now holds v */
        for (int k = j + 1; k < p; k++) {
            double dot = 0.0;
            for (int i = j; i < m; i++)
                dot += A[(size_t)i * p + j] * A[(size_t)i * p + k];
            double f = 2.0 * dot / vtv;
            for (int i = j; i < m; i++)
                A[(size_t)i * p + k] -= f * A[(size_t)i * p + j];
        }
        double dot = 0.0;
        for (int i = j; i < m; i++)
            dot += A[(size_t)i * p + j] * y[i];
        double f = 2.0 * dot / vtv;
        for (int i = j; i < m; i++)
            y[i] -= f * A[(size_t)i * p + j];
        diag[j] = alpha;
    }
    for (int j = p - 1; j >= 0; j--) {
        double s = y[j];
        for (int k = j + 1; k < p; k++)
            s -= A[(size_t)j * p + k] * c[k];
        c[j] = s / diag[j];
    }
    return 0;
}

int analyze_fit_basis(const double *basis, const double *value, int nrows, int kmax, double *a0,
                      double *a, double *b)
{
    int p = 2 * kmax + 1, m = 0, rc = -1;
    double c[NCOL_MAX];
    for (int j = 0; j < NCOL_MAX; j++)
        c[j] = NAN;
    if (kmax >= 1 && kmax <= ANALYZE_KMAX && nrows > 0) {
        double *A = util_alloc((size_t)nrows * (size_t)p, sizeof(double));
        double *y = util_alloc((size_t)nrows, sizeof(double));
        for (int i = 0; i < nrows; i++) {
            if (isnan(value[i]))
                continue; /* an empty bin */
            memcpy(A + (size_t)m * p, basis + (size_t)i * p, (size_t)p * sizeof(double));
            y[m++] = value[i];
        }
        rc = lsq_qr(A, y, m, p, c);
        util_free(A);
        util_free(y);
    }
    if (rc != 0)
        for (int j = 0; j < NCOL_MAX; j++)
            c[j] = NAN;
    *a0 = c[0];
    for (int k = 1; k <= kmax && k <= ANALYZE_KMAX; k++) {
        a[k - 1] = c[2 * k - 1];
        b[k - 1] = c[2 * k];
    }
    return rc;
}

int analyze_fit(const double *theta_deg, const double *value, int nbins, int kmax, double *a0,
                double *a, double *b)
{
    if (kmax < 1 || kmax > ANALYZE_KMAX || nbins < 1)
        return analyze_fit_basis(NULL, value, 0, kmax, a0, a, b);
    int p = 2 * kmax + 1;
    double *basis = util_alloc((size_t)nbins * (size_t)p, sizeof(double));
    for (int i = 0; i < nbins; i++)
        basis_at(theta_deg[i], kmax, basis + (size_t)i * p);
    int rc = analyze_fit_basis(basis, value, nbins, kmax, a0, a, b);
    util_free(basis);
    return rc;
}

double analyze_series(double theta_deg, double a0, const double *a, const double *b, int kmax)
{
    double f = a0, t = theta_deg * DEG;
    for (int k = 1; k <= kmax; k++)
        f += a[k - 1] * sin(k * t) + b[k - 1] * cos(k * t);
    return f;
}

double analyze_series_slope(double theta_deg, const double *a, const double *b, int kmax)
{
    double f = 0.0, t = theta_deg * DEG;
    for (int k = 1; k <= kmax; k++)
        f += k * (a[k - 1] * cos(k * t) - b[k - 1] * sin(k * t));
    return f;
}

/* ---- band angles --------------------------------------------------------- */

/* The maximum of the series in [lo, lo + 90]. Comparing values near a maximum
 * only resolves the angle to about sqrt(machine epsilon) (1e-6 degree); the
 * zero of the analytic slope is found to round-off, so bisect on the slope
 * inside the best grid cell. */
static double quadrant_max(double lo, double a0, const double *a, const double *b, int kmax)
{
    const double step = 0.01; /* grid [deg] */
    const int npt = 9000;
    int ib = 0;
    double best = -INFINITY;
    for (int i = 0; i < npt; i++) {
        double v = analyze_series(lo + step * i, a0, a, b, kmax);
        if (v > best) {
            best = v;
            ib = i;
        }
    }
    double l = fmax(lo, lo + step * (ib - 1)), h = fmin(lo + 90.0, lo + step * (ib + 1));
    if (analyze_series_slope(l, a, b, kmax) >= 0.0 && analyze_series_slope(h, a, b, kmax) <= 0.0) {
        for (int it = 0; it < 200; it++) {
            double mid = 0.5 * (l + h);
            if (mid <= l || mid >= h)
                break;
            if (analyze_series_slope(mid, a, b, kmax) > 0.0)
                l = mid;
            else
                h = mid;
        }
        return 0.5 * (l + h);
    }
    /* No interior stationary point: the maximum is on the quadrant's edge. */
    double t = lo + step * ib, vt = best;
    if (analyze_series(l, a0, a, b, kmax) > vt) {
        t = l;
        vt = analyze_series(l, a0, a, b, kmax);
    }
    if (analyze_series(h, a0, a, b, kmax) > vt)
        t = h;
    return t;
}

void analyze_band_angles(double a0, const double *a, const double *b, int kmax, analyze_bands *out)
{
    for (int q = 0; q < 4; q++)
        out->theta_deg[q] = quadrant_max(90.0 * q, a0, a, b, kmax);
    out->angle_deg[0] = out->theta_deg[0];
    out->angle_deg[1] = 180.0 - out->theta_deg[1];
    out->angle_deg[2] = out->theta_deg[2] - 180.0;
    out->angle_deg[3] = 360.0 - out->theta_deg[3];
    double m = 0.0, s = 0.0;
    for (int q = 0; q < 4; q++)
        m += out->angle_deg[q];
    m /= 4.0;
    for (int q = 0; q < 4; q++)
        s += (out->angle_deg[q] - m) * (out->angle_deg[q] - m);
    out->mean_deg = m;
    out->sem_deg = sqrt(s / 3.0) / 2.0;
}

/* ---- theory -------------------------------------------------------------- */

double analyze_theory_f(double theta_deg, double exx, double eyy)
{
    return -(exx + eyy) * cos(2.0 * theta_deg * DEG) - (exx - eyy) * cos(4.0 * theta_deg * DEG);
}

double analyze_theta_e(double exx, double eyy)
{
    if (eyy == exx)
        return NAN;
    double c = (exx + eyy) / (4.0 * (eyy - exx));
    if (!(fabs(c) <= 1.0))
        return NAN;
    return 0.5 * acos(c) / DEG;
}

/* SPEC 8 and the paper's appendix B. The paper's Eq. (aniso) is the strain
 * deviator in Fourier space; its bracket (right to first order in eps, SPEC 9;
 * tests/test_analyze.c checks it against the exact Green function) holds
 * cos 2phi, cos^2 2phi and cos^3 2phi. A homogeneous angular factor cos n phi
 * transforms to (-1)^(n/2) n cos n theta / (2 pi r^2), and the stress deviator
 * sigma_xx - sigma_yy = 2 mu (e_xx - e_yy) - eps (e_xx + e_yy) adds the
 * constitutive eps term. Together, with the overall sign of the isotropic
 * solution (appendix A, Eq. dev_2D):
 *   (sigma_xx - sigma_yy) pi r^2 / (S sigma*) =
 *       -2 beta cos 4theta + (3 beta/2 - 1) eps' cos 2theta + (3 beta/2) eps' cos 6theta,
 * which are SPEC's amplitudes, q4, q2 and q6: the first-order ones are in the
 * same unit as the quadrupole, not divided by it. Assumed here, as SPEC 8 does
 * for b_4: the measured far field is set by the physical dipole instead of
 * S sigma* (dn = D_dev / (pi R^2 alpha* p0)), and per-grain stresses average
 * to the continuum stress / phi, so every q_k is multiplied by dn / phi. The
 * theory's tension-positive sigma_xx - sigma_yy is the compression-positive
 * dsigma_yy - dsigma_xx that g is made of (SPEC 9). */
int analyze_theory_aniso(double lambda, double mu, double eps, double dn, double phi,
                         analyze_aniso *out)
{
    out->beta = out->eps_p = out->q4 = out->q2 = out->q6 = out->b4 = out->b2 = out->b6 = NAN;
    out->dn = dn;
    out->phi = phi;
    if (!(mu > 0.0) || !(lambda + 2.0 * mu > 0.0) || !(phi > 0.0) || !isfinite(lambda) ||
        !isfinite(mu) || !isfinite(eps) || !isfinite(dn) || !isfinite(phi))
        return -1;
    out->beta = (lambda + mu) / (lambda + 2.0 * mu);
    out->eps_p = eps / (lambda + 2.0 * mu);
    out->q4 = -2.0 * out->beta;
    out->q2 = (1.5 * out->beta - 1.0) * out->eps_p;
    out->q6 = 1.5 * out->beta * out->eps_p;
    out->b4 = out->q4 * dn / phi;
    out->b2 = out->q2 * dn / phi;
    out->b6 = out->q6 * dn / phi;
    return 0;
}

/* ---- the analysis of a response ------------------------------------------ */

analyze_opts analyze_opts_default(void)
{
    analyze_opts o = {.rmin = 0.1,
                      .rmax = 0.3,
                      .bins = 72,
                      .class_from = 0.05,
                      .class_to = 0.45,
                      .class_width = 0.05,
                      .class_bins = 36,
                      .collapse_rmax = 0.35,
                      .at_centres = 0};
    return o;
}

/* Number of radial classes, or -1 unless the range is a whole number of widths. */
static int class_count(const analyze_opts *o)
{
    if (!(o->class_width > 0.0) || !(o->class_to > o->class_from) || !(o->class_from >= 0.0))
        return -1;
    double n = (o->class_to - o->class_from) / o->class_width;
    if (!(n < CLASSES_MAX + 0.5))
        return -1;
    long k = lround(n);
    return k >= 1 && fabs(n - (double)k) < 1e-6 ? (int)k : -1;
}

/* Angle of (x, y) in [0, 360) [deg]. */
static double polar_angle(double x, double y)
{
    double t = atan2(y, x) / DEG;
    if (t < 0.0)
        t += 360.0;
    return t >= 360.0 ? t - 360.0 : t; /* -tiny + 360 rounds to 360 */
}

static int angle_bin(double theta_deg, int nb)
{
    int k = (int)(theta_deg * nb / 360.0);
    return k < 0 ? 0 : k >= nb ? nb - 1 : k;
}

/* Bin means of g (NaN when empty) and each bin's basis row: at the bin centre,
 * or averaged over the bin's grains (analyze_opts.at_centres). */
static void finish_bins(const double *sum, const int *cnt, double *bsum, int nb, int at_centres,
                        double *mean, double *centres)
{
    for (int i = 0; i < nb; i++) {
        centres[i] = (i + 0.5) * 360.0 / nb;
        mean[i] = cnt[i] ? sum[i] / cnt[i] : NAN;
        double *row = bsum + (size_t)i * NCOL_MAX;
        if (at_centres || !cnt[i])
            basis_at(centres[i], ANALYZE_KMAX, row);
        else
            for (int c = 0; c < NCOL_MAX; c++)
                row[c] /= cnt[i];
    }
}

int analyze_run(const analyze_response *r, const analyze_opts *o, analyze_result *res, char *err,
                int errlen)
{
    memset(res, 0, sizeof *res);
    res->o = *o;
    int nclass = class_count(o);
    if (nclass < 0 || !(o->rmax > o->rmin) || !(o->rmin >= 0.0) || o->bins < NCOL_MAX ||
        o->bins > BINS_MAX || o->class_bins < NCOL_MAX || o->class_bins > BINS_MAX) {
        snprintf(err, (size_t)errlen,
                 "bad analysis options: need 0 <= rmin < rmax, 0 <= classes-from < classes-to a "
                 "whole number of class widths (at most %d classes), %d <= bins, class-bins <= %d",
                 CLASSES_MAX, NCOL_MAX, BINS_MAX);
        return -1;
    }
    if (!(r->R > 0.0) || !isfinite(r->R) || !(r->alpha != 0.0) || !isfinite(r->alpha) ||
        !(r->p0 > 0.0) || !isfinite(r->p0)) {
        snprintf(err, (size_t)errlen, "need R > 0, alpha != 0 and p0 > 0 (R %g, alpha %g, p0 %g)",
                 r->R, r->alpha, r->p0);
        return -1;
    }
    int nb = o->bins, cb = o->class_bins;
    size_t ncb = (size_t)nclass * (size_t)cb;
    res->nclass = nclass;
    res->fit_centres = util_alloc((size_t)nb, sizeof(double));
    res->fit_values = util_alloc((size_t)nb, sizeof(double));
    res->fit_counts = util_alloc((size_t)nb, sizeof(int));
    res->class_edges = util_alloc((size_t)nclass + 1, sizeof(double));
    res->bin_centres = util_alloc((size_t)cb, sizeof(double));
    res->profiles = util_alloc(ncb, sizeof(double));
    res->counts = util_alloc(ncb, sizeof(int));
    res->b4_class = util_alloc((size_t)nclass, sizeof(double));
    res->spread_class = util_alloc((size_t)nclass, sizeof(double));
    for (int k = 0; k <= nclass; k++)
        res->class_edges[k] = o->class_from + k * o->class_width;

    double *fsum = util_alloc((size_t)nb, sizeof(double));
    double *fbas = util_alloc((size_t)nb * NCOL_MAX, sizeof(double));
    double *csum = util_alloc(ncb, sizeof(double));
    double *cbas = util_alloc(ncb * NCOL_MAX, sizeof(double));
    const double scale = 1.0 / (r->R * r->R * r->alpha * r->p0);
    for (int i = 0; i < r->n; i++) {
        if (r->inside[i])
            continue;
        double x = r->x[i], y = r->y[i], rr = sqrt(x * x + y * y);
        const double *ds = r->dstress + 3 * (size_t)i;
        double g = (ds[1] - ds[0]) * rr * rr * scale;
        double th = polar_angle(x, y), row[NCOL_MAX];
        basis_at(th, ANALYZE_KMAX, row);
        if (rr > o->rmin && rr < o->rmax) {
            int k = angle_bin(th, nb);
            fsum[k] += g;
            res->fit_counts[k]++;
            res->n_fit++;
            for (int c = 0; c < NCOL_MAX; c++)
                fbas[(size_t)k * NCOL_MAX + c] += row[c];
        }
        double u = (rr - o->class_from) / o->class_width;
        if (u >= 0.0 && u < nclass) {
            size_t k = (size_t)u * cb + (size_t)angle_bin(th, cb);
            csum[k] += g;
            res->counts[k]++;
            for (int c = 0; c < NCOL_MAX; c++)
                cbas[k * NCOL_MAX + c] += row[c];
        }
    }

    /* Band fit. */
    finish_bins(fsum, res->fit_counts, fbas, nb, o->at_centres, res->fit_values, res->fit_centres);
    res->fit_ok =
        analyze_fit_basis(fbas, res->fit_values, nb, ANALYZE_KMAX, &res->a0, res->a, res->b) == 0;
    for (int k = 0; k < ANALYZE_KMAX; k++)
        res->c[k] = sqrt(res->a[k] * res->a[k] + res->b[k] * res->b[k]);
    res->fit_resid = NAN;
    if (res->fit_ok) {
        double sq = 0.0;
        int filled = 0;
        for (int k = 0; k < nb; k++) {
            if (!res->fit_counts[k])
                continue;
            const double *row = fbas + (size_t)k * NCOL_MAX;
            double fitted = res->a0 * row[0];
            for (int q = 1; q <= ANALYZE_KMAX; q++)
                fitted += res->a[q - 1] * row[2 * q - 1] + res->b[q - 1] * row[2 * q];
            double e = res->fit_values[k] - fitted;
            sq += e * e;
            filled++;
        }
        res->fit_resid = sqrt(sq / filled);
    }
    if (res->fit_ok)
        analyze_band_angles(res->a0, res->a, res->b, ANALYZE_KMAX, &res->bands);
    else
        for (int q = 0; q < 4; q++)
            res->bands.theta_deg[q] = res->bands.angle_deg[q] = res->bands.mean_deg =
                res->bands.sem_deg = NAN;
    res->b4 = res->b[3];
    res->d_dev = 0.5 * (r->D[0] - r->D[3]);
    res->b4_over_d =
        res->d_dev != 0.0 ? res->b4 * ESH_PI * r->R * r->R * r->alpha * r->p0 / res->d_dev : NAN;

    /* Collapse: profiles and each class's own fit. */
    for (int k = 0; k < nclass; k++) {
        double *bas = cbas + (size_t)k * cb * NCOL_MAX, a0, a[ANALYZE_KMAX], b[ANALYZE_KMAX];
        double *prof = res->profiles + (size_t)k * cb;
        finish_bins(csum + (size_t)k * cb, res->counts + (size_t)k * cb, bas, cb, o->at_centres,
                    prof, res->bin_centres);
        analyze_fit_basis(bas, prof, cb, ANALYZE_KMAX, &a0, a, b);
        res->b4_class[k] = b[3];
    }
    /* Spread over the classes within collapse_rmax, on the bins every one of
     * them fills, so that all are compared on the same angles. */
    int ns = 0;
    while (ns < nclass && res->class_edges[ns + 1] <= o->collapse_rmax + 1e-9)
        ns++;
    res->n_spread = ns;
    res->spread_max = NAN;
    for (int k = 0; k < nclass; k++)
        res->spread_class[k] = NAN;
    if (ns > 0) {
        double *mean = util_alloc((size_t)cb, sizeof(double)), msq = 0.0;
        int nused = 0;
        for (int j = 0; j < cb; j++) {
            double s = 0.0;
            for (int k = 0; k < ns; k++)
                s += res->profiles[(size_t)k * cb + j]; /* NaN when any class lacks the bin */
            mean[j] = s / ns;
            if (!isnan(mean[j])) {
                msq += mean[j] * mean[j];
                nused++;
            }
        }
        double mrms = nused ? sqrt(msq / nused) : 0.0;
        for (int k = 0; k < ns && mrms > 0.0; k++) {
            double d = 0.0;
            for (int j = 0; j < cb; j++)
                if (!isnan(mean[j])) {
                    double e = res->profiles[(size_t)k * cb + j] - mean[j];
                    d += e * e;
                }
            res->spread_class[k] = sqrt(d / nused) / mrms;
            res->spread_max = isnan(res->spread_max) ? res->spread_class[k]
                                                     : fmax(res->spread_max, res->spread_class[k]);
        }
        util_free(mean);
    }
    util_free(fsum);
    util_free(fbas);
    util_free(csum);
    util_free(cbas);
    return 0;
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double analyze_flag_outliers(analyze_realisation *rs, int n)
{
    for (int k = 0; k < n; k++)
        rs[k].outlier = 0;
    double *v = util_alloc((size_t)n + 1, sizeof(double));
    int m = 0;
    for (int k = 0; k < n; k++)
        if (isfinite(rs[k].resid))
            v[m++] = rs[k].resid;
    double med = NAN;
    if (m >= 3) {
        qsort(v, (size_t)m, sizeof(double), by_value);
        med = m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
        for (int k = 0; k < n; k++)
            rs[k].outlier = rs[k].resid > ANALYZE_OUTLIER * med;
    }
    util_free(v);
    return med;
}

void analyze_result_free(analyze_result *res)
{
    util_free(res->fit_centres);
    util_free(res->fit_values);
    util_free(res->fit_counts);
    util_free(res->class_edges);
    util_free(res->bin_centres);
    util_free(res->profiles);
    util_free(res->counts);
    util_free(res->b4_class);
    util_free(res->spread_class);
    memset(res, 0, sizeof *res);
}

/* ---- reading a response file --------------------------------------------- */

/* `count` doubles of an attribute of obj (integers are converted): 0, 1 when
 * absent, -1 when it has another size or type. */
static int attr_doubles(hid_t obj, const char *name, double *out, int count)
{
    if (H5Aexists(obj, name) <= 0)
        return 1;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    if (a < 0)
        return -1;
    hid_t s = H5Aget_space(a);
    int rc = -1;
    if (s >= 0 && H5Sget_simple_extent_npoints(s) == count)
        rc = H5Aread(a, H5T_NATIVE_DOUBLE, out) < 0 ? -1 : 0;
    if (s >= 0)
        H5Sclose(s);
    H5Aclose(a);
    return rc;
}

/* A dataset of n rows and `cols` columns (rank 1 when cols == 1) read as mt;
 * NULL with a message when it is missing or misshapen. *n < 0: set it. */
static void *read_rows(hid_t file, const char *path, hid_t mt, size_t esz, int cols, long *n,
                       char *err, int errlen)
{
    hid_t d = H5Dopen2(file, path, H5P_DEFAULT);
    if (d < 0) {
        snprintf(err, (size_t)errlen, "no dataset %s", path);
        return NULL;
    }
    hid_t fs = H5Dget_space(d);
    int rank = H5Sget_simple_extent_ndims(fs);
    hsize_t dims[2] = {0, 0};
    void *buf = NULL;
    if (rank == (cols == 1 ? 1 : 2) && H5Sget_simple_extent_dims(fs, dims, NULL) == rank &&
        (cols == 1 || dims[1] == (hsize_t)cols) && (*n < 0 || dims[0] == (hsize_t)*n) &&
        dims[0] > 0 && dims[0] < (hsize_t)1 << 30) {
        *n = (long)dims[0];
        buf = util_alloc((size_t)*n * (size_t)cols, esz);
        if (H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
            util_free(buf);
            buf = NULL;
            snprintf(err, (size_t)errlen, "%s cannot be read as numbers", path);
        }
    } else if (*n >= 0) {
        snprintf(err, (size_t)errlen, "%s should have %ld rows%s", path, *n,
                 cols == 1   ? ""
                 : cols == 2 ? " of 2"
                             : " of 3");
    } else {
        snprintf(err, (size_t)errlen, "%s is empty or misshapen", path);
    }
    H5Sclose(fs);
    H5Dclose(d);
    return buf;
}

int analyze_read(const char *path, analyze_response *r, char *err, int errlen)
{
    memset(r, 0, sizeof *r);
    FILE *probe = fopen(path, "rb");
    if (!probe) {
        snprintf(err, (size_t)errlen, "'%s': %s", path, strerror(errno));
        return -1;
    }
    fclose(probe);
    H5E_auto2_t func;
    void *data;
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* our messages, not the library's stack */
    hid_t file = h5in_open(path);
    hid_t g = -1;
    int rc = -1;
    char why[256] = "";
    if (file < 0) {
        snprintf(err, (size_t)errlen, "'%s' is not an HDF5 file", path);
        goto out;
    }
    if (H5Lexists(file, "/response", H5P_DEFAULT) <= 0 ||
        (g = H5Gopen2(file, "/response", H5P_DEFAULT)) < 0) {
        snprintf(err, (size_t)errlen,
                 "'%s' has no /response group (not an 'eshelby inclusion' file)", path);
        goto out;
    }
    /* Attributes: alpha and R are needed; p0 is the unit (1) when absent; the
     * rest are reported as null when absent. */
    struct {
        const char *name;
        double *dst;
        int count, need;
    } at[] = {
        {"alpha", &r->alpha, 1, 1},
        {"sigma_star", r->sigma_star, 4, 0},
        {"R", &r->R, 1, 1},
        {"centre", r->centre, 2, 0},
        {"r_mean", &r->r_mean, 1, 0},
        {"M", r->M, 4, 0},
        {"D", r->D, 4, 0},
        {"phi", &r->phi, 1, 0},
        {"eps_yy", &r->eps_yy, 1, 0},
        {"mu", &r->mu, 1, 0},
        {"t_ramp", &r->t_ramp, 1, 0},
        {"t_hold", &r->t_hold, 1, 0},
        {"p0", &r->p0, 1, 0},
    };
    double n_c = NAN, n_attr = NAN;
    int bad = 0;
    for (size_t k = 0; k < sizeof at / sizeof at[0]; k++) {
        for (int c = 0; c < at[k].count; c++)
            at[k].dst[c] = NAN;
        int a = attr_doubles(g, at[k].name, at[k].dst, at[k].count);
        if (a < 0 || (a > 0 && at[k].need)) {
            size_t len = strlen(why);
            snprintf(why + len, sizeof why - len, "%s%s %s", bad ? ", " : "",
                     a < 0 ? "misshapen" : "missing", at[k].name);
            bad++;
        }
    }
    if (attr_doubles(g, "n_C", &n_c, 1) < 0 || attr_doubles(g, "n", &n_attr, 1) < 0) {
        size_t len = strlen(why);
        snprintf(why + len, sizeof why - len, "%smisshapen n_C or n", bad ? ", " : "");
        bad++;
    }
    if (bad) {
        snprintf(err, (size_t)errlen, "'%s': /response attributes: %s", path, why);
        goto out;
    }
    if (isnan(r->p0))
        r->p0 = 1.0;
    r->n_c = isfinite(n_c) ? (int)n_c : -1;
    r->n_attr = isfinite(n_attr) ? (int)n_attr : -1;
    long n = -1;
    char e2[200] = "";
    r->x = read_rows(file, "/response/x", H5T_NATIVE_DOUBLE, sizeof(double), 1, &n, e2, sizeof e2);
    if (r->x)
        r->y =
            read_rows(file, "/response/y", H5T_NATIVE_DOUBLE, sizeof(double), 1, &n, e2, sizeof e2);
    if (r->y)
        r->radius = read_rows(file, "/response/radius", H5T_NATIVE_DOUBLE, sizeof(double), 1, &n,
                              e2, sizeof e2);
    if (r->radius)
        r->dstress = read_rows(file, "/response/dstress", H5T_NATIVE_DOUBLE, sizeof(double), 3, &n,
                               e2, sizeof e2);
    if (r->dstress)
        r->inside = read_rows(file, "/response/inside", H5T_NATIVE_UCHAR, 1, 1, &n, e2, sizeof e2);
    if (!r->inside) {
        snprintf(err, (size_t)errlen, "'%s': %s", path, e2);
        goto out;
    }
    r->n = (int)n;
    rc = 0;
out:
    if (g >= 0)
        H5Gclose(g);
    if (file >= 0)
        H5Fclose(file);
    H5Eset_auto2(H5E_DEFAULT, func, data);
    if (rc)
        analyze_response_free(r);
    return rc;
}

void analyze_response_free(analyze_response *r)
{
    util_free(r->x);
    util_free(r->y);
    util_free(r->radius);
    util_free(r->dstress);
    util_free(r->inside);
    memset(r, 0, sizeof *r);
}

/* ---- JSON ---------------------------------------------------------------- */

void analyze_write_prediction(FILE *f, const analyze_prediction *p, const char *indent)
{
    json_key(f, indent, "a");
    json_arr(f, p->a, ANALYZE_KMAX);
    json_key(f, indent, "b");
    json_arr(f, p->b, ANALYZE_KMAX);
    json_key(f, indent, "harmonics");
    json_arr(f, p->c, ANALYZE_KMAX);
    json_key(f, indent, "b2");
    json_num(f, p->b[1]);
    json_key(f, indent, "b4");
    json_num(f, p->b[3]);
    json_key(f, indent, "b6");
    json_num(f, p->b[5]);
    json_key(f, indent, "band_angles_deg");
    json_arr(f, p->bands.angle_deg, 4);
    json_key(f, indent, "band_angle_mean_deg");
    json_num(f, p->bands.mean_deg);
}

void analyze_write_json(FILE *f, const analyze_response *r, const analyze_result *res,
                        const char *input, const analyze_realisation *rs, int nr,
                        const analyze_prediction *pred)
{
    const analyze_opts *o = &res->o;
    const int K = ANALYZE_KMAX, cb = o->class_bins;
    fputs("{\n  \"eshelby_version\": ", f);
    json_str(f, esh_version);
    json_key(f, "  ", "git");
    json_str(f, esh_git);
    json_key(f, "  ", "input");
    json_str(f, input);
    json_key(f, "  ", "fit_model");
    json_str(f, o->at_centres ? "bin centres" : "bin-averaged basis");
    fprintf(f,
            ",\n  \"options\": {\"rmin\": %.15g, \"rmax\": %.15g, \"bins\": %d, \"classes_from\": "
            "%.15g, \"classes_to\": %.15g, \"class_width\": %.15g, \"class_bins\": %d, "
            "\"collapse_rmax\": %.15g, \"kmax\": %d}",
            o->rmin, o->rmax, o->bins, o->class_from, o->class_to, o->class_width, cb,
            o->collapse_rmax, K);
    fprintf(f, ",\n  \"n\": %d", r->n);
    json_key(f, "  ", "n_C");
    json_num(f, r->n_c >= 0 ? r->n_c : NAN);
    const struct {
        const char *key;
        double v;
    } scal[] = {{"R", r->R},           {"alpha", r->alpha},   {"p0", r->p0},
                {"phi", r->phi},       {"eps_yy", r->eps_yy}, {"mu", r->mu},
                {"r_mean", r->r_mean}, {"t_ramp", r->t_ramp}, {"t_hold", r->t_hold},
                {"D_dev", res->d_dev}};
    for (size_t k = 0; k < sizeof scal / sizeof scal[0]; k++) {
        json_key(f, "  ", scal[k].key);
        json_num(f, scal[k].v);
    }
    json_key(f, "  ", "centre");
    json_arr(f, r->centre, 2);
    json_key(f, "  ", "sigma_star");
    json_tensor(f, r->sigma_star);
    json_key(f, "  ", "M");
    json_tensor(f, r->M);
    json_key(f, "  ", "D");
    json_tensor(f, r->D);
    fprintf(f, ",\n  \"n_grains_fit\": %d,\n  \"fit_ok\": %s", res->n_fit,
            res->fit_ok ? "true" : "false");
    json_key(f, "  ", "band_maxima_deg");
    json_arr(f, res->bands.theta_deg, 4);
    json_key(f, "  ", "band_angles_deg");
    json_arr(f, res->bands.angle_deg, 4);
    json_key(f, "  ", "band_angle_mean_deg");
    json_num(f, res->bands.mean_deg);
    json_key(f, "  ", "band_angle_sem_deg");
    json_num(f, res->bands.sem_deg);
    fputs(",\n  \"fourier\": {\"a0\": ", f);
    json_num(f, res->a0);
    fputs(", \"a\": ", f);
    json_arr(f, res->a, K);
    fputs(", \"b\": ", f);
    json_arr(f, res->b, K);
    fputc('}', f);
    json_key(f, "  ", "harmonics");
    json_arr(f, res->c, K);
    json_key(f, "  ", "b4");
    json_num(f, res->b4);
    json_key(f, "  ", "b4_over_D");
    json_num(f, res->b4_over_d);
    json_key(f, "  ", "fit_residual_rms");
    json_num(f, res->fit_resid);
    fputs(",\n  \"fit_profile\": {\n    \"bin_centres_deg\": ", f);
    json_arr(f, res->fit_centres, o->bins);
    json_key(f, "    ", "values");
    json_arr(f, res->fit_values, o->bins);
    json_key(f, "    ", "counts");
    json_iarr(f, res->fit_counts, o->bins);
    fputs("\n  },\n  \"collapse\": {\n    \"class_edges\": ", f);
    json_arr(f, res->class_edges, res->nclass + 1);
    json_key(f, "    ", "bin_centres_deg");
    json_arr(f, res->bin_centres, cb);
    json_key(f, "    ", "profiles");
    fputc('[', f);
    for (int k = 0; k < res->nclass; k++) {
        fputs(k ? ",\n      " : "\n      ", f);
        json_arr(f, res->profiles + (size_t)k * cb, cb);
    }
    fputs("]", f);
    json_key(f, "    ", "counts");
    fputc('[', f);
    for (int k = 0; k < res->nclass; k++) {
        fputs(k ? ",\n      " : "\n      ", f);
        json_iarr(f, res->counts + (size_t)k * cb, cb);
    }
    fputs("]", f);
    json_key(f, "    ", "b4_per_class");
    json_arr(f, res->b4_class, res->nclass);
    json_key(f, "    ", "spread_per_class");
    json_arr(f, res->spread_class, res->nclass);
    fprintf(f, ",\n    \"spread_classes\": %d", res->n_spread);
    json_key(f, "    ", "spread_max");
    json_num(f, res->spread_max);
    fputs("\n  }", f);
    if (nr > 0) {
        fputs(",\n  \"realisations\": [", f);
        for (int k = 0; k < nr; k++) {
            fputs(k ? ",\n    {\"file\": " : "\n    {\"file\": ", f);
            json_str(f, rs[k].file);
            fprintf(f, ", \"n_grains_fit\": %d, \"b4\": ", rs[k].n_fit);
            json_num(f, rs[k].b4);
            fputs(", \"band_angle_mean_deg\": ", f);
            json_num(f, rs[k].mean_deg);
            fputs(", \"fit_residual_rms\": ", f);
            json_num(f, rs[k].resid);
            fprintf(f, ", \"outlier\": %s}", rs[k].outlier ? "true" : "false");
        }
        fputs("\n  ]", f);
    }
    if (pred) {
        fputs(",\n  \"prediction\": {\n    \"moduli\": ", f);
        json_str(f, pred->source ? pred->source : "");
        json_key(f, "    ", "C");
        fputc('[', f);
        for (int k = 0; k < 3; k++) {
            fputs(k ? ", " : "", f);
            json_arr(f, pred->C[k], 3);
        }
        fputc(']', f);
        analyze_write_prediction(f, pred, "    ");
        fputs("\n  }", f);
    }
    fputs("\n}\n", f);
}

/* ---- commands ------------------------------------------------------------ */

static const char ANALYZE_USAGE[] =
    "usage: eshelby analyze RESPONSE.h5 [MORE.h5 ...] [-o SUMMARY.json] [--force] [-q | --quiet]\n"
    "         [--rmin 0.1] [--rmax 0.3] [--bins 72]\n"
    "         [--classes-from 0.05] [--classes-to 0.45] [--class-width 0.05] [--class-bins 36]\n"
    "         [--collapse-rmax 0.35] [--fit-at-centres] [--moduli MODULI.json]\n"
    "The angular analysis of an inclusion's response (SPEC 8): band angles and harmonics of\n"
    "the 8-harmonic fit over rmin < r < rmax [L0], and the radial collapse. Writes the JSON\n"
    "summary (default: RESPONSE with .h5 replaced by .json; --force replaces an existing one)\n"
    "and prints a short one. --fit-at-centres fits the series at the bin centres (the paper's\n"
    "literal recipe) instead of on each bin's grain-averaged basis. Several responses (other\n"
    "centres, seeds or strains) are pooled: every grain's g = (dsyy - dsxx) r^2 / (R^2 alpha*\n"
    "p0) with its own file's R and alpha*, all grains in one fit; -o is then required.\n"
    "Each pooled file is also analysed alone (`realisations` in the summary), and one whose\n"
    "fit leaves more than 3 times the median scatter of the files is flagged (three or more).\n"
    "--moduli MODULI.json (from `eshelby moduli`) adds the far field those moduli predict\n"
    "for this response's dipole (`prediction`: harmonics and band angles).\n";

/* Appends the grains of b to a, rescaled so that a's R and alpha* normalise
 * them as b's own would; D and n_C become averages over the pooled files. */
static int pool_response(analyze_response *a, int na, const analyze_response *b, char *err, int errlen)
{
    if (!(a->alpha != 0.0 && b->alpha != 0.0 && a->R > 0.0 && b->R > 0.0)) {
        snprintf(err, (size_t)errlen, "pooling needs alpha* != 0 and R > 0 in every file");
        return -1;
    }
    double k = (b->R * b->R) / (a->R * a->R) * (a->alpha / b->alpha);
    int n = a->n + b->n;
    a->x = util_realloc(a->x, (size_t)a->n, (size_t)n, sizeof(double));
    a->y = util_realloc(a->y, (size_t)a->n, (size_t)n, sizeof(double));
    a->radius = util_realloc(a->radius, (size_t)a->n, (size_t)n, sizeof(double));
    a->dstress = util_realloc(a->dstress, 3 * (size_t)a->n, 3 * (size_t)n, sizeof(double));
    a->inside = util_realloc(a->inside, (size_t)a->n, (size_t)n, 1);
    for (int i = 0; i < b->n; i++) {
        int j = a->n + i;
        a->x[j] = b->x[i];
        a->y[j] = b->y[i];
        a->radius[j] = b->radius[i];
        for (int c = 0; c < 3; c++)
            a->dstress[3 * j + c] = k * b->dstress[3 * i + c];
        a->inside[j] = b->inside ? b->inside[i] : 0;
    }
    a->n = n;
    /* D and n_C per file, averaged, in a's units (D scales with R^2 alpha*). */
    double kd = (a->R * a->R * a->alpha) / (b->R * b->R * b->alpha);
    for (int c = 0; c < 4; c++)
        a->D[c] = (a->D[c] * na + b->D[c] * kd) / (na + 1);
    a->n_c = (int)lround(((double)a->n_c * na + b->n_c) / (na + 1));
    return 0;
}

static int parse_double(const char *s, double *v)
{
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(x))
        return -1;
    *v = x;
    return 0;
}

static int parse_int(const char *s, int *v)
{
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (end == s || *end || errno || x < -1000000000L || x > 1000000000L)
        return -1;
    *v = (int)x;
    return 0;
}

static void print_summary(const char *in, const char *out, const analyze_response *r,
                          const analyze_result *res, const analyze_realisation *rs, int nr)
{
    printf("eshelby analyze: %s -> %s\n", in, out);
    printf("  grains %d (band fit: %d with %g < r < %g L0), n_C %d, R %.4g L0, alpha* %g, mu %g, "
           "eps_yy %g\n",
           r->n, res->n_fit, res->o.rmin, res->o.rmax, r->n_c, r->R, r->alpha, r->mu, r->eps_yy);
    if (!res->fit_ok) {
        printf("  band fit FAILED: too few filled bins\n");
        return;
    }
    const analyze_bands *b = &res->bands;
    printf("  band maxima  [deg]  %.3f %.3f %.3f %.3f\n", b->theta_deg[0], b->theta_deg[1],
           b->theta_deg[2], b->theta_deg[3]);
    printf("  band angles  [deg]  %.3f %.3f %.3f %.3f   mean %.3f +- %.3f\n", b->angle_deg[0],
           b->angle_deg[1], b->angle_deg[2], b->angle_deg[3], b->mean_deg, b->sem_deg);
    printf("  b4 %.4g (per alpha* p0), b4 over D %.4g (D_dev %.4g p0 L0^2)\n", res->b4,
           res->b4_over_d, res->d_dev);
    printf("  c_k k=1..8:");
    for (int k = 0; k < ANALYZE_KMAX; k++)
        printf(" %.3g", res->c[k]);
    printf("\n  collapse: spread max %.3g over %d classes (r <= %g L0); b4 per class:",
           res->spread_max, res->n_spread, res->o.collapse_rmax);
    for (int k = 0; k < res->nclass; k++)
        printf(" %.3g", res->b4_class[k]);
    printf("\n  fit residual %.3g (RMS of the bin means about the series)\n", res->fit_resid);
    for (int k = 0; k < nr; k++)
        printf("  alone: %s: b4 %.4g, mean band angle %.3f, fit residual %.3g%s\n", rs[k].file,
               rs[k].b4, rs[k].mean_deg, rs[k].resid, rs[k].outlier ? "  OUTLIER" : "");
}

int analyze_main(int argc, char **argv)
{
    analyze_opts o = analyze_opts_default();
    const char *in = NULL, *out = NULL, *moduli_path = NULL;
    const char **more = util_alloc((size_t)argc + 1, sizeof(char *));
    int nmore = 0;
    int force = 0, quiet = 0, problems = 0;
    struct {
        const char *name;
        double *d;
        int *i;
    } num[] = {
        {"--rmin", &o.rmin, NULL},
        {"--rmax", &o.rmax, NULL},
        {"--bins", NULL, &o.bins},
        {"--classes-from", &o.class_from, NULL},
        {"--classes-to", &o.class_to, NULL},
        {"--class-width", &o.class_width, NULL},
        {"--class-bins", NULL, &o.class_bins},
        {"--collapse-rmax", &o.collapse_rmax, NULL},
    };
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        size_t k, nk = sizeof num / sizeof num[0];
        for (k = 0; k < nk; k++)
            if (!strcmp(a, num[k].name))
                break;
        if (k < nk) {
            if (i + 1 >= argc) {
                fprintf(stderr, "eshelby analyze: %s needs a value\n", a);
                problems++;
            } else if (num[k].d ? parse_double(argv[i + 1], num[k].d)
                                : parse_int(argv[i + 1], num[k].i)) {
                fprintf(stderr, "eshelby analyze: %s: '%s' is not a %s\n", a, argv[i + 1],
                        num[k].d ? "number" : "whole number");
                problems++;
            }
            i++;
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output")) {
            if (i + 1 >= argc) {
                fprintf(stderr, "eshelby analyze: %s needs a file name\n", a);
                problems++;
            } else {
                out = argv[++i];
            }
        } else if (!strcmp(a, "--moduli")) {
            if (i + 1 >= argc) {
                fprintf(stderr, "eshelby analyze: %s needs a file name\n", a);
                problems++;
            } else {
                moduli_path = argv[++i];
            }
        } else if (!strcmp(a, "--force")) {
            force = 1;
        } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
            quiet = 1;
        } else if (!strcmp(a, "--fit-at-centres")) {
            o.at_centres = 1;
        } else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(ANALYZE_USAGE, stdout);
            return 0;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "eshelby analyze: unknown option '%s'\n", a);
            problems++;
        } else if (in) {
            more[nmore++] = a;
        } else {
            in = a;
        }
    }
    if (!in && !problems) {
        fputs("eshelby analyze: no response file given\n", stderr);
        problems++;
    }
    if (nmore && !out && !problems) {
        fputs("eshelby analyze: several responses are pooled into one summary: give -o\n", stderr);
        problems++;
    }
    /* Options that make no analysis, caught before reading anything. */
    analyze_response none = {.R = 1.0, .alpha = 1.0, .p0 = 1.0};
    analyze_result probe;
    char err[512];
    if (!problems && analyze_run(&none, &o, &probe, err, sizeof err) != 0) {
        fprintf(stderr, "eshelby analyze: %s\n", err);
        problems++;
    }
    if (!problems)
        analyze_result_free(&probe);
    if (problems) {
        fputs(ANALYZE_USAGE, stderr);
        util_free(more);
        return 2;
    }
    char *json = NULL;
    if (out) {
        json = util_alloc(strlen(out) + 1, 1);
        strcpy(json, out);
    } else {
        size_t n = strlen(in);
        if (n >= 3 && !strcmp(in + n - 3, ".h5"))
            n -= 3;
        json = util_alloc(n + 6, 1);
        memcpy(json, in, n);
        strcpy(json + n, ".json");
    }
    for (int k = -1; k < nmore; k++)
        if (util_same_file(json, k < 0 ? in : more[k])) {
            fprintf(stderr, "eshelby analyze: '%s' is an input; choose another output\n", json);
            util_free(json);
            util_free(more);
            return 2;
        }
    struct stat st;
    if (!force && stat(json, &st) == 0) {
        fprintf(stderr, "eshelby analyze: '%s' exists; --force replaces it\n", json);
        util_free(json);
        util_free(more);
        return 2;
    }
    analyze_prediction pred, *pp = NULL;
    if (moduli_path) {
        if (moduli_read(moduli_path, pred.C, NULL, NULL, NULL, NULL, err, sizeof err)) {
            fprintf(stderr, "eshelby analyze: --moduli: %s\n", err);
            util_free(json);
            util_free(more);
            return 2;
        }
    }
    analyze_response r;
    if (analyze_read(in, &r, err, sizeof err) != 0) {
        fprintf(stderr, "eshelby analyze: %s\n", err);
        util_free(json);
        util_free(more);
        return 2;
    }
    /* The inputs' names, for the summary. */
    size_t len = strlen(in) + 1;
    for (int k = 0; k < nmore; k++)
        len += strlen(more[k]) + 1;
    char *names = util_alloc(len, 1);
    strcpy(names, in);
    /* Pooled files are also analysed one by one, to show which of them
     * scatter far more than the others. */
    const int nr = nmore ? nmore + 1 : 0;
    analyze_realisation *rs = util_alloc((size_t)nr + 1, sizeof(analyze_realisation));
    for (int k = 0; k < nr; k++) {
        analyze_response b;
        const char *name = k ? more[k - 1] : in;
        int bad = k && analyze_read(name, &b, err, sizeof err) != 0;
        analyze_result one;
        if (!bad)
            bad = analyze_run(k ? &b : &r, &o, &one, err, sizeof err) != 0;
        if (!bad) {
            rs[k] = (analyze_realisation){name, one.n_fit, one.b4, one.bands.mean_deg,
                                          one.fit_resid, 0};
            analyze_result_free(&one);
        }
        if (!bad && k)
            bad = pool_response(&r, k, &b, err, sizeof err) != 0;
        if (k)
            analyze_response_free(&b);
        if (bad) {
            fprintf(stderr, "eshelby analyze: '%s': %s\n", name, err);
            analyze_response_free(&r);
            util_free(rs);
            util_free(names);
            util_free(json);
            util_free(more);
            return 2;
        }
        if (k) {
            strcat(names, " ");
            strcat(names, name);
        }
    }
    const double median = analyze_flag_outliers(rs, nr);
    analyze_result res;
    int rc = 2;
    if (moduli_path) {
        /* The pooled files' mean dipole, R and alpha* of the first. */
        const double D3[3] = {r.D[0], r.D[3], 0.5 * (r.D[1] + r.D[2])};
        double C[3][3];
        memcpy(C, pred.C, sizeof C);
        if (!isfinite(r.phi) || moduli_predict(C, D3, r.R, r.alpha, r.p0, r.phi, &pred)) {
            fprintf(stderr, "eshelby analyze: --moduli: %s\n",
                    isfinite(r.phi) ? "its C is not strongly elliptic" : "the response has no phi");
            goto done_resp;
        }
        pred.source = moduli_path;
        pp = &pred;
    }
    if (analyze_run(&r, &o, &res, err, sizeof err) != 0) {
        fprintf(stderr, "eshelby analyze: '%s': %s\n", in, err);
        goto done_resp;
    }
    /* Written beside, then renamed: a reader never sees half a summary. */
    char *tmp = util_alloc(strlen(json) + 5, 1);
    sprintf(tmp, "%s.tmp", json);
    FILE *f = fopen(tmp, "w");
    if (!f) {
        fprintf(stderr, "eshelby analyze: cannot write '%s': %s\n", tmp, strerror(errno));
    } else {
        analyze_write_json(f, &r, &res, names, rs, nr, pp);
        int bad = ferror(f);
        bad |= fclose(f) != 0;
        if (bad || rename(tmp, json) != 0) {
            fprintf(stderr, "eshelby analyze: writing '%s' failed\n", json);
            remove(tmp);
        } else {
            rc = res.fit_ok ? 0 : 1;
            if (!quiet)
                print_summary(names, json, &r, &res, rs, nr);
            if (!quiet && pp)
                printf("  predicted from %s: b2 %.4g b4 %.4g b6 %.4g, band angles %.3f %.3f %.3f "
                       "%.3f, mean %.3f\n", moduli_path, pp->b[1], pp->b[3], pp->b[5],
                       pp->bands.angle_deg[0], pp->bands.angle_deg[1], pp->bands.angle_deg[2],
                       pp->bands.angle_deg[3], pp->bands.mean_deg);
            for (int k = 0; k < nr; k++)
                if (rs[k].outlier)
                    fprintf(stderr,
                            "eshelby analyze: warning: '%s' scatters %.3g about its own fit, "
                            "more than %g times the median %.3g of the %d pooled files, and "
                            "weighs on the pooled result more than they do\n",
                            rs[k].file, rs[k].resid, ANALYZE_OUTLIER, median, nr);
            if (!res.fit_ok)
                fprintf(stderr,
                        "eshelby analyze: '%s': the band fit failed (too few filled bins)\n", in);
        }
    }
    util_free(tmp);
    analyze_result_free(&res);
done_resp:
    analyze_response_free(&r);
    util_free(rs);
    util_free(more);
    util_free(names);
    util_free(json);
    return rc;
}

static const char THEORY_USAGE[] =
    "usage: eshelby theory [--exx E --eyy E] [--lambda L --mu M [--eps E] [--dn DN] [--phi PHI]]\n"
    "                      [--moduli MODULI.json] [--table FILE.csv]\n"
    "The 2-D Eshelby far field (SPEC 8). f(theta) = -(exx + eyy) cos 2theta - (exx - eyy) cos "
    "4theta\n"
    "for the eigenstrain e* = diag(exx, eyy) (default 0.5, -0.5): theta_E and the extrema.\n"
    "With the Lame moduli: the harmonics of an orthorhombic matrix (lambda_xxxx = L + 2M - E,\n"
    "lambda_yyyy = L + 2M + E), for a dipole DN = D_dev / (pi R^2 alpha* p0) (default 1) and\n"
    "packing fraction PHI (default 1), and their band angles. --moduli prints the exact far\n"
    "field that the moduli measured by `eshelby moduli` predict for their state's dipole, beside\n"
    "SPEC 8's first order. --table writes theta_deg,f for theta = 0..360 step 1 (replacing FILE).\n";

int analyze_theory_main(int argc, char **argv)
{
    double exx = 0.5, eyy = -0.5, lambda = NAN, mu = NAN, eps = 0.0, dn = 1.0, phi = 1.0;
    int have_exx = 0, have_eyy = 0, problems = 0;
    const char *table = NULL;
    struct {
        const char *name;
        double *v;
        int *seen;
    } num[] = {{"--exx", &exx, &have_exx}, {"--eyy", &eyy, &have_eyy}, {"--lambda", &lambda, NULL},
               {"--mu", &mu, NULL},        {"--eps", &eps, NULL},      {"--dn", &dn, NULL},
               {"--phi", &phi, NULL}};
    int moduli = 0;
    const char *moduli_file = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        size_t k, nk = sizeof num / sizeof num[0];
        for (k = 0; k < nk; k++)
            if (!strcmp(a, num[k].name))
                break;
        if (!strcmp(a, "--moduli")) {
            if (i + 1 >= argc) {
                fputs("eshelby theory: --moduli needs a file name\n", stderr);
                problems++;
            } else {
                moduli_file = argv[++i];
            }
        } else if (k < nk) {
            if (i + 1 >= argc || parse_double(argv[i + 1], num[k].v)) {
                fprintf(stderr, "eshelby theory: %s needs a number\n", a);
                problems++;
            }
            if (num[k].seen)
                *num[k].seen = 1;
            else
                moduli = 1;
            i++;
        } else if (!strcmp(a, "--table")) {
            if (i + 1 >= argc) {
                fprintf(stderr, "eshelby theory: --table needs a file name\n");
                problems++;
            } else {
                table = argv[++i];
            }
        } else if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(THEORY_USAGE, stdout);
            return 0;
        } else {
            fprintf(stderr, "eshelby theory: unknown argument '%s'\n", a);
            problems++;
        }
    }
    if (have_exx != have_eyy) {
        fputs("eshelby theory: give both --exx and --eyy\n", stderr);
        problems++;
    }
    analyze_aniso an;
    if (moduli && analyze_theory_aniso(lambda, mu, eps, dn, phi, &an) != 0) {
        fputs(
            "eshelby theory: the harmonics need --lambda and --mu with mu > 0, lambda + 2 mu > 0, "
            "and phi > 0\n",
            stderr);
        problems++;
    }
    double mC[3][3], mD[3], mR, malpha, mphi;
    char err[512];
    if (!problems && moduli_file &&
        moduli_read(moduli_file, mC, mD, &mR, &malpha, &mphi, err, sizeof err)) {
        fprintf(stderr, "eshelby theory: --moduli: %s\n", err);
        problems++;
    }
    if (problems) {
        fputs(THEORY_USAGE, stderr);
        return 2;
    }
    /* f as a series: b_2 = -(exx + eyy), b_4 = -(exx - eyy). */
    double a[ANALYZE_KMAX] = {0}, b[ANALYZE_KMAX] = {0}, nb[ANALYZE_KMAX] = {0};
    b[1] = -(exx + eyy);
    b[3] = -(exx - eyy);
    nb[1] = -b[1];
    nb[3] = -b[3];
    analyze_bands mx, mn;
    analyze_band_angles(0.0, a, b, ANALYZE_KMAX, &mx);
    analyze_band_angles(0.0, a, nb, ANALYZE_KMAX, &mn);
    printf("eshelby theory: e* = (%g, %g), f(theta) = %g cos 2theta %+g cos 4theta\n", exx, eyy,
           b[1] + 0.0, b[3] + 0.0); /* + 0.0: no "-0" */
    printf("  theta_E %.4f deg (cos 2theta_E = (exx + eyy) / (4 (eyy - exx)))\n",
           analyze_theta_e(exx, eyy));
    printf("  maxima of f in [0, 90]: %.4f deg, f = %.6g\n", mx.theta_deg[0],
           analyze_theory_f(mx.theta_deg[0], exx, eyy));
    printf("  minima of f in [0, 90]: %.4f deg, f = %.6g; f(0) = %.6g, f(90) = %.6g\n",
           mn.theta_deg[0], analyze_theory_f(mn.theta_deg[0], exx, eyy),
           analyze_theory_f(0.0, exx, eyy), analyze_theory_f(90.0, exx, eyy));
    if (moduli) {
        double za[ANALYZE_KMAX] = {0}, ab[ANALYZE_KMAX] = {0};
        ab[1] = an.b2;
        ab[3] = an.b4;
        ab[5] = an.b6;
        analyze_bands ba;
        analyze_band_angles(0.0, za, ab, ANALYZE_KMAX, &ba);
        printf("anisotropic matrix: lambda %g, mu %g, eps %g; beta %.6g, eps' %.6g\n", lambda, mu,
               eps, an.beta, an.eps_p);
        printf("  SPEC 8 amplitudes per S sigma* / (pi r^2): cos4 %.6g, cos2 %.6g, cos6 %.6g\n",
               an.q4, an.q2, an.q6);
        printf("  expected fit (times dn / phi = %g / %g): b4 %.6g, b2 %.6g, b6 %.6g\n", dn, phi,
               an.b4, an.b2, an.b6);
        printf("  band angles of that series [deg]: %.4f %.4f %.4f %.4f, mean %.4f\n",
               ba.angle_deg[0], ba.angle_deg[1], ba.angle_deg[2], ba.angle_deg[3], ba.mean_deg);
    }
    if (moduli_file) {
        analyze_prediction pr;
        moduli_result mr;
        memcpy(mr.C, mC, sizeof mC);
        moduli_derive(&mr);
        if (moduli_predict(mC, mD, mR, malpha, 1.0, mphi, &pr)) {
            fprintf(stderr, "eshelby theory: --moduli: the C of '%s' is not strongly elliptic\n",
                    moduli_file);
            return 2;
        }
        const double dm = 0.5 * (mD[0] - mD[1]) / (ESH_PI * mR * mR * malpha);
        analyze_aniso fo;
        analyze_theory_aniso(mr.lambda, mr.mu, mr.eps, dm, mphi, &fo);
        printf("moduli of %s: C11 %.6g C22 %.6g C12 %.6g C66 %.6g C16 %.4g C26 %.4g [p0]\n",
               moduli_file, mC[0][0], mC[1][1], 0.5 * (mC[0][1] + mC[1][0]), mC[2][2],
               0.5 * (mC[0][2] + mC[2][0]), 0.5 * (mC[1][2] + mC[2][1]));
        printf("  isotropic part lambda %.6g, mu %.6g; eps %.6g, eps' %.6g, beta %.6g; dipole dn "
               "%.6g, phi %.6g\n", mr.lambda, mr.mu, mr.eps, mr.eps_p, mr.beta, dm, mphi);
        printf("  exact far field: b2 %.6g b4 %.6g b6 %.6g (c_k:", pr.b[1], pr.b[3], pr.b[5]);
        for (int k = 0; k < ANALYZE_KMAX; k++)
            printf(" %.4g", pr.c[k]);
        printf(")\n  band angles [deg]: %.4f %.4f %.4f %.4f, mean %.4f\n", pr.bands.angle_deg[0],
               pr.bands.angle_deg[1], pr.bands.angle_deg[2], pr.bands.angle_deg[3],
               pr.bands.mean_deg);
        printf("  SPEC 8 to first order in eps': b2 %.6g b4 %.6g b6 %.6g\n", fo.b2, fo.b4, fo.b6);
    }
    if (table) {
        FILE *f = fopen(table, "w");
        if (!f) {
            fprintf(stderr, "eshelby theory: cannot write '%s': %s\n", table, strerror(errno));
            return 2;
        }
        fputs("theta_deg,f\n", f);
        for (int t = 0; t <= 360; t++)
            fprintf(f, "%d,%.15g\n", t, analyze_theory_f(t, exx, eyy));
        if (fclose(f) != 0) {
            fprintf(stderr, "eshelby theory: writing '%s' failed\n", table);
            return 2;
        }
        printf("  wrote %s\n", table);
    }
    return 0;
}
