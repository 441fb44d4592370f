/* analyze.h: the angular analysis of an inclusion's response (PHYSICS 8): the
 * band fit and its harmonics, the radial collapse, and the flagging of
 * outliers among pooled files. Its pieces: the series and band angles in
 * fourier.h, reading and pooling response files in analyze_read.h, the JSON
 * summary in analyze_json.h, the command in analyze_cmd.h; the theory it is
 * compared with in theory.h.
 *
 * Conventions. Angles are in degrees, theta = atan2(y, x) in [0, 360) about the
 * inclusion centre. The analysed quantity of grain k is
 *   g_k = (dsigma_yy - dsigma_xx)_k r_k^2 / (R^2 alpha* p0),
 * with the per-grain Love stresses compression positive (PHYSICS 7), so g equals
 * the theory's tension-positive (dsigma_xx - dsigma_yy) r^2 / (S sigma* / pi):
 * positive on the diagonals, b_4 < 0 (PHYSICS 7, 9). Grains whose centre lies
 * inside V are left out of everything. Series are stored as in fourier.h. */
#ifndef ESH_ANALYZE_H
#define ESH_ANALYZE_H

#include "analyze_read.h"
#include "fourier.h"

#define ANALYZE_KMAX 8 /* harmonics of every fit (PHYSICS 8), at most FOURIER_KMAX */
#define ANALYZE_NCOL (2 * ANALYZE_KMAX + 1) /* columns of a fit's basis */

typedef struct {
    double rmin, rmax;    /* band fit annulus [L0]; default 0.1, 0.3 */
    int bins;             /* band fit angular bins; default 72 */
    double class_from;    /* collapse: radial classes [L0]; default 0.05 */
    double class_to;      /*   default 0.45 */
    double class_width;   /*   default 0.05 */
    int class_bins;       /*   angular bins; default 36 */
    double collapse_rmax; /* classes with upper edge <= this enter the spread [L0]; default 0.35 */
    int at_centres;       /* 0 (default): each bin's basis averaged over its grains, which
                             removes the bias of binning (cos k theta sampled over a bin of
                             width w is damped by sinc(k w / 2)); 1: the basis at the bin
                             centres, the paper's literal recipe */
} analyze_opts;

analyze_opts analyze_opts_default(void);

typedef struct {
    analyze_opts o;
    /* band fit (PHYSICS 8) */
    int n_fit;  /* grains in the band fit */
    int fit_ok; /* 0: too few filled bins, everything below NaN */
    double a0, a[ANALYZE_KMAX], b[ANALYZE_KMAX];
    double c[ANALYZE_KMAX]; /* c_k = sqrt(a_k^2 + b_k^2) */
    fourier_bands bands;
    double b4;           /* b_4: per alpha* p0 (the paper's normalisation) */
    double d_dev;        /* (D_xx - D_yy) / 2 [p0 L0^2] */
    double b4_over_d;    /* b_4 pi R^2 alpha* p0 / D_dev: per unit of physical dipole */
    double *fit_centres; /* [bins] bin centres [deg] */
    double *fit_values;  /* [bins] bin means of g, NaN when empty */
    int *fit_counts;     /* [bins] */
    double *fit_sum;     /* [bins] sum of g over each bin's grains */
    double *fit_basis_sum; /* [bins][ANALYZE_NCOL] sum of their basis rows (fourier_basis):
                              with fit_sum and fit_counts, what realisations add up to pooled */
    double fit_resid;    /* RMS over the filled bins of (bin mean - fitted series): the scatter
                            the fit leaves, in the units of g (NaN when the fit failed) */
    /* collapse */
    int nclass;
    double *class_edges;  /* [nclass + 1] [L0] */
    double *bin_centres;  /* [class_bins] [deg] */
    double *profiles;     /* [nclass][class_bins] bin means of g, NaN when empty */
    int *counts;          /* [nclass][class_bins] */
    double *b4_class;     /* [nclass] b_4 of each class's own fit (NaN: too few bins) */
    double *spread_class; /* [nclass] RMS(profile - mean profile) / RMS(mean profile)
                             over the classes in the spread; NaN for the others */
    int n_spread;         /* classes in the spread */
    double spread_max;
} analyze_result;

/* The whole PHYSICS 8 analysis. Returns 0, or -1 with a message for options
 * that make no classes or bins (the band fit failing is fit_ok = 0, not an
 * error). */
int analyze_run(const analyze_response *r, const analyze_opts *o, analyze_result *res, char *err,
                int errlen);
void analyze_result_free(analyze_result *res);

/* The band fit of binned grains, as analyze_run makes it: over nb bins of
 * cnt[k] grains with sum[k] the sum of their g and basis[k] the sum of their
 * basis rows (ANALYZE_NCOL each; divided in place into the bin's mean row, or
 * replaced by the row at the bin centre with at_centres), the bin means into
 * values (NaN when empty), the centres [deg], the series of order ANALYZE_KMAX
 * into a0, a, b, and the RMS of (bin mean - series) over the filled bins into
 * resid. Returns 1 when the fit succeeded, else 0 (coefficients and resid
 * NaN). Sums of several responses' bins give their pooled fit. */
int analyze_fit_sums(const double *sum, const int *cnt, double *basis, int nb, int at_centres,
                     double *values, double *centres, double *a0, double *a, double *b,
                     double *resid);

/* One of several pooled responses, analysed on its own. */
typedef struct {
    const char *file;
    int n_fit;          /* its grains in the band fit */
    double b4, mean_deg; /* its own b_4 and mean band angle [deg] */
    double resid;       /* its own fit_resid */
    int outlier;        /* resid above ANALYZE_OUTLIER times the median of the pooled files' */
    const double *fit_values; /* [bins] its own bin means of g (analyze_result.fit_values) */
} analyze_realisation;

/* A pooled file is flagged when its own fit leaves more than this many times
 * the median scatter of the pooled files (three files or more). */
#define ANALYZE_OUTLIER 3.0

/* Flags the outliers among n realisations and returns the median of their
 * resid; with fewer than three finite ones, flags none and returns NaN. */
double analyze_flag_outliers(analyze_realisation *rs, int n);

/* A far field predicted from moduli (moduli.h): the series of g and its bands. */
typedef struct {
    const char *source;                          /* the moduli file, or NULL */
    double C[3][3];                              /* the Voigt stiffness used [p0] */
    double a0, a[ANALYZE_KMAX], b[ANALYZE_KMAX]; /* harmonics of g */
    double c[ANALYZE_KMAX];                      /* c_k = sqrt(a_k^2 + b_k^2) */
    fourier_bands bands;                         /* of the 8-harmonic series */
} analyze_prediction;

#endif
