/* h5out.c: the HDF5 output of a run (layout and guarantees in h5out.h).
 *
 * Every object and attribute is created first, then the file switches to SWMR
 * writing (H5Fstart_swmr_write): from then on the library orders its metadata
 * writes so that the file on disk is always a valid file holding at least
 * what the last H5Fflush made visible, and a SIGKILL costs only the data since
 * then. SWMR forbids creating objects afterwards, which is why the layout is
 * fixed at creation and a reopened file only shrinks and grows datasets.
 *
 * Frames go to the file at once (they are large); time-series rows are small
 * and frequent, so they are buffered and written in blocks, at the latest at
 * h5out_flush. */
#define _POSIX_C_SOURCE 200809L
#include "h5out.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <hdf5.h>

#include "h5put.h"
#include "util.h"

enum {
    H5OUT_ROWBUF = 4096,          /* time-series rows buffered before a block write */
    H5OUT_ROWCHUNK = 1024,        /* rows per chunk: time series, frame step/time, walls */
    H5OUT_CONTACTCHUNK = 65536,   /* contact rows per chunk at most (512 KiB of doubles) */
    H5OUT_CHUNK_MAX = 1 << 20,    /* bytes: per-grain chunks split along N above this */
    H5OUT_CHUNK_MIN = 64 << 10,   /* bytes: below this, several frames share a chunk */
    H5OUT_FRAMES_PER_CHUNK = 256, /* ... but at most this many */
};

/* Datasets with one row per frame; the first two are the frame step and time,
 * hard-linked into every frame group. */
enum { FR_STEP, FR_TIME, FR_POS, FR_VEL, FR_OMEGA, FR_STRESS, FR_WALLS, FR_EDGES, FR_COUNT };
static const char *const fr_path[FR_COUNT] = {
    "/particles/grains/position/step",  "/particles/grains/position/time",
    "/particles/grains/position/value", "/particles/grains/velocity/value",
    "/grains/omega/value",              "/grains/stress/value",
    "/particles/grains/box/walls/value", "/particles/grains/box/edges/value",
};
/* Frame groups other than position that share its step and time. */
static const char *const fr_linked[] = {
    "/particles/grains/velocity", "/grains/omega", "/grains/stress",
    "/particles/grains/box/walls", "/particles/grains/box/edges",
};

/* Datasets with one row per contact. */
enum { CT_I, CT_J, CT_FN, CT_FT, CT_XI, CT_COUNT };
static const char *const ct_path[CT_COUNT] = {
    "/contacts/i", "/contacts/j", "/contacts/fn", "/contacts/ft", "/contacts/xi",
};

struct h5out {
    char *path, *xdmf_path;
    const char *h5name;       /* file name without directory, for the XDMF */
    hid_t file;
    int n, nobs;
    hid_t fr[FR_COUNT];
    hid_t ct[CT_COUNT], offset;
    hid_t ostep, otime, *oval; /* /observables/step, time, <name>/value */
    long frames;              /* frames in the file */
    long rows_file;           /* time-series rows in the file */
    long crows;               /* contact rows in the file = offset[frames] */
    double *ftime;            /* time of each frame [T0], for the XDMF */
    long ftime_cap;
    long nbuf;                /* rows buffered, not yet in the file */
    long *bstep;
    double *btime, *bval;     /* bval[k * H5OUT_ROWBUF + r]: observable k of row r */
};

/* ---- small helpers ---------------------------------------------------- */

static void seterr(char *err, int errlen, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void seterr(char *err, int errlen, const char *fmt, ...)
{
    if (!err || errlen <= 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, (size_t)errlen, fmt, ap);
    va_end(ap);
}

static char *dupstr(const char *s)
{
    size_t len = strlen(s) + 1;
    char *d = util_alloc(len, 1);
    memcpy(d, s, len);
    return d;
}

/* The innermost message on HDF5's error stack (where the error was detected),
 * for err strings. */
static herr_t walk_innermost(unsigned k, const H5E_error2_t *e, void *data)
{
    if (k == 0 && e->desc)
        snprintf(data, 256, "%s", e->desc);
    return 0;
}

static void h5_reason(char buf[256])
{
    buf[0] = '\0';
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walk_innermost, buf);
    if (!buf[0])
        snprintf(buf, 256, "HDF5 gave no reason");
}

/* A variable-length UTF-8 string type: h5py reads it as str. */
static hid_t str_type(void)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    if (t < 0)
        return t;
    if (H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_UTF8) < 0) {
        H5Tclose(t);
        return -1;
    }
    return t;
}

/* Attribute name on obj: nstr strings (rank 0 if scalar, else [nstr]). */
static herr_t attr_strings(hid_t obj, const char *name, int nstr, const char *const *s, int scalar)
{
    hsize_t dim = (hsize_t)nstr;
    hid_t t = str_type();
    hid_t sp = scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &dim, NULL);
    hid_t a = (t < 0 || sp < 0) ? -1 : H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t r = a < 0 ? -1 : H5Awrite(a, t, s);
    if (a >= 0)
        H5Aclose(a);
    if (sp >= 0)
        H5Sclose(sp);
    if (t >= 0)
        H5Tclose(t);
    return r;
}

static herr_t attr_str(hid_t obj, const char *name, const char *s)
{
    const char *v = s ? s : "";
    return attr_strings(obj, name, 1, &v, 1);
}

/* Attribute name on obj: n values of memory type mt stored as file type ft
 * (rank 0 if scalar). */
static herr_t attr_num(hid_t obj, const char *name, hid_t ft, hid_t mt, int nval, const void *v,
                       int scalar)
{
    hsize_t dim = (hsize_t)nval;
    hid_t sp = scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &dim, NULL);
    hid_t a = sp < 0 ? -1 : H5Acreate2(obj, name, ft, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t r = a < 0 ? -1 : H5Awrite(a, mt, v);
    if (a >= 0)
        H5Aclose(a);
    if (sp >= 0)
        H5Sclose(sp);
    return r;
}

