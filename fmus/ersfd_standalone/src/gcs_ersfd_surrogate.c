/* The ERSFD surrogate evaluation in C (see gcs_ersfd_surrogate.h).
 *
 * A port of ersfd/surrogate_nb.py (fold_state, _axis_start, _rbf_block and its window sums, _coords,
 * _reduced, _forces_folded, _pmax_folded, _ring_force, eval_all_nb); h_min_nb is in gcs_ersfd_hmin.c.
 * Two changes for speed, none of what is computed: the window sums of an RBF block are reordered (the
 * Python side reorders them too, fastmath: the learnt outputs agree to rounding, tests/standalone check
 * 1e-12 relative), and the axis coordinates are computed once per evaluation and the bosses' cosines once
 * per surrogate (the same values). Everything else follows the Python operations in order.
 */
#include "gcs_ersfd_surrogate.h"

#include <math.h>
#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#endif

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Python's integer modulo (result in [0, n) for n > 0), as numba evaluates `a % n`. */
static long pymod(long a, long n) {
    long r = a % n;
    return r < 0 ? r + n : r;
}

typedef struct {
    double eps, beta, b, phi, speed, mirror, cb, sb;
} Fold;

/* fold_state */
static void fold_state(double x, double y, double vx, double vy, double c1, double gamma, double theta0,
                       Fold* f) {
    double e = sqrt(x * x + y * y);
    double pitch, r, vr, vt;
    f->eps = e / c1;
    f->beta = atan2(y, x);
    if (e > 0.0) {
        f->cb = x / e;
        f->sb = y / e;
    } else {
        f->cb = 1.0;
        f->sb = 0.0;
    }
    pitch = 2.0 * gamma;
    r = f->beta - theta0;
    r -= pitch * floor(r / pitch);
    if (r >= pitch) r -= pitch;
    f->mirror = 1.0;
    f->b = r;
    if (r > gamma) {
        f->b = pitch - r;
        f->mirror = -1.0;
    }
    vr = vx * f->cb + vy * f->sb;
    vt = -vx * f->sb + vy * f->cb;
    f->speed = sqrt(vx * vx + vy * vy);
    f->phi = f->mirror * atan2(vt, vr);
}

/* unfold_vector */
static void unfold_vector(double fr, double ft, const Fold* f, double* ux, double* uy) {
    ft = f->mirror * ft;
    *ux = f->speed * (fr * f->cb - ft * f->sb);
    *uy = f->speed * (fr * f->sb + ft * f->cb);
}

/* _axis_start: first centre index of the window, kernel at it, first ratio. */
static long axis_start(double s, const double* model, int ax, double* g, double* rho) {
    double winv = model[ax + 3];
    long m = (long)model[ax + 4];
    double t = (s - model[ax + 1]) / model[ax + 2];
    double i0 = floor(t + 0.5);
    double f = t - i0;
    *g = exp(-(m + f) * (m + f) * winv);
    *rho = exp((2.0 * (m + f) - 1.0) * winv);
    return (long)i0 - m;
}

#define GCS_MAX_WINDOW 64 /* longest angle-axis window (2 m2 + 1) the packed check accepts */
#define GCS_MAX_ROWS 256  /* most window rows (2 m0 + 1)(2 m1 + 1) the packed check accepts */

/* The evaluation window of an RBF block at (s0, s1, s2) (_rbf_block up to its sums): the rows (i, j) of the
 * window with their kernel product ab = g0_i g1_j and the offset of their angle-axis run, and the
 * angle-axis kernel (_ktuple; zero past the window). A 2-D block (the 2pi damping matrix) has runs of
 * length 1 and kern = {1}. */
typedef struct {
    long n_rows, width, ostride;
    double ab[GCS_MAX_ROWS];
    long base[GCS_MAX_ROWS];
    double kern[GCS_MAX_WINDOW];
} Window;

