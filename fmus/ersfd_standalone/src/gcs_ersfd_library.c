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

/* NULL-terminated lists of the allowed values of each String parameter (from the Python slave's tables) */
static const char* const ALLOWED[GCS_N_STRING_PARAMS][4] = {GCS_ALLOWED_VALUES};

/* ------------------------------------------------------------------ parameters */
const char* gcs_i_sparam(const GcsValues* v, unsigned vr) { return v->string[gcs_var_slot(vr)]; }
static double rparam(const GcsValues* v, unsigned vr) { return v->real[vr]; }

int gcs_i_params_equal(const GcsValues* a, const GcsValues* b) {
    unsigned i;
    for (i = 0; i < GCS_N_VR; ++i)
        if (gcs_var_type(i) == GCS_T_REAL && gcs_var_causality(i) == GCS_C_PARAMETER && !(a->real[i] == b->real[i]) &&
            !(isnan(a->real[i]) && isnan(b->real[i])))
            return 0;
    for (i = 0; i < GCS_N_INT_PARAMS; ++i)
        if (a->integer[i] != b->integer[i]) return 0;
    for (i = 0; i < GCS_N_STRING_PARAMS; ++i)
        if (strcmp(a->string[i], b->string[i]) != 0) return 0;
    for (i = 0; i < GCS_N_BOOL_PARAMS; ++i)
        if (a->boolean[i] != b->boolean[i]) return 0;
    return 1;
}

/* The requested identity in the order of the .gcsur meta block. */
typedef struct {
    double meta[GCS_N_META];
    const char* film;
    const char* feed_holes;
} Wanted;

void gcs_i_wanted_meta(const GcsValues* v, double* meta) {
    Wanted w;
    const double h = rparam(v, GCS_VR_H_BOSS);
    const double c1 = rparam(v, GCS_VR_C1), c2 = rparam(v, GCS_VR_C2);
    int i;
    w.meta[0] = rparam(v, GCS_VR_L);
    w.meta[1] = rparam(v, GCS_VR_MU);
    w.meta[2] = h;
    w.meta[3] = c1 > 0 ? c1 : h;
    w.meta[4] = c2 > 0 ? c2 : h;
    w.meta[5] = rparam(v, GCS_VR_BOSS_WIDTH);
    w.meta[6] = rparam(v, GCS_VR_RJ);
    w.meta[7] = rparam(v, GCS_VR_T);
    w.meta[8] = rparam(v, GCS_VR_E);
    w.meta[9] = rparam(v, GCS_VR_THETA0);
    w.meta[10] = rparam(v, GCS_VR_EPS_LIMIT);
    w.meta[11] = (double)v->integer[0];
    w.meta[12] = v->integer[1] != 0 ? (double)v->integer[1] : (double)GCS_DEFAULT_N_THETA;
    w.meta[13] = v->integer[2] != 0 ? (double)v->integer[2] : (double)GCS_DEFAULT_N_Z;
    for (i = 0; i < 14; ++i) meta[i] = w.meta[i];
}

static void wanted_of(const GcsValues* v, Wanted* w) {
    gcs_i_wanted_meta(v, w->meta);
    w->meta[14] = 0.0; /* eps_max: not requested */
    w->film = gcs_i_sparam(v, GCS_VR_FILM);
    w->feed_holes = gcs_i_sparam(v, GCS_VR_FEED_HOLES);
}

/* A candidate surrogate's identity (from its file header). */
typedef struct {
    char name[GCS_NAME_MAX];
    double meta[GCS_N_META];
    char film[16];
    char feed_holes[16];
    uint64_t n_packed, n_geo;
} Candidate;

/* The ERSFDParams field order of the Python FMU's messages, as indices of meta; -1 = feed_holes. */
static const int DIFF_ORDER[13] = {0, 1, 2, 3, 4, 11, 5, 6, 7, 8, 9, -1, 10};
static const char* const META_NAMES[GCS_N_META] = {"L", "mu", "h_boss", "c1", "c2", "boss_width", "Rj", "t",
                                                   "E", "theta0", "eps_limit", "n_boss", "n_theta", "n_z",
                                                   "eps_max"};

