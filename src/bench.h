/* bench.h: the `eshelby bench` subcommand (throughput of the step loop). */
#ifndef ESH_BENCH_H
#define ESH_BENCH_H

int bench_main(int argc, char **argv);

#endif
