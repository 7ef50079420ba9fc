/* The exact minimum film thickness h_min of the surrogate's outputs (see gcs_ersfd_surrogate.h): a port of
 * ersfd.surrogate_nb.h_min_nb with ersfd/ring.py's ring_point_cos that visits fewer grid nodes and gives
 * the same value, bit for bit (tests/standalone/test_kernel.py), and the check of its geometry array.
 */
#include <math.h>

#include "gcs_ersfd_surrogate.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ring_point_cos (ersfd/ring.py), the deflection r only, split into what depends on the boss displacement
 * delta alone (RingBoss, once per boss and call) and on the node's cos(alpha) alone (precomputed by
 * gcs_h_min_prepare): the same operations in the same order, so the same values. */
typedef struct {
    double b, rdb2, bb, tbr; /* b, (R + delta - b)^2, b^2, 2 b R */
    double rho;              /* r >= (ca - cos(gamma)) rho at every node with ca >= cos(gamma), see below */
} RingBoss;

static RingBoss ring_boss(double delta, double R, double cg) {
    const double num_b = delta * (2.0 * R + delta);
    const double den_b = 2.0 * (R + delta - R * cg);
    RingBoss k;
    double rdb;
    k.b = num_b / den_b;
    rdb = R + delta - k.b;
    k.rdb2 = rdb * rdb;
    k.bb = k.b * k.b;
    k.tbr = 2.0 * k.b * R;
    /* r / (ca - cg) = 2 b R / (sqrt(Q) + R - b ca), Q = (R + delta - b)^2 - b^2 (1 - ca^2): the denominator
     * falls as ca grows (d/dca = b (b ca - sqrt Q) / sqrt Q < 0, as sqrt Q ~ R >> b), so the ratio is
     * smallest at the cavity edge ca = cg. That minimum, less 1e-12 (far more than the rounding of r), is a
     * lower bound of r at every node of this boss. */
    k.rho = 2.0 * k.b * R / (sqrt(k.rdb2 - k.bb * (1.0 - cg * cg)) + R - k.b * cg) * (1.0 - 1e-12);
    return k;
}

/* r at a node: ca = cos(alpha), sa2 = 1 - ca^2, dcg = ca - cos(gamma) */
static double ring_r(const RingBoss* k, double ca, double sa2, double dcg, double R) {
    const double sq = sqrt(k->rdb2 - k->bb * sa2);
    return k->tbr * dcg / (sq + R - k->b * ca);
}

/* Layout of the h_min table (gcs_h_min_prepare), n_in inner and n_out outer nodes, n_boss bosses:
 *   [0, 2 n_in)               inner nodes: 1 - ca^2, ca - cos(gamma)
 *   [2 n_in, +2 n_out)        outer nodes: the same
 *   [+0, +n_in)               inner node angles atan2(sin, cos) in [0, 2 pi), ascending
 *   [+n_in, +2 n_in)          the inner node index of each of those angles
 *   [+0, +n_out)              outer node indices grouped by boss, each group by descending ca
 *   [+0, +n_boss + 1)         where each boss's group starts (and the end) */
size_t gcs_h_min_table_size(const double* geo) {
    return 4 * (size_t)geo[5] + 3 * (size_t)geo[6] + (size_t)geo[4] + 1;
}

