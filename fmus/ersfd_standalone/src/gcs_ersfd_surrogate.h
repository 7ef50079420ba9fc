/* The ERSFD surrogate evaluation in C: a port of ersfd.surrogate_nb (eval_all_nb, h_min_nb).
 *
 * Inputs are the two float64 arrays that the Python package builds:
 *   model: ERSFDSurrogate.packed()  (header of GCS_HEADER slots + RBF weights, layout in
 *          ersfd/surrogate_nb.py; this file reads format GCS_PACKED_FORMAT only),
 *   geo:   the full model's grid geometry used by h_min_nb (ERSFDSurrogate._geometry()).
 * Units are SI: x, y (m), vx, vy (m/s); forces N, pressures Pa, angles rad.
 *
 * No allocation, no global state, no I/O: every function reads its arguments only (the caller owns the
 * tables made once per surrogate, gcs_boss_table and gcs_h_min_prepare, and h_min's work array).
 */
#ifndef GCS_ERSFD_SURROGATE_H
#define GCS_ERSFD_SURROGATE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Header slots of the packed array (ersfd/surrogate_nb.py, the H_* constants). */
#define GCS_PACKED_FORMAT 1
#define GCS_H_FORMAT 0
#define GCS_H_KIND 1
#define GCS_H_C1 2
#define GCS_H_GAMMA 3
#define GCS_H_THETA0 4
#define GCS_H_EPSMAX 5
#define GCS_H_ATANH 6
#define GCS_H_Q 7
#define GCS_H_TOTAL 11
#define GCS_H_RINGK 12
#define GCS_H_NBOSS 13
#define GCS_H_FBLK 16
#define GCS_H_PBLK 36
#define GCS_AXIS 6
#define GCS_BLOCK 20
#define GCS_HEADER 60
#define GCS_KIND_HOMOGENEOUS 0
#define GCS_KIND_LINEAR 1

/* The 13 outputs of eval_all_nb, in its order. */
typedef struct {
    double Fx, Fy;             /* force on the journal, N (inner film, or total if H_TOTAL) */
    double eps, beta;          /* eccentricity ratio (after clamping), attitude angle (rad) */
    double p_max_inner;        /* Pa */
    double p_max_outer;        /* Pa */
    double Fx_outer, Fy_outer; /* outer film force on the ring, N */
    double Fx_ring, Fy_ring;   /* elastic ring force on the journal, N */
    double saturated;          /* 1.0 when the position was clamped onto eps_max, else 0.0 */
    double x_used, y_used;     /* the (clamped) position the outputs belong to, m */
} GcsSurrogateResult;

/* Check a packed array of n doubles: format, block descriptors, weight ranges inside the array.
 * Returns NULL when it is usable, else a static description of the first problem. */
const char* gcs_packed_problem(const double* model, size_t n);

/* Check a geometry array of n doubles (layout of h_min_nb); NULL when usable. */
const char* gcs_geometry_problem(const double* geo, size_t n);

/* The cosines and sines of the inner boss angles theta0 + 2 gamma k of a packed surrogate, into boss_cs
 * (2 n_boss doubles: cos, sin, cos, sin, ...), once per surrogate for gcs_eval_all. */
void gcs_boss_table(const double* model, double* boss_cs);

/* The surrogate's RBF weights rearranged for speed (two outputs side by side), gcs_pairs_size(model)
 * doubles (0: nothing to rearrange), once per surrogate for gcs_eval_all. */
size_t gcs_pairs_size(const double* model);
void gcs_pairs_prepare(const double* model, double* pairs);

/* eval_all_nb(x, y, vx, vy, model); boss_cs from gcs_boss_table, pairs from gcs_pairs_prepare or NULL (the
 * same values, a little slower). */
void gcs_eval_all(double x, double y, double vx, double vy, const double* model, const double* boss_cs,
                  const double* pairs, GcsSurrogateResult* out);

/* The per-node constants of h_min (1 - cos^2 alpha, cos alpha - cos gamma of every inner and outer node),
 * gcs_h_min_table_size(geo) doubles, once per surrogate. */
size_t gcs_h_min_table_size(const double* geo);
void gcs_h_min_prepare(const double* geo, double* table);

/* h_min_nb(x, y, geo): smallest film thickness over the full model's grid at (x, y), m.
 * table: from gcs_h_min_prepare; work: at least 6 geo[4] (6 n_boss) doubles. */
double gcs_h_min(double x, double y, const double* geo, const double* table, double* work);

#ifdef __cplusplus
}
#endif

#endif
