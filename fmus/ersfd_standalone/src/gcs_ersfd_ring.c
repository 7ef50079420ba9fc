/* The elastic ring in C (see gcs_ersfd_ring.h): ports of ersfd.ring_nb._rate, ring_films.film_response_one,
 * film_response_modes, film_matrices, solve_dense, reynolds.film_operator, cubed_ratio, and of
 * elastic_ring.ElasticERSFD.rate / rate_bound / cheap_rate_bound / static_ring, ring_dynamics.advance,
 * rk4_step, ring_step and ring_unit.hermite_journal, operation for operation where the Python writes loops
 * (the numpy products are summed in index order here). */
#include "gcs_ersfd_ring.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#define GAMMA_SDIRK (1.0 - 1.0 / sqrt(2.0))

/* ------------------------------------------------------------------ layout */
static const double* arr(const double* data, int k) { return data + (size_t)data[GCS_RH_OFF + k]; }

static size_t expected_size(const double* d, size_t* sizes) {
    const size_t n = (size_t)d[GCS_RH_N], nb = (size_t)d[GCS_RH_NB];
    const size_t N1 = (size_t)d[GCS_RH_NCAV1] * (size_t)d[GCS_RH_NI1], N1m = (size_t)d[GCS_RH_NCAV1] * ((size_t)d[GCS_RH_NI1] + 1);
    const size_t N2 = (size_t)d[GCS_RH_NCAV2] * (size_t)d[GCS_RH_NI2], N2m = (size_t)d[GCS_RH_NCAV2] * ((size_t)d[GCS_RH_NI2] + 1);
    const size_t N1e = 2 * (size_t)d[GCS_RH_NCAV1], N2e = 2 * (size_t)d[GCS_RH_NCAV2];
    const size_t m1 = (size_t)d[GCS_RH_M1], m2 = (size_t)d[GCS_RH_M2];
    const size_t s[GCS_RING_N_ARRAYS] = {N1 * n, N1m * n, N1e * n, N2 * n, N2m * n, N2e * n, N1, N1, N1m, N1m,
                                         N1e, N1e, m1, m1, m1, m2, m2, m2, N1, N1, n * n, n * n, nb, nb, nb, nb};
    size_t total = GCS_RING_HEADER;
    int k;
    for (k = 0; k < GCS_RING_N_ARRAYS; ++k) {
        sizes[k] = s[k];
        total += s[k];
    }
    return total;
}

static int is_count(double v, double lo, double hi) { return v >= lo && v <= hi && v == floor(v); }

const char* gcs_ring_problem(const double* d, size_t n_data, const double* x, size_t n_extra) {
    size_t sizes[GCS_RING_N_ARRAYS], at = GCS_RING_HEADER, n, nb;
    int k;
    if (n_data < GCS_RING_HEADER || d[GCS_RH_FORMAT] != GCS_RING_FORMAT) return "not a packed ring of format 1";
    if (!is_count(d[GCS_RH_N], 2, 4096) || !is_count(d[GCS_RH_NB], 1, 256) || !is_count(d[GCS_RH_NCAV1], 1, 4096) ||
        !is_count(d[GCS_RH_NI1], 1, 4096) || !is_count(d[GCS_RH_NCAV2], 1, 4096) || !is_count(d[GCS_RH_NI2], 1, 4096) ||
        !is_count(d[GCS_RH_M1], 1, 1024) || !is_count(d[GCS_RH_M2], 1, 1024))
        return "sizes out of range";
    if (expected_size(d, sizes) != n_data) return "its size does not match its header";
    for (k = 0; k < GCS_RING_N_ARRAYS; ++k) {
        if (d[GCS_RH_OFF + k] != (double)at) return "its array offsets do not match its header";
        at += sizes[k];
    }
    n = (size_t)d[GCS_RH_N];
    nb = (size_t)d[GCS_RH_NB];
    for (k = 0; k < (int)nb; ++k) {
        const double a = arr(d, 24)[k], b = arr(d, 25)[k];
        if (!is_count(a, 0, (double)n - 1) || !is_count(b, 0, (double)n - 1)) return "boss node index out of range";
    }
    if (!(d[GCS_RH_C1] > 0 && d[GCS_RH_C2] > 0)) return "clearances must be > 0";
    if (n_extra < GCS_RING_EXTRA_HEADER || x[GCS_RX_FORMAT] != GCS_RING_EXTRA_FORMAT) return "extra block of another format";
    if (!is_count(x[GCS_RX_NZ1], 1, d[GCS_RH_N] * d[GCS_RH_N]) || !is_count(x[GCS_RX_NZ2], 1, d[GCS_RH_N] * d[GCS_RH_N]) ||
        x[GCS_RX_NCAV] != d[GCS_RH_NCAV1] + d[GCS_RH_NCAV2] || x[GCS_RX_NCAV] > 512)
        return "extra block sizes out of range";
    {
        const size_t need = GCS_RING_EXTRA_HEADER + (size_t)d[GCS_RH_M1] * (size_t)x[GCS_RX_NZ1] +
                            (size_t)d[GCS_RH_M2] * (size_t)x[GCS_RX_NZ2] + 2 * sizes[3] / n +
                            (size_t)x[GCS_RX_NCAV] * n * n + n * n;
        if (need != n_extra) return "the extra block's size does not match its header";
    }
    return NULL;
}

/* Work layout: one list of (pointer, size) used by both gcs_ring_work_size and gcs_ring_init. */
#define N_WORK 58
static void work_sizes(const GcsRing* R, size_t* s) {
    const size_t n = (size_t)R->n, ns = 2 * n, Nmax = (size_t)(R->N1 > R->N2 ? R->N1 : R->N2);
    const size_t mmax = (size_t)(R->m1 > R->m2 ? R->m1 : R->m2);
    const size_t t[N_WORK] = {
        (size_t)R->N1, (size_t)R->N1m, (size_t)R->N1e, (size_t)R->N2, (size_t)R->N2m, (size_t)R->N2e, /* h */
        (size_t)R->N1, (size_t)R->N2, Nmax, Nmax, Nmax, Nmax, Nmax * mmax, Nmax * mmax, Nmax,          /* G, op */
        (size_t)R->m1 * R->N1, (size_t)R->m2 * R->N2, (size_t)R->N1, (size_t)R->N2,                    /* X, z */
        n, n, (size_t)R->nb, (size_t)R->nb,                                                            /* q .. */
        (n + 1) * R->N1, n * R->N2, (n + 1) * R->m1 * R->N1, n * R->m2 * R->N2, (n + 1) * R->N1, n * R->N2,
        n * n, n * n, n * n, n * n, n * n, ns, ns,                                 /* D, Kt, MK, S, S2, eig */
        ns, ns, ns, ns, ns, ns, (size_t)R->ncav, ns, ns, ns, ns, ns, ns, ns, ns, ns * ns, ns * ns, /* steps */
        ns * ns, ns, ns, ns, ns};
    memcpy(s, t, sizeof t);
}

static void bind_work(GcsRing* R, double* w, size_t* total) {
    double** p[N_WORK] = {&R->h1, &R->h1m, &R->h1e, &R->h2, &R->h2m, &R->h2e, &R->G1, &R->G2, &R->lo, &R->up,
                          &R->dg0, &R->h3, &R->cp, &R->dp, &R->inv, &R->X1, &R->X2, &R->zi, &R->zo, &R->q,
                          &R->tmp_n, &R->fin, &R->fout, &R->G1L, &R->G2L, &R->X1L, &R->X2L, &R->Z1, &R->Z2,
                          &R->D, &R->Kt, &R->MK, &R->S, &R->S2, &R->ediag, &R->eoff, &R->k1, &R->k2, &R->k3,
                          &R->k4, &R->zw, &R->zs, &R->hmin, &R->base, &R->zc, &R->g, &R->zt, &R->gt, &R->dz,
                          &R->rate_c, &R->rate_t, &R->jac_c, &R->jac_t, &R->A, &R->rhs, &R->stage0, &R->guess,
                          &R->zg};
    size_t s[N_WORK], at = 0;
    int k;
    work_sizes(R, s);
    for (k = 0; k < N_WORK; ++k) {
        if (w) *p[k] = w + at;
        at += s[k];
    }
    *total = at;
}

