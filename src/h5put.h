/* h5put.h: writing the small HDF5 files of single results (responses,
 * exports), and silencing the library's error printing for every reader and
 * writer. Attributes and datasets with their units, each call adding to a
 * "bad" flag instead of returning, so that a writer checks once at the end.
 * File types are fixed and little-endian whatever the memory type: int ->
 * int32, long -> int64, unsigned char -> uint8, double -> float64; texts are
 * variable-length UTF-8. (The run files' writer, with its SWMR frames, is
 * h5out.c.) */
#ifndef ESH_H5PUT_H
#define ESH_H5PUT_H

#include <hdf5.h>

/* Attribute name on obj: rank 0 (a scalar) or an array of dims, of memory
 * type mt (H5T_NATIVE_INT, _LONG or _DOUBLE). */
void h5put_attr(hid_t obj, const char *name, hid_t mt, int rank, const hsize_t *dims,
                const void *v, int *bad);
void h5put_double(hid_t obj, const char *name, double v, int *bad);
/* A symmetric 2x2 tensor given as (xx, yy, xy), stored as [2, 2]. */
void h5put_sym(hid_t obj, const char *name, const double m[3], int *bad);
/* A text attribute; NULL is written as "". */
void h5put_text(hid_t obj, const char *name, const char *s, int *bad);

/* Dataset path [n] (ncomp 1) or [n, ncomp] of memory type mt (H5T_NATIVE_INT,
 * _UCHAR or _DOUBLE), parent groups created; unit, when not NULL, its "unit"
 * attribute. */
void h5put_data(hid_t file, const char *path, hid_t mt, long n, int ncomp, const void *v,
                const char *unit, int *bad);

/* Opens an existing group; a failure marks the file bad (the attributes
 * written to it then fail too, and h5put_close_group skips it). */
hid_t h5put_open_group(hid_t file, const char *name, int *bad);
void h5put_close_group(hid_t g);

/* HDF5's automatic printing of its error stack, off while a failure is an
 * outcome the caller reports in its own words (a missing dataset, a file to
 * reopen), and restored afterwards: q = h5_quiet_begin(); ...;
 * h5_quiet_end(q). For readers and writers alike. */
typedef struct {
    H5E_auto2_t func;
    void *data;
} h5_quiet;
h5_quiet h5_quiet_begin(void);
void h5_quiet_end(h5_quiet q);

#endif
