/* health.h: checks of a running simulation, cheap enough to leave on.
 *
 * timestep_run checks the state every proto.check_every steps, and sim_rebuild
 * reports grains it cannot bin; a failed check stops the run with a
 * health_fault naming the step, the time, the grains or walls involved and
 * the setting that is the likely cause. Each decision rests on exact
 * comparisons and fixed-order sums, so that it does not depend on the number
 * of threads. */
#ifndef ESH_HEALTH_H
#define ESH_HEALTH_H

typedef struct sim sim;

enum {
    HEALTH_OK = 0,
    HEALTH_NONFINITE,     /* a grain's or a wall's position or velocity is not finite */
    HEALTH_WALLS_CROSSED, /* a wall has passed the one facing it */
    HEALTH_OVERLAP,       /* a pair overlaps by more than p.max_overlap of the smaller radius */
    HEALTH_WALL_AWAY,     /* a pressure wall has left the grains by more than half the box */
    HEALTH_KINETIC,       /* kinetic energy per grain above p.max_ke p0 <a> */
    HEALTH_SPREAD         /* the grains span a larger grid than cells.h allows */
};

typedef struct {
    int kind;      /* HEALTH_* */
    long step;     /* step of the check */
    double t;      /* time of the check [T0] */
    int id[2];     /* grain ids involved, or -1 */
    int wall[2];   /* walls involved (walls.h), or -1 */
    double value;  /* the quantity that failed (overlap ratio, gap, energy, ...) */
    double bound;  /* the bound it passed */
    double extent[4]; /* HEALTH_SPREAD: the grains' xlo, xhi, ylo, yhi [L0] */
} health_fault;

/* Checks the state of s; returns HEALTH_OK, or fills f and returns its kind. */
int health_check(const sim *s, health_fault *f);

/* One sentence on the fault and one on its likely cause, into buf. */
void health_describe(const sim *s, const health_fault *f, char *buf, int len);

/* Prints s->fault to stderr for command `cmd`, with the step and time, then
 * `kept`: what the user still has (the last checkpoint, the untouched input). */
void health_report(const sim *s, const char *cmd, const char *kept);

#endif
