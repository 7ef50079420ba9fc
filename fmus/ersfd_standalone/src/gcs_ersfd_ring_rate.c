/* The elastic ring's rates in C (see gcs_ersfd_ring.h): ports of ersfd.ring_nb._rate,
 * ring_films.film_response_one, film_response_modes, film_matrices, reynolds.film_operator, cubed_ratio and
 * elastic_ring.ElasticERSFD.rate (linearise=True: the films' damping and the Jacobian), operation for
 * operation where the Python writes loops (the numpy products are summed in index order here). The dot
 * product, axpy and matvec are shared with gcs_ersfd_ring_dynamics.c (gcs_ersfd_ring_internal.h). */
#include "gcs_ersfd_ring_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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
double gcs_ring_i_dot(const double* a, const double* b, int n) {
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

/* gcs_ring_i_dot(a, b) and gcs_ring_i_dot(a, c) in one pass over a */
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
void gcs_ring_i_axpy(double* y, const double* x, double a, int n) {
    const __m128d va = _mm_set1_pd(a);
    int j = 0;
    for (; j + 2 <= n; j += 2) _mm_storeu_pd(y + j, _mm_add_pd(_mm_loadu_pd(y + j), _mm_mul_pd(_mm_loadu_pd(x + j), va)));
    for (; j < n; ++j) y[j] += x[j] * a;
}
#else
double gcs_ring_i_dot(const double* a, const double* b, int n) {
    double p[8] = {0, 0, 0, 0, 0, 0, 0, 0}, r;
    int j = 0, k;
    for (; j + 8 <= n; j += 8)
        for (k = 0; k < 8; ++k) p[k] += a[j + k] * b[j + k];
    r = ((p[0] + p[4]) + (p[2] + p[6])) + ((p[1] + p[5]) + (p[3] + p[7]));
    for (; j < n; ++j) r += a[j] * b[j];
    return r;
}

static void dot2(const double* a, const double* b, const double* c, int n, double* rb, double* rc) {
    *rb = gcs_ring_i_dot(a, b, n);
    *rc = gcs_ring_i_dot(a, c, n);
}

void gcs_ring_i_axpy(double* y, const double* x, double a, int n) {
    int j;
    for (j = 0; j < n; ++j) y[j] += x[j] * a;
}
#endif

static void thickness(double base, double sign, double xc, double yc, const double* cosv, const double* sinv,
                      const double* psi, const double* d, int m, int n, double* out) {
    int i;
    for (i = 0; i < m; ++i) {
        const double acc = gcs_ring_i_dot(psi + (size_t)i * n, d, n);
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

void gcs_ring_i_matvec(const double* A, const double* x, int m, int n, double* out) {
    int i;
    for (i = 0; i < m; ++i) out[i] = gcs_ring_i_dot(A + (size_t)i * n, x, n);
}

void gcs_ring_i_contact_balance(GcsRing* R, double x, double y, const double* d, double* b, double* Kt) {
    const int n = R->n;
    double* qc = R->zg;
    int i, k;
    gcs_ring_i_matvec(R->K, d, n, n, b);
    memcpy(Kt, R->K, sizeof(double) * (size_t)n * n);
    for (k = 0; k < R->nb; ++k) {
        const int a = (int)R->inner[k], o = (int)R->outer[k];
        const double s_in = x * R->bcos[k] + y * R->bsin[k] - d[a] + R->interf, s_out = d[o] + R->interf;
        R->fin[k] = R->kc * (s_in < 0.0 ? 0.0 : s_in);
        R->fout[k] = R->kc * (s_out < 0.0 ? 0.0 : s_out);
    }
    /* q_c as ElasticERSFD._contact_q: zeros, += at the inner bosses, -= at the outer ones */
    memset(qc, 0, sizeof(double) * (size_t)n);
    for (k = 0; k < R->nb; ++k) qc[(int)R->inner[k]] += R->fin[k];
    for (k = 0; k < R->nb; ++k) qc[(int)R->outer[k]] -= R->fout[k];
    for (i = 0; i < n; ++i) b[i] = b[i] - qc[i];
    memset(qc, 0, sizeof(double) * (size_t)n); /* the contact stiffness diagonal */
    for (k = 0; k < R->nb; ++k) qc[(int)R->inner[k]] = R->fin[k] > 0 ? R->kc : 0.0;
    for (k = 0; k < R->nb; ++k) qc[(int)R->outer[k]] = R->fout[k] > 0 ? R->kc : 0.0;
    for (i = 0; i < n; ++i) Kt[(size_t)i * n + i] += qc[i];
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
    for (i = 0; i < N1; ++i) gcs_ring_i_axpy(R->q, R->psi1 + (size_t)i * n, R->s1 * R->zi[i], n);
    for (i = 0; i < N2; ++i) gcs_ring_i_axpy(R->q, R->psi2 + (size_t)i * n, R->s2 * R->zo[i], n);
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
    gcs_ring_i_matvec(R->K, d, n, n, R->tmp_n);
    for (i = 0; i < n; ++i) R->q[i] -= R->tmp_n[i];
    gcs_ring_i_matvec(R->Minv, R->q, n, n, R->tmp_n);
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
            for (k = 0; k < m1; ++k) gcs_ring_i_axpy(P, R->phi1 + (size_t)k * R->nz1, R->X1[(size_t)k * N1 + i], half1);
            for (j = 0; j < half1; ++j)
                if (P[j] > pm1) pm1 = P[j];
        }
        for (i = 0; i < N2; ++i) {
            memset(P, 0, sizeof(double) * (size_t)half2);
            for (k = 0; k < m2; ++k) gcs_ring_i_axpy(P, R->phi2 + (size_t)k * R->nz2, R->X2[(size_t)k * N2 + i], half2);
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
        for (i = 0; i < N1; ++i) gcs_ring_i_axpy(col, R->psi1 + (size_t)i * n, R->s1 * Z1[(size_t)(b + 1) * N1 + i], n);
        for (i = 0; i < N2; ++i) gcs_ring_i_axpy(col, R->psi2 + (size_t)i * n, R->s2 * Z2[(size_t)b * N2 + i], n);
    }
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j) D[(size_t)i * n + j] = R->S[(size_t)j * n + i];
    gcs_ring_i_contact_balance(R, x, y, d, bvec, Kt); /* b = K d - Q_contact, Kt = K + the contact stiffness */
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
                    gcs_ring_i_axpy(rk, Kt + (size_t)k * n, a, n);
                    gcs_ring_i_axpy(rd, D + (size_t)k * n, a, n);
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
