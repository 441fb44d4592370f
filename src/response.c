/* response.c: the response file and its XDMF sidecar (layout in response.h). */
#include "response.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <hdf5.h>

#include "util.h"

static void put_attr(hid_t obj, const char *name, hid_t mt, int rank, const hsize_t *dims,
                     const void *v, int *bad)
{
    hid_t sp = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
    hid_t ft = mt == H5T_NATIVE_INT ? H5T_STD_I32LE : mt == H5T_NATIVE_LONG ? H5T_STD_I64LE
                                                                             : H5T_IEEE_F64LE;
    hid_t a = H5Acreate2(obj, name, ft, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, mt, v) < 0)
        *bad = 1;
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
}

static void put_double(hid_t obj, const char *name, double v, int *bad)
{
    put_attr(obj, name, H5T_NATIVE_DOUBLE, 0, NULL, &v, bad);
}

static void put_sym(hid_t obj, const char *name, const double m[3], int *bad)
{
    hsize_t dims[2] = {2, 2};
    double v[4] = {m[0], m[2], m[2], m[1]};
    put_attr(obj, name, H5T_NATIVE_DOUBLE, 2, dims, v, bad);
}

static void put_text(hid_t obj, const char *name, const char *s, int *bad)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, t, &s) < 0)
        *bad = 1;
    if (a >= 0)
        H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
}

/* Opens an existing group; a failure marks the file bad (the attributes
 * written to it then fail too, and close_group skips it). */
static hid_t open_group(hid_t file, const char *name, int *bad)
{
    hid_t g = H5Gopen2(file, name, H5P_DEFAULT);
    if (g < 0)
        *bad = 1;
    return g;
}

static void close_group(hid_t g)
{
    if (g >= 0)
        H5Gclose(g);
}

