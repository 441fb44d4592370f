#define _POSIX_C_SOURCE 200809L
#include "checkpoint.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "util.h"

/* Format: MAGIC, n, step, t, the four wall structs, grain arrays and ids,
 * springs (h_start[n + 1] by owner id, then partner ids, both tangential
 * components and the rolling spring),
 * strain, extra block, configuration text, END. Native byte order: a
 * checkpoint continues a run on the machine (type) that wrote it. The grain
 * arrays are written in id order (ids 0..n-1), as the strain's already are,
 * so that a checkpoint is the same file whatever the storage order of the run
 * that wrote it (which depends on its thread count, cells_group_shares); a
 * file in any order reads back, since the ids come with it. */
static const char MAGIC[8] = "ESHCKP2";
static const char MAGIC_OLD[8] = "ESHCKP1"; /* before the rolling spring */
static const char END[8] = "ESHEND1";

typedef struct {
    FILE *f;
    int ok;
} io;

static void put(io *o, const void *p, size_t sz, size_t n)
{
    if (o->ok && n && fwrite(p, sz, n, o->f) != n)
        o->ok = 0;
}

/* Writes the n values a[k] of grains k in the order of their ids id[k],
 * through buf (n doubles). */
static void put_by_id(io *o, const double *a, const int *id, int n, double *buf)
{
    for (int k = 0; k < n; k++)
        buf[id[k]] = a[k];
    put(o, buf, sizeof(double), (size_t)n);
}

static void get(io *o, void *p, size_t sz, size_t n)
{
    if (o->ok && n && fread(p, sz, n, o->f) != n)
        o->ok = 0;
}

void checkpoint_write(const char *path, sim *s, const strain *e, const void *extra,
                      size_t extra_len, const char *config_text)
{
    grains *g = &s->g;
    const int n = g->n;
    neigh_save_history(&s->nl, g); /* springs by ids; the next rebuild saves again */
    char *tmp = util_tmp_path(path);
    io o = {fopen(tmp, "wb"), 1};
    if (!o.f)
        util_die("cannot write checkpoint '%s': %s", tmp, strerror(errno));
    put(&o, MAGIC, 1, 8);
    put(&o, &n, sizeof n, 1);
    put(&o, &s->step, sizeof s->step, 1);
    put(&o, &s->t, sizeof s->t, 1);
    put(&o, s->walls, sizeof(wall), WALL_COUNT);
    const double *arr[] = {g->x, g->y, g->vx, g->vy, g->w, g->fx, g->fy, g->tq, g->r};
    double *by_id = util_alloc((size_t)n, sizeof(double));
    for (size_t a = 0; a < sizeof arr / sizeof arr[0]; a++)
        put_by_id(&o, arr[a], g->id, n, by_id);
    util_free(by_id);
    int *ids = util_alloc((size_t)n, sizeof(int));
    for (int k = 0; k < n; k++)
        ids[k] = k;
    put(&o, ids, sizeof(int), (size_t)n);
    util_free(ids);
    const neigh *nl = &s->nl;
    int nh = nl->h_start[n];
    put(&o, nl->h_start, sizeof(int), (size_t)n + 1);
    put(&o, nl->h_partner, sizeof(int), (size_t)nh);
    put(&o, nl->h_xix, sizeof(double), (size_t)nh);
    put(&o, nl->h_xiy, sizeof(double), (size_t)nh);
    put(&o, nl->h_rol, sizeof(double), (size_t)nh);
    put(&o, e->xr, sizeof(double), (size_t)n); /* by id already (strain.h) */
    put(&o, e->yr, sizeof(double), (size_t)n);
    double es[4] = {e->sum_xx, e->sum_yy, e->inc_xx, e->inc_yy};
    put(&o, es, sizeof(double), 4);
    put(&o, &e->renewals, sizeof e->renewals, 1);
    uint64_t len = extra_len;
    put(&o, &len, sizeof len, 1);
    put(&o, extra, 1, extra_len);
    len = strlen(config_text);
    put(&o, &len, sizeof len, 1);
    put(&o, config_text, 1, (size_t)len);
    put(&o, END, 1, 8);
    if (o.ok && fflush(o.f) != 0)
        o.ok = 0;
    if (o.ok && fsync(fileno(o.f)) != 0)
        o.ok = 0;
    if (fclose(o.f) != 0)
        o.ok = 0;
    if (!o.ok || rename(tmp, path) != 0)
        util_die("cannot write checkpoint '%s': %s", path, strerror(errno));
    util_free(tmp);
}

