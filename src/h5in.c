#include "h5in.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "h5put.h"
#include "util.h"

/* Reads rows [at, at+1) of a dataset of rank 1 to 3 into buf. */
static int read_row(hid_t file, const char *path, long at, hid_t mt, void *buf, hsize_t *dims_out)
{
    hid_t d = H5Dopen2(file, path, H5P_DEFAULT);
    if (d < 0)
        return -1;
    hid_t fs = H5Dget_space(d);
    int rank = H5Sget_simple_extent_ndims(fs);
    hsize_t dims[3] = {0, 1, 1}, start[3] = {0, 0, 0}, count[3];
    H5Sget_simple_extent_dims(fs, dims, NULL);
    int rc = -1;
    if (rank >= 1 && rank <= 3 && at >= 0 && (hsize_t)at < dims[0]) {
        for (int k = 0; k < rank; k++)
            count[k] = dims[k];
        start[0] = (hsize_t)at;
        count[0] = 1;
        H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
        hid_t ms = H5Screate_simple(rank, count, NULL);
        rc = H5Dread(d, mt, ms, fs, H5P_DEFAULT, buf) < 0 ? -1 : 0;
        H5Sclose(ms);
    }
    if (dims_out)
        memcpy(dims_out, dims, sizeof dims);
    H5Sclose(fs);
    H5Dclose(d);
    return rc;
}

static long dim0(hid_t file, const char *path, hsize_t *dims)
{
    hid_t d = H5Dopen2(file, path, H5P_DEFAULT);
    if (d < 0)
        return -1;
    hid_t fs = H5Dget_space(d);
    hsize_t dd[3] = {0, 0, 0};
    H5Sget_simple_extent_dims(fs, dd, NULL);
    H5Sclose(fs);
    H5Dclose(d);
    if (dims)
        memcpy(dims, dd, sizeof dd);
    return (long)dd[0];
}

char *h5in_attr_text(hid_t obj, const char *name)
{
    if (H5Aexists(obj, name) <= 0)
        return NULL;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    char *out = NULL;
    if (H5Tis_variable_str(t) > 0) {
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, H5T_VARIABLE);
        H5Tset_cset(mt, H5Tget_cset(t)); /* conversion between character sets fails */
        char *s = NULL;
        if (H5Aread(a, mt, &s) >= 0 && s) {
            out = util_alloc(strlen(s) + 1, 1);
            strcpy(out, s);
            H5free_memory(s);
        }
        H5Tclose(mt);
    } else {
        size_t len = H5Tget_size(t);
        out = util_alloc(len + 1, 1);
        memset(out, 0, len + 1);
        if (H5Aread(a, t, out) < 0) {
            util_free(out);
            out = NULL;
        }
    }
    H5Tclose(t);
    H5Aclose(a);
    return out;
}

hid_t h5in_open(const char *path)
{
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) /* left by a killed writer: SWMR reading still works */
        file = H5Fopen(path, H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT);
    return file;
}

int h5in_read(const char *path, long frame, h5in_state *st, char *err, int errlen)
{
    memset(st, 0, sizeof *st);
    h5_quiet q = h5_quiet_begin();
    hid_t file = h5in_open(path);
    int rc = -1;
    if (file < 0) {
        snprintf(err, (size_t)errlen, "'%s' cannot be opened as an HDF5 file", path);
        goto out;
    }
    hsize_t dims[3];
    long nr = dim0(file, "/grains/radius", NULL);
    long nf = dim0(file, "/particles/grains/position/value", dims);
    if (nr < 1 || nf < 0 || (long)dims[1] != nr) {
        snprintf(err, (size_t)errlen, "'%s' is not an eshelby output (no grains or positions)", path);
        goto out;
    }
    if (nf == 0) {
        snprintf(err, (size_t)errlen, "'%s' holds no snapshot", path);
        goto out;
    }
    long f = frame < 0 ? nf - 1 : frame;
    if (f >= nf) {
        snprintf(err, (size_t)errlen, "'%s' has %ld snapshots; frame %ld asked", path, nf, frame);
        goto out;
    }
    int n = (int)nr;
    st->n = n;
    st->frames = nf;
    st->radius = util_alloc((size_t)n, sizeof(double));
    st->pos = util_alloc(2 * (size_t)n, sizeof(double));
    st->vel = util_alloc(2 * (size_t)n, sizeof(double));
    st->omega = util_alloc((size_t)n, sizeof(double));
    hid_t d = H5Dopen2(file, "/grains/radius", H5P_DEFAULT);
    int bad = d < 0 || H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, st->radius) < 0;
    if (d >= 0)
        H5Dclose(d);
    bad = bad || read_row(file, "/particles/grains/position/value", f, H5T_NATIVE_DOUBLE, st->pos, NULL);
    bad = bad || read_row(file, "/particles/grains/velocity/value", f, H5T_NATIVE_DOUBLE, st->vel, NULL);
    bad = bad || read_row(file, "/grains/omega/value", f, H5T_NATIVE_DOUBLE, st->omega, NULL);
    bad = bad || read_row(file, "/particles/grains/box/walls/value", f, H5T_NATIVE_DOUBLE, st->walls, NULL);
    bad = bad || read_row(file, "/particles/grains/position/step", f, H5T_NATIVE_LONG, &st->step, NULL);
    bad = bad || read_row(file, "/particles/grains/position/time", f, H5T_NATIVE_DOUBLE, &st->time, NULL);
    /* Stresses are optional: a reader of positions needs no more than h5out.h's core. */
    if (!bad && H5Lexists(file, "/grains", H5P_DEFAULT) > 0 &&
        H5Lexists(file, "/grains/stress", H5P_DEFAULT) > 0 &&
        H5Lexists(file, "/grains/stress/value", H5P_DEFAULT) > 0) {
        st->stress = util_alloc(3 * (size_t)n, sizeof(double));
        bad = read_row(file, "/grains/stress/value", f, H5T_NATIVE_DOUBLE, st->stress, NULL);
    }
    if (bad) {
        snprintf(err, (size_t)errlen, "'%s': frame %ld cannot be read", path, f);
        goto out;
    }
    hid_t pg = H5Gopen2(file, "/parameters", H5P_DEFAULT);
    if (pg >= 0) {
        st->config = h5in_attr_text(pg, "config");
        H5Gclose(pg);
    }
    rc = 0;
