/* host.h: the processor a program runs on, recorded with every benchmark and
 * every result (the project's machines change processor from one session to
 * the next, and figures compare only within one kind). */
#ifndef ESH_HOST_H
#define ESH_HOST_H

#include <stdio.h>

typedef struct {
    char model_name[128];   /* /proc/cpuinfo "model name" ("unknown" if absent) */
    int family, model, stepping;  /* CPUID; -1 if absent */
    int l1d_kib, l2_kib, l3_kib;  /* cache sizes of cpu0 [KiB]; 0 if absent */
    int cpus;                     /* online processors */
} host_cpu;

/* This machine's processor, read once (thread-safe after the first call). */
const host_cpu *host_cpu_get(void);

/* One line: "MODEL (family F, model M, stepping S; L1d A KiB, L2 B KiB, L3 C
 * KiB; N CPUs)", for text attributes and logs. */
const char *host_cpu_text(void);

/* The same as a JSON object, {"model_name": ..., "family": ..., ...}. */
void host_cpu_json(FILE *f);

#endif
