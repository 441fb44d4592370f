/* h5in.h: reading a state back from an output file (h5out.h layout). */
#ifndef ESH_H5IN_H
#define ESH_H5IN_H

#include "h5io.h"

/* One frame of an output, by grain id. */
typedef struct {
    int n;
    long frames;        /* frames in the file */
    long step;
    double time;        /* [T0] */
    double walls[4];    /* left, bottom, right, top [L0] */
    double *radius;     /* n */
    double *pos, *vel;  /* 2n */
    double *omega;      /* n */
    double *stress;     /* 3n: sxx syy sxy per grain [p0] (PHYSICS 7); NULL where the file
                           has none */
    char *config;       /* the /parameters config text */
} h5in_state;

/* Reads frame `frame` (-1: the last) of the file at path. Returns 0, or -1
 * with a message in err. Opens files left by a killed writer too. */
int h5in_read(const char *path, long frame, h5in_state *st, char *err, int errlen);
void h5in_free(h5in_state *st);

#include "grains.h"

/* Puts the state's radii, positions, velocities and spins into grains whose
 * ids are still their storage indices (a fresh grains_init), and sets their
 * masses. */
void h5in_to_grains(const h5in_state *st, grains *g);

/* Whether the file at path opens and holds the dataset dset (whose groups
 * must exist): for datasets that older files lack. */
int h5in_has(const char *path, const char *dset);

/* Reads elements [start, start + count) of the 1-D dataset dset (count < 0:
 * to the end) as type (not H5IO_TEXT); *got receives how many. Returns a
 * buffer the caller frees, or NULL with a message in err. */
void *h5in_read_range(const char *path, const char *dset, h5io_type type, long start, long count,
                      long *got, char *err, int errlen);

#endif
