/* The elastic ring's dynamics in C (see gcs_ersfd_ring.h): ports of elastic_ring.ElasticERSFD.rate_bound,
 * cheap_rate_bound and static_ring, ring_films.solve_dense, ring_dynamics.advance, rk4_step, ring_step (the
 * L-stable SDIRK step with Newton, line search and halving) and ring_unit.hermite_journal, operation for
 * operation where the Python writes loops. The rates they step are in gcs_ersfd_ring_rate.c
 * (gcs_ersfd_ring_internal.h). */
#include "gcs_ersfd_ring_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define GAMMA_SDIRK (1.0 - 1.0 / sqrt(2.0))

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
        for (i = 0; i < n; ++i) gcs_ring_i_axpy(S + (size_t)i * n, R->Sc + ((size_t)c * n + i) * n, w[c], n);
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
        for (b = 0; b < n; ++b) T[(size_t)a * n + b] = gcs_ring_i_dot(D + (size_t)a * n, M + (size_t)b * n, n);
    memset(R->S, 0, sizeof(double) * (size_t)n * (size_t)n);
    for (a = 0; a < n; ++a)
        for (c = 0; c < n; ++c) gcs_ring_i_axpy(R->S + (size_t)a * n, T + (size_t)c * n, M[(size_t)a * n + c], n);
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
    int it, i;
    memset(z, 0, sizeof(double) * 2 * n);
    for (it = 0; it < 100; ++it) {
        gcs_ring_i_contact_balance(R, x, y, d, r, J); /* r = K d - Q_contact, J = K + the contact stiffness */
        for (i = 0; i < n; ++i) J[(size_t)i * n + i] += 1e-9 * R->kc; /* as ring.static_ring's regularisation */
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