void gcs_h_min_prepare(const double* geo, double* table) {
    const long nb = (long)geo[4], n_in = (long)geo[5], n_out = (long)geo[6];
    const long o_ic = 7 + 2 * nb, o_is = o_ic + n_in, o_ia = o_is + 2 * n_in, o_ob = o_ia + n_in;
    const long o_oa = o_ob + n_out;
    const double cg = geo[3];
    double* ang = table + 2 * n_in + 2 * n_out;
    double* idx = ang + n_in;
    double* out_nodes = idx + n_in;
    double* start = out_nodes + n_out;
    long i, j, k, n = 0;
    for (i = 0; i < n_in; ++i) {
        const double ca = geo[o_ia + i];
        table[2 * i] = 1.0 - ca * ca;
        table[2 * i + 1] = ca - cg;
    }
    for (i = 0; i < n_out; ++i) {
        const double ca = geo[o_oa + i];
        table[2 * n_in + 2 * i] = 1.0 - ca * ca;
        table[2 * n_in + 2 * i + 1] = ca - cg;
    }
    for (i = 0; i < n_in; ++i) { /* insertion sort by angle (once per surrogate) */
        double a = atan2(geo[o_is + i], geo[o_ic + i]);
        if (a < 0.0) a += 2.0 * M_PI;
        for (j = i; j > 0 && ang[j - 1] > a; --j) {
            ang[j] = ang[j - 1];
            idx[j] = idx[j - 1];
        }
        ang[j] = a;
        idx[j] = (double)i;
    }
    for (k = 0; k < nb; ++k) { /* the outer nodes of boss k, by descending ca */
        start[k] = (double)n;
        for (i = 0; i < n_out; ++i) {
            if ((long)geo[o_ob + i] != k) continue;
            for (j = n; j > (long)start[k] && geo[o_oa + (long)out_nodes[j - 1]] < geo[o_oa + i]; --j)
                out_nodes[j] = out_nodes[j - 1];
            out_nodes[j] = (double)i;
            ++n;
        }
    }
    start[nb] = (double)n;
}

/* Inner node i: its lower bound lo (r >= 0), and the new best (h = lo + r if lo and the bound of r allow it
 * to beat best). */
static double inner_node(long i, double x, double y, const double* geo, const double* table, const double* delta,
                         const RingBoss* boss, double best, double* lo_out) {
    const long nb = (long)geo[4], n_in = (long)geo[5];
    const long o_ic = 7 + 2 * nb, o_is = o_ic + n_in, o_ib = o_is + n_in, o_ia = o_ib + n_in;
    const double lo = geo[0] - x * geo[o_ic + i] - y * geo[o_is + i];
    *lo_out = lo;
    if (lo < best) {
        const long bk = (long)geo[o_ib + i];
        double r = 0.0;
        if (delta[bk] > 0.0) {
            const double dcg = table[2 * i + 1];
            /* h >= lo + dcg rho (see ring_boss): no need to compute r when that cannot beat best */
            if (dcg > 0.0 && lo + dcg * boss[bk].rho >= best) return best;
            r = ring_r(&boss[bk], geo[o_ia + i], table[2 * i], dcg, geo[2]);
        }
        best = fmin(best, lo + r);
    }
    return best;
}

