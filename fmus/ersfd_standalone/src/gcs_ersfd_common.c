/* The bottom of the standalone damper, below the instance (gcs_ersfd_damper.c) and the libraries
 * (gcs_ersfd_library.c, gcs_ersfd_ring_library.c): the variable table and start values, the parameter
 * accessors and the checks the surrogates and the rings share, and the text of messages (as Python's repr).
 * It calls no other file of the damper.
 */
#include "gcs_ersfd_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gcs_config.h"

/* ------------------------------------------------------------------ variables (read-only tables) */
typedef struct {
    const char* name;
    unsigned char type, causality, slot;
} VarInfo;

#define RING_OUT_VARS(side, base)                                                                           \
    {"ring_" side "_0", GCS_T_REAL, GCS_C_OUTPUT, base}, {"ring_" side "_1", GCS_T_REAL, GCS_C_OUTPUT, base + 1}, \
        {"ring_" side "_2", GCS_T_REAL, GCS_C_OUTPUT, base + 2}, {"ring_" side "_3", GCS_T_REAL, GCS_C_OUTPUT, base + 3}, \
        {"ring_" side "_4", GCS_T_REAL, GCS_C_OUTPUT, base + 4}, {"ring_" side "_5", GCS_T_REAL, GCS_C_OUTPUT, base + 5}, \
        {"ring_" side "_6", GCS_T_REAL, GCS_C_OUTPUT, base + 6}, {"ring_" side "_7", GCS_T_REAL, GCS_C_OUTPUT, base + 7}

static const VarInfo VARS[GCS_N_VR] = {
    {"x", GCS_T_REAL, GCS_C_INPUT, 0},
    {"y", GCS_T_REAL, GCS_C_INPUT, 1},
    {"vx", GCS_T_REAL, GCS_C_INPUT, 2},
    {"vy", GCS_T_REAL, GCS_C_INPUT, 3},
    {"L", GCS_T_REAL, GCS_C_PARAMETER, 4},
    {"mu", GCS_T_REAL, GCS_C_PARAMETER, 5},
    {"h_boss", GCS_T_REAL, GCS_C_PARAMETER, 6},
    {"c1", GCS_T_REAL, GCS_C_PARAMETER, 7},
    {"c2", GCS_T_REAL, GCS_C_PARAMETER, 8},
    {"boss_width", GCS_T_REAL, GCS_C_PARAMETER, 9},
    {"Rj", GCS_T_REAL, GCS_C_PARAMETER, 10},
    {"t", GCS_T_REAL, GCS_C_PARAMETER, 11},
    {"E", GCS_T_REAL, GCS_C_PARAMETER, 12},
    {"theta0", GCS_T_REAL, GCS_C_PARAMETER, 13},
    {"eps_limit", GCS_T_REAL, GCS_C_PARAMETER, 14},
    {"n_boss", GCS_T_INTEGER, GCS_C_PARAMETER, 0},
    {"n_theta", GCS_T_INTEGER, GCS_C_PARAMETER, 1},
    {"n_z", GCS_T_INTEGER, GCS_C_PARAMETER, 2},
    {"model", GCS_T_STRING, GCS_C_PARAMETER, 0},
    {"backend", GCS_T_STRING, GCS_C_PARAMETER, 1},
    {"film", GCS_T_STRING, GCS_C_PARAMETER, 2},
    {"journal_force", GCS_T_STRING, GCS_C_PARAMETER, 3},
    {"contact", GCS_T_STRING, GCS_C_PARAMETER, 4},
    {"feed_holes", GCS_T_STRING, GCS_C_PARAMETER, 5},
    {"Fx", GCS_T_REAL, GCS_C_OUTPUT, 24},
    {"Fy", GCS_T_REAL, GCS_C_OUTPUT, 25},
    {"eps", GCS_T_REAL, GCS_C_OUTPUT, 26},
    {"beta", GCS_T_REAL, GCS_C_OUTPUT, 27},
    {"h_min", GCS_T_REAL, GCS_C_OUTPUT, 28},
    {"p_max_inner", GCS_T_REAL, GCS_C_OUTPUT, 29},
    {"p_max_outer", GCS_T_REAL, GCS_C_OUTPUT, 30},
    {"Fx_outer", GCS_T_REAL, GCS_C_OUTPUT, 31},
    {"Fy_outer", GCS_T_REAL, GCS_C_OUTPUT, 32},
    {"ring", GCS_T_STRING, GCS_C_PARAMETER, 6},
    {"k_contact", GCS_T_REAL, GCS_C_PARAMETER, 34},
    {"interference", GCS_T_REAL, GCS_C_PARAMETER, 35},
    {"n_per", GCS_T_INTEGER, GCS_C_PARAMETER, 3},
    {"ring_inertia", GCS_T_BOOLEAN, GCS_C_PARAMETER, GCS_BOOL_RING_INERTIA},
    {"ring_inputs_at_step_end", GCS_T_BOOLEAN, GCS_C_PARAMETER, GCS_BOOL_STEP_END},
    RING_OUT_VARS("in", 39),
    RING_OUT_VARS("out", 47),
    {"ring_max_step", GCS_T_REAL, GCS_C_PARAMETER, 55},
    {"?", GCS_T_NONE, GCS_C_INPUT, 0}, /* the Python FMU's surrogate_file: no variable here */
    {"saturated", GCS_T_BOOLEAN, GCS_C_OUTPUT, GCS_BOOL_SATURATED},
    {"time", GCS_T_REAL, GCS_C_INDEPENDENT, 58},
};

