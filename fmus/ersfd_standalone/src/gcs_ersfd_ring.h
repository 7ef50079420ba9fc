/* The elastic ring of the ERSFD in C: a port of the Python reference (fmus/ersfd_damper/ersfd/ring_nb.py,
 * ring_films.py, elastic_ring.py, ring_dynamics.py, ring_unit.py), which stays the authority.
 *
 * The model is the packed float64 array of ersfd.ring_nb.pack (the ring with its mass) and an "extra" block
 * written by gearcosim.builtin.standalone.pack_ring (the axial mode shapes and the outer film's force
 * weights for the outputs, the cavities' unit damping S_c of the cheap stability bound, M^-1/2). Both are
 * read from a .gcsring resource by gcs_ersfd_ring_library.c; the ring's files only compute (calls going
 * one way, gcs_ersfd_ring.c -> gcs_ersfd_ring_dynamics.c -> gcs_ersfd_ring_rate.c, through
 * gcs_ersfd_ring_internal.h):
 *
 *   - gcs_ersfd_ring.c: the check of the packed model (gcs_ring_problem), the work layout, gcs_ring_init;
 *   - gcs_ersfd_ring_rate.c: gcs_ring_rate: ring_nb._rate (journal admission, film thickness from the
 *     shape functions, one Reynolds solve per film, boss contacts, the ring's acceleration, the force on
 *     the journal), with the cavities' smallest thickness and the outputs of ElasticERSFD._film_result
 *     when asked; gcs_ring_rate_lin: ElasticERSFD.rate(..., linearise=True) for the ring with its mass:
 *     the films' damping D and the Jacobian [[0, I], [-M^-1 (K + K_contact), M^-1 D]];
 *   - gcs_ersfd_ring_dynamics.c: the cheap and the tight stability bounds (ElasticERSFD.cheap_rate_bound,
 *     rate_bound), RK4, the L-stable SDIRK step with Newton, line search and halving, advance with
 *     max_step (ring_dynamics.advance), the static ring (ElasticERSFD.static_ring).
 *
 * No allocation (the work array is the caller's: gcs_ring_work_size doubles), no I/O, no globals.
 */
#ifndef GCS_ERSFD_RING_H
#define GCS_ERSFD_RING_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Layout of ersfd.ring_nb.pack: header slots, then the arrays at the offsets stored from slot 22 on. */
#define GCS_RING_FORMAT 1
#define GCS_RING_N_ARRAYS 26
#define GCS_RING_HEADER (22 + GCS_RING_N_ARRAYS)
enum {
    GCS_RH_FORMAT = 0, GCS_RH_N, GCS_RH_NB, GCS_RH_NCAV1, GCS_RH_NI1, GCS_RH_NCAV2, GCS_RH_NI2, GCS_RH_M1,
    GCS_RH_M2, GCS_RH_SAT, GCS_RH_TOTAL, GCS_RH_C1, GCS_RH_C2, GCS_RH_EPSLIM, GCS_RH_KC, GCS_RH_INTERF,
    GCS_RH_S1, GCS_RH_S2, GCS_RH_IDTH1, GCS_RH_IDTH2, GCS_RH_FS1, GCS_RH_FS2, GCS_RH_OFF
};
/* The extra block (gearcosim.builtin.standalone.pack_ring): 8 header slots, then phi_in (m1 x nz1),
 * phi_out (m2 x nz2), fcos_out, fsin_out (N2 each), S_c (n_cav_inner + n_cav_outer, n, n), M^-1/2 (n, n). */
#define GCS_RING_EXTRA_FORMAT 1
#define GCS_RING_EXTRA_HEADER 8
enum { GCS_RX_FORMAT = 0, GCS_RX_NZ1, GCS_RX_NZ2, GCS_RX_PS1, GCS_RX_PS2, GCS_RX_NCAV, GCS_RX_OMEGA2, GCS_RX_RESERVED };

/* Constants of ersfd.ring_dynamics. */
#define GCS_RING_MAX_STAGE_NEWTON 12
#define GCS_RING_STAGE_TOL 5e-8
#define GCS_RING_MAX_HALVINGS 10
#define GCS_RING_RK4_LIMIT 2.0
#define GCS_RING_EXPLICIT_FACTOR 4
#define GCS_RING_CHEAP_STEPS 3

typedef enum {
    GCS_RING_OK = 0,
    GCS_RING_CONTACT = 1, /* ersfd.ContactError: the journal at the contact limit or a film closing */
    GCS_RING_NO_CONVERGENCE = 2, /* ring_dynamics.RingStepError after every halving, or the static ring */
    GCS_RING_SINGULAR = 3        /* a singular Newton matrix (Python: ZeroDivisionError) */
} GcsRingStatus;