double gcs_h_min(double x, double y, const double* geo, const double* table, double* work) {
    const double c1 = geo[0], c2 = geo[1], R = geo[2], cg = geo[3];
    const long nb = (long)geo[4], n_in = (long)geo[5], n_out = (long)geo[6];
    const long o_bc = 7, o_bs = o_bc + nb, o_oa = o_bs + nb + 4 * n_in + n_out;
    const double* t_out = table + 2 * n_in;
    const double* ang = t_out + 2 * n_out;
    const double* idx = ang + n_in;
    const double* out_nodes = idx + n_in;
    const double* start = out_nodes + n_out;
    const double e = sqrt(x * x + y * y);
    double* delta = work;
    RingBoss* boss = (RingBoss*)(void*)(work + nb); /* 5 doubles per boss */
    double dmax = 0.0, best = HUGE_VAL;
    long k, i;
    for (k = 0; k < nb; ++k) {
        const double d = x * geo[o_bc + k] + y * geo[o_bs + k];
        delta[k] = d > 0.0 ? d : 0.0;
        dmax = dmax > delta[k] ? dmax : delta[k];
        if (delta[k] > 0.0) boss[k] = ring_boss(delta[k], R, cg);
    }
    /* Inner film: h = lo + r, lo = c1 - x cos(theta) - y sin(theta) = c1 - e cos(theta - beta), r >= 0.
     * h_min_nb takes the minimum of h over the nodes, skipping a node when lo >= best. The same minimum
     * here, visiting only the nodes near beta (in angular order, table from gcs_h_min_prepare): the nodes
     * left out have lo >= best, so they cannot lower it, and every h taken is computed as there: the
     * result is h_min_nb's, bit for bit (tests/standalone/test_kernel.py). */
    if (e == 0.0 || n_in < 3) {
        double lo;
        for (i = 0; i < n_in; ++i) best = inner_node(i, x, y, geo, table, delta, boss, best, &lo);
    } else {
        /* lo = c1 - e cos(theta - beta) grows with |theta - beta| up to pi: from the two nodes around beta,
         * walk outwards in both directions and stop at the first node with lo >= best + 1e-12 c1 (the margin
         * covers the rounding of lo): every node beyond it on that side has lo >= best. */
        const double margin = 1e-12 * c1;
        double beta = atan2(y, x), lo;
        long lo_i = 0, hi_i = n_in, pos, step;
        if (beta < 0.0) beta += 2.0 * M_PI;
        while (lo_i < hi_i) { /* the first node angle >= beta */
            const long mid = (lo_i + hi_i) / 2;
            if (ang[mid] < beta) lo_i = mid + 1;
            else hi_i = mid;
        }
        pos = lo_i % n_in;
        best = inner_node((long)idx[pos], x, y, geo, table, delta, boss, best, &lo);
        best = inner_node((long)idx[(pos + n_in - 1) % n_in], x, y, geo, table, delta, boss, best, &lo);
        for (step = 1; step < n_in; ++step) { /* counter-clockwise */
            best = inner_node((long)idx[(pos + step) % n_in], x, y, geo, table, delta, boss, best, &lo);
            if (lo >= best + margin) break;
        }
        for (step = 2; step <= n_in; ++step) { /* clockwise */
            best = inner_node((long)idx[(pos + n_in - step) % n_in], x, y, geo, table, delta, boss, best, &lo);
            if (lo >= best + margin) break;
        }
    }
    /* Outer film: h = c2 - r, nodes of an unpushed boss give c2. h_min_nb takes the nodes of a pushed boss
     * when c2 - delta < best. Along one boss's nodes r falls with cos(alpha) (the ring's arc): visited by
     * descending cos(alpha), the rest of them have h >= c2 - r (1 + 2e-12) (the relative margin bounds the
     * rounding of r, ~1e-15), so the visit stops there once that cannot beat best: the same minimum. */
    if (c2 - dmax < best) {
        for (k = 0; k < nb; ++k) {
            const long first = (long)start[k], end = (long)start[k + 1];
            if (first == end) continue;
            if (delta[k] == 0.0) {
                best = fmin(best, c2);
            } else if (c2 - delta[k] < best) {
                for (i = first; i < end; ++i) {
                    const long node = (long)out_nodes[i];
                    const double r = ring_r(&boss[k], geo[o_oa + node], t_out[2 * node], t_out[2 * node + 1], R);
                    best = fmin(best, c2 - r);
                    if (c2 - r * (1.0 + 2e-12) >= best) break;
                }
            }
        }
    }
    return best;
}

/* A non-negative integer stored as a double (the counts of the geometry array). */
static int is_count(double v, double lo, double hi) { return v >= lo && v <= hi && v == floor(v); }

const char* gcs_geometry_problem(const double* geo, size_t n) {
    long nb, n_in, n_out, i;
    if (n < 7) return "shorter than its header";
    if (!(geo[0] > 0.0) || !(geo[1] > 0.0) || !(geo[2] > 0.0) || !isfinite(geo[3])) return "radii out of range";
    if (!is_count(geo[4], 2, 4096) || !is_count(geo[5], 0, 1e9) || !is_count(geo[6], 0, 1e9))
        return "counts out of range";
    nb = (long)geo[4];
    n_in = (long)geo[5];
    n_out = (long)geo[6];
    if ((double)n != 7.0 + 2.0 * nb + 4.0 * n_in + 2.0 * n_out) return "length does not match its counts";
    for (i = 0; i < n_in; ++i)
        if (!is_count(geo[7 + 2 * nb + 2 * n_in + i], 0, (double)(nb - 1))) return "inner boss index out of range";
    for (i = 0; i < n_out; ++i)
        if (!is_count(geo[7 + 2 * nb + 4 * n_in + i], 0, (double)(nb - 1))) return "outer boss index out of range";
    return 0;
}

