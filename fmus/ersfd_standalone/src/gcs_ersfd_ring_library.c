/* The packed elastic rings in the standalone FMU's resources: the index, the .gcsring files, and the choice
 * of the one packed for an instance's parameters (ring = "elastic").
 *
 * Resources. rings.txt lists one file name per line ('#' starts a comment); each file is an elastic ring in
 * the .gcsring format written by gearcosim.builtin.standalone.pack_ring (all little-endian):
 *
 *   0    char[8]   magic "GCSRNG1\0"
 *   8    uint32    file format version (1)
 *   12   uint32    n_meta (19)
 *   16   uint64    n_packed (doubles of ersfd.ring_nb.pack)
 *   24   uint64    n_extra (doubles of the extra block, gcs_ersfd_ring.h)
 *   32   char[16]  film ("2pi")
 *   48   char[16]  feed_holes ("ignore", "ambient")
 *   64   double[n_meta]   L, mu, h_boss, c1, c2, boss_width, Rj, t, E, theta0, eps_limit, n_boss, n_theta,
 *                         n_z, n_per, density, inertia, k_contact, interference (SI; the last two as packed:
 *                         the instance applies its own)
 *        double[n_packed] the packed ring
 *        double[n_extra]  the extra block
 *        uint32    CRC-32 (zlib) of every byte before it
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gcs_config.h"
#include "gcs_ersfd_internal.h"

#define RING_MAGIC "GCSRNG1"
#define RING_VERSION 1u
#define RING_HEADER 64
#define RING_N_META 19
#define RING_INDEX "rings.txt"
#define RING_MATCHED 15 /* meta entries an instance must match: the ERSFDParams, the grid, n_per */

typedef struct {
    char name[GCS_NAME_MAX];
    double meta[RING_N_META];
    char film[16];
    char feed_holes[16];
    uint64_t n_packed, n_extra;
} RingFile;

static const char* const NAMES[RING_MATCHED] = {"L", "mu", "h_boss", "c1", "c2", "boss_width", "Rj", "t", "E",
                                                "theta0", "eps_limit", "n_boss", "n_theta", "n_z", "n_per"};
/* The order of the Python FMU's messages (ERSFDParams fields, feed_holes = -1), then the grid and n_per. */
static const int ORDER[13] = {0, 1, 2, 3, 4, 11, 5, 6, 7, 8, 9, -1, 10};

static int read_ring_header(GcsDamper* d, FILE* f, RingFile* c, uint32_t* checksum) {
    unsigned char head[RING_HEADER], meta[8 * RING_N_META];
    int i;
    if (fread(head, 1, sizeof head, f) != sizeof head || memcmp(head, RING_MAGIC, 8) != 0) {
        snprintf(d->msg, sizeof d->msg, "resource %s is not a .gcsring elastic ring file (bad magic)", c->name);
        return 0;
    }
    if (gcs_i_le_u32(head + 8) != RING_VERSION || gcs_i_le_u32(head + 12) != RING_N_META) {
        snprintf(d->msg, sizeof d->msg,
                 "resource %s has ring file format %u with %u meta values; this binary reads format %u with %d "
                 "(rebuild the FMU: gearcosim build-fmus --force)",
                 c->name, (unsigned)gcs_i_le_u32(head + 8), (unsigned)gcs_i_le_u32(head + 12), RING_VERSION, RING_N_META);
        return 0;
    }
    if (fread(meta, 1, sizeof meta, f) != sizeof meta) {
        snprintf(d->msg, sizeof d->msg, "resource %s is truncated (meta block)", c->name);
        return 0;
    }
    c->n_packed = gcs_i_le_u64(head + 16);
    c->n_extra = gcs_i_le_u64(head + 24);
    memcpy(c->film, head + 32, 16);
    c->film[15] = '\0';
    memcpy(c->feed_holes, head + 48, 16);
    c->feed_holes[15] = '\0';
    for (i = 0; i < RING_N_META; ++i) c->meta[i] = gcs_i_le_double(meta + 8 * i);
    *checksum = gcs_i_crc32_update(gcs_i_crc32_update(0u, head, sizeof head), meta, sizeof meta);
    return 1;
}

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

/* Differences between a ring file and the request (wanted: RING_MATCHED values); appended to d->msg with
 * describe (as "name: file v, requested w"), or as "name=w" with suggest (the build option's value). */
