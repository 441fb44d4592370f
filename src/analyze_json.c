/* analyze_json.c: the JSON summary of an analysis (analyze_json.h). */
#include "analyze_json.h"

#include <math.h>

#include "json.h"
#include "version.h"

void analyze_write_prediction(FILE *f, const analyze_prediction *p, const char *indent)
{
    json_key(f, indent, "a");
    json_arr(f, p->a, ANALYZE_KMAX);
    json_key(f, indent, "b");
    json_arr(f, p->b, ANALYZE_KMAX);
    json_key(f, indent, "harmonics");
    json_arr(f, p->c, ANALYZE_KMAX);
    json_key(f, indent, "b2");
    json_num(f, p->b[1]);
    json_key(f, indent, "b4");
    json_num(f, p->b[3]);
    json_key(f, indent, "b6");
    json_num(f, p->b[5]);
    json_key(f, indent, "band_angles_deg");
    json_arr(f, p->bands.angle_deg, 4);
    json_key(f, indent, "band_angle_mean_deg");
    json_num(f, p->bands.mean_deg);
}

/* An interval as {"lo68": ., "hi68": ., "lo95": ., "hi95": ., "sd": .}. */
static void write_ci(FILE *f, const ensemble_ci *c)
{
    const double v[5] = {c->lo68, c->hi68, c->lo95, c->hi95, c->sd};
    const char *const name[5] = {"lo68", "hi68", "lo95", "hi95", "sd"};
    for (int k = 0; k < 5; k++) {
        fprintf(f, "%s\"%s\": ", k ? ", " : "{", name[k]);
        json_num(f, v[k]);
    }
    fputc('}', f);
}

static void write_cis(FILE *f, const ensemble_ci *c, int n, const char *indent)
{
    fputc('[', f);
    for (int k = 0; k < n; k++) {
        fprintf(f, "%s%s", k ? ",\n" : "\n", indent);
        write_ci(f, c + k);
    }
    fputc(']', f);
}

/* Rows of a [rows][cols] array, one per line. */
static void write_rows(FILE *f, const double *v, const int *iv, int rows, int cols)
{
    fputc('[', f);
    for (int k = 0; k < rows; k++) {
        fputs(k ? ",\n      " : "\n      ", f);
        if (v)
            json_arr(f, v + (size_t)k * cols, cols);
        else
            json_iarr(f, iv + (size_t)k * cols, cols);
    }
    fputc(']', f);
}

static void write_ensemble(FILE *f, const ensemble *e)
{
    fprintf(f, ",\n  \"ensemble\": {\n    \"realisations\": %d", e->k);
    fputs(",\n    \"band_fit\": {\"bin_centres_deg\": ", f);
    json_arr(f, e->centres, e->nb);
    json_key(f, "      ", "mean");
    json_arr(f, e->mean, e->nb);
    json_key(f, "      ", "sem");
    json_arr(f, e->sem, e->nb);
    json_key(f, "      ", "n");
    json_iarr(f, e->n, e->nb);
    fputs("}", f);
    fputs(",\n    \"collapse\": {\"mean\": ", f);
    write_rows(f, e->class_mean, NULL, e->nclass, e->cb);
    json_key(f, "      ", "sem");
    write_rows(f, e->class_sem, NULL, e->nclass, e->cb);
    json_key(f, "      ", "n");
    write_rows(f, NULL, e->class_n, e->nclass, e->cb);
    fputs("}", f);
    fprintf(f, ",\n    \"fits_ok\": %d", e->n_ok);
    const struct {
        const char *key;
        double v;
    } scal[] = {{"band_angle_mean_deg", e->band_mean},
                {"band_angle_sem_deg", e->band_sem},
                {"b4_mean", e->b4_mean},
                {"b4_sem", e->b4_sem}};
    for (size_t k = 0; k < sizeof scal / sizeof scal[0]; k++) {
        json_key(f, "    ", scal[k].key);
        json_num(f, scal[k].v);
    }
    fprintf(f, ",\n    \"bootstrap\": {\n      \"resamples\": %d, \"seed\": %llu, \"failed\": %d, "
               "\"levels\": [0.68, 0.95]",
            e->resamples, (unsigned long long)e->seed, e->failed);
    json_key(f, "      ", "a");
    write_cis(f, e->a, ANALYZE_KMAX, "        ");
    json_key(f, "      ", "b");
    write_cis(f, e->b, ANALYZE_KMAX, "        ");
    json_key(f, "      ", "band_angles_deg");
    write_cis(f, e->angle, 4, "        ");
    json_key(f, "      ", "band_angle_mean_deg");
    write_ci(f, &e->mean_angle);
    fputs("\n    }\n  }", f);
}