static void put_data(hid_t file, const char *path, hid_t mt, long n, int ncomp, const void *v,
                     const char *unit, int *bad)
{
    hsize_t dims[2] = {(hsize_t)n, (hsize_t)ncomp};
    hid_t sp = H5Screate_simple(ncomp > 1 ? 2 : 1, dims, NULL);
    hid_t ft = mt == H5T_NATIVE_INT ? H5T_STD_I32LE : mt == H5T_NATIVE_UCHAR ? H5T_STD_U8LE
                                                                              : H5T_IEEE_F64LE;
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t d = H5Dcreate2(file, path, ft, sp, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (d < 0 || (n > 0 && H5Dwrite(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0))
        *bad = 1;
    if (d >= 0 && unit)
        put_text(d, "unit", unit, bad);
    if (d >= 0)
        H5Dclose(d);
    H5Pclose(lcpl);
    H5Sclose(sp);
}

/* The /static group of a static response. */
static void static_group(hid_t file, const response *rp, int *bad)
{
    const response_static *st = rp->stat;
    const int n = rp->n;
    put_data(file, "/static/kept", H5T_NATIVE_UCHAR, n, 1, st->kept_mask, NULL, bad);
    put_data(file, "/static/displacement", H5T_NATIVE_DOUBLE, n, 2, st->disp, "L0", bad);
    put_data(file, "/static/rotation", H5T_NATIVE_DOUBLE, n, 1, st->rot, "rad", bad);
    put_data(file, "/static/contacts/i", H5T_NATIVE_INT, st->nct, 1, st->ci, NULL, bad);
    put_data(file, "/static/contacts/j", H5T_NATIVE_INT, st->nct, 1, st->cj, NULL, bad);
    put_data(file, "/static/contacts/dfn", H5T_NATIVE_DOUBLE, st->nct, 1, st->dfn, "p0 L0", bad);
    put_data(file, "/static/contacts/dft", H5T_NATIVE_DOUBLE, st->nct, 1, st->dft, "p0 L0", bad);
    put_data(file, "/static/unstable_ids", H5T_NATIVE_INT, st->unstable, 1, st->unstable_ids, NULL,
             bad);
    hid_t g = open_group(file, "/static", bad);
    put_text(g, "sliding", st->sliding, bad);
    const struct {
        const char *name;
        int v;
    } ints[] = {{"grains_kept", st->kept},         {"rattlers", st->rattlers},
                {"floating", st->floating},        {"free_rotations", st->free_rotations},
                {"wall_unknown", st->wall_unknown}, {"iterations", st->iterations},
                {"unstable", st->unstable}};
    for (size_t k = 0; k < sizeof ints / sizeof ints[0]; k++)
        put_attr(g, ints[k].name, H5T_NATIVE_INT, 0, NULL, &ints[k].v, bad);
    const struct {
        const char *name;
        long v;
    } longs[] = {{"contacts", st->contacts}, {"contacts_kept", st->contacts_kept},
                 {"sliding_contacts", st->sliding_contacts}, {"nnz_K", st->nnz_k},
                 {"nnz_L", st->nnz_l}};
    for (size_t k = 0; k < sizeof longs / sizeof longs[0]; k++)
        put_attr(g, longs[k].name, H5T_NATIVE_LONG, 0, NULL, &longs[k].v, bad);
    put_double(g, "residual", st->residual, bad);
    put_double(g, "assemble_s", st->assemble_s, bad);
    put_double(g, "factor_s", st->factor_s, bad);
    put_double(g, "solve_s", st->solve_s, bad);
    put_double(g, "wall_dx", st->wall_dx, bad);
    close_group(g);
}

/* ---- XDMF sidecar ----------------------------------------------------- */

/* Writes the sidecar to xtmp, naming the response file by the base name of
 * its final path (the two lie side by side). Returns 0, or -1. */
static int xdmf_write(const char *xtmp, const char *path, const response *rp)
{
    FILE *f = fopen(xtmp, "w");
    if (!f)
        return -1;
    const char *slash = strrchr(path, '/');
    const char *h5 = slash ? slash + 1 : path;
    const int n = rp->n;
    fputs("<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
          "<Xdmf Version=\"2.0\">\n  <Domain>\n    <Grid Name=\"response\" GridType=\"Uniform\">\n",
          f);
    fprintf(f, "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%d\" "
               "NodesPerElement=\"1\"/>\n", n);
    /* XY: the reader puts z = 0, as for the run's sidecar (h5out.c). */
    fputs("      <Geometry GeometryType=\"XY\">\n", f);
    h5out_xdmf_data(f, h5, "/response/position", n, 2, "Float");
    fputs("      </Geometry>\n", f);
    h5out_xdmf_attr(f, h5, "dsigma", "Tensor6", "Node", "/response/dstress_tensor6", n, 6, -1,
                    "Float");
    const char *comp[3] = {"dsigma_xx", "dsigma_yy", "dsigma_xy"};
    for (int k = 0; k < 3; k++)
        h5out_xdmf_attr(f, h5, comp[k], "Scalar", "Node", "/response/dstress", n, 3, k, "Float");
    h5out_xdmf_attr(f, h5, "radius", "Scalar", "Node", "/response/radius", n, 1, -1, "Float");
    h5out_xdmf_attr(f, h5, "C", "Scalar", "Node", "/response/in_C", n, 1, -1, "UChar");
    h5out_xdmf_attr(f, h5, "inside", "Scalar", "Node", "/response/inside", n, 1, -1, "UChar");
    if (rp->stat)
        h5out_xdmf_attr(f, h5, "kept", "Scalar", "Node", "/static/kept", n, 1, -1, "UChar");
    fputs("    </Grid>\n  </Domain>\n</Xdmf>\n", f);
    return (ferror(f) | fclose(f)) ? -1 : 0;
}

/* Writes PATH.tmp, then renames it over PATH. */
int response_write(const char *path, const response *rp, char *err, int errlen)
{
    const inclusion *inc = rp->inc;
    const int n = rp->n;
    char *tmp = util_alloc(strlen(path) + 8, 1);
    sprintf(tmp, "%s.tmp", path);
    hid_t file = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) {
        snprintf(err, (size_t)errlen, "cannot create '%s'", tmp);
        util_free(tmp);
        return -1;
    }
    int bad = 0;
    int *id = util_alloc((size_t)n, sizeof(int));
    double *x = util_alloc((size_t)n, sizeof(double)), *y = util_alloc((size_t)n, sizeof(double));
    double *ds = util_alloc(3 * (size_t)n, sizeof(double));
    double *t6 = util_alloc(6 * (size_t)n, sizeof(double));
    unsigned char *in = util_alloc((size_t)n, 1), *in_c = util_alloc((size_t)n, 1);
    for (int k = 0; k < n; k++) {
        id[k] = k;
        x[k] = rp->pos0[2 * k] - inc->cx;
        y[k] = rp->pos0[2 * k + 1] - inc->cy;
        in[k] = x[k] * x[k] + y[k] * y[k] < inc->R * inc->R;
    }
    for (long k = 0; k < 3 * (long)n; k++)
        ds[k] = rp->st1[k] - rp->st0[k];
    /* XDMF's Tensor6 order: xx, xy, xz, yy, yz, zz; a 2-D stress has no z terms. */
    for (long k = 0; k < n; k++) {
        const double *d = ds + 3 * k;
        double *t = t6 + 6 * k;
        t[0] = d[0];
        t[1] = d[2];
        t[3] = d[1];
        t[2] = t[4] = t[5] = 0.0;
    }
    /* The grains the inclusion acts on: both of every pair of C. */
    memset(in_c, 0, (size_t)n);
    for (int k = 0; k < inc->nc; k++)
        in_c[inc->in_id[k]] = in_c[inc->out_id[k]] = 1;
    put_data(file, "/response/id", H5T_NATIVE_INT, n, 1, id, NULL, &bad);
    put_data(file, "/response/x", H5T_NATIVE_DOUBLE, n, 1, x, "L0", &bad);
    put_data(file, "/response/y", H5T_NATIVE_DOUBLE, n, 1, y, "L0", &bad);
    put_data(file, "/response/radius", H5T_NATIVE_DOUBLE, n, 1, rp->radius, "L0", &bad);
    put_data(file, "/response/position", H5T_NATIVE_DOUBLE, n, 2, rp->pos0, "L0", &bad);
    put_data(file, "/response/stress0", H5T_NATIVE_DOUBLE, n, 3, rp->st0, "p0", &bad);
    put_data(file, "/response/stress1", H5T_NATIVE_DOUBLE, n, 3, rp->st1, "p0", &bad);
    put_data(file, "/response/dstress", H5T_NATIVE_DOUBLE, n, 3, ds, "p0", &bad);
    put_data(file, "/response/inside", H5T_NATIVE_UCHAR, n, 1, in, NULL, &bad);
    put_data(file, "/response/dstress_tensor6", H5T_NATIVE_DOUBLE, n, 6, t6, "p0", &bad);
    put_data(file, "/response/in_C", H5T_NATIVE_UCHAR, n, 1, in_c, NULL, &bad);
    put_data(file, "/inclusion/i", H5T_NATIVE_INT, inc->nc, 1, inc->in_id, NULL, &bad);
    put_data(file, "/inclusion/j", H5T_NATIVE_INT, inc->nc, 1, inc->out_id, NULL, &bad);
    put_data(file, "/inclusion/xo", H5T_NATIVE_DOUBLE, inc->nc, 2, inc->xo, "L0", &bad);
    put_data(file, "/inclusion/n", H5T_NATIVE_DOUBLE, inc->nc, 2, inc->n, NULL, &bad);
    put_data(file, "/inclusion/force", H5T_NATIVE_DOUBLE, inc->nc, 2, inc->f, "p0 L0", &bad);
    util_free(id);
    util_free(x);
    util_free(y);
    util_free(ds);
    util_free(t6);
    util_free(in);
    util_free(in_c);
    hid_t ig = open_group(file, "/inclusion", &bad);
    put_attr(ig, "dropped", H5T_NATIVE_INT, 0, NULL, &inc->dropped, &bad);
    close_group(ig);
    hid_t gr = open_group(file, "/response", &bad);
    put_double(gr, "alpha", rp->alpha, &bad);
    put_sym(gr, "sigma_star", inc->sigma, &bad);
    put_double(gr, "R", inc->R, &bad);
    hsize_t two = 2;
    double centre[2] = {inc->cx, inc->cy};
    put_attr(gr, "centre", H5T_NATIVE_DOUBLE, 1, &two, centre, &bad);
    put_double(gr, "r_mean", rp->r_mean, &bad);
    put_attr(gr, "n_C", H5T_NATIVE_INT, 0, NULL, &inc->nc, &bad);
    put_sym(gr, "M", inc->M, &bad);
    put_sym(gr, "D", inc->D, &bad);
    put_double(gr, "check_residual", inc->residual, &bad);
    put_double(gr, "phi", rp->phi, &bad);
    put_double(gr, "eps_yy", rp->sv->eps_yy, &bad);
    put_double(gr, "mu", rp->mu, &bad);
    put_double(gr, "t_ramp", rp->t_ramp, &bad);
    put_double(gr, "t_hold", rp->t_hold, &bad);
    put_attr(gr, "n", H5T_NATIVE_INT, 0, NULL, &n, &bad);
    put_double(gr, "p0", rp->p0, &bad);
    put_attr(gr, "frame", H5T_NATIVE_LONG, 0, NULL, &rp->sv->frame, &bad);
    put_attr(gr, "step", H5T_NATIVE_LONG, 0, NULL, &rp->sv->st.step, &bad);
    put_attr(gr, "steps", H5T_NATIVE_LONG, 0, NULL, &rp->steps, &bad);
    put_text(gr, "source", rp->source, &bad);
    put_double(gr, "rate_factor", rp->c->cfg.inclusion.rate_factor, &bad);
    put_text(gr, "method", rp->method, &bad);
    close_group(gr);
    if (rp->stat)
        static_group(file, rp, &bad);
    hid_t pg = H5Gcreate2(file, "/parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    h5out_meta meta = cli_meta(rp->c);
    put_text(pg, "config", meta.config, &bad);
    put_text(pg, "command", meta.command, &bad);
    put_text(pg, "version", meta.version, &bad);
    put_text(pg, "git", meta.git, &bad);
    put_text(pg, "compiler", meta.compiler, &bad);
    put_text(pg, "flags", meta.flags, &bad);
    put_text(pg, "cpu", meta.cpu, &bad);
    put_attr(pg, "threads", H5T_NATIVE_INT, 0, NULL, &meta.threads, &bad);
    long seed = (long)meta.seed;
    put_attr(pg, "seed", H5T_NATIVE_LONG, 0, NULL, &seed, &bad);
    H5Gclose(pg);
    if (H5Fclose(file) < 0)
        bad = 1;
    /* The sidecar is made before the file is renamed and renamed just after
     * it, naming the final file: a failure leaves the earlier pair. */
    char *xdmf = cli_sibling(path, ".xdmf");
    char *xtmp = util_alloc(strlen(xdmf) + 8, 1);
    sprintf(xtmp, "%s.tmp", xdmf);
    int rc = 0;
    if (!bad && xdmf_write(xtmp, path, rp) != 0) {
        snprintf(err, (size_t)errlen, "cannot write '%s'", xtmp);
        rc = -1;
    } else if (bad || rename(tmp, path) != 0) {
        snprintf(err, (size_t)errlen, "cannot write '%s'", path);
        rc = -1;
    } else if (rename(xtmp, xdmf) != 0) {
        snprintf(err, (size_t)errlen, "'%s' written, but its sidecar cannot be renamed to '%s': %s",
                 path, xdmf, strerror(errno));
        rc = -1;
    }
    if (rc) {
        remove(tmp);
        remove(xtmp);
    }
    util_free(tmp);
    util_free(xtmp);
    util_free(xdmf);
    return rc;
}
