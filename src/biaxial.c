/* biaxial.c: preparation and biaxial loading as commands, with output,
 * checkpoints and progress.
 *
 * The biaxial loop, per block of biaxial.record_every steps:
 *   1. timestep_run: the top wall moves down at rate H0 / T0, the right wall
 *      is under pressure p0;
 *   2. strain by regression (reference renewed every ref_increment);
 *   3. one time-series row; a snapshot when eps_yy passes the next multiple
 *      of snapshot_strain;
 *   4. when a checkpoint is due, or a signal arrived: flush the output, then
 *      write the checkpoint, which records how many rows and frames the
 *      output holds. A resumed run truncates the output back to those counts
 *      and redoes the rest, bit for bit.
 * A failed health check (health.h), in the steps or just before a
 * checkpoint, stops the run with exit status 1: no checkpoint is written
 * after it, so the last one holds a state that passed the checks.
 * Output is read-only with respect to the simulation: writing it never
 * changes the trajectory. */
#define _POSIX_C_SOURCE 200809L
#include "biaxial.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "checkpoint.h"
#include "cli.h"
#include "diag.h"
#include "forces.h"
#include "h5in.h"
#include "health.h"
#include "prepare.h"
#include "strain.h"
#include "stress.h"
#include "timestep.h"
#include "util.h"

/* ---- snapshots ---------------------------------------------------------- */

/* Buffers for writing one frame by grain id. */
typedef struct {
    double *pos, *vel, *omega, *stress;
    stress_contacts ct;
} frame_buf;

static void frame_buf_init(frame_buf *b, int n)
{
    b->pos = util_alloc(2 * (size_t)n, sizeof(double));
    b->vel = util_alloc(2 * (size_t)n, sizeof(double));
    b->omega = util_alloc((size_t)n, sizeof(double));
    b->stress = util_alloc(3 * (size_t)n, sizeof(double));
    stress_contacts_init(&b->ct);
}

static void frame_buf_free(frame_buf *b)
{
    util_free(b->pos);
    util_free(b->vel);
    util_free(b->omega);
    util_free(b->stress);
    stress_contacts_destroy(&b->ct);
}

static void write_frame(h5out *o, const sim *s, frame_buf *b)
{
    const grains *g = &s->g;
#pragma omp parallel for schedule(static)
    for (int i = 0; i < g->n; i++) {
        int k = g->id[i];
        b->pos[2 * k] = g->x[i];
        b->pos[2 * k + 1] = g->y[i];
        b->vel[2 * k] = g->vx[i];
        b->vel[2 * k + 1] = g->vy[i];
        b->omega[k] = g->w[i];
    }
    stress_grains(s, b->stress);
    stress_contacts_collect(s, &b->ct);
    h5out_frame f = {
        .step = s->step,
        .time = s->t,
        .walls = {s->walls[0].pos, s->walls[1].pos, s->walls[2].pos, s->walls[3].pos},
        .pos = b->pos,
        .vel = b->vel,
        .omega = b->omega,
        .stress = b->stress,
        .ncontacts = b->ct.n,
        .ci = b->ct.i,
        .cj = b->ct.j,
        .fn = b->ct.fn,
        .ft = b->ct.ft,
        .xi = b->ct.xi,
    };
    h5out_frame_write(o, &f);
}

/* Creates the run's output at `path` with its provenance and the radii by id. */
static h5out *create_output(const cli *c, const char *path, const sim *s, int nobs,
                            const char *const *names, const char *const *units, char *err,
                            int errlen)
{
    h5out_meta meta = cli_meta(c);
    double *radius = util_alloc((size_t)s->g.n, sizeof(double));
    for (int i = 0; i < s->g.n; i++)
        radius[s->g.id[i]] = s->g.r[i];
    h5out *out = h5out_create(path, s->g.n, radius, nobs, names, units, &meta,
                              c->cfg.output.compression, err, errlen);
    util_free(radius);
    return out;
}

/* Sets up a sim from the configuration; returns 0 or prints why and returns 2. */
static int make_sim(sim *s, const cli *c, int n)
{
    params p = c->cfg.p;
    p.n = n;
    sim_init(s, &p);
    char msg[256];
    if (sim_derive(s, msg, sizeof msg)) {
        fprintf(stderr, "eshelby %s: %s\n", c->cmd, msg);
        sim_destroy(s);
        return 2;
    }
    return 0;
}

