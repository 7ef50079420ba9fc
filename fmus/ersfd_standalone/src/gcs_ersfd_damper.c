/* The standalone ERSFD damper instance (see gcs_ersfd_damper.h and docs/standalone_fmu.md).
 *
 * The instance: evaluation of the loaded surrogate or elastic ring with the checks of the Python slave, the
 * step, FMU state and its serialised form. It calls down to the libraries that load what the parameters ask
 * for (gcs_ersfd_library.c: the surrogates, gcs_ersfd_ring_library.c: the packed elastic rings), the kernels
 * that evaluate it, and gcs_ersfd_common.c (the variable table, parameters, message text); none of them calls
 * back.
 */
#include "gcs_ersfd_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gcs_config.h"

static const char* category_of(GcsStatus s) {
    switch (s) {
    case GCS_WARNING: return "logStatusWarning";
    case GCS_DISCARD: return "logStatusDiscard";
    case GCS_ERROR: return "logStatusError";
    case GCS_FATAL: return "logStatusFatal";
    default: return "logAll";
    }
}

void gcs_damper_log(GcsDamper* d, GcsStatus status, const char* message) {
    if (d->host.log) d->host.log(d->host.env, d->instance, status, category_of(status), message);
}

const char* gcs_damper_instance_name(const GcsDamper* d) { return d->instance; }

static void unload(GcsDamper* d) {
    if (d->model) d->host.release(d->host.env, d->model);
    if (d->geo) d->host.release(d->host.env, d->geo);
    if (d->work) d->host.release(d->host.env, d->work);
    if (d->pairs) d->host.release(d->host.env, d->pairs);
    if (d->ring_data) d->host.release(d->host.env, d->ring_data);
    if (d->ring_extra) d->host.release(d->host.env, d->ring_extra);
    if (d->ring_work) d->host.release(d->host.env, d->ring_work);
    d->model = d->geo = d->work = d->boss_cs = d->hwork = d->htable = d->pairs = NULL;
    d->ring_data = d->ring_extra = d->ring_work = NULL;
    d->n_model = d->n_geo = d->n_ring_data = d->n_ring_extra = 0;
    d->elastic = 0;
    d->loaded = 0;
    d->loaded_name[0] = '\0';
}

GcsDamper* gcs_damper_new(const GcsHost* host, const char* instance_name, const char* resource_dir) {
    GcsDamper* d = (GcsDamper*)host->alloc(host->env, 1, sizeof(GcsDamper));
    if (!d) {
        if (host->log)
            host->log(host->env, instance_name ? instance_name : "", GCS_ERROR, "logStatusError",
                      "out of memory allocating the instance");
        return NULL;
    }
    memset(d, 0, sizeof *d);
    d->host = *host;
    gcs_i_copy_string(d->instance, sizeof d->instance, instance_name);
    gcs_i_copy_string(d->resources, sizeof d->resources, resource_dir);
    gcs_i_start_values(&d->v);
    return d;
}

void gcs_damper_free(GcsDamper* d) {
    if (!d) return;
    unload(d);
    d->host.release(d->host.env, d);
}

void gcs_damper_reset(GcsDamper* d) {
    unload(d);
    gcs_i_start_values(&d->v);
}

GcsValues* gcs_damper_values(GcsDamper* d) { return &d->v; }

int gcs_damper_set_string(GcsDamper* d, unsigned vr, const char* value) {
    const char* s = value ? value : "";
    if (strlen(s) >= GCS_STRING_MAX) {
        snprintf(d->msg, sizeof d->msg, "parameter %s: a value of %u characters is too long (at most %d)",
                 gcs_var_name(vr), (unsigned)strlen(s), GCS_STRING_MAX - 1);
        gcs_damper_log(d, GCS_ERROR, d->msg);
        return 0;
    }
    gcs_i_copy_string(d->v.string[gcs_var_slot(vr)], GCS_STRING_MAX, s);
    return 1;
}

