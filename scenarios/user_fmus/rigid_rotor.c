/* RigidRotor.fmu: a gear-side stand-in for gearcosim, written in C as an FMI 2.0 co-simulation FMU.
 *
 * Example of swapping the gear unit for an FMU that is not made with pythonfmu
 * (scenarios/rigid_rotor.toml, docs/scenarios.md "Swapping a unit for another FMU"). The pinion and the
 * gear are rigid bodies on their journals, each with its two lateral degrees of freedom only (no mesh,
 * no axial or torsional motion): the lateral equations of Gear8Dof (docs/gearpair.md) with the mesh
 * force removed,
 *
 *   m_p x_p'' + c_px x_p' + k_px x_p = Fpx + m_p e_p w_p^2 cos(w_p t)
 *   m_p y_p'' + c_py y_p' + k_py y_p = Fpy + m_p g + m_p e_p w_p^2 sin(w_p t)
 *   m_g x_g'' + c_gx x_g' + k_gx x_g = Fgx + m_g e_g w_g^2 cos(w_g t)
 *   m_g y_g'' + c_gy y_g' + k_gy y_g = Fgy - m_g g - m_g e_g w_g^2 sin(w_g t)
 *
 * with c = 2 zeta_support sqrt(k m) per direction, w_p = 2 pi speed_rpm / 60, w_g = w_p n_teeth_p /
 * n_teeth_g (the gear turns the other way: -sin, and gravity is -y_g, as in Gear8Dof's frames). SI units.
 *
 * The coupling variables are Gear8Dof's, with the same names, units and causalities: inputs Fpx, Fpy,
 * Fgx, Fgy (N, the damper forces on the journals), outputs x_p, y_p, vx_p, vy_p, x_g, y_g, vx_g, vy_g
 * (m, m/s), so a scenario's connections to the dampers do not change when the gear unit is swapped.
 *
 * Semantics (FMI 2.0):
 * - an input set before fmi2DoStep(t, h) is the value at the communication point t and holds over the
 *   step; the step is integrated with n_substeps classical RK4 sub-steps (the unbalance at each stage's
 *   absolute time). The outputs are the state: they depend on no input directly (dependencies="").
 * - initialisation: in initialization mode the outputs are the static equilibrium under the current
 *   inputs and gravity (velocities 0); fmi2ExitInitializationMode checks every parameter against the
 *   range of modelDescription.xml (fmi2Error, the parameter named) and the inputs, and starts there.
 * - a non-finite input, a tunable parameter out of range, a sub-step beyond RK4's stability limit or a
 *   non-finite result refuses the step with fmi2Discard and a message naming the variable; the state is
 *   unchanged. fmi2SetFMUstate brings the instance back to stepComplete (FMI 2.0: redo the step).
 * - the FMI 2.0 co-simulation state machine is enforced: a call the standard does not allow in the
 *   current state returns fmi2Error with a message naming the function and the state.
 * - FMU state: fmi2GetFMUstate / fmi2SetFMUstate / fmi2FreeFMUstate (copies of every value), so an
 *   iterating master can roll a step back; no serialisation (canSerializeFMUstate = false).
 * - memory from the host's allocateMemory / freeMemory only, no global state (any number of instances);
 *   messages through the host's logger (errors even with logging off; '%' doubled).
 *
 * Build: python scenarios/user_fmus/build_rigid_rotor.py (see that file).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#define RR_TOKEN "{4f6c2a1e-8d3b-4e5f-9a70-5b1c2d3e4f60}" /* the guid of modelDescription.xml */
#define RR_PI 3.14159265358979323846
#define RR_STABLE_OMEGA_H 2.5 /* RK4's limit on the imaginary axis is 2 sqrt(2) = 2.83 */

