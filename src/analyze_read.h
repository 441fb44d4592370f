/* analyze_read.h: a response file (layout in response.h) as the analysis
 * reads it: the /response attributes and, per grain, the position about the
 * centre, the radius, the stress change and whether it lies inside V; and
 * several such files pooled into one. */
#ifndef ESH_ANALYZE_READ_H
#define ESH_ANALYZE_READ_H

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

/* Appends the grains of b to a, the na files pooled in it so far, rescaled so
 * that a's R and alpha* normalise them as b's own would; D and n_C become
 * averages over the pooled files. Returns 0, or -1 with a message unless
 * alpha* != 0 and R > 0 in both. */
int analyze_response_pool(analyze_response *a, int na, const analyze_response *b, char *err,
                          int errlen);

void analyze_response_free(analyze_response *r);

#endif
