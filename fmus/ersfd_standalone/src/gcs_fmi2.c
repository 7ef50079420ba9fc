/* FMI 2.0 co-simulation interface of the standalone ERSFD damper (gcs_ersfd_damper.c does the work).
 *
 * The FMI 2.0 state machine is enforced: a function called in a state where the standard does not allow
 * it returns fmi2Error with a logged message and changes nothing. States: instantiated, initialization
 * mode, stepComplete, stepFailed (after doStep returned fmi2Discard: fmi2SetFMUstate returns to
 * stepComplete, as the standard's "redo the step"), terminated, error (exitInitializationMode refused the
 * parameters, or fmi2SetFMUstate refused a state; fmi2Reset or fmi2FreeInstance leave it, and so does
 * fmi2SetFMUstate with a state taken before the error: FMI 2.0 section 2.1.3, "it can be tried to restart the
 * simulation from a formerly stored FMU state by calling fmi2SetFMUstate ... if fmi2GetFMUstate was called
 * before in non-erroneous state"; the instance returns to the state machine state the FMU state was taken
 * in). Memory comes from the host's callbacks only.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "gcs_config.h"
#include "gcs_ersfd_damper.h"

enum { S_INSTANTIATED = 1, S_INIT = 2, S_STEP = 4, S_FAILED = 8, S_TERMINATED = 16, S_ERROR = 32 };
#define S_ANY (S_INSTANTIATED | S_INIT | S_STEP | S_FAILED | S_TERMINATED | S_ERROR)
#define S_GET (S_INIT | S_STEP | S_FAILED | S_TERMINATED | S_ERROR)

typedef struct {
    GcsDamper* d;
    fmi2CallbackFunctions cb;
    int state;
    int initialized; /* exitInitializationMode succeeded since the last reset */
    int log_on[5];   /* logStatusWarning, Discard, Error, Fatal, logAll */
    char text[4400];
} Instance;

typedef struct {
    unsigned magic;
    GcsValues values;
    int mode;        /* the state machine state it was taken in (stepFailed as stepComplete); 0: deserialized */
    int initialized; /* the instance's initialized flag then */
} State;
#define STATE_MAGIC 0x47435346u

static const char* const CATEGORIES[5] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                          "logStatusFatal", "logAll"};

static const char* state_name(int s) {
    switch (s) {
    case S_INSTANTIATED: return "instantiated";
    case S_INIT: return "initialization mode";
    case S_STEP: return "stepComplete";
    case S_FAILED: return "stepFailed";
    case S_TERMINATED: return "terminated";
    default: return "error";
    }
}

/* The host's logger, with '%' doubled (the message is a printf format for the logger). */
static void host_log(void* env, const char* instance, GcsStatus status, const char* category, const char* msg) {
    Instance* in = (Instance*)env;
    size_t i, o = 0;
    int k, on = in->log_on[4];
    for (k = 0; k < 4; ++k)
        if (strcmp(category, CATEGORIES[k]) == 0) on |= in->log_on[k];
    if (!on || !in->cb.logger) return;
    for (i = 0; msg[i] && o + 2 < sizeof in->text; ++i) {
        in->text[o++] = msg[i];
        if (msg[i] == '%') in->text[o++] = '%';
    }
    in->text[o] = '\0';
    in->cb.logger(in->cb.componentEnvironment, instance, (fmi2Status)status, category, in->text);
}

static void* host_alloc(void* env, size_t n, size_t size) {
    Instance* in = (Instance*)env;
    return in->cb.allocateMemory(n, size);
}

static void host_release(void* env, void* p) {
    Instance* in = (Instance*)env;
    in->cb.freeMemory(p);
}

/* Log an error of this instance (call order, arguments) through the host's logger. */
static void fail(Instance* in, const char* fn, const char* what) {
    char text[700];
    snprintf(text, sizeof text, "%s %s: %s", gcs_damper_instance_name(in->d), fn, what);
    gcs_damper_log(in->d, GCS_ERROR, text);
}

/* NULL check and state check: 0 (and a logged error) when fn may not be called now. */
static int allowed(fmi2Component c, const char* fn, int mask) {
    Instance* in = (Instance*)c;
    char text[300];
    if (!in) return 0;
    if (in->state & mask) return 1;
    snprintf(text, sizeof text, "not allowed in state %s (FMI 2.0 state machine)", state_name(in->state));
    fail(in, fn, text);
    return 0;
}

static int check_array(Instance* in, const char* fn, const void* vr, size_t nvr, const void* value) {
    if (nvr > 0 && (!vr || !value)) {
        fail(in, fn, "a NULL array with nvr > 0");
        return 0;
    }
    return 1;
}

