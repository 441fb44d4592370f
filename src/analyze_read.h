/* analyze_read.h: a response file as the analysis reads it (the reader and
 * the layout are response.h's): the /response attributes and, per grain, the
 * position about the centre, the radius, the stress change and whether it
 * lies inside V; and several such files pooled into one. */
#ifndef ESH_ANALYZE_READ_H
#define ESH_ANALYZE_READ_H

#include "response.h"

/* The analysis' view of a response: x, y, radius, dstress and inside read
 * (the other datasets NULL), n rows. */
typedef response_data analyze_response;

/* Reads what the analysis needs of an `eshelby inclusion` or `eshelby
 * static` file (response_read). Returns 0, or -1 with a message in err
 * (missing file, not HDF5, missing or misshapen data). */
int analyze_read(const char *path, analyze_response *r, char *err, int errlen);

/* Appends the grains of b to a, the na files pooled in it so far, rescaled so
 * that a's R and alpha* normalise them as b's own would; D and n_C become
 * averages over the pooled files. Returns 0, or -1 with a message unless
 * alpha* != 0 and R > 0 in both. */
int analyze_response_pool(analyze_response *a, int na, const analyze_response *b, char *err,
                          int errlen);

/* The two halves of a pair of responses to sigma* (a) and to its reverse
 * (b: alpha* of the other sign, sigma*'s shape the same) from one snapshot,
 * centre and run (source, snapshot, steps, R and every grain's position and
 * inside flag the same). With k = alpha*_a / alpha*_b (k R_b: b's response
 * per a's alpha*), a's dstress becomes the odd part (R_a + k R_b) / 2, the
 * response linear in sigma*, and b's the even part (R_a - k R_b) / 2, which
 * keeps its sign when sigma* flips; both per a's alpha* (for k = -1 they are
 * (R(sigma*) -+ R(-sigma*)) / 2): b takes a's alpha* and sigma*, a's D
 * becomes the pair's odd D and b's the even D. Returns 0, or -1 with a
 * message saying which of these differs. */
int analyze_response_halves(analyze_response *a, analyze_response *b, char *err, int errlen);

void analyze_response_free(analyze_response *r); /* response_free */

#endif