/* ---- prepare ------------------------------------------------------------ */

static const char *const PREP_OBS[] = {"phi", "p_love", "sigma_xx", "sigma_yy", "ke",
                                       "v_right", "v_top", "coordination", "stage"};
static const char *const PREP_UNITS[] = {"1", "p0", "p0", "p0", "p0 <a>", "L0/T0", "L0/T0", "1", "1"};
enum { PREP_NOBS = sizeof PREP_OBS / sizeof PREP_OBS[0] };

typedef struct {
    h5out *out;
    cli_progress prog;
    cli_threads threads;
    long steps0;
    double t_wall;
    int n;
} prep_ctx;

static int prep_observe(void *user, const sim *s, const prepare_status *st)
{
    prep_ctx *x = user;
    double v[PREP_NOBS] = {st->phi,   st->p_love, st->sigma_xx,     st->sigma_yy,
                           st->ke,    st->v_right, st->v_top, st->coordination,
                           strcmp(st->stage, "compression") ? 1.0 : 0.0};
    h5out_row(x->out, s->step, s->t, v);
    double now = util_now();
    double rate = (s->step - x->steps0) * (double)x->n / fmax(1e-9, now - x->t_wall) * 1e-6;
    char what[200];
    snprintf(what, sizeof what, "%s phi %.4f p/p0 %.4f ke %.2e | %.1f M p-steps/s", st->stage,
             st->phi, st->p_love, st->ke, rate);
    cli_progress_show(&x->prog, st->progress, what, 0);
    cli_threads_poll(&x->threads);
    return cli_stop_requested();
}

static const char PREP_USAGE[] =
    "usage: eshelby prepare [-c FILE.ini] [--set section.key=value ...] -o PACKING.h5\n"
    "                       [--force] [--quiet]\n"
    "A random gas of grains.n grains (grains.seed), compressed without friction to\n"
    "the pressure walls.pressure and relaxed (keys of [prepare], docs/CONFIG.md).\n"
    "Writes the packing as an H5MD file with the preparation's time series, under\n"
    "PACKING.partial.h5 until it is complete (an earlier PACKING.h5 stays till then).\n";

