/* walls.h: the four frictionless walls of the biaxial cell (PHYSICS 3).
 *
 * Left (x = pos) and bottom (y = pos) walls push grains towards +x, +y; right
 * and top walls towards -x, -y. A grain overlapping a wall by delta feels the
 * normal force F = k delta + c d(delta)/dt, clamped at F >= 0. */
#ifndef ESH_WALLS_H
#define ESH_WALLS_H

enum { WALL_LEFT = 0, WALL_BOTTOM = 1, WALL_RIGHT = 2, WALL_TOP = 3, WALL_COUNT = 4 };

typedef struct {
    double pos;      /* position of the wall's plane [L0] */
    double vel;      /* velocity along its axis [L0/T0] */
    int mode;        /* WALL_FIXED, WALL_VELOCITY or WALL_PRESSURE (params.h) */
    double mass;     /* mass of a pressure-controlled wall [M0] */
    double pressure; /* external pressure on a pressure-controlled wall [p0] */
    double k;        /* contact stiffness [p0] */
    int grainlike;   /* 0: soft wall, damping c = 2 zeta sqrt(k m_i);
                        1: damped as a grain contact, c = gamma m_eff, m_eff = m_i M/(m_i + M)
                        (m_eff = m_i for a wall of infinite mass) */
    double zeta;     /* damping ratio of a soft wall */
    double gamma;    /* damping rate of a grain-like wall [1/T0] */
    double force;    /* total force of the grains on the wall, pushing it outward [p0 L0] */
    int contacts;    /* grains touching it */
} wall;

/* Axis (0: x, 1: y) and inward sign of each wall. */
static inline int walls_axis(int w) { return w == WALL_BOTTOM || w == WALL_TOP; }
static inline double walls_sign(int w) { return w == WALL_LEFT || w == WALL_BOTTOM ? 1.0 : -1.0; }

#endif
