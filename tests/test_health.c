/* The health checks (health.h): each fault, planted in a sound packing of
 * 400 grains, is found by health_check with the grains or walls it names,
 * stops timestep_run at the next multiple of check_every, and is found the
 * same with 1 and 3 threads; a sound run passes every check and is the same
 * bit for bit with the checks on and off. */
#include <math.h>
#include <omp.h>
#include <string.h>

#include "check.h"
#include "timestep.h"

enum { N = 400 };

/* A sound packing: jammed, at rest, the mobile right wall under 10 p0. */
static void sound(sim *s)
{
    check_packing(s, N, 5, 0.6, 0);
    sim_setup_walls(s);
    s->walls[WALL_RIGHT].pressure = 10.0;
    s->walls[WALL_TOP].mode = WALL_FIXED;
    s->proto.check_every = 100;
    sim_start(s);
}

static int slot_of(const sim *s, int id)
{
    for (int i = 0; i < s->g.n; i++)
        if (s->g.id[i] == id)
            return i;
    return -1;
}

/* Plants fault `kind` in s. */
static void plant(sim *s, int kind)
{
    grains *g = &s->g;
    int i = slot_of(s, 77);
    switch (kind) {
    case HEALTH_NONFINITE:
        g->vy[i] = NAN;
        break;
    case HEALTH_WALLS_CROSSED:
        s->walls[WALL_TOP].pos = s->walls[WALL_BOTTOM].pos - 0.01;
        break;
    case HEALTH_OVERLAP: {
        /* Grain 77 onto a partner of its list, 0.7 of the smaller radius in. */
        int j = -1;
        for (int sl = 0; sl < s->nl.npairs && j < 0; sl++)
            if (s->nl.own[sl] == i)
                j = s->nl.nb[sl];
            else if (s->nl.nb[sl] == i)
                j = s->nl.own[sl];
        double dx = g->x[i] - g->x[j], dy = g->y[i] - g->y[j], d = sqrt(dx * dx + dy * dy);
        double want = g->r[i] + g->r[j] - 0.7 * fmin(g->r[i], g->r[j]);
        g->x[i] = g->x[j] + dx * want / d;
        g->y[i] = g->y[j] + dy * want / d;
        break;
    }
    case HEALTH_WALL_AWAY:
        s->walls[WALL_RIGHT].pos += 3.0 * sim_width(s);
        break;
    case HEALTH_KINETIC:
        /* Half a p0 <a> per grain of translation is allowed; 2 is not. */
        for (int k = 0; k < g->n; k++)
            g->vx[k] = sqrt(2.0 * 2.0 * s->p.pressure / g->n * g->im[k]);
        break;
    }
}

int main(void)
{
    const char *names[] = {"ok", "non-finite", "walls crossed", "overlap", "wall away", "kinetic"};
    sim s;
    health_fault f;

    /* A sound packing passes; each planted fault is found, the same with 1 and 3 threads. */
    sound(&s);
    CHECK(health_check(&s, &f) == HEALTH_OK, "the sound packing fails the checks: kind %d", f.kind);
    sim_destroy(&s);
    for (int kind = HEALTH_NONFINITE; kind <= HEALTH_KINETIC; kind++) {
        health_fault by[2];
        for (int t = 0; t < 2; t++) {
            omp_set_num_threads(t ? 3 : 1);
            sound(&s);
            plant(&s, kind);
            health_check(&s, &by[t]);
            sim_destroy(&s);
        }
        omp_set_num_threads(2);
        f = by[0];
        printf("  %-13s found as kind %d, grains %d %d, walls %d %d, value %.4g (bound %.4g)\n",
               names[kind], f.kind, f.id[0], f.id[1], f.wall[0], f.wall[1], f.value, f.bound);
        CHECK(f.kind == kind, "%s: found as kind %d", names[kind], f.kind);
        CHECK(by[1].kind == f.kind && by[1].id[0] == f.id[0] && by[1].id[1] == f.id[1] &&
                  by[1].wall[0] == f.wall[0] && by[1].value == f.value,
              "%s: 3 threads find another fault (kind %d, grain %d, value %.17g)", names[kind],
              by[1].kind, by[1].id[0], by[1].value);
        if (kind == HEALTH_NONFINITE || kind == HEALTH_OVERLAP)
            CHECK(f.id[0] == 77 || f.id[1] == 77, "%s: grain 77 not named", names[kind]);
        if (kind == HEALTH_OVERLAP) /* 77 may have come nearer still to another grain */
            CHECK(f.value > 0.7 - 1e-9, "overlap: ratio %.12g, planted 0.7", f.value);
        if (kind == HEALTH_WALLS_CROSSED)
            CHECK(f.wall[0] == WALL_TOP && f.wall[1] == WALL_BOTTOM, "walls %d %d", f.wall[0],
                  f.wall[1]);
        if (kind == HEALTH_WALL_AWAY)
            CHECK(f.wall[0] == WALL_RIGHT, "wall %d", f.wall[0]);
        if (kind == HEALTH_KINETIC)
            CHECK_REL(f.value, 2.0, 1e-9, "kinetic energy per grain [p0 <a>]");
    }

    /* timestep_run stops at the first multiple of check_every and says why. */
    sound(&s);
    s.step = 1234;
    plant(&s, HEALTH_KINETIC);
    int rc = timestep_run(&s, 1000);
    printf("  timestep_run: %d, stopped at step %ld\n", rc, s.step);
    CHECK(rc == HEALTH_KINETIC && s.fault.kind == rc, "timestep_run returned %d", rc);
    CHECK(s.step == 1300 && s.fault.step == 1300, "stopped at step %ld, fault at %ld", s.step,
          s.fault.step);
    char what[1024];
    health_describe(&s, &s.fault, what, sizeof what);
    printf("  %s\n", what);
    CHECK(strstr(what, "numerics.max_ke") && strstr(what, "numerics.c_dt"),
          "the message names neither the bound nor a likely cause");
    sim_destroy(&s);

    /* Grains flown far apart: the rebuild fails with HEALTH_SPREAD, no crash. */
    sound(&s);
    s.g.x[slot_of(&s, 3)] = 1e7;
    rc = sim_rebuild(&s);
    printf("  a grain at x = 1e7: sim_rebuild returned %d, extent [%g, %g]\n", rc,
           s.fault.extent[0], s.fault.extent[1]);
    CHECK(rc == HEALTH_SPREAD && s.fault.extent[1] == 1e7, "rebuild returned %d", rc);
    sim_destroy(&s);

    /* A sound run passes every check, bit for bit as without checks. */
    sim ref;
    sound(&ref);
    ref.proto.check_every = 0;
    sound(&s);
    s.proto.check_every = 1;
    CHECK(timestep_run(&ref, 300) == 0 && timestep_run(&s, 300) == 0, "a sound run failed: %d",
          s.fault.kind);
    int diff = check_state_diff(&ref, &s);
    CHECK(diff == 0, "checks at every step change %d grains or walls", diff);
    sim_destroy(&ref);
    sim_destroy(&s);
    return check_exit("test_health");
}
