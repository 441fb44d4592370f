/* analyze.h: the angular analysis of an inclusion's response (SPEC 8) and the
 * 2-D Eshelby theory it is compared with (the paper's Eq. f_2D and appendix B).
 *
 * Conventions. Angles are in degrees, theta = atan2(y, x) in [0, 360) about the
 * inclusion centre. The analysed quantity of grain k is
 *   g_k = (dsigma_yy - dsigma_xx)_k r_k^2 / (R^2 alpha* p0),
 * with the per-grain Love stresses compression positive (SPEC 7), so g equals
 * the theory's tension-positive (dsigma_xx - dsigma_yy) r^2 / (S sigma* / pi):
 * positive on the diagonals, b_4 < 0 (SPEC 7, 9). Grains whose centre lies
 * inside V are left out of everything.
 *
 * A Fourier series of order kmax is stored as a0, a[k-1] (sin k theta) and
 * b[k-1] (cos k theta), k = 1..kmax:
 *   f(theta) = a0 + sum_k a_k sin k theta + b_k cos k theta. */
#ifndef ESH_ANALYZE_H
#define ESH_ANALYZE_H

#include <stdio.h>

#define ANALYZE_KMAX 8 /* harmonics of every fit (SPEC 8) */

/* ---- fits and band angles (pure) ----------------------------------------- */

/* Least-squares fit of the series of order kmax (1..ANALYZE_KMAX) to values
 * sampled at theta_deg[i], i < nbins; bins whose value is NaN are skipped
 * (empty bins). Householder QR in double. Returns 0, or -1 when fewer usable
 * bins than 2 kmax + 1 unknowns remain or the system is singular (then the
 * coefficients are NaN). */
int analyze_fit(const double *theta_deg, const double *value, int nbins, int kmax, double *a0,
                double *a, double *b);

/* The same with the model's basis given per row: basis[i * (2 kmax + 1) + c]
 * for the columns (1, sin theta, cos theta, sin 2theta, cos 2theta, ...).
 * analyze_fit passes the basis at the bin centres; the response analysis
 * passes each bin's basis averaged over the grains in it (analyze_opts). */
int analyze_fit_basis(const double *basis, const double *value, int nrows, int kmax, double *a0,
                      double *a, double *b);

/* Value of the series at theta_deg, and its derivative d f / d theta [per radian]. */
double analyze_series(double theta_deg, double a0, const double *a, const double *b, int kmax);
double analyze_series_slope(double theta_deg, const double *a, const double *b, int kmax);

typedef struct {
    double theta_deg[4]; /* the series' maximum in [0,90), [90,180), [180,270), [270,360) [deg] */
    double angle_deg[4]; /* to the horizontal: t1, 180 - t2, t3 - 180, 360 - t4 [deg] */
    double mean_deg;     /* mean of the four [deg] */
    double sem_deg;      /* standard error of the mean: sample std (n - 1) / sqrt(4) [deg] */
} analyze_bands;

/* The four band angles of a series: a 0.01-degree grid search per quadrant,
 * then the zero of the analytic derivative by bisection (to round-off). A
 * maximum on a quadrant's edge is reported at the edge. */
void analyze_band_angles(double a0, const double *a, const double *b, int kmax, analyze_bands *out);

/* ---- theory (pure) ------------------------------------------------------- */

/* f(theta) = -(exx + eyy) cos 2theta - (exx - eyy) cos 4theta (SPEC 8; eigenstrain
 * e*, tension positive, in any unit). */
double analyze_theory_f(double theta_deg, double exx, double eyy);

/* theta_E [deg] in [0, 90] from cos 2 theta_E = (exx + eyy) / (4 (eyy - exx)):
 * the maximum of f when exx > eyy; NaN when exx == eyy or |cos| > 1. */
double analyze_theta_e(double exx, double eyy);

/* Far-field harmonics of the deviator g in an orthorhombic matrix with
 * lambda_xxxx = lambda + 2mu - eps, lambda_yyyy = lambda + 2mu + eps (SPEC 8,
 * paper appendix B, first order in eps). */
typedef struct {
    double beta;       /* (lambda + mu) / (lambda + 2 mu) */
    double eps_p;      /* eps' = eps / (lambda + 2 mu) */
    double q4, q2, q6; /* SPEC's coefficients, relative to S sigma* / (pi r^2): cos 4theta
                          -2 beta, cos 2theta (3 beta/2 - 1) eps', cos 6theta (3 beta/2) eps' */
    double b4, b2, b6; /* the same times dn / phi: the fitted b_k to expect */
    double dn, phi;    /* D_dev / (pi R^2 alpha* p0); packing fraction */
} analyze_aniso;

