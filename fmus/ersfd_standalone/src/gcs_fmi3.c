/* FMI 3.0 co-simulation interface of the standalone ERSFD damper (gcs_ersfd_damper.c does the work).
 *
 * The same C core as the FMI 2.0 binary: Float64 variables with the same value references, plus the
 * independent variable time. The FMI 3.0 state machine is enforced for co-simulation without event
 * mode (hasEventMode = false): Instantiated -> Initialization Mode -> Step Mode -> Terminated. A function
 * called in a state where the standard does not allow it returns fmi3Error with a logged message and
 * changes nothing. After fmi3DoStep returned fmi3Discard the instance accepts no fmi3DoStep until an
 * FMU state is restored (fmi3SetFMUState: "redo the step"), as in FMI 2.0. A refused parameter set at
 * fmi3ExitInitializationMode (or a state fmi3SetFMUState refuses) puts the instance into an error state
 * (fmi3Reset or fmi3FreeInstance leave it, and so does fmi3SetFMUState with a state taken before the error:
 * "If a function returns fmi3Error, it is possible to restore a previously retrieved FMU state"). Memory: calloc/free at instantiation, initialisation and for FMU states; none in fmi3DoStep.
 * The functions of what this FMU does not have (other variable types, model exchange, clocks, ...) are in
 * gcs_fmi3_unsupported.c.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "gcs_config.h"
#include "gcs_ersfd_damper.h"

#include "gcs_fmi3_internal.h"

typedef struct {
    unsigned magic;
    GcsValues values;
    int mode;        /* the state machine state it was taken in (discarded as step mode); 0: deserialized */
    int initialized; /* the instance's initialized flag then */
} State;
#define STATE_MAGIC 0x47435333u

static const char* const CATEGORIES[5] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                          "logStatusFatal", "logAll"};

static const char* state_name(int s) {
    switch (s) {
    case S_INSTANTIATED: return "Instantiated";
    case S_INIT: return "Initialization Mode";
    case S_STEP: return "Step Mode";
    case S_DISCARDED: return "Step Mode after a discarded step";
    case S_TERMINATED: return "Terminated";
    default: return "error";
    }
}

static void host_log(void* env, const char* instance, GcsStatus status, const char* category, const char* msg) {
    Instance* in = (Instance*)env;
    int k, on = in->log_on[4];
    (void)instance; /* FMI 3.0's logger has no instance name argument; messages start with it */
    for (k = 0; k < 4; ++k)
        if (strcmp(category, CATEGORIES[k]) == 0) on |= in->log_on[k];
    if (on && in->logMessage) in->logMessage(in->env, (fmi3Status)status, category, msg);
}

static void* host_alloc(void* env, size_t n, size_t size) {
    (void)env;
    return calloc(n, size);
}

static void host_release(void* env, void* p) {
    (void)env;
    free(p);
}

void gcs3_fail(Instance* in, const char* fn, const char* what) {
    char text[700];
    snprintf(text, sizeof text, "%s %s: %s", gcs_damper_instance_name(in->d), fn, what);
    gcs_damper_log(in->d, GCS_ERROR, text);
}

int gcs3_allowed(fmi3Instance c, const char* fn, int mask) {
    Instance* in = (Instance*)c;
    char text[300];
    if (!in) return 0;
    if (in->state & mask) return 1;
    snprintf(text, sizeof text, "not allowed in state %s (FMI 3.0 state machine)", state_name(in->state));
    gcs3_fail(in, fn, text);
    return 0;
}

/* The arrays of a scalar getter or setter: non-NULL when used, nValues == nValueReferences. */
static int check_arrays(Instance* in, const char* fn, const void* vr, size_t nvr, const void* values,
                        size_t nValues) {
    if (nvr > 0 && (!vr || !values)) {
        gcs3_fail(in, fn, "a NULL array with nValueReferences > 0");
        return 0;
    }
    if (nValues != nvr) {
        gcs3_fail(in, fn, "nValues must equal nValueReferences (every variable is a scalar)");
        return 0;
    }
    return 1;
}

static int of_type(Instance* in, const char* fn, fmi3ValueReference vr, GcsType t) {
    char text[300];
    if (gcs_var_type(vr) == t) return 1;
    snprintf(text, sizeof text, "value reference %u is not a variable of this type", (unsigned)vr);
    gcs3_fail(in, fn, text);
    return 0;
}

static int settable(Instance* in, const char* fn, fmi3ValueReference vr, GcsType t) {
    char text[300];
    if (!of_type(in, fn, vr, t)) return 0;
    switch (gcs_var_causality(vr)) {
    case GCS_C_INPUT: return 1;
    case GCS_C_PARAMETER:
        if (in->state & (S_INSTANTIATED | S_INIT)) return 1;
        snprintf(text, sizeof text,
                 "parameter %s is fixed: it can be set only before fmi3ExitInitializationMode", gcs_var_name(vr));
        break;
    case GCS_C_INDEPENDENT: snprintf(text, sizeof text, "time is the independent variable and cannot be set"); break;
    default: snprintf(text, sizeof text, "%s is an output and cannot be set", gcs_var_name(vr));
    }
    gcs3_fail(in, fn, text);
    return 0;
}

