/* main.c: the eshelby command and its subcommands. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analyze_cmd.h"
#include "bench.h"
#include "biaxial.h"
#include "config.h"
#include "export.h"
#include "inclusion.h"
#include "moduli.h"
#include "run.h"
#include "static.h"
#include "theory.h"
#include "version.h"

static const char CONFIG_USAGE[] =
    "usage: eshelby config --defaults | --doc\n"
    "       eshelby config [-c FILE.ini] [--set section.key=value ...]\n"
    "--defaults prints every key at its default (INI), --doc the key table (Markdown).\n"
    "Otherwise the file and overrides are checked, every problem reported with file:line\n"
    "(exit status 2), and the effective configuration printed.\n";

static int config_main(int argc, char **argv)
{
    if (argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
        fputs(CONFIG_USAGE, stdout);
        return 0;
    }
    if (argc == 2 && !strcmp(argv[1], "--doc")) {
        config_doc(stdout);
        return 0;
    }
    if (argc == 2 && !strcmp(argv[1], "--defaults")) {
        config c = config_default();
        config_write(stdout, &c);
        return 0;
    }
    const char *path = NULL;
    char **sets = malloc(sizeof *sets * (size_t)argc);
    int nset = 0, bad = argc < 2 || !sets;
    for (int i = 1; i < argc && !bad; i++) {
        if (!strcmp(argv[i], "-c") && i + 1 < argc && !path)
            path = argv[++i];
        else if (!strcmp(argv[i], "--set") && i + 1 < argc)
            sets[nset++] = argv[++i];
        else
            bad = 1;
    }
    if (bad) {
        free(sets);
        fputs(CONFIG_USAGE, stderr);
        return 2;
    }
    config c = config_default();
    int problems = config_load(&c, path, nset, sets, stderr);
    free(sets);
    if (problems)
        return 2;
    config_write(stdout, &c);
    return 0;
}

static void usage(FILE *f)
{
    fputs("usage: eshelby <command> [options]\n"
          "commands:\n"
          "  prepare   a packing at pressure p0 from a random gas (HDF5)\n"
          "  biaxial   load a packing biaxially, with snapshots and checkpoints (HDF5)\n"
          "  inclusion twin runs with and without an active inclusion; per-grain response\n"
          "  static    the static (linear) response to the inclusion, from the stiffness matrix\n"
          "  moduli    the anisotropic moduli of a state and the band angle they predict (JSON)\n"
          "  analyze   band angles, harmonics and radial collapse of a response (JSON)\n"
          "  theory    the 2-D Eshelby far field: theta_E, f(theta), anisotropic harmonics\n"
          "  export    a snapshot for OVITO, ASE or ParaView (extended XYZ, LAMMPS dump, XDMF\n"
          "            with the contact network)\n"
          "  run       a whole study from an experiment file: every stage, figures, report\n"
          "  config    check a configuration, or print the defaults (INI) or key table\n"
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
    if (!strcmp(cmd, "static"))
        return static_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "moduli"))
        return moduli_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "analyze"))
        return analyze_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "theory"))
        return theory_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "export"))
        return export_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "config"))
        return config_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "run"))
        return run_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "bench"))
        return bench_main(argc - 1, argv + 1);
    if (!strcmp(cmd, "version") || !strcmp(cmd, "--version")) {
        printf("eshelby %s (git %s)\nbuild: %s\n", esh_version, esh_git, esh_flags);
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
