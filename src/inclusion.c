/* inclusion.c: the active inclusion, the twin runs, the response file.
 *
 * `eshelby inclusion` restores a snapshot of a biaxial run twice: twin 0
 * continues the loading; twin 1 does the same with the inclusion's forces
 * ramped on over t_ramp and held for t_hold. Both run the same number of
 * steps with the same code, so with alpha* = 0 they are bitwise identical.
 * The per-grain Love stresses of both at the end, and their difference, go
 * to the response file (layout below, read by `eshelby analyze`). */
#define _POSIX_C_SOURCE 200809L
#include "inclusion.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "cli.h"
#include "forces.h"
#include "h5in.h"
#include "stress.h"
#include "timestep.h"
#include "util.h"

/* ---- V, C and F* ---------------------------------------------------------- */

typedef struct {
    int id, at; /* id and storage index */
} cand;

static int by_id(const void *a, const void *b)
{
    const cand *p = a, *q = b;
    return (p->id > q->id) - (p->id < q->id);
}

int inclusion_build(inclusion *inc, const sim *s, double R, double dx0, double dy0, double gap,
                    const double sigma[3], char *err, int errlen)
{
    memset(inc, 0, sizeof *inc);
    const grains *g = &s->g;
    const double cx = 0.5 * (s->walls[WALL_LEFT].pos + s->walls[WALL_RIGHT].pos) + dx0;
    const double cy = 0.5 * (s->walls[WALL_BOTTOM].pos + s->walls[WALL_TOP].pos) + dy0;
    inc->cx = cx;
    inc->cy = cy;
    inc->R = R;
    memcpy(inc->sigma, sigma, sizeof inc->sigma);
    /* Grains that can belong to a pair of C, in id order. */
    const double reach = R + 2.0 * s->m.r_max + gap;
    int nc = 0, cap = 256;
    cand *cd = util_alloc((size_t)cap, sizeof(cand));
    for (int i = 0; i < g->n; i++) {
        double dx = g->x[i] - cx, dy = g->y[i] - cy;
        if (dx * dx + dy * dy < reach * reach) {
            if (nc == cap) {
                cd = util_realloc(cd, (size_t)cap, (size_t)2 * cap, sizeof(cand));
                cap *= 2;
            }
            cd[nc++] = (cand){g->id[i], i};
        }
    }
    qsort(cd, (size_t)nc, sizeof(cand), by_id);
    /* Pairs (inside, outside) by inside id, then outside id. */
    int np = 0, pcap = 256;
    int *pi = util_alloc((size_t)pcap, sizeof(int)), *pj = util_alloc((size_t)pcap, sizeof(int));
    for (int a = 0; a < nc; a++) {
        int i = cd[a].at;
        double xi = g->x[i] - cx, yi = g->y[i] - cy;
        if (!(xi * xi + yi * yi < R * R))
            continue;
        for (int b = 0; b < nc; b++) {
            int j = cd[b].at;
            double xj = g->x[j] - cx, yj = g->y[j] - cy;
            if (xj * xj + yj * yj < R * R)
                continue;
            double dx = xj - xi, dy = yj - yi;
            if (sqrt(dx * dx + dy * dy) - g->r[i] - g->r[j] >= gap)
                continue;
            if (np == pcap) {
                pi = util_realloc(pi, (size_t)pcap, (size_t)2 * pcap, sizeof(int));
                pj = util_realloc(pj, (size_t)pcap, (size_t)2 * pcap, sizeof(int));
                pcap *= 2;
            }
            pi[np] = i;
            pj[np] = j;
            np++;
        }
    }
    util_free(cd);
    inc->nc = np;
    inc->in_id = util_alloc((size_t)np + 1, sizeof(int));
    inc->out_id = util_alloc((size_t)np + 1, sizeof(int));
    inc->xo = util_alloc(2 * (size_t)np + 1, sizeof(double));
    inc->n = util_alloc(2 * (size_t)np + 1, sizeof(double));
    inc->f = util_alloc(2 * (size_t)np + 1, sizeof(double));
    double M[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < np; k++) {
        int i = pi[k], j = pj[k];
        inc->in_id[k] = g->id[i];
        inc->out_id[k] = g->id[j];
        /* |p_i + t d| = R on the segment, p relative to the centre: the root
         * in [0, 1], since p_i is inside and p_j outside. */
        double px = g->x[i] - cx, py = g->y[i] - cy;
        double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i];
        double qa = dx * dx + dy * dy, qb = 2.0 * (px * dx + py * dy), qc = px * px + py * py - R * R;
        double t = (-qb + sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa);
        double ox = px + t * dx, oy = py + t * dy;
        inc->xo[2 * k] = cx + ox;
        inc->xo[2 * k + 1] = cy + oy;
        double nx = ox / R, ny = oy / R;
        inc->n[2 * k] = nx;
        inc->n[2 * k + 1] = ny;
        M[0] += nx * nx;
        M[1] += ny * ny;
        M[2] += nx * ny;
    }
    memcpy(inc->M, M, sizeof M);
    double det = M[0] * M[1] - M[2] * M[2];
    if (np < 3 || !(det > 1e-12 * (M[0] + M[1]) * (M[0] + M[1]))) {
        snprintf(err, (size_t)errlen,
                 "the set C has %d pairs and M is singular: R = %g L0 is too small for these grains",
                 np, R);
        util_free(pi);
        util_free(pj);
        return -1;
    }
    /* F* = pi R sigma* M^{-1} n, M^{-1} on the right of sigma*. */
    double Mi[3] = {M[1] / det, M[0] / det, -M[2] / det};
    double A[4] = {sigma[0] * Mi[0] + sigma[2] * Mi[2], sigma[0] * Mi[2] + sigma[2] * Mi[1],
                   sigma[2] * Mi[0] + sigma[1] * Mi[2], sigma[2] * Mi[2] + sigma[1] * Mi[1]};
    double S[4] = {0, 0, 0, 0}, D[3] = {0, 0, 0};
    for (int k = 0; k < np; k++) {
        double nx = inc->n[2 * k], ny = inc->n[2 * k + 1];
        double fx = ESH_PI * R * (A[0] * nx + A[1] * ny);
        double fy = ESH_PI * R * (A[2] * nx + A[3] * ny);
        inc->f[2 * k] = fx;
        inc->f[2 * k + 1] = fy;
        S[0] += fx * nx;
        S[1] += fx * ny;
        S[2] += fy * nx;
        S[3] += fy * ny;
        int i = pi[k], j = pj[k];
        double bx = g->x[j] - g->x[i], by = g->y[j] - g->y[i];
        D[0] += fx * bx;
        D[1] += fy * by;
        D[2] += 0.5 * (fx * by + fy * bx);
    }
    util_free(pi);
    util_free(pj);
    memcpy(inc->D, D, sizeof D);
    double scale = fmax(fabs(sigma[0]), fmax(fabs(sigma[1]), fabs(sigma[2])));
    double want[4] = {sigma[0], sigma[2], sigma[2], sigma[1]}, res = 0.0;
    for (int c = 0; c < 4; c++)
        res = fmax(res, fabs(S[c] / (ESH_PI * R) - want[c]));
    inc->residual = scale > 0.0 ? res / scale : res;
    return 0;
}