/* ------------------------------------------------------------------ common functions */
const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    const char* name = instanceName ? instanceName : "";
    GcsHost host;
    Instance* in;
    int k;
    (void)visible, (void)eventModeUsed, (void)earlyReturnAllowed, (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (!instantiationToken) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: instantiationToken is NULL: pass the instantiationToken of "
                       "modelDescription.xml, " GCS_TOKEN);
        return NULL;
    }
    if (instantiationToken[0] && strcmp(instantiationToken, GCS_TOKEN) != 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: the instantiationToken is not this binary's " GCS_TOKEN
                       " (modelDescription.xml and binary of different builds?)");
        return NULL;
    }
    if (!resourcePath || !resourcePath[0]) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: resourcePath is needed (the surrogates are resources)");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: no intermediate update (providesIntermediateUpdate = false)");
        return NULL;
    }
    in = (Instance*)calloc(1, sizeof(Instance));
    if (!in) return NULL;
    in->env = instanceEnvironment;
    in->logMessage = logMessage;
    for (k = 0; k < 5; ++k) in->log_on[k] = loggingOn ? 1 : (k == 2 || k == 3);
    host.env = in;
    host.alloc = host_alloc;
    host.release = host_release;
    host.log = host_log;
    in->d = gcs_damper_new(&host, name, resourcePath);
    if (!in->d) {
        free(in);
        return NULL;
    }
    in->state = S_INSTANTIATED;
    return in;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: " GCS_MODEL_IDENTIFIER " is a co-simulation FMU only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: " GCS_MODEL_IDENTIFIER " is a co-simulation FMU only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) {
    Instance* in = (Instance*)c;
    if (!in) return;
    gcs_damper_free(in->d);
    free(in);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    Instance* in = (Instance*)c;
    size_t i;
    int k;
    if (!gcs3_allowed(c, "fmi3SetDebugLogging", S_ANY)) return fmi3Error;
    if (nCategories == 0) {
        for (k = 0; k < 5; ++k) in->log_on[k] = loggingOn ? 1 : 0;
        return fmi3OK;
    }
    if (!categories) {
        gcs3_fail(in, "fmi3SetDebugLogging", "categories is NULL with nCategories > 0");
        return fmi3Error;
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
            gcs3_fail(in, "fmi3SetDebugLogging", text);
            return fmi3Error;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance* in = (Instance*)c;
    (void)toleranceDefined, (void)tolerance;
    if (!gcs3_allowed(c, "fmi3EnterInitializationMode", S_INSTANTIATED)) return fmi3Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        gcs3_fail(in, "fmi3EnterInitializationMode", "startTime must be finite and stopTime >= startTime");
        return fmi3Error;
    }
    gcs_damper_values(in->d)->real[GCS_VR_TIME] = startTime;
    in->state = S_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Instance* in = (Instance*)c;
    if (!gcs3_allowed(c, "fmi3ExitInitializationMode", S_INIT)) return fmi3Error;
    if (gcs_damper_initialize(in->d) != GCS_OK) {
        in->state = S_ERROR;
        return fmi3Error;
    }
    in->initialized = 1;
    in->state = S_STEP; /* no event mode */
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    if (c) gcs3_fail((Instance*)c, "fmi3EnterEventMode", "no event mode (hasEventMode = false)");
    return fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance c) {
    if (!gcs3_allowed(c, "fmi3Terminate", S_STEP | S_DISCARDED)) return fmi3Error;
    ((Instance*)c)->state = S_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    Instance* in = (Instance*)c;
    if (!gcs3_allowed(c, "fmi3Reset", S_ANY)) return fmi3Error;
    gcs_damper_reset(in->d);
    in->initialized = 0;
    in->state = S_INSTANTIATED;
    return fmi3OK;
}