/* May the variable vr of type t be set now?  (inputs in instantiated, initialization and stepComplete;
 * fixed parameters before exitInitializationMode; outputs never) */
static int settable(Instance* in, const char* fn, fmi2ValueReference vr, GcsType t) {
    char text[300];
    if (vr == GCS_VR_TIME || gcs_var_type(vr) != t) {
        snprintf(text, sizeof text, "value reference %u is not a variable of this type", (unsigned)vr);
        fail(in, fn, text);
        return 0;
    }
    switch (gcs_var_causality(vr)) {
    case GCS_C_INPUT: return 1;
    case GCS_C_PARAMETER:
        if (in->state & (S_INSTANTIATED | S_INIT)) return 1;
        snprintf(text, sizeof text,
                 "parameter %s is fixed: it can be set only before fmi2ExitInitializationMode", gcs_var_name(vr));
        break;
    default: snprintf(text, sizeof text, "%s is an output and cannot be set", gcs_var_name(vr));
    }
    fail(in, fn, text);
    return 0;
}

static int gettable(Instance* in, const char* fn, fmi2ValueReference vr, GcsType t) {
    char text[300];
    if (vr != GCS_VR_TIME && gcs_var_type(vr) == t) return 1;
    snprintf(text, sizeof text, "value reference %u is not a variable of this type", (unsigned)vr);
    fail(in, fn, text);
    return 0;
}

/* An FMI 2.0 Boolean value reference as the core's: saturated is 33 here (value references are unique per
 * type in FMI 2.0), 56 in the core (FMI 3.0's); 56 is no FMI 2.0 variable. */
static fmi2ValueReference bool_vr(fmi2ValueReference vr) {
    if (vr == GCS_FMI2_VR_SATURATED) return GCS_VR_SATURATED;
    return vr == GCS_VR_SATURATED ? GCS_N_VR : vr;
}

/* ------------------------------------------------------------------ common functions */
const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

