/* config_cmd.h: `eshelby config`, the configuration checked or printed. */
#ifndef ESH_CONFIG_CMD_H
#define ESH_CONFIG_CMD_H

/* Returns the process exit status: 0 done, 2 bad usage or configuration. */
int config_main(int argc, char **argv);

#endif
