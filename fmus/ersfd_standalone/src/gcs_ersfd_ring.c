/* The elastic ring in C (see gcs_ersfd_ring.h), its packed model: the check of ersfd.ring_nb.pack and its
 * extra block (gcs_ring_problem), the work layout, gcs_ring_init (the model's arrays, the contact stiffness,
 * omega^2 of elastic_ring.ElasticERSFD._omega2_closed), and the test entry points. The rate is in
 * gcs_ersfd_ring_rate.c, the bounds and the steps in gcs_ersfd_ring_dynamics.c (gcs_ersfd_ring_internal.h). */
#include "gcs_ersfd_ring.h"

#include <math.h>
#include <string.h>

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

#ifdef GCS_RING_TEST_API
/* Test entry points (tests/standalone/test_elastic_ring.py; not in the FMU): a ring in one caller's block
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