/* The outputs of ElasticERSFD._film_result (SI). */
typedef struct {
    double Fx, Fy, eps, beta, h_min, p_max_inner, p_max_outer, Fx_outer, Fy_outer;
    int saturated;
} GcsRingOut;

/* How the journal moves over a communication step of length h (ring_unit.RingUnit.step): "hold" (u1 at
 * the start, moving on with its velocity) or "ends" (the cubic Hermite curve from u0 at 0 to u1 at h). */
typedef struct {
    int ends;
    double h;
    double u0[4], u1[4];
} GcsJournal;

typedef struct {
    /* sizes and scalars */
    int n, nb, nc1, ni1, nc2, ni2, m1, m2, nz1, nz2, ncav;
    int N1, N1m, N1e, N2, N2m, N2e;
    double c1, c2, eps_lim, kc, interf, s1, s2, idth1, idth2, fs1, fs2, ps1, ps2, omega2;
    int saturate, total;
    /* the model's arrays (views into the caller's data) */
    const double *psi1, *psi1m, *psi1e, *psi2, *psi2m, *psi2e;
    const double *cos1, *sin1, *cos1m, *sin1m, *cos1e, *sin1e;
    const double *lam1, *src1, *wint1, *lam2, *src2, *wint2, *fcos1, *fsin1;
    const double *K, *Minv, *bcos, *bsin, *inner, *outer;
    const double *phi1, *phi2, *fcos2, *fsin2, *Sc, *Misqrt;
    /* work (views into the caller's work array) */
    double *h1, *h1m, *h1e, *h2, *h2m, *h2e, *G1, *G2, *lo, *up, *dg0, *h3, *cp, *dp, *inv, *X1, *X2, *zi, *zo;
    double *q, *tmp_n, *fin, *fout;
    double *G1L, *G2L, *X1L, *X2L, *Z1, *Z2, *D, *Kt, *MK, *S, *S2, *ediag, *eoff;
    double *k1, *k2, *k3, *k4, *zw, *zs, *hmin, *base, *zc, *g, *zt, *gt, *dz, *rate_c, *rate_t, *jac_c, *jac_t;
    double *A, *rhs, *stage0, *guess, *zg;
    char reason[512]; /* why the last call failed */
} GcsRing;

/* Check the packed model and its extra block: NULL, or what is wrong with them. */
const char* gcs_ring_problem(const double* data, size_t n_data, const double* extra, size_t n_extra);
/* Doubles of work gcs_ring_init needs. */
size_t gcs_ring_work_size(const double* data, const double* extra);
/* Point R at the model and the work array (gcs_ring_work_size doubles); k_contact (N/m), interference (m),
 * saturate (contact = "saturate"), total (journal_force = "total") are applied here (not in the data). */
void gcs_ring_init(GcsRing* R, const double* data, const double* extra, double* work, double k_contact,
                   double interference, int saturate, int total);

int gcs_ring_n_state(const GcsRing* R);
/* The ring's state rate (2n) and, where not NULL, each cavity's smallest normalised thickness (ncav) and
 * the outputs. GCS_RING_OK or GCS_RING_CONTACT (R->reason). */
GcsRingStatus gcs_ring_rate(GcsRing* R, double x, double y, double vx, double vy, const double* z, double* zdot,
                            double* hmin, GcsRingOut* out);
/* The linearised rate: the state rate, the films' damping into R->D and, where jac is not NULL, the
 * Jacobian (2n x 2n, row-major). */
GcsRingStatus gcs_ring_rate_lin(GcsRing* R, double x, double y, double vx, double vy, const double* z,
                                double* zdot, double* jac);
/* The bounds (1/s): from each cavity's smallest thickness, and from R->D of the last gcs_ring_rate_lin. */
double gcs_ring_cheap_bound(GcsRing* R, const double* hmin);
double gcs_ring_tight_bound(GcsRing* R);
/* Largest eigenvalue modulus of a symmetric n x n matrix a (overwritten); work: 4 n doubles. */
double gcs_sym_spectral_radius(double* a, int n, double* work);
/* Largest eigenvalue of a symmetric n x n matrix a (overwritten); work: 4 n doubles. */
double gcs_sym_max_eigenvalue(double* a, int n, double* work);
/* The journal's state at tau (0 <= tau <= h) of a step. */
void gcs_journal_at(const GcsJournal* J, double tau, double u[4]);
/* Advance the ring state z (2n, in place; unchanged on failure) over h (s); max_step <= 0: one implicit
 * step (halved where its Newton fails). */
GcsRingStatus gcs_ring_advance(GcsRing* R, double* z, double h, const GcsJournal* J, double max_step);
/* The static ring with the journal held at (x, y) (m) into z (2n; velocities zero). */
GcsRingStatus gcs_ring_static(GcsRing* R, double x, double y, double* z);

#ifdef __cplusplus
}
#endif

#endif
