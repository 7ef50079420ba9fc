/* FMI 2.0 co-simulation interface of the standalone ERSFD damper: the FMI 2.0 types and signatures on the
 * version-neutral core (gcs_fmi_core.c has the state machine, the checks and the FMU states; FMI 2.0's
 * wording and rules are FMI2 below). States: instantiated, initialization mode, stepComplete, stepFailed
 * (after doStep returned fmi2Discard: fmi2SetFMUstate returns to stepComplete, as the standard's "redo the
 * step"), terminated, error. Memory comes from the host's callbacks only.
 */
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "gcs_config.h"
#include "gcs_fmi_core.h"

typedef struct {
    GcsCore core; /* first: an fmi2Component is a GcsCore* as well */
    fmi2CallbackFunctions cb;
    char text[4400];
} Instance;

static const GcsFmiVersion FMI2 = {
    .standard = "FMI 2.0",
    .state_names = {"instantiated", "initialization mode", "stepComplete", "stepFailed", "terminated",
                    "error"},
    .n_vr = "nvr",
    .checks_n_values = 0,
    .time_is_variable = 0,
    .bool_saturated_vr = GCS_FMI2_VR_SATURATED,
    .exit_init = "fmi2ExitInitializationMode",
    .size_fn = "fmi2SerializedFMUstateSize",
    .state_arg = "FMUstate",
    .restore_in_error = "in state error only an FMU state taken before the error restarts the simulation "
                        "(FMI 2.0 section 2.1.3); this one was taken in state error: restore an earlier one, "
                        "or call fmi2Reset",
    .state_magic = 0x47435346u,
};

#define CORE(c) ((GcsCore*)(c))
#define RET(call) return (fmi2Status)(call)

/* The host's logger, with '%' doubled (the message is a printf format for the logger). */
static void host_log(void* env, const char* instance, GcsStatus status, const char* category, const char* msg) {
    Instance* in = (Instance*)env;
    size_t i, o = 0;
    if (!in->cb.logger) return;
    for (i = 0; msg[i] && o + 2 < sizeof in->text; ++i) {
        in->text[o++] = msg[i];
        if (msg[i] == '%') in->text[o++] = '%';
    }
    in->text[o] = '\0';
    in->cb.logger(in->cb.componentEnvironment, instance, (fmi2Status)status, category, in->text);
}

