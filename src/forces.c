/* forces.c: contact, wall and body forces.
 *
 * Why this threading strategy. A half list halves the contact arithmetic, but
 * scattering each pair's force to both grains from several threads would need
 * atomics or locks on doubles, whose order of arrival varies from run to run.
 * Instead each grain's total is summed by one thread in a fixed order:
 *   1. rows are split among threads; the owner of a row (the lower-id grain of
 *      each pair) computes its pairs in partner-id order, adds minus each pair
 *      force to its own running sum, and stores the pair force for the partner;
 *   2. in a second pass, each grain adds the stored forces of the pairs where it
 *      is the partner, in owner-id order (the incidence list).
 * Both orders are fixed by grain ids, so the bits depend neither on the number
 * of threads nor on how the grains are laid out in memory. Wall forces are
 * summed in 128-bit fixed point (rsum.h), which is associative. No atomics,
 * no critical sections, and each pair is evaluated once. */
#include "forces.h"

#include <math.h>
#include <omp.h>
#include <string.h>

#include "rsum.h"
#include "util.h"

/* Per-thread wall accumulators, padded apart to avoid false sharing. */
typedef struct {
    rsum f[WALL_COUNT];
    int contacts[WALL_COUNT];
    char pad[64];
} wall_acc;

/* Force of one wall on grain i along the wall's inward normal (>= 0), or 0. */
static inline double wall_push(const wall *wl, int w, double q, double v, double r, double m)
{
    double sgn = walls_sign(w);
    double delta = r - sgn * (q - wl->pos);
    if (delta <= 0.0)
        return 0.0;
    double ddelta = -sgn * (v - wl->vel);
    double c;
    if (wl->grainlike)
        c = wl->gamma * (wl->mode == WALL_PRESSURE ? m * wl->mass / (m + wl->mass) : m);
    else
        c = 2.0 * wl->zeta * sqrt(wl->k * m);
    double f = wl->k * delta + c * ddelta;
    return f > 0.0 ? f : 0.0;
}

/* Pass 2: adds to each grain the forces of the pairs where it is the partner,
 * in owner-id order; then, if kick > 0, the half kick v += kick F / m. */
static void gather(grains *g, const neigh *nl, double kick)
{
    double *restrict fx = g->fx, *restrict fy = g->fy, *restrict tq = g->tq;
    double *restrict vx = g->vx, *restrict vy = g->vy, *restrict w = g->w;
    const double *restrict im = g->im, *restrict ii = g->ii;
    const double *restrict pfx = nl->pfx, *restrict pfy = nl->pfy, *restrict ptq = nl->ptq;
    const int *restrict in_start = nl->in_start, *restrict in_slot = nl->in_slot;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++) {
        double fxi = fx[i], fyi = fy[i], tqi = tq[i];
        for (int e = in_start[i]; e < in_start[i + 1]; e++) {
            int sl = in_slot[e];
            fxi += pfx[sl];
            fyi += pfy[sl];
            tqi += ptq[sl];
        }
        fx[i] = fxi;
        fy[i] = fyi;
        tq[i] = tqi;
        if (kick > 0.0) {
            vx[i] += kick * fxi * im[i];
            vy[i] += kick * fyi * im[i];
            w[i] += kick * tqi * ii[i];
        }
    }
}

/* kick > 0: fused with the closing half kick of velocity Verlet, v += kick F / m,
 * which saves a pass over the grains. */
