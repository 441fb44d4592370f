/* rsum.h: order-independent (reproducible) sums of doubles.
 *
 * Global reductions (force on a mobile wall, kinetic energy, strain sums) must
 * give the same bits for any thread count and any storage order. Each term is
 * converted to a 128-bit fixed-point integer with 2^-RSUM_FRAC resolution;
 * integer addition is associative, so the total depends only on the set of
 * terms. Terms must satisfy |x| < 2^(126 - RSUM_FRAC), and so must the sum;
 * rsum_add and rsum_merge flag larger ones (and NaN) so the caller can report
 * them instead of wrapping silently. */
#ifndef ESH_RSUM_H
#define ESH_RSUM_H

#include <math.h>
#include <stdint.h>

__extension__ typedef __int128 rsum_int;

#define RSUM_FRAC 72 /* fraction bits: resolution 2e-22; range |x| < 2^54 */

typedef struct {
    rsum_int acc; /* sum in units of 2^-RSUM_FRAC */
    int bad;      /* set when a term was NaN or out of range */
} rsum;

static inline void rsum_zero(rsum *s)
{
    s->acc = 0;
    s->bad = 0;
}

static inline void rsum_add(rsum *s, double x)
{
    if (!(fabs(x) < 0x1p54)) {
        s->bad = 1;
        return;
    }
    /* Split so each part converts exactly: the high part carries the integer
     * bits, the low part at most 2^-RSUM_FRAC truncation (same for any order). */
    double hi = trunc(x);
    double lo = (x - hi) * 0x1p72;
    rsum_int term = ((rsum_int)(int64_t)hi) * ((rsum_int)1 << RSUM_FRAC) + (rsum_int)trunc(lo);
    s->bad |= __builtin_add_overflow(s->acc, term, &s->acc);
}

static inline void rsum_merge(rsum *s, const rsum *t)
{
    s->bad |= __builtin_add_overflow(s->acc, t->acc, &s->acc) | t->bad;
}

static inline double rsum_value(const rsum *s)
{
    /* Convert back in two exact-enough halves. */
    rsum_int a = s->acc;
    int neg = a < 0;
    if (neg)
        a = -a;
    uint64_t ip = (uint64_t)(a >> RSUM_FRAC);
    rsum_int fp = a & (((rsum_int)1 << RSUM_FRAC) - 1);
    double v = (double)ip + (double)fp * 0x1p-72;
    return neg ? -v : v;
}

#endif