static void block_window(const double* model, int blk, double s0, double s1, double s2, Window* W) {
    const int a0 = blk, a1 = blk + GCS_AXIS, a2 = blk + 2 * GCS_AXIS;
    const long n0 = (long)model[a0], n1 = (long)model[a1], n2 = (long)model[a2];
    const long m0 = (long)model[a0 + 4], m1 = (long)model[a1 + 4];
    const long m2 = n2 == 1 ? 0 : (long)model[a2 + 4];
    const double q0 = model[a0 + 5], q1 = model[a1 + 5], q2 = model[a2 + 5];
    const long n2p = n2 == 1 ? 1 : n2 + 2 * m2 + 1;
    const long w2 = 2 * m2 + 1;
    double g0, r0, g1s, r1s;
    long f0 = axis_start(s0, model, a0, &g0, &r0);
    long f1s = axis_start(s1, model, a1, &g1s, &r1s);
    long f2 = 0, i, j, k, i_c, j_c, n = 0;
    W->ostride = n0 * n1 * n2p;
    if (n2 == 1) {
        W->kern[0] = 1.0;
        W->width = 1;
    } else {
        double g2, r2;
        f2 = axis_start(s2, model, a2, &g2, &r2) + m2; /* padded index of the window start */
        for (k = 0; k < w2; ++k) {
            W->kern[k] = g2;
            g2 *= r2;
            r2 *= q2;
        }
        for (; k < GCS_MAX_WINDOW; ++k) W->kern[k] = 0.0;
        W->width = w2 <= 8 ? 8 : w2;
    }
    i_c = pymod(f0, n0);
    for (i = 0; i < 2 * m0 + 1; ++i) {
        double g1 = g1s, r1 = r1s;
        j_c = pymod(f1s, n1);
        for (j = 0; j < 2 * m1 + 1; ++j) {
            W->ab[n] = g0 * g1;
            W->base[n] = (i_c * n1 + j_c) * n2p + f2;
            ++n;
            g1 *= r1;
            r1 *= q1;
            if (++j_c == n1) j_c = 0;
        }
        g0 *= r0;
        r0 *= q0;
        if (++i_c == n0) i_c = 0;
    }
    W->n_rows = n;
}

/* One output of a block: sum over the rows of ab * sum_k kern_k w[base + k], with w the output's weights.
 * Accumulated as V[k] = sum_rows ab w[base + k], then sum_k kern_k V[k]: a reordering of _rbf_block's sum
 * (its Python side reorders it too, fastmath), with no dependency chain along the angle window. Windows up
 * to 8 long read 8 weights; those past the window meet kern = 0 (the packed array ends with zeros, so the
 * reads stay inside it). */
