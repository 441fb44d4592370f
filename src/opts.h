/* opts.h: the one command-line parser, driven by a table per command.
 *
 * Each subcommand lists its options as a table of opt entries; opts_parse
 * walks argv once, stores every value where its entry says, and collects
 * every problem (an unknown option, a missing value, a malformed or
 * out-of-range number) before it stops, each reported with the option's name
 * and, for numbers, the valid range. -h and --help are every command's.
 * The usage texts stay the commands' own, hand-written strings. */
#ifndef ESH_OPTS_H
#define ESH_OPTS_H

#include <math.h>

typedef enum {
    OPT_FLAG,   /* no value; dst is an int set to 1 */
    OPT_STRING, /* dst is a const char *, the last value given */
    OPT_INT,    /* dst is an int, a whole number in [lo, hi] */
    OPT_LONG,   /* dst is a long, a whole number in [lo, hi] */
    OPT_REAL,   /* dst is a double, a finite number in [lo, hi] */
    OPT_LIST    /* dst is an opt_list: every value, in order (--set) */
} opt_kind;

/* The values of a repeated option; opts_parse allocates v (room for every
 * argument), the caller frees it with util_free. */
typedef struct {
    char **v;
    int n;
} opt_list;

typedef struct {
    const char *name;  /* "--from" */
    const char *alias; /* another spelling ("-o"), or NULL */
    opt_kind kind;
    void *dst;         /* see opt_kind */
    double lo, hi;     /* numbers: the valid range, bounds included (OPT_ANY: any) */
    const char *value; /* what the value is, for messages ("a file", "section.key=value") */
    int *seen;         /* set to 1 when the option is given (even with a bad value), or NULL */
} opt;

/* Range of a number with no bounds. */
#define OPT_ANY -INFINITY, INFINITY

/* opts_parse's result besides 0 (go on) and 2 (bad usage). */
enum { OPTS_HELP = -1 };

/* Parses argv[1..argc-1] (argv[0] is the command's name, as in "eshelby CMD:
 * ..." messages) against the table t[0..nt-1]. Arguments that are not options
 * (not starting with '-', or "-" alone) go to pos[0..maxpos-1], their count in
 * *npos; with maxpos 0 (pos may be NULL) each is a problem. Returns 0 to go on;
 * OPTS_HELP after printing `usage` on stdout for -h or --help (anywhere); 2
 * after printing every problem, then `usage` (when not NULL), on stderr. */
int opts_parse(const opt *t, int nt, int argc, char **argv, char **pos, int maxpos, int *npos,
               const char *usage);

/* The exit status of a command whose options gave `rc` (not 0): 0 after
 * --help, else rc. */
static inline int opts_status(int rc) { return rc == OPTS_HELP ? 0 : rc; }

#endif
