/* The FMI-version-neutral co-simulation core of the standalone ERSFD damper (gcs_fmi_core.h).
 *
 * The state machine is enforced: a function called in a state where the standard does not allow it returns
 * an error with a logged message and changes nothing. After a discarded step the instance accepts no step
 * until an FMU state is restored ("redo the step"). A refused parameter set at exitInitializationMode, or a
 * state setFMUstate refuses, puts the instance into the error state; reset or freeing the instance leave it,
 * and so does setFMUstate with a state taken before the error (FMI 2.0 section 2.1.3, "it can be tried to
 * restart the simulation from a formerly stored FMU state by calling fmi2SetFMUstate ... if fmi2GetFMUstate
 * was called before in non-erroneous state"; FMI 3.0: "If a function returns fmi3Error, it is possible to
 * restore a previously retrieved FMU state"): the instance returns to the state machine state the FMU state
 * was taken in.
 */
#include "gcs_fmi_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gcs_config.h"

#define S_GET (GCS_S_INIT | GCS_S_STEP | GCS_S_DISCARDED | GCS_S_TERMINATED | GCS_S_ERROR)
#define S_SET (GCS_S_INSTANTIATED | GCS_S_INIT | GCS_S_STEP)

static const char* const CATEGORIES[5] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                          "logStatusFatal", "logAll"};

/* ------------------------------------------------------------------ what the damper sees of the host */
static void core_log(void* env, const char* instance, GcsStatus status, const char* category, const char* msg) {
    GcsCore* c = (GcsCore*)env;
    int k, on = c->log_on[4];
    for (k = 0; k < 4; ++k)
        if (strcmp(category, CATEGORIES[k]) == 0) on |= c->log_on[k];
    if (on && c->host.log) c->host.log(c->host.env, instance, status, category, msg);
}

static void* core_alloc(void* env, size_t n, size_t size) {
    GcsCore* c = (GcsCore*)env;
    return c->host.alloc(c->host.env, n, size);
}

static void core_release(void* env, void* p) {
    GcsCore* c = (GcsCore*)env;
    c->host.release(c->host.env, p);
}

int gcs_core_init(GcsCore* c, const GcsFmiVersion* ver, const GcsHost* host, const char* instance_name,
                  const char* resource_dir, int logging_on) {
    GcsHost inner;
    int k;
    memset(c, 0, sizeof *c);
    c->ver = ver;
    c->host = *host;
    for (k = 0; k < 5; ++k) c->log_on[k] = logging_on ? 1 : (k == 2 || k == 3); /* errors always */
    inner.env = c;
    inner.alloc = core_alloc;
    inner.release = core_release;
    inner.log = core_log;
    c->d = gcs_damper_new(&inner, instance_name, resource_dir);
    if (!c->d) return 0;
    c->state = GCS_S_INSTANTIATED;
    return 1;
}

void gcs_core_free(GcsCore* c) {
    if (c) gcs_damper_free(c->d);
}

/* ------------------------------------------------------------------ checks */
static const char* state_name(const GcsCore* c) {
    int k;
    for (k = 0; k < 5; ++k)
        if (c->state == 1 << k) return c->ver->state_names[k];
    return c->ver->state_names[5];
}

void gcs_core_fail(GcsCore* c, const char* fn, const char* what) {
    char text[700];
    snprintf(text, sizeof text, "%s %s: %s", gcs_damper_instance_name(c->d), fn, what);
    gcs_damper_log(c->d, GCS_ERROR, text);
}

GcsStatus gcs_core_refuse(GcsCore* c, const char* fn, const char* why) {
    if (c) gcs_core_fail(c, fn, why);
    return GCS_ERROR;
}

int gcs_core_allowed(GcsCore* c, const char* fn, int mask) {
    char text[300];
    if (!c) return 0;
    if (c->state & mask) return 1;
    snprintf(text, sizeof text, "not allowed in state %s (%s state machine)", state_name(c), c->ver->standard);
    gcs_core_fail(c, fn, text);
    return 0;
}

