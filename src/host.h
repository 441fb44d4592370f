/* host.h: the processor a program runs on, recorded with every benchmark and
 * every result (the project's machines change processor from one session to
 * the next, and figures compare only within one kind). */
#ifndef ESH_HOST_H
#define ESH_HOST_H

#include <stdio.h>

typedef struct {
    char model_name[128];   /* /proc/cpuinfo "model name" ("unknown" if absent) */
    char vendor[16];        /* CPUID vendor, "GenuineIntel", "AuthenticAMD" ("" if absent) */
    int family, model, stepping;  /* CPUID; -1 if absent */
    int l1d_kib, l2_kib, l3_kib;  /* cache sizes of cpu0 [KiB] (/sys, else the C library's
                                     CPUID reading); 0 if absent */
    int cpus;                     /* online processors */
} host_cpu;

/* This machine's processor, read once (thread-safe after the first call). */
const host_cpu *host_cpu_get(void);

/* One line: "MODEL (family F, model M, stepping S; L1d A KiB, L2 B KiB, L3 C
 * KiB; N CPUs)", for text attributes and logs. */
const char *host_cpu_text(void);

/* The same as a JSON object, {"model_name": ..., "vendor": ..., "family": ..., ...}. */
void host_cpu_json(FILE *f);

/* Whether the contact kernels should use the AVX-512 gather instruction
 * (forces.c): 1 on an Intel processor with AMX (Sapphire Rapids and later),
 * where it was faster, 0 elsewhere (on the Skylake-SP and AMD EPYC hosts the
 * compiler's loads and inserts were faster) and where AVX-512 is missing.
 * The environment variable ESHELBY_GATHER=0 or 1 overrides the choice (for
 * benchmarks; 1 is ignored without AVX-512). Both ways give the same bits.
 * Exits with a message on any other value. */
int host_gather(void);

#endif
