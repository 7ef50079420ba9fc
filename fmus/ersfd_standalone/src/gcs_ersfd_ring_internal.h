/* Internals of the elastic ring shared by its files: gcs_ersfd_ring.c (the packed model, the work layout,
 * gcs_ring_init) calls gcs_ersfd_ring_dynamics.c (the stability bounds, RK4, the SDIRK step, advance, the
 * static ring), which calls gcs_ersfd_ring_rate.c (the films, the rate and the linearised rate). Calls go
 * that one way. Not part of any interface: the rest of the C code uses gcs_ersfd_ring.h only. */
#ifndef GCS_ERSFD_RING_INTERNAL_H
#define GCS_ERSFD_RING_INTERNAL_H

#include "gcs_ersfd_ring.h"

/* gcs_ersfd_ring_rate.c: the products both the rate and the dynamics use */
/* sum_j a[j] b[j] (n terms), in the order of ring_nb's reassociated dot products (gcs_ersfd_ring_rate.c) */
double gcs_ring_i_dot(const double* a, const double* b, int n);
/* y += a x (n) */
void gcs_ring_i_axpy(double* y, const double* x, double a, int n);
/* out = A x, A m x n row-major: one gcs_ring_i_dot a row */
void gcs_ring_i_matvec(const double* A, const double* x, int m, int n, double* out);
/* The bosses' contact forces at journal (x, y) and ring deflection d into R->fin, R->fout; b = K d - Q_contact
 * (n) and Kt = K + the active contacts' stiffness on the diagonal (n x n); R->zg is overwritten */
void gcs_ring_i_contact_balance(GcsRing* R, double x, double y, const double* d, double* b, double* Kt);

#endif