static int open_checked(const char *path, io *o, int *n, char *err, int errlen)
{
    o->f = fopen(path, "rb");
    o->ok = 1;
    if (!o->f) {
        snprintf(err, (size_t)errlen, "cannot read checkpoint '%s': %s", path, strerror(errno));
        return -1;
    }
    char magic[8];
    get(o, magic, 1, 8);
    get(o, n, sizeof *n, 1);
    if (o->ok && !memcmp(magic, MAGIC_OLD, 8)) {
        snprintf(err, (size_t)errlen, "checkpoint '%s' was written by an older build (without "
                 "rolling springs); rerun the stage from its start", path);
        fclose(o->f);
        return -1;
    }
    if (!o->ok || memcmp(magic, MAGIC, 8) || *n < 2) {
        snprintf(err, (size_t)errlen, "'%s' is not an eshelby checkpoint", path);
        fclose(o->f);
        return -1;
    }
    return 0;
}

int checkpoint_peek_n(const char *path, char *err, int errlen)
{
    io o;
    int n;
    if (open_checked(path, &o, &n, err, errlen))
        return -1;
    fclose(o.f);
    return n;
}

int checkpoint_read(const char *path, sim *s, strain *e, void *extra, size_t extra_len,
                    char **config_text, char *err, int errlen)
{
    grains *g = &s->g;
    io o;
    int n;
    *config_text = NULL;
    if (open_checked(path, &o, &n, err, errlen))
        return -1;
    if (n != g->n) {
        snprintf(err, (size_t)errlen, "checkpoint '%s' has %d grains, not %d", path, n, g->n);
        fclose(o.f);
        return -1;
    }
    get(&o, &s->step, sizeof s->step, 1);
    get(&o, &s->t, sizeof s->t, 1);
    get(&o, s->walls, sizeof(wall), WALL_COUNT);
    double *arr[] = {g->x, g->y, g->vx, g->vy, g->w, g->fx, g->fy, g->tq, g->r};
    for (size_t a = 0; a < sizeof arr / sizeof arr[0]; a++)
        get(&o, arr[a], sizeof(double), (size_t)n);
    get(&o, g->id, sizeof(int), (size_t)n);
    neigh *nl = &s->nl;
    get(&o, nl->h_start, sizeof(int), (size_t)n + 1);
    int nh = o.ok ? nl->h_start[n] : 0;
    if (nh < 0 || nh > 64 * n)
        o.ok = 0;
    if (o.ok)
        neigh_reserve_history(nl, nh);
    get(&o, nl->h_partner, sizeof(int), (size_t)nh);
    get(&o, nl->h_xix, sizeof(double), (size_t)nh);
    get(&o, nl->h_xiy, sizeof(double), (size_t)nh);
    get(&o, nl->h_rol, sizeof(double), (size_t)nh);
    get(&o, e->xr, sizeof(double), (size_t)n);
    get(&o, e->yr, sizeof(double), (size_t)n);
    double es[4];
    get(&o, es, sizeof(double), 4);
    get(&o, &e->renewals, sizeof e->renewals, 1);
    e->sum_xx = es[0];
    e->sum_yy = es[1];
    e->inc_xx = es[2];
    e->inc_yy = es[3];
    uint64_t len = 0;
    get(&o, &len, sizeof len, 1);
    if (len != extra_len)
        o.ok = 0;
    get(&o, extra, 1, extra_len);
    len = 0;
    get(&o, &len, sizeof len, 1);
    if (len > (1u << 24))
        o.ok = 0;
    char *text = NULL;
    if (o.ok) {
        text = util_alloc((size_t)len + 1, 1);
        get(&o, text, 1, (size_t)len);
        text[len] = 0;
    }
    char end[8] = {0};
    get(&o, end, 1, 8);
    fclose(o.f);
    if (!o.ok || memcmp(end, END, 8)) {
        util_free(text);
        snprintf(err, (size_t)errlen, "checkpoint '%s' is truncated or damaged", path);
        return -1;
    }
    /* Ids must be a permutation. */
    char *seen = util_alloc((size_t)n, 1);
    memset(seen, 0, (size_t)n);
    int okp = 1;
    for (int i = 0; i < n && okp; i++) {
        int id = g->id[i];
        okp = id >= 0 && id < n && !seen[id];
        if (okp)
            seen[id] = 1;
    }
    util_free(seen);
    if (!okp) {
        util_free(text);
        snprintf(err, (size_t)errlen, "checkpoint '%s' is damaged (ids)", path);
        return -1;
    }
    grains_set_mass(g);
    *config_text = text;
    return 0;
}
