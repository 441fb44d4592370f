#include "params.h"

#include <math.h>

#include "config.h"

/* The values live once, in config.c's key table. */
params params_default(void) { return config_default().p; }

double params_gamma_from_restitution(double e, double k, double m_eff)
{
    /* delta'' + gamma delta' + (k/m) delta = 0 has e = exp(-pi zeta / sqrt(1 - zeta^2))
     * with zeta = gamma / (2 omega0); invert for zeta. */
    if (e >= 1.0)
        return 0.0;
    double beta = -log(e) / ESH_PI;
    double zeta = beta / sqrt(1.0 + beta * beta);
    return 2.0 * zeta * sqrt(k / m_eff);
}
