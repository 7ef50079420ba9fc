/* GcsTypes: a small FMI 2.0 co-simulation FMU with a variable of every type, for the tests.
 *
 * Parameters: gain (Real), n0 (Integer), direction (Enumeration Direction: 1 = up, 2 = down),
 * enabled (Boolean), label (String). Inputs: u (Real), k (Integer), b (Boolean), s (String).
 * State: x (the integral of u) and the number of steps taken. Every doStep(t, h) holds the inputs
 * over the step (FMI semantics): x += h * u, steps += 1. Outputs, computed when they are read:
 *
 *   y = gain * x                                   (Real)
 *   counter = n0 + d * steps, d = +1 up, -1 down, 0 when not enabled   (Integer)
 *   ksum = counter + k                             (Integer, direct feedthrough of k)
 *   direction_out = direction                      (Enumeration)
 *   even = counter is even                         (Boolean)
 *   both = b and enabled                           (Boolean, direct feedthrough of b)
 *   text = label + "/" + s                         (String, direct feedthrough of s)
 *
 * FMU state (get/set/free) is supported; serialization is not. Built by the tests with the FMI 2.0
 * headers that fmpy ships (tests/orchestrator/types_testkit.py).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum {
    VR_GAIN = 1, VR_U = 2, VR_Y = 3,
    VR_N0 = 10, VR_K = 11, VR_COUNTER = 12, VR_KSUM = 13, VR_DIRECTION = 14, VR_DIRECTION_OUT = 15,
    VR_ENABLED = 20, VR_B = 21, VR_EVEN = 22, VR_BOTH = 23,
    VR_LABEL = 30, VR_S = 31, VR_TEXT = 32
};

typedef struct {
    double gain, u, x;
    int n0, k, direction, steps;
    int enabled, b;
    char *label, *s, *text;
    const fmi2CallbackFunctions *cb;
    char name[64];
} Instance;

static char *dup_text(const char *s) {
    size_t n = strlen(s ? s : "");
    char *out = malloc(n + 1);
    memcpy(out, s ? s : "", n + 1);
    return out;
}

static void say(Instance *c, fmi2Status status, const char *msg) {
    if (c->cb && c->cb->logger) c->cb->logger(c->cb->componentEnvironment, c->name, status, "logError", "%s", msg);
}

static int counter(const Instance *c) {
    int d = c->enabled ? (c->direction == 1 ? 1 : -1) : 0;
    return c->n0 + d * c->steps;
}

/* ---- common functions ---- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    (void)res; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || strcmp(guid, "{6f1e4c2a-8d3b-4f5e-9a7c-0b1d2e3f4a5b}") != 0) return NULL;
    Instance *c = calloc(1, sizeof(Instance));
    c->gain = 1.0;
    c->direction = 1;
    c->enabled = fmi2True;
    c->label = dup_text("none");
    c->s = dup_text("");
    c->text = dup_text("");
    c->cb = cb;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "GcsTypes");
    return c;
}

void fmi2FreeInstance(fmi2Component c_) {
    Instance *c = c_;
    if (!c) return;
    free(c->label); free(c->s); free(c->text); free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_on, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean stop_on, fmi2Real stop) {
    (void)c; (void)tol_on; (void)tol; (void)t0; (void)stop_on; (void)stop;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c_) {
    Instance *c = c_;
    c->x = 0.0;
    c->steps = 0;
    return fmi2OK;
}

/* ---- getting and setting values ---- */
fmi2Status fmi2GetReal(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_GAIN: v[i] = c->gain; break;
        case VR_U: v[i] = c->u; break;
        case VR_Y: v[i] = c->gain * c->x; break;
        default: say(c, fmi2Error, "fmi2GetReal: unknown value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_N0: v[i] = c->n0; break;
        case VR_K: v[i] = c->k; break;
        case VR_COUNTER: v[i] = counter(c); break;
        case VR_KSUM: v[i] = counter(c) + c->k; break;
        case VR_DIRECTION: case VR_DIRECTION_OUT: v[i] = c->direction; break;
        default: say(c, fmi2Error, "fmi2GetInteger: unknown value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_ENABLED: v[i] = c->enabled; break;
        case VR_B: v[i] = c->b; break;
        case VR_EVEN: v[i] = counter(c) % 2 == 0; break;
        case VR_BOTH: v[i] = c->b && c->enabled; break;
        default: say(c, fmi2Error, "fmi2GetBoolean: unknown value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c_, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_LABEL: v[i] = c->label; break;
        case VR_S: v[i] = c->s; break;
        case VR_TEXT: {
            size_t len = strlen(c->label) + strlen(c->s) + 2;
            free(c->text);
            c->text = malloc(len);
            snprintf(c->text, len, "%s/%s", c->label, c->s);
            v[i] = c->text;
            break;
        }
        default: say(c, fmi2Error, "fmi2GetString: unknown value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_GAIN: c->gain = v[i]; break;
        case VR_U: c->u = v[i]; break;
        default: say(c, fmi2Error, "fmi2SetReal: not a parameter or input"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_N0: c->n0 = v[i]; break;
        case VR_K: c->k = v[i]; break;
        case VR_DIRECTION:
            if (v[i] != 1 && v[i] != 2) {
                say(c, fmi2Error, "direction must be 1 (up) or 2 (down)");
                return fmi2Error;
            }
            c->direction = v[i];
            break;
        default: say(c, fmi2Error, "fmi2SetInteger: not a parameter or input"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_ENABLED: c->enabled = v[i] != 0; break;
        case VR_B: c->b = v[i] != 0; break;
        default: say(c, fmi2Error, "fmi2SetBoolean: not a parameter or input"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c_, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    Instance *c = c_;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_LABEL: free(c->label); c->label = dup_text(v[i]); break;
        case VR_S: free(c->s); c->s = dup_text(v[i]); break;
        default: say(c, fmi2Error, "fmi2SetString: not a parameter or input"); return fmi2Error;
        }
    }
    return fmi2OK;
}

/* ---- FMU state ---- */
fmi2Status fmi2GetFMUstate(fmi2Component c_, fmi2FMUstate *state) {
    Instance *c = c_;
    Instance *copy = malloc(sizeof(Instance));
    *copy = *c;
    copy->label = dup_text(c->label);
    copy->s = dup_text(c->s);
    copy->text = dup_text("");
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c_, fmi2FMUstate state) {
    Instance *c = c_, *from = state;
    char *text = c->text;
    free(c->label);
    free(c->s);
    *c = *from;
    c->label = dup_text(from->label);
    c->s = dup_text(from->s);
    c->text = text;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)c;
    Instance *s = *state;
    if (s) { free(s->label); free(s->s); free(s->text); free(s); }
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)c; (void)s; (void)n;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)c; (void)s; (void)b; (void)n;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)c; (void)b; (void)n; (void)s;
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real du[],
                                        fmi2Real dz[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return fmi2Error;
}

/* ---- co-simulation ---- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)order; (void)v;
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c_, fmi2Real t, fmi2Real h, fmi2Boolean no_rollback) {
    Instance *c = c_;
    (void)t; (void)no_rollback;
    c->x += h * c->u;
    c->steps += 1;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)c; (void)k;
    *v = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}
