/* analyze_read.c: reading a response file for the analysis, and pooling
 * several (analyze_read.h). */
#include "analyze_read.h"

#include <math.h>
#include <stdio.h>

#include "util.h"

int analyze_read(const char *path, analyze_response *r, char *err, int errlen)
{
    const unsigned wanted = 1u << RESPONSE_X | 1u << RESPONSE_Y | 1u << RESPONSE_RADIUS |
                            1u << RESPONSE_DSTRESS | 1u << RESPONSE_INSIDE;
    return response_read(path, wanted, r, err, errlen);
}

int analyze_response_pool(analyze_response *a, int na, const analyze_response *b, char *err,
                          int errlen)
{
    if (!(a->alpha != 0.0 && b->alpha != 0.0 && a->R > 0.0 && b->R > 0.0)) {
        snprintf(err, (size_t)errlen, "pooling needs alpha* != 0 and R > 0 in every file");
        return -1;
    }
    double k = (b->R * b->R) / (a->R * a->R) * (a->alpha / b->alpha);
    int n = a->n + b->n;
    a->x = util_realloc(a->x, (size_t)a->n, (size_t)n, sizeof(double));
    a->y = util_realloc(a->y, (size_t)a->n, (size_t)n, sizeof(double));
    a->radius = util_realloc(a->radius, (size_t)a->n, (size_t)n, sizeof(double));
    a->dstress = util_realloc(a->dstress, 3 * (size_t)a->n, 3 * (size_t)n, sizeof(double));
    a->inside = util_realloc(a->inside, (size_t)a->n, (size_t)n, 1);
    for (int i = 0; i < b->n; i++) {
        int j = a->n + i;
        a->x[j] = b->x[i];
        a->y[j] = b->y[i];
        a->radius[j] = b->radius[i];
        for (int c = 0; c < 3; c++)
            a->dstress[3 * j + c] = k * b->dstress[3 * i + c];
        a->inside[j] = b->inside ? b->inside[i] : 0;
    }
    a->n = n;
    /* D and n_C per file, averaged, in a's units (D scales with R^2 alpha*). */
    double kd = (a->R * a->R * a->alpha) / (b->R * b->R * b->alpha);
    for (int c = 0; c < 4; c++)
        a->D[c] = (a->D[c] * na + b->D[c] * kd) / (na + 1);
    a->n_c = (int)lround(((double)a->n_c * na + b->n_c) / (na + 1));
    return 0;
}

void analyze_response_free(analyze_response *r)
{
    response_free(r);
}