/* A group at path (parents created as needed), closed again unless keep. */
static hid_t make_group(hid_t file, hid_t lcpl, const char *path)
{
    return H5Gcreate2(file, path, lcpl, H5P_DEFAULT, H5P_DEFAULT);
}

/* Creates dataset path of file type ft and shape dims[rank]. ext: axis 0 is
 * extensible (starting at dims[0]) and the layout is chunk[rank], compressed
 * at level (0: none); otherwise contiguous. unit: the "unit" attribute, or
 * NULL. */
static hid_t make_dset(hid_t file, hid_t lcpl, const char *path, hid_t ft, int rank,
                       const hsize_t *dims, int ext, const hsize_t *chunk, int level,
                       const char *unit)
{
    hsize_t maxdims[3];
    for (int k = 0; k < rank; k++)
        maxdims[k] = dims[k];
    if (ext)
        maxdims[0] = H5S_UNLIMITED;
    hid_t sp = H5Screate_simple(rank, dims, maxdims);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    hid_t d = -1;
    if (sp < 0 || dcpl < 0)
        goto done;
    if (ext) {
        if (H5Pset_chunk(dcpl, rank, chunk) < 0)
            goto done;
        /* Shuffle groups the bytes of equal significance: doubles of nearby
         * grains then compress much better. */
        if (level > 0 && (H5Pset_shuffle(dcpl) < 0 || H5Pset_deflate(dcpl, (unsigned)level) < 0))
            goto done;
    }
    d = H5Dcreate2(file, path, ft, sp, lcpl, dcpl, H5P_DEFAULT);
    if (d >= 0 && unit && attr_str(d, "unit", unit) < 0) {
        H5Dclose(d);
        d = -1;
    }
done:
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (sp >= 0)
        H5Sclose(sp);
    return d;
}

/* Chunk of a per-grain frame dataset [F, N, ncomp] (ncomp 0: [F, N]) of
 * doubles: one frame per chunk, split along N above H5OUT_CHUNK_MAX (a frame
 * of 2^22 grains is 64 MiB), several frames per chunk when a frame is tiny
 * (N = 2 would otherwise make chunks of 32 bytes). */
static void grain_chunk(int n, int ncomp, hsize_t chunk[3])
{
    hsize_t row = 8 * (hsize_t)(ncomp > 0 ? ncomp : 1);
    hsize_t cn = (hsize_t)n, cf = 1;
    if (cn * row > H5OUT_CHUNK_MAX)
        cn = H5OUT_CHUNK_MAX / row;
    else {
        cf = H5OUT_CHUNK_MIN / (cn * row);
        cf = cf < 1 ? 1 : cf > H5OUT_FRAMES_PER_CHUNK ? H5OUT_FRAMES_PER_CHUNK : cf;
    }
    chunk[0] = cf;
    chunk[1] = cn;
    chunk[2] = (hsize_t)ncomp;
}

/* Grows d along axis 0 to at + count rows and writes buf (count rows of the
 * dataset's trailing shape, memory type mt) into them. */
static herr_t append(hid_t d, hsize_t at, hsize_t count, hid_t mt, const void *buf)
{
    if (count == 0)
        return 0;
    hid_t fs = H5Dget_space(d);
    if (fs < 0)
        return -1;
    hsize_t dims[3], start[3] = {0, 0, 0};
    int rank = H5Sget_simple_extent_ndims(fs);
    herr_t r = -1;
    if (rank < 1 || rank > 3 || H5Sget_simple_extent_dims(fs, dims, NULL) < 0) {
        H5Sclose(fs);
        return -1;
    }
    H5Sclose(fs);
    dims[0] = at + count;
    if (H5Dset_extent(d, dims) < 0)
        return -1;
    hsize_t cnt[3] = {count, dims[1], dims[2]};
    start[0] = at;
    fs = H5Dget_space(d);
    hid_t ms = H5Screate_simple(rank, cnt, NULL);
    if (fs >= 0 && ms >= 0 && H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, cnt, NULL) >= 0)
        r = H5Dwrite(d, mt, ms, fs, H5P_DEFAULT, buf);
    if (ms >= 0)
        H5Sclose(ms);
    if (fs >= 0)
        H5Sclose(fs);
    return r;
}

