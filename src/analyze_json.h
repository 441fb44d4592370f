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

/* The summary of r's analysis res. input: the files analysed, space-separated;
 * rs, nr: the pooled files analysed one by one (nr = 0 for one file); pred: a
 * `prediction` block from moduli, or NULL; ens: the `ensemble` block of the
 * pooled files, or NULL. */
void analyze_write_json(FILE *f, const analyze_response *r, const analyze_result *res,
                        const char *input, const analyze_realisation *rs, int nr,
                        const analyze_prediction *pred, const ensemble *ens);

#endif
