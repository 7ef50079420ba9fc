/* The surrogates in the standalone FMU's resources: the index, the .gcsur files, and the choice of the one
 * trained for an instance's parameters.
 *
 * Resources. surrogates.txt lists one file name per line ('#' starts a comment); each file is a
 * surrogate in the .gcsur format written by gearcosim.builtin.standalone (all little-endian):
 *
 *   0    char[8]   magic "GCSSUR1\0"
 *   8    uint32    file format version (1)
 *   12   uint32    n_meta (15)
 *   16   uint64    n_packed (doubles of ERSFDSurrogate.packed())
 *   24   uint64    n_geo (doubles of the h_min geometry)
 *   32   char[16]  film ("pi", "2pi", ...)
 *   48   char[16]  feed_holes ("ignore", "ambient")
 *   64   char[80]  identity sha256 (hex) of the surrogate
 *   144  double[n_meta]   L, mu, h_boss, c1, c2, boss_width, Rj, t, E, theta0, eps_limit, n_boss,
 *                         n_theta, n_z, eps_max (the trained-for ERSFDParams, grid and domain; SI)
 *        double[n_packed] the packed surrogate
 *        double[n_geo]    the geometry of h_min
 *        uint32    CRC-32 (zlib) of every byte before it
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gcs_config.h"
#include "gcs_ersfd_internal.h"

/* The requested identity in the order of the .gcsur meta block. */
typedef struct {
    double meta[GCS_N_META];
    const char* film;
    const char* feed_holes;
} Wanted;

static void wanted_of(const GcsValues* v, Wanted* w) {
    gcs_i_wanted_meta(v, w->meta);
    w->meta[14] = 0.0; /* eps_max: not requested */
    w->film = gcs_i_sparam(v, GCS_VR_FILM);
    w->feed_holes = gcs_i_sparam(v, GCS_VR_FEED_HOLES);
}

/* A candidate surrogate's identity (from its file header): n_a doubles of the packed surrogate, n_b of the
 * h_min geometry. */
typedef GcsResFile Candidate;

/* The .gcsur format. */
static const GcsFormat FORMAT = {GCS_SUR_MAGIC, GCS_SUR_VERSION, GCS_N_META, GCS_SUR_HEADER, GCS_INDEX_FILE,
                                 "surrogate", ".gcsur surrogate file", "file format", GCS_HEADER, 7};

/* The ERSFDParams field order of the Python FMU's messages, as indices of meta; -1 = feed_holes. */
static const int DIFF_ORDER[13] = {0, 1, 2, 3, 4, 11, 5, 6, 7, 8, 9, -1, 10};
static const char* const META_NAMES[GCS_N_META] = {"L", "mu", "h_boss", "c1", "c2", "boss_width", "Rj", "t",
                                                   "E", "theta0", "eps_limit", "n_boss", "n_theta", "n_z",
                                                   "eps_max"};

/* "[; ]<name>: file '<file>', requested '<requested>'" appended to d->msg (n: differences before it). */
static void describe_text(GcsDamper* d, int n, const char* name, const char* file, const char* requested) {
    gcs_i_append(d, n ? "; " : "");
    gcs_i_append(d, name);
    gcs_i_append(d, ": file ");
    gcs_i_append_quoted(d, file);
    gcs_i_append(d, ", requested ");
    gcs_i_append_quoted(d, requested);
}

/* Number of differences between a candidate and the request; with describe, appended to d->msg. */
static int differences(GcsDamper* d, const Candidate* c, const Wanted* w, int describe) {
    int n = 0, k;
    for (k = 0; k < 13; ++k) {
        const int i = DIFF_ORDER[k];
        if (i < 0) {
            if (strcmp(c->feed_holes, w->feed_holes) != 0) {
                if (describe) describe_text(d, n, "feed_holes", c->feed_holes, w->feed_holes);
                ++n;
            }
        } else if (!(c->meta[i] == w->meta[i])) {
            if (describe) {
                char line[200];
                gcs_i_append(d, n ? "; " : "");
                snprintf(line, sizeof line, "%s: file ", META_NAMES[i]);
                gcs_i_append(d, line);
                if (i == 11) {
                    snprintf(line, sizeof line, "%.0f, requested %.0f", c->meta[i], w->meta[i]);
                    gcs_i_append(d, line);
                } else {
                    gcs_i_append_value(d, c->meta[i]);
                    gcs_i_append(d, ", requested ");
                    gcs_i_append_value(d, w->meta[i]);
                }
            }
            ++n;
        }
    }
    if (strcmp(c->film, w->film) != 0) {
        if (describe) describe_text(d, n, "film", c->film, w->film);
        ++n;
    }
    if (!(c->meta[12] == w->meta[12] && c->meta[13] == w->meta[13])) {
        if (describe) {
            char line[200];
            snprintf(line, sizeof line, "%sgrid: file Grid(n_theta=%.0f, n_z=%.0f), requested Grid(n_theta=%.0f, n_z=%.0f)",
                     n ? "; " : "", c->meta[12], c->meta[13], w->meta[12], w->meta[13]);
            gcs_i_append(d, line);
        }
        ++n;
    }
    return n;
}