/* Value references (modelDescription.xml): Reals 0..22, Integers 23..25. */
enum {
    VR_FPX, VR_FPY, VR_FGX, VR_FGY,                                     /* inputs */
    VR_X_P, VR_Y_P, VR_VX_P, VR_VY_P, VR_X_G, VR_Y_G, VR_VX_G, VR_VY_G, /* outputs = the state */
    VR_M_P, VR_M_G, VR_E_P, VR_E_G, VR_K_PX, VR_K_PY, VR_K_GX, VR_K_GY, VR_ZETA, VR_GRAVITY, VR_SPEED,
    N_REAL,
    VR_N_TEETH_P = N_REAL, VR_N_TEETH_G, VR_N_SUBSTEPS,
    N_VR
};
#define N_INT (N_VR - N_REAL)
#define N_STATE 8

enum { C_INPUT, C_OUTPUT, C_FIXED, C_TUNABLE };

typedef struct {
    const char* name;
    int causality;
    double start, lo, hi; /* the declared range (inclusive) of a parameter */
} VarInfo;

static const VarInfo VARS[N_VR] = {
    {"Fpx", C_INPUT, 0, 0, 0},
    {"Fpy", C_INPUT, 0, 0, 0},
    {"Fgx", C_INPUT, 0, 0, 0},
    {"Fgy", C_INPUT, 0, 0, 0},
    {"x_p", C_OUTPUT, 0, 0, 0},
    {"y_p", C_OUTPUT, 0, 0, 0},
    {"vx_p", C_OUTPUT, 0, 0, 0},
    {"vy_p", C_OUTPUT, 0, 0, 0},
    {"x_g", C_OUTPUT, 0, 0, 0},
    {"y_g", C_OUTPUT, 0, 0, 0},
    {"vx_g", C_OUTPUT, 0, 0, 0},
    {"vy_g", C_OUTPUT, 0, 0, 0},
    {"m_p", C_FIXED, 0.8, 0.001, 1000.0},
    {"m_g", C_FIXED, 1.5, 0.001, 1000.0},
    {"e_p", C_FIXED, 20e-6, 0.0, 0.1},
    {"e_g", C_FIXED, 20e-6, 0.0, 0.1},
    {"k_px", C_FIXED, 2e6, 1000.0, 1e12},
    {"k_py", C_FIXED, 2e6, 1000.0, 1e12},
    {"k_gx", C_FIXED, 2e6, 1000.0, 1e12},
    {"k_gy", C_FIXED, 2e6, 1000.0, 1e12},
    {"zeta_support", C_FIXED, 0.02, 0.0, 0.999},
    {"gravity", C_FIXED, 9.81, 0.0, 100.0},
    {"speed_rpm", C_TUNABLE, 12000.0, 0.0, 1e5},
    {"n_teeth_p", C_FIXED, 47, 5, 300},
    {"n_teeth_g", C_FIXED, 53, 5, 300},
    {"n_substeps", C_TUNABLE, 4, 1, 10000},
};

typedef struct {
    double real[N_REAL];
    int integer[N_INT];
    double time;
} Values;

enum { S_INSTANTIATED = 1, S_INIT = 2, S_STEP = 4, S_FAILED = 8, S_TERMINATED = 16, S_ERROR = 32 };
#define S_ANY (S_INSTANTIATED | S_INIT | S_STEP | S_FAILED | S_TERMINATED | S_ERROR)
#define S_GET (S_INIT | S_STEP | S_FAILED | S_TERMINATED | S_ERROR)
#define S_SET (S_INSTANTIATED | S_INIT | S_STEP)

typedef struct {
    fmi2CallbackFunctions cb;
    char* name;
    int state;
    int log_on[5]; /* logStatusWarning, logStatusDiscard, logStatusError, logStatusFatal, logAll */
    Values v;
    char text[1200], escaped[2400];
} Instance;

typedef struct {
    unsigned magic;
    Values v;
} State;
#define STATE_MAGIC 0x52524f54u /* "RROT" */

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

/* ------------------------------------------------------------------ logging */
/* A message through the host's logger: category by status, '%' doubled (the logger's message is a
 * format string). Warnings need logging on; errors and discards always reach the host. */