/* A fit's series as "fourier": {"a0": ., "a": [8], "b": [8]}, after its separator. */
static void write_fourier(FILE *f, const analyze_result *res)
{
    fputs("\"fourier\": {\"a0\": ", f);
    json_num(f, res->a0);
    fputs(", \"a\": ", f);
    json_arr(f, res->a, ANALYZE_KMAX);
    fputs(", \"b\": ", f);
    json_arr(f, res->b, ANALYZE_KMAX);
    fputc('}', f);
}

/* The `odd` block: the pairs, each with its even part's b_2 and b_4, and the
 * even parts' pooled fit. */
static void write_odd(FILE *f, const analyze_odd *d, int bins)
{
    const analyze_result *e = d->even;
    fputs(",\n  \"odd\": {\n    \"pairs\": [", f);
    for (int k = 0; k < d->npairs; k++) {
        fputs(k ? ",\n      {\"response\": " : "\n      {\"response\": ", f);
        json_str(f, d->files[2 * k]);
        fputs(", \"reversed\": ", f);
        json_str(f, d->files[2 * k + 1]);
        fputs(", \"alpha\": ", f);
        json_arr(f, d->alpha + 2 * k, 2);
        fputs(", \"even_b2\": ", f);
        json_num(f, d->even_b2[k]);
        fputs(", \"even_b4\": ", f);
        json_num(f, d->even_b4[k]);
        fputc('}', f);
    }
    fprintf(f, "\n    ],\n    \"even\": {\"fit_ok\": %s, ", e->fit_ok ? "true" : "false");
    write_fourier(f, e);
    json_key(f, "      ", "harmonics");
    json_arr(f, e->c, ANALYZE_KMAX);
    json_key(f, "      ", "b2");
    json_num(f, e->b[1]);
    json_key(f, "      ", "b4");
    json_num(f, e->b[3]);
    json_key(f, "      ", "fit_residual_rms");
    json_num(f, e->fit_resid);
    json_key(f, "      ", "fit_values");
    json_arr(f, e->fit_values, bins);
    fputs("}\n  }", f);
}