static double contract(const double* w, const Window* W) {
    long r, k;
    if (W->width == 8) {
#if defined(__SSE2__) || defined(_M_X64)
        /* two sets of accumulators (even and odd rows): the adds of one set wait for each other, so two
         * sets keep twice as many in flight */
        __m128d v0 = _mm_setzero_pd(), v1 = v0, v2 = v0, v3 = v0, u0 = v0, u1 = v0, u2 = v0, u3 = v0, t;
        double out[2];
        for (r = 0; r + 1 < W->n_rows; r += 2) {
            const double* p = w + W->base[r];
            const double* q = w + W->base[r + 1];
            const __m128d g = _mm_set1_pd(W->ab[r]), h = _mm_set1_pd(W->ab[r + 1]);
            v0 = _mm_add_pd(v0, _mm_mul_pd(g, _mm_loadu_pd(p)));
            v1 = _mm_add_pd(v1, _mm_mul_pd(g, _mm_loadu_pd(p + 2)));
            v2 = _mm_add_pd(v2, _mm_mul_pd(g, _mm_loadu_pd(p + 4)));
            v3 = _mm_add_pd(v3, _mm_mul_pd(g, _mm_loadu_pd(p + 6)));
            u0 = _mm_add_pd(u0, _mm_mul_pd(h, _mm_loadu_pd(q)));
            u1 = _mm_add_pd(u1, _mm_mul_pd(h, _mm_loadu_pd(q + 2)));
            u2 = _mm_add_pd(u2, _mm_mul_pd(h, _mm_loadu_pd(q + 4)));
            u3 = _mm_add_pd(u3, _mm_mul_pd(h, _mm_loadu_pd(q + 6)));
        }
        if (r < W->n_rows) {
            const double* p = w + W->base[r];
            const __m128d g = _mm_set1_pd(W->ab[r]);
            v0 = _mm_add_pd(v0, _mm_mul_pd(g, _mm_loadu_pd(p)));
            v1 = _mm_add_pd(v1, _mm_mul_pd(g, _mm_loadu_pd(p + 2)));
            v2 = _mm_add_pd(v2, _mm_mul_pd(g, _mm_loadu_pd(p + 4)));
            v3 = _mm_add_pd(v3, _mm_mul_pd(g, _mm_loadu_pd(p + 6)));
        }
        v0 = _mm_add_pd(v0, u0);
        v1 = _mm_add_pd(v1, u1);
        v2 = _mm_add_pd(v2, u2);
        v3 = _mm_add_pd(v3, u3);
        t = _mm_add_pd(_mm_add_pd(_mm_mul_pd(v0, _mm_loadu_pd(W->kern)), _mm_mul_pd(v1, _mm_loadu_pd(W->kern + 2))),
                       _mm_add_pd(_mm_mul_pd(v2, _mm_loadu_pd(W->kern + 4)), _mm_mul_pd(v3, _mm_loadu_pd(W->kern + 6))));
        _mm_storeu_pd(out, t);
        return out[0] + out[1];
#else
        double v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        for (r = 0; r < W->n_rows; ++r) {
            const double* p = w + W->base[r];
            const double ab = W->ab[r];
            for (k = 0; k < 8; ++k) v[k] += ab * p[k];
        }
        return (v[0] * W->kern[0] + v[1] * W->kern[1]) + (v[2] * W->kern[2] + v[3] * W->kern[3]) +
               ((v[4] * W->kern[4] + v[5] * W->kern[5]) + (v[6] * W->kern[6] + v[7] * W->kern[7]));
#endif
    }
    if (W->width == 1) { /* _contract2d */
        double acc = 0.0;
        for (r = 0; r < W->n_rows; ++r) acc += W->ab[r] * w[W->base[r]];
        return acc;
    }
    {
        double v[GCS_MAX_WINDOW], acc = 0.0;
        for (k = 0; k < W->width; ++k) v[k] = 0.0;
        for (r = 0; r < W->n_rows; ++r) {
            const double* p = w + W->base[r];
            const double ab = W->ab[r];
            for (k = 0; k < W->width; ++k) v[k] += ab * p[k];
        }
        for (k = 0; k < W->width; ++k) acc += W->kern[k] * v[k];
        return acc;
    }
}

/* The weights of output o of the block at blk. */
static const double* block_weights(const double* model, int blk, long o, const Window* W) {
    return model + (long)model[blk + 3 * GCS_AXIS + 1] + o * W->ostride;
}

/* Do two blocks share their axes and windows (then one Window serves both)? */
static int same_axes(const double* model, int a, int b) {
    int i;
    for (i = 0; i < 3 * GCS_AXIS; ++i)
        if (model[a + i] != model[b + i]) return 0;
    return 1;
}

/* Paired weights (gcs_pairs_prepare): a 3-D block with angle windows up to 8 long and an even number of
 * outputs also gets its weights with two outputs side by side, entry 2 p + t = weight p of output 2 q + t
 * (q-th pair), 8 zero positions after each pair's ostride ones. A window row of a pair is then 16
 * consecutive doubles (two cache lines) instead of 8 in each of two places. */
