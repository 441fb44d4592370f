/* diag.h: global observables, each summed reproducibly (rsum.h). */
#ifndef ESH_DIAG_H
#define ESH_DIAG_H

#include "sim.h"

typedef struct {
    double ke_trans;      /* translational kinetic energy of the grains [M0 L0^2/T0^2] */
    double ke_rot;        /* rotational kinetic energy [M0 L0^2/T0^2] */
    double pe_contacts;   /* elastic energy of grain-grain normal, tangential and rolling springs */
    double pe_walls;      /* elastic energy of grain-wall springs */
    double ke_walls;      /* kinetic energy of pressure-controlled walls */
    int contacts;         /* touching grain-grain pairs */
    int sliding;          /* of which at the Coulomb limit, |F_t| >= mu F_n (1 - 1e-9) */
    int rolling;          /* of which at the rolling limit, |M_r| >= mu_r r_eff F_n (1 - 1e-9);
                             0 without rolling friction */
    int wall_contacts;    /* grain-wall contacts */
    double coordination;  /* 2 contacts / N (rattlers included) */
    double max_overlap;   /* largest grain-grain overlap / mean radius */
    double pressure;      /* mean grain-grain Love pressure, sum F.b / (2 W H) [p0] */
} diag;

/* Measures the current state; forces must be current (sim_start or a step). */
diag diag_measure(const sim *s);

/* Packing fraction: grain area (1) over the area between the walls. */
double diag_packing_fraction(const sim *s);

#endif