static void* host_alloc(void* env, size_t n, size_t size) { return ((Instance*)env)->cb.allocateMemory(n, size); }
static void host_release(void* env, void* p) { ((Instance*)env)->cb.freeMemory(p); }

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
    host.env = in;
    host.alloc = host_alloc;
    host.release = host_release;
    host.log = host_log;
    if (!gcs_core_init(&in->core, &FMI2, &host, name, path, loggingOn)) {
        functions->freeMemory(in);
        return NULL;
    }
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance* in = (Instance*)c;
    if (!in) return;
    gcs_core_free(&in->core);
    in->cb.freeMemory(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    RET(gcs_core_set_debug_logging(CORE(c), "fmi2SetDebugLogging", loggingOn, nCategories, categories));
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined, (void)tolerance;
    RET(gcs_core_setup(CORE(c), "fmi2SetupExperiment", startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { RET(gcs_core_enter_init(CORE(c), "fmi2EnterInitializationMode")); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { RET(gcs_core_exit_init(CORE(c), "fmi2ExitInitializationMode")); }
fmi2Status fmi2Terminate(fmi2Component c) { RET(gcs_core_terminate(CORE(c), "fmi2Terminate")); }
fmi2Status fmi2Reset(fmi2Component c) { RET(gcs_core_reset(CORE(c), "fmi2Reset")); }

/* ------------------------------------------------------------------ variables */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    RET(gcs_core_get_real(CORE(c), "fmi2GetReal", vr, nvr, value, nvr));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    RET(gcs_core_get_integer(CORE(c), "fmi2GetInteger", vr, nvr, value, nvr));
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    const GcsStatus s = gcs_core_get_check(CORE(c), "fmi2GetBoolean", GCS_T_BOOLEAN, vr, nvr, value, nvr);
    size_t i;
    if (s != GCS_ERROR)
        for (i = 0; i < nvr; ++i) value[i] = gcs_core_boolean(CORE(c), vr[i]) ? fmi2True : fmi2False;
    RET(s);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    RET(gcs_core_get_string(CORE(c), "fmi2GetString", vr, nvr, value, nvr));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    RET(gcs_core_set_real(CORE(c), "fmi2SetReal", vr, nvr, value, nvr));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    RET(gcs_core_set_integer(CORE(c), "fmi2SetInteger", vr, nvr, value, nvr));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    const GcsStatus s = gcs_core_set_check(CORE(c), "fmi2SetBoolean", GCS_T_BOOLEAN, vr, nvr, value, nvr);
    size_t i;
    if (s == GCS_OK)
        for (i = 0; i < nvr; ++i) gcs_core_set_boolean(CORE(c), vr[i], value[i] != fmi2False);
    RET(s);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    RET(gcs_core_set_string(CORE(c), "fmi2SetString", vr, nvr, value, nvr));
}

/* ------------------------------------------------------------------ FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    RET(gcs_core_get_state(CORE(c), "fmi2GetFMUstate", FMUstate));
}

/* In state error, a state taken before the error restarts the simulation (FMI 2.0 section 2.1.3): the
 * instance returns to the state machine state it was taken in. A deserialized state (no such record)
 * returns to stepComplete when the instance was initialized, else to instantiated. */
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    RET(gcs_core_set_state(CORE(c), "fmi2SetFMUstate", FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    RET(gcs_core_free_state(CORE(c), "fmi2FreeFMUstate", FMUstate));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    RET(gcs_core_state_size(CORE(c), "fmi2SerializedFMUstateSize", FMUstate, size));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    RET(gcs_core_serialize(CORE(c), "fmi2SerializeFMUstate", FMUstate, (unsigned char*)serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate* FMUstate) {
    RET(gcs_core_deserialize(CORE(c), "fmi2DeSerializeFMUstate", (const unsigned char*)serializedState, size,
                             FMUstate));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    RET(gcs_core_refuse(CORE(c), "fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative = false)"));
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    RET(gcs_core_refuse(CORE(c), "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs = false)"));
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    RET(gcs_core_refuse(CORE(c), "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder = 0)"));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    RET(gcs_core_do_step(CORE(c), "fmi2DoStep", currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    RET(gcs_core_refuse(CORE(c), "fmi2CancelStep", "no asynchronous step to cancel (doStep never returns fmi2Pending)"));
}

#define STATUS_MASK (GCS_S_STEP | GCS_S_DISCARDED)

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
    (void)s, (void)value;
    if (!gcs_core_allowed(CORE(c), "fmi2GetStatus", STATUS_MASK)) return fmi2Error;
    return fmi2Discard; /* fmi2DoStepStatus and fmi2PendingStatus exist only for asynchronous steps */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
    if (!gcs_core_allowed(CORE(c), "fmi2GetRealStatus", STATUS_MASK)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime || !value) return fmi2Discard;
    *value = gcs_core_time(CORE(c));
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
    (void)s, (void)value;
    if (!gcs_core_allowed(CORE(c), "fmi2GetIntegerStatus", STATUS_MASK)) return fmi2Error;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
    if (!gcs_core_allowed(CORE(c), "fmi2GetBooleanStatus", STATUS_MASK)) return fmi2Error;
    if (s != fmi2Terminated || !value) return fmi2Discard;
    *value = fmi2False; /* the damper never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
    (void)s, (void)value;
    if (!gcs_core_allowed(CORE(c), "fmi2GetStringStatus", STATUS_MASK)) return fmi2Error;
    return fmi2Discard;
}

/* ------------------------------------------------------------------ model exchange: not provided */
#define NO_ME(fn) RET(gcs_core_refuse(CORE(c), fn, "this FMU is co-simulation only (no ModelExchange)"))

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
