/* bench.c: builds a dense frictional packing and times the step loop alone.
 * Prints one JSON line on stdout; progress goes to stderr. */
#include "bench.h"

#include <errno.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

static void usage(FILE *f)
{
    fputs("usage: eshelby bench [--n N] [--steps S] [--relax R] [--seed K] [--mu MU] [--skin S]\n"
          "                    [--no-reorder] [--cache FILE | --from PACKING.h5]\n"
          "  --n N        grains (default 65536, range [64, 67108864])\n"
          "  --steps S    timed steps (default 2000)\n"
          "  --relax R    damped frictionless steps under p0 before timing (default 2000)\n"
          "  --seed K     seed of radii and positions (default 1)\n"
          "  --mu MU      friction coefficient while timed (default 0.6)\n"
          "  --skin S     Verlet skin in mean radii (default 0.3)\n"
          "  --no-reorder keep the initial storage order (no Morton reordering)\n"
          "  --cache FILE load the prepared packing from FILE if it matches (n, seed),\n"
          "               else prepare it and save it there (remove the file when the\n"
          "               preparation code changes: it is not part of the key)\n"
          "  --from FILE  time the last snapshot of an HDF5 packing or run instead\n"
          "               (eshelby prepare's output: the packing other codes are given\n"
          "               by bench/lammps.sh); --n, --seed and --relax are then unused\n"
          "Threads: OMP_NUM_THREADS. Output: one JSON line on stdout.\n",
          f);
}

/* Parses a whole number in [lo, hi] or exits with status 2. */
static long parse_long(const char *opt, const char *v, long lo, long hi)
{
    char *end;
    errno = 0;
    long x = v ? strtol(v, &end, 10) : 0;
    if (!v || errno || *end || end == v || x < lo || x > hi) {
        fprintf(stderr, "eshelby bench: %s needs a whole number in [%ld, %ld], got '%s'\n", opt, lo,
                hi, v ? v : "");
        exit(2);
    }
    return x;
}

static double parse_double(const char *opt, const char *v, double lo, double hi)
{
    char *end;
    errno = 0;
    double x = v ? strtod(v, &end) : 0.0;
    if (!v || errno || *end || end == v || !(x >= lo && x <= hi)) {
        fprintf(stderr, "eshelby bench: %s needs a number in [%g, %g], got '%s'\n", opt, lo, hi,
                v ? v : "");
        exit(2);
    }
    return x;
}

int bench_main(int argc, char **argv)
{
    params p = params_default();
    long steps = 2000, relax = 2000;
    double mu = 0.6;
    const char *cache = NULL, *from = NULL;
    for (int a = 1; a < argc; a++) {
        const char *o = argv[a], *v = a + 1 < argc ? argv[a + 1] : NULL;
        if (!strcmp(o, "--n")) {
            p.n = (int)parse_long(o, v, 64, 1L << 26);
            a++;
        } else if (!strcmp(o, "--steps")) {
            steps = parse_long(o, v, 1, 100000000L);
            a++;
        } else if (!strcmp(o, "--relax")) {
            relax = parse_long(o, v, 0, 100000000L);
            a++;
        } else if (!strcmp(o, "--seed")) {
            p.seed = (uint64_t)parse_long(o, v, 0, 0x7fffffffffffffffL);
            a++;
        } else if (!strcmp(o, "--skin")) {
            p.skin = parse_double(o, v, 1e-3, 10.0);
            a++;
        } else if (!strcmp(o, "--mu")) {
            mu = parse_double(o, v, 0.0, 100.0);
            a++;
        } else if (!strcmp(o, "--cache")) {
            if (!v) {
                fprintf(stderr, "eshelby bench: --cache needs a file name\n");
                return 2;
            }
            cache = v;
            a++;
        } else if (!strcmp(o, "--from")) {
            if (!v) {
                fprintf(stderr, "eshelby bench: --from needs a file name\n");
                return 2;
            }
            from = v;
            a++;
        } else if (!strcmp(o, "--no-reorder")) {
            p.reorder = 0;
        } else if (!strcmp(o, "--help") || !strcmp(o, "-h")) {
            usage(stdout);
            return 0;
        } else {
            fprintf(stderr, "eshelby bench: unknown option '%s'\n", o);
            usage(stderr);
            return 2;
        }
    }
    p.mu = mu;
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
    /* Biaxial loading while timed: top wall down at 2e-5 H0 / T0. */
    s.proto.top_speed = 2e-5 * sim_height(&s);
    s.walls[WALL_TOP].vel = -s.proto.top_speed;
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
           s.walls[WALL_TOP].force / sim_width(&s), s.m.dt, mu, p.skin, p.reorder);
    host_cpu_json(stdout);
    fputs("}\n", stdout);
    sim_destroy(&s);
    return 0;
}
