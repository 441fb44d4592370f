/* json.h: writing JSON by hand, a value at a time. Numbers are written with 15
 * significant digits; NaN and infinities are written null. */
#ifndef ESH_JSON_H
#define ESH_JSON_H

#include <stdio.h>

void json_num(FILE *f, double v);
void json_arr(FILE *f, const double *v, int n);
void json_iarr(FILE *f, const int *v, int n);
/* A 2x2 tensor stored xx, xy, yx, yy, written [[xx, xy], [yx, yy]]. */
void json_tensor(FILE *f, const double *t);
/* A string, quoted, with '"', '\\' and control characters escaped. */
void json_str(FILE *f, const char *s);
/* ",\n" INDENT "\"KEY\": ": the next key of an object already opened. */
void json_key(FILE *f, const char *indent, const char *key);

/* Reading back what these wrote: the first n numbers after the first
 * "KEY": in text, brackets and commas between them skipped. Returns 0, or -1
 * when the key is missing or fewer than n numbers follow (a null among them
 * counts as missing). */
int json_numbers(const char *text, const char *key, double *out, int n);

#endif
