/* neigh.h: the half Verlet list and the tangential-spring history.
 *
 * Each pair {a, b} is stored once, in the row of its lower-id grain (the
 * owner), and each row is sorted by partner id. Orienting pairs by id, not by
 * storage index, makes every pair computation and every per-grain sum
 * independent of the array order. The list holds every pair closer than
 * r_a + r_b + skin and is rebuilt when some grain has moved more than skin/2.
 *
 * The springs of a pair (tangential xi, rolling theta) live in the pair's
 * slot and are carried across rebuilds and reorders by matching (owner id,
 * partner id). */
#ifndef ESH_NEIGH_H
#define ESH_NEIGH_H

#include "cells.h"
#include "grains.h"

typedef struct {
    int n;            /* grains the list was built for */
    int npairs;       /* pairs (slots) in the list */
    int cap;          /* allocated slots */
    int *start;       /* n + 1 offsets: slots of owner i are start[i] .. start[i+1]-1 */
    int *nb;          /* partner storage index of each slot */
    int *own;         /* owner storage index of each slot */
    double *xix, *xiy;/* tangential spring of each slot [L0]; zero when not touching */
    double *rol;      /* rolling spring of each slot: the owner's rotation relative to the
                         partner's, theta [1]; zero when not touching or without rolling
                         friction (PHYSICS 2) */
    double *meff;     /* effective mass m_a m_b / (m_a + m_b) of each slot's pair [M0] */
    double *reff;     /* its effective radius r_a r_b / (r_a + r_b) [L0] */
    double r_max;     /* largest radius at the build [L0] */
    double *pfx, *pfy;/* force on the partner from the owner, this step [p0 L0] */
    double *pto, *ptp;/* torque of the pair on its owner and on its partner [p0 L0^2]: the two
                         halves of one block, ptp = pto + cap, so that one gather reaches either */
    int *in_start;    /* n + 1 offsets into in_slot */
    int *in_slot;     /* for each grain, the slots where it is the partner, by owner id */
    int *ell;         /* NEIGH_ELL x n: entry q of grain i at ell[q n + i], the q-th term of its
                         pair sum: ~slot for its own row's slots (negative), then the slots of
                         in_slot; padded with slot npairs, whose forces are zero */
    long rebuilds;    /* number of builds so far */
    /* history saved across a rebuild, keyed by owner id */
    int *h_start;     /* n + 1 */
    int *h_partner;   /* partner id */
    double *h_xix, *h_xiy, *h_rol;
    int h_cap;
} neigh;

/* Terms of each grain's pair sum held in the padded table ell; a grain with
 * more has the rest read from its row and in_slot. */
#define NEIGH_ELL 7

void neigh_init(neigh *nl, int n);
void neigh_destroy(neigh *nl);

/* Makes room for `count` saved springs (contents not kept); for filling the
 * history from elsewhere (a checkpoint, a snapshot) before neigh_build. */
void neigh_reserve_history(neigh *nl, int count);

/* Saves the springs of the current list by id; call before grains move in
 * memory (reorder) and before neigh_build. */
void neigh_save_history(neigh *nl, const grains *g);

/* Builds the list from the cell grid (whose side must be >= 2 r_max + skin),
 * restores saved springs and builds the incidence lists. */
void neigh_build(neigh *nl, const grains *g, const cells *c, double skin);

/* Term q of grain i's pair sum, 0 <= q < its own row's length plus its
 * in_slot count, encoded as in ell: ~slot for a slot of its own row (the force
 * enters negated, with the owner's torque pto), the slot itself for one where it
 * is the partner (the force as stored, with ptp). */
static inline int neigh_term(const neigh *nl, int i, int q)
{
    int nown = nl->start[i + 1] - nl->start[i];
    return q < nown ? ~(nl->start[i] + q) : nl->in_slot[nl->in_start[i] + q - nown];
}

/* Slot of the pair (i, j) by storage indices, or -1 if the list lacks it. */
int neigh_find(const neigh *nl, const grains *g, int i, int j);

/* The touching pairs of the list (distance below the sum of the radii), in
 * the order of their owners' ids and, per owner, of its row (by partner id):
 * pair e has the owner of id owner[e] and the slot slot[e]. at maps ids to
 * storage indices (grains_index_of_ids). Returns the number of pairs; *owner
 * and *slot are freed with util_free. */
long neigh_touching(const neigh *nl, const grains *g, const int *at, int **owner, int **slot);

#endif