static void read_sizes(GcsRing* R, const double* d, const double* x) {
    R->n = (int)d[GCS_RH_N];
    R->nb = (int)d[GCS_RH_NB];
    R->nc1 = (int)d[GCS_RH_NCAV1];
    R->ni1 = (int)d[GCS_RH_NI1];
    R->nc2 = (int)d[GCS_RH_NCAV2];
    R->ni2 = (int)d[GCS_RH_NI2];
    R->m1 = (int)d[GCS_RH_M1];
    R->m2 = (int)d[GCS_RH_M2];
    R->N1 = R->nc1 * R->ni1;
    R->N1m = R->nc1 * (R->ni1 + 1);
    R->N1e = 2 * R->nc1;
    R->N2 = R->nc2 * R->ni2;
    R->N2m = R->nc2 * (R->ni2 + 1);
    R->N2e = 2 * R->nc2;
    R->nz1 = (int)x[GCS_RX_NZ1];
    R->nz2 = (int)x[GCS_RX_NZ2];
    R->ncav = (int)x[GCS_RX_NCAV];
}

size_t gcs_ring_work_size(const double* data, const double* extra) {
    GcsRing R;
    size_t total;
    memset(&R, 0, sizeof R);
    read_sizes(&R, data, extra);
    bind_work(&R, NULL, &total);
    return total;
}

int gcs_ring_n_state(const GcsRing* R) { return 2 * R->n; }

void gcs_ring_init(GcsRing* R, const double* d, const double* x, double* work, double k_contact,
                   double interference, int saturate, int total) {
    size_t sz;
    const double* p;
    int i, n;
    memset(R, 0, sizeof *R);
    read_sizes(R, d, x);
    bind_work(R, work, &sz);
    R->c1 = d[GCS_RH_C1];
    R->c2 = d[GCS_RH_C2];
    R->eps_lim = d[GCS_RH_EPSLIM];
    R->kc = k_contact;
    R->interf = interference;
    R->s1 = d[GCS_RH_S1];
    R->s2 = d[GCS_RH_S2];
    R->idth1 = d[GCS_RH_IDTH1];
    R->idth2 = d[GCS_RH_IDTH2];
    R->fs1 = d[GCS_RH_FS1];
    R->fs2 = d[GCS_RH_FS2];
    R->ps1 = x[GCS_RX_PS1];
    R->ps2 = x[GCS_RX_PS2];
    R->saturate = saturate;
    R->total = total;
    R->psi1 = arr(d, 0);
    R->psi1m = arr(d, 1);
    R->psi1e = arr(d, 2);
    R->psi2 = arr(d, 3);
    R->psi2m = arr(d, 4);
    R->psi2e = arr(d, 5);
    R->cos1 = arr(d, 6);
    R->sin1 = arr(d, 7);
    R->cos1m = arr(d, 8);
    R->sin1m = arr(d, 9);
    R->cos1e = arr(d, 10);
    R->sin1e = arr(d, 11);
    R->lam1 = arr(d, 12);
    R->src1 = arr(d, 13);
    R->wint1 = arr(d, 14);
    R->lam2 = arr(d, 15);
    R->src2 = arr(d, 16);
    R->wint2 = arr(d, 17);
    R->fcos1 = arr(d, 18);
    R->fsin1 = arr(d, 19);
    R->K = arr(d, 20);
    R->Minv = arr(d, 21);
    R->bcos = arr(d, 22);
    R->bsin = arr(d, 23);
    R->inner = arr(d, 24);
    R->outer = arr(d, 25);
    p = x + GCS_RING_EXTRA_HEADER;
    R->phi1 = p;
    p += (size_t)R->m1 * R->nz1;
    R->phi2 = p;
    p += (size_t)R->m2 * R->nz2;
    R->fcos2 = p;
    p += R->N2;
    R->fsin2 = p;
    p += R->N2;
    R->Sc = p;
    p += (size_t)R->ncav * R->n * R->n;
    R->Misqrt = p;
    /* omega^2 of ElasticERSFD._omega2_closed for this k_contact: the largest eigenvalue of
     * M^-1/2 (K + K_contact closed) M^-1/2^T (the pencil (K_t, M), M = L L^T, L^-1 = M^-1/2) */
    n = R->n;
    memcpy(R->Kt, R->K, sizeof(double) * (size_t)n * n);
    for (i = 0; i < R->nb; ++i) {
        R->Kt[(size_t)R->inner[i] * n + (size_t)R->inner[i]] += k_contact;
        R->Kt[(size_t)R->outer[i] * n + (size_t)R->outer[i]] += k_contact;
    }
    {
        int a, b, c;
        for (a = 0; a < n; ++a) /* MK = Kt Misqrt^T */
            for (b = 0; b < n; ++b) {
                double acc = 0.0;
                for (c = 0; c < n; ++c) acc += R->Kt[(size_t)a * n + c] * R->Misqrt[(size_t)b * n + c];
                R->MK[(size_t)a * n + b] = acc;
            }
        for (a = 0; a < n; ++a)
            for (b = 0; b < n; ++b) {
                double acc = 0.0;
                for (c = 0; c < n; ++c) acc += R->Misqrt[(size_t)a * n + c] * R->MK[(size_t)c * n + b];
                R->S[(size_t)a * n + b] = acc;
            }
        for (a = 0; a < n; ++a)
            for (b = 0; b < n; ++b) R->S2[(size_t)a * n + b] = 0.5 * (R->S[(size_t)a * n + b] + R->S[(size_t)b * n + a]);
        R->omega2 = gcs_sym_max_eigenvalue(R->S2, n, R->ediag);
    }
}

/* ------------------------------------------------------------------ films */
/* reynolds.film_operator (not periodic) of cubed_ratio(h_mid, 1/c): lo, up, dg0 (n_cav n_i). */
static void film_operator(const double* h_mid, int nc, int ni, double inv_c, double idth, double* lo, double* up,
                          double* dg0) {
    int c, i;
    for (c = 0; c < nc; ++c) {
        for (i = 0; i < ni; ++i) {
            const double tl = h_mid[c * (ni + 1) + i] * inv_c, tr = h_mid[c * (ni + 1) + i + 1] * inv_c;
            const double left = tl * tl * tl * idth, right = tr * tr * tr * idth;
            const int k = c * ni + i;
            dg0[k] = -(left + right);
            lo[k] = i > 0 ? left : 0.0;
            up[k] = i < ni - 1 ? right : 0.0;
        }
    }
}

static void cubed(const double* h, int n, double inv_c, double* out) {
    int i;
    for (i = 0; i < n; ++i) {
        const double t = h[i] * inv_c;
        out[i] = t * t * t;
    }
}

/* ring_films.film_response_one: out (m, n) */
static void film_one(GcsRing* R, const double* h_node, const double* h_mid, int nc, int ni, const double* g,
                     double c, double idth, const double* lam, const double* src, int m, double* out) {
    const int n = nc * ni;
    const double inv_c = 1.0 / c;
    double *lo = R->lo, *up = R->up, *dg0 = R->dg0, *h3 = R->h3, *cp = R->cp, *dp = R->dp;
    int i, k;
    film_operator(h_mid, nc, ni, inv_c, idth, lo, up, dg0);
    cubed(h_node, n, inv_c, h3);
    for (k = 0; k < m; ++k) {
        const double iv = 1.0 / (dg0[0] - lam[k] * h3[0]);
        cp[k] = up[0] * iv;
        dp[k] = src[k] * g[0] * iv;
    }
    for (i = 1; i < n; ++i) {
        const double a = lo[i], b = dg0[i], u = up[i], gi = g[i], hi = h3[i];
        double* cpi = cp + (size_t)i * m;
        double* dpi = dp + (size_t)i * m;
        const double* cpp = cpi - m;
        const double* dpp = dpi - m;
        k = 0;
#if defined(__SSE2__)
        {
            const __m128d va = _mm_set1_pd(a), vb = _mm_set1_pd(b), vu = _mm_set1_pd(u), vg = _mm_set1_pd(gi),
                          vh = _mm_set1_pd(hi), one = _mm_set1_pd(1.0);
            for (; k + 2 <= m; k += 2) {
                const __m128d iv = _mm_div_pd(
                    one, _mm_sub_pd(_mm_sub_pd(vb, _mm_mul_pd(_mm_loadu_pd(lam + k), vh)), _mm_mul_pd(va, _mm_loadu_pd(cpp + k))));
                _mm_storeu_pd(cpi + k, _mm_mul_pd(vu, iv));
                _mm_storeu_pd(dpi + k,
                              _mm_mul_pd(_mm_sub_pd(_mm_mul_pd(_mm_loadu_pd(src + k), vg), _mm_mul_pd(va, _mm_loadu_pd(dpp + k))), iv));
            }
        }
#endif
        for (; k < m; ++k) {
            const double iv = 1.0 / (b - lam[k] * hi - a * cpp[k]);
            cpi[k] = u * iv;
            dpi[k] = (src[k] * gi - a * dpp[k]) * iv;
        }
    }
    for (k = 0; k < m; ++k) out[(size_t)k * n + n - 1] = dp[(size_t)(n - 1) * m + k];
    for (i = n - 2; i >= 0; --i)
        for (k = 0; k < m; ++k) out[(size_t)k * n + i] = dp[(size_t)i * m + k] - cp[(size_t)i * m + k] * out[(size_t)k * n + i + 1];
}