/* ------------------------------------------------------------------ evaluation */
static GcsStatus bad_input(GcsDamper* d) {
    int i;
    for (i = GCS_VR_X; i <= GCS_VR_VY; ++i) {
        if (!isfinite(d->v.real[i])) {
            snprintf(d->msg, sizeof d->msg, "input %s = ", gcs_var_name((unsigned)i));
            gcs_i_append_value(d, d->v.real[i]);
            gcs_i_append(d, " is not finite");
            return GCS_ERROR;
        }
    }
    return GCS_OK;
}

static GcsStatus non_finite(GcsDamper* d, const double* out) {
    int i;
    d->msg[0] = '\0';
    gcs_i_append(d, "non-finite outputs");
    for (i = 0; i < GCS_N_OUTPUTS; ++i) {
        if (!isfinite(out[i])) {
            gcs_i_append(d, " ");
            gcs_i_append(d, gcs_var_name((unsigned)(GCS_VR_FX + i)));
            gcs_i_append(d, " = ");
            gcs_i_append_value(d, out[i]);
        }
    }
    return GCS_ERROR;
}

/* The film's outputs (Fx .. Fy_outer) and saturated into the values: 1, or 0 with d->msg when an output is
 * not finite (nothing stored). */
static int store_outputs(GcsDamper* d, const double* out, int saturated) {
    int i;
    if (!isfinite(out[0] + out[1] + out[2] + out[3] + out[4] + out[5] + out[6] + out[7] + out[8])) {
        non_finite(d, out);
        return 0;
    }
    for (i = 0; i < GCS_N_OUTPUTS; ++i) d->v.real[GCS_VR_FX + i] = out[i];
    d->v.boolean[GCS_BOOL_SATURATED] = saturated;
    return 1;
}

/* d->msg: "contact or outside the model's domain: inputs x = <x> m, y = <y> m" */
static void contact_at(GcsDamper* d, double x, double y) {
    d->msg[0] = '\0';
    gcs_i_append(d, "contact or outside the model's domain: inputs x = ");
    gcs_i_append_value(d, x);
    gcs_i_append(d, " m, y = ");
    gcs_i_append_value(d, y);
}

/* The kinematic ring's deflections at the bosses (ersfd_damper_slave._boss_outputs): max(0, x cos + y sin)
 * at inner boss k (theta0 + 2 pi k / n_boss), 0 at the outer ones. */
static void kinematic_boss_outputs(GcsDamper* d) {
    const int n = d->v.integer[0];
    const double x = d->v.real[GCS_VR_X], y = d->v.real[GCS_VR_Y], th0 = d->v.real[GCS_VR_THETA0];
    int k;
    for (k = 0; k < GCS_N_BOSS_OUTPUTS; ++k) {
        double v = 0.0;
        if (k < n) {
            const double th = th0 + 6.283185307179586 * k / n; /* 2 math.pi k / n */
            v = x * cos(th) + y * sin(th);
            if (!(v > 0.0)) v = 0.0;
        }
        d->v.real[GCS_VR_RING_IN0 + k] = v;
        d->v.real[GCS_VR_RING_OUT0 + k] = 0.0;
    }
}

/* The surrogate's outputs at the current inputs; 0 = set, else the status with d->msg. */
static GcsStatus evaluate_surrogate(GcsDamper* d) {
    const double x = d->v.real[GCS_VR_X], y = d->v.real[GCS_VR_Y];
    const double vx = d->v.real[GCS_VR_VX], vy = d->v.real[GCS_VR_VY];
    GcsSurrogateResult r;
    double out[GCS_N_OUTPUTS];
    if (!isfinite(x + y + vx + vy) && bad_input(d) != GCS_OK) return GCS_ERROR; /* a finite sum: all finite */
    if (!d->saturate) {
        const double eps = hypot(x, y) / d->c1;
        if (eps > d->eps_max) {
            char num[40];
            contact_at(d, x, y);
            snprintf(num, sizeof num, "%.6g", eps);
            gcs_i_append(d, " m (journal at eps = e/c1 = ");
            gcs_i_append(d, num);
            gcs_i_append(d, " is outside the surrogate's training range eps <= eps_max = ");
            gcs_i_append_value(d, d->eps_max);
            gcs_i_append(d, "; contact='saturate' clamps onto eps_max); a smaller step may help");
            return GCS_DISCARD;
        }
    }
    gcs_eval_all(x, y, vx, vy, d->model, d->boss_cs, d->pairs, &r);
    out[0] = r.Fx;
    out[1] = r.Fy;
    out[2] = r.eps;
    out[3] = r.beta;
    out[4] = gcs_h_min(r.x_used, r.y_used, d->geo, d->htable, d->hwork);
    out[5] = r.p_max_inner;
    out[6] = r.p_max_outer;
    out[7] = r.Fx_outer;
    out[8] = r.Fy_outer;
    if (!store_outputs(d, out, r.saturated != 0.0)) return GCS_ERROR;
    kinematic_boss_outputs(d);
    d->stale = 0;
    return GCS_OK;
}