/* A file URI (file:///path, file:/path, file://localhost/path) as a local path, percent-decoded. */
static int uri_to_path(const char* uri, char* out, size_t cap) {
    const char* p;
    size_t o = 0;
    if (!uri) return 0;
    if (strncmp(uri, "file://localhost/", 17) == 0) p = uri + 16;
    else if (strncmp(uri, "file:///", 8) == 0) p = uri + 7;
    else if (strncmp(uri, "file:/", 6) == 0) p = uri + 5;
    else return 0;
#ifdef _WIN32
    if (p[0] == '/' && p[1] && p[2] == ':') ++p; /* /C:/dir -> C:/dir */
#endif
    for (; *p && o + 1 < cap; ++p) {
        if (*p == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            unsigned v;
            if (sscanf(hex, "%2x", &v) != 1) return 0;
            out[o++] = (char)v;
            p += 2;
        } else {
            out[o++] = *p;
        }
    }
    out[o] = '\0';
    return o > 0;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char path[4096];
    const char* name = instanceName ? instanceName : "";
    GcsHost host;
    Instance* in;
    int k;
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: the callbacks allocateMemory and freeMemory are required");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: " GCS_MODEL_IDENTIFIER " is a co-simulation FMU only");
        return NULL;
    }
    if (!fmuGUID) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: fmuGUID is NULL: pass the guid of modelDescription.xml, "
                              GCS_TOKEN);
        return NULL;
    }
    if (fmuGUID[0] && strcmp(fmuGUID, GCS_TOKEN) != 0) { /* an empty GUID is not checked */
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: the GUID is not this binary's " GCS_TOKEN
                              " (modelDescription.xml and binary of different builds?)");
        return NULL;
    }
    if (!uri_to_path(fmuResourceLocation, path, sizeof path)) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: fmuResourceLocation must be a file URI of the FMU's "
                              "resources folder (file:///...)");
        return NULL;
    }
    in = (Instance*)functions->allocateMemory(1, sizeof(Instance));
    if (!in) return NULL;
    memset(in, 0, sizeof *in);
    in->cb = *functions;
    for (k = 0; k < 5; ++k) in->log_on[k] = loggingOn ? 1 : (k == 2 || k == 3); /* errors always */
    host.env = in;
    host.alloc = host_alloc;
    host.release = host_release;
    host.log = host_log;
    in->d = gcs_damper_new(&host, name, path);
    if (!in->d) {
        functions->freeMemory(in);
        return NULL;
    }
    in->state = S_INSTANTIATED;
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance* in = (Instance*)c;
    if (!in) return;
    gcs_damper_free(in->d);
    in->cb.freeMemory(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance* in = (Instance*)c;
    size_t i;
    int k;
    if (!allowed(c, "fmi2SetDebugLogging", S_ANY)) return fmi2Error;
    if (nCategories == 0) {
        for (k = 0; k < 5; ++k) in->log_on[k] = loggingOn ? 1 : 0;
        return fmi2OK;
    }
    if (!categories) {
        fail(in, "fmi2SetDebugLogging", "categories is NULL with nCategories > 0");
        return fmi2Error;
    }
    for (i = 0; i < nCategories; ++i) {
        int found = 0;
        for (k = 0; k < 5; ++k) {
            if (categories[i] && strcmp(categories[i], CATEGORIES[k]) == 0) {
                in->log_on[k] = loggingOn ? 1 : 0;
                found = 1;
            }
        }
        if (!found) {
            char text[300];
            snprintf(text, sizeof text, "unknown log category %s (modelDescription.xml lists them)",
                     categories[i] ? categories[i] : "NULL");
            fail(in, "fmi2SetDebugLogging", text);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance* in = (Instance*)c;
    (void)toleranceDefined;
    (void)tolerance;
    if (!allowed(c, "fmi2SetupExperiment", S_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        fail(in, "fmi2SetupExperiment", "startTime must be finite and stopTime >= startTime");
        return fmi2Error;
    }
    gcs_damper_values(in->d)->real[GCS_VR_TIME] = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    if (!allowed(c, "fmi2EnterInitializationMode", S_INSTANTIATED)) return fmi2Error;
    ((Instance*)c)->state = S_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2ExitInitializationMode", S_INIT)) return fmi2Error;
    if (gcs_damper_initialize(in->d) != GCS_OK) {
        in->state = S_ERROR;
        return fmi2Error;
    }
    in->initialized = 1;
    in->state = S_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    if (!allowed(c, "fmi2Terminate", S_STEP | S_FAILED)) return fmi2Error;
    ((Instance*)c)->state = S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2Reset", S_ANY)) return fmi2Error;
    gcs_damper_reset(in->d);
    in->initialized = 0;
    in->state = S_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------ variables */
/* Direct feedthrough: after initialisation a getter sees the outputs of the current inputs. */
static GcsStatus feedthrough(Instance* in, const char* where) {
    return in->state == S_STEP ? gcs_damper_refresh(in->d, where) : GCS_OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance* in = (Instance*)c;
    fmi2Status status = fmi2OK;
    size_t i;
    if (!allowed(c, "fmi2GetReal", S_GET) || !check_array(in, "fmi2GetReal", vr, nvr, value)) return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!gettable(in, "fmi2GetReal", vr[i], GCS_T_REAL)) return fmi2Error;
    if (feedthrough(in, "fmi2GetReal") != GCS_OK) status = fmi2Warning;
    for (i = 0; i < nvr; ++i) value[i] = gcs_damper_values(in->d)->real[vr[i]];
    return status;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2GetInteger", S_GET) || !check_array(in, "fmi2GetInteger", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!gettable(in, "fmi2GetInteger", vr[i], GCS_T_INTEGER)) return fmi2Error;
    for (i = 0; i < nvr; ++i) value[i] = gcs_damper_values(in->d)->integer[gcs_var_slot(vr[i])];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance* in = (Instance*)c;
    fmi2Status status = fmi2OK;
    size_t i;
    if (!allowed(c, "fmi2GetBoolean", S_GET) || !check_array(in, "fmi2GetBoolean", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!gettable(in, "fmi2GetBoolean", bool_vr(vr[i]), GCS_T_BOOLEAN)) return fmi2Error;
    if (feedthrough(in, "fmi2GetBoolean") != GCS_OK) status = fmi2Warning;
    for (i = 0; i < nvr; ++i)
        value[i] = gcs_damper_values(in->d)->boolean[gcs_var_slot(bool_vr(vr[i]))] ? fmi2True : fmi2False;
    return status;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2GetString", S_GET) || !check_array(in, "fmi2GetString", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!gettable(in, "fmi2GetString", vr[i], GCS_T_STRING)) return fmi2Error;
    for (i = 0; i < nvr; ++i) value[i] = gcs_damper_values(in->d)->string[gcs_var_slot(vr[i])];
    return fmi2OK;
}

#define SET_MASK (S_INSTANTIATED | S_INIT | S_STEP)

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2SetReal", SET_MASK) || !check_array(in, "fmi2SetReal", vr, nvr, value)) return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi2SetReal", vr[i], GCS_T_REAL)) return fmi2Error;
    for (i = 0; i < nvr; ++i) gcs_damper_values(in->d)->real[vr[i]] = value[i];
    if (nvr > 0) gcs_damper_inputs_changed(in->d); /* after initialisation only inputs are settable */
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2SetInteger", SET_MASK) || !check_array(in, "fmi2SetInteger", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi2SetInteger", vr[i], GCS_T_INTEGER)) return fmi2Error;
    for (i = 0; i < nvr; ++i) gcs_damper_values(in->d)->integer[gcs_var_slot(vr[i])] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2SetBoolean", SET_MASK) || !check_array(in, "fmi2SetBoolean", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi2SetBoolean", bool_vr(vr[i]), GCS_T_BOOLEAN)) return fmi2Error;
    for (i = 0; i < nvr; ++i) gcs_damper_values(in->d)->boolean[gcs_var_slot(bool_vr(vr[i]))] = value[i] != fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2SetString", SET_MASK) || !check_array(in, "fmi2SetString", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi2SetString", vr[i], GCS_T_STRING)) return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!gcs_damper_set_string(in->d, vr[i], value[i])) return fmi2Error;
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU state */
#define STATE_MASK (S_INSTANTIATED | S_INIT | S_STEP | S_FAILED | S_TERMINATED | S_ERROR)

