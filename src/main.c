/* main.c: the eshelby command and its subcommands. */
#include <stdio.h>
#include <string.h>

#include "bench.h"

#ifndef ESH_VERSION
#define ESH_VERSION "unknown"
#endif

static void usage(FILE *f)
{
    fputs("usage: eshelby <command> [options]\n"
          "commands:\n"
          "  bench     time the step loop on a dense frictional packing (JSON line)\n"
          "  version   print the version\n"
          "Run 'eshelby <command> --help' for a command's options.\n",
          f);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "bench"))
        return bench_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "version") || !strcmp(cmd, "--version")) {
        printf("eshelby %s\n", ESH_VERSION);
        return 0;
    }
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        usage(stdout);
        return 0;
    }
    fprintf(stderr, "eshelby: unknown command '%s'\n", cmd);
    usage(stderr);
    return 2;
}
