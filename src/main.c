/* main.c: the eshelby command and its subcommands. */
#include <stdio.h>
#include <string.h>

#include "analyze.h"
#include "bench.h"
#include "biaxial.h"
#include "config.h"
#include "inclusion.h"

#ifndef ESH_VERSION
#define ESH_VERSION "unknown"
#endif

static void usage(FILE *f)
{
    fputs("usage: eshelby <command> [options]\n"
          "commands:\n"
          "  prepare   a packing at pressure p0 from a random gas (HDF5)\n"
          "  biaxial   load a packing biaxially, with snapshots and checkpoints (HDF5)\n"
          "  inclusion twin runs with and without an active inclusion; per-grain response\n"
          "  analyze   band angles, harmonics and radial collapse of a response (JSON)\n"
          "  theory    the 2-D Eshelby far field: theta_E, f(theta), anisotropic harmonics\n"
          "  config    print the configuration: --defaults (INI) or --doc (Markdown)\n"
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
    if (!strcmp(cmd, "prepare"))
        return biaxial_prepare_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "biaxial"))
        return biaxial_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "inclusion"))
        return inclusion_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "analyze"))
        return analyze_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "theory"))
        return analyze_theory_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "config")) {
        if (argc == 3 && !strcmp(argv[2], "--doc")) {
            config_doc(stdout);
            return 0;
        }
        if (argc == 3 && !strcmp(argv[2], "--defaults")) {
            config c = config_default();
            config_write(stdout, &c);
            return 0;
        }
        fputs("usage: eshelby config --defaults | --doc\n", stderr);
        return 2;
    }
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