/* The elastic ring's outputs at the current inputs and ring state z (ElasticERSFD.rate(...,
 * linearise=False).result, the deflections at the bosses); 0 = set, else the status with d->msg. */
static GcsStatus evaluate_ring(GcsDamper* d, const double* z) {
    const double x = d->v.real[GCS_VR_X], y = d->v.real[GCS_VR_Y];
    const double vx = d->v.real[GCS_VR_VX], vy = d->v.real[GCS_VR_VY];
    GcsRingOut r;
    double out[GCS_N_OUTPUTS];
    int i, n;
    if (!isfinite(x + y + vx + vy) && bad_input(d) != GCS_OK) return GCS_ERROR;
    if (d->v.ring_n != gcs_ring_n_state(&d->ring)) {
        snprintf(d->msg, sizeof d->msg, "the elastic ring has no state (restored from before initialisation)");
        return GCS_ERROR;
    }
    if (gcs_ring_rate(&d->ring, x, y, vx, vy, z, d->ring.k1, NULL, &r) != GCS_RING_OK) {
        contact_at(d, x, y);
        gcs_i_append(d, " m (");
        gcs_i_append(d, d->ring.reason);
        gcs_i_append(d, "); a smaller step may help");
        return GCS_DISCARD;
    }
    out[0] = r.Fx;
    out[1] = r.Fy;
    out[2] = r.eps;
    out[3] = r.beta;
    out[4] = r.h_min;
    out[5] = r.p_max_inner;
    out[6] = r.p_max_outer;
    out[7] = r.Fx_outer;
    out[8] = r.Fy_outer;
    if (!store_outputs(d, out, r.saturated)) return GCS_ERROR;
    n = d->ring.nb < GCS_N_BOSS_OUTPUTS ? d->ring.nb : GCS_N_BOSS_OUTPUTS;
    for (i = 0; i < GCS_N_BOSS_OUTPUTS; ++i) {
        d->v.real[GCS_VR_RING_IN0 + i] = i < n ? z[(int)d->ring.inner[i]] : 0.0;
        d->v.real[GCS_VR_RING_OUT0 + i] = i < n ? z[(int)d->ring.outer[i]] : 0.0;
    }
    d->stale = 0;
    return GCS_OK;
}

static GcsStatus evaluate(GcsDamper* d) { return d->elastic ? evaluate_ring(d, d->v.ring_d) : evaluate_surrogate(d); }

/* Log "<instance> <where>: <d->msg>" with status; room for the whole of a 64-byte where (as the callers'). */
static void log_problem(GcsDamper* d, const char* where, GcsStatus status) {
    char text[GCS_NAME_MAX + 64 + GCS_MSG_MAX + 8];
    snprintf(text, sizeof text, "%s %s: %s", d->instance, where, d->msg);
    gcs_damper_log(d, status, text);
}

/* A library loaded what the parameters ask for: 1. */
static int loaded(GcsDamper* d) {
    d->loaded_for = d->v;
    d->loaded = 1;
    return 1;
}

/* Load what the parameters ask for: the packed elastic ring (ring = "elastic", the default, for the ERSFD;
 * the plain SFD has no ring and ignores it, as ersfd_damper_slave.make_damper; backend 'auto' is the ring's
 * exact model, as there) or the surrogate. */
