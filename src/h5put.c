/* h5put.c: attributes and datasets of the single-result files (h5put.h). */
#include "h5put.h"

/* The file type of memory type mt. */
static hid_t file_type(hid_t mt)
{
    if (H5Tequal(mt, H5T_NATIVE_INT) > 0)
        return H5T_STD_I32LE;
    if (H5Tequal(mt, H5T_NATIVE_LONG) > 0)
        return H5T_STD_I64LE;
    if (H5Tequal(mt, H5T_NATIVE_UCHAR) > 0)
        return H5T_STD_U8LE;
    return H5T_IEEE_F64LE;
}

void h5put_attr(hid_t obj, const char *name, hid_t mt, int rank, const hsize_t *dims,
                const void *v, int *bad)
{
    hid_t sp = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, file_type(mt), sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, mt, v) < 0)
        *bad = 1;
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
}

void h5put_double(hid_t obj, const char *name, double v, int *bad)
{
    h5put_attr(obj, name, H5T_NATIVE_DOUBLE, 0, NULL, &v, bad);
}

void h5put_sym(hid_t obj, const char *name, const double m[3], int *bad)
{
    hsize_t dims[2] = {2, 2};
    double v[4] = {m[0], m[2], m[2], m[1]};
    h5put_attr(obj, name, H5T_NATIVE_DOUBLE, 2, dims, v, bad);
}

void h5put_text(hid_t obj, const char *name, const char *s, int *bad)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    const char *v = s ? s : "";
    if (a < 0 || H5Awrite(a, t, &v) < 0)
        *bad = 1;
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
}

void h5put_data(hid_t file, const char *path, hid_t mt, long n, int ncomp, const void *v,
                const char *unit, int *bad)
{
    hsize_t dims[2] = {(hsize_t)n, (hsize_t)ncomp};
    hid_t sp = H5Screate_simple(ncomp > 1 ? 2 : 1, dims, NULL);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t d = H5Dcreate2(file, path, file_type(mt), sp, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (d < 0 || (n > 0 && H5Dwrite(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0))
        *bad = 1;
    if (d >= 0 && unit)
        h5put_text(d, "unit", unit, bad);
    if (d >= 0)
        H5Dclose(d);
    H5Pclose(lcpl);
    H5Sclose(sp);
}

hid_t h5put_open_group(hid_t file, const char *name, int *bad)
{
    hid_t g = H5Gopen2(file, name, H5P_DEFAULT);
    if (g < 0)
        *bad = 1;
    return g;
}

void h5put_close_group(hid_t g)
{
    if (g >= 0)
        H5Gclose(g);
}

h5_quiet h5_quiet_begin(void)
{
    h5_quiet q;
    H5Eget_auto2(H5E_DEFAULT, &q.func, &q.data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    return q;
}

void h5_quiet_end(h5_quiet q)
{
    H5Eset_auto2(H5E_DEFAULT, q.func, q.data);
}