/* The arrays of a scalar getter or setter: non-NULL when used, nValues == nValueReferences. */
static int check_arrays(GcsCore* c, const char* fn, const void* vr, size_t nvr, const void* values, size_t n_values) {
    char text[200];
    if (nvr > 0 && (!vr || !values)) {
        snprintf(text, sizeof text, "a NULL array with %s > 0", c->ver->n_vr);
        gcs_core_fail(c, fn, text);
        return 0;
    }
    if (c->ver->checks_n_values && n_values != nvr) {
        gcs_core_fail(c, fn, "nValues must equal nValueReferences (every variable is a scalar)");
        return 0;
    }
    return 1;
}

/* The core's value reference of a Boolean one (FMI 2.0: saturated has the Boolean value reference 33, as
 * value references are unique per type there; 57 is no FMI 2.0 variable). */
static uint32_t bool_vr(const GcsCore* c, uint32_t vr) {
    if (c->ver->bool_saturated_vr == GCS_VR_SATURATED) return vr;
    if (vr == c->ver->bool_saturated_vr) return GCS_VR_SATURATED;
    return vr == GCS_VR_SATURATED ? GCS_N_VR : vr;
}

static int of_type(GcsCore* c, const char* fn, uint32_t vr, GcsType t) {
    char text[300];
    if (gcs_var_type(vr) == t && (vr != GCS_VR_TIME || c->ver->time_is_variable)) return 1;
    snprintf(text, sizeof text, "value reference %u is not a variable of this type", (unsigned)vr);
    gcs_core_fail(c, fn, text);
    return 0;
}

/* May the variable vr of type t be set now?  (inputs in instantiated, initialization and step mode; fixed
 * parameters before exitInitializationMode; outputs and time never) */
static int settable(GcsCore* c, const char* fn, uint32_t vr, GcsType t) {
    char text[300];
    if (!of_type(c, fn, vr, t)) return 0;
    switch (gcs_var_causality(vr)) {
    case GCS_C_INPUT: return 1;
    case GCS_C_PARAMETER:
        if (c->state & (GCS_S_INSTANTIATED | GCS_S_INIT)) return 1;
        snprintf(text, sizeof text, "parameter %s is fixed: it can be set only before %s", gcs_var_name(vr),
                 c->ver->exit_init);
        break;
    case GCS_C_INDEPENDENT: snprintf(text, sizeof text, "time is the independent variable and cannot be set"); break;
    default: snprintf(text, sizeof text, "%s is an output and cannot be set", gcs_var_name(vr));
    }
    gcs_core_fail(c, fn, text);
    return 0;
}

/* ------------------------------------------------------------------ the state machine */
GcsStatus gcs_core_set_debug_logging(GcsCore* c, const char* fn, int logging_on, size_t n, const char* const* cats) {
    size_t i;
    int k;
    if (!gcs_core_allowed(c, fn, GCS_S_ANY)) return GCS_ERROR;
    if (n == 0) {
        for (k = 0; k < 5; ++k) c->log_on[k] = logging_on ? 1 : 0;
        return GCS_OK;
    }
    if (!cats) return gcs_core_refuse(c, fn, "categories is NULL with nCategories > 0");
    for (i = 0; i < n; ++i) {
        int found = 0;
        for (k = 0; k < 5; ++k) {
            if (cats[i] && strcmp(cats[i], CATEGORIES[k]) == 0) {
                c->log_on[k] = logging_on ? 1 : 0;
                found = 1;
            }
        }
        if (!found) {
            char text[300];
            snprintf(text, sizeof text, "unknown log category %s (modelDescription.xml lists them)",
                     cats[i] ? cats[i] : "NULL");
            return gcs_core_refuse(c, fn, text);
        }
    }
    return GCS_OK;
}

GcsStatus gcs_core_setup(GcsCore* c, const char* fn, double start, int stop_defined, double stop) {
    if (!gcs_core_allowed(c, fn, GCS_S_INSTANTIATED)) return GCS_ERROR;
    if (!isfinite(start) || (stop_defined && !(stop >= start)))
        return gcs_core_refuse(c, fn, "startTime must be finite and stopTime >= startTime");
    gcs_damper_values(c->d)->real[GCS_VR_TIME] = start;
    return GCS_OK;
}

