/* static.h: `eshelby static`, the static response to the active inclusion
 * (SPEC 10; stiffness.h, solve.h). */
#ifndef ESH_STATIC_H
#define ESH_STATIC_H

#include "config.h"
#include "solve.h"

/* eshelby static [-c FILE.ini] [--set ...] --from RUN.h5 (--strain EPS
 * [--quiet-time] | --frame K) -o RESPONSE.h5 [--force] [-q]: 0 done, 1 a
 * numerical failure (not positive definite, residual above 1e-8), 2 bad
 * usage or input; nothing is written unless 0. */
int static_main(int argc, char **argv);

/* static.unstable: a factorisation that stops at a grain is an error, or that
 * grain is removed and the solve repeated (at most static.max_removed). */
enum { STATIC_UNSTABLE_ERROR = 0, STATIC_UNSTABLE_REMOVE = 1 };

/* The relative residual |K u - f| / |f| above which static and moduli write
 * nothing (exit 1). */
#define STATIC_RESIDUAL_MAX 1e-8

/* The solver options of [static] (tol, max_iter, ordering). */
solve_opts static_solve_opts(const config *cf);

#endif