int biaxial_prepare_main(int argc, char **argv)
{
    cli c;
    int rc = cli_parse(&c, argc, argv, PREP_USAGE, 0, 0);
    if (rc) {
        cli_free(&c);
        return rc < 0 ? 0 : rc;
    }
    if ((rc = cli_check_output(&c)) != 0) {
        cli_free(&c);
        return rc;
    }
    sim s;
    if ((rc = make_sim(&s, &c, c.cfg.p.n)) != 0) {
        cli_free(&c);
        return rc;
    }
    char msg[512];
    double t0 = util_now();
    if (prepare_gas(&s, c.cfg.prepare.phi_gas, msg, sizeof msg)) {
        fprintf(stderr, "eshelby prepare: %s\n", msg);
        sim_destroy(&s);
        cli_free(&c);
        return 2;
    }
    /* Written under a temporary name, moved over c.output when complete. */
    char *partial = cli_sibling(c.output, ".partial.h5");
    char *partial_xdmf = cli_sibling(partial, ".xdmf");
    remove(partial);
    remove(partial_xdmf);
    util_free(partial_xdmf);
    h5out *out = create_output(&c, partial, &s, PREP_NOBS, PREP_OBS, PREP_UNITS, msg, sizeof msg);
    if (!out) {
        fprintf(stderr, "eshelby prepare: %s\n", msg);
        util_free(partial);
        sim_destroy(&s);
        cli_free(&c);
        return 1;
    }
    cli_catch_signals();
    prep_ctx x = {.out = out, .steps0 = s.step, .t_wall = util_now(), .n = s.g.n};
    cli_threads_init(&x.threads, &c);
    cli_progress_init(&x.prog, &c);
    prepare_status st;
    int unsettled = prepare_run(&s, &c.cfg, prep_observe, &x, &st);
    cli_progress_end(&x.prog);
    if (unsettled < 0) {
        h5out_close(out);
        snprintf(msg, sizeof msg, "its time series up to the %s is in %s (no packing); %s is "
                 "untouched", unsettled == -1 ? "failure" : "signal", partial, c.output);
        if (unsettled == -1)
            health_report(&s, "prepare", msg);
        else
            fprintf(stderr, "eshelby prepare: stopped by a signal at step %ld; %s\n", s.step, msg);
        rc = unsettled == -1 ? 1 : 128 + cli_stop_requested();
        util_free(partial);
        sim_destroy(&s);
        cli_free(&c);
        return rc;
    }
    frame_buf fb;
    frame_buf_init(&fb, s.g.n);
    write_frame(out, &s, &fb);
    frame_buf_free(&fb);
    rc = h5out_close_as(out, c.output, msg, sizeof msg);
    util_free(partial);
    if (rc) {
        fprintf(stderr, "eshelby prepare: %s\n", msg);
        sim_destroy(&s);
        cli_free(&c);
        return 1;
    }
    double secs = util_now() - t0;
    printf("prepared %d grains in %.1f s (%ld steps, %.3f T0)%s\n", s.g.n, secs, s.step, s.t,
           unsettled ? ": NOT SETTLED within prepare.max_time" : "");
    printf("  packing fraction %.5f, coordination %.4f\n", st.phi, st.coordination);
    printf("  wall stresses sigma_xx %.5f p0, sigma_yy %.5f p0; grain Love pressure %.5f p0\n",
           st.sigma_xx, st.sigma_yy, st.p_love);
    printf("  kinetic energy per grain %.3g p0 <a>; wall speeds %.3g, %.3g L0/T0\n", st.ke,
           st.v_right, st.v_top);
    printf("  height H0 %.6f L0, width %.6f L0; written to %s\n", sim_height(&s), sim_width(&s),
           c.output);
    if (unsettled)
        fprintf(stderr, "eshelby prepare: not settled within prepare.max_time = %g T0 (kinetic "
                        "energy %.3g p0 <a> per grain, prepare.ke_tol %g); written all the same, "
                        "exit status 1\n",
                c.cfg.prepare.max_time, st.ke, c.cfg.prepare.ke_tol);
    sim_destroy(&s);
    cli_free(&c);
    return unsettled ? 1 : 0;
}

/* ---- biaxial ------------------------------------------------------------ */

static const char *const BX_OBS[] = {
    "eps_xx",      "eps_yy",     "eps_v",     "sigma_xx",    "sigma_yy",
    "wall_left",   "wall_bottom", "wall_right", "wall_top",   "v_right",
    "ke_trans",    "ke_rot",     "coordination", "sliding_fraction", "max_overlap",
    "contacts",    "p_love"};
static const char *const BX_UNITS[] = {
    "1",  "1",  "1",  "p0", "p0", "L0", "L0", "L0", "L0", "L0/T0", "M0 L0^2/T0^2",
    "M0 L0^2/T0^2", "1", "1", "mean radius", "1", "p0"};
enum { BX_NOBS = sizeof BX_OBS / sizeof BX_OBS[0] };

/* The driver's own part of a checkpoint. */
typedef struct {
    double h0, w0;       /* height and width at the start of loading [L0] */
    long step0;          /* step at the start of loading */
    long rows, frames;   /* output rows and frames at the checkpoint */
    long next_snapshot;  /* the next snapshot comes at eps_yy = next_snapshot * snapshot_strain */
    long next_fine;      /* ... or, below fine_until, at eps_yy = next_fine * snapshot_fine */
    long last_frame_step;
    int done;            /* the target strain was reached */
} bx_state;

static void record_row(h5out *o, const sim *s, const strain *e, double *eps_yy, double *syy)
{
    diag d = diag_measure(s);
    double exx = strain_xx(e), eyy = strain_yy(e);
    double v[BX_NOBS] = {exx,
                         eyy,
                         exx + eyy,
                         s->walls[WALL_RIGHT].force / sim_height(s),
                         s->walls[WALL_TOP].force / sim_width(s),
                         s->walls[WALL_LEFT].pos,
                         s->walls[WALL_BOTTOM].pos,
                         s->walls[WALL_RIGHT].pos,
                         s->walls[WALL_TOP].pos,
                         s->walls[WALL_RIGHT].vel,
                         d.ke_trans,
                         d.ke_rot,
                         d.coordination,
                         d.contacts ? (double)d.sliding / d.contacts : 0.0,
                         d.max_overlap,
                         d.contacts,
                         d.pressure};
    h5out_row(o, s->step, s->t, v);
    *eps_yy = eyy;
    *syy = v[4];
}