/* Length of axis 0 of d (-1 on failure); dims of all axes into dims[3]. */
static long dset_len(hid_t d, hsize_t dims[3], int *rank)
{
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

/* Sets axis 0 of d to len. */
static herr_t shrink(hid_t d, long len)
{
    hsize_t dims[3];
    if (dset_len(d, dims, NULL) < 0)
        return -1;
    dims[0] = (hsize_t)len;
    return H5Dset_extent(d, dims);
}

/* Reads elements [at, at + count) of the 1-D dataset d. */
static herr_t read_1d(hid_t d, hsize_t at, hsize_t count, hid_t mt, void *buf)
{
    if (count == 0)
        return 0;
    hid_t fs = H5Dget_space(d), ms = H5Screate_simple(1, &count, NULL);
    herr_t r = -1;
    if (fs >= 0 && ms >= 0 && H5Sselect_hyperslab(fs, H5S_SELECT_SET, &at, NULL, &count, NULL) >= 0)
        r = H5Dread(d, mt, ms, fs, H5P_DEFAULT, buf);
    if (ms >= 0)
        H5Sclose(ms);
    if (fs >= 0)
        H5Sclose(fs);
    return r;
}

/* PATH's XDMF sidecar: ".h5" replaced by ".xdmf" (or that appended). */
static char *xdmf_path_of(const char *path)
{
    size_t len = strlen(path);
    char *x = util_alloc(len + 6, 1);
    memcpy(x, path, len + 1);
    if (len > 3 && strcmp(path + len - 3, ".h5") == 0)
        x[len - 3] = '\0';
    strcat(x, ".xdmf");
    return x;
}

/* A new output with every id invalid and the row buffer allocated. */
static h5out *h5out_new(const char *path, int n, int nobs)
{
    h5out *o = util_alloc(1, sizeof *o);
    o->path = dupstr(path);
    o->xdmf_path = xdmf_path_of(path);
    const char *slash = strrchr(o->path, '/');
    o->h5name = slash ? slash + 1 : o->path;
    o->file = o->offset = o->ostep = o->otime = H5I_INVALID_HID;
    for (int k = 0; k < FR_COUNT; k++)
        o->fr[k] = H5I_INVALID_HID;
    for (int k = 0; k < CT_COUNT; k++)
        o->ct[k] = H5I_INVALID_HID;
    o->n = n;
    o->nobs = nobs;
    o->oval = util_alloc((size_t)(nobs > 0 ? nobs : 1), sizeof(hid_t));
    for (int k = 0; k < nobs; k++)
        o->oval[k] = H5I_INVALID_HID;
    o->bstep = util_alloc(H5OUT_ROWBUF, sizeof(long));
    o->btime = util_alloc(H5OUT_ROWBUF, sizeof(double));
    o->bval = util_alloc((size_t)(nobs > 0 ? nobs : 1) * H5OUT_ROWBUF, sizeof(double));
    o->ftime_cap = 64;
    o->ftime = util_alloc((size_t)o->ftime_cap, sizeof(double));
    return o;
}

/* Closes every id and frees o, without flushing. */
static void h5out_release(h5out *o)
{
    for (int k = 0; k < FR_COUNT; k++)
        if (o->fr[k] >= 0)
            H5Dclose(o->fr[k]);
    for (int k = 0; k < CT_COUNT; k++)
        if (o->ct[k] >= 0)
            H5Dclose(o->ct[k]);
    for (int k = 0; k < o->nobs; k++)
        if (o->oval[k] >= 0)
            H5Dclose(o->oval[k]);
    hid_t rest[3] = {o->offset, o->ostep, o->otime};
    for (int k = 0; k < 3; k++)
        if (rest[k] >= 0)
            H5Dclose(rest[k]);
    if (o->file >= 0)
        H5Fclose(o->file);
    util_free(o->path);
    util_free(o->xdmf_path);
    util_free(o->oval);
    util_free(o->bstep);
    util_free(o->btime);
    util_free(o->bval);
    util_free(o->ftime);
    util_free(o);
}

/* Names usable as /observables/<name>: one path component, distinct, and
 * not the shared step and time datasets. */
static int check_names(int nobs, const char *const *names, char *err, int errlen)
{
    if (nobs < 0 || (nobs > 0 && !names)) {
        seterr(err, errlen, "invalid number of observables %d", nobs);
        return -1;
    }
    for (int k = 0; k < nobs; k++) {
        const char *s = names[k];
        if (!s || !*s || strchr(s, '/') || strcmp(s, ".") == 0 || strcmp(s, "..") == 0 ||
            strcmp(s, "step") == 0 || strcmp(s, "time") == 0) {
            seterr(err, errlen, "invalid observable name \"%s\" (one path component, not step or time)",
                   s ? s : "(null)");
            return -1;
        }
        for (int m = 0; m < k; m++)
            if (strcmp(names[m], s) == 0) {
                seterr(err, errlen, "observable \"%s\" given twice", s);
                return -1;
            }
    }
    return 0;
}

/* ---- XDMF sidecar ----------------------------------------------------- */

void h5out_xml_text(FILE *f, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        default: fputc(*s, f);
        }
    }
}