static void say(Instance* in, fmi2Status status, const char* fmt, ...) {
    int k = status == fmi2Warning ? 0 : status == fmi2Discard ? 1 : status == fmi2Error ? 2 : 3;
    size_t i, o = 0;
    va_list ap;
    if (status == fmi2OK) k = 4;
    if (!in->cb.logger || !(in->log_on[k] || in->log_on[4])) return;
    va_start(ap, fmt);
    vsnprintf(in->text, sizeof in->text, fmt, ap);
    va_end(ap);
    for (i = 0; in->text[i] && o + 2 < sizeof in->escaped; ++i) {
        in->escaped[o++] = in->text[i];
        if (in->text[i] == '%') in->escaped[o++] = '%';
    }
    in->escaped[o] = '\0';
    in->cb.logger(in->cb.componentEnvironment, in->name, status, CATEGORIES[k], in->escaped);
}

/* NULL check and state check: 0 (and a logged error) when fn may not be called now. */
static int allowed(fmi2Component c, const char* fn, int mask) {
    Instance* in = (Instance*)c;
    if (!in) return 0;
    if (in->state & mask) return 1;
    say(in, fmi2Error, "%s: not allowed in state %s (FMI 2.0 state machine)", fn, state_name(in->state));
    return 0;
}

static int arrays_ok(Instance* in, const char* fn, const void* vr, size_t nvr, const void* value) {
    if (nvr == 0 || (vr && value)) return 1;
    say(in, fmi2Error, "%s: a NULL array with nvr = %u", fn, (unsigned)nvr);
    return 0;
}

/* ------------------------------------------------------------------ the model */
static void set_defaults(Values* v) {
    int i;
    memset(v, 0, sizeof *v);
    for (i = 0; i < N_REAL; ++i) v->real[i] = VARS[i].start;
    for (i = 0; i < N_INT; ++i) v->integer[i] = (int)VARS[N_REAL + i].start;
}

/* The static equilibrium under the current inputs and gravity (zero-mean unbalance left out). */
static void equilibrium(Values* v) {
    const double* r = v->real;
    double g = r[VR_GRAVITY];
    v->real[VR_X_P] = r[VR_FPX] / r[VR_K_PX];
    v->real[VR_Y_P] = (r[VR_FPY] + r[VR_M_P] * g) / r[VR_K_PY];
    v->real[VR_X_G] = r[VR_FGX] / r[VR_K_GX];
    v->real[VR_Y_G] = (r[VR_FGY] - r[VR_M_G] * g) / r[VR_K_GY];
    v->real[VR_VX_P] = v->real[VR_VY_P] = v->real[VR_VX_G] = v->real[VR_VY_G] = 0.0;
}

/* The right-hand side for the state s = [x, y, vx, vy] of the pinion then the gear (the outputs' order). */
static void rhs(const Values* v, double t, const double s[N_STATE], double ds[N_STATE]) {
    const double* r = v->real;
    double w_p = 2.0 * RR_PI * r[VR_SPEED] / 60.0;
    int b;
    for (b = 0; b < 2; ++b) {
        double m = r[VR_M_P + b], e = r[VR_E_P + b], kx = r[VR_K_PX + 2 * b], ky = r[VR_K_PY + 2 * b];
        double w = b == 0 ? w_p : w_p * v->integer[VR_N_TEETH_P - N_REAL] / v->integer[VR_N_TEETH_G - N_REAL];
        double sense = b == 0 ? 1.0 : -1.0, u = m * e * w * w;
        double cx = 2.0 * r[VR_ZETA] * sqrt(kx * m), cy = 2.0 * r[VR_ZETA] * sqrt(ky * m);
        const double* q = s + 4 * b;
        double* dq = ds + 4 * b;
        dq[0] = q[2];
        dq[1] = q[3];
        dq[2] = (r[VR_FPX + 2 * b] - cx * q[2] - kx * q[0] + u * cos(w * t)) / m;
        dq[3] = (r[VR_FPY + 2 * b] - cy * q[3] - ky * q[1] + sense * (m * r[VR_GRAVITY] + u * sin(w * t))) / m;
    }
}