static const char BX_USAGE[] =
    "usage: eshelby biaxial [-c FILE.ini] [--set section.key=value ...] --from PACKING.h5\n"
    "                       -o RUN.h5 [--force] [--quiet]\n"
    "       eshelby biaxial [-c FILE.ini] [--set ...] -o RUN.h5 --resume\n"
    "Friction contact.mu on, the top wall driven down at biaxial.rate H0/T0, the right\n"
    "wall under walls.pressure, up to biaxial.target_strain (docs/CONFIG.md). Writes\n"
    "RUN.h5 (H5MD), RUN.xdmf (ParaView) and RUN.ckpt (checkpoint, for --resume); with\n"
    "--force over an earlier run, RUN.partial.* until the new one is complete.\n";

/* Starts a new run from a packing: returns 0 or an exit status. */
static int bx_start(sim *s, strain *e, bx_state *bs, const cli *c)
{
    char err[512];
    h5in_state pk;
    if (h5in_read(c->from, -1, &pk, err, sizeof err)) {
        fprintf(stderr, "eshelby biaxial: %s\n", err);
        return 2;
    }
    if (pk.n != c->cfg.p.n) {
        fprintf(stderr,
                "eshelby biaxial: '%s' holds %d grains but grains.n = %d; set grains.n = %d\n",
                c->from, pk.n, c->cfg.p.n, pk.n);
        h5in_free(&pk);
        return 2;
    }
    int rc = make_sim(s, c, pk.n);
    if (rc) {
        h5in_free(&pk);
        return rc;
    }
    grains *g = &s->g;
    h5in_to_grains(&pk, g);
    if (sim_derive(s, err, sizeof err)) {
        fprintf(stderr, "eshelby biaxial: %s\n", err);
        h5in_free(&pk);
        return 2;
    }
    double h0 = pk.walls[WALL_TOP] - pk.walls[WALL_BOTTOM];
    s->proto.top_mode = WALL_VELOCITY;
    s->proto.top_speed = c->cfg.biaxial.rate * h0;
    s->proto.damp_global = 0.0;
    sim_setup_walls(s);
    for (int k = 0; k < WALL_COUNT; k++)
        s->walls[k].pos = pk.walls[k];
    h5in_free(&pk);
    if (sim_start(s)) {
        health_report(s, "biaxial", "the packing cannot be used; nothing was written");
        return 1;
    }
    strain_reset(e, g);
    *bs = (bx_state){.h0 = h0, .w0 = sim_width(s), .step0 = 0, .next_snapshot = 1, .next_fine = 1,
                     .last_frame_step = -1};
    return 0;
}

