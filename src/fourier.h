/* fourier.h: Fourier series in the polar angle, their least-squares fit and
 * their band angles (PHYSICS 8): for the analysis of a response (analyze.h), the
 * theory it is compared with (theory.h) and the far field moduli predict
 * (moduli.h). Pure functions.
 *
 * Angles are in degrees. A series of order kmax (1..FOURIER_KMAX) is stored as
 * a0, a[k-1] (sin k theta) and b[k-1] (cos k theta), k = 1..kmax:
 *   f(theta) = a0 + sum_k a_k sin k theta + b_k cos k theta. */
#ifndef ESH_FOURIER_H
#define ESH_FOURIER_H

#define FOURIER_KMAX 8 /* the largest order a fit takes (its work arrays are fixed) */

/* The series' basis at theta_deg, the 2 kmax + 1 columns
 * (1, sin theta, cos theta, sin 2theta, cos 2theta, ..., sin k theta, cos k theta). */
void fourier_basis(double theta_deg, int kmax, double *row);

/* Least-squares fit of the series of order kmax (1..FOURIER_KMAX) to values
 * sampled at theta_deg[i], i < nbins; bins whose value is NaN are skipped
 * (empty bins). Householder QR in double. Returns 0, or -1 when fewer usable
 * bins than 2 kmax + 1 unknowns remain or the system is singular (then the
 * coefficients are NaN). */
int fourier_fit(const double *theta_deg, const double *value, int nbins, int kmax, double *a0,
                double *a, double *b);

/* The same with the model's basis given per row: basis[i * (2 kmax + 1) + c]
 * for the columns of fourier_basis. fourier_fit passes the basis at the bin
 * centres; the response analysis passes each bin's basis averaged over the
 * grains in it (analyze_opts). */
int fourier_fit_basis(const double *basis, const double *value, int nrows, int kmax, double *a0,
                      double *a, double *b);

/* Value of the series at theta_deg, and its derivative d f / d theta [per radian]. */
double fourier_series(double theta_deg, double a0, const double *a, const double *b, int kmax);
double fourier_series_slope(double theta_deg, const double *a, const double *b, int kmax);

typedef struct {
    double theta_deg[4]; /* the series' maximum in [0,90), [90,180), [180,270), [270,360) [deg] */
    double angle_deg[4]; /* to the horizontal: t1, 180 - t2, t3 - 180, 360 - t4 [deg] */
    double mean_deg;     /* mean of the four [deg] */
    double sem_deg;      /* standard error of the mean: sample std (n - 1) / sqrt(4) [deg] */
} fourier_bands;

/* The four band angles of a series: a 0.01-degree grid search per quadrant,
 * then the zero of the analytic derivative by bisection (to round-off). A
 * maximum on a quadrant's edge is reported at the edge. */
void fourier_band_angles(double a0, const double *a, const double *b, int kmax,
                         fourier_bands *out);

/* The search grid's basis tabulated once, for the band angles of many
 * series of one order (a bootstrap's): 4 x 9000 points x 2 kmax values. */
typedef struct {
    int kmax;
    double *basis;
} fourier_grid;

void fourier_grid_init(fourier_grid *g, int kmax);
void fourier_grid_free(fourier_grid *g);

/* fourier_band_angles on the tabulated grid: the same result to the bit
 * (the grid holds the very sines and cosines fourier_series computes). */
void fourier_band_angles_grid(const fourier_grid *g, double a0, const double *a, const double *b,
                              fourier_bands *out);

#endif
