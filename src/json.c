/* json.c: the small JSON writers of the summaries, and json_numbers to read
 * numbers back (json.h). */
#include "json.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void json_num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "%.15g", v);
    else
        fputs("null", f);
}

void json_arr(FILE *f, const double *v, int n)
{
    fputc('[', f);
    for (int i = 0; i < n; i++) {
        if (i)
            fputs(", ", f);
        json_num(f, v[i]);
    }
    fputc(']', f);
}

void json_iarr(FILE *f, const int *v, int n)
{
    fputc('[', f);
    for (int i = 0; i < n; i++)
        fprintf(f, i ? ", %d" : "%d", v[i]);
    fputc(']', f);
}

/* A 2x2 tensor stored xx, xy, yx, yy as [[xx, xy], [yx, yy]]. */
void json_tensor(FILE *f, const double *t)
{
    fputc('[', f);
    json_arr(f, t, 2);
    fputs(", ", f);
    json_arr(f, t + 2, 2);
    fputc(']', f);
}

void json_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            fprintf(f, "\\%c", ch);
        else if (ch < 0x20)
            fprintf(f, "\\u%04x", ch);
        else
            fputc(ch, f);
    }
    fputc('"', f);
}

void json_key(FILE *f, const char *indent, const char *key)
{
    fprintf(f, ",\n%s\"%s\": ", indent, key);
}

int json_numbers(const char *text, const char *key, double *out, int n)
{
    char pat[96];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = strstr(text, pat);
    if (!p)
        return -1;
    p += strlen(pat);
    for (int k = 0; k < n; k++) {
        while (*p == ' ' || *p == '\n' || *p == '[' || *p == ']' || *p == ',')
            p++;
        char *end;
        out[k] = strtod(p, &end);
        if (end == p)
            return -1;
        p = end;
    }
    return 0;
}
