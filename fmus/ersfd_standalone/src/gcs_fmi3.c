/* FMI 3.0 co-simulation interface of the standalone ERSFD damper: the FMI 3.0 types and signatures on the
 * version-neutral core (gcs_fmi_core.c has the state machine, the checks and the FMU states; FMI 3.0's
 * wording and rules are FMI3 below).
 *
 * The same C core as the FMI 2.0 binary: Float64 variables with the same value references, plus the
 * independent variable time. Co-simulation without event mode (hasEventMode = false): Instantiated ->
 * Initialization Mode -> Step Mode -> Terminated; after fmi3DoStep returned fmi3Discard the instance accepts
 * no fmi3DoStep until an FMU state is restored (fmi3SetFMUState: "redo the step"), as in FMI 2.0. Memory:
 * calloc/free at instantiation, initialisation and for FMU states; none in fmi3DoStep. The functions of what
 * this FMU does not have (other variable types, model exchange, clocks, ...) are in gcs_fmi3_unsupported.c.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "gcs_config.h"
#include "gcs_fmi_core.h"

typedef struct {
    GcsCore core; /* first: an fmi3Instance is a GcsCore* as well */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logMessage;
} Instance;

static const GcsFmiVersion FMI3 = {
    .standard = "FMI 3.0",
    .state_names = {"Instantiated", "Initialization Mode", "Step Mode", "Step Mode after a discarded step",
                    "Terminated", "error"},
    .n_vr = "nValueReferences",
    .checks_n_values = 1,
    .time_is_variable = 1,
    .bool_saturated_vr = GCS_VR_SATURATED,
    .exit_init = "fmi3ExitInitializationMode",
    .size_fn = "fmi3SerializedFMUStateSize",
    .state_arg = "FMUState",
    .restore_in_error = "in the error state only an FMU state taken before the error restores the instance; "
                        "this one was taken in the error state: restore an earlier one, or call fmi3Reset",
    .state_magic = 0x47435333u,
};

#define CORE(c) ((GcsCore*)(c))
#define RET(call) return (fmi3Status)(call)

static void host_log(void* env, const char* instance, GcsStatus status, const char* category, const char* msg) {
    Instance* in = (Instance*)env;
    (void)instance; /* FMI 3.0's logger has no instance name argument; messages start with it */
    if (in->logMessage) in->logMessage(in->env, (fmi3Status)status, category, msg);
}

static void* host_alloc(void* env, size_t n, size_t size) {
    (void)env;
    return calloc(n, size);
}

static void host_release(void* env, void* p) {
    (void)env;
    free(p);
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
    host.env = in;
    host.alloc = host_alloc;
    host.release = host_release;
    host.log = host_log;
    if (!gcs_core_init(&in->core, &FMI3, &host, name, resourcePath, loggingOn)) {
        free(in);
        return NULL;
    }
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
    gcs_core_free(&in->core);
    free(in);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    RET(gcs_core_set_debug_logging(CORE(c), "fmi3SetDebugLogging", loggingOn, nCategories, categories));
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    const char* fn = "fmi3EnterInitializationMode";
    (void)toleranceDefined, (void)tolerance;
    if (gcs_core_setup(CORE(c), fn, startTime, stopTimeDefined, stopTime) != GCS_OK) return fmi3Error;
    RET(gcs_core_enter_init(CORE(c), fn));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { RET(gcs_core_exit_init(CORE(c), "fmi3ExitInitializationMode")); }

fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    RET(gcs_core_refuse(CORE(c), "fmi3EnterEventMode", "no event mode (hasEventMode = false)"));
}

fmi3Status fmi3Terminate(fmi3Instance c) { RET(gcs_core_terminate(CORE(c), "fmi3Terminate")); }
fmi3Status fmi3Reset(fmi3Instance c) { RET(gcs_core_reset(CORE(c), "fmi3Reset")); }

/* ------------------------------------------------------------------ variables */
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    RET(gcs_core_get_real(CORE(c), "fmi3GetFloat64", vr, nvr, values, nValues));
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    RET(gcs_core_get_integer(CORE(c), "fmi3GetInt32", vr, nvr, values, nValues));
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    const GcsStatus s = gcs_core_get_check(CORE(c), "fmi3GetBoolean", GCS_T_BOOLEAN, vr, nvr, values, nValues);
    size_t i;
    if (s != GCS_ERROR)
        for (i = 0; i < nvr; ++i) values[i] = gcs_core_boolean(CORE(c), vr[i]) ? fmi3True : fmi3False;
    RET(s);
}

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues) {
    RET(gcs_core_get_string(CORE(c), "fmi3GetString", vr, nvr, values, nValues));
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    RET(gcs_core_set_real(CORE(c), "fmi3SetFloat64", vr, nvr, values, nValues));
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    RET(gcs_core_set_integer(CORE(c), "fmi3SetInt32", vr, nvr, values, nValues));
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues) {
    const GcsStatus s = gcs_core_set_check(CORE(c), "fmi3SetBoolean", GCS_T_BOOLEAN, vr, nvr, values, nValues);
    size_t i;
    if (s == GCS_OK)
        for (i = 0; i < nvr; ++i) gcs_core_set_boolean(CORE(c), vr[i], values[i] ? 1 : 0);
    RET(s);
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues) {
    RET(gcs_core_set_string(CORE(c), "fmi3SetString", vr, nvr, values, nValues));
}

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* FMUState) {
    RET(gcs_core_get_state(CORE(c), "fmi3GetFMUState", FMUState));
}

/* In the error state, a state taken before the error restores the instance to the state machine state it
 * was taken in (a deserialized state: step mode when the instance was initialized, else instantiated). */
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState) {
    RET(gcs_core_set_state(CORE(c), "fmi3SetFMUState", FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* FMUState) {
    RET(gcs_core_free_state(CORE(c), "fmi3FreeFMUState", FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t* size) {
    RET(gcs_core_state_size(CORE(c), "fmi3SerializedFMUStateSize", FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    RET(gcs_core_serialize(CORE(c), "fmi3SerializeFMUState", FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState* FMUState) {
    RET(gcs_core_deserialize(CORE(c), "fmi3DeserializeFMUState", serializedState, size, FMUState));
}

/* ------------------------------------------------------------------ co-simulation */
fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    RET(gcs_core_refuse(CORE(c), "fmi3EnterStepMode", "no event mode to leave (hasEventMode = false)"));
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* eventHandlingNeeded,
                      fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
    const char* fn = "fmi3DoStep";
    GcsStatus s;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!gcs_core_allowed(CORE(c), fn, GCS_S_STEP)) return fmi3Error;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        RET(gcs_core_refuse(CORE(c), fn, "an output argument is NULL"));
    s = gcs_core_do_step(CORE(c), fn, currentCommunicationPoint, communicationStepSize);
    if (s == GCS_ERROR) return fmi3Error;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = gcs_core_time(CORE(c)); /* after a discarded step: currentCommunicationPoint */
    RET(s);
}