static int differences(GcsDamper* d, const RingFile* c, const double* wanted, const char* feed_holes, int describe,
                       int suggest) {
    int n = 0, k;
    for (k = 0; k < 16; ++k) {
        const int i = k < 13 ? ORDER[k] : (k == 13 ? 12 : 14); /* then the grid (12, 13) and n_per */
        char line[240];
        if (i < 0) {
            if (strcmp(c->feed_holes, feed_holes) == 0) continue;
            if (describe) snprintf(line, sizeof line, "%sfeed_holes: file '%s', requested '%s'", n ? "; " : "", c->feed_holes, feed_holes);
            else snprintf(line, sizeof line, "%sfeed_holes=%s", n ? "," : "", feed_holes);
        } else if (i == 12) {
            if (c->meta[12] == wanted[12] && c->meta[13] == wanted[13]) continue;
            if (describe)
                snprintf(line, sizeof line, "%sgrid: file Grid(n_theta=%.0f, n_z=%.0f), requested Grid(n_theta=%.0f, n_z=%.0f)",
                         n ? "; " : "", c->meta[12], c->meta[13], wanted[12], wanted[13]);
            else snprintf(line, sizeof line, "%sn_theta=%.0f,n_z=%.0f", n ? "," : "", wanted[12], wanted[13]);
        } else {
            if (c->meta[i] == wanted[i]) continue;
            if (describe || suggest) {
                gcs_i_append(d, n ? (describe ? "; " : ",") : "");
                gcs_i_append(d, NAMES[i]);
                gcs_i_append(d, describe ? ": file " : "=");
                if (i == 11 || i == 14) {
                    if (describe) {
                        snprintf(line, sizeof line, "%.0f, requested %.0f", c->meta[i], wanted[i]);
                    } else {
                        snprintf(line, sizeof line, "%.0f", wanted[i]);
                    }
                    gcs_i_append(d, line);
                } else {
                    if (describe) {
                        gcs_i_append_value(d, c->meta[i]);
                        gcs_i_append(d, ", requested ");
                    }
                    gcs_i_append_value(d, wanted[i]);
                }
            }
            ++n;
            continue;
        }
        if (describe || suggest) gcs_i_append(d, line);
        ++n;
    }
    return n;
}

static int refuse_value(GcsDamper* d, const char* text_before, double v, const char* text_after) {
    gcs_i_append(d, text_before);
    gcs_i_append_value(d, v);
    gcs_i_append(d, text_after);
    return 0;
}

/* Load the arrays of the chosen file (re-opened), checked; 0 with d->msg on failure. */
static int load_ring(GcsDamper* d, const RingFile* c) {
    char path[GCS_PATH_MAX + GCS_NAME_MAX];
    unsigned char tail[4];
    uint32_t checksum;
    RingFile again;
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
    if (!read_ring_header(d, f, &again, &checksum)) goto done;
    if (c->n_packed < GCS_RING_HEADER || c->n_packed > 100000000u || c->n_extra < GCS_RING_EXTRA_HEADER ||
        c->n_extra > 100000000u) {
        snprintf(d->msg, sizeof d->msg, "resource %s declares array sizes out of range", c->name);
        goto done;
    }
    d->n_ring_data = (size_t)c->n_packed;
    d->n_ring_extra = (size_t)c->n_extra;
    d->ring_data = (double*)d->host.alloc(d->host.env, d->n_ring_data, sizeof(double));
    d->ring_extra = (double*)d->host.alloc(d->host.env, d->n_ring_extra, sizeof(double));
    if (!d->ring_data || !d->ring_extra) {
        snprintf(d->msg, sizeof d->msg, "out of memory loading %s", c->name);
        goto done;
    }
    if (!read_doubles(f, d->ring_data, c->n_packed, &checksum) || !read_doubles(f, d->ring_extra, c->n_extra, &checksum) ||
        fread(tail, 1, 4, f) != 4) {
        snprintf(d->msg, sizeof d->msg, "resource %s is truncated", c->name);
        goto done;
    }
    if (gcs_i_le_u32(tail) != checksum) {
        snprintf(d->msg, sizeof d->msg, "resource %s is corrupt (checksum mismatch)", c->name);
        goto done;
    }
    problem = gcs_ring_problem(d->ring_data, d->n_ring_data, d->ring_extra, d->n_ring_extra);
    if (!problem && (d->ring_data[GCS_RH_C1] != c->meta[3] || d->ring_data[GCS_RH_C2] != c->meta[4] ||
                     d->ring_data[GCS_RH_NB] != c->meta[11] || d->ring_data[GCS_RH_EPSLIM] != c->meta[10]))
        problem = "its arrays do not belong to its parameters";
    if (!problem && 2 * d->ring_data[GCS_RH_N] > GCS_RING_STATE_MAX)
        problem = "more ring nodes than an FMU state holds (256)";
    if (problem) {
        snprintf(d->msg, sizeof d->msg, "resource %s is not a usable elastic ring: %s", c->name, problem);
        goto done;
    }
    d->ring_work = (double*)d->host.alloc(d->host.env, gcs_ring_work_size(d->ring_data, d->ring_extra), sizeof(double));
    if (!d->ring_work) {
        snprintf(d->msg, sizeof d->msg, "out of memory loading %s", c->name);
        goto done;
    }
    gcs_ring_init(&d->ring, d->ring_data, d->ring_extra, d->ring_work, d->v.real[GCS_VR_K_CONTACT],
                  d->v.real[GCS_VR_INTERFERENCE], strcmp(gcs_i_sparam(&d->v, GCS_VR_CONTACT), "saturate") == 0,
                  strcmp(gcs_i_sparam(&d->v, GCS_VR_JOURNAL_FORCE), "total") == 0);
    ok = 1;
done:
    fclose(f);
    if (!ok) gcs_i_unload(d);
    return ok;
}

