/* host.c: the processor, from /proc/cpuinfo, /sys (Linux) and CPUID. */
#define _GNU_SOURCE /* sysconf's cache sizes */
#include "host.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#endif

#include "json.h"
#include "util.h"

static host_cpu cpu;
static char text[320];
static int ready;

/* The value after "key<spaces>: " on a /proc/cpuinfo line, or NULL. */
static const char *field(const char *line, const char *key)
{
    size_t n = strlen(key);
    if (strncmp(line, key, n))
        return NULL;
    const char *s = line + n;
    while (*s == ' ' || *s == '\t')
        s++;
    return *s == ':' ? s + 1 + (s[1] == ' ') : NULL;
}

static void read_cpuinfo(void)
{
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (!f)
        return;
    char line[512];
    const char *v;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\n")] = '\0';
        if (!strcmp(line, ""))
            break; /* the first processor's block is enough */
        if ((v = field(line, "model name")))
            snprintf(cpu.model_name, sizeof cpu.model_name, "%s", v);
        else if ((v = field(line, "cpu family")))
            cpu.family = atoi(v);
        else if ((v = field(line, "model")))
            cpu.model = atoi(v);
        else if ((v = field(line, "stepping")))
            cpu.stepping = atoi(v);
    }
    fclose(f);
}

/* Sizes of cpu0's level-1 data, level-2 and level-3 caches. */
static void read_caches(void)
{
    for (int k = 0; k < 8; k++) {
        char path[96], type[32] = "", size[32] = "";
        int level = 0;
        snprintf(path, sizeof path, "/sys/devices/system/cpu/cpu0/cache/index%d/level", k);
        FILE *f = fopen(path, "r");
        if (!f)
            break;
        if (fscanf(f, "%d", &level) != 1)
            level = 0;
        fclose(f);
        snprintf(path, sizeof path, "/sys/devices/system/cpu/cpu0/cache/index%d/type", k);
        if ((f = fopen(path, "r"))) {
            if (fscanf(f, "%31s", type) != 1)
                type[0] = '\0';
            fclose(f);
        }
        snprintf(path, sizeof path, "/sys/devices/system/cpu/cpu0/cache/index%d/size", k);
        if ((f = fopen(path, "r"))) {
            if (fscanf(f, "%31s", size) != 1)
                size[0] = '\0';
            fclose(f);
        }
        int kib = atoi(size) * (strchr(size, 'M') ? 1024 : 1);
        if (level == 1 && !strcmp(type, "Data"))
            cpu.l1d_kib = kib;
        else if (level == 2)
            cpu.l2_kib = kib;
        else if (level == 3)
            cpu.l3_kib = kib;
    }
    /* Some VMs have no cache folders in /sys: glibc reads CPUID instead (on
     * a VM, what the hypervisor reports, the host's L3 among it). */
    long l1 = sysconf(_SC_LEVEL1_DCACHE_SIZE), l2 = sysconf(_SC_LEVEL2_CACHE_SIZE),
         l3 = sysconf(_SC_LEVEL3_CACHE_SIZE);
    if (!cpu.l1d_kib && l1 > 0)
        cpu.l1d_kib = (int)(l1 / 1024);
    if (!cpu.l2_kib && l2 > 0)
        cpu.l2_kib = (int)(l2 / 1024);
    if (!cpu.l3_kib && l3 > 0)
        cpu.l3_kib = (int)(l3 / 1024);
}

/* The CPUID vendor string, and whether the processor has AMX tiles (leaf 7,
 * EDX bit 24). */
static int read_cpuid(void)
{
    int amx = 0;
#if defined(__x86_64__) || defined(__i386__)
    unsigned a, b, c, d;
    if (__get_cpuid(0, &a, &b, &c, &d)) {
        memcpy(cpu.vendor, &b, 4);
        memcpy(cpu.vendor + 4, &d, 4);
        memcpy(cpu.vendor + 8, &c, 4);
        cpu.vendor[12] = '\0';
        if (a >= 7 && __get_cpuid_count(7, 0, &a, &b, &c, &d))
            amx = (d >> 24) & 1;
    }
#endif
    return amx;
}

static int gather; /* host_gather() */

/* Whether the AVX-512 clones can run here: x86-64-v4's extensions. */
static int has_avx512(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512vl");
#else
    return 0;
#endif
}

const host_cpu *host_cpu_get(void)
{
#pragma omp critical(host_cpu)
    if (!ready) {
        strcpy(cpu.model_name, "unknown");
        cpu.family = cpu.model = cpu.stepping = -1;
        read_cpuinfo();
        read_caches();
        int amx = read_cpuid();
        const char *e = getenv("ESHELBY_GATHER");
        if (e && strcmp(e, "0") && strcmp(e, "1"))
            util_die("ESHELBY_GATHER=%s: the valid values are 0 (no AVX-512 gathers) and 1 "
                     "(gathers where AVX-512 exists); unset, the processor decides", e);
        gather = has_avx512() && (e ? *e == '1' : amx && !strcmp(cpu.vendor, "GenuineIntel"));
        cpu.cpus = (int)sysconf(_SC_NPROCESSORS_ONLN);
        snprintf(text, sizeof text,
                 "%s (family %d, model %d, stepping %d; L1d %d KiB, L2 %d KiB, L3 %d KiB; %d CPUs)",
                 cpu.model_name, cpu.family, cpu.model, cpu.stepping, cpu.l1d_kib, cpu.l2_kib,
                 cpu.l3_kib, cpu.cpus);
        ready = 1;
    }
    return &cpu;
}

const char *host_cpu_text(void)
{
    host_cpu_get();
    return text;
}

void host_cpu_json(FILE *f)
{
    const host_cpu *c = host_cpu_get();
    fputs("{\"model_name\": ", f);
    json_str(f, c->model_name);
    fputs(", \"vendor\": ", f);
    json_str(f, c->vendor);
    fprintf(f, ", \"family\": %d, \"model\": %d, \"stepping\": %d, \"l1d_kib\": %d, "
               "\"l2_kib\": %d, \"l3_kib\": %d, \"cpus\": %d}",
            c->family, c->model, c->stepping, c->l1d_kib, c->l2_kib, c->l3_kib, c->cpus);
}

int host_gather(void)
{
    host_cpu_get();
    return gather;
}