static long block_pairs_size(const double* model, int blk) {
    const long n0 = (long)model[blk], n1 = (long)model[blk + GCS_AXIS], n2 = (long)model[blk + 2 * GCS_AXIS];
    const long m2 = (long)model[blk + 2 * GCS_AXIS + 4], n_out = (long)model[blk + 3 * GCS_AXIS];
    if (n2 == 1 || 2 * m2 + 1 > 8 || n_out % 2) return 0;
    return (n_out / 2) * 2 * (n0 * n1 * (n2 + 2 * m2 + 1) + 8);
}

size_t gcs_pairs_size(const double* model) {
    return (size_t)(block_pairs_size(model, GCS_H_FBLK) + block_pairs_size(model, GCS_H_PBLK));
}

void gcs_pairs_prepare(const double* model, double* pairs) {
    static const int blocks[2] = {GCS_H_FBLK, GCS_H_PBLK};
    int bi;
    for (bi = 0; bi < 2; ++bi) {
        const int blk = blocks[bi];
        const long size = block_pairs_size(model, blk);
        long n_out, ostride, off, q, t, p;
        if (!size) continue;
        n_out = (long)model[blk + 3 * GCS_AXIS];
        off = (long)model[blk + 3 * GCS_AXIS + 1];
        ostride = size / n_out - 8;
        for (q = 0; q < n_out / 2; ++q)
            for (t = 0; t < 2; ++t)
                for (p = 0; p < ostride + 8; ++p)
                    pairs[q * 2 * (ostride + 8) + 2 * p + t] = p < ostride ? model[off + (2 * q + t) * ostride + p] : 0.0;
        pairs += size;
    }
}

/* Outputs 2 q, 2 q + 1 of a block from its paired weights wp (window width 8): the sum of contract(), the
 * angle-window accumulators V[k] holding both outputs. */
static void contract_pair(const double* wp, const Window* W, double out[2]) {
#if defined(__SSE2__) || defined(_M_X64)
    __m128d a0 = _mm_setzero_pd(), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0, t;
    const double* k = W->kern;
    long r;
    for (r = 0; r < W->n_rows; ++r) {
        const double* p = wp + 2 * W->base[r];
        const __m128d g = _mm_set1_pd(W->ab[r]);
        a0 = _mm_add_pd(a0, _mm_mul_pd(g, _mm_loadu_pd(p)));
        a1 = _mm_add_pd(a1, _mm_mul_pd(g, _mm_loadu_pd(p + 2)));
        a2 = _mm_add_pd(a2, _mm_mul_pd(g, _mm_loadu_pd(p + 4)));
        a3 = _mm_add_pd(a3, _mm_mul_pd(g, _mm_loadu_pd(p + 6)));
        a4 = _mm_add_pd(a4, _mm_mul_pd(g, _mm_loadu_pd(p + 8)));
        a5 = _mm_add_pd(a5, _mm_mul_pd(g, _mm_loadu_pd(p + 10)));
        a6 = _mm_add_pd(a6, _mm_mul_pd(g, _mm_loadu_pd(p + 12)));
        a7 = _mm_add_pd(a7, _mm_mul_pd(g, _mm_loadu_pd(p + 14)));
    }
    t = _mm_add_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(a0, _mm_set1_pd(k[0])), _mm_mul_pd(a1, _mm_set1_pd(k[1]))),
                              _mm_add_pd(_mm_mul_pd(a2, _mm_set1_pd(k[2])), _mm_mul_pd(a3, _mm_set1_pd(k[3])))),
                   _mm_add_pd(_mm_add_pd(_mm_mul_pd(a4, _mm_set1_pd(k[4])), _mm_mul_pd(a5, _mm_set1_pd(k[5]))),
                              _mm_add_pd(_mm_mul_pd(a6, _mm_set1_pd(k[6])), _mm_mul_pd(a7, _mm_set1_pd(k[7])))));
    _mm_storeu_pd(out, t);
#else
    double v[16] = {0};
    long r, j;
    for (r = 0; r < W->n_rows; ++r) {
        const double* p = wp + 2 * W->base[r];
        const double ab = W->ab[r];
        for (j = 0; j < 16; ++j) v[j] += ab * p[j];
    }
    out[0] = out[1] = 0.0;
    for (j = 0; j < 8; ++j) {
        out[0] += W->kern[j] * v[2 * j];
        out[1] += W->kern[j] * v[2 * j + 1];
    }
