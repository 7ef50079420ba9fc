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

/* A ring file's identity (from its header): n_a doubles of the packed ring, n_b of the extra block. */
typedef GcsResFile RingFile;

/* The .gcsring format. */
static const GcsFormat FORMAT = {RING_MAGIC, RING_VERSION, RING_N_META, RING_HEADER, RING_INDEX, "elastic ring",
                                 ".gcsring elastic ring file", "ring file format", GCS_RING_HEADER,
                                 GCS_RING_EXTRA_HEADER};

static const char* const NAMES[RING_MATCHED] = {"L", "mu", "h_boss", "c1", "c2", "boss_width", "Rj", "t", "E",
                                                "theta0", "eps_limit", "n_boss", "n_theta", "n_z", "n_per"};
/* The order of the Python FMU's messages (ERSFDParams fields, feed_holes = -1), then the grid and n_per. */
static const int ORDER[13] = {0, 1, 2, 3, 4, 11, 5, 6, 7, 8, 9, -1, 10};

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

/* Load the arrays of the chosen file, checked; 0 with d->msg on failure (the caller unloads). */
static int load_ring(GcsDamper* d, const RingFile* c) {
    const char* problem;
    if (!gcs_res_load(&FORMAT, d->resources, c, &d->host, &d->ring_data, &d->ring_extra, d->msg, sizeof d->msg))
        return 0;
    d->n_ring_data = (size_t)c->n_a;
    d->n_ring_extra = (size_t)c->n_b;
    problem = gcs_ring_problem(d->ring_data, d->n_ring_data, d->ring_extra, d->n_ring_extra);
    if (!problem && (d->ring_data[GCS_RH_C1] != c->meta[3] || d->ring_data[GCS_RH_C2] != c->meta[4] ||
                     d->ring_data[GCS_RH_NB] != c->meta[11] || d->ring_data[GCS_RH_EPSLIM] != c->meta[10]))
        problem = "its arrays do not belong to its parameters";
    if (!problem && 2 * d->ring_data[GCS_RH_N] > GCS_RING_STATE_MAX)
        problem = "more ring nodes than an FMU state holds (256)";
    if (problem) {
        snprintf(d->msg, sizeof d->msg, "resource %s is not a usable elastic ring: %s", c->name, problem);
        return 0;
    }
    d->ring_work = (double*)d->host.alloc(d->host.env, gcs_ring_work_size(d->ring_data, d->ring_extra), sizeof(double));
    if (!d->ring_work) {
        snprintf(d->msg, sizeof d->msg, "out of memory loading %s", c->name);
        return 0;
    }
    gcs_ring_init(&d->ring, d->ring_data, d->ring_extra, d->ring_work, d->v.real[GCS_VR_K_CONTACT],
                  d->v.real[GCS_VR_INTERFERENCE], strcmp(gcs_i_sparam(&d->v, GCS_VR_CONTACT), "saturate") == 0,
                  strcmp(gcs_i_sparam(&d->v, GCS_VR_JOURNAL_FORCE), "total") == 0);
    return 1;
}

int gcs_i_choose_ring(GcsDamper* d) {
    RingFile cand;
    double wanted[RING_MATCHED];
    const char* feed_holes = gcs_i_sparam(&d->v, GCS_VR_FEED_HOLES);
    const double kc = d->v.real[GCS_VR_K_CONTACT], interf = d->v.real[GCS_VR_INTERFERENCE];
    const int n_per = d->v.integer[gcs_var_slot(GCS_VR_N_PER)];
    int i, j;
    GcsResIndex idx;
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
    if (!gcs_res_open(&idx, &FORMAT, d->resources, d->msg, sizeof d->msg)) return 0;
    while ((i = gcs_res_next(&idx, &cand)) > 0) {
        j = differences(d, &cand, wanted, feed_holes, 0, 0);
        if (cand.meta[16] != 1.0 || strcmp(cand.film, "2pi") != 0) j += 100; /* not a ring this binary steps */
        if (gcs_res_closer(&idx, &cand, j)) break;
    }
    gcs_res_close(&idx);
    if (i < 0) return 0;
    if (idx.n_closest == 0) {
        if (!load_ring(d, &idx.closest)) return 0;
        gcs_i_copy_string(d->loaded_name, sizeof d->loaded_name, idx.closest.name);
        d->elastic = 1;
        d->c1 = idx.closest.meta[3];
        d->saturate = d->ring.saturate;
        return 1;
    }
    snprintf(d->msg, sizeof d->msg, "no packed elastic ring for these damper settings in this FMU's resources (%d "
             "shipped)", idx.n);
    if (idx.n_closest > 0) {
        gcs_i_append(d, ". Closest shipped ring ");
        gcs_i_append(d, idx.closest.name);
        gcs_i_append(d, " differs in: ");
        differences(d, &idx.closest, wanted, feed_holes, 1, 0);
        gcs_i_append(d, ". Build the FMU with a ring packed for them: gearcosim build-fmus --ring ");
        differences(d, &idx.closest, wanted, feed_holes, 0, 1);
    }
    gcs_i_append(d, " (docs/standalone_fmu.md), or use ErsfdDamper.fmu");
    return 0;
}