/* ring_films.film_response_modes: out (nrhs, m, n) for the patterns G (nrhs, n) */
static void film_modes(GcsRing* R, const double* h_node, const double* h_mid, int nc, int ni, const double* G,
                       int nrhs, double c, double idth, const double* lam, const double* src, int m, double* out) {
    const int n = nc * ni;
    const double inv_c = 1.0 / c;
    double *lo = R->lo, *up = R->up, *dg0 = R->dg0, *h3 = R->h3, *cp = R->cp, *dp = R->dp, *inv = R->inv;
    int i, k, r;
    film_operator(h_mid, nc, ni, inv_c, idth, lo, up, dg0);
    cubed(h_node, n, inv_c, h3);
    for (k = 0; k < m; ++k) {
        const double lk = lam[k], sk = src[k];
        double iv = 1.0 / (dg0[0] - lk * h3[0]);
        inv[0] = iv;
        cp[0] = up[0] * iv;
        for (i = 1; i < n; ++i) {
            iv = 1.0 / (dg0[i] - lk * h3[i] - lo[i] * cp[i - 1]);
            inv[i] = iv;
            cp[i] = up[i] * iv;
        }
        for (r = 0; r < nrhs; ++r) {
            const double* Gr = G + (size_t)r * n;
            double* o = out + ((size_t)r * m + k) * n;
            dp[0] = sk * Gr[0] * inv[0];
            for (i = 1; i < n; ++i) dp[i] = (sk * Gr[i] - lo[i] * dp[i - 1]) * inv[i];
            o[n - 1] = dp[n - 1];
            for (i = n - 2; i >= 0; --i) o[i] = dp[i] - cp[i] * o[i + 1];
        }
    }
}

/* ------------------------------------------------------------------ the rate */
/* sum_j a[j] b[j] in eight interleaved partial sums p_r (j = r mod 8), added as
 * ((p0 + p4) + (p2 + p6)) + ((p1 + p5) + (p3 + p7)), then the tail: as ring_nb's reassociated dot products,
 * the order changes the last bits only; the SSE2 path (four two-lane accumulators) and the plain C one give
 * the same bits. */
#if defined(__SSE2__)
static double dot(const double* a, const double* b, int n) {
    __m128d s0 = _mm_setzero_pd(), s1 = _mm_setzero_pd(), s2 = _mm_setzero_pd(), s3 = _mm_setzero_pd();
    double t[2], r;
    int j = 0;
    for (; j + 8 <= n; j += 8) {
        s0 = _mm_add_pd(s0, _mm_mul_pd(_mm_loadu_pd(a + j), _mm_loadu_pd(b + j)));
        s1 = _mm_add_pd(s1, _mm_mul_pd(_mm_loadu_pd(a + j + 2), _mm_loadu_pd(b + j + 2)));
        s2 = _mm_add_pd(s2, _mm_mul_pd(_mm_loadu_pd(a + j + 4), _mm_loadu_pd(b + j + 4)));
        s3 = _mm_add_pd(s3, _mm_mul_pd(_mm_loadu_pd(a + j + 6), _mm_loadu_pd(b + j + 6)));
    }
    _mm_storeu_pd(t, _mm_add_pd(_mm_add_pd(s0, s2), _mm_add_pd(s1, s3)));
    r = t[0] + t[1];
    for (; j < n; ++j) r += a[j] * b[j];
    return r;
}

/* dot(a, b) and dot(a, c) in one pass over a */
static void dot2(const double* a, const double* b, const double* c, int n, double* rb, double* rc) {
    __m128d s0 = _mm_setzero_pd(), s1 = _mm_setzero_pd(), s2 = _mm_setzero_pd(), s3 = _mm_setzero_pd();
    __m128d t0 = _mm_setzero_pd(), t1 = _mm_setzero_pd(), t2 = _mm_setzero_pd(), t3 = _mm_setzero_pd();
    double t[2], r, q;
    int j = 0;
    for (; j + 8 <= n; j += 8) {
        const __m128d a0 = _mm_loadu_pd(a + j), a1 = _mm_loadu_pd(a + j + 2), a2 = _mm_loadu_pd(a + j + 4),
                      a3 = _mm_loadu_pd(a + j + 6);
        s0 = _mm_add_pd(s0, _mm_mul_pd(a0, _mm_loadu_pd(b + j)));
        s1 = _mm_add_pd(s1, _mm_mul_pd(a1, _mm_loadu_pd(b + j + 2)));
        s2 = _mm_add_pd(s2, _mm_mul_pd(a2, _mm_loadu_pd(b + j + 4)));
        s3 = _mm_add_pd(s3, _mm_mul_pd(a3, _mm_loadu_pd(b + j + 6)));
        t0 = _mm_add_pd(t0, _mm_mul_pd(a0, _mm_loadu_pd(c + j)));
        t1 = _mm_add_pd(t1, _mm_mul_pd(a1, _mm_loadu_pd(c + j + 2)));
        t2 = _mm_add_pd(t2, _mm_mul_pd(a2, _mm_loadu_pd(c + j + 4)));
        t3 = _mm_add_pd(t3, _mm_mul_pd(a3, _mm_loadu_pd(c + j + 6)));
    }
    _mm_storeu_pd(t, _mm_add_pd(_mm_add_pd(s0, s2), _mm_add_pd(s1, s3)));
    r = t[0] + t[1];
    _mm_storeu_pd(t, _mm_add_pd(_mm_add_pd(t0, t2), _mm_add_pd(t1, t3)));
    q = t[0] + t[1];
    for (; j < n; ++j) {
        r += a[j] * b[j];
        q += a[j] * c[j];
    }
    *rb = r;
    *rc = q;
}

/* y += a x */
static void axpy(double* y, const double* x, double a, int n) {
    const __m128d va = _mm_set1_pd(a);
    int j = 0;
    for (; j + 2 <= n; j += 2) _mm_storeu_pd(y + j, _mm_add_pd(_mm_loadu_pd(y + j), _mm_mul_pd(_mm_loadu_pd(x + j), va)));
    for (; j < n; ++j) y[j] += x[j] * a;
}
#else
static double dot(const double* a, const double* b, int n) {
    double p[8] = {0, 0, 0, 0, 0, 0, 0, 0}, r;
    int j = 0, k;
    for (; j + 8 <= n; j += 8)
        for (k = 0; k < 8; ++k) p[k] += a[j + k] * b[j + k];
    r = ((p[0] + p[4]) + (p[2] + p[6])) + ((p[1] + p[5]) + (p[3] + p[7]));
    for (; j < n; ++j) r += a[j] * b[j];
    return r;
}

static void dot2(const double* a, const double* b, const double* c, int n, double* rb, double* rc) {
    *rb = dot(a, b, n);
    *rc = dot(a, c, n);
}

static void axpy(double* y, const double* x, double a, int n) {
    int j;
    for (j = 0; j < n; ++j) y[j] += x[j] * a;
}
#endif

static void thickness(double base, double sign, double xc, double yc, const double* cosv, const double* sinv,
                      const double* psi, const double* d, int m, int n, double* out) {
    int i;
    for (i = 0; i < m; ++i) {
        const double acc = dot(psi + (size_t)i * n, d, n);
        out[i] = cosv ? base - xc * cosv[i] - yc * sinv[i] + sign * acc : base - 0.0 * 0.0 - 0.0 * 0.0 + sign * acc;
    }
}

/* thickness() and the surface rate psi u of the same rows in one pass over psi */
static void thickness_rate(double base, double sign, double xc, double yc, const double* cosv, const double* sinv,
                           const double* psi, const double* d, const double* u, int m, int n, double* out,
                           double* rate) {
    int i;
    for (i = 0; i < m; ++i) {
        double acc, r;
        dot2(psi + (size_t)i * n, d, u, n, &acc, &r);
        out[i] = cosv ? base - xc * cosv[i] - yc * sinv[i] + sign * acc : base - 0.0 * 0.0 - 0.0 * 0.0 + sign * acc;
        rate[i] = r;
    }
}