/* ------------------------------------------------------------------ variables */
/* Direct feedthrough: after initialisation a getter sees the outputs of the current inputs. */
static GcsStatus feedthrough(Instance* in, const char* where) {
    return in->state == S_STEP ? gcs_damper_refresh(in->d, where) : GCS_OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    Instance* in = (Instance*)c;
    fmi3Status status = fmi3OK;
    size_t i;
    if (!gcs3_allowed(c, "fmi3GetFloat64", S_GET) || !check_arrays(in, "fmi3GetFloat64", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!of_type(in, "fmi3GetFloat64", vr[i], GCS_T_REAL)) return fmi3Error;
    if (feedthrough(in, "fmi3GetFloat64") != GCS_OK) status = fmi3Warning;
    for (i = 0; i < nvr; ++i) values[i] = gcs_damper_values(in->d)->real[vr[i]];
    return status;
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!gcs3_allowed(c, "fmi3GetInt32", S_GET) || !check_arrays(in, "fmi3GetInt32", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!of_type(in, "fmi3GetInt32", vr[i], GCS_T_INTEGER)) return fmi3Error;
    for (i = 0; i < nvr; ++i) values[i] = gcs_damper_values(in->d)->integer[gcs_var_slot(vr[i])];
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    Instance* in = (Instance*)c;
    fmi3Status status = fmi3OK;
    size_t i;
    if (!gcs3_allowed(c, "fmi3GetBoolean", S_GET) || !check_arrays(in, "fmi3GetBoolean", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!of_type(in, "fmi3GetBoolean", vr[i], GCS_T_BOOLEAN)) return fmi3Error;
    if (feedthrough(in, "fmi3GetBoolean") != GCS_OK) status = fmi3Warning;
    for (i = 0; i < nvr; ++i) values[i] = gcs_damper_values(in->d)->boolean[gcs_var_slot(vr[i])] ? fmi3True : fmi3False;
    return status;
}

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!gcs3_allowed(c, "fmi3GetString", S_GET) || !check_arrays(in, "fmi3GetString", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!of_type(in, "fmi3GetString", vr[i], GCS_T_STRING)) return fmi3Error;
    for (i = 0; i < nvr; ++i) values[i] = gcs_damper_values(in->d)->string[gcs_var_slot(vr[i])];
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!gcs3_allowed(c, "fmi3SetFloat64", S_SET) || !check_arrays(in, "fmi3SetFloat64", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi3SetFloat64", vr[i], GCS_T_REAL)) return fmi3Error;
    for (i = 0; i < nvr; ++i) gcs_damper_values(in->d)->real[vr[i]] = values[i];
    if (nvr > 0) gcs_damper_inputs_changed(in->d); /* after initialisation only inputs are settable */
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!gcs3_allowed(c, "fmi3SetInt32", S_SET) || !check_arrays(in, "fmi3SetInt32", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi3SetInt32", vr[i], GCS_T_INTEGER)) return fmi3Error;
    for (i = 0; i < nvr; ++i) gcs_damper_values(in->d)->integer[gcs_var_slot(vr[i])] = values[i];
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!gcs3_allowed(c, "fmi3SetBoolean", S_SET) || !check_arrays(in, "fmi3SetBoolean", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi3SetBoolean", vr[i], GCS_T_BOOLEAN)) return fmi3Error;
    for (i = 0; i < nvr; ++i) gcs_damper_values(in->d)->boolean[gcs_var_slot(vr[i])] = values[i] ? 1 : 0;
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!gcs3_allowed(c, "fmi3SetString", S_SET) || !check_arrays(in, "fmi3SetString", vr, nvr, values, nValues))
        return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!settable(in, "fmi3SetString", vr[i], GCS_T_STRING)) return fmi3Error;
    for (i = 0; i < nvr; ++i)
        if (!gcs_damper_set_string(in->d, vr[i], values[i])) return fmi3Error;
    return fmi3OK;
}

/* ------------------------------------------------------------------ FMU state */
#define STATE_MASK S_ANY

static State* new_state(Instance* in, const char* fn) {
    State* s = (State*)calloc(1, sizeof(State));
    if (s) s->magic = STATE_MAGIC;
    else gcs3_fail(in, fn, "out of memory");
    return s;
}

static int valid_state(Instance* in, const char* fn, fmi3FMUState s) {
    if (s && ((State*)s)->magic == STATE_MAGIC) return 1;
    gcs3_fail(in, fn, "not an FMU state of this FMU (NULL or freed)");
    return 0;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* FMUState) {
    Instance* in = (Instance*)c;
    State* s;
    if (!gcs3_allowed(c, "fmi3GetFMUState", STATE_MASK)) return fmi3Error;
    if (!FMUState) {
        gcs3_fail(in, "fmi3GetFMUState", "FMUState is NULL");
        return fmi3Error;
    }
    if (*FMUState) {
        if (!valid_state(in, "fmi3GetFMUState", *FMUState)) return fmi3Error;
        s = (State*)*FMUState;
    } else {
        s = new_state(in, "fmi3GetFMUState");
        if (!s) return fmi3Error;
    }
    gcs_damper_save(in->d, &s->values);
    s->mode = in->state == S_DISCARDED ? S_STEP : in->state;
    s->initialized = in->initialized;
    *FMUState = s;
    return fmi3OK;
}

/* In the error state, a state taken before the error restores the instance to the state machine state it
 * was taken in (a deserialized state: step mode when the instance was initialized, else instantiated). */
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState) {
    Instance* in = (Instance*)c;
    const State* s;
    int mode, initialized;
    if (!gcs3_allowed(c, "fmi3SetFMUState", STATE_MASK)) return fmi3Error;
    if (!valid_state(in, "fmi3SetFMUState", FMUState)) return fmi3Error;
    s = (const State*)FMUState;
    mode = in->state == S_DISCARDED ? S_STEP : in->state; /* discarded: redo the step */
    initialized = in->initialized;
    if (in->state == S_ERROR) {
        if (s->mode == S_ERROR) {
            gcs3_fail(in, "fmi3SetFMUState",
                      "in the error state only an FMU state taken before the error restores the instance; this "
                      "one was taken in the error state: restore an earlier one, or call fmi3Reset");
            return fmi3Error;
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
        return fmi3Error;
    }
    in->state = mode;
    in->initialized = initialized;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* FMUState) {
    Instance* in = (Instance*)c;
    if (!gcs3_allowed(c, "fmi3FreeFMUState", STATE_MASK)) return fmi3Error;
    if (!FMUState || !*FMUState) return fmi3OK;
    if (!valid_state(in, "fmi3FreeFMUState", *FMUState)) return fmi3Error;
    ((State*)*FMUState)->magic = 0;
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t* size) {
    Instance* in = (Instance*)c;
    if (!gcs3_allowed(c, "fmi3SerializedFMUStateSize", STATE_MASK) ||
        !valid_state(in, "fmi3SerializedFMUStateSize", FMUState))
        return fmi3Error;
    if (!size) {
        gcs3_fail(in, "fmi3SerializedFMUStateSize", "size is NULL");
        return fmi3Error;
    }
    *size = gcs_state_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    Instance* in = (Instance*)c;
    if (!gcs3_allowed(c, "fmi3SerializeFMUState", STATE_MASK) || !valid_state(in, "fmi3SerializeFMUState", FMUState))
        return fmi3Error;
    if (!serializedState || size < gcs_state_serialized_size()) {
        gcs3_fail(in, "fmi3SerializeFMUState", "the buffer is NULL or smaller than fmi3SerializedFMUStateSize");
        return fmi3Error;
    }
    gcs_state_serialize(&((State*)FMUState)->values, GCS_TOKEN, (unsigned char*)serializedState);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState* FMUState) {
    Instance* in = (Instance*)c;
    GcsValues v;
    const char* problem;
    State* s;
    if (!gcs3_allowed(c, "fmi3DeserializeFMUState", STATE_MASK)) return fmi3Error;
    if (!serializedState || !FMUState) {
        gcs3_fail(in, "fmi3DeserializeFMUState", "serializedState or FMUState is NULL");
        return fmi3Error;
    }
    problem = gcs_state_deserialize((const unsigned char*)serializedState, size, GCS_TOKEN, &v);
    if (problem) {
        gcs3_fail(in, "fmi3DeserializeFMUState", problem);
        return fmi3Error;
    }
    if (*FMUState) {
        if (!valid_state(in, "fmi3DeserializeFMUState", *FMUState)) return fmi3Error;
        s = (State*)*FMUState;
    } else {
        s = new_state(in, "fmi3DeserializeFMUState");
        if (!s) return fmi3Error;
    }
    s->values = v;
    s->mode = 0; /* not recorded in the serialized form */
    s->initialized = in->initialized;
    *FMUState = s;
    return fmi3OK;
}

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    if (c) gcs3_fail((Instance*)c, "fmi3EnterStepMode", "no event mode to leave (hasEventMode = false)");
    return fmi3Error;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* eventHandlingNeeded,
                      fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
    Instance* in = (Instance*)c;
    GcsValues* v;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!gcs3_allowed(c, "fmi3DoStep", S_STEP)) return fmi3Error;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime) {
        gcs3_fail(in, "fmi3DoStep", "an output argument is NULL");
        return fmi3Error;
    }
    if (!isfinite(currentCommunicationPoint) || !(communicationStepSize > 0.0) || !isfinite(communicationStepSize)) {
        gcs3_fail(in, "fmi3DoStep", "currentCommunicationPoint must be finite and communicationStepSize > 0");
        return fmi3Error;
    }
    v = gcs_damper_values(in->d);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    if (gcs_damper_step(in->d, currentCommunicationPoint, communicationStepSize) != GCS_OK) {
        v->real[GCS_VR_TIME] = currentCommunicationPoint;
        *lastSuccessfulTime = currentCommunicationPoint;
        in->state = S_DISCARDED;
        return fmi3Discard;
    }
    v->real[GCS_VR_TIME] = currentCommunicationPoint + communicationStepSize;
    *lastSuccessfulTime = v->real[GCS_VR_TIME];
    return fmi3OK;
}

