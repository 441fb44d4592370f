/* response.h: the response file of `eshelby inclusion` and `eshelby static`.
 *
 * Layout (n grains, every per-grain array in id order, row k = grain id k):
 *   /response/id[n], x[n], y[n] (position relative to the centre of V [L0]),
 *            radius[n] [L0], position[n,2] [L0], stress0[n,3], stress1[n,3],
 *            dstress[n,3] = stress1 - stress0 (sxx, syy, sxy [p0], compression
 *            positive, SPEC 7), inside[n] (1: centre inside V),
 *            dstress_tensor6[n,6] (dstress in XDMF's Tensor6 order xx, xy,
 *            xz, yy, yz, zz, the z terms 0 [p0]: for ParaView), in_C[n] (1: a
 *            grain of a pair of C, one the inclusion's forces act on)
 *     attrs: alpha, sigma_star[2,2], R, centre[2], r_mean, n_C, M[2,2], D[2,2],
 *            check_residual, phi, eps_yy, mu, t_ramp, t_hold, n, p0, frame,
 *            step, steps, source, rate_factor, method ("dynamic" or "static")
 *   /inclusion/i[n_C], j[n_C] (ids inside, outside), xo[n_C,2] [L0],
 *            n[n_C,2], force[n_C,2] (F* on the outside grain [p0 L0])
 *     attrs: dropped (pairs left out of C because a grain of theirs bears no
 *            force: 0 unless C was restricted)
 *   /static  (static responses only) attrs: sliding ("free" or "stuck"),
 *            grains_kept, rattlers, floating, free_rotations, wall_unknown
 *            (1: the right wall's x is an unknown), contacts, contacts_kept,
 *            sliding_contacts, unstable (grains removed where the factorisation
 *            stopped, static.unstable = remove; their ids in unstable_ids[]),
 *            residual (|K u - f| / |f|), iterations,
 *            assemble_s, factor_s, solve_s, nnz_K, nnz_L, wall_dx [L0];
 *            datasets kept[n] (1: force-bearing grain), displacement[n,2]
 *            [L0], rotation[n] [rad], contacts/{i, j}[c] (ids of the kept
 *            contacts), contacts/{dfn, dft}[c] (first-order change of the force
 *            on j by i along n and t [p0 L0])
 *   /parameters attrs config, command, version, git, compiler, flags, cpu, threads,
 *            seed
 * Every dataset with a unit has a "unit" attribute.
 *
 * XDMF sidecar PATH.xdmf (PATH with .h5 replaced), for ParaView: one
 * Polyvertex grid "response", XY geometry /response/position (z = 0), node
 * attributes dsigma (Tensor6: the reader makes it a full 3x3 tensor),
 * dsigma_xx, dsigma_yy, dsigma_xy (columns of dstress), radius, C (in_C),
 * inside, and for static responses kept. Written beside the file's temporary
 * and renamed just after it, naming the final file. */
#ifndef ESH_RESPONSE_H
#define ESH_RESPONSE_H

#include "cli.h"
#include "inclusion.h"
#include "snapshot.h"

/* The /static group. Arrays by id, contacts in the order given. */
typedef struct {
    const char *sliding;
    int kept, rattlers, floating, free_rotations, wall_unknown;
    long contacts, contacts_kept, sliding_contacts;
    double residual;
    int iterations;
    double assemble_s, factor_s, solve_s;
    long nnz_k, nnz_l;
    double wall_dx;
    const unsigned char *kept_mask; /* n */
    const double *disp, *rot;       /* 2n [L0], n [rad] */
    long nct;
    const int *ci, *cj;
    const double *dfn, *dft;        /* [p0 L0] */
    int unstable;                   /* grains removed at a failed pivot (static.unstable) */
    const int *unstable_ids;
} response_static;

typedef struct {
    const inclusion *inc;
    const snapshot *sv;
    const cli *c;
    int n;
    const double *radius;        /* by id [L0] */
    double r_mean, mu, p0;       /* [L0], friction, confining pressure [p0] */
    const double *pos0;          /* positions by id, 2 n [L0] */
    const double *st0, *st1;     /* per-grain stresses by id, 3 n [p0] */
    double alpha, phi, t_ramp, t_hold;
    long steps;
    const char *source;
    const char *method;          /* "dynamic" or "static" */
    const response_static *stat; /* NULL for the twins */
} response;

/* Writes PATH.tmp and its sidecar's temporary, then renames them over PATH
 * and PATH.xdmf: a response file is whole or absent, and an earlier one (with
 * its sidecar) is replaced only once the new one is complete. Returns 0, or -1
 * with a message. */
int response_write(const char *path, const response *rp, char *err, int errlen);

#endif