static int choose(GcsDamper* d) {
    if (!gcs_i_check_common(d)) return 0;
    const int elastic = strcmp(gcs_i_sparam(&d->v, GCS_VR_RING), "elastic") == 0
                        && strcmp(gcs_i_sparam(&d->v, GCS_VR_MODEL), "flsfd") != 0;
    if (elastic ? gcs_i_choose_ring(d) : gcs_i_choose_surrogate(d)) return loaded(d);
    unload(d); /* what a library allocated before it failed */
    return 0;
}

/* The elastic ring at rest in static equilibrium with the journal at the start inputs
 * (ersfd_damper_slave._start_ring); non-finite inputs are left to evaluate, which names them. */
static GcsStatus start_ring(GcsDamper* d) {
    const double x = d->v.real[GCS_VR_X], y = d->v.real[GCS_VR_Y];
    int i;
    if (!isfinite(x + y + d->v.real[GCS_VR_VX] + d->v.real[GCS_VR_VY])) return GCS_OK;
    if (gcs_ring_static(&d->ring, x, y, d->v.ring_d) != GCS_RING_OK) {
        snprintf(d->msg, sizeof d->msg, "the ring's static equilibrium: %s", d->ring.reason);
        return GCS_ERROR;
    }
    d->v.ring_n = gcs_ring_n_state(&d->ring);
    for (i = 0; i < 4; ++i) d->v.u_prev[i] = d->v.real[GCS_VR_X + i];
    return GCS_OK;
}

GcsStatus gcs_damper_initialize(GcsDamper* d) {
    GcsStatus s;
    if (!d->loaded || !gcs_i_params_equal(&d->loaded_for, &d->v)) {
        unload(d);
        if (!choose(d)) {
            gcs_i_append(d, " (the instance cannot step with these parameters)");
            log_problem(d, "initialisation", GCS_ERROR);
            return GCS_ERROR;
        }
    }
    s = d->elastic ? start_ring(d) : GCS_OK;
    if (s == GCS_OK) s = evaluate(d);
    if (s != GCS_OK) {
        log_problem(d, "initialisation", GCS_ERROR);
        return GCS_ERROR;
    }
    return GCS_OK;
}

/* The elastic ring's step (ersfd_damper_slave._step_ring, RingUnit.step): the state advanced over h with
 * the journal moving as the input timing says, then the outputs at the current inputs; the state and the
 * previous inputs change only when both succeed. */
static GcsStatus step_ring(GcsDamper* d, double h) {
    GcsJournal J;
    GcsRingStatus rs;
    GcsStatus s;
    const int ns = gcs_ring_n_state(&d->ring);
    int i;
    if (!isfinite(d->v.real[GCS_VR_X] + d->v.real[GCS_VR_Y] + d->v.real[GCS_VR_VX] + d->v.real[GCS_VR_VY]))
        return bad_input(d);
    if (d->v.ring_n != ns) {
        snprintf(d->msg, sizeof d->msg, "the elastic ring has no state (restored from before initialisation)");
        return GCS_ERROR;
    }
    J.ends = d->v.boolean[GCS_BOOL_STEP_END] != 0;
    J.h = h;
    for (i = 0; i < 4; ++i) {
        J.u0[i] = d->v.u_prev[i];
        J.u1[i] = d->v.real[GCS_VR_X + i];
    }
    memcpy(d->ring_z, d->v.ring_d, sizeof(double) * (size_t)ns);
    rs = gcs_ring_advance(&d->ring, d->ring_z, h, &J, d->v.real[GCS_VR_RING_MAX_STEP]);
    if (rs != GCS_RING_OK) {
        char num[40];
        gcs_i_repr_double(num, sizeof num, h);
        d->msg[0] = '\0';
        if (rs == GCS_RING_CONTACT) {
            gcs_i_append(d, "contact during the ring's step of ");
            gcs_i_append(d, num);
            gcs_i_append(d, " s (");
            gcs_i_append(d, d->ring.reason);
            gcs_i_append(d, "); a smaller step may help");
        } else {
            gcs_i_append(d, d->ring.reason);
        }
        return GCS_DISCARD;
    }
    s = evaluate_ring(d, d->ring_z);
    if (s != GCS_OK) return s;
    memcpy(d->v.ring_d, d->ring_z, sizeof(double) * (size_t)ns);
    for (i = 0; i < 4; ++i) d->v.u_prev[i] = d->v.real[GCS_VR_X + i];
    return GCS_OK;
}

