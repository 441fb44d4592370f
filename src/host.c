/* host.c: the processor, from /proc/cpuinfo and /sys (Linux). */
#define _POSIX_C_SOURCE 200809L
#include "host.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "json.h"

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
}

const host_cpu *host_cpu_get(void)
{
#pragma omp critical(host_cpu)
    if (!ready) {
        strcpy(cpu.model_name, "unknown");
        cpu.family = cpu.model = cpu.stepping = -1;
        read_cpuinfo();
        read_caches();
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
    fprintf(f, ", \"family\": %d, \"model\": %d, \"stepping\": %d, \"l1d_kib\": %d, "
               "\"l2_kib\": %d, \"l3_kib\": %d, \"cpus\": %d}",
            c->family, c->model, c->stepping, c->l1d_kib, c->l2_kib, c->l3_kib, c->cpus);
}
