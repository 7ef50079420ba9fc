/* Internals of the standalone damper shared by gcs_ersfd_damper.c (the instance, evaluation, FMU state), the
 * libraries gcs_ersfd_library.c (the surrogates in the FMU's resources) and gcs_ersfd_ring_library.c (the
 * packed elastic rings), and gcs_ersfd_common.c below them all. Calls go one way: the instance calls the
 * libraries, the libraries the resource reader (gcs_ersfd_resource.h) and the kernels, and each of them
 * gcs_ersfd_common.c. Not part of any interface: the FMI core uses gcs_ersfd_damper.h only. */
#ifndef GCS_ERSFD_INTERNAL_H
#define GCS_ERSFD_INTERNAL_H

#include <stdint.h>

#include "gcs_ersfd_damper.h"
#include "gcs_ersfd_resource.h"
#include "gcs_ersfd_ring.h"

#define GCS_SUR_MAGIC "GCSSUR1"
#define GCS_SUR_VERSION 1u
#define GCS_SUR_HEADER 144
#define GCS_N_META 15
#define GCS_MSG_MAX 4096


/* The instance. */
struct GcsDamper {
    GcsHost host;
    char instance[GCS_NAME_MAX];
    char resources[GCS_PATH_MAX];
    GcsValues v;
    /* the loaded surrogate */
    int loaded;
    GcsValues loaded_for; /* parameter values it was chosen for */
    char loaded_name[GCS_NAME_MAX];
    double* model;
    size_t n_model;
    double* geo;
    size_t n_geo;
    double* work;    /* one allocation: the three arrays below */
    double* boss_cs; /* 2 n_boss: the bosses' cosines and sines (gcs_boss_table) */
    double* hwork;   /* 6 n_boss: h_min's work array */
    double* htable;  /* h_min's per-node constants (gcs_h_min_prepare) */
    double* pairs;   /* the RBF weights two outputs side by side (gcs_pairs_prepare), or NULL */
    double c1, eps_max;
    int saturate;
    /* the loaded elastic ring (ring = "elastic"), instead of a surrogate */
    int elastic;
    double* ring_data; /* ersfd.ring_nb.pack */
    size_t n_ring_data;
    double* ring_extra; /* the extra block (gcs_ersfd_ring.h) */
    size_t n_ring_extra;
    double* ring_work; /* gcs_ring_work_size doubles */
    GcsRing ring;
    double ring_z[GCS_RING_STATE_MAX]; /* the state being stepped */
    int stale; /* an input changed since the outputs were evaluated (direct feedthrough) */
    char msg[GCS_MSG_MAX];
};

/* the bottom (gcs_ersfd_common.c): start values, text of messages into d->msg, parameters */
void gcs_i_start_values(GcsValues* v);
void gcs_i_copy_string(char* dst, size_t cap, const char* src);
/* v as Python's repr (the shortest text that reads back to v; 2 -> "2.0") */
void gcs_i_repr_double(char* buf, size_t cap, double v);
void gcs_i_append(GcsDamper* d, const char* text);
void gcs_i_append_value(GcsDamper* d, double v);
void gcs_i_append_quoted(GcsDamper* d, const char* s);
const char* gcs_i_sparam(const GcsValues* v, unsigned vr);
/* The ERSFDParams and grid requested (L, mu, h_boss, c1, c2, boss_width, Rj, t, E, theta0, eps_limit, n_boss,
 * n_theta, n_z; c1, c2 and the grid resolved) into meta[14]. */
void gcs_i_wanted_meta(const GcsValues* v, double* meta);
int gcs_i_params_equal(const GcsValues* a, const GcsValues* b);
/* Check the parameters the surrogates and the rings share (allowed String values, c1, c2, ring_max_step);
 * 0 with the reason in d->msg. */
int gcs_i_check_common(GcsDamper* d);

/* the libraries: check the parameters and load the surrogate trained for them (gcs_ersfd_library.c) or the
 * elastic ring packed for them (gcs_ersfd_ring_library.c); 0 with the reason in d->msg, and whatever was
 * allocated left for the caller to free (gcs_damper_reset frees it) */
int gcs_i_choose_surrogate(GcsDamper* d);
int gcs_i_choose_ring(GcsDamper* d);

#endif
