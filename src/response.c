/* response.c: the response file and its XDMF sidecar (layout in response.h). */
#include "response.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <hdf5.h>

#include "h5io.h"
#include "util.h"

/* The /static group of a static response. */
static void static_group(hid_t file, const response *rp, int *bad)
{
    const response_static *st = rp->stat;
    const int n = rp->n;
    h5io_dset_write(file, "/static/kept", H5IO_UCHAR, n, 1, st->kept_mask, NULL, bad);
    h5io_dset_write(file, "/static/displacement", H5IO_DOUBLE, n, 2, st->disp, "L0", bad);
    h5io_dset_write(file, "/static/rotation", H5IO_DOUBLE, n, 1, st->rot, "rad", bad);
    h5io_dset_write(file, "/static/contacts/i", H5IO_INT, st->nct, 1, st->ci, NULL, bad);
    h5io_dset_write(file, "/static/contacts/j", H5IO_INT, st->nct, 1, st->cj, NULL, bad);
    h5io_dset_write(file, "/static/contacts/dfn", H5IO_DOUBLE, st->nct, 1, st->dfn, "p0 L0", bad);
    h5io_dset_write(file, "/static/contacts/dft", H5IO_DOUBLE, st->nct, 1, st->dft, "p0 L0", bad);
    h5io_dset_write(file, "/static/unstable_ids", H5IO_INT, st->unstable, 1, st->unstable_ids, NULL,
             bad);
    hid_t g = h5io_group_open(file, "/static", bad);
    h5io_attr_text(g, "sliding", st->sliding, bad);
    const struct {
        const char *name;
        int v;
    } ints[] = {{"grains_kept", st->kept},         {"rattlers", st->rattlers},
                {"floating", st->floating},        {"free_rotations", st->free_rotations},
                {"wall_unknown", st->wall_unknown}, {"iterations", st->iterations},
                {"unstable", st->unstable}};
    for (size_t k = 0; k < sizeof ints / sizeof ints[0]; k++)
        h5io_attr(g, ints[k].name, H5IO_INT, 0, NULL, &ints[k].v, bad);
    const struct {
        const char *name;
        long v;
    } longs[] = {{"contacts", st->contacts}, {"contacts_kept", st->contacts_kept},
                 {"sliding_contacts", st->sliding_contacts}, {"nnz_K", st->nnz_k},
                 {"nnz_L", st->nnz_l}};
    for (size_t k = 0; k < sizeof longs / sizeof longs[0]; k++)
        h5io_attr(g, longs[k].name, H5IO_LONG, 0, NULL, &longs[k].v, bad);
    h5io_attr_double(g, "residual", st->residual, bad);
    h5io_attr_double(g, "assemble_s", st->assemble_s, bad);
    h5io_attr_double(g, "factor_s", st->factor_s, bad);
    h5io_attr_double(g, "solve_s", st->solve_s, bad);
    h5io_attr_double(g, "wall_dx", st->wall_dx, bad);
    h5io_group_close(g);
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
    char *tmp = util_tmp_path(path);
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
    h5io_dset_write(file, "/response/id", H5IO_INT, n, 1, id, NULL, &bad);
    h5io_dset_write(file, "/response/x", H5IO_DOUBLE, n, 1, x, "L0", &bad);
    h5io_dset_write(file, "/response/y", H5IO_DOUBLE, n, 1, y, "L0", &bad);
    h5io_dset_write(file, "/response/radius", H5IO_DOUBLE, n, 1, rp->radius, "L0", &bad);
    h5io_dset_write(file, "/response/position", H5IO_DOUBLE, n, 2, rp->pos0, "L0", &bad);
    h5io_dset_write(file, "/response/stress0", H5IO_DOUBLE, n, 3, rp->st0, "p0", &bad);
    h5io_dset_write(file, "/response/stress1", H5IO_DOUBLE, n, 3, rp->st1, "p0", &bad);
    h5io_dset_write(file, "/response/dstress", H5IO_DOUBLE, n, 3, ds, "p0", &bad);
    h5io_dset_write(file, "/response/inside", H5IO_UCHAR, n, 1, in, NULL, &bad);
    h5io_dset_write(file, "/response/dstress_tensor6", H5IO_DOUBLE, n, 6, t6, "p0", &bad);
    h5io_dset_write(file, "/response/in_C", H5IO_UCHAR, n, 1, in_c, NULL, &bad);
    h5io_dset_write(file, "/inclusion/i", H5IO_INT, inc->nc, 1, inc->in_id, NULL, &bad);
    h5io_dset_write(file, "/inclusion/j", H5IO_INT, inc->nc, 1, inc->out_id, NULL, &bad);
    h5io_dset_write(file, "/inclusion/xo", H5IO_DOUBLE, inc->nc, 2, inc->xo, "L0", &bad);
    h5io_dset_write(file, "/inclusion/n", H5IO_DOUBLE, inc->nc, 2, inc->n, NULL, &bad);
    h5io_dset_write(file, "/inclusion/force", H5IO_DOUBLE, inc->nc, 2, inc->f, "p0 L0", &bad);
    util_free(id);
    util_free(x);
    util_free(y);
    util_free(ds);
    util_free(t6);
    util_free(in);
    util_free(in_c);
    hid_t ig = h5io_group_open(file, "/inclusion", &bad);
    h5io_attr(ig, "dropped", H5IO_INT, 0, NULL, &inc->dropped, &bad);
    h5io_group_close(ig);
    hid_t gr = h5io_group_open(file, "/response", &bad);
    h5io_attr_double(gr, "alpha", rp->alpha, &bad);
    h5io_attr_sym(gr, "sigma_star", inc->sigma, &bad);
    h5io_attr_double(gr, "R", inc->R, &bad);
    hsize_t two = 2;
    double centre[2] = {inc->cx, inc->cy};
    h5io_attr(gr, "centre", H5IO_DOUBLE, 1, &two, centre, &bad);
    h5io_attr_double(gr, "r_mean", rp->r_mean, &bad);
    h5io_attr(gr, "n_C", H5IO_INT, 0, NULL, &inc->nc, &bad);
    h5io_attr_sym(gr, "M", inc->M, &bad);
    h5io_attr_sym(gr, "D", inc->D, &bad);
    h5io_attr_double(gr, "check_residual", inc->residual, &bad);
    h5io_attr_double(gr, "phi", rp->phi, &bad);
    h5io_attr_double(gr, "eps_yy", rp->sv->eps_yy, &bad);
    h5io_attr_double(gr, "mu", rp->mu, &bad);
    h5io_attr_double(gr, "t_ramp", rp->t_ramp, &bad);
    h5io_attr_double(gr, "t_hold", rp->t_hold, &bad);
    h5io_attr(gr, "n", H5IO_INT, 0, NULL, &n, &bad);
    h5io_attr_double(gr, "p0", rp->p0, &bad);
    h5io_attr(gr, "frame", H5IO_LONG, 0, NULL, &rp->sv->frame, &bad);
    h5io_attr(gr, "step", H5IO_LONG, 0, NULL, &rp->sv->st.step, &bad);
    h5io_attr(gr, "steps", H5IO_LONG, 0, NULL, &rp->steps, &bad);
    h5io_attr_text(gr, "source", rp->source, &bad);
    h5io_attr_double(gr, "rate_factor", rp->c->cfg.inclusion.rate_factor, &bad);
    h5io_attr_text(gr, "method", rp->method, &bad);
    h5io_group_close(gr);
    if (rp->stat)
        static_group(file, rp, &bad);
    hid_t pg = H5Gcreate2(file, "/parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    h5out_meta meta = cli_meta(rp->c);
    h5io_attr_text(pg, "config", meta.config, &bad);
    h5io_attr_text(pg, "command", meta.command, &bad);
    h5io_attr_text(pg, "version", meta.version, &bad);
    h5io_attr_text(pg, "git", meta.git, &bad);
    h5io_attr_text(pg, "compiler", meta.compiler, &bad);
    h5io_attr_text(pg, "flags", meta.flags, &bad);
    h5io_attr_text(pg, "cpu", meta.cpu, &bad);
    h5io_attr(pg, "threads", H5IO_INT, 0, NULL, &meta.threads, &bad);
    long seed = (long)meta.seed;
    h5io_attr(pg, "seed", H5IO_LONG, 0, NULL, &seed, &bad);
    H5Gclose(pg);
    if (H5Fclose(file) < 0)
        bad = 1;
    /* The sidecar is made before the file is renamed and renamed just after
     * it, naming the final file: a failure leaves the earlier pair. */
    char *xdmf = cli_sibling(path, ".xdmf");
    char *xtmp = util_tmp_path(xdmf);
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