/* n classical RK4 sub-steps of h / n from t, the inputs held; the result in s. */
static void integrate(const Values* v, double t, double h, int n, double s[N_STATE]) {
    double k1[N_STATE], k2[N_STATE], k3[N_STATE], k4[N_STATE], tmp[N_STATE], dt = h / n;
    int i, j;
    for (j = 0; j < n; ++j) {
        double tj = t + j * dt;
        rhs(v, tj, s, k1);
        for (i = 0; i < N_STATE; ++i) tmp[i] = s[i] + 0.5 * dt * k1[i];
        rhs(v, tj + 0.5 * dt, tmp, k2);
        for (i = 0; i < N_STATE; ++i) tmp[i] = s[i] + 0.5 * dt * k2[i];
        rhs(v, tj + 0.5 * dt, tmp, k3);
        for (i = 0; i < N_STATE; ++i) tmp[i] = s[i] + dt * k3[i];
        rhs(v, tj + dt, tmp, k4);
        for (i = 0; i < N_STATE; ++i) s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/* The first parameter out of its declared range (only the tunable ones if tunable_only): 0, or 1 with
 * a message in buf. */
static int parameter_problem(const Values* v, int tunable_only, char* buf, size_t cap) {
    int vr;
    for (vr = VR_M_P; vr < N_VR; ++vr) {
        const VarInfo* p = &VARS[vr];
        double x = vr < N_REAL ? v->real[vr] : (double)v->integer[vr - N_REAL];
        if (tunable_only && p->causality != C_TUNABLE) continue;
        if (isfinite(x) && x >= p->lo && x <= p->hi) continue;
        if (vr < N_REAL)
            snprintf(buf, cap, "parameter %s = %.17g out of range: allowed [%.17g, %.17g]", p->name, x, p->lo,
                     p->hi);
        else
            snprintf(buf, cap, "parameter %s = %d out of range: allowed %d..%d", p->name, (int)x, (int)p->lo,
                     (int)p->hi);
        return 1;
    }
    return 0;
}

static int input_problem(const Values* v, char* buf, size_t cap) {
    int vr;
    for (vr = VR_FPX; vr <= VR_FGY; ++vr) {
        if (isfinite(v->real[vr])) continue;
        snprintf(buf, cap, "input %s = %g is not finite", VARS[vr].name, v->real[vr]);
        return 1;
    }
    return 0;
}

/* ------------------------------------------------------------------ common functions */
const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    const char* name = instanceName ? instanceName : "";
    const char* problem = NULL;
    Instance* in;
    int k;
    (void)fmuResourceLocation, (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory)
        problem = "fmi2Instantiate: the callbacks allocateMemory and freeMemory are required";
    else if (fmuType != fmi2CoSimulation)
        problem = "fmi2Instantiate: RigidRotor is a co-simulation FMU only";
    else if (fmuGUID && fmuGUID[0] && strcmp(fmuGUID, RR_TOKEN) != 0) /* an empty GUID is not checked */
        problem = "fmi2Instantiate: the GUID is not this binary's " RR_TOKEN
                  " (modelDescription.xml and binary of different builds?)";
    if (problem) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError", problem);
        return NULL;
    }
    in = (Instance*)functions->allocateMemory(1, sizeof(Instance));
    if (!in) return NULL;
    in->name = (char*)functions->allocateMemory(strlen(name) + 1, 1);
    if (!in->name) {
        functions->freeMemory(in);
        return NULL;
    }
    strcpy(in->name, name);
    in->cb = *functions;
    for (k = 0; k < 5; ++k) in->log_on[k] = loggingOn ? 1 : (k == 1 || k == 2 || k == 3);
    set_defaults(&in->v);
    in->state = S_INSTANTIATED;
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance* in = (Instance*)c;
    if (!in) return;
    in->cb.freeMemory(in->name);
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
        say(in, fmi2Error, "fmi2SetDebugLogging: categories is NULL with nCategories > 0");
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
            say(in, fmi2Error, "fmi2SetDebugLogging: unknown log category %s (modelDescription.xml lists them)",
                categories[i] ? categories[i] : "NULL");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance* in = (Instance*)c;
    (void)toleranceDefined, (void)tolerance;
    if (!allowed(c, "fmi2SetupExperiment", S_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(stopTime >= startTime))) {
        say(in, fmi2Error, "fmi2SetupExperiment: startTime must be finite and stopTime >= startTime");
        return fmi2Error;
    }
    in->v.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    if (!allowed(c, "fmi2EnterInitializationMode", S_INSTANTIATED)) return fmi2Error;
    ((Instance*)c)->state = S_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance* in = (Instance*)c;
    char text[400];
    if (!allowed(c, "fmi2ExitInitializationMode", S_INIT)) return fmi2Error;
    if (parameter_problem(&in->v, 0, text, sizeof text) || input_problem(&in->v, text, sizeof text)) {
        say(in, fmi2Error, "fmi2ExitInitializationMode: %s", text);
        in->state = S_ERROR;
        return fmi2Error;
    }
    equilibrium(&in->v);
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
    set_defaults(&in->v);
    in->state = S_INSTANTIATED;
    return fmi2OK;
}

