/* analyze_read.c: reading a response file for the analysis, and pooling
 * several (analyze_read.h). */
#include "analyze_read.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <hdf5.h>

#include "h5in.h"
#include "h5io.h"
#include "util.h"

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
    h5io_quiet q = h5io_quiet_begin(); /* our messages, not the library's stack */
    hid_t file = h5io_open_read(path);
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
    h5io_quiet_end(q);
    if (rc)
        analyze_response_free(r);
    return rc;
}

int analyze_response_pool(analyze_response *a, int na, const analyze_response *b, char *err,
                          int errlen)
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

void analyze_response_free(analyze_response *r)
{
    util_free(r->x);
    util_free(r->y);
    util_free(r->radius);
    util_free(r->dstress);
    util_free(r->inside);
    memset(r, 0, sizeof *r);
}
