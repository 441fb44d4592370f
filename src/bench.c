/* bench.c: builds a dense frictional packing and times the step loop alone.
 * Prints one JSON line on stdout; progress goes to stderr. */
#include "bench.h"

#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "config.h"
#include "diag.h"
#include "forces.h"
#include "h5in.h"
#include "health.h"
#include "host.h"
#include "packing.h"
#include "timestep.h"
#include "util.h"

/* Prepared packings are cached in a small raw file, so that repeated timings
 * (thread sweeps, profiles) skip the preparation: magic, n, seed, then the
 * wall positions and the grain arrays in storage order. Springs are not
 * kept: the preparation is frictionless. */
static const char CACHE_MAGIC[8] = "ESHPK02";

static int cache_load(sim *s, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    char magic[8];
    int n;
    uint64_t seed;
    int ok = fread(magic, 1, 8, f) == 8 && !memcmp(magic, CACHE_MAGIC, 8) &&
             fread(&n, sizeof n, 1, f) == 1 && fread(&seed, sizeof seed, 1, f) == 1 &&
             n == s->g.n && seed == s->p.seed;
    for (int k = 0; ok && k < WALL_COUNT; k++)
        ok = fread(&s->walls[k].pos, sizeof(double), 1, f) == 1;
    double *arr[] = {s->g.x, s->g.y, s->g.r, s->g.vx, s->g.vy, s->g.w};
    for (int a = 0; ok && a < 6; a++)
        ok = fread(arr[a], sizeof(double), (size_t)n, f) == (size_t)n;
    ok = ok && fread(s->g.id, sizeof(int), (size_t)n, f) == (size_t)n;
    fclose(f);
    if (!ok) {
        fprintf(stderr, "eshelby bench: cache '%s' does not match (n, seed); preparing anew\n", path);
        return 0;
    }
    grains_set_mass(&s->g);
    sim_setup_walls(s);
    sim_start(s);
    return 1;
}

static void cache_save(const sim *s, const char *path)
{
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        fprintf(stderr, "eshelby bench: cannot write cache '%s'\n", tmp);
        return;
    }
    int n = s->g.n;
    int ok = fwrite(CACHE_MAGIC, 1, 8, f) == 8 && fwrite(&n, sizeof n, 1, f) == 1 &&
             fwrite(&s->p.seed, sizeof s->p.seed, 1, f) == 1;
    for (int k = 0; ok && k < WALL_COUNT; k++)
        ok = fwrite(&s->walls[k].pos, sizeof(double), 1, f) == 1;
    const double *arr[] = {s->g.x, s->g.y, s->g.r, s->g.vx, s->g.vy, s->g.w};
    for (int a = 0; ok && a < 6; a++)
        ok = fwrite(arr[a], sizeof(double), (size_t)n, f) == (size_t)n;
    ok = ok && fwrite(s->g.id, sizeof(int), (size_t)n, f) == (size_t)n;
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        fprintf(stderr, "eshelby bench: writing cache '%s' failed\n", path);
        remove(tmp);
    }
}

/* The usage, its defaults read from the configuration table. */
static void usage_text(char *buf, size_t len)
{
    const config d = config_default();
    snprintf(buf, len,
             "usage: eshelby bench [-c FILE.ini] [--set section.key=value ...] [--n N] [--steps S]\n"
             "                    [--relax R] [--seed K] [--mu MU] [--skin S] [--no-reorder]\n"
             "                    [--cache FILE | --from PACKING.h5]\n"
             "The parameters are the configuration's (docs/CONFIG.md), as for the other\n"
             "commands; the shortcuts below set their keys, over -c and --set. The top wall\n"
             "moves down at biaxial.rate H0/T0 while timed, the right wall under p0.\n"
             "  --n N        grains.n: grains (default %d, range [64, 67108864])\n"
             "  --steps S    timed steps (default 2000)\n"
             "  --relax R    damped frictionless steps under p0 before timing (default 2000)\n"
             "  --seed K     grains.seed: seed of radii and positions (default %llu)\n"
             "  --mu MU      contact.mu: friction coefficient while timed (default %g)\n"
             "  --skin S     numerics.skin: Verlet skin in mean radii (default %g)\n"
             "  --no-reorder numerics.reorder = 0: keep the initial storage order (no Morton\n"
             "               reordering)\n"
             "  --cache FILE load the prepared packing from FILE if it matches (n, seed),\n"
             "               else prepare it and save it there (remove the file when the\n"
             "               preparation code or another key it depends on changes: they\n"
             "               are not part of the key)\n"
             "  --from FILE  time the last snapshot of an HDF5 packing or run instead\n"
             "               (eshelby prepare's output: the packing other codes are given\n"
             "               by bench/lammps.sh); --n, --seed and --relax are then unused\n"
             "Threads: OMP_NUM_THREADS. Output: one JSON line on stdout.\n",
             d.p.n, (unsigned long long)d.p.seed, d.p.mu, d.p.skin);
}

