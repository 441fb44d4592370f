/* extload.h: the ramp that brings in the grains' external forces g.ex, g.ey
 * (inclusion.c puts the inclusion's +-F* there, PHYSICS 6). */
#ifndef ESH_EXTLOAD_H
#define ESH_EXTLOAD_H

#include <math.h>

#include "params.h"

typedef struct {
    double t0;   /* time the external forces start to ramp up [T0]; default 0 */
    double ramp; /* ramp duration [T0]; default 0 (full load from t0 on) */
} extload;

/* Scale of the external forces at time t: 0 before t0, then the ramp
 * (1 - cos(pi (t - t0) / ramp)) / 2, then 1 (PHYSICS 6). */
static inline double extload_scale(const extload *e, double t)
{
    double u = t - e->t0;
    if (u <= 0.0)
        return 0.0;
    if (u >= e->ramp)
        return 1.0;
    return 0.5 * (1.0 - cos(ESH_PI * u / e->ramp));
}

#endif