/* Start values and allowed values of the parameters: generated into gcs_config.h from the Python slave's
 * tables (ersfd_damper_slave.REAL_PARAMS, INT_PARAMS, STRING_PARAMS), so both FMUs start alike. */
static const double REAL_START[GCS_N_REAL_PARAMS] = {GCS_REAL_START_VALUES};
static const int32_t INT_START[GCS_N_INT_PARAMS] = {GCS_INT_START_VALUES};
static const char* const STRING_START[GCS_N_STRING_PARAMS] = {GCS_STRING_START_VALUES};
static const int32_t BOOL_START[GCS_N_BOOL_PARAMS] = {GCS_BOOL_START_VALUES};

GcsType gcs_var_type(unsigned vr) { return vr < GCS_N_VR ? (GcsType)VARS[vr].type : GCS_T_NONE; }
GcsCausality gcs_var_causality(unsigned vr) { return vr < GCS_N_VR ? (GcsCausality)VARS[vr].causality : GCS_C_INPUT; }
const char* gcs_var_name(unsigned vr) { return vr < GCS_N_VR ? VARS[vr].name : "?"; }
int gcs_var_slot(unsigned vr) { return vr < GCS_N_VR ? (int)VARS[vr].slot : 0; }
unsigned gcs_string_vr(int i) { return i < 6 ? (unsigned)(GCS_VR_MODEL + i) : (unsigned)GCS_VR_RING; }

void gcs_i_copy_string(char* dst, size_t cap, const char* src) {
    size_t n = src ? strlen(src) : 0;
    if (n >= cap) n = cap - 1;
    if (n) memcpy(dst, src, n);
    dst[n] = '\0';
}

void gcs_i_start_values(GcsValues* v) {
    unsigned vr;
    int r = 0, k = 0, b = 0, i;
    memset(v, 0, sizeof *v);
    for (vr = 0; vr < GCS_N_VR; ++vr) { /* the generated start values are in value-reference order */
        if (VARS[vr].causality != GCS_C_PARAMETER) continue;
        if (VARS[vr].type == GCS_T_REAL) v->real[vr] = REAL_START[r++];
        else if (VARS[vr].type == GCS_T_INTEGER) v->integer[VARS[vr].slot] = INT_START[k++];
        else if (VARS[vr].type == GCS_T_BOOLEAN) v->boolean[VARS[vr].slot] = BOOL_START[b++];
    }
    for (i = 0; i < GCS_N_STRING_PARAMS; ++i) gcs_i_copy_string(v->string[i], GCS_STRING_MAX, STRING_START[i]);
    /* the centred journal at rest: zero force and pressure, h_min = min(c1, c2) of the start values */
    v->real[GCS_VR_H_MIN] = GCS_H_MIN_START;
}

/* ------------------------------------------------------------------ formatting as Python's repr */
void gcs_i_repr_double(char* buf, size_t cap, double v) {
    int p;
    if (isnan(v)) {
        gcs_i_copy_string(buf, cap, "nan");
        return;
    }
    if (isinf(v)) {
        gcs_i_copy_string(buf, cap, v > 0 ? "inf" : "-inf");
        return;
    }
    for (p = 1; p <= 17; ++p) { /* the shortest %g that reads back to v */
        snprintf(buf, cap, "%.*g", p, v);
        if (strtod(buf, NULL) == v) break;
    }
    if (!strpbrk(buf, ".en")) { /* 2 -> 2.0 */
        size_t n = strlen(buf);
        if (n + 2 < cap) memcpy(buf + n, ".0", 3);
    }
}

/* Append printf-style text to d->msg (truncating safely). */
void gcs_i_append(GcsDamper* d, const char* text) {
    size_t n = strlen(d->msg);
    if (n + 1 < sizeof d->msg) gcs_i_copy_string(d->msg + n, sizeof d->msg - n, text);
}

void gcs_i_append_value(GcsDamper* d, double v) {
    char num[40];
    gcs_i_repr_double(num, sizeof num, v);
    gcs_i_append(d, num);
}