int bench_main(int argc, char **argv)
{
    long steps = 2000, relax = 2000, seed = 0;
    int n = 0, no_reorder = 0, have_n = 0, have_seed = 0, have_mu = 0, have_skin = 0;
    double mu = 0.0, skin = 0.0;
    const char *cache = NULL, *from = NULL;
    const opt own[] = {
        {"--n", NULL, OPT_INT, &n, 64, 1 << 26, NULL, &have_n},
        {"--steps", NULL, OPT_LONG, &steps, 1, 1e8, NULL, NULL},
        {"--relax", NULL, OPT_LONG, &relax, 0, 1e8, NULL, NULL},
        {"--seed", NULL, OPT_LONG, &seed, 0, INFINITY, NULL, &have_seed},
        {"--mu", NULL, OPT_REAL, &mu, 0, 100, NULL, &have_mu},
        {"--skin", NULL, OPT_REAL, &skin, 1e-3, 10, NULL, &have_skin},
        {"--no-reorder", NULL, OPT_FLAG, &no_reorder, OPT_ANY, NULL, NULL},
        {"--cache", NULL, OPT_STRING, &cache, OPT_ANY, "a file name", NULL},
        {"--from", NULL, OPT_STRING, &from, OPT_ANY, "a file name", NULL},
    };
    char usage[2048];
    usage_text(usage, sizeof usage);
    cli c;
    int rc = cli_parse(&c, argc, argv, usage, 0, own, sizeof own / sizeof own[0]);
    params p = c.cfg.p;
    const double rate = c.cfg.biaxial.rate; /* of the top wall while timed [H0/T0] */
    cli_free(&c);
    if (rc)
        return opts_status(rc);
    if (have_n)
        p.n = n;
    if (have_seed)
        p.seed = (uint64_t)seed;
    if (have_mu)
        p.mu = mu;
    if (have_skin)
        p.skin = skin;
    if (no_reorder)
        p.reorder = 0;
    p.top_mode = WALL_VELOCITY;
    p.top_speed = 0.0;

    double t0 = util_now();
    sim s;
    char msg[512];
    h5in_state pk;
    if (from) {
        if (h5in_read(from, -1, &pk, msg, sizeof msg)) {
            fprintf(stderr, "eshelby bench: %s\n", msg);
            return 2;
        }
        p.n = pk.n;
    }
    sim_init(&s, &p);
    if (from)
        h5in_to_grains(&pk, &s.g);
    if (sim_derive(&s, msg, sizeof msg) != 0) {
        fprintf(stderr, "eshelby bench: %s\n", msg);
        return 2;
    }
    if (from) {
        sim_setup_walls(&s);
        for (int k = 0; k < WALL_COUNT; k++)
            s.walls[k].pos = pk.walls[k];
        h5in_free(&pk);
        sim_start(&s);
    } else if (!cache || !cache_load(&s, cache)) {
        fprintf(stderr, "bench: preparing a packing of %d grains...\n", p.n);
        packing_make(&s, 3e-2, 1500, relax);
        if (cache)
            cache_save(&s, cache);
    }
    /* Biaxial loading while timed: top wall down at biaxial.rate (2e-5 H0 / T0). */
    s.p.top_speed = rate * sim_height(&s);
    s.walls[WALL_TOP].vel = -s.p.top_speed;
    double t_setup = util_now() - t0;
    long rebuilds0 = s.nl.rebuilds;

    fprintf(stderr, "bench: set-up %.1f s; timing %ld steps...\n", t_setup, steps);
    double t1 = util_now();
    if (timestep_run(&s, steps)) {
        health_report(&s, "bench", "nothing was written");
        sim_destroy(&s);
        return 1;
    }
    double secs = util_now() - t1;

    diag d = diag_measure(&s);
    printf("{\"n\": %d, \"steps\": %ld, \"threads\": %d, \"seconds\": %.6f, "
           "\"particle_steps_per_s\": %.6e, \"ns_per_particle_step\": %.4f, "
           "\"neighbors_per_particle\": %.4f, \"contacts_per_particle\": %.4f, "
           "\"sliding_fraction\": %.4f, \"rebuilds\": %ld, \"setup_seconds\": %.3f, "
           "\"packing_fraction\": %.5f, \"sigma_xx\": %.5f, \"sigma_yy\": %.5f, "
           "\"dt\": %.6e, \"mu\": %g, \"skin\": %g, \"reorder\": %d, \"cpu\": ",
           p.n, steps, omp_get_max_threads(), secs, (double)p.n * steps / secs,
           1e9 * secs / ((double)p.n * steps), 2.0 * s.nl.npairs / p.n, d.coordination,
           d.contacts ? (double)d.sliding / d.contacts : 0.0, s.nl.rebuilds - rebuilds0, t_setup,
           diag_packing_fraction(&s), s.walls[WALL_RIGHT].force / sim_height(&s),
           s.walls[WALL_TOP].force / sim_width(&s), s.m.dt, p.mu, p.skin, p.reorder);
    host_cpu_json(stdout);
    fputs("}\n", stdout);
    sim_destroy(&s);
    return 0;
}
