/* h5in.c: a frame of a run file read back (h5in.h), by the field table the
 * writer uses (h5out.h). */
#include "h5in.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "h5io.h"
#include "h5out.h"
#include "util.h"

/* Reads frame f of frame field k of file (h5out.h) into buf. */
static int read_frame(hid_t file, int k, long f, void *buf)
{
    const h5out_field *fd = &h5out_frame_fields[k];
    hid_t d = H5Dopen2(file, fd->path, H5P_DEFAULT);
    if (d < 0)
        return -1;
    int rc = h5io_read_rows(d, f, 1, fd->type, buf) < 0 ? -1 : 0;
    H5Dclose(d);
    return rc;
}

int h5in_read(const char *path, long frame, h5in_state *st, char *err, int errlen)
{
    memset(st, 0, sizeof *st);
    h5io_quiet q = h5io_quiet_begin();
    hid_t file = h5io_open_read(path);
    int rc = -1;
    if (file < 0) {
        snprintf(err, (size_t)errlen, "'%s' cannot be opened as an HDF5 file", path);
        goto out;
    }
    hsize_t dims[3];
    long nr = h5io_extent_of(file, "/grains/radius", dims, NULL);
    long nf = h5io_extent_of(file, h5out_frame_fields[H5OUT_POSITION].path, dims, NULL);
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
    void *row[] = {st->pos, st->vel, st->omega, st->walls, &st->step, &st->time};
    const int field[] = {H5OUT_POSITION, H5OUT_VELOCITY, H5OUT_OMEGA, H5OUT_WALLS, H5OUT_STEP,
                         H5OUT_TIME};
    for (size_t k = 0; k < sizeof field / sizeof field[0]; k++)
        bad = bad || read_frame(file, field[k], f, row[k]);
    /* Stresses are optional: a reader of positions needs no more than h5out.h's core. */
    if (!bad && H5Lexists(file, "/grains", H5P_DEFAULT) > 0 &&
        H5Lexists(file, "/grains/stress", H5P_DEFAULT) > 0 &&
        H5Lexists(file, h5out_frame_fields[H5OUT_STRESS].path, H5P_DEFAULT) > 0) {
        st->stress = util_alloc(3 * (size_t)n, sizeof(double));
        bad = read_frame(file, H5OUT_STRESS, f, st->stress);
    }
    if (bad) {
        snprintf(err, (size_t)errlen, "'%s': frame %ld cannot be read", path, f);
        goto out;
    }
    hid_t pg = H5Gopen2(file, "/parameters", H5P_DEFAULT);
    if (pg >= 0) {
        st->config = h5io_attr_text_read(pg, "config");
        H5Gclose(pg);
    }
    rc = 0;
out:
    if (file >= 0)
        H5Fclose(file);
    h5io_quiet_end(q);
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

int h5in_has(const char *path, const char *dset)
{
    h5io_quiet q = h5io_quiet_begin();
    hid_t file = h5io_open_read(path);
    int has = file >= 0 && H5Lexists(file, dset, H5P_DEFAULT) > 0;
    if (file >= 0)
        H5Fclose(file);
    h5io_quiet_end(q);
    return has;
}

void *h5in_read_range(const char *path, const char *dset, h5io_type type, long start, long count,
                      long *got, char *err, int errlen)
{
    h5io_quiet q = h5io_quiet_begin();
    void *buf = NULL;
    *got = 0;
    hid_t file = h5io_open_read(path), d = -1;
    if (file < 0) {
        snprintf(err, (size_t)errlen, "'%s' cannot be opened as an HDF5 file", path);
        goto out;
    }
    d = H5Dopen2(file, dset, H5P_DEFAULT);
    if (d < 0) {
        snprintf(err, (size_t)errlen, "'%s' has no dataset %s", path, dset);
        goto out;
    }
    hsize_t dims[3];
    int rank = 0;
    long len = h5io_extent(d, dims, &rank);
    if (rank != 1) {
        snprintf(err, (size_t)errlen, "'%s': %s is not one-dimensional", path, dset);
        goto out;
    }
    if (count < 0)
        count = len - start;
    if (start < 0 || count < 0 || start + count > len) {
        snprintf(err, (size_t)errlen, "'%s': %s has %ld elements; [%ld, %ld) asked", path, dset,
                 len, start, start + count);
        goto out;
    }
    buf = util_alloc((size_t)count + 1, h5io_size(type));
    if (h5io_read_rows(d, start, count, type, buf) < 0) {
        snprintf(err, (size_t)errlen, "'%s': %s cannot be read", path, dset);
        util_free(buf);
        buf = NULL;
        goto out;
    }
    *got = count;
out:
    if (d >= 0)
        H5Dclose(d);
    if (file >= 0)
        H5Fclose(file);
    h5io_quiet_end(q);
    return buf;
}