static void matvec(const double* A, const double* x, int m, int n, double* out) {
    int i;
    for (i = 0; i < m; ++i) out[i] = dot(A + (size_t)i * n, x, n);
}

static double min_of(const double* a, int n) {
    double v = a[0];
    int i;
    for (i = 1; i < n; ++i)
        if (a[i] < v) v = a[i];
    return v;
}

static void format_reason(GcsRing* R, const char* what, double v1, double v2) {
    snprintf(R->reason, sizeof R->reason, what, v1, v2);
}

/* The admission and the films' thickness (common to both rates): the admitted (x, y), saturated; h arrays
 * in R. GCS_RING_CONTACT with R->reason. */
static GcsRingStatus films_at(GcsRing* R, double* px, double* py, const double* d, const double* u, double* hmin,
                              double* h_min_out, int* saturated) {
    const int n = R->n;
    double x = *px, y = *py;
    const double e = hypot(x, y), beta = atan2(y, x), cb = cos(beta), sb = sin(beta);
    double maxcos = -2.0, e_lim, h_min;
    int k, c;
    *saturated = 0;
    for (k = 0; k < R->nb; ++k) {
        const double v = cb * R->bcos[k] + sb * R->bsin[k];
        if (v > maxcos) maxcos = v;
    }
    e_lim = R->eps_lim * R->c1;
    if (maxcos > 0) {
        const double e_out = R->eps_lim * R->c2 / maxcos;
        if (e_out < e_lim) e_lim = e_out;
    }
    if (!(e < e_lim)) {
        if (!R->saturate) {
            snprintf(R->reason, sizeof R->reason,
                     "journal at contact: eps = e/c1 = %.6g (eps_limit = %.17g), e = %.6g m, beta = %.6g rad; "
                     "admissible e < %.6g m in this direction. Use contact='saturate' to clamp instead",
                     e / R->c1, R->eps_lim, e, beta, e_lim);
            return GCS_RING_CONTACT;
        }
        {
            const double s = e_lim / e;
            x = x * s;
            y = y * s;
        }
        *saturated = 1;
    }
    if (u) { /* with the surface rates psi u into G1, G2 (the rate's squeeze patterns) */
        thickness_rate(R->c1, 1.0, x, y, R->cos1, R->sin1, R->psi1, d, u, R->N1, n, R->h1, R->G1);
        thickness_rate(R->c2, -1.0, 0.0, 0.0, NULL, NULL, R->psi2, d, u, R->N2, n, R->h2, R->G2);
    } else {
        thickness(R->c1, 1.0, x, y, R->cos1, R->sin1, R->psi1, d, R->N1, n, R->h1);
        thickness(R->c2, -1.0, 0.0, 0.0, NULL, NULL, R->psi2, d, R->N2, n, R->h2);
    }
    thickness(R->c1, 1.0, x, y, R->cos1m, R->sin1m, R->psi1m, d, R->N1m, n, R->h1m);
    thickness(R->c1, 1.0, x, y, R->cos1e, R->sin1e, R->psi1e, d, R->N1e, n, R->h1e);
    thickness(R->c2, -1.0, 0.0, 0.0, NULL, NULL, R->psi2m, d, R->N2m, n, R->h2m);
    thickness(R->c2, -1.0, 0.0, 0.0, NULL, NULL, R->psi2e, d, R->N2e, n, R->h2e);
    h_min = min_of(R->h1, R->N1);
    {
        const double v[5] = {min_of(R->h1e, R->N1e), min_of(R->h1m, R->N1m), min_of(R->h2, R->N2),
                             min_of(R->h2e, R->N2e), min_of(R->h2m, R->N2m)};
        for (k = 0; k < 5; ++k)
            if (v[k] < h_min) h_min = v[k];
    }
    if (hmin) {
        for (c = 0; c < R->nc1; ++c) {
            const double a = min_of(R->h1 + c * R->ni1, R->ni1), b = min_of(R->h1m + c * (R->ni1 + 1), R->ni1 + 1);
            hmin[c] = (b < a ? b : a) / R->c1;
        }
        for (c = 0; c < R->nc2; ++c) {
            const double a = min_of(R->h2 + c * R->ni2, R->ni2), b = min_of(R->h2m + c * (R->ni2 + 1), R->ni2 + 1);
            hmin[R->nc1 + c] = (b < a ? b : a) / R->c2;
        }
    }
    {
        const double lim = (1.0 - R->eps_lim) * (R->c1 < R->c2 ? R->c1 : R->c2);
        if (!(h_min > lim)) {
            if (!R->saturate || !(h_min > 0)) {
                format_reason(R, "a film closes with the elastic ring: h_min = %.6g m (limit (1 - eps_limit) min(c1, c2) "
                                 "= %.6g m)", h_min, lim);
                return GCS_RING_CONTACT;
            }
            *saturated = 1;
        }
    }
    *px = x;
    *py = y;
    *h_min_out = h_min;
    return GCS_RING_OK;
}

GcsRingStatus gcs_ring_rate(GcsRing* R, double x, double y, double vx, double vy, const double* z, double* zdot,
                            double* hmin, GcsRingOut* out) {
    const int n = R->n, N1 = R->N1, N2 = R->N2, m1 = R->m1, m2 = R->m2;
    const double *d = z, *u = z + n;
    double h_min, frx = 0.0, fry = 0.0, fx = 0.0, fy = 0.0;
    int saturated, i, j, k;
    GcsRingStatus s = films_at(R, &x, &y, d, u, hmin, &h_min, &saturated);
    if (s != GCS_RING_OK) return s;
    for (i = 0; i < N1; ++i) R->G1[i] -= vx * R->cos1[i] + vy * R->sin1[i];
    for (i = 0; i < N2; ++i) R->G2[i] = -R->G2[i];
    film_one(R, R->h1, R->h1m, R->nc1, R->ni1, R->G1, R->c1, R->idth1, R->lam1, R->src1, m1, R->X1);
    film_one(R, R->h2, R->h2m, R->nc2, R->ni2, R->G2, R->c2, R->idth2, R->lam2, R->src2, m2, R->X2);
    memset(R->zi, 0, sizeof(double) * (size_t)N1);
    memset(R->zo, 0, sizeof(double) * (size_t)N2);
    for (k = 0; k < m1; ++k)
        for (i = 0; i < N1; ++i) R->zi[i] += R->wint1[k] * R->X1[(size_t)k * N1 + i];
    for (k = 0; k < m2; ++k)
        for (i = 0; i < N2; ++i) R->zo[i] += R->wint2[k] * R->X2[(size_t)k * N2 + i];
    memset(R->q, 0, sizeof(double) * (size_t)n);
    for (i = 0; i < N1; ++i) axpy(R->q, R->psi1 + (size_t)i * n, R->s1 * R->zi[i], n);
    for (i = 0; i < N2; ++i) axpy(R->q, R->psi2 + (size_t)i * n, R->s2 * R->zo[i], n);
    for (k = 0; k < R->nb; ++k) {
        const int a = (int)R->inner[k], b = (int)R->outer[k];
        const double s_in = x * R->bcos[k] + y * R->bsin[k] - d[a] + R->interf;
        const double fin = R->kc * (s_in < 0.0 ? 0.0 : s_in);
        const double s_out = d[b] + R->interf;
        R->q[a] += fin;
        frx -= fin * R->bcos[k];
        fry -= fin * R->bsin[k];
        R->q[b] -= R->kc * (s_out < 0.0 ? 0.0 : s_out);
    }
    matvec(R->K, d, n, n, R->tmp_n);
    for (i = 0; i < n; ++i) R->q[i] -= R->tmp_n[i];
    matvec(R->Minv, R->q, n, n, R->tmp_n);
    for (i = 0; i < n; ++i) {
        zdot[i] = u[i];
        zdot[n + i] = R->tmp_n[i];
    }
    for (i = 0; i < N1; ++i) {
        fx += R->zi[i] * R->fcos1[i];
        fy += R->zi[i] * R->fsin1[i];
    }
    fx *= R->fs1;
    fy *= R->fs1;
    if (R->total) {
        fx += frx;
        fy += fry;
    }
    if (out) { /* ElasticERSFD._film_result */
        double pm1 = -HUGE_VAL, pm2 = -HUGE_VAL, sx = 0.0, sy = 0.0;
        const int half1 = R->nz1 % 2 ? R->nz1 / 2 + 1 : R->nz1 / 2, half2 = R->nz2 % 2 ? R->nz2 / 2 + 1 : R->nz2 / 2;
        double* P = R->S; /* one node's half field (reynolds.modes_to_field: sum over the modes in order) */
        for (i = 0; i < N1; ++i) {
            memset(P, 0, sizeof(double) * (size_t)half1);
            for (k = 0; k < m1; ++k) axpy(P, R->phi1 + (size_t)k * R->nz1, R->X1[(size_t)k * N1 + i], half1);
            for (j = 0; j < half1; ++j)
                if (P[j] > pm1) pm1 = P[j];
        }
        for (i = 0; i < N2; ++i) {
            memset(P, 0, sizeof(double) * (size_t)half2);
            for (k = 0; k < m2; ++k) axpy(P, R->phi2 + (size_t)k * R->nz2, R->X2[(size_t)k * N2 + i], half2);
            for (j = 0; j < half2; ++j)
                if (P[j] > pm2) pm2 = P[j];
        }
        for (i = 0; i < N2; ++i) {
            sx += R->zo[i] * R->fcos2[i];
            sy += R->zo[i] * R->fsin2[i];
        }
        out->Fx = fx;
        out->Fy = fy;
        out->eps = hypot(x, y) / R->c1;
        out->beta = atan2(y, x);
        out->h_min = h_min;
        out->p_max_inner = R->ps1 * (pm1 > 0.0 ? pm1 : 0.0);
        out->p_max_outer = R->ps2 * (pm2 > 0.0 ? pm2 : 0.0);
        out->Fx_outer = R->fs2 * sx;
        out->Fy_outer = R->fs2 * sy;
        out->saturated = saturated;
    }
    return GCS_RING_OK;
}

