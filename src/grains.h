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
    double *ex, *ey;  /* external force at full strength (inclusion, SPEC 6) [p0 L0];
                         NULL unless grains_set_external allocated them */
} grains;

void grains_init(grains *g, int n);
void grains_destroy(grains *g);

/* Draws radii uniform in [r_min, ratio r_min] keyed by id, scales them so that
 * sum pi r^2 = 1 (M0 / rho0), and sets masses and inertias; ids become 0..n-1. */
void grains_make_radii(grains *g, uint64_t seed, double ratio);

/* Sets m, im and ii from r (density 1). */
void grains_set_mass(grains *g);

/* Reorders every per-grain array so that new slot k holds old slot perm[k]. */
void grains_permute(grains *g, const int *perm);

/* Opening half kick of grain i with force (fx, fy) and torque tq, then its
 * drift over dt; returns its squared displacement since the last list build.
 * The one place where velocity Verlet's kick-and-drift is written. */
static inline double grains_kick_drift(grains *g, int i, double fx, double fy, double tq, double h,
                                       double dt)
{
    double vxi = g->vx[i] + h * fx * g->im[i];
    double vyi = g->vy[i] + h * fy * g->im[i];
    g->w[i] += h * tq * g->ii[i];
    g->vx[i] = vxi;
    g->vy[i] = vyi;
    double xi = g->x[i] + dt * vxi, yi = g->y[i] + dt * vyi;
    g->x[i] = xi;
    g->y[i] = yi;
    double ex = xi - g->x0[i], ey = yi - g->y0[i];
    return ex * ex + ey * ey;
}

/* Allocates ex, ey (zero) if absent. They move with the grains in
 * grains_permute; forces_compute adds them, scaled by the ramp, to the
 * contact forces. */
void grains_set_external(grains *g);

/* Copies grain state (all arrays) from src into dst, which must have the same n. */
void grains_copy(grains *dst, const grains *src);

#endif
