/* grains.h: the grains, stored as a structure of arrays.
 *
 * Array order is free to change (Morton reordering); id[] is the permanent
 * identity 0..n-1 and everything written out is keyed by it. All arrays are
 * 64-byte aligned. */
#ifndef ESH_GRAINS_H
#define ESH_GRAINS_H

#include <stdint.h>

typedef struct {
    int n;
    double *x, *y;    /* centre position [L0] */
    double *vx, *vy;  /* velocity [L0/T0] */
    double *w;        /* angular velocity, counter-clockwise positive [1/T0] */
    double *fx, *fy;  /* total force [p0 L0] */
    double *tq;       /* total torque [p0 L0^2] */
    double *r;        /* radius [L0] */
    double *m;        /* mass rho0 pi r^2 [M0] */
    double *im;       /* inverse mass 1/m [1/M0] */
    double *ii;       /* inverse moment of inertia 2/(m r^2) [1/(M0 L0^2)] */
    double *x0, *y0;  /* position at the last neighbour-list build [L0] */
    int *id;          /* permanent identity */
    double *ex, *ey;  /* external force at full strength (inclusion, PHYSICS 6) [p0 L0];
                         NULL unless grains_set_external allocated them */
} grains;

void grains_init(grains *g, int n);
void grains_destroy(grains *g);

/* Draws radii uniform in [r_min, ratio r_min] keyed by id, scales them so that
 * sum pi r^2 = 1 (M0 / rho0), and sets masses and inertias; ids become 0..n-1. */
void grains_make_radii(grains *g, uint64_t seed, double ratio);

/* Sets m, im and ii from r (density 1). */
void grains_set_mass(grains *g);

/* The storage slot of every id: at[id] (n entries; caller frees). */
int *grains_index_of_ids(const grains *g);

/* Reorders every per-grain array so that new slot k holds old slot perm[k]. */
void grains_permute(grains *g, const int *perm);

/* Half kick v += h F / m, w += h T / I of grains i0..i1-1, whose forces and
 * torques are fx[i - i0], fy[i - i0], tq[i - i0]. */
void grains_kick(grains *g, int i0, int i1, const double *fx, const double *fy, const double *tq,
                 double h);

/* `kicks` (1 or 2) such half kicks in a row, as separate additions (2: a
 * step's closing kick and the next one's opening kick, with the same force),
 * then the drift x += dt v, of grains i0..i1-1 (forces indexed as in
 * grains_kick); returns the largest squared displacement since the last list
 * build. The one place where velocity Verlet's kick-and-drift is written. */
double grains_kick_drift(grains *g, int i0, int i1, const double *fx, const double *fy,
                         const double *tq, double h, double dt, int kicks);

/* Allocates ex, ey (zero) if absent. They move with the grains in
 * grains_permute; forces_compute adds them, scaled by the ramp, to the
 * contact forces. */
void grains_set_external(grains *g);

/* Copies grain state (all arrays) from src into dst, which must have the same n. */
void grains_copy(grains *dst, const grains *src);

#endif