void h5out_xdmf_data(FILE *f, const char *h5name, const char *dset, long n, int ncomp,
                     const char *type)
{
    fprintf(f, "        <DataItem Dimensions=\"%ld", n);
    if (ncomp > 1)
        fprintf(f, " %d", ncomp);
    const int bytes = !strcmp(type, "UChar") ? 1 : !strcmp(type, "Int") ? 4 : 8;
    fprintf(f, "\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">", type, bytes);
    h5out_xml_text(f, h5name);
    fprintf(f, ":%s</DataItem>\n", dset);
}

void h5out_xdmf_attr(FILE *f, const char *h5name, const char *name, const char *kind,
                     const char *center, const char *dset, long n, int ncomp, int comp,
                     const char *type)
{
    fprintf(f, "      <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"%s\">\n", name, kind,
            center);
    if (comp < 0) {
        h5out_xdmf_data(f, h5name, dset, n, ncomp, type);
    } else {
        /* start, stride and count per axis: column comp of all n rows. */
        fprintf(f, "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"%ld\" "
                   "Type=\"HyperSlab\">\n", n);
        fprintf(f, "          <DataItem Dimensions=\"3 2\" Format=\"XML\">0 %d 1 1 %ld 1"
                   "</DataItem>\n", comp, n);
        fputs("  ", f);
        h5out_xdmf_data(f, h5name, dset, n, ncomp, type);
        fputs("        </DataItem>\n", f);
    }
    fputs("      </Attribute>\n", f);
}

/* A HyperSlab DataItem: frame fr of dataset dset [F, N] (ncomp 0) or
 * [F, N, ncomp], component comp (or all components if comp < 0). */
static void xdmf_slab(FILE *f, const h5out *o, long fr, const char *dset, int ncomp, int comp)
{
    long n = o->n, nf = o->frames;
    if (ncomp == 0) {
        fprintf(f, "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"%ld\" Type=\"HyperSlab\">\n", n);
        fprintf(f, "          <DataItem Dimensions=\"3 2\" Format=\"XML\">%ld 0 1 1 1 %ld</DataItem>\n",
                fr, n);
        fprintf(f, "          <DataItem Dimensions=\"%ld %ld\"", nf, n);
    } else {
        int c0 = comp < 0 ? 0 : comp, cc = comp < 0 ? ncomp : 1;
        if (cc == 1)
            fprintf(f, "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"%ld\" Type=\"HyperSlab\">\n",
                    n);
        else
            fprintf(f,
                    "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"%ld %d\" Type=\"HyperSlab\">\n",
                    n, cc);
        fprintf(f, "          <DataItem Dimensions=\"3 3\" Format=\"XML\">%ld 0 %d 1 1 1 1 %ld %d</DataItem>\n",
                fr, c0, n, cc);
        fprintf(f, "          <DataItem Dimensions=\"%ld %ld %d\"", nf, n, ncomp);
    }
    fputs(" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">", f);
    h5out_xml_text(f, o->h5name);
    fprintf(f, ":%s</DataItem>\n        </DataItem>\n", dset);
}

static void xdmf_scalar(FILE *f, const h5out *o, long fr, const char *name, const char *dset,
                        int ncomp, int comp)
{
    fprintf(f, "      <Attribute Name=\"%s\" AttributeType=\"Scalar\" Center=\"Node\">\n", name);
    xdmf_slab(f, o, fr, dset, ncomp, comp);
    fputs("      </Attribute>\n", f);
}

/* Rewrites PATH.xdmf for the frames in the file: written to a temporary
 * file and renamed, so a reader never sees half of it. Returns 0, or -1 with
 * the reason in why. */
static int xdmf_write(const h5out *o, char *why, int whylen)
{
    size_t len = strlen(o->xdmf_path);
    char *tmp = util_alloc(len + 5, 1);
    memcpy(tmp, o->xdmf_path, len);
    memcpy(tmp + len, ".tmp", 5);
    int r = 0;
    FILE *f = fopen(tmp, "w");
    if (!f) {
        seterr(why, whylen, "%s: cannot write: %s", tmp, strerror(errno));
        util_free(tmp);
        return -1;
    }
    fputs("<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
          "<Xdmf Version=\"2.0\">\n  <Domain>\n"
          "    <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
          f);
    for (long fr = 0; fr < o->frames; fr++) {
        fprintf(f, "    <Grid Name=\"frame_%ld\" GridType=\"Uniform\">\n", fr);
        fprintf(f, "      <Time Value=\"%.17g\"/>\n", o->ftime[fr]);
        fprintf(f, "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%d\" NodesPerElement=\"1\"/>\n",
                o->n);
        fputs("      <Geometry GeometryType=\"XY\">\n", f);
        xdmf_slab(f, o, fr, fr_path[FR_POS], 2, -1);
        fputs("      </Geometry>\n", f);
        fputs("      <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n", f);
        fprintf(f, "        <DataItem Dimensions=\"%d\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">",
                o->n);
        h5out_xml_text(f, o->h5name);
        fputs(":/grains/radius</DataItem>\n      </Attribute>\n", f);
        /* XDMF vectors have three components: the 2-D velocity goes as two scalars. */
        xdmf_scalar(f, o, fr, "vx", fr_path[FR_VEL], 2, 0);
        xdmf_scalar(f, o, fr, "vy", fr_path[FR_VEL], 2, 1);
        xdmf_scalar(f, o, fr, "omega", fr_path[FR_OMEGA], 0, 0);
        xdmf_scalar(f, o, fr, "sxx", fr_path[FR_STRESS], 3, 0);
        xdmf_scalar(f, o, fr, "syy", fr_path[FR_STRESS], 3, 1);
        xdmf_scalar(f, o, fr, "sxy", fr_path[FR_STRESS], 3, 2);
        fputs("    </Grid>\n", f);
    }
    fputs("    </Grid>\n  </Domain>\n</Xdmf>\n", f);
    if (ferror(f) | fclose(f)) {
        seterr(why, whylen, "%s: writing failed (disk full?)", tmp);
        r = -1;
    } else if (rename(tmp, o->xdmf_path) != 0) {
        seterr(why, whylen, "%s: cannot rename to %s: %s", tmp, o->xdmf_path, strerror(errno));
        r = -1;
    }
    util_free(tmp);
    return r;
}

/* ---- creation --------------------------------------------------------- */

static hid_t fapl_latest(void)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    /* SWMR needs the 1.10 file format (checksummed metadata, extensible-array
     * chunk indices). */
    if (fapl >= 0 && H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST) < 0) {
        H5Pclose(fapl);
        return -1;
    }
    return fapl;
}

/* Writes /h5md and /parameters. */
static herr_t write_meta(hid_t file, hid_t lcpl, const h5out_meta *meta)
{
    herr_t r = 0;
    int version[2] = {1, 1};
    hid_t g = make_group(file, lcpl, "/h5md");
    r |= g < 0 ? -1 : attr_num(g, "version", H5T_STD_I32LE, H5T_NATIVE_INT, 2, version, 0);
    if (g >= 0)
        H5Gclose(g);
    const char *user = getenv("USER");
    g = make_group(file, lcpl, "/h5md/author");
    r |= g < 0 ? -1 : attr_str(g, "name", user && *user ? user : "unknown");
    if (g >= 0)
        H5Gclose(g);
    g = make_group(file, lcpl, "/h5md/creator");
    r |= g < 0 ? -1 : attr_str(g, "name", "eshelby");
    r |= g < 0 ? -1 : attr_str(g, "version", meta ? meta->version : NULL);
    if (g >= 0)
        H5Gclose(g);

    g = make_group(file, lcpl, "/parameters");
    if (g < 0)
        return -1;
    if (meta) {
        r |= attr_str(g, "config", meta->config);
        r |= attr_str(g, "command", meta->command);
        r |= attr_str(g, "version", meta->version);
        r |= attr_str(g, "git", meta->git);
        r |= attr_str(g, "compiler", meta->compiler);
        r |= attr_str(g, "flags", meta->flags);
        if (meta->cpu)
            r |= attr_str(g, "cpu", meta->cpu);
        r |= attr_num(g, "threads", H5T_STD_I32LE, H5T_NATIVE_INT, 1, &meta->threads, 1);
        r |= attr_num(g, "seed", H5T_STD_U64LE, H5T_NATIVE_ULLONG, 1, &meta->seed, 1);
    }
    H5Gclose(g);
    return r < 0 ? -1 : 0;
}