GcsRingStatus gcs_ring_rate_lin(GcsRing* R, double x, double y, double vx, double vy, const double* z, double* zdot,
                                double* jac) {
    const int n = R->n, N1 = R->N1, N2 = R->N2, m1 = R->m1, m2 = R->m2, ns = 2 * n;
    const double *d = z, *u = z + n;
    double h_min;
    int saturated, i, j, k, r, b;
    GcsRingStatus s = films_at(R, &x, &y, d, NULL, NULL, &h_min, &saturated);
    double *q0 = R->q, *bvec = R->tmp_n, *Z1 = R->Z1, *Z2 = R->Z2, *D = R->D, *Kt = R->Kt, *MK = R->MK;
    if (s != GCS_RING_OK) return s;
    /* patterns: the journal's squeeze, then the unit rates of the ring coordinates */
    for (i = 0; i < N1; ++i) R->G1L[i] = -(vx * R->cos1[i] + vy * R->sin1[i]);
    for (r = 0; r < n; ++r) {
        double* row = R->G1L + (size_t)(r + 1) * N1;
        double* row2 = R->G2L + (size_t)r * N2;
        for (i = 0; i < N1; ++i) row[i] = R->psi1[(size_t)i * n + r];
        for (i = 0; i < N2; ++i) row2[i] = -R->psi2[(size_t)i * n + r];
    }
    film_modes(R, R->h1, R->h1m, R->nc1, R->ni1, R->G1L, n + 1, R->c1, R->idth1, R->lam1, R->src1, m1, R->X1L);
    film_modes(R, R->h2, R->h2m, R->nc2, R->ni2, R->G2L, n, R->c2, R->idth2, R->lam2, R->src2, m2, R->X2L);
    /* ring_films._film_matrices_nb */
    memset(Z1, 0, sizeof(double) * (size_t)(n + 1) * N1);
    memset(Z2, 0, sizeof(double) * (size_t)n * N2);
    for (r = 0; r < n + 1; ++r)
        for (k = 0; k < m1; ++k) {
            const double wk = R->wint1[k];
            const double* X = R->X1L + ((size_t)r * m1 + k) * N1;
            for (i = 0; i < N1; ++i) Z1[(size_t)r * N1 + i] += X[i] * wk;
        }
    for (r = 0; r < n; ++r)
        for (k = 0; k < m2; ++k) {
            const double wk = R->wint2[k];
            const double* X = R->X2L + ((size_t)r * m2 + k) * N2;
            for (i = 0; i < N2; ++i) Z2[(size_t)r * N2 + i] += X[i] * wk;
        }
    for (i = 0; i < n; ++i) q0[i] = 0.0;
    memset(R->S, 0, sizeof(double) * (size_t)n * n); /* Dt: row b is column b of D */
    for (i = 0; i < N1; ++i) {
        const double z0 = R->s1 * Z1[i];
        const double* row = R->psi1 + (size_t)i * n;
        for (j = 0; j < n; ++j) q0[j] += row[j] * z0;
    }
    for (b = 0; b < n; ++b) {
        double* col = R->S + (size_t)b * n;
        for (i = 0; i < N1; ++i) axpy(col, R->psi1 + (size_t)i * n, R->s1 * Z1[(size_t)(b + 1) * N1 + i], n);
        for (i = 0; i < N2; ++i) axpy(col, R->psi2 + (size_t)i * n, R->s2 * Z2[(size_t)b * N2 + i], n);
    }
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j) D[(size_t)i * n + j] = R->S[(size_t)j * n + i];
    /* contacts: Q_contact, the active stiffness; b = K d - Q_contact */
    matvec(R->K, d, n, n, bvec);
    memcpy(Kt, R->K, sizeof(double) * (size_t)n * n);
    for (k = 0; k < R->nb; ++k) {
        const int a = (int)R->inner[k], o = (int)R->outer[k];
        const double s_in = x * R->bcos[k] + y * R->bsin[k] - d[a] + R->interf, s_out = d[o] + R->interf;
        R->fin[k] = R->kc * (s_in < 0.0 ? 0.0 : s_in);
        R->fout[k] = R->kc * (s_out < 0.0 ? 0.0 : s_out);
    }
    { /* q_c as ElasticERSFD._contact_q: zeros, += at the inner bosses, -= at the outer ones */
        double* qc = R->zg;
        memset(qc, 0, sizeof(double) * (size_t)n);
        for (k = 0; k < R->nb; ++k) qc[(int)R->inner[k]] += R->fin[k];
        for (k = 0; k < R->nb; ++k) qc[(int)R->outer[k]] -= R->fout[k];
        for (i = 0; i < n; ++i) bvec[i] = bvec[i] - qc[i];
        memset(qc, 0, sizeof(double) * (size_t)n); /* the contact stiffness diagonal */
        for (k = 0; k < R->nb; ++k) qc[(int)R->inner[k]] = R->fin[k] > 0 ? R->kc : 0.0;
        for (k = 0; k < R->nb; ++k) qc[(int)R->outer[k]] = R->fout[k] > 0 ? R->kc : 0.0;
        for (i = 0; i < n; ++i) Kt[(size_t)i * n + i] += qc[i];
    }
    { /* force = q0 - b + D u; MK = M^-1 [force, Kt, D] */
        double* force = R->zg;
        for (i = 0; i < n; ++i) {
            double acc = 0.0;
            for (j = 0; j < n; ++j) acc += D[(size_t)i * n + j] * u[j];
            force[i] = q0[i] - bvec[i] + acc;
        }
        for (i = 0; i < n; ++i) {
            double acc = 0.0;
            for (j = 0; j < n; ++j) acc += R->Minv[(size_t)i * n + j] * force[j];
            zdot[i] = u[i];
            zdot[n + i] = acc;
        }
    }
    if (jac) {
        memset(jac, 0, sizeof(double) * (size_t)ns * ns);
        for (i = 0; i < n; ++i) jac[(size_t)i * ns + n + i] = 1.0;
        for (i = 0; i < n; ++i) {
            double* rk = MK; /* row i of M^-1 Kt, then of M^-1 D */
            double* rd = MK + n;
            memset(rk, 0, sizeof(double) * 2 * n);
            for (k = 0; k < n; ++k) {
                const double a = R->Minv[(size_t)i * n + k];
                if (a != 0.0) {
                    axpy(rk, Kt + (size_t)k * n, a, n);
                    axpy(rd, D + (size_t)k * n, a, n);
                }
            }
            for (j = 0; j < n; ++j) {
                jac[(size_t)(n + i) * ns + j] = -rk[j];
                jac[(size_t)(n + i) * ns + n + j] = rd[j];
            }
        }
    }
    return GCS_RING_OK;
}

