/* h5io.c: the HDF5 primitives (h5io.h). */
#include "h5io.h"

#include <stdio.h>
#include <string.h>

#include "util.h"

hid_t h5io_mem_type(h5io_type t)
{
    switch (t) {
    case H5IO_INT: return H5T_NATIVE_INT;
    case H5IO_LONG: return H5T_NATIVE_LONG;
    case H5IO_ULLONG: return H5T_NATIVE_ULLONG;
    case H5IO_UCHAR: return H5T_NATIVE_UCHAR;
    default: return H5T_NATIVE_DOUBLE;
    }
}

size_t h5io_size(h5io_type t)
{
    switch (t) {
    case H5IO_INT: return sizeof(int);
    case H5IO_LONG: return sizeof(long);
    case H5IO_ULLONG: return sizeof(unsigned long long);
    case H5IO_UCHAR: return 1;
    case H5IO_TEXT: return sizeof(char *);
    default: return sizeof(double);
    }
}

/* The file type of t (h5io.h). */
static hid_t file_type(h5io_type t)
{
    switch (t) {
    case H5IO_INT: return H5T_STD_I32LE;
    case H5IO_LONG: return H5T_STD_I64LE;
    case H5IO_ULLONG: return H5T_STD_U64LE;
    case H5IO_UCHAR: return H5T_STD_U8LE;
    default: return H5T_IEEE_F64LE;
    }
}

/* ---- quiet mode ---------------------------------------------------------- */

h5io_quiet h5io_quiet_begin(void)
{
    h5io_quiet q;
    H5Eget_auto2(H5E_DEFAULT, &q.func, &q.data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    return q;
}

void h5io_quiet_end(h5io_quiet q)
{
    H5Eset_auto2(H5E_DEFAULT, q.func, q.data);
}

static herr_t walk_innermost(unsigned k, const H5E_error2_t *e, void *data)
{
    if (k == 0 && e->desc)
        snprintf(data, 256, "%s", e->desc);
    return 0;
}

void h5io_reason(char buf[256])
{
    buf[0] = '\0';
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walk_innermost, buf);
    if (!buf[0])
        snprintf(buf, 256, "HDF5 gave no reason");
}

/* ---- writing --------------------------------------------------------------- */

void h5io_attr(hid_t obj, const char *name, h5io_type t, int rank, const hsize_t *dims,
               const void *v, int *bad)
{
    hid_t sp = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    hid_t a = sp < 0 ? -1 : H5Acreate2(obj, name, file_type(t), sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, h5io_mem_type(t), v) < 0)
        *bad = 1;
    if (a >= 0)
        H5Aclose(a);
    if (sp >= 0)
        H5Sclose(sp);
}

void h5io_attr_double(hid_t obj, const char *name, double v, int *bad)
{
    h5io_attr(obj, name, H5IO_DOUBLE, 0, NULL, &v, bad);
}

void h5io_attr_sym(hid_t obj, const char *name, const double m[3], int *bad)
{
    hsize_t dims[2] = {2, 2};
    double v[4] = {m[0], m[2], m[2], m[1]};
    h5io_attr(obj, name, H5IO_DOUBLE, 2, dims, v, bad);
}

/* Texts of rank 0 (scalar) or [n]. */
static void attr_texts(hid_t obj, const char *name, int rank, int n, const char *const *s, int *bad)
{
    hsize_t dim = (hsize_t)n;
    hid_t t = H5Tcopy(H5T_C_S1);
    if (t >= 0 && (H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_UTF8) < 0)) {
        H5Tclose(t);
        t = -1;
    }
    hid_t sp = rank ? H5Screate_simple(1, &dim, NULL) : H5Screate(H5S_SCALAR);
    hid_t a = (t < 0 || sp < 0) ? -1 : H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, t, s) < 0)
        *bad = 1;
    if (a >= 0)
        H5Aclose(a);
    if (sp >= 0)
        H5Sclose(sp);
    if (t >= 0)
        H5Tclose(t);
}

void h5io_attr_text(hid_t obj, const char *name, const char *s, int *bad)
{
    const char *v = s ? s : "";
    attr_texts(obj, name, 0, 1, &v, bad);
}

void h5io_attr_texts(hid_t obj, const char *name, int n, const char *const *s, int *bad)
{
    attr_texts(obj, name, 1, n, s, bad);
}

