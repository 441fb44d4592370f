#include "diag.h"

#include <math.h>

#include "forces.h"
#include "rsum.h"

diag diag_measure(const sim *s)
{
    const grains *g = &s->g;
    const neigh *nl = &s->nl;
    diag d = {0};
    rsum kt, kr, pc, pw, lp;
    rsum_zero(&lp);
    rsum_zero(&kt);
    rsum_zero(&kr);
    rsum_zero(&pc);
    rsum_zero(&pw);
    int contacts = 0, sliding = 0, rolling = 0, wc = 0;
    double max_ov = 0.0;
    const double mu = s->proto.mu, kn = s->m.kn, kt_s = s->m.kt, mur = s->proto.mu_r;
    const double kroll = FORCES_KR * kn * mur * mur; /* over r_eff^2 */
#pragma omp parallel
    {
        rsum a, b, c, e, l;
        rsum_zero(&l);
        rsum_zero(&a);
        rsum_zero(&b);
        rsum_zero(&c);
        rsum_zero(&e);
#pragma omp for schedule(static) reduction(+ : contacts, sliding, rolling, wc) reduction(max : max_ov)
        for (int i = 0; i < g->n; i++) {
            double m = 1.0 / g->im[i];
            rsum_add(&a, 0.5 * m * (g->vx[i] * g->vx[i] + g->vy[i] * g->vy[i]));
            rsum_add(&b, 0.5 * g->w[i] * g->w[i] / g->ii[i]);
            for (int sl = nl->start[i]; sl < nl->start[i + 1]; sl++) {
                int j = nl->nb[sl];
                double dx = g->x[j] - g->x[i], dy = g->y[j] - g->y[i];
                double ov = g->r[i] + g->r[j] - sqrt(dx * dx + dy * dy);
                if (ov <= 0.0)
                    continue;
                contacts++;
                max_ov = fmax(max_ov, ov);
                double xi2 = nl->xix[sl] * nl->xix[sl] + nl->xiy[sl] * nl->xiy[sl];
                const double reff = nl->reff[sl], th = nl->rol[sl];
                rsum_add(&c, 0.5 * kn * ov * ov + 0.5 * kt_s * xi2 + 0.5 * kroll * reff * reff * th * th);
                /* Normal force magnitude along the normal, tangential force as stored. */
                double inv = 1.0 / sqrt(dx * dx + dy * dy);
                double fn = nl->pfx[sl] * dx * inv + nl->pfy[sl] * dy * inv;
                double ft = -nl->pfx[sl] * dy * inv + nl->pfy[sl] * dx * inv;
                rsum_add(&l, nl->pfx[sl] * dx + nl->pfy[sl] * dy);
                if (mu > 0.0 && fn > 0.0 && fabs(ft) >= mu * fn * (1.0 - 1e-9))
                    sliding++;
                if (mur > 0.0 && fn > 0.0 && kroll * reff * fabs(th) >= mur * fn * (1.0 - 1e-9))
                    rolling++;
            }
            double q[2] = {g->x[i], g->y[i]};
            for (int k = 0; k < WALL_COUNT; k++) {
                const wall *w = &s->walls[k];
                double ov = g->r[i] - walls_sign(k) * (q[walls_axis(k)] - w->pos);
                if (ov > 0.0) {
                    wc++;
                    rsum_add(&e, 0.5 * w->k * ov * ov);
                }
            }
        }
#pragma omp critical
        {
            /* Integer merges: the order of arrival does not change the sum. */
            rsum_merge(&kt, &a);
            rsum_merge(&kr, &b);
            rsum_merge(&pc, &c);
            rsum_merge(&pw, &e);
            rsum_merge(&lp, &l);
        }
    }
    d.ke_trans = rsum_value(&kt);
    d.ke_rot = rsum_value(&kr);
    d.pe_contacts = rsum_value(&pc);
    d.pe_walls = rsum_value(&pw);
    for (int k = 0; k < WALL_COUNT; k++)
        if (s->walls[k].mode == WALL_PRESSURE)
            d.ke_walls += 0.5 * s->walls[k].mass * s->walls[k].vel * s->walls[k].vel;
    d.contacts = contacts;
    d.sliding = sliding;
    d.rolling = rolling;
    d.wall_contacts = wc;
    d.coordination = 2.0 * contacts / g->n;
    d.max_overlap = max_ov / s->m.r_mean;
    d.pressure = rsum_value(&lp) / (2.0 * sim_width(s) * sim_height(s));
    return d;
}

double diag_packing_fraction(const sim *s) { return 1.0 / (sim_width(s) * sim_height(s)); }