/* ------------------------------------------------------------------ bounds and eigenvalues */
/* Householder reduction of a symmetric a (n x n, overwritten) to tridiagonal diag, off (off[i] between i and
 * i + 1); v, w: n doubles of scratch each. */
static void tridiagonalise(double* a, int n, double* diag, double* off, double* v, double* w) {
    int k, i, j;
    for (k = 0; k + 2 < n; ++k) {
        double norm = 0.0, alpha, vv = 0.0, K = 0.0;
        for (i = k + 1; i < n; ++i) norm += a[(size_t)i * n + k] * a[(size_t)i * n + k];
        if (norm == 0.0) continue;
        norm = sqrt(norm);
        alpha = a[(size_t)(k + 1) * n + k] > 0 ? -norm : norm;
        for (i = k + 1; i < n; ++i) v[i] = a[(size_t)i * n + k];
        v[k + 1] -= alpha;
        for (i = k + 1; i < n; ++i) vv += v[i] * v[i];
        if (vv == 0.0) continue;
        /* H = I - 2 v v^T / vv: A22 <- H A22 H = A22 - v w^T - w v^T, w = p - K v, p = 2 A22 v / vv,
         * K = v.p / vv */
        for (i = k + 1; i < n; ++i) {
            double acc = 0.0;
            for (j = k + 1; j < n; ++j) acc += a[(size_t)i * n + j] * v[j];
            w[i] = 2.0 * acc / vv;
        }
        for (i = k + 1; i < n; ++i) K += v[i] * w[i];
        K /= vv;
        for (i = k + 1; i < n; ++i) w[i] -= K * v[i];
        for (i = k + 1; i < n; ++i)
            for (j = k + 1; j < n; ++j) a[(size_t)i * n + j] -= v[i] * w[j] + w[i] * v[j];
        a[(size_t)(k + 1) * n + k] = alpha;
        a[(size_t)k * n + k + 1] = alpha;
        for (i = k + 2; i < n; ++i) a[(size_t)i * n + k] = a[(size_t)k * n + i] = 0.0;
    }
    for (i = 0; i < n; ++i) diag[i] = a[(size_t)i * n + i];
    for (i = 0; i + 1 < n; ++i) off[i] = a[(size_t)(i + 1) * n + i];
}

/* Eigenvalues of the tridiagonal matrix below lambda (Sturm count). */
static int sturm_below(const double* diag, const double* off, int n, double lambda) {
    int i, count = 0;
    double q = diag[0] - lambda;
    if (q < 0) ++count;
    for (i = 1; i < n; ++i) {
        if (q == 0.0) q = 1e-300;
        q = diag[i] - lambda - off[i - 1] * off[i - 1] / q;
        if (q < 0) ++count;
    }
    return count;
}

/* The smallest (which = 0) or largest (which = 1) eigenvalue of a tridiagonal matrix, by bisection. */
static double extreme_eigenvalue(const double* diag, const double* off, int n, int which) {
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    int i, it;
    for (i = 0; i < n; ++i) { /* Gershgorin */
        const double r = (i > 0 ? fabs(off[i - 1]) : 0.0) + (i + 1 < n ? fabs(off[i]) : 0.0);
        if (diag[i] - r < lo) lo = diag[i] - r;
        if (diag[i] + r > hi) hi = diag[i] + r;
    }
    {
        const double pad = 1e-12 * (fabs(lo) + fabs(hi)) + 1e-300;
        lo -= pad;
        hi += pad;
    }
    for (it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) break;
        if (which) {
            if (sturm_below(diag, off, n, mid) < n) lo = mid;
            else hi = mid;
        } else {
            if (sturm_below(diag, off, n, mid) >= 1) hi = mid;
            else lo = mid;
        }
    }
    return 0.5 * (lo + hi);
}

double gcs_sym_max_eigenvalue(double* a, int n, double* work) {
    tridiagonalise(a, n, work, work + n, work + 2 * n, work + 3 * n);
    return extreme_eigenvalue(work, work + n, n, 1);
}

double gcs_sym_spectral_radius(double* a, int n, double* work) {
    double lo, hi;
    tridiagonalise(a, n, work, work + n, work + 2 * n, work + 3 * n);
    lo = extreme_eigenvalue(work, work + n, n, 0);
    hi = extreme_eigenvalue(work, work + n, n, 1);
    return fabs(lo) > fabs(hi) ? fabs(lo) : fabs(hi);
}

static double bound_of(double beta, double omega2) { return 0.5 * (beta + sqrt(beta * beta + 4.0 * omega2)); }

double gcs_ring_cheap_bound(GcsRing* R, const double* hmin) {
    const int n = R->n;
    double beta = 0.0;
    int i, j, c;
    double w[512], *S = R->S; /* ncav <= 512 (gcs_ring_problem) */
    memset(S, 0, sizeof(double) * (size_t)n * (size_t)n);
    for (c = 0; c < R->ncav; ++c) {
        const double h = hmin[c];
        w[c] = 1.0 / (h * h * h);
    }
    for (c = 0; c < R->ncav; ++c) /* sum_c S_c / H_min,c^3 */
        for (i = 0; i < n; ++i) axpy(S + (size_t)i * n, R->Sc + ((size_t)c * n + i) * n, w[c], n);
    for (i = 0; i < n; ++i) { /* its infinity norm */
        double row = 0.0;
        for (j = 0; j < n; ++j) row += fabs(S[(size_t)i * n + j]);
        if (row > beta) beta = row;
    }
    return bound_of(beta, R->omega2);
}

double gcs_ring_tight_bound(GcsRing* R) {
    const int n = R->n;
    const double *M = R->Misqrt, *D = R->D;
    double* T = R->MK; /* D Misqrt^T */
    int a, b, c;
    for (a = 0; a < n; ++a)
        for (b = 0; b < n; ++b) T[(size_t)a * n + b] = dot(D + (size_t)a * n, M + (size_t)b * n, n);
    memset(R->S, 0, sizeof(double) * (size_t)n * (size_t)n);
    for (a = 0; a < n; ++a)
        for (c = 0; c < n; ++c) axpy(R->S + (size_t)a * n, T + (size_t)c * n, M[(size_t)a * n + c], n);
    for (a = 0; a < n; ++a)
        for (b = 0; b < n; ++b) R->S2[(size_t)a * n + b] = 0.5 * (R->S[(size_t)a * n + b] + R->S[(size_t)b * n + a]);
    return bound_of(gcs_sym_spectral_radius(R->S2, n, R->ediag), R->omega2);
}

/* ------------------------------------------------------------------ journal */
void gcs_journal_at(const GcsJournal* J, double tau, double u[4]) {
    if (!J->ends) {
        u[0] = J->u1[0] + J->u1[2] * tau;
        u[1] = J->u1[1] + J->u1[3] * tau;
        u[2] = J->u1[2];
        u[3] = J->u1[3];
        return;
    }
    {
        const double h = J->h, s = tau / h, s2 = pow(s, 2.0), s3 = pow(s, 3.0);
        const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
        const double d00 = (6 * s2 - 6 * s) / h, d10 = 3 * s2 - 4 * s + 1, d01 = (-6 * s2 + 6 * s) / h,
                     d11 = 3 * s2 - 2 * s;
        const double *a = J->u0, *b = J->u1;
        u[0] = h00 * a[0] + h10 * h * a[2] + h01 * b[0] + h11 * h * b[2];
        u[1] = h00 * a[1] + h10 * h * a[3] + h01 * b[1] + h11 * h * b[3];
        u[2] = d00 * a[0] + d10 * a[2] + d01 * b[0] + d11 * b[2];
        u[3] = d00 * a[1] + d10 * a[3] + d01 * b[1] + d11 * b[3];
    }
}

/* ------------------------------------------------------------------ linear algebra */
/* ring_films.solve_dense for one right-hand side: A (n x n, overwritten) x = b (overwritten with x). */
static int solve_dense(double* a, double* x, int n) {
    int k, i, j;
    for (k = 0; k < n; ++k) {
        int p = k;
        double big = fabs(a[(size_t)k * n + k]);
        for (i = k + 1; i < n; ++i)
            if (fabs(a[(size_t)i * n + k]) > big) {
                big = fabs(a[(size_t)i * n + k]);
                p = i;
            }
        if (big == 0.0) return 0;
        if (p != k) {
            double t;
            for (j = 0; j < n; ++j) {
                t = a[(size_t)k * n + j];
                a[(size_t)k * n + j] = a[(size_t)p * n + j];
                a[(size_t)p * n + j] = t;
            }
            t = x[k];
            x[k] = x[p];
            x[p] = t;
        }
        {
            const double inv = 1.0 / a[(size_t)k * n + k];
            for (i = k + 1; i < n; ++i) {
                const double f = a[(size_t)i * n + k] * inv;
                if (f != 0.0) {
                    for (j = k + 1; j < n; ++j) a[(size_t)i * n + j] -= f * a[(size_t)k * n + j];
                    x[i] -= f * x[k];
                }
            }
        }
    }
    for (k = n - 1; k >= 0; --k) {
        const double inv = 1.0 / a[(size_t)k * n + k];
        double acc = x[k];
        for (i = k + 1; i < n; ++i) acc -= a[(size_t)k * n + i] * x[i];
        x[k] = acc * inv;
    }
    return 1;
}

