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
    char script[PATH_MAX];
    snprintf(script, sizeof script, "%s/campaign.py", env_or("ESHELBY_SCRIPTS", ESH_SCRIPTS_DIR));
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
    args[k++] = (char *)env_or("ESHELBY_DATA", ESH_DATA_DIR);
    for (int i = 1; i < argc; i++)
        args[k++] = argv[i];
    args[k] = NULL;
    execv(python, args);
    fprintf(stderr, "eshelby run: cannot start %s: ", python);
    perror(NULL);
    free(args);
    return 1;
}