void inclusion_destroy(inclusion *inc)
{
    util_free(inc->in_id);
    util_free(inc->out_id);
    util_free(inc->xo);
    util_free(inc->n);
    util_free(inc->f);
    memset(inc, 0, sizeof *inc);
}

void inclusion_apply(const inclusion *inc, sim *s, double t0, double ramp)
{
    grains *g = &s->g;
    grains_set_external(g);
    int *at = util_alloc((size_t)g->n, sizeof(int));
    for (int i = 0; i < g->n; i++) {
        at[g->id[i]] = i;
        g->ex[i] = g->ey[i] = 0.0;
    }
    /* In pair order: a grain of several pairs sums its forces in that order. */
    for (int k = 0; k < inc->nc; k++) {
        int i = at[inc->in_id[k]], j = at[inc->out_id[k]];
        g->ex[j] += inc->f[2 * k];
        g->ey[j] += inc->f[2 * k + 1];
        g->ex[i] -= inc->f[2 * k];
        g->ey[i] -= inc->f[2 * k + 1];
    }
    util_free(at);
    s->ext_t0 = t0;
    s->ext_ramp = ramp;
}

/* ---- the saved state ------------------------------------------------------ */

/* A snapshot of a biaxial run, with what restoring it needs beyond h5in_state. */
typedef struct {
    h5in_state st;
    long frame;
    double eps_yy;       /* at the snapshot */
    double v_right;      /* right-wall velocity [L0/T0] */
    double h0;           /* height at the start of the loading [L0] */
    long nc;             /* contacts of the snapshot */
    int *ci, *cj;
    double *xi;          /* spring along t = (-n_y, n_x) [L0] */
} saved_state;

static void saved_free(saved_state *sv)
{
    h5in_free(&sv->st);
    util_free(sv->ci);
    util_free(sv->cj);
    util_free(sv->xi);
    memset(sv, 0, sizeof *sv);
}