static double norm2(const double* v, int n) {
    double s = 0.0;
    int i;
    for (i = 0; i < n; ++i) s += v[i] * v[i];
    return sqrt(s);
}

static double max_abs(const double* v, int n) {
    double s = 0.0;
    int i;
    for (i = 0; i < n; ++i)
        if (fabs(v[i]) > s) s = fabs(v[i]);
    return s;
}

/* ------------------------------------------------------------------ steps */
static GcsRingStatus rate_at(GcsRing* R, const GcsJournal* J, double t, const double* z, double* zdot, double* hmin) {
    double u[4];
    gcs_journal_at(J, t, u);
    return gcs_ring_rate(R, u[0], u[1], u[2], u[3], z, zdot, hmin, NULL);
}

static GcsRingStatus lin_at(GcsRing* R, const double* u, const double* z, double* zdot, double* jac) {
    return gcs_ring_rate_lin(R, u[0], u[1], u[2], u[3], z, zdot, jac);
}

/* ring_dynamics.rk4_step on z (2n) in R->zw from tj over he, k1 given; the new state into z. */
static GcsRingStatus rk4(GcsRing* R, double* z, double he, const GcsJournal* J, double tj, const double* k1) {
    const int ns = 2 * R->n;
    const double a = 0.5 * he;
    int i;
    GcsRingStatus s;
    for (i = 0; i < ns; ++i) R->zs[i] = z[i] + a * k1[i];
    if ((s = rate_at(R, J, tj + 0.5 * he, R->zs, R->k2, NULL)) != GCS_RING_OK) return s;
    for (i = 0; i < ns; ++i) R->zs[i] = z[i] + a * R->k2[i];
    if ((s = rate_at(R, J, tj + 0.5 * he, R->zs, R->k3, NULL)) != GCS_RING_OK) return s;
    for (i = 0; i < ns; ++i) R->zs[i] = z[i] + he * R->k3[i];
    if ((s = rate_at(R, J, tj + he, R->zs, R->k4, NULL)) != GCS_RING_OK) return s;
    {
        const double w = he / 6.0;
        for (i = 0; i < ns; ++i) z[i] = z[i] + w * (k1[i] + 2.0 * R->k2[i] + 2.0 * R->k3[i] + R->k4[i]);
    }
    return GCS_RING_OK;
}

/* ring_dynamics._explicit: the sub-step [t0, t0 + h] in RK4 steps on z (in place, unchanged when 0 is
 * returned in *done: the sub-step must be implicit). */
static GcsRingStatus explicit_substep(GcsRing* R, double* z, double t0, double h, const GcsJournal* J, int* done) {
    const int ns = 2 * R->n;
    double u[4], he, m;
    int j, mi;
    GcsRingStatus s;
    *done = 0;
    gcs_journal_at(J, t0, u);
    if (gcs_ring_rate(R, u[0], u[1], u[2], u[3], z, R->k1, R->hmin, NULL) != GCS_RING_OK) return GCS_RING_OK;
    m = ceil(h * gcs_ring_cheap_bound(R, R->hmin) / GCS_RING_RK4_LIMIT);
    if (m < 1) m = 1;
    if (!(m <= GCS_RING_CHEAP_STEPS)) { /* the tight bound (forms the films' damping) */
        if ((s = lin_at(R, u, z, R->rate_t, NULL)) != GCS_RING_OK) return s;
        m = ceil(h * gcs_ring_tight_bound(R) / GCS_RING_RK4_LIMIT);
        if (m < 1) m = 1;
    }
    if (!(m <= GCS_RING_EXPLICIT_FACTOR)) return GCS_RING_OK; /* (a NaN bound too: the implicit step) */
    mi = (int)m;
    he = h / mi;
    memcpy(R->zw, z, sizeof(double) * (size_t)ns);
    for (j = 0; j < mi; ++j) {
        const double tj = t0 + j * he;
        if (j && rate_at(R, J, tj, R->zw, R->k1, NULL) != GCS_RING_OK) return GCS_RING_OK;
        if (rk4(R, R->zw, he, J, tj, R->k1) != GCS_RING_OK) return GCS_RING_OK;
    }
    memcpy(z, R->zw, sizeof(double) * (size_t)ns);
    *done = 1;
    return GCS_RING_OK;
}

/* ring_dynamics.ring_step: z (in place on success) from t0 over h. */
static GcsRingStatus sdirk_step(GcsRing* R, double* z0, double t0, double h, const GcsJournal* J) {
    const int ns = 2 * R->n;
    const double tol = GCS_RING_STAGE_TOL * R->c1, gamma = GAMMA_SDIRK, gh = gamma * h;
    const double cs[2] = {gamma, 1.0};
    double u[4];
    int i, st, it, ls;
    GcsRingStatus s;
    gcs_journal_at(J, t0 + 0.0, u);
    if ((s = lin_at(R, u, z0, R->guess, NULL)) != GCS_RING_OK) return s;
    for (st = 0; st < 2; ++st) {
        const double c = cs[st];
        double gn;
        double *rc = R->rate_c, *jc = R->jac_c;
        for (i = 0; i < ns; ++i) R->base[i] = z0[i];
        if (st == 1) {
            const double a = (1.0 - gamma) * h;
            for (i = 0; i < ns; ++i) R->base[i] += a * R->stage0[i];
        }
        gcs_journal_at(J, t0 + c * h, u);
        {
            const double a = c * h;
            for (i = 0; i < ns; ++i) R->zc[i] = z0[i] + a * R->guess[i];
        }
        if (lin_at(R, u, R->zc, rc, jc) != GCS_RING_OK) {
            memcpy(R->zc, R->base, sizeof(double) * (size_t)ns);
            if ((s = lin_at(R, u, R->zc, rc, jc)) != GCS_RING_OK) return s;
        }
        for (i = 0; i < ns; ++i) R->g[i] = R->zc[i] - R->base[i] - gh * rc[i];
        gn = norm2(R->g, ns);
        it = 0;
        while (max_abs(R->g, ns) > tol) {
            double alpha = 1.0, gtn = 0.0;
            double* t;
            ++it;
            if (it > GCS_RING_MAX_STAGE_NEWTON) {
                snprintf(R->reason, sizeof R->reason,
                         "elastic ring: stage %d of a %.6g s step did not converge in %d iterations (residual %.3g m); "
                         "take a shorter step", st + 1, h, GCS_RING_MAX_STAGE_NEWTON, max_abs(R->g, ns));
                return GCS_RING_NO_CONVERGENCE;
            }
            for (i = 0; i < ns * ns; ++i) R->A[i] = (i % (ns + 1) == 0 ? 1.0 : 0.0) - gh * jc[i];
            memcpy(R->dz, R->g, sizeof(double) * (size_t)ns);
            if (!solve_dense(R->A, R->dz, ns)) {
                snprintf(R->reason, sizeof R->reason, "elastic ring: singular Newton matrix in stage %d of a %.6g s step",
                         st + 1, h);
                return GCS_RING_SINGULAR;
            }
            for (ls = 0; ls < 20; ++ls) {
                for (i = 0; i < ns; ++i) R->zt[i] = R->zc[i] - alpha * R->dz[i];
                if (lin_at(R, u, R->zt, R->rate_t, R->jac_t) != GCS_RING_OK) {
                    alpha *= 0.5;
                    continue;
                }
                for (i = 0; i < ns; ++i) R->gt[i] = R->zt[i] - R->base[i] - gh * R->rate_t[i];
                gtn = norm2(R->gt, ns);
                if (gtn < (1.0 - 1e-4 * alpha) * gn) break;
                alpha *= 0.5;
            }
            if (ls == 20) {
                snprintf(R->reason, sizeof R->reason,
                         "elastic ring: stage %d of a %.6g s step: no descent (residual %.3g m); take a shorter step",
                         st + 1, h, max_abs(R->g, ns));
                return GCS_RING_NO_CONVERGENCE;
            }
            memcpy(R->zc, R->zt, sizeof(double) * (size_t)ns);
            memcpy(R->g, R->gt, sizeof(double) * (size_t)ns);
            gn = gtn;
            t = R->rate_c; /* the trial's rate and Jacobian become the iterate's */
            R->rate_c = R->rate_t;
            R->rate_t = t;
            t = R->jac_c;
            R->jac_c = R->jac_t;
            R->jac_t = t;
            rc = R->rate_c;
            jc = R->jac_c;
        }
        memcpy(R->stage0, rc, sizeof(double) * (size_t)ns); /* stages[st]; stage 0's is read by stage 1 */
        memcpy(R->guess, rc, sizeof(double) * (size_t)ns);
    }
    memcpy(z0, R->zc, sizeof(double) * (size_t)ns);
    return GCS_RING_OK;
}

