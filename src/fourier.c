/* fourier.c: the least-squares fit of a Fourier series and its band angles
 * (fourier.h). */
#include "fourier.h"

#include <math.h>
#include <string.h>

#include "params.h"
#include "util.h"

#define DEG (ESH_PI / 180.0) /* radians per degree */

enum { NCOL_MAX = 2 * FOURIER_KMAX + 1 }; /* unknowns of the largest fit */

/* ---- least squares ------------------------------------------------------- */

void fourier_basis(double theta_deg, int kmax, double *row)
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

int fourier_fit_basis(const double *basis, const double *value, int nrows, int kmax, double *a0,
                      double *a, double *b)
{
    int p = 2 * kmax + 1, m = 0, rc = -1;
    double c[NCOL_MAX];
    for (int j = 0; j < NCOL_MAX; j++)
        c[j] = NAN;
    if (kmax >= 1 && kmax <= FOURIER_KMAX && nrows > 0) {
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
    for (int k = 1; k <= kmax && k <= FOURIER_KMAX; k++) {
        a[k - 1] = c[2 * k - 1];
        b[k - 1] = c[2 * k];
    }
    return rc;
}

int fourier_fit(const double *theta_deg, const double *value, int nbins, int kmax, double *a0,
                double *a, double *b)
{
    if (kmax < 1 || kmax > FOURIER_KMAX || nbins < 1)
        return fourier_fit_basis(NULL, value, 0, kmax, a0, a, b);
    int p = 2 * kmax + 1;
    double *basis = util_alloc((size_t)nbins * (size_t)p, sizeof(double));
    for (int i = 0; i < nbins; i++)
        fourier_basis(theta_deg[i], kmax, basis + (size_t)i * p);
    int rc = fourier_fit_basis(basis, value, nbins, kmax, a0, a, b);
    util_free(basis);
    return rc;
}

double fourier_series(double theta_deg, double a0, const double *a, const double *b, int kmax)
{
    double f = a0, t = theta_deg * DEG;
    for (int k = 1; k <= kmax; k++)
        f += a[k - 1] * sin(k * t) + b[k - 1] * cos(k * t);
    return f;
}

double fourier_series_slope(double theta_deg, const double *a, const double *b, int kmax)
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
enum { GRID_NPT = 9000 }; /* grid points per quadrant */
#define GRID_STEP 0.01      /* grid [deg] */

/* The series at grid point i of the quadrant from lo: from the tabulated
 * basis when there is one (the same products in the same order as
 * fourier_series, so the same value to the bit), else computed. */
static double grid_value(const fourier_grid *g, int q, int i, double lo, double a0,
                         const double *a, const double *b, int kmax)
{
    if (!g)
        return fourier_series(lo + GRID_STEP * i, a0, a, b, kmax);
    const double *row = g->basis + ((size_t)q * GRID_NPT + (size_t)i) * (size_t)(2 * kmax);
    double f = a0;
    for (int k = 1; k <= kmax; k++)
        f += a[k - 1] * row[2 * k - 2] + b[k - 1] * row[2 * k - 1];
    return f;
}

static double quadrant_max(const fourier_grid *g, int q, double a0, const double *a,
                           const double *b, int kmax)
{
    const double lo = 90.0 * q;
    const double step = GRID_STEP;
    const int npt = GRID_NPT;
    int ib = 0;
    double best = -INFINITY;
    for (int i = 0; i < npt; i++) {
        double v = grid_value(g, q, i, lo, a0, a, b, kmax);
        if (v > best) {
            best = v;
            ib = i;
        }
    }
    double l = fmax(lo, lo + step * (ib - 1)), h = fmin(lo + 90.0, lo + step * (ib + 1));
    if (fourier_series_slope(l, a, b, kmax) >= 0.0 && fourier_series_slope(h, a, b, kmax) <= 0.0) {
        for (int it = 0; it < 200; it++) {
            double mid = 0.5 * (l + h);
            if (mid <= l || mid >= h)
                break;
            if (fourier_series_slope(mid, a, b, kmax) > 0.0)
                l = mid;
            else
                h = mid;
        }
        return 0.5 * (l + h);
    }
    /* No interior stationary point: the maximum is on the quadrant's edge. */
    double t = lo + step * ib, vt = best;
    if (fourier_series(l, a0, a, b, kmax) > vt) {
        t = l;
        vt = fourier_series(l, a0, a, b, kmax);
    }
    if (fourier_series(h, a0, a, b, kmax) > vt)
        t = h;
    return t;
}

void fourier_grid_init(fourier_grid *g, int kmax)
{
    g->kmax = kmax;
    g->basis = util_alloc((size_t)4 * GRID_NPT * (size_t)(2 * kmax), sizeof(double));
    for (int q = 0; q < 4; q++)
        for (int i = 0; i < GRID_NPT; i++) {
            double t = (90.0 * q + GRID_STEP * i) * DEG;
            double *row = g->basis + ((size_t)q * GRID_NPT + (size_t)i) * (size_t)(2 * kmax);
            for (int k = 1; k <= kmax; k++) {
                row[2 * k - 2] = sin(k * t);
                row[2 * k - 1] = cos(k * t);
            }
        }
}

void fourier_grid_free(fourier_grid *g)
{
    util_free(g->basis);
    g->basis = NULL;
}

static void band_angles(const fourier_grid *g, double a0, const double *a, const double *b,
                        int kmax, fourier_bands *out)
{
    for (int q = 0; q < 4; q++)
        out->theta_deg[q] = quadrant_max(g, q, a0, a, b, kmax);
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

void fourier_band_angles(double a0, const double *a, const double *b, int kmax,
                         fourier_bands *out)
{
    band_angles(NULL, a0, a, b, kmax, out);
}

void fourier_band_angles_grid(const fourier_grid *g, double a0, const double *a, const double *b,
                              fourier_bands *out)
{
    band_angles(g, a0, a, b, g->kmax, out);
}