GcsStatus gcs_core_enter_init(GcsCore* c, const char* fn) {
    if (!gcs_core_allowed(c, fn, GCS_S_INSTANTIATED)) return GCS_ERROR;
    c->state = GCS_S_INIT;
    return GCS_OK;
}

GcsStatus gcs_core_exit_init(GcsCore* c, const char* fn) {
    if (!gcs_core_allowed(c, fn, GCS_S_INIT)) return GCS_ERROR;
    if (gcs_damper_initialize(c->d) != GCS_OK) {
        c->state = GCS_S_ERROR;
        return GCS_ERROR;
    }
    c->initialized = 1;
    c->state = GCS_S_STEP; /* no event mode */
    return GCS_OK;
}

GcsStatus gcs_core_terminate(GcsCore* c, const char* fn) {
    if (!gcs_core_allowed(c, fn, GCS_S_STEP | GCS_S_DISCARDED)) return GCS_ERROR;
    c->state = GCS_S_TERMINATED;
    return GCS_OK;
}

GcsStatus gcs_core_reset(GcsCore* c, const char* fn) {
    if (!gcs_core_allowed(c, fn, GCS_S_ANY)) return GCS_ERROR;
    gcs_damper_reset(c->d);
    c->initialized = 0;
    c->state = GCS_S_INSTANTIATED;
    return GCS_OK;
}

GcsStatus gcs_core_do_step(GcsCore* c, const char* fn, double t, double h) {
    GcsValues* v;
    if (!gcs_core_allowed(c, fn, GCS_S_STEP)) return GCS_ERROR;
    if (!isfinite(t) || !(h > 0.0) || !isfinite(h))
        return gcs_core_refuse(c, fn, "currentCommunicationPoint must be finite and communicationStepSize > 0");
    v = gcs_damper_values(c->d);
    if (gcs_damper_step(c->d, t, h) != GCS_OK) {
        v->real[GCS_VR_TIME] = t;
        c->state = GCS_S_DISCARDED;
        return GCS_DISCARD;
    }
    v->real[GCS_VR_TIME] = t + h;
    return GCS_OK;
}

double gcs_core_time(const GcsCore* c) { return gcs_damper_values(c->d)->real[GCS_VR_TIME]; }

/* ------------------------------------------------------------------ variables */
/* The checks of a getter (setter: 0) or setter (1): state, arrays, the variables' types and causalities. */
static int check_access(GcsCore* c, const char* fn, int setter, GcsType t, const uint32_t* vr, size_t nvr,
                        const void* values, size_t n_values) {
    size_t i;
    if (!gcs_core_allowed(c, fn, setter ? S_SET : S_GET) || !check_arrays(c, fn, vr, nvr, values, n_values))
        return 0;
    for (i = 0; i < nvr; ++i) {
        const uint32_t v = t == GCS_T_BOOLEAN ? bool_vr(c, vr[i]) : vr[i];
        if (!(setter ? settable(c, fn, v, t) : of_type(c, fn, v, t))) return 0;
    }
    return 1;
}

GcsStatus gcs_core_get_check(GcsCore* c, const char* fn, GcsType t, const uint32_t* vr, size_t nvr,
                             const void* values, size_t n_values) {
    if (!check_access(c, fn, 0, t, vr, nvr, values, n_values)) return GCS_ERROR;
    /* direct feedthrough: after initialisation a getter of outputs sees those of the current inputs */
    if ((t == GCS_T_REAL || t == GCS_T_BOOLEAN) && c->state == GCS_S_STEP && gcs_damper_refresh(c->d, fn) != GCS_OK)
        return GCS_WARNING;
    return GCS_OK;
}

GcsStatus gcs_core_set_check(GcsCore* c, const char* fn, GcsType t, const uint32_t* vr, size_t nvr,
                             const void* values, size_t n_values) {
    return check_access(c, fn, 1, t, vr, nvr, values, n_values) ? GCS_OK : GCS_ERROR;
}

int gcs_core_boolean(GcsCore* c, uint32_t vr) {
    return gcs_damper_values(c->d)->boolean[gcs_var_slot(bool_vr(c, vr))] != 0;
}