/* ring_dynamics.advance's go: the implicit step, halved recursively where its Newton fails. */
static GcsRingStatus go(GcsRing* R, double* z, double t0, double h, int depth, const GcsJournal* J) {
    GcsRingStatus s = sdirk_step(R, z, t0, h, J);
    if (s != GCS_RING_NO_CONVERGENCE) return s;
    if (depth >= GCS_RING_MAX_HALVINGS) return s;
    if ((s = go(R, z, t0, 0.5 * h, depth + 1, J)) != GCS_RING_OK) return s;
    return go(R, z, t0 + 0.5 * h, 0.5 * h, depth + 1, J);
}

GcsRingStatus gcs_ring_advance(GcsRing* R, double* z, double h, const GcsJournal* J, double max_step) {
    const int ns = 2 * R->n;
    double* work = R->rhs; /* the state being advanced: a copy, so that z is unchanged on failure */
    double n_d, hs;
    int n, i;
    GcsRingStatus s = GCS_RING_OK;
    memcpy(work, z, sizeof(double) * (size_t)ns);
    R->reason[0] = '\0';
    if (!(max_step > 0)) {
        s = go(R, work, 0.0, h, 0, J);
    } else {
        n_d = ceil(h / max_step * (1.0 - 1e-12));
        if (!(n_d <= 1e9)) {
            snprintf(R->reason, sizeof R->reason,
                     "elastic ring: a step of %.6g s in sub-steps of at most ring_max_step = %.6g s would take "
                     "more than 1e9 of them; take shorter communication steps or a longer ring_max_step", h, max_step);
            return GCS_RING_NO_CONVERGENCE;
        }
        n = n_d < 1 ? 1 : (int)n_d;
        hs = h / n;
        for (i = 0; i < n && s == GCS_RING_OK; ++i) {
            const double t0 = i * hs;
            int done;
            s = explicit_substep(R, work, t0, hs, J, &done);
            if (s == GCS_RING_OK && !done) s = go(R, work, t0, hs, 0, J);
        }
    }
    if (s == GCS_RING_OK) memcpy(z, work, sizeof(double) * (size_t)ns);
    return s;
}

GcsRingStatus gcs_ring_static(GcsRing* R, double x, double y, double* z) {
    const int n = R->n;
    double* d = z;
    double *J = R->A, *r = R->dz;
    int it, i, k;
    memset(z, 0, sizeof(double) * 2 * n);
    for (it = 0; it < 100; ++it) {
        matvec(R->K, d, n, n, r);
        memcpy(J, R->K, sizeof(double) * (size_t)n * n);
        for (k = 0; k < R->nb; ++k) {
            const int a = (int)R->inner[k], o = (int)R->outer[k];
            const double s_in = x * R->bcos[k] + y * R->bsin[k] - d[a] + R->interf, s_out = d[o] + R->interf;
            R->fin[k] = R->kc * (s_in < 0.0 ? 0.0 : s_in);
            R->fout[k] = R->kc * (s_out < 0.0 ? 0.0 : s_out);
        }
        {
            double* q = R->zg;
            memset(q, 0, sizeof(double) * (size_t)n);
            for (k = 0; k < R->nb; ++k) q[(int)R->inner[k]] += R->fin[k];
            for (k = 0; k < R->nb; ++k) q[(int)R->outer[k]] -= R->fout[k];
            for (i = 0; i < n; ++i) r[i] = r[i] - q[i];
            memset(q, 0, sizeof(double) * (size_t)n);
            for (k = 0; k < R->nb; ++k) q[(int)R->inner[k]] = R->fin[k] > 0 ? R->kc : 0.0;
            for (k = 0; k < R->nb; ++k) q[(int)R->outer[k]] = R->fout[k] > 0 ? R->kc : 0.0;
            for (i = 0; i < n; ++i) J[(size_t)i * n + i] = J[(size_t)i * n + i] + q[i] + 1e-9 * R->kc;
        }
        if (!solve_dense(J, r, n)) {
            snprintf(R->reason, sizeof R->reason, "static ring equilibrium at x = %.17g, y = %.17g: singular matrix", x, y);
            return GCS_RING_SINGULAR;
        }
        for (i = 0; i < n; ++i) d[i] = d[i] - r[i];
        if (max_abs(r, n) <= 1e-13 * (R->c1 > 1e-300 ? R->c1 : 1e-300)) return GCS_RING_OK;
    }
    snprintf(R->reason, sizeof R->reason, "static ring equilibrium at x = %.17g, y = %.17g did not converge", x, y);
    return GCS_RING_NO_CONVERGENCE;
}

#ifdef GCS_RING_TEST_API
/* Test entry points (tests/standalone/test_ring_kernel.py; not in the FMU): a ring in one caller's block
 * of gcs_ring_test_size doubles. */
#define RING_SLOTS ((sizeof(GcsRing) + sizeof(double) - 1) / sizeof(double))
size_t gcs_ring_test_size(const double* data, const double* extra) {
    return RING_SLOTS + gcs_ring_work_size(data, extra);
}
double gcs_ring_test_init(double* mem, const double* data, const double* extra, double kc, double interf, int sat,
                          int total) {
    GcsRing* R = (GcsRing*)mem;
    gcs_ring_init(R, data, extra, mem + RING_SLOTS, kc, interf, sat, total);
    return R->omega2;
}
int gcs_ring_test_rate(double* mem, const double* u, const double* z, double* zdot, double* hmin, double* out) {
    GcsRingOut o;
    int s = gcs_ring_rate((GcsRing*)mem, u[0], u[1], u[2], u[3], z, zdot, hmin, &o);
    out[0] = o.Fx, out[1] = o.Fy, out[2] = o.eps, out[3] = o.beta, out[4] = o.h_min;
    out[5] = o.p_max_inner, out[6] = o.p_max_outer, out[7] = o.Fx_outer, out[8] = o.Fy_outer, out[9] = o.saturated;
    return s;
}
int gcs_ring_test_rate_only(double* mem, const double* u, const double* z, double* zdot) {
    return gcs_ring_rate((GcsRing*)mem, u[0], u[1], u[2], u[3], z, zdot, NULL, NULL);
}
int gcs_ring_test_lin(double* mem, const double* u, const double* z, double* zdot, double* jac, double* D,
                      double* bounds) {
    GcsRing* R = (GcsRing*)mem;
    int s = gcs_ring_rate_lin(R, u[0], u[1], u[2], u[3], z, zdot, jac);
    if (s) return s;
    memcpy(D, R->D, sizeof(double) * (size_t)R->n * (size_t)R->n);
    bounds[0] = gcs_ring_tight_bound(R);
    s = gcs_ring_rate(R, u[0], u[1], u[2], u[3], z, R->k1, R->hmin, NULL);
    bounds[1] = gcs_ring_cheap_bound(R, R->hmin);
    return s;
}
int gcs_ring_test_static(double* mem, double x, double y, double* z) { return gcs_ring_static((GcsRing*)mem, x, y, z); }
int gcs_ring_test_advance(double* mem, double* z, double h, int ends, const double* u0, const double* u1,
                          double max_step) {
    GcsJournal J;
    J.ends = ends;
    J.h = h;
    memcpy(J.u0, u0, sizeof J.u0);
    memcpy(J.u1, u1, sizeof J.u1);
    return gcs_ring_advance((GcsRing*)mem, z, h, &J, max_step);
}
const char* gcs_ring_test_reason(double* mem) { return ((GcsRing*)mem)->reason; }
#endif
