/* h5io.h: the HDF5 primitives every file of the program is written and read
 * with (the run file, h5out.h and h5in.h; the response, response.h; the
 * export, export.h): attributes and datasets with their units, text
 * attributes, extensible datasets, and silencing the library's own error
 * printing.
 *
 * Types: a memory type and the fixed little-endian file type it is stored as,
 * whatever the machine: int -> int32, long -> int64, unsigned long long ->
 * uint64, unsigned char -> uint8, double -> float64; texts are variable-length
 * UTF-8 (h5py reads them as str). A dataset's unit, where it has one, is its
 * text attribute "unit" (L0, T0, p0 and their products, docs/PHYSICS.md 1).
 *
 * Writers add to a "bad" flag instead of returning, so that a writer checks
 * once at the end; a call on an invalid id (a group that failed to open) only
 * marks it bad. Readers return their outcome. */
#ifndef ESH_H5IO_H
#define ESH_H5IO_H

#include <stddef.h>

#include <hdf5.h>

typedef enum { H5IO_INT, H5IO_LONG, H5IO_ULLONG, H5IO_UCHAR, H5IO_DOUBLE, H5IO_TEXT } h5io_type;

hid_t h5io_mem_type(h5io_type t);  /* H5T_NATIVE_INT, ... (not for H5IO_TEXT) */
size_t h5io_size(h5io_type t);     /* bytes of one element in memory */

/* ---- quiet mode ---------------------------------------------------------- */

/* HDF5's automatic printing of its error stack, off while a failure is an
 * outcome the caller reports in its own words (a missing dataset, a file to
 * reopen), and restored afterwards: q = h5io_quiet_begin(); ...;
 * h5io_quiet_end(q). */
typedef struct {
    H5E_auto2_t func;
    void *data;
} h5io_quiet;
h5io_quiet h5io_quiet_begin(void);
void h5io_quiet_end(h5io_quiet q);

/* The innermost message on HDF5's error stack (where the error was
 * detected), or "HDF5 gave no reason", for error texts. */
void h5io_reason(char buf[256]);

/* ---- writing --------------------------------------------------------------- */

/* Attribute name on obj: rank 0 (a scalar) or an array of dims, of type t
 * (not H5IO_TEXT). */
void h5io_attr(hid_t obj, const char *name, h5io_type t, int rank, const hsize_t *dims,
               const void *v, int *bad);
void h5io_attr_double(hid_t obj, const char *name, double v, int *bad);
/* A symmetric 2x2 tensor given as (xx, yy, xy), stored as [2, 2]. */
void h5io_attr_sym(hid_t obj, const char *name, const double m[3], int *bad);
/* A text attribute; NULL is written as "". */
void h5io_attr_text(hid_t obj, const char *name, const char *s, int *bad);
/* A text array attribute [n]. */
void h5io_attr_texts(hid_t obj, const char *name, int n, const char *const *s, int *bad);

/* Creates group path, its parents as needed; closed with h5io_group_close. */
hid_t h5io_group_create(hid_t file, const char *path, int *bad);
/* Opens an existing group; a failure marks the file bad. */
hid_t h5io_group_open(hid_t file, const char *path, int *bad);
void h5io_group_close(hid_t g); /* invalid ids skipped */

/* Creates dataset path (parent groups created) of type t and shape
 * dims[rank] (rank 1 to 3), with unit, when not NULL, as its "unit"
 * attribute. chunk NULL: contiguous, of fixed shape; otherwise extensible
 * along axis 0 (from dims[0]) in chunks of chunk[rank], shuffled and gzipped
 * at level (0: not compressed). Returns the open dataset, or a negative id
 * (and bad set). */
hid_t h5io_dset_create(hid_t file, const char *path, h5io_type t, int rank, const hsize_t *dims,
                       const hsize_t *chunk, int level, const char *unit, int *bad);
/* Writes the whole dataset path [n] (ncomp 1) or [n, ncomp] of type t,
 * created as above (contiguous). */
void h5io_dset_write(hid_t file, const char *path, h5io_type t, long n, int ncomp, const void *v,
                     const char *unit, int *bad);
/* Grows the extensible dataset d along axis 0 to at + count rows and writes
 * buf (count rows of the dataset's trailing shape) into them. */
herr_t h5io_append(hid_t d, long at, long count, h5io_type t, const void *buf);
/* Sets axis 0 of the extensible dataset d to rows. */
herr_t h5io_set_rows(hid_t d, long rows);

/* ---- reading --------------------------------------------------------------- */

/* Opens an HDF5 file for reading, also one left by a killed SWMR writer
 * (with its mark still set); a negative id when it cannot. */
hid_t h5io_open_read(const char *path);

/* count elements of attribute name of obj, read as type t (not H5IO_TEXT;
 * numbers are converted): 0, 1 when absent, -1 when it has another size. */
int h5io_attr_read(hid_t obj, const char *name, h5io_type t, int count, void *out);
/* The text of a string attribute (variable or fixed length), or NULL when
 * obj has none; the caller frees it. */
char *h5io_attr_text_read(hid_t obj, const char *name);

/* The length of axis 0 of dataset d (-1 on failure or rank outside 1 to 3);
 * every axis into dims[3] (trailing ones 0), the rank into *rank if not NULL. */
long h5io_extent(hid_t d, hsize_t dims[3], int *rank);
/* The same of dataset path of loc; -1 when it has none. */
long h5io_extent_of(hid_t loc, const char *path, hsize_t dims[3], int *rank);
/* Reads rows [at, at + count) along axis 0 of dataset d, every column. */
herr_t h5io_read_rows(hid_t d, long at, long count, h5io_type t, void *buf);
/* Reads the whole dataset path [n] (ncomp 1) or [n, ncomp] into a new
 * buffer the caller frees, checking its shape: *n < 0 takes any n > 0 (and
 * sets *n), otherwise the rows must be *n. NULL with a message in err ("no
 * dataset P", "P should have 5 rows of 3", ...) otherwise. */
void *h5io_dset_read(hid_t file, const char *path, h5io_type t, int ncomp, long *n, char *err,
                     int errlen);

#endif