static State* new_state(Instance* in) {
    State* s = (State*)in->cb.allocateMemory(1, sizeof(State));
    if (s) s->magic = STATE_MAGIC;
    else fail(in, "fmi2GetFMUstate", "out of memory");
    return s;
}

static int valid_state(Instance* in, const char* fn, fmi2FMUstate s) {
    if (s && ((State*)s)->magic == STATE_MAGIC) return 1;
    fail(in, fn, "not an FMU state of this FMU (NULL or freed)");
    return 0;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    Instance* in = (Instance*)c;
    State* s;
    if (!allowed(c, "fmi2GetFMUstate", STATE_MASK)) return fmi2Error;
    if (!FMUstate) {
        fail(in, "fmi2GetFMUstate", "FMUstate is NULL");
        return fmi2Error;
    }
    if (*FMUstate) { /* overwrite the state the host passes in */
        if (!valid_state(in, "fmi2GetFMUstate", *FMUstate)) return fmi2Error;
        s = (State*)*FMUstate;
    } else {
        s = new_state(in);
        if (!s) return fmi2Error;
    }
    gcs_damper_save(in->d, &s->values);
    s->mode = in->state == S_FAILED ? S_STEP : in->state;
    s->initialized = in->initialized;
    *FMUstate = s;
    return fmi2OK;
}