void gcs_core_set_boolean(GcsCore* c, uint32_t vr, int value) {
    gcs_damper_values(c->d)->boolean[gcs_var_slot(bool_vr(c, vr))] = value;
}

GcsStatus gcs_core_get_real(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, double* values,
                            size_t n_values) {
    const GcsStatus s = gcs_core_get_check(c, fn, GCS_T_REAL, vr, nvr, values, n_values);
    size_t i;
    if (s == GCS_ERROR) return s;
    for (i = 0; i < nvr; ++i) values[i] = gcs_damper_values(c->d)->real[vr[i]];
    return s;
}

GcsStatus gcs_core_get_integer(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, int32_t* values,
                               size_t n_values) {
    const GcsStatus s = gcs_core_get_check(c, fn, GCS_T_INTEGER, vr, nvr, values, n_values);
    size_t i;
    if (s == GCS_ERROR) return s;
    for (i = 0; i < nvr; ++i) values[i] = gcs_damper_values(c->d)->integer[gcs_var_slot(vr[i])];
    return s;
}

GcsStatus gcs_core_get_string(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, const char** values,
                              size_t n_values) {
    const GcsStatus s = gcs_core_get_check(c, fn, GCS_T_STRING, vr, nvr, values, n_values);
    size_t i;
    if (s == GCS_ERROR) return s;
    for (i = 0; i < nvr; ++i) values[i] = gcs_damper_values(c->d)->string[gcs_var_slot(vr[i])];
    return s;
}

GcsStatus gcs_core_set_real(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, const double* values,
                            size_t n_values) {
    size_t i;
    if (gcs_core_set_check(c, fn, GCS_T_REAL, vr, nvr, values, n_values) != GCS_OK) return GCS_ERROR;
    for (i = 0; i < nvr; ++i) gcs_damper_values(c->d)->real[vr[i]] = values[i];
    if (nvr > 0) gcs_damper_inputs_changed(c->d); /* after initialisation only inputs are settable */
    return GCS_OK;
}

GcsStatus gcs_core_set_integer(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, const int32_t* values,
                               size_t n_values) {
    size_t i;
    if (gcs_core_set_check(c, fn, GCS_T_INTEGER, vr, nvr, values, n_values) != GCS_OK) return GCS_ERROR;
    for (i = 0; i < nvr; ++i) gcs_damper_values(c->d)->integer[gcs_var_slot(vr[i])] = values[i];
    return GCS_OK;
}

GcsStatus gcs_core_set_string(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr,
                              const char* const* values, size_t n_values) {
    size_t i;
    if (gcs_core_set_check(c, fn, GCS_T_STRING, vr, nvr, values, n_values) != GCS_OK) return GCS_ERROR;
    for (i = 0; i < nvr; ++i)
        if (!gcs_damper_set_string(c->d, vr[i], values[i])) return GCS_ERROR;
    return GCS_OK;
}

/* ------------------------------------------------------------------ FMU state */
typedef struct {
    unsigned magic;
    GcsValues values;
    int mode;        /* the state machine state it was taken in (after a discarded step: step mode); 0: deserialized */
    int initialized; /* the instance's initialized flag then */
} State;

static int valid_state(GcsCore* c, const char* fn, const void* s) {
    if (s && ((const State*)s)->magic == c->ver->state_magic) return 1;
    gcs_core_fail(c, fn, "not an FMU state of this FMU (NULL or freed)");
    return 0;
}

/* *state if it is one of ours (logged if not), else a new one (NULL and logged when out of memory). */
static State* state_to_write(GcsCore* c, const char* fn, void* const* state) {
    State* s;
    if (*state) return valid_state(c, fn, *state) ? (State*)*state : NULL;
    s = (State*)c->host.alloc(c->host.env, 1, sizeof(State));
    if (s) s->magic = c->ver->state_magic;
    else gcs_core_fail(c, fn, "out of memory");
    return s;
}

static GcsStatus refuse_null(GcsCore* c, const char* fn, const char* before) {
    char text[200];
    snprintf(text, sizeof text, "%s%s is NULL", before, c->ver->state_arg);
    return gcs_core_refuse(c, fn, text);
}

