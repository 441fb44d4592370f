/* test_opts: the command-line parser (opts.c).
 *   every kind stores its value (flag, string, int, long, real, repeated
 *   list; long names and aliases); positional arguments in order; --help
 *   anywhere wins; an unknown option, a missing value, a malformed or
 *   out-of-range number, an unexpected argument each give status 2 with a
 *   message that names the option (and the valid range), all of them
 *   reported at once. */
#define _POSIX_C_SOURCE 200809L /* fileno, mkstemp */

#include <stdlib.h>
#include <unistd.h>

#include "check.h"
#include "opts.h"

typedef struct {
    int flag, i, seen_i;
    long l;
    double x;
    const char *s;
    opt_list list;
} vals;

static char said[4096]; /* stderr of the last parse */

/* opts_parse of the argv given (argv[0] "test") against a table over v,
 * with room for two positional arguments; stderr goes to said. */
static int parse(vals *v, char **pos, int *npos, int argc, char **argv)
{
    *v = (vals){.i = -7, .l = -7, .x = -7.0};
    const opt t[] = {
        {"--flag", "-f", OPT_FLAG, &v->flag, OPT_ANY, NULL, NULL},
        {"--int", NULL, OPT_INT, &v->i, 64, 1 << 26, NULL, &v->seen_i},
        {"--long", NULL, OPT_LONG, &v->l, 0, INFINITY, "a count", NULL},
        {"--real", "-r", OPT_REAL, &v->x, 1e-3, 10, NULL, NULL},
        {"--str", "-s", OPT_STRING, &v->s, OPT_ANY, "a file", NULL},
        {"--set", NULL, OPT_LIST, &v->list, OPT_ANY, "section.key=value", NULL},
    };
    char path[] = "/tmp/test_opts.XXXXXX";
    int fd = mkstemp(path);
    fflush(stderr);
    int saved = dup(fileno(stderr));
    dup2(fd, fileno(stderr));
    int rc = opts_parse(t, sizeof t / sizeof t[0], argc, argv, pos, 2, npos, NULL);
    fflush(stderr);
    dup2(saved, fileno(stderr));
    close(saved);
    ssize_t n = pread(fd, said, sizeof said - 1, 0);
    said[n > 0 ? n : 0] = '\0';
    close(fd);
    unlink(path);
    return rc;
}

#define ARGV(...) (sizeof((char *[]){"test", __VA_ARGS__}) / sizeof(char *)), (char *[]){"test", __VA_ARGS__}

static void test_values(void)
{
    vals v;
    char *pos[2];
    int np = -1;
    int rc = parse(&v, pos, &np, ARGV("in.h5", "-f", "--int", "100", "--long", "123456789012",
                                      "-r", "0.25", "-s", "a", "--str", "b", "--set",
                                      "grains.n=5", "out", "--set", "contact.mu=0"));
    CHECK(rc == 0, "a valid line: status %d == 0: %s", rc, said);
    CHECK(v.flag == 1 && v.i == 100 && v.seen_i == 1 && v.l == 123456789012L && v.x == 0.25,
          "values: flag %d int %d (seen %d) long %ld real %g", v.flag, v.i, v.seen_i, v.l, v.x);
    CHECK(v.s && !strcmp(v.s, "b"), "a string option given twice keeps the last: %s", v.s);
    CHECK(v.list.n == 2 && !strcmp(v.list.v[0], "grains.n=5") && !strcmp(v.list.v[1], "contact.mu=0"),
          "--set twice: %d values, in order", v.list.n);
    CHECK(np == 2 && !strcmp(pos[0], "in.h5") && !strcmp(pos[1], "out"), "positionals: %d", np);
    util_free(v.list.v);
    rc = parse(&v, pos, &np, ARGV("-", "--int", "64", "--real", "10"));
    CHECK(rc == 0 && np == 1 && !strcmp(pos[0], "-") && v.i == 64 && v.x == 10.0 && v.seen_i,
          "bounds included, '-' is an argument: status %d", rc);
    util_free(v.list.v);
    printf("  values stored: ok\n");
}

static void test_help(void)
{
    vals v;
    int np;
    int rc = parse(&v, NULL, &np, ARGV("--bogus", "--int", "3", "--help"));
    CHECK(rc == OPTS_HELP, "--help after mistakes: status %d == OPTS_HELP", rc);
    CHECK(opts_status(rc) == 0, "--help: exit status %d == 0", opts_status(rc));
    util_free(v.list.v);
    rc = parse(&v, NULL, &np, ARGV("-h"));
    CHECK(rc == OPTS_HELP, "-h: status %d", rc);
    util_free(v.list.v);
}

/* Each bad line: status 2 and every fragment in the message. */
static void test_problems(void)
{
    struct {
        const char *what;
        int argc;
        char **argv;
        const char *frags[3];
    } cases[] = {
        {"unknown option", ARGV("--bogus"), {"unknown option", "--bogus"}},
        {"missing value", ARGV("--str"), {"--str", "needs a file"}},
        {"missing number", ARGV("--int"), {"--int", "needs a whole number in [64, 67108864]"}},
        {"malformed int", ARGV("--int", "1e3"), {"--int", "[64, 67108864]", "1e3"}},
        {"int below range", ARGV("--int", "10"), {"--int", "[64, 67108864]", "'10'"}},
        {"int above range", ARGV("--int", "67108865"), {"--int", "67108865"}},
        {"int past int", ARGV("--int", "99999999999"), {"--int"}},
        {"negative long", ARGV("--long", "-1"), {"--long", ">= 0", "'-1'"}},
        {"real out of range", ARGV("-r", "11"), {"-r", "a number in [0.001, 10]", "'11'"}},
        {"real malformed", ARGV("--real", "0.5x"), {"--real", "0.5x"}},
        {"real not finite", ARGV("--real", "inf"), {"--real", "inf"}},
        {"unexpected argument", ARGV("a", "b", "c"), {"unexpected argument", "'c'"}},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        vals v;
        char *pos[2];
        int np;
        int rc = parse(&v, pos, &np, cases[k].argc, cases[k].argv);
        int named = 1;
        for (int f = 0; f < 3 && cases[k].frags[f]; f++)
            named &= strstr(said, cases[k].frags[f]) != NULL;
        CHECK(rc == 2 && named && strstr(said, "eshelby test: "),
              "%s: status %d == 2, message names the option and range: %s", cases[k].what, rc, said);
        util_free(v.list.v);
    }
    /* All at once: three mistakes, three lines. */
    vals v;
    int np;
    int rc = parse(&v, NULL, &np, ARGV("--bogus", "--int", "1", "--real", "x"));
    int lines = 0;
    for (const char *c = said; *c; c++)
        lines += *c == '\n';
    CHECK(rc == 2 && lines == 3, "three mistakes: status %d, %d lines == 3: %s", rc, lines, said);
    util_free(v.list.v);
    printf("  problems reported: ok\n");
}

int main(void)
{
    test_values();
    test_help();
    test_problems();
    return check_exit("test_opts");
}