/* Creates every group, dataset and attribute of the layout. */
static herr_t build_layout(h5out *o, hid_t lcpl, const double *radius, const char *const *names,
                           const char *const *units, const h5out_meta *meta, int level)
{
    hid_t f = o->file;
    if (write_meta(f, lcpl, meta) < 0)
        return -1;

    /* Box: H5MD attributes, then the time-dependent edges and walls. */
    hid_t g = make_group(f, lcpl, "/particles/grains/box");
    if (g < 0)
        return -1;
    int dim = 2;
    const char *boundary[2] = {"none", "none"};
    herr_t r = attr_num(g, "dimension", H5T_STD_I32LE, H5T_NATIVE_INT, 1, &dim, 1);
    r |= attr_strings(g, "boundary", 2, boundary, 0);
    H5Gclose(g);
    if (r < 0)
        return -1;

    hsize_t n = (hsize_t)o->n;
    hsize_t d1[1] = {0}, c1[1] = {H5OUT_ROWCHUNK};
    o->fr[FR_STEP] = make_dset(f, lcpl, fr_path[FR_STEP], H5T_STD_I64LE, 1, d1, 1, c1, level, NULL);
    o->fr[FR_TIME] = make_dset(f, lcpl, fr_path[FR_TIME], H5T_IEEE_F64LE, 1, d1, 1, c1, level, "T0");
    hsize_t d3[3] = {0, n, 2}, c3[3];
    grain_chunk(o->n, 2, c3);
    o->fr[FR_POS] = make_dset(f, lcpl, fr_path[FR_POS], H5T_IEEE_F64LE, 3, d3, 1, c3, level, "L0");
    o->fr[FR_VEL] = make_dset(f, lcpl, fr_path[FR_VEL], H5T_IEEE_F64LE, 3, d3, 1, c3, level, "L0/T0");
    hsize_t d2[2] = {0, n};
    grain_chunk(o->n, 0, c3);
    o->fr[FR_OMEGA] = make_dset(f, lcpl, fr_path[FR_OMEGA], H5T_IEEE_F64LE, 2, d2, 1, c3, level, "1/T0");
    d3[2] = 3;
    grain_chunk(o->n, 3, c3);
    o->fr[FR_STRESS] = make_dset(f, lcpl, fr_path[FR_STRESS], H5T_IEEE_F64LE, 3, d3, 1, c3, level, "p0");
    hsize_t dw[2] = {0, 4}, cw[2] = {H5OUT_ROWCHUNK, 4};
    o->fr[FR_WALLS] = make_dset(f, lcpl, fr_path[FR_WALLS], H5T_IEEE_F64LE, 2, dw, 1, cw, level, "L0");
    dw[1] = cw[1] = 2;
    o->fr[FR_EDGES] = make_dset(f, lcpl, fr_path[FR_EDGES], H5T_IEEE_F64LE, 2, dw, 1, cw, level, "L0");
    for (int k = 0; k < FR_COUNT; k++)
        if (o->fr[k] < 0)
            return -1;
    for (size_t k = 0; k < sizeof fr_linked / sizeof fr_linked[0]; k++) {
        char p[128];
        snprintf(p, sizeof p, "%s/step", fr_linked[k]);
        if (H5Lcreate_hard(f, fr_path[FR_STEP], f, p, lcpl, H5P_DEFAULT) < 0)
            return -1;
        snprintf(p, sizeof p, "%s/time", fr_linked[k]);
        if (H5Lcreate_hard(f, fr_path[FR_TIME], f, p, lcpl, H5P_DEFAULT) < 0)
            return -1;
    }

    /* Radii: fixed, written once. */
    hid_t rd = make_dset(f, lcpl, "/grains/radius", H5T_IEEE_F64LE, 1, &n, 0, NULL, 0, "L0");
    if (rd < 0)
        return -1;
    r = H5Dwrite(rd, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, radius);
    H5Dclose(rd);
    if (r < 0)
        return -1;

    /* Contacts; offset[0] = 0. A chunk holds about a frame's contacts (some
     * 2N in a dense packing), at least 1024 and at most H5OUT_CONTACTCHUNK
     * rows: each flush compresses the partly filled last chunk whole, and for
     * small N a 64k-row chunk would make that the cost of the flush. */
    hsize_t cc[1] = {1024};
    while (cc[0] < 2 * n && cc[0] < H5OUT_CONTACTCHUNK)
        cc[0] *= 2;
    o->ct[CT_I] = make_dset(f, lcpl, ct_path[CT_I], H5T_STD_I32LE, 1, d1, 1, cc, level, NULL);
    o->ct[CT_J] = make_dset(f, lcpl, ct_path[CT_J], H5T_STD_I32LE, 1, d1, 1, cc, level, NULL);
    o->ct[CT_FN] = make_dset(f, lcpl, ct_path[CT_FN], H5T_IEEE_F64LE, 1, d1, 1, cc, level, "p0*L0");
    o->ct[CT_FT] = make_dset(f, lcpl, ct_path[CT_FT], H5T_IEEE_F64LE, 1, d1, 1, cc, level, "p0*L0");
    o->ct[CT_XI] = make_dset(f, lcpl, ct_path[CT_XI], H5T_IEEE_F64LE, 1, d1, 1, cc, level, "L0");
    o->offset = make_dset(f, lcpl, "/contacts/offset", H5T_STD_I64LE, 1, d1, 1, c1, level, NULL);
    for (int k = 0; k < CT_COUNT; k++)
        if (o->ct[k] < 0)
            return -1;
    long zero = 0;
    if (o->offset < 0 || append(o->offset, 0, 1, H5T_NATIVE_LONG, &zero) < 0)
        return -1;

    /* Observables: shared step and time, hard-linked into each. */
    o->ostep = make_dset(f, lcpl, "/observables/step", H5T_STD_I64LE, 1, d1, 1, c1, level, NULL);
    o->otime = make_dset(f, lcpl, "/observables/time", H5T_IEEE_F64LE, 1, d1, 1, c1, level, "T0");
    if (o->ostep < 0 || o->otime < 0)
        return -1;
    for (int k = 0; k < o->nobs; k++) {
        char p[512];
        snprintf(p, sizeof p, "/observables/%s/value", names[k]);
        o->oval[k] = make_dset(f, lcpl, p, H5T_IEEE_F64LE, 1, d1, 1, c1, level,
                               units && units[k] ? units[k] : "1");
        if (o->oval[k] < 0)
            return -1;
        snprintf(p, sizeof p, "/observables/%s/step", names[k]);
        if (H5Lcreate_hard(f, "/observables/step", f, p, lcpl, H5P_DEFAULT) < 0)
            return -1;
        snprintf(p, sizeof p, "/observables/%s/time", names[k]);
        if (H5Lcreate_hard(f, "/observables/time", f, p, lcpl, H5P_DEFAULT) < 0)
            return -1;
    }
    return 0;
}

