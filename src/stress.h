/* stress.h: per-grain Love stress and the contact list by ids (PHYSICS 7).
 *
 * For a contact (i, j) with F the force on j by i and branch b = x_j - x_i,
 * grain k of the pair gets F (x) b (r_k / |b|) / (pi r_k^2): both grains a
 * contribution of the same sign, compression positive. A wall contact counts
 * with b from the grain centre to the wall, of length r_k, and F the grain's
 * push on the wall. Body forces (gravity, damping, inclusion forces) are not
 * contacts. Forces must be current (sim_start or a step). */
#ifndef ESH_STRESS_H
#define ESH_STRESS_H

#include "sim.h"

/* Fills out[3 id + c], c = 0, 1, 2: sxx, syy, sxy (the symmetric part) of
 * every grain, by id [p0]. Each grain's sum runs in an order fixed by ids. */
void stress_grains(const sim *s, double *out);

/* Sum of the per-grain stresses times grain areas over the area between the
 * walls: the packing's Love stress, out[3] = sxx, syy, sxy [p0]. */
void stress_love(const sim *s, const double *grain_stress, double out[3]);

/* Touching grain pairs, by ids i < j, sorted by (i, j). */
typedef struct {
    long n, cap;
    int *i, *j;
    double *fn;  /* force on j by i along n = (x_j - x_i)/|x_j - x_i|, >= 0 [p0 L0] */
    double *ft;  /* ... along t = (-n_y, n_x) [p0 L0] */
    double *xi;  /* tangential spring along t [L0] */
    double *theta; /* rolling spring, i's rotation relative to j [1] */
} stress_contacts;

void stress_contacts_init(stress_contacts *c);
void stress_contacts_destroy(stress_contacts *c);

/* Lists the current contacts into c (growing it as needed). */
void stress_contacts_collect(const sim *s, stress_contacts *c);

#endif
