/* analyze_cmd.h: the `eshelby analyze` subcommand: one response file or
 * several pooled (analyze_read.h), their analysis (analyze.h), the JSON
 * summary (analyze_json.h) and a short one printed. */
#ifndef ESH_ANALYZE_CMD_H
#define ESH_ANALYZE_CMD_H

/* eshelby analyze RESPONSE.h5 [MORE.h5 ...] [-o SUMMARY.json] [--force]
 * [options]: 0, 1 when the band fit failed (the JSON is written), 2 on bad
 * usage or input. */
int analyze_main(int argc, char **argv);

#endif
