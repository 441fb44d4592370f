/* run.h: eshelby run, the whole study from an experiment file. */
#ifndef ESH_RUN_H
#define ESH_RUN_H

/* Hands the command line to the campaign driver, scripts/campaign.py, run by
 * Debian's Python (it needs numpy, h5py and matplotlib); returns an exit
 * status only when that cannot start. */
int run_main(int argc, char **argv);

#endif