int gcs_i_choose_ring(GcsDamper* d) {
    char path[GCS_PATH_MAX + GCS_NAME_MAX], line[GCS_NAME_MAX + 2];
    RingFile cand, closest;
    double wanted[RING_MATCHED];
    const char* feed_holes = gcs_i_sparam(&d->v, GCS_VR_FEED_HOLES);
    const double kc = d->v.real[GCS_VR_K_CONTACT], interf = d->v.real[GCS_VR_INTERFERENCE];
    const int n_per = d->v.integer[gcs_var_slot(GCS_VR_N_PER)];
    int n_cand = 0, best = -1, best_n = 1 << 30, i, j;
    FILE* idx;
    d->msg[0] = '\0';
    /* as ersfd_damper_slave.make_damper, ElasticRingParams and ElasticERSFD check them */
    if (strcmp(gcs_i_sparam(&d->v, GCS_VR_BACKEND), "surrogate") == 0) {
        gcs_i_append(d, "ring = 'elastic' has no surrogate (it runs its exact compiled model, docs/ersfd.md): set backend = "
                        "'auto' or 'full', or ring = 'kinematic' for the source's ring and its surrogate");
        return 0;
    }
    if (!(isfinite(kc) && kc > 0)) return refuse_value(d, "parameter k_contact = ", kc, " N/m must be a finite number > 0");
    if (!(isfinite(interf) && interf >= 0))
        return refuse_value(d, "parameter interference = ", interf, " m must be a finite number >= 0");
    if (!(n_per >= 1 && n_per <= 8)) {
        snprintf(d->msg, sizeof d->msg, "parameter n_per = %d (ring nodes per boss gap) must be an integer in [1, 8]", n_per);
        return 0;
    }
    if (strcmp(gcs_i_sparam(&d->v, GCS_VR_FILM), "2pi") != 0) {
        gcs_i_append(d, "the elastic ring takes film '2pi' only; got ");
        gcs_i_append_quoted(d, gcs_i_sparam(&d->v, GCS_VR_FILM));
        gcs_i_append(d, " (with a clipped pressure some states have no ring rate that balances the films: see the "
                        "module ersfd.ring_films)");
        return 0;
    }
    if (!d->v.boolean[GCS_BOOL_RING_INERTIA]) {
        gcs_i_append(d, "parameter ring_inertia = false (the massless ring) is not in the standalone FMU, which steps "
                        "the ring with its mass only; set ring_inertia = true, or use ErsfdDamper.fmu for the massless ring");
        return 0;
    }
    gcs_i_wanted_meta(&d->v, wanted);
    wanted[14] = (double)n_per;
    gcs_i_resource_path(d, RING_INDEX, path, sizeof path);
    idx = fopen(path, "r");
    if (!idx) {
        snprintf(d->msg, sizeof d->msg, "cannot open the elastic ring index %.2048s (is the FMU's resources folder there?)",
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
            snprintf(d->msg, sizeof d->msg, "the elastic ring index lists %.2048s, which cannot be opened", path);
            return 0;
        }
        i = read_ring_header(d, f, &cand, &checksum);
        fclose(f);
        if (!i) {
            fclose(idx);
            return 0;
        }
        j = differences(d, &cand, wanted, feed_holes, 0, 0);
        if (cand.meta[16] != 1.0 || strcmp(cand.film, "2pi") != 0) j += 100; /* not a ring this binary steps */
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
        if (!load_ring(d, &closest)) return 0;
        gcs_i_copy_string(d->loaded_name, sizeof d->loaded_name, closest.name);
        d->loaded_for = d->v;
        d->loaded = 1;
        d->elastic = 1;
        d->c1 = closest.meta[3];
        d->saturate = d->ring.saturate;
        return 1;
    }
    snprintf(d->msg, sizeof d->msg, "no packed elastic ring for these damper settings in this FMU's resources (%d "
             "shipped)", n_cand);
    if (best >= 0) {
        gcs_i_append(d, ". Closest shipped ring ");
        gcs_i_append(d, closest.name);
        gcs_i_append(d, " differs in: ");
        differences(d, &closest, wanted, feed_holes, 1, 0);
        gcs_i_append(d, ". Build the FMU with a ring packed for them: gearcosim build-fmus --ring ");
        differences(d, &closest, wanted, feed_holes, 0, 1);
    }
    gcs_i_append(d, " (docs/standalone_fmu.md), or use ErsfdDamper.fmu");
    return 0;
}