/* ------------------------------------------------------------------ variables */
static int valid_vr(Instance* in, const char* fn, fmi2ValueReference vr, int integer) {
    if (integer ? (vr >= N_REAL && vr < N_VR) : vr < N_REAL) return 1;
    say(in, fmi2Error, "%s: value reference %u is not a%s variable of this FMU", fn, (unsigned)vr,
        integer ? "n Integer" : " Real");
    return 0;
}

/* May vr be set now? Inputs in instantiated, initialization mode and stepComplete; fixed parameters
 * before fmi2ExitInitializationMode; tunable ones also in stepComplete; outputs never. */
static int settable(Instance* in, const char* fn, fmi2ValueReference vr) {
    int c = VARS[vr].causality;
    if (c == C_INPUT || c == C_TUNABLE) return 1;
    if (c == C_FIXED && (in->state & (S_INSTANTIATED | S_INIT))) return 1;
    if (c == C_FIXED)
        say(in, fmi2Error, "%s: parameter %s is fixed: it can be set only before fmi2ExitInitializationMode", fn,
            VARS[vr].name);
    else
        say(in, fmi2Error, "%s: %s is an output and cannot be set", fn, VARS[vr].name);
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2GetReal", S_GET) || !arrays_ok(in, "fmi2GetReal", vr, nvr, value)) return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!valid_vr(in, "fmi2GetReal", vr[i], 0)) return fmi2Error;
    if (in->state == S_INIT) equilibrium(&in->v); /* the outputs follow the inputs and parameters set so far */
    for (i = 0; i < nvr; ++i) value[i] = in->v.real[vr[i]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2GetInteger", S_GET) || !arrays_ok(in, "fmi2GetInteger", vr, nvr, value))
        return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!valid_vr(in, "fmi2GetInteger", vr[i], 1)) return fmi2Error;
    for (i = 0; i < nvr; ++i) value[i] = in->v.integer[vr[i] - N_REAL];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2GetBoolean", S_GET) || !arrays_ok(in, "fmi2GetBoolean", vr, nvr, value))
        return fmi2Error;
    if (nvr == 0) return fmi2OK;
    say(in, fmi2Error, "fmi2GetBoolean: value reference %u is not a Boolean variable (this FMU has none)",
        (unsigned)vr[0]);
    return fmi2Error;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2GetString", S_GET) || !arrays_ok(in, "fmi2GetString", vr, nvr, value)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    say(in, fmi2Error, "fmi2GetString: value reference %u is not a String variable (this FMU has none)",
        (unsigned)vr[0]);
    return fmi2Error;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2SetReal", S_SET) || !arrays_ok(in, "fmi2SetReal", vr, nvr, value)) return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!valid_vr(in, "fmi2SetReal", vr[i], 0) || !settable(in, "fmi2SetReal", vr[i])) return fmi2Error;
    for (i = 0; i < nvr; ++i) in->v.real[vr[i]] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance* in = (Instance*)c;
    size_t i;
    if (!allowed(c, "fmi2SetInteger", S_SET) || !arrays_ok(in, "fmi2SetInteger", vr, nvr, value)) return fmi2Error;
    for (i = 0; i < nvr; ++i)
        if (!valid_vr(in, "fmi2SetInteger", vr[i], 1) || !settable(in, "fmi2SetInteger", vr[i])) return fmi2Error;
    for (i = 0; i < nvr; ++i) in->v.integer[vr[i] - N_REAL] = value[i];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2SetBoolean", S_SET) || !arrays_ok(in, "fmi2SetBoolean", vr, nvr, value)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    say(in, fmi2Error, "fmi2SetBoolean: value reference %u is not a Boolean variable (this FMU has none)",
        (unsigned)vr[0]);
    return fmi2Error;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2SetString", S_SET) || !arrays_ok(in, "fmi2SetString", vr, nvr, value)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    say(in, fmi2Error, "fmi2SetString: value reference %u is not a String variable (this FMU has none)",
        (unsigned)vr[0]);
    return fmi2Error;
}