out:
    if (file >= 0)
        H5Fclose(file);
    h5_quiet_end(q);
    if (rc)
        h5in_free(st);
    return rc;
}

void h5in_to_grains(const h5in_state *st, grains *g)
{
    for (int k = 0; k < st->n; k++) {
        g->r[k] = st->radius[k];
        g->x[k] = st->pos[2 * k];
        g->y[k] = st->pos[2 * k + 1];
        g->vx[k] = st->vel[2 * k];
        g->vy[k] = st->vel[2 * k + 1];
        g->w[k] = st->omega[k];
    }
    grains_set_mass(g);
}

void h5in_free(h5in_state *st)
{
    util_free(st->radius);
    util_free(st->pos);
    util_free(st->vel);
    util_free(st->omega);
    util_free(st->stress);
    util_free(st->config);
    memset(st, 0, sizeof *st);
}

void *h5in_read_range(const char *path, const char *dset, int type, long start, long count,
                      long *got, char *err, int errlen)
{
    h5_quiet q = h5_quiet_begin();
    void *buf = NULL;
    *got = 0;
    hid_t file = h5in_open(path), d = -1, fs = -1, ms = -1;
    if (file < 0) {
        snprintf(err, (size_t)errlen, "'%s' cannot be opened as an HDF5 file", path);
        goto out;
    }
    d = H5Dopen2(file, dset, H5P_DEFAULT);
    if (d < 0) {
        snprintf(err, (size_t)errlen, "'%s' has no dataset %s", path, dset);
        goto out;
    }
    fs = H5Dget_space(d);
    hsize_t dims[1] = {0};
    if (H5Sget_simple_extent_ndims(fs) != 1) {
        snprintf(err, (size_t)errlen, "'%s': %s is not one-dimensional", path, dset);
        goto out;
    }
    H5Sget_simple_extent_dims(fs, dims, NULL);
    long len = (long)dims[0];
    if (count < 0)
        count = len - start;
    if (start < 0 || count < 0 || start + count > len) {
        snprintf(err, (size_t)errlen, "'%s': %s has %ld elements; [%ld, %ld) asked", path, dset,
                 len, start, start + count);
        goto out;
    }
    hid_t mt = type == H5IN_INT ? H5T_NATIVE_INT : type == H5IN_LONG ? H5T_NATIVE_LONG
                                                                       : H5T_NATIVE_DOUBLE;
    size_t sz = type == H5IN_INT ? sizeof(int) : type == H5IN_LONG ? sizeof(long) : sizeof(double);
    buf = util_alloc((size_t)count + 1, sz);
    if (count > 0) {
        hsize_t st[1] = {(hsize_t)start}, ct[1] = {(hsize_t)count};
        H5Sselect_hyperslab(fs, H5S_SELECT_SET, st, NULL, ct, NULL);
        ms = H5Screate_simple(1, ct, NULL);
        if (H5Dread(d, mt, ms, fs, H5P_DEFAULT, buf) < 0) {
            snprintf(err, (size_t)errlen, "'%s': %s cannot be read", path, dset);
            util_free(buf);
            buf = NULL;
            goto out;
        }
    }
    *got = count;
out:
    if (ms >= 0)
        H5Sclose(ms);
    if (fs >= 0)
        H5Sclose(fs);
    if (d >= 0)
        H5Dclose(d);
    if (file >= 0)
        H5Fclose(file);
    h5_quiet_end(q);
    return buf;
}