int biaxial_main(int argc, char **argv)
{
    cli c;
    int rc = cli_parse(&c, argc, argv, BX_USAGE, 1, 1);
    if (rc) {
        cli_free(&c);
        return rc < 0 ? 0 : rc;
    }
    /* With --force over an earlier run, the new one is staged in
     * RUN.partial.{h5,xdmf,ckpt} and moved over RUN.* only when complete;
     * --resume continues a staged run where there is one. */
    char *staged = cli_sibling(c.output, ".partial.h5");
    char *staged_ckpt = cli_sibling(staged, ".ckpt"), *final_ckpt = cli_sibling(c.output, ".ckpt");
    const char *work = c.output;
    struct stat sb;
    if (c.resume ? stat(staged_ckpt, &sb) == 0 : c.force && (stat(c.output, &sb) == 0 ||
                                                              stat(final_ckpt, &sb) == 0))
        work = staged;
    char *ckpt = cli_sibling(work, ".ckpt");
    char err[512];
    sim s;
    strain e;
    bx_state bs;
    h5out *out = NULL;
    const config *cf = &c.cfg;
    if (c.resume) {
        if (c.from)
            fprintf(stderr, "eshelby biaxial: --from is ignored with --resume\n");
        int n = checkpoint_peek_n(ckpt, err, sizeof err);
        if (n < 0) {
            fprintf(stderr, "eshelby biaxial: %s\n", err);
            rc = 2;
            goto done_cli;
        }
        if (n != cf->p.n) {
            fprintf(stderr, "eshelby biaxial: the checkpoint holds %d grains but grains.n = %d\n",
                    n, cf->p.n);
            rc = 2;
            goto done_cli;
        }
        if ((rc = make_sim(&s, &c, n)) != 0)
            goto done_cli;
        strain_init(&e, n);
        char *text = NULL;
        if (checkpoint_read(ckpt, &s, &e, &bs, sizeof bs, &text, err, sizeof err)) {
            fprintf(stderr, "eshelby biaxial: %s\n", err);
            rc = 2;
            goto done_sim;
        }
        int same = !strcmp(text, c.config_text);
        util_free(text);
        if (!same) {
            fprintf(stderr, "eshelby biaxial: the configuration differs from the one the run "
                            "started with (stored in %s); resume with the same -c and --set\n",
                    work);
            rc = 2;
            goto done_sim;
        }
        if (bs.done) {
            printf("%s: already complete at eps_yy = %.6g\n", c.output, strain_yy(&e));
            rc = 0;
            goto done_sim;
        }
        if (sim_derive(&s, err, sizeof err)) {
            fprintf(stderr, "eshelby biaxial: %s\n", err);
            rc = 2;
            goto done_sim;
        }
        if (sim_rebuild_from_history(&s)) {
            health_report(&s, "biaxial", "the checkpoint cannot be used; nothing was changed");
            rc = 1;
            goto done_sim;
        }
        out = h5out_reopen(work, n, BX_NOBS, BX_OBS, bs.rows, bs.frames, err, sizeof err);
        if (!out) {
            fprintf(stderr, "eshelby biaxial: %s\n", err);
            rc = 1;
            goto done_sim;
        }
        if (!c.quiet)
            fprintf(stderr, "eshelby biaxial: resuming %s at step %ld, eps_yy = %.6g\n", work,
                    s.step, strain_yy(&e));
    } else {
        if (!c.from) {
            fprintf(stderr, "eshelby biaxial: --from PACKING.h5 is needed (or --resume)\n%s",
                    BX_USAGE);
            rc = 2;
            goto done_cli;
        }
        const char *exts[] = {".h5", ".xdmf", ".ckpt"};
        if (work == staged) {
            if ((rc = cli_check_output(&c)) != 0)
                goto done_cli;
            char *staged_xdmf = cli_sibling(staged, ".xdmf");
            remove(staged); /* what an earlier staged run left */
            remove(staged_xdmf);
            remove(staged_ckpt);
            util_free(staged_xdmf);
        } else if ((rc = cli_claim_output(&c, exts, 3)) != 0) {
            goto done_cli;
        }
        strain_init(&e, cf->p.n);
        if ((rc = bx_start(&s, &e, &bs, &c)) != 0) {
            strain_destroy(&e);
            goto done_cli;
        }
        out = create_output(&c, work, &s, BX_NOBS, BX_OBS, BX_UNITS, err, sizeof err);
        if (!out) {
            fprintf(stderr, "eshelby biaxial: %s\n", err);
            rc = 1;
            goto done_sim;
        }
    }

    cli_catch_signals();
    cli_threads th;
    cli_threads_init(&th, &c);
    frame_buf fb;
    frame_buf_init(&fb, s.g.n);
    cli_progress prog;
    cli_progress_init(&prog, &c);
    const double target = cf->biaxial.target_strain, dsnap = cf->biaxial.snapshot_strain;
    const double dfine = cf->biaxial.snapshot_fine, fine_until = cf->biaxial.fine_until;
    double eps_yy = strain_yy(&e), syy = s.walls[WALL_TOP].force / sim_width(&s);
    if (h5out_rows(out) == 0) { /* the initial state */
        record_row(out, &s, &e, &eps_yy, &syy);
        write_frame(out, &s, &fb);
        bs.last_frame_step = s.step;
    }
    double last_ckpt = util_now(), t_rate = util_now();
    long steps_rate = s.step;
    long ckpt_step = c.resume ? s.step : -1; /* the state of the last checkpoint */
    int stopped = 0, failed = 0;
    while (eps_yy < target) {
        if ((failed = timestep_run(&s, cf->biaxial.record_every) != 0))
            break;
        cli_threads_poll(&th);
        strain_measure(&e, &s.g, cf->biaxial.ref_increment);
        record_row(out, &s, &e, &eps_yy, &syy);
        int snap = dsnap == 0.0 || eps_yy >= bs.next_snapshot * dsnap ||
                   (eps_yy < fine_until && eps_yy >= bs.next_fine * dfine);
        if (snap) {
            write_frame(out, &s, &fb);
            bs.last_frame_step = s.step;
            if (dsnap > 0.0)
                bs.next_snapshot = (long)floor(eps_yy / dsnap) + 1;
            bs.next_fine = (long)floor(eps_yy / dfine) + 1;
        }
        double now = util_now();
        char what[200];
        snprintf(what, sizeof what, "eps_yy %.4e sigma_yy/p0 %.4f | %.1f M p-steps/s", eps_yy, syy,
                 (s.step - steps_rate) * (double)s.g.n / fmax(1e-9, now - t_rate) * 1e-6);
        cli_progress_show(&prog, fmin(1.0, fmax(0.0, eps_yy / target)), what, 0);
        stopped = cli_stop_requested();
        double every = cf->biaxial.checkpoint_interval;
        if (stopped || (every > 0.0 ? now - last_ckpt >= every : snap)) {
            if ((failed = health_check(&s, &s.fault) != 0))
                break;
            h5out_flush(out);
            bs.rows = h5out_rows(out);
            bs.frames = h5out_frames(out);
            checkpoint_write(ckpt, &s, &e, &bs, sizeof bs, c.config_text);
            last_ckpt = util_now();
            ckpt_step = s.step;
        }
        if (stopped)
            break;
    }
    cli_progress_end(&prog);
    if (!failed && !stopped)
        failed = health_check(&s, &s.fault) != 0;
    if (failed) {
        h5out_flush(out);
        if (ckpt_step >= 0)
            snprintf(err, sizeof err, "the last checkpoint, %s (step %ld), holds a state that "
                     "passed the checks; %s holds %ld rows up to the failure",
                     ckpt, ckpt_step, work, h5out_rows(out));
        else
            snprintf(err, sizeof err, "no checkpoint was written yet (the packing %s is "
                     "untouched); %s holds %ld rows up to the failure", c.from, work,
                     h5out_rows(out));
        health_report(&s, "biaxial", err);
        rc = 1;
    } else if (!stopped) {
        if (bs.last_frame_step != s.step)
            write_frame(out, &s, &fb);
        bs.done = 1;
        h5out_flush(out);
        bs.rows = h5out_rows(out);
        bs.frames = h5out_frames(out);
        checkpoint_write(ckpt, &s, &e, &bs, sizeof bs, c.config_text);
        rc = 0;
        if (work == staged) { /* complete: over the earlier run */
            rc = h5out_close_as(out, c.output, err, sizeof err);
            out = NULL;
            if (rc == 0 && rename(ckpt, final_ckpt) != 0) {
                snprintf(err, sizeof err, "cannot rename %s to %s", ckpt, final_ckpt);
                rc = -1;
            }
            if (rc) {
                fprintf(stderr, "eshelby biaxial: %s\n", err);
                rc = 1;
            }
        }
        if (rc == 0)
            printf("%s: eps_yy = %.6g reached at step %ld (t = %.4f T0); %ld rows, %ld snapshots\n",
                   c.output, eps_yy, s.step, s.t, bs.rows, bs.frames);
    } else {
        fprintf(stderr, "eshelby biaxial: stopped by a signal at step %ld, eps_yy = %.6g; "
                        "checkpoint written, continue with --resume%s\n", s.step, eps_yy,
                work == staged ? " (the run is staged in RUN.partial.*; RUN.h5 stays as it was "
                                 "until it completes)" : "");
        rc = 128 + stopped;
    }
    frame_buf_free(&fb);
    h5out_close(out);
done_sim:
    strain_destroy(&e);
    sim_destroy(&s);
done_cli:
    util_free(ckpt);
    util_free(staged);
    util_free(staged_ckpt);
    util_free(final_ckpt);
    cli_free(&c);
    return rc;
}
