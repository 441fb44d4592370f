/* config_cmd.c: `eshelby config` (config_cmd.h): prints the key table or the
 * defaults, or checks a file and overrides and prints the result. */
#include "config_cmd.h"

#include <stdio.h>

#include "config.h"
#include "opts.h"
#include "util.h"

static const char CONFIG_USAGE[] =
    "usage: eshelby config --defaults | --doc\n"
    "       eshelby config [-c FILE.ini] [--set section.key=value ...]\n"
    "--defaults prints every key at its default (INI), --doc the key table (Markdown).\n"
    "Otherwise the file and overrides are checked, every problem reported with file:line\n"
    "(exit status 2), and the effective configuration printed.\n";

int config_main(int argc, char **argv)
{
    int defaults = 0, doc = 0;
    opt_list files = {0}, sets = {0};
    const opt t[] = {
        {"--defaults", NULL, OPT_FLAG, &defaults, OPT_ANY, NULL, NULL},
        {"--doc", NULL, OPT_FLAG, &doc, OPT_ANY, NULL, NULL},
        {"--config", "-c", OPT_LIST, &files, OPT_ANY, "a file", NULL},
        {"--set", NULL, OPT_LIST, &sets, OPT_ANY, "section.key=value", NULL},
    };
    int rc = opts_parse(t, sizeof t / sizeof t[0], argc, argv, NULL, 0, NULL, CONFIG_USAGE);
    const char *bad = argc < 2 ? "say what to do"
                      : (defaults || doc) && argc > 2 ? "--defaults and --doc stand alone"
                      : files.n > 1 ? "one -c FILE at most"
                      : NULL;
    if (!rc && bad) {
        fprintf(stderr, "eshelby config: %s\n%s", bad, CONFIG_USAGE);
        rc = 2;
    }
    if (!rc) {
        config c = config_default();
        if (doc) {
            config_doc(stdout);
        } else if (defaults) {
            config_write(stdout, &c);
        } else if (config_load(&c, files.n ? files.v[0] : NULL, sets.n, sets.v, stderr)) {
            rc = 2;
        } else {
            config_write(stdout, &c);
        }
    }
    util_free(files.v);
    util_free(sets.v);
    return opts_status(rc);
}
