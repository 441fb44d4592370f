/* prepare_cmd.h: `eshelby prepare`, the command that makes a packing
 * (PHYSICS 5; the protocol itself is prepare.h). */
#ifndef ESH_PREPARE_CMD_H
#define ESH_PREPARE_CMD_H

/* Returns the process exit status: 0 done; 1 failed, or did not settle
 * within prepare.max_time (the packing is written all the same); 2 bad usage
 * or configuration, nothing written; 128 + signal after SIGINT or SIGTERM. */
int prepare_main(int argc, char **argv);

#endif