static void compute(sim *s, double kick)
{
    grains *g = &s->g;
    neigh *nl = &s->nl;
    const int n = g->n;
    const double kn = s->m.kn, kt = s->m.kt, gn = s->m.gn, gt = s->m.gt;
    const double mu = s->p.mu, dt = s->m.dt, croll = s->p.c_roll * s->m.gn;
    const double grav = s->p.gravity, damp = s->p.damp_global;
    const wall *walls = s->walls;

    const double *restrict x = g->x, *restrict y = g->y, *restrict vx = g->vx, *restrict vy = g->vy;
    const double *restrict w = g->w, *restrict r = g->r, *restrict ii = g->ii, *restrict m = g->m;
    double *restrict fx = g->fx, *restrict fy = g->fy, *restrict tq = g->tq;
    const int *restrict start = nl->start, *restrict nb = nl->nb;
    double *restrict xix = nl->xix, *restrict xiy = nl->xiy;
    const double *restrict pmeff = nl->meff, *restrict pmr2 = nl->mr2;
    unsigned char *restrict touch = nl->touch;
    double *restrict pfx = nl->pfx, *restrict pfy = nl->pfy, *restrict ptq = nl->ptq;

    int nth = omp_get_max_threads();
    wall_acc *acc = util_alloc((size_t)nth, sizeof(wall_acc));

#pragma omp parallel
    {
        wall_acc *my = &acc[omp_get_thread_num()];
        for (int k = 0; k < WALL_COUNT; k++)
            rsum_zero(&my->f[k]);

#pragma omp for schedule(static)
        for (int i = 0; i < n; i++) {
            const double xi = x[i], yi = y[i], vxi = vx[i], vyi = vy[i], wi = w[i];
            const double ri = r[i], mi = m[i];
            double fxi = 0.0, fyi = -grav * mi, tqi = 0.0;
            if (damp > 0.0) {
                fxi -= damp * mi * vxi;
                fyi -= damp * mi * vyi;
                tqi -= damp * wi / ii[i];
            }
            for (int k = 0; k < WALL_COUNT; k++) {
                int ax = walls_axis(k);
                double f = wall_push(&walls[k], k, ax ? yi : xi, ax ? vyi : vxi, ri, mi);
                if (f > 0.0) {
                    rsum_add(&my->f[k], f);
                    my->contacts[k]++;
                    if (ax)
                        fyi += walls_sign(k) * f;
                    else
                        fxi += walls_sign(k) * f;
                }
            }
            for (int sl = start[i]; sl < start[i + 1]; sl++) {
                const int j = nb[sl];
                const double dx = x[j] - xi, dy = y[j] - yi;
                const double rs = ri + r[j];
                const double d2 = dx * dx + dy * dy;
                if (d2 >= rs * rs) {
                    /* Separated: no spring, no force. The slot is cleared once,
                     * when the pair separates, not at every step. */
                    if (touch[sl]) {
                        touch[sl] = 0;
                        xix[sl] = xiy[sl] = 0.0;
                        pfx[sl] = pfy[sl] = ptq[sl] = 0.0;
                    }
                    continue;
                }
                touch[sl] = 1;
                const double d = sqrt(d2), inv = 1.0 / d;
                const double nx = dx * inv, ny = dy * inv; /* normal from i to j */
                const double delta = rs - d;
                const double meff = pmeff[sl];
                const double dvx = vx[j] - vxi, dvy = vy[j] - vyi;
                const double vn = dvx * nx + dvy * ny; /* > 0: separating */
                /* Tangent t = (-ny, nx); sliding speed of j's contact point past i's. */
                const double vt = (dvy * nx - dvx * ny) - (ri * wi + r[j] * w[j]);
                double fn = kn * delta - gn * meff * vn;
                fn = fn > 0.0 ? fn : 0.0;
                /* Spring projected onto the current tangent, then advanced. */
                double xi_t = (xiy[sl] * nx - xix[sl] * ny) + vt * dt;
                double ft = -kt * xi_t - gt * meff * vt;
                const double flim = mu * fn;
                if (fabs(ft) > flim) {
                    ft = copysign(flim, ft);
                    xi_t = -ft / kt; /* the spring alone sits at the Coulomb limit */
                }
                xix[sl] = -xi_t * ny;
                xiy[sl] = xi_t * nx;
                /* Force on j; rolling resistance on the relative rotation. */
                const double Fx = fn * nx - ft * ny, Fy = fn * ny + ft * nx;
                const double troll = croll * pmr2[sl] * (wi - w[j]);
                fxi -= Fx;
                fyi -= Fy;
                tqi += -ri * ft - troll;
                pfx[sl] = Fx;
                pfy[sl] = Fy;
                ptq[sl] = -r[j] * ft + troll;
            }
            fx[i] = fxi;
            fy[i] = fyi;
            tq[i] = tqi;
        }
    }

    for (int k = 0; k < WALL_COUNT; k++) {
        rsum tot;
        rsum_zero(&tot);
        int c = 0;
        for (int t = 0; t < nth; t++) {
            rsum_merge(&tot, &acc[t].f[k]);
            c += acc[t].contacts[k];
        }
        if (tot.bad)
            util_die("wall force is not finite at step %ld: the simulation has blown up", s->step);
        s->walls[k].force = rsum_value(&tot);
        s->walls[k].contacts = c;
    }
    util_free(acc);
    gather(g, nl, kick);
}

void forces_compute(sim *s) { compute(s, 0.0); }

void forces_compute_kick(sim *s, double h) { compute(s, h); }

/* ---- naive reference ---------------------------------------------------- */

typedef struct {
    double x, y;
} v2;

static v2 v2_sub(v2 a, v2 b) { return (v2){a.x - b.x, a.y - b.y}; }
static v2 v2_add(v2 a, v2 b) { return (v2){a.x + b.x, a.y + b.y}; }
static v2 v2_scale(v2 a, double k) { return (v2){a.x * k, a.y * k}; }
static double v2_dot(v2 a, v2 b) { return a.x * b.x + a.y * b.y; }
static double v2_cross(v2 a, v2 b) { return a.x * b.y - a.y * b.x; }
static v2 v2_perp(v2 a) { return (v2){-a.y, a.x}; } /* omega e_z x a, per unit omega */