/* ------------------------------------------------------------------ FMU state */
static int valid_state(Instance* in, const char* fn, fmi2FMUstate s) {
    if (s && ((State*)s)->magic == STATE_MAGIC) return 1;
    say(in, fmi2Error, "%s: not an FMU state of this FMU (NULL or freed)", fn);
    return 0;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    Instance* in = (Instance*)c;
    State* s;
    if (!allowed(c, "fmi2GetFMUstate", S_ANY)) return fmi2Error;
    if (!FMUstate) {
        say(in, fmi2Error, "fmi2GetFMUstate: FMUstate is NULL");
        return fmi2Error;
    }
    if (*FMUstate) { /* overwrite the state the host passes in */
        if (!valid_state(in, "fmi2GetFMUstate", *FMUstate)) return fmi2Error;
        s = (State*)*FMUstate;
    } else {
        s = (State*)in->cb.allocateMemory(1, sizeof(State));
        if (!s) {
            say(in, fmi2Error, "fmi2GetFMUstate: out of memory");
            return fmi2Error;
        }
        s->magic = STATE_MAGIC;
    }
    s->v = in->v;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2SetFMUstate", S_ANY & ~S_ERROR)) return fmi2Error;
    if (!valid_state(in, "fmi2SetFMUstate", FMUstate)) return fmi2Error;
    in->v = ((State*)FMUstate)->v;
    if (in->state == S_FAILED) in->state = S_STEP; /* redo the step */
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    Instance* in = (Instance*)c;
    if (!allowed(c, "fmi2FreeFMUstate", S_ANY)) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    if (!valid_state(in, "fmi2FreeFMUstate", *FMUstate)) return fmi2Error;
    ((State*)*FMUstate)->magic = 0;
    in->cb.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

#define NOT_PROVIDED(fn, why)                                   \
    if (c) say((Instance*)c, fmi2Error, "%s: %s", fn, why); \
    return fmi2Error

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    (void)FMUstate, (void)size;
    NOT_PROVIDED("fmi2SerializedFMUstateSize", "not provided (canSerializeFMUstate = false)");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    (void)FMUstate, (void)serializedState, (void)size;
    NOT_PROVIDED("fmi2SerializeFMUstate", "not provided (canSerializeFMUstate = false)");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate* FMUstate) {
    (void)serializedState, (void)size, (void)FMUstate;
    NOT_PROVIDED("fmi2DeSerializeFMUstate", "not provided (canSerializeFMUstate = false)");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    NOT_PROVIDED("fmi2GetDirectionalDerivative", "not provided (providesDirectionalDerivative = false)");
}

