#include "params.h"

#include <math.h>

params params_default(void)
{
    params p = {
        .n = 65536,
        .seed = 1,
        .r_ratio = 1.5,
        .kn = 2000.0,
        .kt_ratio = 0.5,
        .e_n = 0.9,
        .gt_ratio = 0.5,
        .mu = 0.6,
        .c_roll = 0.1,
        .gravity = 1e-3,
        .wall_zeta = 1.0,
        .wall_mass = 0.01,
        .pressure = 1.0,
        .top_speed = 0.0,
        .top_mode = WALL_VELOCITY,
        .c_dt = 1.0 / 50.0,
        .skin = 0.3,
        .reorder = 1,
        .check_every = 100,
        .max_overlap = 0.5,
        .max_ke = 1.0,
        .damp_global = 0.0,
    };
    return p;
}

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