#endif
}

/* Outputs 0 .. n - 1 of the block at blk: from its paired weights when it has them, else one by one. */
static void block_outputs(const double* model, int blk, const double* pairs, const Window* W, int n, double* out) {
    int o;
    if (pairs && W->width == 8 && block_pairs_size(model, blk) && n % 2 == 0) {
        const long stride = 2 * (W->ostride + 8);
        for (o = 0; o < n; o += 2) contract_pair(pairs + (o / 2) * stride, W, out + o);
        return;
    }
    for (o = 0; o < n; ++o) out[o] = contract(block_weights(model, blk, o, W), W);
}

/* _coords: axis coordinates of eps and b, and log(1 - eps^2). */
static void coords(double eps, double b, const double* model, double* s0, double* s1, double* lg) {
    const double lp = log1p(eps), lm = log1p(-eps);
    const double a = model[GCS_H_ATANH];
    const double xe = a > 0.0 ? 0.5 * (lp - lm) / a : eps / model[GCS_H_EPSMAX];
    const double xb = b / model[GCS_H_GAMMA];
    *s0 = acos(fmin(1.0, fmax(-1.0, 1.0 - 2.0 * xe))) / M_PI;
    *s1 = acos(fmin(1.0, fmax(-1.0, 1.0 - 2.0 * xb))) / M_PI;
    *lg = lp + lm;
}

/* _forces_folded with n_force = 4: folded-frame forces per unit speed (fr, ft, fo_r, fo_t), from the force
 * block's window (pairs: its paired weights, or NULL). */
static void forces_folded(double lg, double phi, const double* model, const double* pairs, const Window* W,
                          double out[4]) {
    const double gi = exp(model[GCS_H_Q] * lg), go = exp(model[GCS_H_Q + 1] * lg);
    if (model[GCS_H_KIND] == GCS_KIND_LINEAR) {
        const double cp = cos(phi), sp = sin(phi);
        double c[8];
        block_outputs(model, GCS_H_FBLK, pairs, W, 8, c);
        out[0] = -(c[0] * cp + c[1] * sp);
        out[1] = -(c[2] * cp + c[3] * sp);
        out[2] = -(c[4] * cp + c[5] * sp);
        out[3] = -(c[6] * cp + c[7] * sp);
    } else {
        block_outputs(model, GCS_H_FBLK, pairs, W, 4, out);
    }
    out[0] *= gi;
    out[1] *= gi;
    out[2] *= go;
    out[3] *= go;
}

/* _pmax_folded: peak pressures per unit speed, from the pressure block's window. */
static void pmax_folded(double lg, const double* model, const double* pairs, const Window* W, double* pin,
                        double* pout) {
    double p[2];
    block_outputs(model, GCS_H_PBLK, pairs, W, 2, p);
    *pin = p[0] * exp(model[GCS_H_Q + 2] * lg);
    *pout = p[1] * exp(model[GCS_H_Q + 3] * lg);
}

void gcs_boss_table(const double* model, double* boss_cs) {
    const long nb = (long)model[GCS_H_NBOSS];
    long i;
    for (i = 0; i < nb; ++i) {
        const double th = model[GCS_H_THETA0] + 2.0 * model[GCS_H_GAMMA] * (double)i;
        boss_cs[2 * i] = cos(th);
        boss_cs[2 * i + 1] = sin(th);
    }
}

/* _ring_force: -k sum_k delta_k (cos theta_k, sin theta_k), N (the angles' cosines and sines from
 * gcs_boss_table: the same values _ring_force computes at every call). */
