/* biaxial.h: the commands that run the experiment: `eshelby prepare` and
 * `eshelby biaxial` (SPEC 5). */
#ifndef ESH_BIAXIAL_H
#define ESH_BIAXIAL_H

/* Each returns the process exit status: 0 done; 1 failed (or, for prepare,
 * did not settle within prepare.max_time); 2 bad usage or configuration,
 * nothing written; 128 + signal after SIGINT or SIGTERM, checkpoint written. */
int biaxial_prepare_main(int argc, char **argv);
int biaxial_main(int argc, char **argv);

#endif