/* In state error, a state taken before the error restarts the simulation (FMI 2.0 section 2.1.3): the
 * instance returns to the state machine state it was taken in. A deserialized state (no such record)
 * returns to stepComplete when the instance was initialized, else to instantiated. */
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance* in = (Instance*)c;
    const State* s;
    int mode, initialized;
    if (!allowed(c, "fmi2SetFMUstate", STATE_MASK)) return fmi2Error;
    if (!valid_state(in, "fmi2SetFMUstate", FMUstate)) return fmi2Error;
    s = (const State*)FMUstate;
    mode = in->state == S_FAILED ? S_STEP : in->state; /* stepFailed: redo the step */
    initialized = in->initialized;
    if (in->state == S_ERROR) {
        if (s->mode == S_ERROR) {
            fail(in, "fmi2SetFMUstate",
                 "in state error only an FMU state taken before the error restarts the simulation (FMI 2.0 "
                 "section 2.1.3); this one was taken in state error: restore an earlier one, or call fmi2Reset");
            return fmi2Error;
        }
        if (s->mode) {
            mode = s->mode;
            initialized = s->initialized;
        } else {
            mode = in->initialized ? S_STEP : S_INSTANTIATED;
        }
    }
    if (gcs_damper_restore(in->d, &s->values, initialized) != GCS_OK) {
        in->state = S_ERROR;
        return fmi2Error;
    }
    in->state = mode;
    in->initialized = initialized;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2FreeFMUstate", STATE_MASK)) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    if (!valid_state(in, "fmi2FreeFMUstate", *FMUstate)) return fmi2Error;
    ((State*)*FMUstate)->magic = 0;
    in->cb.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2SerializedFMUstateSize", STATE_MASK) ||
        !valid_state(in, "fmi2SerializedFMUstateSize", FMUstate))
        return fmi2Error;
    if (!size) {
        fail(in, "fmi2SerializedFMUstateSize", "size is NULL");
        return fmi2Error;
    }
    *size = gcs_state_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2SerializeFMUstate", STATE_MASK) || !valid_state(in, "fmi2SerializeFMUstate", FMUstate))
        return fmi2Error;
    if (!serializedState || size < gcs_state_serialized_size()) {
        fail(in, "fmi2SerializeFMUstate", "the buffer is NULL or smaller than fmi2SerializedFMUstateSize");
        return fmi2Error;
    }
    gcs_state_serialize(&((State*)FMUstate)->values, GCS_TOKEN, (unsigned char*)serializedState);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate* FMUstate) {
    Instance* in = (Instance*)c;
    GcsValues v;
    const char* problem;
    State* s;
    if (!allowed(c, "fmi2DeSerializeFMUstate", STATE_MASK)) return fmi2Error;
    if (!serializedState || !FMUstate) {
        fail(in, "fmi2DeSerializeFMUstate", "serializedState or FMUstate is NULL");
        return fmi2Error;
    }
    problem = gcs_state_deserialize((const unsigned char*)serializedState, size, GCS_TOKEN, &v);
    if (problem) {
        fail(in, "fmi2DeSerializeFMUstate", problem);
        return fmi2Error;
    }
    if (*FMUstate) {
        if (!valid_state(in, "fmi2DeSerializeFMUstate", *FMUstate)) return fmi2Error;
        s = (State*)*FMUstate;
    } else {
        s = new_state(in);
        if (!s) return fmi2Error;
    }
    s->values = v;
    s->mode = 0; /* not recorded in the serialized form */
    s->initialized = in->initialized;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    if (c) fail((Instance*)c, "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative = false)");
    return fmi2Error;
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    if (c) fail((Instance*)c, "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs = false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    if (c) fail((Instance*)c, "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance* in = (Instance*)c;
    GcsValues* v;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(c, "fmi2DoStep", S_STEP)) return fmi2Error;
    if (!isfinite(currentCommunicationPoint) || !(communicationStepSize > 0.0) || !isfinite(communicationStepSize)) {
        fail(in, "fmi2DoStep", "currentCommunicationPoint must be finite and communicationStepSize > 0");
        return fmi2Error;
    }
    v = gcs_damper_values(in->d);
    if (gcs_damper_step(in->d, currentCommunicationPoint, communicationStepSize) != GCS_OK) {
        v->real[GCS_VR_TIME] = currentCommunicationPoint;
        in->state = S_FAILED;
        return fmi2Discard;
    }
    v->real[GCS_VR_TIME] = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    if (c) fail((Instance*)c, "fmi2CancelStep", "no asynchronous step to cancel (doStep never returns fmi2Pending)");
    return fmi2Error;
}

#define STATUS_MASK (S_STEP | S_FAILED)

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
    (void)s, (void)value;
    if (!allowed(c, "fmi2GetStatus", STATUS_MASK)) return fmi2Error;
    return fmi2Discard; /* fmi2DoStepStatus and fmi2PendingStatus exist only for asynchronous steps */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2GetRealStatus", STATUS_MASK)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime || !value) return fmi2Discard;
    *value = gcs_damper_values(in->d)->real[GCS_VR_TIME];
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
    (void)s, (void)value;
    if (!allowed(c, "fmi2GetIntegerStatus", STATUS_MASK)) return fmi2Error;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
    if (!allowed(c, "fmi2GetBooleanStatus", STATUS_MASK)) return fmi2Error;
    if (s != fmi2Terminated || !value) return fmi2Discard;
    *value = fmi2False; /* the damper never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
    (void)s, (void)value;
    if (!allowed(c, "fmi2GetStringStatus", STATUS_MASK)) return fmi2Error;
    return fmi2Discard;
}

/* ------------------------------------------------------------------ model exchange: not provided */
#define NO_ME(fn)                                                                         \
    if (c) fail((Instance*)c, fn, "this FMU is co-simulation only (no ModelExchange)"); \
    return fmi2Error

fmi2Status fmi2EnterEventMode(fmi2Component c) { NO_ME("fmi2EnterEventMode"); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* info) {
    (void)info;
    NO_ME("fmi2NewDiscreteStates");
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { NO_ME("fmi2EnterContinuousTimeMode"); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean* enterEventMode, fmi2Boolean* terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    NO_ME("fmi2CompletedIntegratorStep");
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    (void)time;
    NO_ME("fmi2SetTime");
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x, (void)nx;
    NO_ME("fmi2SetContinuousStates");
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    (void)derivatives, (void)nx;
    NO_ME("fmi2GetDerivatives");
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators, (void)ni;
    NO_ME("fmi2GetEventIndicators");
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x, (void)nx;
    NO_ME("fmi2GetContinuousStates");
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal, (void)nx;
    NO_ME("fmi2GetNominalsOfContinuousStates");
}