/* ------------------------------------------------------------------ loading */
/* Load the arrays of the chosen candidate, checked; 0 with d->msg on failure (the caller unloads). */
static int load_candidate(GcsDamper* d, const Candidate* c) {
    const char* problem;
    if (!gcs_res_load(&FORMAT, d->resources, c, &d->host, &d->model, &d->geo, d->msg, sizeof d->msg)) return 0;
    d->n_model = (size_t)c->n_a;
    d->n_geo = (size_t)c->n_b;
    problem = gcs_packed_problem(d->model, d->n_model);
    if (!problem) problem = gcs_geometry_problem(d->geo, d->n_geo);
    if (!problem && (d->model[GCS_H_C1] != c->meta[3] || d->model[GCS_H_EPSMAX] != c->meta[14] ||
                     d->model[GCS_H_NBOSS] != c->meta[11] || d->geo[4] != c->meta[11]))
        problem = "its arrays do not belong to its parameters";
    if (problem) {
        snprintf(d->msg, sizeof d->msg, "resource %s is not a usable surrogate: %s", c->name, problem);
        return 0;
    }
    {
        const size_t nb = (size_t)d->geo[4];
        d->work = (double*)d->host.alloc(d->host.env, 8 * nb + gcs_h_min_table_size(d->geo), sizeof(double));
        if (!d->work) {
            snprintf(d->msg, sizeof d->msg, "out of memory loading %s", c->name);
            return 0;
        }
        d->boss_cs = d->work;
        d->hwork = d->work + 2 * nb;
        d->htable = d->work + 8 * nb;
        gcs_boss_table(d->model, d->boss_cs);
        gcs_h_min_prepare(d->geo, d->htable);
        if (gcs_pairs_size(d->model) > 0) {
            d->pairs = (double*)d->host.alloc(d->host.env, gcs_pairs_size(d->model), sizeof(double));
            if (!d->pairs) {
                snprintf(d->msg, sizeof d->msg, "out of memory loading %s", c->name);
                return 0;
            }
            gcs_pairs_prepare(d->model, d->pairs);
        }
    }
    return 1;
}

/* Check the parameters and load the surrogate trained for them (d->loaded_name: its file); 0 with the reason
 * in d->msg. */
int gcs_i_choose_surrogate(GcsDamper* d) {
    Candidate cand;
    int i;
    Wanted w;
    GcsResIndex idx;
    d->msg[0] = '\0';
    if (strcmp(gcs_i_sparam(&d->v, GCS_VR_MODEL), "flsfd") == 0) {
        gcs_i_append(d, "model 'flsfd' has no surrogate: the standalone FMU evaluates trained ERSFD surrogates only; "
                  "use ErsfdDamper.fmu for the FLSFD (full model)");
        return 0;
    }
    if (strcmp(gcs_i_sparam(&d->v, GCS_VR_BACKEND), "full") == 0) {
        gcs_i_append(d, "backend 'full' (the Reynolds solve at every call) is not in the standalone FMU, which "
                  "evaluates trained surrogates only; use ErsfdDamper.fmu for the full model");
        return 0;
    }
    wanted_of(&d->v, &w);
    if (!gcs_res_open(&idx, &FORMAT, d->resources, d->msg, sizeof d->msg)) return 0;
    while ((i = gcs_res_next(&idx, &cand)) > 0)
        if (gcs_res_closer(&idx, &cand, differences(d, &cand, &w, 0))) break;
    gcs_res_close(&idx);
    if (i < 0) return 0;
    if (idx.n_closest == 0) {
        if (!load_candidate(d, &idx.closest)) return 0;
        gcs_i_copy_string(d->loaded_name, sizeof d->loaded_name, idx.closest.name);
        d->c1 = d->model[GCS_H_C1];
        d->eps_max = d->model[GCS_H_EPSMAX];
        d->model[GCS_H_TOTAL] = strcmp(gcs_i_sparam(&d->v, GCS_VR_JOURNAL_FORCE), "total") == 0 ? 1.0 : 0.0;
        d->saturate = strcmp(gcs_i_sparam(&d->v, GCS_VR_CONTACT), "saturate") == 0;
        d->elastic = 0;
        return 1;
    }
    snprintf(d->msg, sizeof d->msg, "no trained surrogate for these damper settings in this FMU's resources (%d "
             "shipped)", idx.n);
    if (idx.n_closest > 0) {
        gcs_i_append(d, ". Closest shipped surrogate ");
        gcs_i_append(d, idx.closest.name);
        gcs_i_append(d, " differs in: ");
        differences(d, &idx.closest, &w, 1);
    }
    if (strcmp(gcs_i_sparam(&d->v, GCS_VR_BACKEND), "auto") == 0)
        gcs_i_append(d, ". backend 'auto' would fall back to the full model, which the standalone FMU does not contain");
    gcs_i_append(d, ". Ship a surrogate trained for them in the FMU (docs/standalone_fmu.md) or use ErsfdDamper.fmu");
    return 0;
}

