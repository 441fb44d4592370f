/* check.h: assertions for the test programs, and helpers shared by them.
 * A failed check prints file:line and the values, and the program exits 1 at
 * the end (check_exit), so one run reports every failure. */
#ifndef ESH_CHECK_H
#define ESH_CHECK_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "packing.h"
#include "rng.h"
#include "sim.h"
#include "timestep.h"
#include "util.h"

static int check_failures;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);                                   \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
            check_failures++;                                                                      \
        }                                                                                          \
    } while (0)

/* |a - b| <= tol |b|, printing both. */
#define CHECK_REL(a, b, tol, what)                                                                 \
    do {                                                                                           \
        double a_ = (a), b_ = (b);                                                                 \
        CHECK(fabs(a_ - b_) <= (tol) * fabs(b_), "%s: %.15g vs expected %.15g (rel %.3g > %.3g)", \
              what, a_, b_, fabs(a_ - b_) / fabs(b_), (double)(tol));                              \
        printf("  %-40s %.12g (expected %.12g, rel %.2e, tol %.1e)\n", what, a_, b_,              \
               fabs(a_ - b_) / fabs(b_), (double)(tol));                                           \
    } while (0)

static inline int check_exit(const char *name)
{
    if (check_failures) {
        printf("%s: %d check(s) failed\n", name, check_failures);
        return 1;
    }
    printf("%s: all checks passed\n", name);
    return 0;
}

/* Storage slot of each id: slot[id[i]] = i. */
static inline void check_slots(const grains *g, int *slot)
{
    for (int i = 0; i < g->n; i++)
        slot[g->id[i]] = i;
}

/* Number of grains whose state (position, velocity, spin) differs in any bit
 * between two simulations, matched by id, plus the number of walls whose
 * position, velocity, force or contact count differs. */
static inline int check_state_diff(const sim *a, const sim *b)
{
    const grains *ga = &a->g, *gb = &b->g;
    if (ga->n != gb->n)
        return ga->n > gb->n ? ga->n : gb->n;
    int n = ga->n, bad = 0;
    int *sa = util_alloc((size_t)n, sizeof(int)), *sb = util_alloc((size_t)n, sizeof(int));
    check_slots(ga, sa);
    check_slots(gb, sb);
    for (int id = 0; id < n; id++) {
        int i = sa[id], j = sb[id];
        double va[5] = {ga->x[i], ga->y[i], ga->vx[i], ga->vy[i], ga->w[i]};
        double vb[5] = {gb->x[j], gb->y[j], gb->vx[j], gb->vy[j], gb->w[j]};
        bad += memcmp(va, vb, sizeof va) != 0;
    }
    for (int k = 0; k < WALL_COUNT; k++) {
        const wall *wa = &a->walls[k], *wb = &b->walls[k];
        double va[3] = {wa->pos, wa->vel, wa->force}, vb[3] = {wb->pos, wb->vel, wb->force};
        bad += memcmp(va, vb, sizeof va) != 0 || wa->contacts != wb->contacts;
    }
    util_free(sa);
    util_free(sb);
    return bad;
}

/* A dense packing of n grains between fixed walls as stiff as grains, jammed
 * but not yet at rest: packing_jammed at packing fraction 0.845 (some ten p0).
 * Parameters are default. */
static inline void check_jammed(sim *s, int n, uint64_t seed)
{
    params p = params_default();
    p.n = n;
    p.seed = seed;
    p.top_mode = WALL_FIXED;
    sim_init(s, &p);
    char msg[256];
    if (sim_derive(s, msg, sizeof msg) != 0)
        util_die("%s", msg);
    packing_jammed(s, 500);
}

/* The FIRE tolerance of check_packing: 1e-6 of the typical contact force at p0. */
static inline double check_ftol(const sim *s) { return 1e-6 * s->p.pressure * 2.0 * s->m.r_mean; }

/* A dense, static, jammed packing of n grains: check_jammed, then FIRE until
 * no net force exceeds check_ftol (at_p0: after bringing the Love pressure to
 * p0, else at packing fraction 0.845). Velocities are zero; then mu is set. */
static inline void check_packing(sim *s, int n, uint64_t seed, double mu, int at_p0)
{
    check_jammed(s, n, seed);
    if (at_p0)
        packing_at_pressure(s, 0.02, check_ftol(s), 50000);
    else
        packing_fire(s, check_ftol(s), 50000);
    s->proto.mu = mu;
}