/* Number of differences between a candidate and the request; with describe, appended to d->msg. */
static int differences(GcsDamper* d, const Candidate* c, const Wanted* w, int describe) {
    int n = 0, k;
    for (k = 0; k < 13; ++k) {
        const int i = DIFF_ORDER[k];
        if (i < 0) {
            if (strcmp(c->feed_holes, w->feed_holes) != 0) {
                if (describe) {
                    gcs_i_append(d, n ? "; " : "");
                    gcs_i_append(d, "feed_holes: file ");
                    gcs_i_append_quoted(d, c->feed_holes);
                    gcs_i_append(d, ", requested ");
                    gcs_i_append_quoted(d, w->feed_holes);
                }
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
        if (describe) {
            gcs_i_append(d, n ? "; " : "");
            gcs_i_append(d, "film: file ");
            gcs_i_append_quoted(d, c->film);
            gcs_i_append(d, ", requested ");
            gcs_i_append_quoted(d, w->film);
        }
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

/* ------------------------------------------------------------------ reading resources */
/* CRC-32 (the zlib/PNG polynomial, as Python's zlib.crc32), continued from crc; the table is built on the
 * stack (no global state). */
uint32_t gcs_i_crc32_update(uint32_t crc, const unsigned char* p, size_t n) {
    uint32_t table[256];
    size_t i;
    int k;
    for (i = 0; i < 256; ++i) {
        uint32_t c = (uint32_t)i;
        for (k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
    crc = ~crc;
    for (i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

uint64_t gcs_i_le_u64(const unsigned char* p) {
    uint64_t v = 0;
    int i;
    for (i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}

uint32_t gcs_i_le_u32(const unsigned char* p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

double gcs_i_le_double(const unsigned char* p) {
    uint64_t u = gcs_i_le_u64(p);
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}

void gcs_i_resource_path(const GcsDamper* d, const char* name, char* out, size_t cap) {
    const size_t n = strlen(d->resources);
    const int slash = n > 0 && (d->resources[n - 1] == '/' || d->resources[n - 1] == '\\');
    snprintf(out, cap, "%s%s%s", d->resources, slash ? "" : "/", name);
}

/* Read a file's header and meta block into c (c->name set by the caller); returns 0 and logs on failure. */
static int read_candidate(GcsDamper* d, FILE* f, Candidate* c, uint32_t* checksum) {
    unsigned char head[GCS_SUR_HEADER], meta[8 * GCS_N_META];
    int i;
    if (fread(head, 1, sizeof head, f) != sizeof head || memcmp(head, GCS_SUR_MAGIC, 8) != 0) {
        snprintf(d->msg, sizeof d->msg, "resource %s is not a .gcsur surrogate file (bad magic)", c->name);
        return 0;
    }
    if (gcs_i_le_u32(head + 8) != GCS_SUR_VERSION || gcs_i_le_u32(head + 12) != GCS_N_META) {
        snprintf(d->msg, sizeof d->msg,
                 "resource %s has file format %u with %u meta values; this binary reads format %u with %d "
                 "(rebuild the FMU: gearcosim build-fmus --force)",
                 c->name, (unsigned)gcs_i_le_u32(head + 8), (unsigned)gcs_i_le_u32(head + 12), GCS_SUR_VERSION, GCS_N_META);
        return 0;
    }
    if (fread(meta, 1, sizeof meta, f) != sizeof meta) {
        snprintf(d->msg, sizeof d->msg, "resource %s is truncated (meta block)", c->name);
        return 0;
    }
    c->n_packed = gcs_i_le_u64(head + 16);
    c->n_geo = gcs_i_le_u64(head + 24);
    memcpy(c->film, head + 32, 16);
    c->film[15] = '\0';
    memcpy(c->feed_holes, head + 48, 16);
    c->feed_holes[15] = '\0';
    for (i = 0; i < GCS_N_META; ++i) c->meta[i] = gcs_i_le_double(meta + 8 * i);
    *checksum = gcs_i_crc32_update(gcs_i_crc32_update(0u, head, sizeof head), meta, sizeof meta);
    return 1;
}

/* Read n little-endian doubles into dst, updating the checksum. */
static int read_doubles(FILE* f, double* dst, uint64_t n, uint32_t* checksum) {
    unsigned char buf[8 * 512];
    uint64_t done = 0;
    while (done < n) {
        const size_t chunk = (size_t)((n - done) < 512 ? (n - done) : 512);
        size_t i;
        if (fread(buf, 8, chunk, f) != chunk) return 0;
        *checksum = gcs_i_crc32_update(*checksum, buf, 8 * chunk);
        for (i = 0; i < chunk; ++i) dst[done + i] = gcs_i_le_double(buf + 8 * i);
        done += chunk;
    }
    return 1;
}

/* Load the arrays of the chosen candidate (file re-opened), checked; 0 with d->msg on failure. */
static int load_candidate(GcsDamper* d, const Candidate* c) {
    char path[GCS_PATH_MAX + GCS_NAME_MAX];
    unsigned char tail[4];
    uint32_t checksum;
    Candidate again;
    const char* problem;
    FILE* f;
    int ok = 0;
    gcs_i_resource_path(d, c->name, path, sizeof path);
    f = fopen(path, "rb");
    if (!f) {
        snprintf(d->msg, sizeof d->msg, "cannot open the resource file %.2048s", path);
        return 0;
    }
    memcpy(again.name, c->name, sizeof again.name);
    if (!read_candidate(d, f, &again, &checksum)) goto done;
    if (c->n_packed < GCS_HEADER || c->n_packed > 100000000u || c->n_geo < 7 || c->n_geo > 100000000u) {
        snprintf(d->msg, sizeof d->msg, "resource %s declares array sizes out of range", c->name);
        goto done;
    }
    d->n_model = (size_t)c->n_packed;
    d->n_geo = (size_t)c->n_geo;
    d->model = (double*)d->host.alloc(d->host.env, d->n_model, sizeof(double));
    d->geo = (double*)d->host.alloc(d->host.env, d->n_geo, sizeof(double));
    if (!d->model || !d->geo) {
        snprintf(d->msg, sizeof d->msg, "out of memory loading %s", c->name);
        goto done;
    }
    if (!read_doubles(f, d->model, c->n_packed, &checksum) || !read_doubles(f, d->geo, c->n_geo, &checksum) ||
        fread(tail, 1, 4, f) != 4) {
        snprintf(d->msg, sizeof d->msg, "resource %s is truncated", c->name);
        goto done;
    }
    if (gcs_i_le_u32(tail) != checksum) {
        snprintf(d->msg, sizeof d->msg, "resource %s is corrupt (checksum mismatch)", c->name);
        goto done;
    }
    problem = gcs_packed_problem(d->model, d->n_model);
    if (!problem) problem = gcs_geometry_problem(d->geo, d->n_geo);
    if (!problem && (d->model[GCS_H_C1] != c->meta[3] || d->model[GCS_H_EPSMAX] != c->meta[14] ||
                     d->model[GCS_H_NBOSS] != c->meta[11] || d->geo[4] != c->meta[11]))
        problem = "its arrays do not belong to its parameters";
    if (problem) {
        snprintf(d->msg, sizeof d->msg, "resource %s is not a usable surrogate: %s", c->name, problem);
        goto done;
    }
    {
        const size_t nb = (size_t)d->geo[4];
        d->work = (double*)d->host.alloc(d->host.env, 8 * nb + gcs_h_min_table_size(d->geo), sizeof(double));
        if (!d->work) {
            snprintf(d->msg, sizeof d->msg, "out of memory loading %s", c->name);
            goto done;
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
                goto done;
            }
            gcs_pairs_prepare(d->model, d->pairs);
        }
    }
    ok = 1;
done:
    fclose(f);
    if (!ok) gcs_i_unload(d);
    return ok;
}

/* The parameters the surrogates and the packed rings share, as the Python slave checks them. */
int gcs_i_check_common(GcsDamper* d) {
    int i, j;
    d->msg[0] = '\0';
    for (i = 0; i < GCS_N_STRING_PARAMS; ++i) { /* as the Python slave: one of the allowed values */
        int ok = 0;
        for (j = 0; ALLOWED[i][j]; ++j) ok |= strcmp(d->v.string[i], ALLOWED[i][j]) == 0;
        if (!ok) {
            gcs_i_append(d, "parameter ");
            gcs_i_append(d, gcs_var_name(gcs_string_vr(i)));
            gcs_i_append(d, " = ");
            gcs_i_append_quoted(d, d->v.string[i]);
            gcs_i_append(d, " is not one of (");
            for (j = 0; ALLOWED[i][j]; ++j) {
                gcs_i_append(d, j ? ", " : "");
                gcs_i_append_quoted(d, ALLOWED[i][j]);
            }
            gcs_i_append(d, ")");
            return 0;
        }
    }
    for (i = GCS_VR_C1; i <= GCS_VR_C2; ++i) {
        const double c = d->v.real[i];
        if (!(isfinite(c) && c >= 0)) {
            gcs_i_append(d, "parameter ");
            gcs_i_append(d, gcs_var_name((unsigned)i));
            gcs_i_append(d, " = ");
            gcs_i_append_value(d, c);
            gcs_i_append(d, " m must be >= 0 (0 = h_boss)");
            return 0;
        }
    }
    {
        const double m = d->v.real[GCS_VR_RING_MAX_STEP];
        if (!(isfinite(m) && m >= 0)) {
            gcs_i_append(d, "parameter ring_max_step = ");
            gcs_i_append_value(d, m);
            gcs_i_append(d, " s must be >= 0 (0 = one implicit ring step per communication step)");
            return 0;
        }
    }
    return 1;
}

/* Check the parameters and load the surrogate trained for them; 0 with the reason in d->msg. */
int gcs_i_choose_surrogate(GcsDamper* d) {
    char path[GCS_PATH_MAX + GCS_NAME_MAX], line[GCS_NAME_MAX + 2];
    Candidate cand, closest; /* the one read now, the closest so far */
    int n_cand = 0, best = -1, best_n = 1 << 30, i, j;
    Wanted w;
    FILE* idx;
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
    gcs_i_resource_path(d, GCS_INDEX_FILE, path, sizeof path);
    idx = fopen(path, "r");
    if (!idx) {
        snprintf(d->msg, sizeof d->msg, "cannot open the surrogate index %.2048s (is the FMU's resources folder there?)",
                 path);
        return 0;
    }
    while (n_cand < GCS_MAX_CANDIDATES && fgets(line, sizeof line, idx)) {
        char* s = line;
        size_t n;
        FILE* f;
        uint32_t checksum;
        while (*s == ' ' || *s == '\t') ++s;
        n = strlen(s);
        while (n && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ')) s[--n] = '\0';
        if (!n || s[0] == '#') continue;
        gcs_i_copy_string(cand.name, GCS_NAME_MAX, s);
        gcs_i_resource_path(d, s, path, sizeof path);
        f = fopen(path, "rb");
        if (!f) {
            fclose(idx);
            snprintf(d->msg, sizeof d->msg, "the surrogate index lists %.2048s, which cannot be opened", path);
            return 0;
        }
        i = read_candidate(d, f, &cand, &checksum);
        fclose(f);
        if (!i) {
            fclose(idx);
            return 0;
        }
        j = differences(d, &cand, &w, 0);
        if (j < best_n) {
            best_n = j;
            best = n_cand;
            closest = cand;
        }
        ++n_cand;
        if (j == 0) break;
    }
    fclose(idx);
    if (best >= 0 && best_n == 0) {
        if (!load_candidate(d, &closest)) return 0;
        gcs_i_copy_string(d->loaded_name, sizeof d->loaded_name, closest.name);
        d->loaded_for = d->v;
        d->loaded = 1;
        d->c1 = d->model[GCS_H_C1];
        d->eps_max = d->model[GCS_H_EPSMAX];
        d->model[GCS_H_TOTAL] = strcmp(gcs_i_sparam(&d->v, GCS_VR_JOURNAL_FORCE), "total") == 0 ? 1.0 : 0.0;
        d->saturate = strcmp(gcs_i_sparam(&d->v, GCS_VR_CONTACT), "saturate") == 0;
        d->elastic = 0;
        return 1;
    }
    snprintf(d->msg, sizeof d->msg, "no trained surrogate for these damper settings in this FMU's resources (%d "
             "shipped)", n_cand);
    if (best >= 0) {
        gcs_i_append(d, ". Closest shipped surrogate ");
        gcs_i_append(d, closest.name);
        gcs_i_append(d, " differs in: ");
        differences(d, &closest, &w, 1);
    }
    if (strcmp(gcs_i_sparam(&d->v, GCS_VR_BACKEND), "auto") == 0)
        gcs_i_append(d, ". backend 'auto' would fall back to the full model, which the standalone FMU does not contain");
    gcs_i_append(d, ". Ship a surrogate trained for them in the FMU (docs/standalone_fmu.md) or use ErsfdDamper.fmu");
    return 0;
}