/* ------------------------------------------------------------------ co-simulation */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    NOT_PROVIDED("fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs = false)");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    NOT_PROVIDED("fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance* in = (Instance*)c;
    double t = currentCommunicationPoint, h = communicationStepSize, s[N_STATE], omega = 0.0, dt;
    char text[400];
    int i, b, n;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!allowed(c, "fmi2DoStep", S_STEP)) return fmi2Error;
    if (!isfinite(t) || !(h > 0.0) || !isfinite(h)) {
        say(in, fmi2Error, "fmi2DoStep: currentCommunicationPoint must be finite and communicationStepSize > 0 "
                           "(got %g, %g)", t, h);
        return fmi2Error;
    }
    if (fabs(t - in->v.time) > 1e-9 * (fabs(t) + h)) {
        say(in, fmi2Error, "fmi2DoStep: currentCommunicationPoint = %.17g s, but the FMU is at %.17g s (restore "
                           "an FMU state to step from another time)", t, in->v.time);
        return fmi2Error;
    }
    if (parameter_problem(&in->v, 1, text, sizeof text) || input_problem(&in->v, text, sizeof text)) {
        say(in, fmi2Discard, "fmi2DoStep at t = %.9g s: %s; the step is refused, the state unchanged", t, text);
        in->state = S_FAILED;
        return fmi2Discard;
    }
    n = in->v.integer[VR_N_SUBSTEPS - N_REAL];
    dt = h / n;
    for (b = 0; b < 2; ++b)
        for (i = 0; i < 2; ++i)
            omega = fmax(omega, sqrt(in->v.real[VR_K_PX + 2 * b + i] / in->v.real[VR_M_P + b]));
    if (dt * omega > RR_STABLE_OMEGA_H) {
        say(in, fmi2Discard, "fmi2DoStep at t = %.9g s: the RK4 sub-step h / n_substeps = %.4g s is beyond the "
            "stability limit %.4g s of the fastest support mode (%.4g rad/s); set n_substeps >= %d",
            t, dt, RR_STABLE_OMEGA_H / omega, omega, (int)ceil(h * omega / RR_STABLE_OMEGA_H));
        in->state = S_FAILED;
        return fmi2Discard;
    }
    for (i = 0; i < N_STATE; ++i) s[i] = in->v.real[VR_X_P + i];
    integrate(&in->v, t, h, n, s);
    for (i = 0; i < N_STATE; ++i) {
        if (isfinite(s[i])) continue;
        say(in, fmi2Discard, "fmi2DoStep at t = %.9g s: %s would be %g; the step is refused, the state unchanged",
            t, VARS[VR_X_P + i].name, s[i]);
        in->state = S_FAILED;
        return fmi2Discard;
    }
    for (i = 0; i < N_STATE; ++i) in->v.real[VR_X_P + i] = s[i];
    in->v.time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    NOT_PROVIDED("fmi2CancelStep", "no asynchronous step to cancel (doStep never returns fmi2Pending)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
    (void)s, (void)value;
    if (!allowed(c, "fmi2GetStatus", S_STEP | S_FAILED)) return fmi2Error;
    return fmi2Discard; /* fmi2DoStepStatus and fmi2PendingStatus exist only for asynchronous steps */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
    if (!allowed(c, "fmi2GetRealStatus", S_STEP | S_FAILED)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime || !value) return fmi2Discard;
    *value = ((Instance*)c)->v.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
    (void)s, (void)value;
    if (!allowed(c, "fmi2GetIntegerStatus", S_STEP | S_FAILED)) return fmi2Error;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
    if (!allowed(c, "fmi2GetBooleanStatus", S_STEP | S_FAILED)) return fmi2Error;
    if (s != fmi2Terminated || !value) return fmi2Discard;
    *value = fmi2False; /* the rotor never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
    (void)s, (void)value;
    if (!allowed(c, "fmi2GetStringStatus", S_STEP | S_FAILED)) return fmi2Error;
    return fmi2Discard;
}

/* ------------------------------------------------------------------ model exchange: not provided */
#define NO_ME(fn) NOT_PROVIDED(fn, "this FMU is co-simulation only (no ModelExchange)")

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