static void ring_force(double x, double y, const double* model, const double* boss_cs, double* fx, double* fy) {
    const double k = model[GCS_H_RINGK];
    const long nb = (long)model[GCS_H_NBOSS];
    long i;
    *fx = 0.0;
    *fy = 0.0;
    for (i = 0; i < nb; ++i) {
        const double c = boss_cs[2 * i], s = boss_cs[2 * i + 1];
        const double d = x * c + y * s;
        if (d > 0.0) {
            *fx -= k * d * c;
            *fy -= k * d * s;
        }
    }
}

void gcs_eval_all(double x, double y, double vx, double vy, const double* model, const double* boss_cs,
                  const double* pairs, GcsSurrogateResult* out) {
    const double emax = model[GCS_H_EPSMAX];
    double fx = 0.0, fy = 0.0, ox = 0.0, oy = 0.0, pin = 0.0, pout = 0.0, rx, ry;
    int sat = 0;
    Fold f;
    fold_state(x, y, vx, vy, model[GCS_H_C1], model[GCS_H_GAMMA], model[GCS_H_THETA0], &f);
    if (f.eps > emax) { /* _reduced: clamp radially onto eps_max */
        const double s = emax / f.eps;
        x *= s;
        y *= s;
        f.eps = emax;
        sat = 1;
    }
    if (f.speed > 0.0) {
        double ff[4], s0, s1, lg;
        Window wf, wp;
        const Window* pw = &wf;
        coords(f.eps, f.b, model, &s0, &s1, &lg);
        /* the linear (2pi) force block has no angle axis: its window does not depend on phi */
        block_window(model, GCS_H_FBLK, s0, s1, model[GCS_H_KIND] == GCS_KIND_LINEAR ? 0.0 : f.phi, &wf);
        if (!same_axes(model, GCS_H_FBLK, GCS_H_PBLK)) {
            block_window(model, GCS_H_PBLK, s0, s1, f.phi, &wp);
            pw = &wp;
        }
        forces_folded(lg, f.phi, model, pairs, &wf, ff);
        unfold_vector(ff[0], ff[1], &f, &fx, &fy);
        unfold_vector(ff[2], ff[3], &f, &ox, &oy);
        pmax_folded(lg, model, pairs ? pairs + block_pairs_size(model, GCS_H_FBLK) : NULL, pw, &pin, &pout);
        pin = f.speed * (pin > 0.0 ? pin : 0.0);
        pout = f.speed * (pout > 0.0 ? pout : 0.0);
    }
    ring_force(x, y, model, boss_cs, &rx, &ry);
    if (model[GCS_H_TOTAL] > 0.0) {
        fx += ox + rx;
        fy += oy + ry;
    }
    out->Fx = fx;
    out->Fy = fy;
    out->eps = f.eps;
    out->beta = f.beta; /* atan2(y, x) of the unclamped position, as eval_all_nb's beta */
    out->p_max_inner = pin;
    out->p_max_outer = pout;
    out->Fx_outer = ox;
    out->Fy_outer = oy;
    out->Fx_ring = rx;
    out->Fy_ring = ry;
    out->saturated = sat ? 1.0 : 0.0;
    out->x_used = x;
    out->y_used = y;
}

/* A non-negative integer stored as a double (the descriptors of the packed arrays). */
static int is_count(double v, double lo, double hi) { return v >= lo && v <= hi && v == floor(v); }

