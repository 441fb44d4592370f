/* opts.c: the table-driven command-line parser (opts.h). */
#include "opts.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

/* The entry named a, or NULL. */
static const opt *find(const opt *t, int nt, const char *a)
{
    for (int k = 0; k < nt; k++)
        if (!strcmp(a, t[k].name) || (t[k].alias && !strcmp(a, t[k].alias)))
            return &t[k];
    return NULL;
}

/* "a whole number in [64, 67108864]", "a number >= 0", "a number", ... */
static void describe(char *buf, size_t len, const opt *o)
{
    const int whole = o->kind == OPT_INT || o->kind == OPT_LONG;
    const char *what = whole ? "a whole number" : "a number";
    const char *f = whole ? "%.0f" : "%g";
    char lo[32], hi[32];
    snprintf(lo, sizeof lo, f, o->lo);
    snprintf(hi, sizeof hi, f, o->hi);
    if (isfinite(o->lo) && isfinite(o->hi))
        snprintf(buf, len, "%s in [%s, %s]", what, lo, hi);
    else if (isfinite(o->lo))
        snprintf(buf, len, "%s >= %s", what, lo);
    else if (isfinite(o->hi))
        snprintf(buf, len, "%s <= %s", what, hi);
    else
        snprintf(buf, len, "%s", what);
}

/* Stores value v of o; 0, or -1 when v is not a number in o's range. */
static int store(const opt *o, char *v)
{
    char *end;
    errno = 0;
    switch (o->kind) {
    case OPT_STRING:
        *(const char **)o->dst = v;
        return 0;
    case OPT_LIST: {
        opt_list *l = o->dst;
        l->v[l->n++] = v;
        return 0;
    }
    case OPT_INT:
    case OPT_LONG: {
        long x = strtol(v, &end, 10);
        if (end == v || *end || errno || !((double)x >= o->lo && (double)x <= o->hi) ||
            (o->kind == OPT_INT && (x < INT_MIN || x > INT_MAX)))
            return -1;
        if (o->kind == OPT_INT)
            *(int *)o->dst = (int)x;
        else
            *(long *)o->dst = x;
        return 0;
    }
    case OPT_REAL: {
        double x;
        if (util_parse_double(v, &x) || !(x >= o->lo && x <= o->hi))
            return -1;
        *(double *)o->dst = x;
        return 0;
    }
    case OPT_FLAG:
        break;
    }
    return -1;
}

int opts_parse(const opt *t, int nt, int argc, char **argv, char **pos, int maxpos, int *npos,
               const char *usage)
{
    const char *cmd = argv[0];
    for (int a = 1; a < argc; a++)
        if (!strcmp(argv[a], "-h") || !strcmp(argv[a], "--help")) {
            if (usage)
                fputs(usage, stdout);
            return OPTS_HELP;
        }
    for (int k = 0; k < nt; k++)
        if (t[k].kind == OPT_LIST) {
            opt_list *l = t[k].dst;
            if (!l->v)
                l->v = util_alloc((size_t)argc + 1, sizeof(char *));
        }
    int problems = 0, np = 0;
    for (int a = 1; a < argc; a++) {
        char *s = argv[a];
        if (s[0] != '-' || !s[1]) {
            if (np < maxpos) {
                pos[np++] = s;
            } else {
                fprintf(stderr, "eshelby %s: unexpected argument '%s'\n", cmd, s);
                problems++;
            }
            continue;
        }
        const opt *o = find(t, nt, s);
        if (!o) {
            fprintf(stderr, "eshelby %s: unknown option '%s'\n", cmd, s);
            problems++;
            continue;
        }
        if (o->seen)
            *o->seen = 1;
        if (o->kind == OPT_FLAG) {
            *(int *)o->dst = 1;
            continue;
        }
        char range[128] = "";
        const int number = o->kind == OPT_INT || o->kind == OPT_LONG || o->kind == OPT_REAL;
        if (number)
            describe(range, sizeof range, o);
        if (a + 1 >= argc) {
            fprintf(stderr, "eshelby %s: %s needs %s\n", cmd, s,
                    o->value ? o->value : number ? range : "a value");
            problems++;
            continue;
        }
        char *v = argv[++a];
        if (store(o, v)) {
            fprintf(stderr, "eshelby %s: %s needs %s, got '%s'\n", cmd, s, range, v);
            problems++;
        }
    }
    if (npos)
        *npos = np;
    if (problems && usage)
        fputs(usage, stderr);
    return problems ? 2 : 0;
}
