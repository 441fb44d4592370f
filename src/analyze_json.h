/* analyze_json.h: the JSON summary of `eshelby analyze` (its fields: README,
 * "Analysing an inclusion's response"), and the prediction block that it and
 * `eshelby moduli` write. NaN is written null (json.h). */
#ifndef ESH_ANALYZE_JSON_H
#define ESH_ANALYZE_JSON_H

#include <stdio.h>

#include "analyze.h"
#include "ensemble.h"

/* The prediction's fields a, b, harmonics, b2, b4, b6, band_angles_deg and
 * band_angle_mean_deg, each as ",\n" INDENT "key": value, into an open object. */
void analyze_write_prediction(FILE *f, const analyze_prediction *p, const char *indent);

/* Pairs of responses to sigma* and to -sigma* (`eshelby analyze --odd`):
 * the analysis is of their odd parts; this is the rest. */
typedef struct {
    int npairs;
    const char **files;      /* [2 npairs] each pair's response to sigma*, then its reverse */
    double *alpha;           /* [2 npairs] their alpha* */
    double *even_b2;         /* [npairs] each pair's even part alone: b_2, b_4 (per alpha* p0 of */
    double *even_b4;         /*   its first file) */
    analyze_result *even;    /* the even parts pooled as the odd ones are */
} analyze_odd;

/* The summary of r's analysis res. input: the files analysed, space-separated;
 * rs, nr: the pooled files analysed one by one (nr = 0 for one file); pred: a
 * `prediction` block from moduli, or NULL; ens: the `ensemble` block of the
 * pooled files, or NULL; odd: the `odd` block of pairs, or NULL. */
void analyze_write_json(FILE *f, const analyze_response *r, const analyze_result *res,
                        const char *input, const analyze_realisation *rs, int nr,
                        const analyze_prediction *pred, const ensemble *ens,
                        const analyze_odd *odd);

#endif