void gcs_i_append_quoted(GcsDamper* d, const char* s) {
    gcs_i_append(d, "'");
    gcs_i_append(d, s);
    gcs_i_append(d, "'");
}

/* NULL-terminated lists of the allowed values of each String parameter (from the Python slave's tables) */
static const char* const ALLOWED[GCS_N_STRING_PARAMS][4] = {GCS_ALLOWED_VALUES};

/* ------------------------------------------------------------------ parameters */
const char* gcs_i_sparam(const GcsValues* v, unsigned vr) { return v->string[gcs_var_slot(vr)]; }
static double rparam(const GcsValues* v, unsigned vr) { return v->real[vr]; }

int gcs_i_params_equal(const GcsValues* a, const GcsValues* b) {
    unsigned i;
    for (i = 0; i < GCS_N_VR; ++i)
        if (gcs_var_type(i) == GCS_T_REAL && gcs_var_causality(i) == GCS_C_PARAMETER && !(a->real[i] == b->real[i]) &&
            !(isnan(a->real[i]) && isnan(b->real[i])))
            return 0;
    for (i = 0; i < GCS_N_INT_PARAMS; ++i)
        if (a->integer[i] != b->integer[i]) return 0;
    for (i = 0; i < GCS_N_STRING_PARAMS; ++i)
        if (strcmp(a->string[i], b->string[i]) != 0) return 0;
    for (i = 0; i < GCS_N_BOOL_PARAMS; ++i)
        if (a->boolean[i] != b->boolean[i]) return 0;
    return 1;
}

void gcs_i_wanted_meta(const GcsValues* v, double* meta) {
    const double h = rparam(v, GCS_VR_H_BOSS);
    const double c1 = rparam(v, GCS_VR_C1), c2 = rparam(v, GCS_VR_C2);
    meta[0] = rparam(v, GCS_VR_L);
    meta[1] = rparam(v, GCS_VR_MU);
    meta[2] = h;
    meta[3] = c1 > 0 ? c1 : h;
    meta[4] = c2 > 0 ? c2 : h;
    meta[5] = rparam(v, GCS_VR_BOSS_WIDTH);
    meta[6] = rparam(v, GCS_VR_RJ);
    meta[7] = rparam(v, GCS_VR_T);
    meta[8] = rparam(v, GCS_VR_E);
    meta[9] = rparam(v, GCS_VR_THETA0);
    meta[10] = rparam(v, GCS_VR_EPS_LIMIT);
    meta[11] = (double)v->integer[0];
    meta[12] = v->integer[1] != 0 ? (double)v->integer[1] : (double)GCS_DEFAULT_N_THETA;
    meta[13] = v->integer[2] != 0 ? (double)v->integer[2] : (double)GCS_DEFAULT_N_Z;
}

/* The parameters the surrogates and the packed rings share, as the Python slave checks them. */
int gcs_i_check_common(GcsDamper* d) {
    int i, j;
    d->msg[0] = '\0';
    for (i = 0; i < GCS_N_STRING_PARAMS; ++i) { /* as the Python slave: one of the allowed values */
        int ok = 0;
        for (j = 0; ALLOWED[i][j]; ++j) ok |= strcmp(d->v.string[i], ALLOWED[i][j]) == 0;
        if (!ok) {
            gcs_i_append(d, "parameter ");
            gcs_i_append(d, gcs_var_name(gcs_string_vr(i)));
            gcs_i_append(d, " = ");
            gcs_i_append_quoted(d, d->v.string[i]);
            gcs_i_append(d, " is not one of (");
            for (j = 0; ALLOWED[i][j]; ++j) {
                gcs_i_append(d, j ? ", " : "");
                gcs_i_append_quoted(d, ALLOWED[i][j]);
            }
            gcs_i_append(d, ")");
            return 0;
        }
    }
    for (i = GCS_VR_C1; i <= GCS_VR_C2; ++i) {
        const double c = d->v.real[i];
        if (!(isfinite(c) && c >= 0)) {
            gcs_i_append(d, "parameter ");
            gcs_i_append(d, gcs_var_name((unsigned)i));
            gcs_i_append(d, " = ");
            gcs_i_append_value(d, c);
            gcs_i_append(d, " m must be >= 0 (0 = h_boss)");
            return 0;
        }
    }
    {
        const double m = d->v.real[GCS_VR_RING_MAX_STEP];
        if (!(isfinite(m) && m >= 0)) {
            gcs_i_append(d, "parameter ring_max_step = ");
            gcs_i_append_value(d, m);
            gcs_i_append(d, " s must be >= 0 (0 = one implicit ring step per communication step)");
            return 0;
        }
    }
    return 1;
}