GcsStatus gcs_core_get_state(GcsCore* c, const char* fn, void** state) {
    State* s;
    if (!gcs_core_allowed(c, fn, GCS_S_ANY)) return GCS_ERROR;
    if (!state) return refuse_null(c, fn, "");
    s = state_to_write(c, fn, state); /* a state the host passes in is overwritten */
    if (!s) return GCS_ERROR;
    gcs_damper_save(c->d, &s->values);
    s->mode = c->state == GCS_S_DISCARDED ? GCS_S_STEP : c->state;
    s->initialized = c->initialized;
    *state = s;
    return GCS_OK;
}

/* In the error state, a state taken before the error restores the instance to the state machine state it
 * was taken in (a deserialized state: step mode when the instance was initialized, else instantiated). */
GcsStatus gcs_core_set_state(GcsCore* c, const char* fn, void* state) {
    const State* s;
    int mode, initialized;
    if (!gcs_core_allowed(c, fn, GCS_S_ANY) || !valid_state(c, fn, state)) return GCS_ERROR;
    s = (const State*)state;
    mode = c->state == GCS_S_DISCARDED ? GCS_S_STEP : c->state; /* after a discarded step: redo the step */
    initialized = c->initialized;
    if (c->state == GCS_S_ERROR) {
        if (s->mode == GCS_S_ERROR) return gcs_core_refuse(c, fn, c->ver->restore_in_error);
        if (s->mode) {
            mode = s->mode;
            initialized = s->initialized;
        } else {
            mode = c->initialized ? GCS_S_STEP : GCS_S_INSTANTIATED;
        }
    }
    if (gcs_damper_restore(c->d, &s->values, initialized) != GCS_OK) {
        c->state = GCS_S_ERROR;
        return GCS_ERROR;
    }
    c->state = mode;
    c->initialized = initialized;
    return GCS_OK;
}

GcsStatus gcs_core_free_state(GcsCore* c, const char* fn, void** state) {
    if (!gcs_core_allowed(c, fn, GCS_S_ANY)) return GCS_ERROR;
    if (!state || !*state) return GCS_OK;
    if (!valid_state(c, fn, *state)) return GCS_ERROR;
    ((State*)*state)->magic = 0;
    c->host.release(c->host.env, *state);
    *state = NULL;
    return GCS_OK;
}

GcsStatus gcs_core_state_size(GcsCore* c, const char* fn, void* state, size_t* size) {
    if (!gcs_core_allowed(c, fn, GCS_S_ANY) || !valid_state(c, fn, state)) return GCS_ERROR;
    if (!size) return gcs_core_refuse(c, fn, "size is NULL");
    *size = gcs_state_serialized_size();
    return GCS_OK;
}

GcsStatus gcs_core_serialize(GcsCore* c, const char* fn, void* state, unsigned char* buffer, size_t size) {
    if (!gcs_core_allowed(c, fn, GCS_S_ANY) || !valid_state(c, fn, state)) return GCS_ERROR;
    if (!buffer || size < gcs_state_serialized_size()) {
        char text[200];
        snprintf(text, sizeof text, "the buffer is NULL or smaller than %s", c->ver->size_fn);
        return gcs_core_refuse(c, fn, text);
    }
    gcs_state_serialize(&((const State*)state)->values, GCS_TOKEN, buffer);
    return GCS_OK;
}

GcsStatus gcs_core_deserialize(GcsCore* c, const char* fn, const unsigned char* buffer, size_t size, void** state) {
    GcsValues v;
    const char* problem;
    State* s;
    if (!gcs_core_allowed(c, fn, GCS_S_ANY)) return GCS_ERROR;
    if (!buffer || !state) return refuse_null(c, fn, "serializedState or ");
    problem = gcs_state_deserialize(buffer, size, GCS_TOKEN, &v);
    if (problem) return gcs_core_refuse(c, fn, problem);
    s = state_to_write(c, fn, state);
    if (!s) return GCS_ERROR;
    s->values = v;
    s->mode = 0; /* not recorded in the serialized form */
    s->initialized = c->initialized;
    *state = s;
    return GCS_OK;
}