GcsStatus gcs_damper_step(GcsDamper* d, double t, double h) {
    GcsStatus s;
    char where[64];
    if (!d->loaded) { /* cannot happen after a successful initialisation */
        snprintf(d->msg, sizeof d->msg, "no surrogate loaded");
        s = GCS_ERROR;
    } else if (d->elastic) {
        s = step_ring(d, h);
    } else {
        s = d->stale ? evaluate(d) : GCS_OK;
    }
    if (s == GCS_OK) return GCS_OK;
    snprintf(where, sizeof where, "t=%.9g s", t + h);
    log_problem(d, where, s); /* a bad input is an error message, contact a discard one */
    if (d->elastic && d->stale) {
        /* the outputs after a refused ring step are the feedthrough of the current inputs at the unchanged
         * ring state, as a getter before the step would have read them (getters do not evaluate in
         * stepFailed); inputs the film refuses keep the last outputs. The step's message stays. */
        char msg[sizeof d->msg];
        memcpy(msg, d->msg, sizeof msg);
        (void)evaluate(d);
        memcpy(d->msg, msg, sizeof msg);
    }
    return GCS_DISCARD;
}

void gcs_damper_inputs_changed(GcsDamper* d) { d->stale = 1; }

GcsStatus gcs_damper_refresh(GcsDamper* d, const char* where) {
    GcsStatus s;
    if (!d->stale || !d->loaded) return GCS_OK;
    s = evaluate(d);
    if (s == GCS_OK) return GCS_OK;
    log_problem(d, where, GCS_WARNING);
    return GCS_WARNING;
}

/* ------------------------------------------------------------------ FMU state */
void gcs_damper_save(const GcsDamper* d, GcsValues* state) { *state = d->v; }

GcsStatus gcs_damper_restore(GcsDamper* d, const GcsValues* state, int initialized) {
    d->v = *state;
    d->stale = 1; /* a state saved between a set and a get holds outputs of older inputs */
    if (initialized && !(d->loaded && gcs_i_params_equal(&d->loaded_for, &d->v))) {
        unload(d);
        if (!choose(d)) {
            gcs_i_append(d, " (restored FMU state)");
            log_problem(d, "setFMUstate", GCS_ERROR);
            return GCS_ERROR;
        }
    }
    return GCS_OK;
}

#define GCS_STATE_MAGIC "GCSSTAT"
#define GCS_STATE_VERSION 2u
#define GCS_TOKEN_BYTES 64
/* magic, version, payload size, token, reals, integers, strings, booleans, ring_n, ring state, previous
 * inputs, CRC-32 */
#define GCS_STATE_PAYLOAD                                                                                  \
    (8 * GCS_N_VR + 4 * GCS_N_INT_PARAMS + GCS_N_STRING_PARAMS * GCS_STRING_MAX + 4 * GCS_N_BOOLEANS + 4 + \
     8 * GCS_RING_STATE_MAX + 8 * 4)
#define GCS_STATE_SIZE (8 + 4 + 4 + GCS_TOKEN_BYTES + GCS_STATE_PAYLOAD + 4)

size_t gcs_state_serialized_size(void) { return GCS_STATE_SIZE; }

static void put_u32(unsigned char* p, uint32_t v) {
    int i;
    for (i = 0; i < 4; ++i) p[i] = (unsigned char)(v >> (8 * i));
}

static void put_u64(unsigned char* p, uint64_t v) {
    int i;
    for (i = 0; i < 8; ++i) p[i] = (unsigned char)(v >> (8 * i));
}