h5out *h5out_create(const char *path, int n, const double *radius, int nobs,
                    const char *const *obs_names, const char *const *obs_units,
                    const h5out_meta *meta, int compression, char *err, int errlen)
{
    if (n < 1 || !radius) {
        seterr(err, errlen, "%s: invalid number of grains %d", path, n);
        return NULL;
    }
    if (check_names(nobs, obs_names, err, errlen) < 0)
        return NULL;
    for (int k = 0; k < nobs; k++)
        if (strlen(obs_names[k]) > 400) {
            seterr(err, errlen, "observable name too long: %.40s...", obs_names[k]);
            return NULL;
        }
    int level = compression < 0 ? 0 : compression > 9 ? 9 : compression;
    if (level > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) {
        seterr(err, errlen, "%s: this HDF5 library has no gzip (deflate) filter", path);
        return NULL;
    }
    struct stat st;
    if (stat(path, &st) == 0) {
        seterr(err, errlen, "%s: file exists", path);
        return NULL;
    }
    hid_t fapl = fapl_latest();
    if (fapl < 0) {
        seterr(err, errlen, "%s: cannot set up HDF5 file access", path);
        return NULL;
    }
    h5_quiet q = h5_quiet_begin();
    errno = 0;
    hid_t file = H5Fcreate(path, H5F_ACC_EXCL, H5P_DEFAULT, fapl);
    int sys = errno;
    char why[256];
    if (file < 0)
        h5_reason(why);
    h5_quiet_end(q);
    H5Pclose(fapl);
    if (file < 0) {
        seterr(err, errlen, "%s: cannot create HDF5 file: %s", path, sys ? strerror(sys) : why);
        return NULL;
    }
    h5out *o = h5out_new(path, n, nobs);
    o->file = file;
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    herr_t r = lcpl < 0 ? -1 : H5Pset_create_intermediate_group(lcpl, 1);
    if (r >= 0)
        r = build_layout(o, lcpl, radius, obs_names, obs_units, meta, level);
    if (r >= 0)
        r = H5Fstart_swmr_write(o->file);
    if (r < 0)
        h5_reason(why);
    if (lcpl >= 0)
        H5Pclose(lcpl);
    if (r < 0) {
        seterr(err, errlen, "%s: creating the HDF5 layout failed: %s", path, why);
        h5out_release(o);
        remove(path); /* ours, and of no use half built */
        return NULL;
    }
    if (xdmf_write(o, err, errlen) < 0) {
        h5out_release(o);
        remove(path);
        return NULL;
    }
    return o;
}

/* ---- reopening -------------------------------------------------------- */

/* Opens dataset path into *d and checks it holds at least need rows along
 * axis 0 (need < 0: no check); 0 or -1 with err filled. */
static int reopen_dset(h5out *o, const char *path, hid_t *d, long need, const char *what, char *err,
                       int errlen)
{
    *d = H5Dopen2(o->file, path, H5P_DEFAULT);
    if (*d < 0) {
        seterr(err, errlen, "%s: no dataset %s (not an output of this program?)", o->path, path);
        return -1;
    }
    hsize_t dims[3];
    long len = dset_len(*d, dims, NULL);
    if (len < need) {
        seterr(err, errlen, "%s: %s holds %ld %s, fewer than the %ld asked for", o->path, path, len,
               what, need);
        return -1;
    }
    return 0;
}