/* Row of the time series at `step` (rows are sorted by step), or -1. */
static long row_at(const long *rs, long nr, long step)
{
    long lo = 0, hi = nr - 1;
    while (lo <= hi) {
        long mid = (lo + hi) / 2;
        if (rs[mid] == step)
            return mid;
        if (rs[mid] < step)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

static int cmp_double(const void *a, const void *b)
{
    double p = *(const double *)a, q = *(const double *)b;
    return (p > q) - (p < q);
}

/* Chooses the snapshot: `frame` if >= 0, else the one nearest eps (when quiet,
 * the nearest whose kinetic energy is at most the median of the `window`
 * snapshots around it: no kinetic-energy peak). */
static int saved_load(saved_state *sv, const char *path, long frame, double eps, int quiet,
                      int window, char *err, int errlen)
{
    memset(sv, 0, sizeof *sv);
    long nf, nr, n2, n3, n4;
    long *fs = h5in_read_range(path, "/particles/grains/position/step", H5IN_LONG, 0, -1, &nf, err, errlen);
    long *rs = fs ? h5in_read_range(path, "/observables/step", H5IN_LONG, 0, -1, &nr, err, errlen) : NULL;
    double *re = rs ? h5in_read_range(path, "/observables/eps_yy/value", H5IN_DOUBLE, 0, -1, &n2, err, errlen) : NULL;
    double *rk = re ? h5in_read_range(path, "/observables/ke_trans/value", H5IN_DOUBLE, 0, -1, &n3, err, errlen) : NULL;
    double *rv = rk ? h5in_read_range(path, "/observables/v_right/value", H5IN_DOUBLE, 0, -1, &n4, err, errlen) : NULL;
    int rc = -1;
    double *fe = NULL, *fk = NULL;
    if (!rv)
        goto out;
    if (nf < 1) {
        snprintf(err, (size_t)errlen, "'%s' holds no snapshot", path);
        goto out;
    }
    fe = util_alloc((size_t)nf, sizeof(double));
    fk = util_alloc((size_t)nf, sizeof(double));
    for (long f = 0; f < nf; f++) {
        long r = row_at(rs, nr, fs[f]);
        if (r < 0) {
            snprintf(err, (size_t)errlen, "'%s': snapshot %ld (step %ld) has no time-series row; is it "
                                          "an eshelby biaxial output?", path, f, fs[f]);
            goto out;
        }
        fe[f] = re[r];
        fk[f] = rk[r];
    }
    if (frame >= nf) {
        snprintf(err, (size_t)errlen, "'%s' has %ld snapshots (0 .. %ld); --frame %ld asked", path,
                 nf, nf - 1, frame);
        goto out;
    }
    if (frame < 0) {
        /* Snapshots by distance from eps; the first quiet one wins. */
        long best = -1;
        double bestd = INFINITY;
        double *win = util_alloc((size_t)window + 1, sizeof(double));
        for (long f = 0; f < nf; f++) {
            double d = fabs(fe[f] - eps);
            if (d >= bestd)
                continue;
            if (quiet) {
                long a = f - window / 2, b;
                a = a < 0 ? 0 : a;
                b = a + window > nf ? nf : a + window;
                a = b - window < 0 ? 0 : b - window;
                int m = 0;
                for (long q = a; q < b; q++)
                    win[m++] = fk[q];
                qsort(win, (size_t)m, sizeof(double), cmp_double);
                if (fk[f] > win[m / 2])
                    continue;
            }
            best = f;
            bestd = d;
        }
        util_free(win);
        frame = best;
    }
    sv->frame = frame;
    sv->eps_yy = fe[frame];
    sv->v_right = rv[row_at(rs, nr, fs[frame])];
    h5in_state first;
    if (h5in_read(path, 0, &first, err, errlen))
        goto out;
    sv->h0 = first.walls[WALL_TOP] - first.walls[WALL_BOTTOM];
    h5in_free(&first);
    if (h5in_read(path, frame, &sv->st, err, errlen))
        goto out;
    long no, got;
    long *off = h5in_read_range(path, "/contacts/offset", H5IN_LONG, frame, 2, &no, err, errlen);
    if (!off)
        goto out;
    sv->nc = off[1] - off[0];
    sv->ci = h5in_read_range(path, "/contacts/i", H5IN_INT, off[0], sv->nc, &got, err, errlen);
    sv->cj = sv->ci ? h5in_read_range(path, "/contacts/j", H5IN_INT, off[0], sv->nc, &got, err, errlen) : NULL;
    sv->xi = sv->cj ? h5in_read_range(path, "/contacts/xi", H5IN_DOUBLE, off[0], sv->nc, &got, err, errlen) : NULL;
    util_free(off);
    if (!sv->xi)
        goto out;
    rc = 0;
out:
    util_free(fs);
    util_free(rs);
    util_free(re);
    util_free(rk);
    util_free(rv);
    util_free(fe);
    util_free(fk);
    if (rc)
        saved_free(sv);
    return rc;
}

/* Loads the springs of the snapshot into the list's history, by ids. */
static void springs_to_history(sim *s, const saved_state *sv)
{
    neigh *nl = &s->nl;
    const grains *g = &s->g;
    int n = g->n;
    double *px = util_alloc((size_t)n, sizeof(double)), *py = util_alloc((size_t)n, sizeof(double));
    for (int i = 0; i < n; i++) {
        px[g->id[i]] = g->x[i];
        py[g->id[i]] = g->y[i];
    }
    memset(nl->h_start, 0, ((size_t)n + 1) * sizeof(int));
    for (long k = 0; k < sv->nc; k++)
        nl->h_start[sv->ci[k] + 1]++;
    util_scan(nl->h_start, n);
    long nh = sv->nc;
    neigh_reserve_history(nl, (int)nh);
    /* Contacts are sorted by (i, j): each owner's partners come in id order. */
    for (long k = 0; k < nh; k++) {
        int i = sv->ci[k], j = sv->cj[k];
        double dx = px[j] - px[i], dy = py[j] - py[i], d = sqrt(dx * dx + dy * dy);
        double nx = dx / d, ny = dy / d;
        nl->h_partner[k] = j;
        nl->h_xix[k] = -sv->xi[k] * ny;
        nl->h_xiy[k] = sv->xi[k] * nx;
    }
    util_free(px);
    util_free(py);
}

/* Restores the snapshot into a new sim, loading continuing at top_speed. */
static int twin_make(sim *s, const cli *c, const saved_state *sv, double top_speed)
{
    params p = c->cfg.p;
    p.n = sv->st.n;
    p.top_mode = WALL_VELOCITY;
    p.top_speed = top_speed;
    p.damp_global = 0.0;
    sim_init(s, &p);
    h5in_to_grains(&sv->st, &s->g);
    char msg[256];
    if (sim_derive(s, msg, sizeof msg)) {
        fprintf(stderr, "eshelby inclusion: %s\n", msg);
        return 2;
    }
    sim_setup_walls(s);
    for (int k = 0; k < WALL_COUNT; k++)
        s->walls[k].pos = sv->st.walls[k];
    s->walls[WALL_RIGHT].vel = sv->v_right;
    s->step = sv->st.step;
    s->t = sv->st.time;
    /* The forces need the springs, and computing them advances the springs by
     * a step: restore the snapshot's springs again afterwards. */
    springs_to_history(s, sv);
    sim_rebuild_from_history(s);
    forces_compute(s);
    springs_to_history(s, sv);
    sim_rebuild_from_history(s);
    return 0;
}

/* ---- the response file ---------------------------------------------------- */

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

typedef struct {
    const inclusion *inc;
    const saved_state *sv;
    const cli *c;
    const sim *s0;          /* a twin, for n, radii and constants */
    const double *pos0;     /* positions of twin 0 at the end, by id, 2 n [L0] */
    const double *st0, *st1; /* per-grain stresses by id, 3 n */
    double alpha, phi, t_ramp, t_hold;
    long steps;
    const char *source;
} response;

/* Writes PATH.tmp, then renames it: a response file is whole or absent. */
static int response_write(const char *path, const response *rp, char *err, int errlen)
{
    const sim *s = rp->s0;
    const grains *g = &s->g;
    const inclusion *inc = rp->inc;
    const int n = g->n;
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
    double *rad = util_alloc((size_t)n, sizeof(double)), *ds = util_alloc(3 * (size_t)n, sizeof(double));
    unsigned char *in = util_alloc((size_t)n, 1);
    for (int i = 0; i < n; i++) {
        int k = g->id[i];
        id[k] = k;
        x[k] = rp->pos0[2 * k] - inc->cx;
        y[k] = rp->pos0[2 * k + 1] - inc->cy;
        rad[k] = g->r[i];
        in[k] = x[k] * x[k] + y[k] * y[k] < inc->R * inc->R;
    }
    for (long k = 0; k < 3 * (long)n; k++)
        ds[k] = rp->st1[k] - rp->st0[k];
    put_data(file, "/response/id", H5T_NATIVE_INT, n, 1, id, NULL, &bad);
    put_data(file, "/response/x", H5T_NATIVE_DOUBLE, n, 1, x, "L0", &bad);
    put_data(file, "/response/y", H5T_NATIVE_DOUBLE, n, 1, y, "L0", &bad);
    put_data(file, "/response/radius", H5T_NATIVE_DOUBLE, n, 1, rad, "L0", &bad);
    put_data(file, "/response/position", H5T_NATIVE_DOUBLE, n, 2, rp->pos0, "L0", &bad);
    put_data(file, "/response/stress0", H5T_NATIVE_DOUBLE, n, 3, rp->st0, "p0", &bad);
    put_data(file, "/response/stress1", H5T_NATIVE_DOUBLE, n, 3, rp->st1, "p0", &bad);
    put_data(file, "/response/dstress", H5T_NATIVE_DOUBLE, n, 3, ds, "p0", &bad);
    put_data(file, "/response/inside", H5T_NATIVE_UCHAR, n, 1, in, NULL, &bad);
    put_data(file, "/inclusion/i", H5T_NATIVE_INT, inc->nc, 1, inc->in_id, NULL, &bad);
    put_data(file, "/inclusion/j", H5T_NATIVE_INT, inc->nc, 1, inc->out_id, NULL, &bad);
    put_data(file, "/inclusion/xo", H5T_NATIVE_DOUBLE, inc->nc, 2, inc->xo, "L0", &bad);
    put_data(file, "/inclusion/n", H5T_NATIVE_DOUBLE, inc->nc, 2, inc->n, NULL, &bad);
    put_data(file, "/inclusion/force", H5T_NATIVE_DOUBLE, inc->nc, 2, inc->f, "p0 L0", &bad);
    util_free(id);
    util_free(x);
    util_free(y);
    util_free(rad);
    util_free(ds);
    util_free(in);
    hid_t gr = H5Gopen2(file, "/response", H5P_DEFAULT);
    put_double(gr, "alpha", rp->alpha, &bad);
    put_sym(gr, "sigma_star", inc->sigma, &bad);
    put_double(gr, "R", inc->R, &bad);
    hsize_t two = 2;
    double centre[2] = {inc->cx, inc->cy};
    put_attr(gr, "centre", H5T_NATIVE_DOUBLE, 1, &two, centre, &bad);
    put_double(gr, "r_mean", s->m.r_mean, &bad);
    put_attr(gr, "n_C", H5T_NATIVE_INT, 0, NULL, &inc->nc, &bad);
    put_sym(gr, "M", inc->M, &bad);
    put_sym(gr, "D", inc->D, &bad);
    put_double(gr, "check_residual", inc->residual, &bad);
    put_double(gr, "phi", rp->phi, &bad);
    put_double(gr, "eps_yy", rp->sv->eps_yy, &bad);
    put_double(gr, "mu", s->p.mu, &bad);
    put_double(gr, "t_ramp", rp->t_ramp, &bad);
    put_double(gr, "t_hold", rp->t_hold, &bad);
    put_attr(gr, "n", H5T_NATIVE_INT, 0, NULL, &n, &bad);
    put_double(gr, "p0", s->p.pressure, &bad);
    put_attr(gr, "frame", H5T_NATIVE_LONG, 0, NULL, &rp->sv->frame, &bad);
    put_attr(gr, "step", H5T_NATIVE_LONG, 0, NULL, &rp->sv->st.step, &bad);
    put_attr(gr, "steps", H5T_NATIVE_LONG, 0, NULL, &rp->steps, &bad);
    put_text(gr, "source", rp->source, &bad);
    put_double(gr, "rate_factor", rp->c->cfg.inclusion.rate_factor, &bad);
    H5Gclose(gr);
    hid_t pg = H5Gcreate2(file, "/parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    h5out_meta meta = cli_meta(rp->c);
    put_text(pg, "config", meta.config, &bad);
    put_text(pg, "command", meta.command, &bad);
    put_text(pg, "version", meta.version, &bad);
    put_text(pg, "git", meta.git, &bad);
    put_text(pg, "compiler", meta.compiler, &bad);
    put_text(pg, "flags", meta.flags, &bad);
    put_attr(pg, "threads", H5T_NATIVE_INT, 0, NULL, &meta.threads, &bad);
    long seed = (long)meta.seed;
    put_attr(pg, "seed", H5T_NATIVE_LONG, 0, NULL, &seed, &bad);
    H5Gclose(pg);
    if (H5Fclose(file) < 0)
        bad = 1;
    if (bad || rename(tmp, path) != 0) {
        snprintf(err, (size_t)errlen, "cannot write '%s'", path);
        remove(tmp);
        util_free(tmp);
        return -1;
    }
    util_free(tmp);
    return 0;
}

/* ---- reusing the unperturbed twin --------------------------------------- */

/* The configuration text without the keys that shape the perturbation: two
 * runs whose texts agree so have the same unperturbed twin. */
static char *strip_perturbation_keys(const char *text)
{
    static const char *const keys[] = {"alpha", "sxx", "syy", "sxy", "radius", "dx", "dy", "gap"};
    char *out = util_alloc(strlen(text) + 1, 1);
    size_t o = 0;
    int in_inclusion = 0;
    for (const char *l = text; *l;) {
        const char *e = strchr(l, '\n');
        size_t len = e ? (size_t)(e - l) + 1 : strlen(l);
        if (l[0] == '[')
            in_inclusion = !strncmp(l, "[inclusion]", 11);
        int drop = 0;
        for (size_t k = 0; in_inclusion && k < sizeof keys / sizeof keys[0]; k++) {
            size_t kl = strlen(keys[k]);
            if (!strncmp(l, keys[k], kl) && (l[kl] == ' ' || l[kl] == '='))
                drop = 1;
        }
        if (!drop) {
            memcpy(out + o, l, len);
            o += len;
        }
        l += len;
    }
    out[o] = 0;
    return out;
}

static int read_whole(hid_t file, const char *path, hid_t mt, void *buf)
{
    hid_t d = H5Dopen2(file, path, H5P_DEFAULT);
    int rc = d < 0 || H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0;
    if (d >= 0)
        H5Dclose(d);
    return rc;
}

/* Takes twin 0's final stresses and positions from an earlier response of
 * the same snapshot, duration and physics. Returns 0, or -1 with a message. */
static int reuse_unperturbed(const char *path, const cli *c, const saved_state *sv, long steps,
                             double *st0, double *pos0, char *err, int errlen)
{
    H5E_auto2_t func;
    void *data;
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t file = h5in_open(path);
    int rc = -1, n = sv->st.n;
    char *src = NULL, *cfg = NULL, *mine = NULL, *theirs = NULL;
    if (file < 0) {
        snprintf(err, (size_t)errlen, "--unperturbed: '%s' cannot be opened as an HDF5 file", path);
        goto out;
    }
    hid_t gr = H5Gopen2(file, "/response", H5P_DEFAULT), pg = H5Gopen2(file, "/parameters", H5P_DEFAULT);
    long frame = -1, st = -1, nst = -1;
    int nn = -1;
    if (gr >= 0) {
        hid_t a;
        if ((a = H5Aopen(gr, "frame", H5P_DEFAULT)) >= 0) { H5Aread(a, H5T_NATIVE_LONG, &frame); H5Aclose(a); }
        if ((a = H5Aopen(gr, "step", H5P_DEFAULT)) >= 0) { H5Aread(a, H5T_NATIVE_LONG, &st); H5Aclose(a); }
        if ((a = H5Aopen(gr, "steps", H5P_DEFAULT)) >= 0) { H5Aread(a, H5T_NATIVE_LONG, &nst); H5Aclose(a); }
        if ((a = H5Aopen(gr, "n", H5P_DEFAULT)) >= 0) { H5Aread(a, H5T_NATIVE_INT, &nn); H5Aclose(a); }
        src = h5in_attr_text(gr, "source");
        H5Gclose(gr);
    }
    if (pg >= 0) {
        cfg = h5in_attr_text(pg, "config");
        H5Gclose(pg);
    }
    if (!src || !cfg || nn != n) {
        snprintf(err, (size_t)errlen, "--unperturbed: '%s' is not a response of %d grains", path, n);
        goto out;
    }
    mine = strip_perturbation_keys(c->config_text);
    theirs = strip_perturbation_keys(cfg);
    if (strcmp(src, c->from) || frame != sv->frame || st != sv->st.step || nst != steps || strcmp(mine, theirs)) {
        snprintf(err, (size_t)errlen,
                 "--unperturbed: '%s' comes from another run (source '%s' snapshot %ld, %ld steps, "
                 "or other settings than those of [inclusion] alpha, sxx, syy, sxy, radius, dx, dy, gap)",
                 path, src, frame, nst);
        goto out;
    }
    if (read_whole(file, "/response/stress0", H5T_NATIVE_DOUBLE, st0) ||
        read_whole(file, "/response/position", H5T_NATIVE_DOUBLE, pos0)) {
        snprintf(err, (size_t)errlen, "--unperturbed: '%s': the response cannot be read", path);
        goto out;
    }
    rc = 0;
out:
    util_free(src);
    util_free(cfg);
    util_free(mine);
    util_free(theirs);
    if (file >= 0)
        H5Fclose(file);
    H5Eset_auto2(H5E_DEFAULT, func, data);
    return rc;
}

/* ---- the command ---------------------------------------------------------- */

static const char INC_USAGE[] =
    "usage: eshelby inclusion [-c FILE.ini] [--set section.key=value ...] --from RUN.h5\n"
    "                         (--strain EPS [--quiet-time] | --frame K) -o RESPONSE.h5 [--force] [-q]\n"
    "                         [--unperturbed EARLIER_RESPONSE.h5]\n"
    "Restores the snapshot of a biaxial run nearest eps_yy = EPS (with --quiet-time, the\n"
    "nearest without a kinetic-energy peak; or snapshot K), then runs the twins: loading\n"
    "continued without and with the inclusion of [inclusion] (docs/CONFIG.md), and\n"
    "writes the per-grain stresses of both and their difference. --unperturbed takes the\n"
    "unperturbed twin from an earlier response of the same snapshot and settings (only\n"
    "alpha, sxx, syy, sxy, radius, dx, dy, gap may differ) instead of running it again.\n";

/* Runs a twin for `steps` steps with a progress line; returns per-grain stress by id. */
static double *twin_run(sim *s, long steps, cli_progress *pr, int which, long done0, long total)
{
    const long chunk = 200;
    double t0 = util_now();
    for (long k = 0; k < steps; k += chunk) {
        long m = steps - k < chunk ? steps - k : chunk;
        timestep_run(s, m);
        char what[160];
        snprintf(what, sizeof what, "twin %d: step %ld of %ld | %.1f M p-steps/s", which, k + m,
                 steps, (k + m) * (double)s->g.n / fmax(1e-9, util_now() - t0) * 1e-6);
        cli_progress_show(pr, (double)(done0 + k + m) / total, what, 0);
    }
    double *st = util_alloc(3 * (size_t)s->g.n, sizeof(double));
    stress_grains(s, st);
    return st;
}

int inclusion_main(int argc, char **argv)
{
    /* Our own options first; the rest goes to cli_parse. */
    char **rest = util_alloc((size_t)argc + 1, sizeof(char *));
    int nrest = 0, quiet_time = 0, have_eps = 0;
    const char *reuse = NULL;
    long frame = -1;
    double eps = 0.0;
    for (int a = 0; a < argc; a++) {
        char *end = NULL;
        if (a > 0 && !strcmp(argv[a], "--strain") && a + 1 < argc) {
            eps = strtod(argv[++a], &end);
            if (!end || *end || !isfinite(eps)) {
                fprintf(stderr, "eshelby inclusion: --strain needs a number, not '%s'\n%s", argv[a], INC_USAGE);
                util_free(rest);
                return 2;
            }
            have_eps = 1;
        } else if (a > 0 && !strcmp(argv[a], "--frame") && a + 1 < argc) {
            frame = strtol(argv[++a], &end, 10);
            if (!end || *end || frame < 0) {
                fprintf(stderr, "eshelby inclusion: --frame needs a snapshot index >= 0, not '%s'\n%s", argv[a], INC_USAGE);
                util_free(rest);
                return 2;
            }
        } else if (a > 0 && !strcmp(argv[a], "--unperturbed") && a + 1 < argc) {
            reuse = argv[++a];
        } else if (a > 0 && !strcmp(argv[a], "--quiet-time")) {
            quiet_time = 1;
        } else {
            rest[nrest++] = argv[a];
        }
    }
    cli c;
    int rc = cli_parse(&c, nrest, rest, INC_USAGE, 1, 0);
    util_free(rest);
    if (rc) {
        cli_free(&c);
        return rc < 0 ? 0 : rc;
    }
    if (!c.from || (have_eps == (frame >= 0))) {
        fprintf(stderr, "eshelby inclusion: --from RUN.h5 and one of --strain or --frame are needed\n%s", INC_USAGE);
        cli_free(&c);
        return 2;
    }
    const char *exts[] = {".h5"};
    if ((rc = cli_claim_output(&c, exts, 1)) != 0) {
        cli_free(&c);
        return rc;
    }
    char err[512];
    saved_state sv;
    if (saved_load(&sv, c.from, frame, eps, quiet_time, c.cfg.inclusion.quiet_window, err, sizeof err)) {
        fprintf(stderr, "eshelby inclusion: %s\n", err);
        cli_free(&c);
        return 2;
    }
    if (sv.st.n != c.cfg.p.n) {
        fprintf(stderr, "eshelby inclusion: '%s' holds %d grains but grains.n = %d\n", c.from, sv.st.n, c.cfg.p.n);
        saved_free(&sv);
        cli_free(&c);
        return 2;
    }
    const double t_begin = util_now();
    const double top_speed = c.cfg.biaxial.rate * sv.h0 / c.cfg.inclusion.rate_factor;
    sim s0, s1;
    if ((rc = twin_make(&s0, &c, &sv, top_speed)) != 0 || (rc = twin_make(&s1, &c, &sv, top_speed)) != 0) {
        saved_free(&sv);
        cli_free(&c);
        return rc;
    }
    const config *cf = &c.cfg;
    const double alpha = cf->inclusion.alpha, p0 = cf->p.pressure;
    const double sigma[3] = {alpha * p0 * cf->inclusion.sxx, alpha * p0 * cf->inclusion.syy,
                             alpha * p0 * cf->inclusion.sxy};
    const double R = cf->inclusion.radius * s1.m.r_mean;
    inclusion inc;
    if (inclusion_build(&inc, &s1, R, cf->inclusion.dx, cf->inclusion.dy, cf->inclusion.gap * s1.m.r_mean,
                        sigma, err, sizeof err)) {
        fprintf(stderr, "eshelby inclusion: %s\n", err);
        rc = 1;
        goto done;
    }
    if (!(inc.residual <= 1e-12)) {
        fprintf(stderr, "eshelby inclusion: sum F* (x) n / (pi R) differs from sigma* by %.3g "
                        "(relative), above 1e-12\n", inc.residual);
        rc = 1;
        goto done;
    }
    inclusion_apply(&inc, &s1, s1.t, cf->inclusion.t_ramp);
    const long steps = (long)ceil((cf->inclusion.t_ramp + cf->inclusion.t_hold) / s0.m.dt);
    double dn = (0.5 * (inc.D[0] - inc.D[1])) / (ESH_PI * R * R * alpha * p0);
    if (!c.quiet)
        fprintf(stderr,
                "eshelby inclusion: snapshot %ld (step %ld, eps_yy %.4e) of %s; R = %.5f L0, "
                "|C| = %d, D_dev / (pi R^2 alpha* p0) = %.4f; twins of %ld steps each\n",
                sv.frame, sv.st.step, sv.eps_yy, c.from, R, inc.nc, alpha != 0.0 ? dn : 0.0, steps);
    cli_progress pr;
    cli_progress_init(&pr, &c);
    double *st0, *pos0 = util_alloc(2 * (size_t)s0.g.n, sizeof(double));
    if (reuse) {
        st0 = util_alloc(3 * (size_t)s0.g.n, sizeof(double));
        if (reuse_unperturbed(reuse, &c, &sv, steps, st0, pos0, err, sizeof err)) {
            fprintf(stderr, "eshelby inclusion: %s\n", err);
            util_free(st0);
            util_free(pos0);
            rc = 2;
            goto done;
        }
    } else {
        st0 = twin_run(&s0, steps, &pr, 0, 0, 2 * steps);
        for (int i = 0; i < s0.g.n; i++) {
            pos0[2 * s0.g.id[i]] = s0.g.x[i];
            pos0[2 * s0.g.id[i] + 1] = s0.g.y[i];
        }
    }
    double *st1 = twin_run(&s1, steps, &pr, 1, reuse ? 0 : steps, reuse ? steps : 2 * steps);
    cli_progress_end(&pr);
    /* Packing fraction of the state the twins started from. */
    double phi = 1.0 / ((sv.st.walls[WALL_RIGHT] - sv.st.walls[WALL_LEFT]) *
                        (sv.st.walls[WALL_TOP] - sv.st.walls[WALL_BOTTOM]));
    response rp = {.inc = &inc, .sv = &sv, .c = &c, .s0 = &s0, .pos0 = pos0, .st0 = st0, .st1 = st1,
                   .alpha = alpha, .phi = phi,
                   .t_ramp = cf->inclusion.t_ramp, .t_hold = cf->inclusion.t_hold, .steps = steps,
                   .source = c.from};
    if (response_write(c.output, &rp, err, sizeof err)) {
        fprintf(stderr, "eshelby inclusion: %s\n", err);
        rc = 1;
    } else {
        printf("%s: response of %d grains to sigma* = alpha* p0 (%g, %g; %g, %g), alpha* = %g, "
               "|C| = %d, at eps_yy = %.4e, in %.1f s\n",
               c.output, s0.g.n, cf->inclusion.sxx, cf->inclusion.sxy, cf->inclusion.sxy,
               cf->inclusion.syy, alpha, inc.nc, sv.eps_yy, util_now() - t_begin);
        rc = 0;
    }
    util_free(st0);
    util_free(st1);
    util_free(pos0);
done:
    inclusion_destroy(&inc);
    sim_destroy(&s0);
    sim_destroy(&s1);
    saved_free(&sv);
    cli_free(&c);
    return rc;
}