/* Random velocities in [-v/2, v/2) and spins in [-w/2, w/2), keyed by id. */
static inline void check_shake(sim *s, uint64_t seed, double v, double w)
{
    for (int i = 0; i < s->g.n; i++) {
        uint64_t id = (uint64_t)s->g.id[i];
        s->g.vx[i] = v * (rng_uniform(seed, RNG_VEL_X, id) - 0.5);
        s->g.vy[i] = v * (rng_uniform(seed, RNG_VEL_Y, id) - 0.5);
        s->g.w[i] = w * (rng_uniform(seed, RNG_SHUFFLE, id) - 0.5);
    }
}

/* check_packing, shaken (check_shake), then `steps` steps with the default
 * walls, the mobile one under 10 p0 (the jammed box's own pressure), so that
 * springs are loaded and some contacts slide. */
static inline void check_shaken_run(sim *s, int n, uint64_t seed, uint64_t shake, double v, double w,
                                    long steps)
{
    check_packing(s, n, seed, 0.6, 0);
    check_shake(s, shake, v, w);
    sim_setup_walls(s);
    s->walls[WALL_RIGHT].pressure = 10.0;
    sim_start(s);
    timestep_run(s, steps);
}

/* Two grains of the mean mass M0 / 2 = 0.5 with parameters p (p->n = 2), walls
 * fixed and far away; positions are left to the caller, then sim_start. */
static inline void check_two_grains(sim *s, params *p)
{
    p->n = 2;
    p->top_mode = WALL_FIXED;
    sim_init(s, p);
    for (int i = 0; i < 2; i++)
        s->g.r[i] = sqrt(0.5 / ESH_PI);
    grains_set_mass(&s->g);
    char msg[256];
    if (sim_derive(s, msg, sizeof msg) != 0)
        util_die("%s", msg);
    sim_setup_walls(s);
    s->walls[WALL_LEFT].pos = s->walls[WALL_BOTTOM].pos = -10.0;
    s->walls[WALL_RIGHT].pos = s->walls[WALL_TOP].pos = 10.0;
    s->walls[WALL_RIGHT].mode = WALL_FIXED;
}

/* A lattice of equal disks, nx per row, ny rows: each disk touches the four
 * of the rows above and below along +-phi (degrees) from the horizontal at
 * distance L, and, when phi = 60, its two neighbours in the row too (the
 * triangular crystal); L = 2r - delta with delta = 2r p0 / (2 kN), so every
 * contact carries some p0. The walls touch the outer disks, the right one
 * mobile; springs unloaded. *bond = L, *fill = the packing fraction. */
static inline void check_lattice(sim *s, int nx, int ny, double phi_deg, double *bond, double *fill)
{
    params p = params_default();
    p.n = nx * ny;
    p.r_ratio = 1.0;
    p.top_mode = WALL_FIXED;
    sim_init(s, &p);
    char msg[256];
    if (sim_derive(s, msg, sizeof msg))
        util_die("%s", msg);
    sim_setup_walls(s);
    const double r = s->g.r[0], L = 2.0 * r * (1.0 - 0.5 * p.pressure / s->m.kn);
    const double ph = phi_deg * ESH_PI / 180.0, ax = 2.0 * L * cos(ph), h = L * sin(ph);
    for (int row = 0; row < ny; row++)
        for (int c = 0; c < nx; c++) {
            int k = row * nx + c;
            s->g.x[k] = r + c * ax + (row % 2 ? 0.5 * ax : 0.0);
            s->g.y[k] = r + row * h;
        }
    /* Walls overlapping the outer disks by what carries a few p0 on them. */
    const double dw = p.pressure * L / s->walls[WALL_LEFT].k;
    s->walls[WALL_LEFT].pos = dw;
    s->walls[WALL_BOTTOM].pos = dw;
    s->walls[WALL_RIGHT].pos = r + (nx - 1) * ax + 0.5 * ax + r - p.pressure * L / s->walls[WALL_RIGHT].k;
    s->walls[WALL_TOP].pos = r + (ny - 1) * h + r - dw;
    sim_start(s);
    *bond = L;
    *fill = ESH_PI * r * r / (h * ax);
}

#endif