/* The checks and truncation of h5out_reopen, with the file open. */
static int reopen_file(h5out *o, const char *const *names, long nrows, long nframes, char *err,
                       int errlen)
{
    const char *p = o->path;
    /* Grains: /grains/radius[N] and position [F, N, 2] agree with n. */
    hid_t rd = H5Dopen2(o->file, "/grains/radius", H5P_DEFAULT);
    hsize_t dims[3];
    long nf = rd < 0 ? -1 : dset_len(rd, dims, NULL);
    if (rd >= 0)
        H5Dclose(rd);
    if (nf < 0) {
        seterr(err, errlen, "%s: no dataset /grains/radius (not an output of this program?)", p);
        return -1;
    }
    if (nf != o->n) {
        seterr(err, errlen, "%s: holds %ld grains, not %d", p, nf, o->n);
        return -1;
    }
    for (int k = 0; k < FR_COUNT; k++)
        if (reopen_dset(o, fr_path[k], &o->fr[k], nframes, "frames", err, errlen) < 0)
            return -1;
    int rank = 0;
    dset_len(o->fr[FR_POS], dims, &rank);
    if (rank != 3 || dims[1] != (hsize_t)o->n) {
        seterr(err, errlen, "%s: %s is not [F, %d, 2]", p, fr_path[FR_POS], o->n);
        return -1;
    }

    /* Observables: exactly the names given (plus the shared step and time). */
    hid_t g = H5Gopen2(o->file, "/observables", H5P_DEFAULT);
    H5G_info_t info;
    herr_t r = g < 0 ? -1 : H5Gget_info(g, &info);
    if (g >= 0)
        H5Gclose(g);
    if (r < 0) {
        seterr(err, errlen, "%s: no group /observables", p);
        return -1;
    }
    if (info.nlinks != (hsize_t)o->nobs + 2) {
        seterr(err, errlen, "%s: holds %ld observables, not the %d given", p, (long)info.nlinks - 2,
               o->nobs);
        return -1;
    }
    if (reopen_dset(o, "/observables/step", &o->ostep, nrows, "rows", err, errlen) < 0 ||
        reopen_dset(o, "/observables/time", &o->otime, nrows, "rows", err, errlen) < 0)
        return -1;
    for (int k = 0; k < o->nobs; k++) {
        char path[512];
        snprintf(path, sizeof path, "/observables/%s/value", names[k]);
        char grp[512];
        snprintf(grp, sizeof grp, "/observables/%s", names[k]);
        if (H5Lexists(o->file, grp, H5P_DEFAULT) <= 0 || H5Lexists(o->file, path, H5P_DEFAULT) <= 0) {
            seterr(err, errlen, "%s: has no observable \"%s\"", p, names[k]);
            return -1;
        }
        if (reopen_dset(o, path, &o->oval[k], nrows, "rows", err, errlen) < 0)
            return -1;
    }

    /* Contacts: the rows of the first nframes frames. */
    if (reopen_dset(o, "/contacts/offset", &o->offset, nframes + 1, "offsets", err, errlen) < 0)
        return -1;
    long crows = 0;
    if (read_1d(o->offset, (hsize_t)nframes, 1, H5T_NATIVE_LONG, &crows) < 0 || crows < 0) {
        seterr(err, errlen, "%s: cannot read /contacts/offset[%ld]", p, nframes);
        return -1;
    }
    for (int k = 0; k < CT_COUNT; k++)
        if (reopen_dset(o, ct_path[k], &o->ct[k], crows, "contact rows", err, errlen) < 0)
            return -1;

    if (nframes > o->ftime_cap) {
        o->ftime = util_realloc(o->ftime, 0, (size_t)nframes, sizeof(double));
        o->ftime_cap = nframes;
    }
    if (read_1d(o->fr[FR_TIME], 0, (hsize_t)nframes, H5T_NATIVE_DOUBLE, o->ftime) < 0) {
        seterr(err, errlen, "%s: cannot read the frame times", p);
        return -1;
    }

    /* Whatever lies past the checkpoint is dropped, also partial frames a
     * kill interrupted; shrinking frees the chunks beyond. */
    r = 0;
    for (int k = 0; k < FR_COUNT; k++)
        r |= shrink(o->fr[k], nframes);
    for (int k = 0; k < CT_COUNT; k++)
        r |= shrink(o->ct[k], crows);
    r |= shrink(o->offset, nframes + 1);
    r |= shrink(o->ostep, nrows);
    r |= shrink(o->otime, nrows);
    for (int k = 0; k < o->nobs; k++)
        r |= shrink(o->oval[k], nrows);
    if (r < 0) {
        char why[256];
        h5_reason(why);
        seterr(err, errlen, "%s: cannot truncate the datasets: %s", p, why);
        return -1;
    }
    o->frames = nframes;
    o->rows_file = nrows;
    o->crows = crows;
    if (H5Fstart_swmr_write(o->file) < 0) {
        char why[256];
        h5_reason(why);
        seterr(err, errlen, "%s: cannot start SWMR writing: %s", p, why);
        return -1;
    }
    return 0;
}

h5out *h5out_reopen(const char *path, int n, int nobs, const char *const *obs_names,
                    long nrows, long nframes, char *err, int errlen)
{
    if (check_names(nobs, obs_names, err, errlen) < 0)
        return NULL;
    if (nrows < 0 || nframes < 0) {
        seterr(err, errlen, "%s: invalid counts to reopen at: %ld rows, %ld frames", path, nrows,
               nframes);
        return NULL;
    }
    struct stat st;
    if (stat(path, &st) != 0) {
        seterr(err, errlen, "%s: cannot reopen: %s", path, strerror(errno));
        return NULL;
    }
    hid_t fapl = fapl_latest();
    /* A killed SWMR writer leaves the superblock marked as open for writing,
     * and HDF5 then refuses to open the file for writing. The library's
     * registered access property "clear_status_flags" (what h5clear -s sets)
     * clears the mark on open. */
    hbool_t clear = 1;
    if (fapl < 0 || H5Pset(fapl, "clear_status_flags", &clear) < 0) {
        if (fapl >= 0)
            H5Pclose(fapl);
        seterr(err, errlen, "%s: cannot set up HDF5 file access (clear_status_flags)", path);
        return NULL;
    }
    h5out *o = h5out_new(path, n, nobs);
    h5_quiet q = h5_quiet_begin();
    o->file = H5Fopen(path, H5F_ACC_RDWR, fapl);
    char why[256];
    h5_reason(why); /* before the next call clears the error stack */
    H5Pclose(fapl);
    int r = 0;
    if (o->file < 0) {
        seterr(err, errlen, "%s: cannot open as an HDF5 file for writing: %s", path, why);
        r = -1;
    } else if (H5Fincrement_filesize(o->file, 0) < 0) {
        /* The killed writer may have allocated space past the end address
         * its last flush recorded; allocating from max(end, file size) keeps
         * new data clear of that. */
        seterr(err, errlen, "%s: cannot set the end of allocation", path);
        r = -1;
    } else {
        r = reopen_file(o, obs_names, nrows, nframes, err, errlen);
    }
    h5_quiet_end(q);
    if (r < 0) {
        h5out_release(o);
        return NULL;
    }
    if (xdmf_write(o, err, errlen) < 0) {
        h5out_release(o);
        return NULL;
    }
    return o;
}