void analyze_write_json(FILE *f, const analyze_response *r, const analyze_result *res,
                        const char *input, const analyze_realisation *rs, int nr,
                        const analyze_prediction *pred, const ensemble *ens,
                        const analyze_odd *odd)
{
    const analyze_opts *o = &res->o;
    const int K = ANALYZE_KMAX, cb = o->class_bins;
    fputs("{\n  \"eshelby_version\": ", f);
    json_str(f, esh_version);
    json_key(f, "  ", "git");
    json_str(f, esh_git);
    json_key(f, "  ", "input");
    json_str(f, input);
    json_key(f, "  ", "fit_model");
    json_str(f, o->at_centres ? "bin centres" : "bin-averaged basis");
    fprintf(f,
            ",\n  \"options\": {\"rmin\": %.15g, \"rmax\": %.15g, \"bins\": %d, \"classes_from\": "
            "%.15g, \"classes_to\": %.15g, \"class_width\": %.15g, \"class_bins\": %d, "
            "\"collapse_rmax\": %.15g, \"kmax\": %d}",
            o->rmin, o->rmax, o->bins, o->class_from, o->class_to, o->class_width, cb,
            o->collapse_rmax, K);
    fprintf(f, ",\n  \"n\": %d", r->n);
    json_key(f, "  ", "n_C");
    json_num(f, r->n_c >= 0 ? r->n_c : NAN);
    const struct {
        const char *key;
        double v;
    } scal[] = {{"R", r->R},           {"alpha", r->alpha},   {"p0", r->p0},
                {"phi", r->phi},       {"eps_yy", r->eps_yy}, {"mu", r->mu},
                {"r_mean", r->r_mean}, {"t_ramp", r->t_ramp}, {"t_hold", r->t_hold},
                {"D_dev", res->d_dev}};
    for (size_t k = 0; k < sizeof scal / sizeof scal[0]; k++) {
        json_key(f, "  ", scal[k].key);
        json_num(f, scal[k].v);
    }
    json_key(f, "  ", "centre");
    json_arr(f, r->centre, 2);
    json_key(f, "  ", "sigma_star");
    json_tensor(f, r->sigma_star);
    json_key(f, "  ", "M");
    json_tensor(f, r->M);
    json_key(f, "  ", "D");
    json_tensor(f, r->D);
    fprintf(f, ",\n  \"n_grains_fit\": %d,\n  \"fit_ok\": %s", res->n_fit,
            res->fit_ok ? "true" : "false");
    json_key(f, "  ", "band_maxima_deg");
    json_arr(f, res->bands.theta_deg, 4);
    json_key(f, "  ", "band_angles_deg");
    json_arr(f, res->bands.angle_deg, 4);
    json_key(f, "  ", "band_angle_mean_deg");
    json_num(f, res->bands.mean_deg);
    json_key(f, "  ", "band_angle_sem_deg");
    json_num(f, res->bands.sem_deg);
    fputs(",\n  ", f);
    write_fourier(f, res);
    json_key(f, "  ", "harmonics");
    json_arr(f, res->c, K);
    json_key(f, "  ", "b4");
    json_num(f, res->b4);
    json_key(f, "  ", "b4_over_D");
    json_num(f, res->b4_over_d);
    json_key(f, "  ", "fit_residual_rms");
    json_num(f, res->fit_resid);
    fputs(",\n  \"fit_profile\": {\n    \"bin_centres_deg\": ", f);
    json_arr(f, res->fit_centres, o->bins);
    json_key(f, "    ", "values");
    json_arr(f, res->fit_values, o->bins);
    json_key(f, "    ", "counts");
    json_iarr(f, res->fit_counts, o->bins);
    fputs("\n  },\n  \"collapse\": {\n    \"class_edges\": ", f);
    json_arr(f, res->class_edges, res->nclass + 1);
    json_key(f, "    ", "bin_centres_deg");
    json_arr(f, res->bin_centres, cb);
    json_key(f, "    ", "profiles");
    write_rows(f, res->profiles, NULL, res->nclass, cb);
    json_key(f, "    ", "counts");
    write_rows(f, NULL, res->counts, res->nclass, cb);
    json_key(f, "    ", "b4_per_class");
    json_arr(f, res->b4_class, res->nclass);
    json_key(f, "    ", "spread_per_class");
    json_arr(f, res->spread_class, res->nclass);
    fprintf(f, ",\n    \"spread_classes\": %d", res->n_spread);
    json_key(f, "    ", "spread_max");
    json_num(f, res->spread_max);
    fputs("\n  }", f);
    if (nr > 0) {
        fputs(",\n  \"realisations\": [", f);
        for (int k = 0; k < nr; k++) {
            fputs(k ? ",\n    {\"file\": " : "\n    {\"file\": ", f);
            json_str(f, rs[k].file);
            fprintf(f, ", \"n_grains_fit\": %d, \"b4\": ", rs[k].n_fit);
            json_num(f, rs[k].b4);
            fputs(", \"band_angle_mean_deg\": ", f);
            json_num(f, rs[k].mean_deg);
            fputs(", \"fit_residual_rms\": ", f);
            json_num(f, rs[k].resid);
            fprintf(f, ", \"outlier\": %s", rs[k].outlier ? "true" : "false");
            fputs(",\n     \"fit_values\": ", f);
            json_arr(f, rs[k].fit_values, o->bins);
            fputc('}', f);
        }
        fputs("\n  ]", f);
    }
    if (ens)
        write_ensemble(f, ens);
    if (odd)
        write_odd(f, odd, o->bins);
    if (pred) {
        fputs(",\n  \"prediction\": {\n    \"moduli\": ", f);
        json_str(f, pred->source ? pred->source : "");
        json_key(f, "    ", "C");
        fputc('[', f);
        for (int k = 0; k < 3; k++) {
            fputs(k ? ", " : "", f);
            json_arr(f, pred->C[k], 3);
        }
        fputc(']', f);
        analyze_write_prediction(f, pred, "    ");
        fputs("\n  }", f);
    }
    fputs("\n}\n", f);
}