const char* gcs_packed_problem(const double* model, size_t n) {
    static const int blocks[2] = {GCS_H_FBLK, GCS_H_PBLK};
    int bi, d;
    if (n < GCS_HEADER) return "shorter than its header";
    if (model[GCS_H_FORMAT] != GCS_PACKED_FORMAT) return "packed format is not 1";
    if (model[GCS_H_KIND] != GCS_KIND_HOMOGENEOUS && model[GCS_H_KIND] != GCS_KIND_LINEAR)
        return "unknown surrogate kind";
    if (!(model[GCS_H_C1] > 0.0) || !(model[GCS_H_GAMMA] > 0.0) || !(model[GCS_H_EPSMAX] > 0.0) ||
        !(model[GCS_H_EPSMAX] < 1.0) || !isfinite(model[GCS_H_THETA0]) || !isfinite(model[GCS_H_RINGK]))
        return "geometry slots out of range";
    if (!is_count(model[GCS_H_NBOSS], 2, 4096)) return "n_boss slot out of range";
    for (d = 0; d < 4; ++d)
        if (!isfinite(model[GCS_H_Q + d])) return "normalisation exponents not finite";
    for (bi = 0; bi < 2; ++bi) {
        const int blk = blocks[bi];
        double need;
        long n_axis[3], m_axis[3], n2p, n_out, off;
        for (d = 0; d < 3; ++d) {
            const double* a = model + blk + GCS_AXIS * d;
            if (!is_count(a[0], 1, 1e6) || !is_count(a[4], 0, 1e6) || !isfinite(a[1]) || !isfinite(a[2]) ||
                a[2] == 0.0 || !isfinite(a[3]) || !isfinite(a[5]))
                return "axis descriptor out of range";
            n_axis[d] = (long)a[0];
            m_axis[d] = (long)a[4];
        }
        if (n_axis[2] == 1) {
            n2p = 1;
        } else {
            if (2 * m_axis[2] + 1 > GCS_MAX_WINDOW) return "angle window longer than 64";
            n2p = n_axis[2] + 2 * m_axis[2] + 1;
        }
        if ((2 * m_axis[0] + 1) * (2 * m_axis[1] + 1) > GCS_MAX_ROWS) return "window with more than 256 rows";
        if (!is_count(model[blk + 3 * GCS_AXIS], 1, 64) || !is_count(model[blk + 3 * GCS_AXIS + 1], GCS_HEADER, 1e12))
            return "block descriptor out of range";
        n_out = (long)model[blk + 3 * GCS_AXIS];
        off = (long)model[blk + 3 * GCS_AXIS + 1];
        if (blk == GCS_H_FBLK && n_out < (model[GCS_H_KIND] == GCS_KIND_LINEAR ? 8 : 4))
            return "force block has too few outputs";
        if (blk == GCS_H_PBLK && n_out < 2) return "pressure block has too few outputs";
        need = (double)off + (double)n_out * (double)n_axis[0] * (double)n_axis[1] * (double)n2p;
        if (need > (double)n) return "block weights run past the end of the array";
        if (need + 8.0 > (double)n) return "no zero padding after the weights (ERSFDSurrogate.packed() adds it)";
    }
    return 0;
}

#ifdef GCS_KERNEL_TEST_API
/* For the tests only (built with -DGCS_KERNEL_TEST_API, never in the FMU): gcs_eval_all and gcs_h_min
 * over the rows [x, y, vx, vy] of X; out has n rows of 14: the 13 values of eval_all_nb, then h_min.
 * table from gcs_h_min_prepare, pairs from gcs_pairs_prepare (or NULL), work of 6 n_boss doubles. */
void gcs_eval_many(const double* X, size_t n, const double* model, const double* geo, const double* table,
                   const double* pairs, double* work, double* out) {
    double boss_cs[2 * 4096];
    size_t i;
    gcs_boss_table(model, boss_cs);
    for (i = 0; i < n; ++i) {
        GcsSurrogateResult r;
        double* o = out + 14 * i;
        gcs_eval_all(X[4 * i], X[4 * i + 1], X[4 * i + 2], X[4 * i + 3], model, boss_cs, pairs, &r);
        o[0] = r.Fx;
        o[1] = r.Fy;
        o[2] = r.eps;
        o[3] = r.beta;
        o[4] = r.p_max_inner;
        o[5] = r.p_max_outer;
        o[6] = r.Fx_outer;
        o[7] = r.Fy_outer;
        o[8] = r.Fx_ring;
        o[9] = r.Fy_ring;
        o[10] = r.saturated;
        o[11] = r.x_used;
        o[12] = r.y_used;
        o[13] = gcs_h_min(r.x_used, r.y_used, geo, table, work);
    }
}
#endif