/* ---- appending -------------------------------------------------------- */

/* Writes the buffered rows to the file (not yet flushed). */
static void rows_write(h5out *o)
{
    if (o->nbuf == 0)
        return;
    hsize_t at = (hsize_t)o->rows_file, cnt = (hsize_t)o->nbuf;
    herr_t r = append(o->ostep, at, cnt, H5T_NATIVE_LONG, o->bstep);
    r |= append(o->otime, at, cnt, H5T_NATIVE_DOUBLE, o->btime);
    for (int k = 0; k < o->nobs; k++)
        r |= append(o->oval[k], at, cnt, H5T_NATIVE_DOUBLE, o->bval + (size_t)k * H5OUT_ROWBUF);
    if (r < 0)
        util_die("%s: writing time-series rows %ld..%ld failed (disk full?)", o->path, o->rows_file,
                 o->rows_file + o->nbuf - 1);
    o->rows_file += o->nbuf;
    o->nbuf = 0;
}

void h5out_row(h5out *o, long step, double time, const double *values)
{
    if (o->nbuf == H5OUT_ROWBUF)
        rows_write(o);
    long r = o->nbuf++;
    o->bstep[r] = step;
    o->btime[r] = time;
    for (int k = 0; k < o->nobs; k++)
        o->bval[(size_t)k * H5OUT_ROWBUF + (size_t)r] = values[k];
}

void h5out_frame_write(h5out *o, const h5out_frame *f)
{
    long nc = f->ncontacts;
    if (!f->pos || !f->vel || !f->omega || !f->stress || nc < 0 ||
        (nc > 0 && (!f->ci || !f->cj || !f->fn || !f->ft || !f->xi)))
        util_die("%s: frame %ld: missing arrays", o->path, o->frames);
    hsize_t at = (hsize_t)o->frames;
    const double *w = f->walls;
    double edges[2] = {w[2] - w[0], w[3] - w[1]}; /* width, height */
    herr_t r = append(o->fr[FR_STEP], at, 1, H5T_NATIVE_LONG, &f->step);
    r |= append(o->fr[FR_TIME], at, 1, H5T_NATIVE_DOUBLE, &f->time);
    r |= append(o->fr[FR_POS], at, 1, H5T_NATIVE_DOUBLE, f->pos);
    r |= append(o->fr[FR_VEL], at, 1, H5T_NATIVE_DOUBLE, f->vel);
    r |= append(o->fr[FR_OMEGA], at, 1, H5T_NATIVE_DOUBLE, f->omega);
    r |= append(o->fr[FR_STRESS], at, 1, H5T_NATIVE_DOUBLE, f->stress);
    r |= append(o->fr[FR_WALLS], at, 1, H5T_NATIVE_DOUBLE, w);
    r |= append(o->fr[FR_EDGES], at, 1, H5T_NATIVE_DOUBLE, edges);
    hsize_t c0 = (hsize_t)o->crows, cn = (hsize_t)nc;
    r |= append(o->ct[CT_I], c0, cn, H5T_NATIVE_INT, f->ci);
    r |= append(o->ct[CT_J], c0, cn, H5T_NATIVE_INT, f->cj);
    r |= append(o->ct[CT_FN], c0, cn, H5T_NATIVE_DOUBLE, f->fn);
    r |= append(o->ct[CT_FT], c0, cn, H5T_NATIVE_DOUBLE, f->ft);
    r |= append(o->ct[CT_XI], c0, cn, H5T_NATIVE_DOUBLE, f->xi);
    long end = o->crows + nc;
    r |= append(o->offset, at + 1, 1, H5T_NATIVE_LONG, &end);
    if (r < 0)
        util_die("%s: writing frame %ld (step %ld) failed (disk full?)", o->path, o->frames, f->step);
    if (o->frames == o->ftime_cap) {
        o->ftime = util_realloc(o->ftime, (size_t)o->ftime_cap, (size_t)o->ftime_cap * 2,
                                sizeof(double));
        o->ftime_cap *= 2;
    }
    o->ftime[o->frames++] = f->time;
    o->crows = end;
}

void h5out_flush(h5out *o)
{
    rows_write(o);
    if (H5Fflush(o->file, H5F_SCOPE_GLOBAL) < 0)
        util_die("%s: flushing the HDF5 file failed (disk full?)", o->path);
    char why[1024];
    if (xdmf_write(o, why, sizeof why) < 0)
        util_die("%s", why);
}

long h5out_rows(const h5out *o) { return o->rows_file + o->nbuf; }

long h5out_frames(const h5out *o) { return o->frames; }

void h5out_close(h5out *o)
{
    if (!o)
        return;
    h5out_flush(o);
    h5out_release(o);
}

int h5out_close_as(h5out *o, const char *path, char *why, int whylen)
{
    h5out_flush(o);
    char *from = dupstr(o->path), *old_xdmf = o->xdmf_path;
    /* The sidecar names the file by its final name and goes beside it. */
    o->xdmf_path = xdmf_path_of(path);
    const char *slash = strrchr(path, '/');
    o->h5name = slash ? slash + 1 : path;
    int r = xdmf_write(o, why, whylen);
    h5out_release(o);
    if (r == 0 && rename(from, path) != 0) {
        seterr(why, whylen, "cannot rename %s to %s: %s", from, path, strerror(errno));
        r = -1;
    }
    if (r == 0)
        remove(old_xdmf);
    util_free(from);
    util_free(old_xdmf);
    return r;
}