/* A link creation list that makes missing parent groups; negative on failure. */
static hid_t parents_made(void)
{
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    if (lcpl >= 0 && H5Pset_create_intermediate_group(lcpl, 1) < 0) {
        H5Pclose(lcpl);
        return -1;
    }
    return lcpl;
}

hid_t h5io_group_create(hid_t file, const char *path, int *bad)
{
    hid_t lcpl = parents_made();
    hid_t g = lcpl < 0 ? -1 : H5Gcreate2(file, path, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (lcpl >= 0)
        H5Pclose(lcpl);
    if (g < 0)
        *bad = 1;
    return g;
}

hid_t h5io_group_open(hid_t file, const char *path, int *bad)
{
    hid_t g = H5Gopen2(file, path, H5P_DEFAULT);
    if (g < 0)
        *bad = 1;
    return g;
}

void h5io_group_close(hid_t g)
{
    if (g >= 0)
        H5Gclose(g);
}

hid_t h5io_dset_create(hid_t file, const char *path, h5io_type t, int rank, const hsize_t *dims,
                       const hsize_t *chunk, int level, const char *unit, int *bad)
{
    hsize_t maxdims[3];
    for (int k = 0; k < rank; k++)
        maxdims[k] = dims[k];
    if (chunk)
        maxdims[0] = H5S_UNLIMITED;
    hid_t sp = H5Screate_simple(rank, dims, maxdims);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    hid_t lcpl = parents_made();
    hid_t d = -1;
    if (sp < 0 || dcpl < 0 || lcpl < 0)
        goto done;
    if (chunk) {
        if (H5Pset_chunk(dcpl, rank, chunk) < 0)
            goto done;
        /* Shuffle groups the bytes of equal significance: doubles of nearby
         * grains then compress much better. */
        if (level > 0 && (H5Pset_shuffle(dcpl) < 0 || H5Pset_deflate(dcpl, (unsigned)level) < 0))
            goto done;
    }
    d = H5Dcreate2(file, path, file_type(t), sp, lcpl, dcpl, H5P_DEFAULT);
    if (d >= 0 && unit) {
        int unit_bad = 0;
        h5io_attr_text(d, "unit", unit, &unit_bad);
        if (unit_bad) {
            H5Dclose(d);
            d = -1;
        }
    }
done:
    if (lcpl >= 0)
        H5Pclose(lcpl);
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (sp >= 0)
        H5Sclose(sp);
    if (d < 0)
        *bad = 1;
    return d;
}

void h5io_dset_write(hid_t file, const char *path, h5io_type t, long n, int ncomp, const void *v,
                     const char *unit, int *bad)
{
    hsize_t dims[2] = {(hsize_t)n, (hsize_t)ncomp};
    hid_t d = h5io_dset_create(file, path, t, ncomp > 1 ? 2 : 1, dims, NULL, 0, unit, bad);
    if (d >= 0 && n > 0 && H5Dwrite(d, h5io_mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0)
        *bad = 1;
    if (d >= 0)
        H5Dclose(d);
}

/* Selects rows [at, at + count) of d's space into *fs and makes the memory
 * space *ms of their shape; 0, or -1 (the spaces closed) when they lie
 * outside. grow: first extends d to at + count rows. */
static herr_t select_rows(hid_t d, long at, long count, int grow, hid_t *fs, hid_t *ms)
{
    hsize_t dims[3];
    int rank;
    *fs = *ms = -1;
    long len = h5io_extent(d, dims, &rank);
    if (len < 0 || at < 0 || count < 0 || (!grow && at + count > len))
        return -1;
    if (grow) {
        dims[0] = (hsize_t)(at + count);
        if (H5Dset_extent(d, dims) < 0)
            return -1;
    }
    hsize_t start[3] = {(hsize_t)at, 0, 0}, cnt[3] = {(hsize_t)count, dims[1], dims[2]};
    *fs = H5Dget_space(d);
    *ms = H5Screate_simple(rank, cnt, NULL);
    if (*fs >= 0 && *ms >= 0 && H5Sselect_hyperslab(*fs, H5S_SELECT_SET, start, NULL, cnt, NULL) >= 0)
        return 0;
    if (*ms >= 0)
        H5Sclose(*ms);
    if (*fs >= 0)
        H5Sclose(*fs);
    *fs = *ms = -1;
    return -1;
}

herr_t h5io_append(hid_t d, long at, long count, h5io_type t, const void *buf)
{
    if (count == 0)
        return 0;
    hid_t fs, ms;
    if (select_rows(d, at, count, 1, &fs, &ms) < 0)
        return -1;
    herr_t r = H5Dwrite(d, h5io_mem_type(t), ms, fs, H5P_DEFAULT, buf);
    H5Sclose(ms);
    H5Sclose(fs);
    return r;
}

herr_t h5io_set_rows(hid_t d, long rows)
{
    hsize_t dims[3];
    if (h5io_extent(d, dims, NULL) < 0)
        return -1;
    dims[0] = (hsize_t)rows;
    return H5Dset_extent(d, dims);
}

/* ---- reading --------------------------------------------------------------- */

hid_t h5io_open_read(const char *path)
{
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) /* left by a killed writer: SWMR reading still works */
        file = H5Fopen(path, H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT);
    return file;
}

int h5io_attr_read(hid_t obj, const char *name, h5io_type t, int count, void *out)
{
    if (H5Aexists(obj, name) <= 0)
        return 1;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    if (a < 0)
        return -1;
    hid_t s = H5Aget_space(a);
    int rc = -1;
    if (s >= 0 && H5Sget_simple_extent_npoints(s) == count)
        rc = H5Aread(a, h5io_mem_type(t), out) < 0 ? -1 : 0;
    if (s >= 0)
        H5Sclose(s);
    H5Aclose(a);
    return rc;
}

char *h5io_attr_text_read(hid_t obj, const char *name)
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

long h5io_extent(hid_t d, hsize_t dims[3], int *rank)
{
    dims[0] = dims[1] = dims[2] = 0;
    hid_t fs = H5Dget_space(d);
    if (fs < 0)
        return -1;
    int rk = H5Sget_simple_extent_ndims(fs);
    long len = -1;
    if (rk >= 1 && rk <= 3 && H5Sget_simple_extent_dims(fs, dims, NULL) >= 0)
        len = (long)dims[0];
    H5Sclose(fs);
    if (rank)
        *rank = rk;
    return len;
}

long h5io_extent_of(hid_t loc, const char *path, hsize_t dims[3], int *rank)
{
    hid_t d = H5Dopen2(loc, path, H5P_DEFAULT);
    if (d < 0) {
        dims[0] = dims[1] = dims[2] = 0;
        return -1;
    }
    long len = h5io_extent(d, dims, rank);
    H5Dclose(d);
    return len;
}

herr_t h5io_read_rows(hid_t d, long at, long count, h5io_type t, void *buf)
{
    if (count == 0)
        return 0;
    hid_t fs, ms;
    if (select_rows(d, at, count, 0, &fs, &ms) < 0)
        return -1;
    herr_t r = H5Dread(d, h5io_mem_type(t), ms, fs, H5P_DEFAULT, buf);
    H5Sclose(ms);
    H5Sclose(fs);
    return r;
}

void *h5io_dset_read(hid_t file, const char *path, h5io_type t, int ncomp, long *n, char *err,
                     int errlen)
{
    hid_t d = H5Dopen2(file, path, H5P_DEFAULT);
    if (d < 0) {
        snprintf(err, (size_t)errlen, "no dataset %s", path);
        return NULL;
    }
    hsize_t dims[3];
    int rank = 0;
    h5io_extent(d, dims, &rank);
    void *buf = NULL;
    if (rank == (ncomp == 1 ? 1 : 2) && (ncomp == 1 || dims[1] == (hsize_t)ncomp) &&
        (*n < 0 || dims[0] == (hsize_t)*n) && dims[0] > 0 && dims[0] < (hsize_t)1 << 30) {
        *n = (long)dims[0];
        buf = util_alloc((size_t)*n * (size_t)ncomp, h5io_size(t));
        if (H5Dread(d, h5io_mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
            util_free(buf);
            buf = NULL;
            snprintf(err, (size_t)errlen, "%s cannot be read as numbers", path);
        }
    } else if (*n >= 0 && ncomp == 1) {
        snprintf(err, (size_t)errlen, "%s should have %ld rows", path, *n);
    } else if (*n >= 0) {
        snprintf(err, (size_t)errlen, "%s should have %ld rows of %d", path, *n, ncomp);
    } else {
        snprintf(err, (size_t)errlen, "%s is empty or misshapen", path);
    }
    H5Dclose(d);
    return buf;
}