static unsigned char* put_double(unsigned char* p, double v) {
    uint64_t u;
    memcpy(&u, &v, 8);
    put_u64(p, u);
    return p + 8;
}

void gcs_state_serialize(const GcsValues* s, const char* token, unsigned char* b) {
    unsigned char* p = b;
    int i;
    memset(b, 0, GCS_STATE_SIZE);
    memcpy(p, GCS_STATE_MAGIC, 8);
    put_u32(p + 8, GCS_STATE_VERSION);
    put_u32(p + 12, GCS_STATE_PAYLOAD);
    gcs_i_copy_string((char*)p + 16, GCS_TOKEN_BYTES, token);
    p += 16 + GCS_TOKEN_BYTES;
    for (i = 0; i < GCS_N_VR; ++i) p = put_double(p, s->real[i]);
    for (i = 0; i < GCS_N_INT_PARAMS; ++i, p += 4) put_u32(p, (uint32_t)s->integer[i]);
    for (i = 0; i < GCS_N_STRING_PARAMS; ++i, p += GCS_STRING_MAX) memcpy(p, s->string[i], GCS_STRING_MAX);
    for (i = 0; i < GCS_N_BOOLEANS; ++i, p += 4) put_u32(p, (uint32_t)s->boolean[i]);
    put_u32(p, (uint32_t)s->ring_n);
    p += 4;
    for (i = 0; i < GCS_RING_STATE_MAX; ++i) p = put_double(p, s->ring_d[i]);
    for (i = 0; i < 4; ++i) p = put_double(p, s->u_prev[i]);
    put_u32(p, gcs_res_crc32(0u, b, (size_t)(p - b)));
}

const char* gcs_state_deserialize(const unsigned char* b, size_t size, const char* token, GcsValues* s) {
    const unsigned char* p = b;
    char tok[GCS_TOKEN_BYTES];
    int i;
    if (size < 16 || memcmp(b, GCS_STATE_MAGIC, 8) != 0) return "not a serialised ErsfdDamperStandalone state";
    if (gcs_res_le_u32(b + 8) != GCS_STATE_VERSION) return "serialised state of another format version";
    if (size != GCS_STATE_SIZE || gcs_res_le_u32(b + 12) != GCS_STATE_PAYLOAD) return "serialised state of the wrong size";
    if (gcs_res_le_u32(b + GCS_STATE_SIZE - 4) != gcs_res_crc32(0u, b, GCS_STATE_SIZE - 4))
        return "serialised state is corrupt (checksum mismatch)";
    memcpy(tok, b + 16, GCS_TOKEN_BYTES);
    tok[GCS_TOKEN_BYTES - 1] = '\0';
    if (strcmp(tok, token) != 0) return "serialised state of another FMU (instantiation token differs)";
    p += 16 + GCS_TOKEN_BYTES;
    memset(s, 0, sizeof *s);
    for (i = 0; i < GCS_N_VR; ++i, p += 8) s->real[i] = gcs_res_le_double(p);
    for (i = 0; i < GCS_N_INT_PARAMS; ++i, p += 4) s->integer[i] = (int32_t)gcs_res_le_u32(p);
    for (i = 0; i < GCS_N_STRING_PARAMS; ++i, p += GCS_STRING_MAX) {
        if (p[GCS_STRING_MAX - 1] != '\0') return "serialised state holds an unterminated string";
        memcpy(s->string[i], p, GCS_STRING_MAX);
    }
    for (i = 0; i < GCS_N_BOOLEANS; ++i, p += 4) s->boolean[i] = (int32_t)gcs_res_le_u32(p) != 0;
    s->ring_n = (int32_t)gcs_res_le_u32(p);
    p += 4;
    if (s->ring_n < 0 || s->ring_n > GCS_RING_STATE_MAX) return "serialised state holds a ring state of a wrong size";
    for (i = 0; i < GCS_RING_STATE_MAX; ++i, p += 8) s->ring_d[i] = gcs_res_le_double(p);
    for (i = 0; i < 4; ++i, p += 8) s->u_prev[i] = gcs_res_le_double(p);
    return NULL;
}
