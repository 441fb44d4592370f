/* run.c: eshelby run. The stages are this program's own commands; ordering
 * them, skipping finished ones, the figures and the report are the work of
 * scripts/campaign.py, which this execs with the path of this executable. */
#define _POSIX_C_SOURCE 200809L
#include "run.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef ESH_SCRIPTS_DIR
#define ESH_SCRIPTS_DIR "scripts"
#endif
#ifndef ESH_DATA_DIR
#define ESH_DATA_DIR "data"
#endif
#ifndef ESH_PYTHON
#define ESH_PYTHON "/usr/bin/python3"
#endif

static const char *env_or(const char *name, const char *fallback)
{
    const char *v = getenv(name);
    return v && *v ? v : fallback;
}

/* The folder of NAME (scripts or data): $ENV where set; else PREFIX/share/
 * eshelby/NAME when this executable is PREFIX/bin/eshelby and that folder
 * holds PROBE (an installed copy, cmake --install); else the source tree's. */
static const char *find_dir(const char *env, const char *self, const char *name,
                            const char *probe, const char *source, char *buf, size_t len)
{
    const char *v = getenv(env);
    if (v && *v)
        return v;
    const char *slash = strrchr(self, '/');
    if (slash) {
        char file[PATH_MAX + 64];
        snprintf(buf, len, "%.*s/../share/eshelby/%s", (int)(slash - self), self, name);
        snprintf(file, sizeof file, "%s/%s", buf, probe);
        if (!access(file, R_OK))
            return buf;
    }
    return source;
}

int run_main(int argc, char **argv)
{
    char self[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    if (len <= 0) {
        perror("eshelby run: /proc/self/exe");
        return 1;
    }
    self[len] = '\0';
    const char *python = env_or("ESHELBY_PYTHON", ESH_PYTHON);
    char scripts[PATH_MAX], data[PATH_MAX], script[PATH_MAX + 16];
    snprintf(script, sizeof script, "%s/campaign.py",
             find_dir("ESHELBY_SCRIPTS", self, "scripts", "campaign.py", ESH_SCRIPTS_DIR, scripts,
                      sizeof scripts));
    if (access(script, R_OK)) {
        fprintf(stderr, "eshelby run: cannot read %s (set ESHELBY_SCRIPTS to the scripts folder)\n",
                script);
        return 1;
    }
    char **args = malloc(sizeof *args * (size_t)(argc + 8));
    if (!args)
        return 1;
    int k = 0;
    args[k++] = (char *)python;
    args[k++] = script;
    args[k++] = "--eshelby";
    args[k++] = self;
    args[k++] = "--data";
    args[k++] = (char *)find_dir("ESHELBY_DATA", self, "data", "experiments/quick.ini",
                                 ESH_DATA_DIR, data, sizeof data);
    for (int i = 1; i < argc; i++)
        args[k++] = argv[i];
    args[k] = NULL;
    execv(python, args);
    fprintf(stderr, "eshelby run: cannot start %s: ", python);
    perror(NULL);
    free(args);
    return 1;
}
