/* snapshot.h: one snapshot of a biaxial run, loaded and restored into a sim.
 *
 * `eshelby inclusion` and `eshelby static` both start from a snapshot: the
 * grains, the walls, the right wall's speed and the contacts with their
 * springs, as the biaxial run wrote them (h5out.h layout). */
#ifndef ESH_SNAPSHOT_H
#define ESH_SNAPSHOT_H

#include "cli.h"
#include "h5in.h"
#include "sim.h"

typedef struct {
    h5in_state st;       /* grains and walls, by id */
    long frame;          /* snapshot index in the file */
    double eps_yy;       /* strain at the snapshot, compression positive */
    double v_right;      /* right-wall velocity [L0/T0] */
    double h0;           /* height at the start of the loading [L0] */
    long nc;             /* contacts of the snapshot, by ids i < j, sorted by (i, j) */
    int *ci, *cj;
    double *fn, *ft;     /* force on j by i along n and t, as the run computed it [p0 L0] */
    double *xi;          /* spring along t = (-n_y, n_x) [L0] */
    double *theta;       /* rolling spring, i's rotation relative to j [1]; zeros for a file
                            written before there was one */
} snapshot;

/* Loads snapshot `frame` of the biaxial run at path if frame >= 0, else the
 * one nearest eps_yy = eps (with quiet, the nearest whose kinetic energy is
 * at most the median of the `window` snapshots around it). A strain outside
 * the snapshots' range by more than their largest spacing is an error.
 * Returns 0, or -1 with a message. */
int snapshot_load(snapshot *sv, const char *path, long frame, double eps, int quiet, int window,
                  char *err, int errlen);
void snapshot_free(snapshot *sv);

/* Loads frame `frame` (-1: the last) of any file of the h5out.h layout, a
 * packing as well as a biaxial run: grains, walls and contacts only (eps_yy,
 * v_right and h0 are left 0: a packing has no such time series). Returns 0,
 * or -1 with a message. */
int snapshot_load_plain(snapshot *sv, const char *path, long frame, char *err, int errlen);

/* Which snapshot a command asks for: --frame K, or --strain EPS with
 * optionally --quiet-time. */
typedef struct {
    long frame;      /* -1 unless --frame */
    double eps;
    int have_eps, quiet;
} snapshot_pick;

/* The options that pick a snapshot, as opts.h entries that fill *pk:
 * --strain EPS, --frame K (>= 0) and --quiet-time. Sets pk to none picked. */
enum { SNAPSHOT_NOPTS = 3 };
void snapshot_opts(opt t[SNAPSHOT_NOPTS], snapshot_pick *pk);

/* The front of a command that reads one snapshot (inclusion, static,
 * moduli): the snapshot options, the command's own extra[0..nextra-1] and
 * cli_parse's, which must give --from and one of --strain or --frame. When
 * -o is absent and default_ext is not NULL, the output is FROM with ".h5"
 * replaced by it. Returns 0 with c parsed (cli_free it); otherwise c is freed
 * and the value is OPTS_HELP after --help (exit status 0) or the exit status. */
int snapshot_command(int argc, char **argv, const char *usage, const opt *extra, int nextra,
                     const char *default_ext, cli *c, snapshot_pick *pk);

/* snapshot_load of the snapshot c and pk name, checked against grains.n of
 * c's configuration. Returns 0, or 2 after printing why. */
int snapshot_load_for(snapshot *sv, const cli *c, const snapshot_pick *pk);

/* The snapshot's packing fraction: the grains' area is 1 L0^2 (the unit's
 * definition), the box's that between the walls. */
double snapshot_phi(const snapshot *sv);

/* Initialises s from params p (n and everything else as configured) and
 * restores the snapshot into it: grains, walls, the right wall's speed, the
 * springs, the neighbour list and the forces of the snapshot. The top wall
 * moves at top_speed [L0/T0]. Returns 0, or 2 with a message (bad params), or 1
 * (grains that cannot be binned: health.h); s is then left unallocated. */
int snapshot_restore(sim *s, const params *p, const snapshot *sv, double top_speed, char *err,
                     int errlen);

#endif