int forces_reference(const sim *s, double *fx, double *fy, double *tq, double *xix, double *xiy,
                     double wall_force[4])
{
    const grains *g = &s->g;
    const neigh *nl = &s->nl;
    int n = g->n, missing = 0;
    for (int i = 0; i < n; i++) {
        double m = 1.0 / g->im[i];
        fx[i] = -s->p.damp_global * m * g->vx[i];
        fy[i] = -s->p.gravity * m - s->p.damp_global * m * g->vy[i];
        tq[i] = -s->p.damp_global * g->w[i] / g->ii[i];
    }
    for (int k = 0; k < 4; k++)
        wall_force[k] = 0.0;
    for (int sl = 0; sl < nl->npairs; sl++)
        xix[sl] = xiy[sl] = 0.0;

    for (int a = 0; a < n; a++) {
        for (int b = 0; b < n; b++) {
            if (g->id[b] <= g->id[a])
                continue;
            v2 xa = {g->x[a], g->y[a]}, xb = {g->x[b], g->y[b]};
            v2 d = v2_sub(xb, xa);
            double dist = sqrt(v2_dot(d, d));
            double overlap = g->r[a] + g->r[b] - dist;
            if (overlap <= 0.0)
                continue;
            int sl = neigh_find(nl, g, a, b);
            if (sl < 0) {
                missing++;
                continue;
            }
            v2 nrm = v2_scale(d, 1.0 / dist);
            double ma = 1.0 / g->im[a], mb = 1.0 / g->im[b];
            double meff = ma * mb / (ma + mb);
            /* Velocities of the two material points at the contact. */
            v2 ca = v2_add((v2){g->vx[a], g->vy[a]}, v2_scale(v2_perp(nrm), g->r[a] * g->w[a]));
            v2 cb = v2_add((v2){g->vx[b], g->vy[b]}, v2_scale(v2_perp(nrm), -g->r[b] * g->w[b]));
            v2 vrel = v2_sub(cb, ca);
            double vn = v2_dot(vrel, nrm);
            v2 vtv = v2_sub(vrel, v2_scale(nrm, vn));
            double fn = s->m.kn * overlap - s->m.gn * meff * vn;
            if (fn < 0.0)
                fn = 0.0;
            v2 xi = {nl->xix[sl], nl->xiy[sl]};
            xi = v2_sub(xi, v2_scale(nrm, v2_dot(xi, nrm)));
            xi = v2_add(xi, v2_scale(vtv, s->m.dt));
            v2 ftv = v2_sub(v2_scale(xi, -s->m.kt), v2_scale(vtv, s->m.gt * meff));
            double ftn = sqrt(v2_dot(ftv, ftv));
            if (ftn > s->p.mu * fn) {
                ftv = v2_scale(ftv, s->p.mu * fn / ftn);
                xi = v2_scale(ftv, -1.0 / s->m.kt);
            }
            xix[sl] = xi.x;
            xiy[sl] = xi.y;
            v2 F = v2_add(v2_scale(nrm, fn), ftv); /* on b */
            fx[b] += F.x;
            fy[b] += F.y;
            fx[a] -= F.x;
            fy[a] -= F.y;
            /* Torques of the force applied at each grain's surface point. */
            tq[b] += v2_cross(v2_scale(nrm, -g->r[b]), F);
            tq[a] += v2_cross(v2_scale(nrm, g->r[a]), v2_scale(F, -1.0));
            double reff = g->r[a] * g->r[b] / (g->r[a] + g->r[b]);
            double gr = s->p.c_roll * s->m.gn * meff * reff * reff;
            tq[a] -= gr * (g->w[a] - g->w[b]);
            tq[b] += gr * (g->w[a] - g->w[b]);
        }
    }
    for (int i = 0; i < n; i++) {
        double q[2] = {g->x[i], g->y[i]}, v[2] = {g->vx[i], g->vy[i]};
        double m = 1.0 / g->im[i];
        for (int k = 0; k < 4; k++) {
            const wall *wl = &s->walls[k];
            int ax = walls_axis(k);
            double sgn = walls_sign(k);
            double overlap = g->r[i] - sgn * (q[ax] - wl->pos);
            if (overlap <= 0.0)
                continue;
            double rate = -sgn * (v[ax] - wl->vel);
            double c = wl->grainlike
                           ? wl->gamma * (wl->mode == WALL_PRESSURE ? m * wl->mass / (m + wl->mass) : m)
                           : 2.0 * wl->zeta * sqrt(wl->k * m);
            double f = fmax(0.0, wl->k * overlap + c * rate);
            wall_force[k] += f;
            if (ax)
                fy[i] += sgn * f;
            else
                fx[i] += sgn * f;
        }
    }
    return missing;
}