/* Returns 0, or -1 (out left NaN) unless mu > 0, lambda + 2 mu > 0, phi > 0. */
int analyze_theory_aniso(double lambda, double mu, double eps, double dn, double phi,
                         analyze_aniso *out);

/* ---- a response file and its analysis ------------------------------------ */

typedef struct {
    /* /response attributes; NaN (counts: -1) where the file lacks them */
    double alpha;          /* alpha*, sigma* = alpha* p0 diag(1, -1) */
    double sigma_star[4];  /* xx, xy, yx, yy [p0] */
    double R;              /* inclusion radius [L0] */
    double centre[2];      /* [L0] */
    double r_mean;         /* mean grain radius [L0] */
    double M[4];           /* sum n n^T over C */
    double D[4];           /* force dipole sum sym(F* (x) (x_j - x_i)) [p0 L0^2] */
    double phi;            /* packing fraction */
    double eps_yy;         /* strain of the state, compression positive */
    double mu;             /* friction coefficient */
    double t_ramp, t_hold; /* [T0] */
    double p0;             /* confining pressure [p0] */
    int n_c;               /* contacts in C */
    int n_attr;            /* the attribute n (grains) */
    /* /response datasets, one row per grain */
    int n;
    double *x, *y;   /* position relative to the centre [L0] */
    double *radius;  /* [L0] */
    double *dstress; /* [n][3] sxx, syy, sxy of stress1 - stress0 [p0], compression positive */
    unsigned char *inside; /* 1: centre inside V */
} analyze_response;

/* Reads the /response group of an `eshelby inclusion` file. Returns 0, or -1
 * with a message in err (missing file, not HDF5, missing or misshapen data). */
int analyze_read(const char *path, analyze_response *r, char *err, int errlen);
void analyze_response_free(analyze_response *r);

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
    /* band fit (SPEC 8) */
    int n_fit;  /* grains in the band fit */
    int fit_ok; /* 0: too few filled bins, everything below NaN */
    double a0, a[ANALYZE_KMAX], b[ANALYZE_KMAX];
    double c[ANALYZE_KMAX]; /* c_k = sqrt(a_k^2 + b_k^2) */
    analyze_bands bands;
    double b4;           /* b_4: per alpha* p0 (the paper's normalisation) */
    double d_dev;        /* (D_xx - D_yy) / 2 [p0 L0^2] */
    double b4_over_d;    /* b_4 pi R^2 alpha* p0 / D_dev: per unit of physical dipole */
    double *fit_centres; /* [bins] bin centres [deg] */
    double *fit_values;  /* [bins] bin means of g, NaN when empty */
    int *fit_counts;     /* [bins] */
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

/* The whole SPEC 8 analysis. Returns 0, or -1 with a message for options
 * that make no classes or bins (the band fit failing is fit_ok = 0, not an
 * error). */
int analyze_run(const analyze_response *r, const analyze_opts *o, analyze_result *res, char *err,
                int errlen);
void analyze_result_free(analyze_result *res);

/* One of several pooled responses, analysed on its own. */
typedef struct {
    const char *file;
    int n_fit;          /* its grains in the band fit */
    double b4, mean_deg; /* its own b_4 and mean band angle [deg] */
    double resid;       /* its own fit_resid */
    int outlier;        /* resid above ANALYZE_OUTLIER times the median of the pooled files' */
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
    analyze_bands bands;                         /* of the 8-harmonic series */
} analyze_prediction;

/* The prediction's fields a, b, harmonics, b2, b4, b6, band_angles_deg and
 * band_angle_mean_deg, each as ",\n" INDENT "key": value, into an open object. */
void analyze_write_prediction(FILE *f, const analyze_prediction *p, const char *indent);

/* The summary as JSON (fields: README, "Analysing an inclusion's response"); NaN is
 * written null. rs, nr: the pooled files analysed one by one (nr = 0 for one file).
 * pred: a `prediction` block from moduli, or NULL. */
void analyze_write_json(FILE *f, const analyze_response *r, const analyze_result *res,
                        const char *input, const analyze_realisation *rs, int nr,
                        const analyze_prediction *pred);

/* eshelby analyze RESPONSE.h5 [-o SUMMARY.json] [--force] [options]: 0, 1 when
 * the band fit failed (the JSON is written), 2 on bad usage or input. */
int analyze_main(int argc, char **argv);

/* eshelby theory [--exx E --eyy E] [--lambda L --mu M --eps E --dn DN --phi PHI]
 * [--table FILE.csv]: 0, or 2 on bad usage. */
int analyze_theory_main(int argc, char **argv);

#endif
