/* A small FMI 3.0 co-simulation FMU for the master's tests: a variable of every scalar FMI 3.0 type the
 * master exchanges, one continuous and one discrete state, FMU state (get/set/serialize), and an end of
 * the simulation it asks for itself. Written for gearcosim's tests (tests/orchestrator/test_fmi3_units.py
 * lists the variables and value references, modelDescription.xml in the same test).
 *
 * Per doStep(t, h): x += h * (-k x + u) (forward Euler, one step per communication step), steps += 1.
 * Outputs (read at any time, from the inputs as last set):
 *   y32 = 2 f32, y8 = gain * i8, yu8 = u8 + 1, y16 = -i16, yu16 = u16 + 1, y32i = i32 + steps,
 *   yu32 = u32 + 1, y64 = 2 i64, yu64 = u64 + 1, yb = !b, ys = label ":" s, ye = e.
 * At the step whose end passes t_end: end_mode 1 ends the simulation at t_end (the step integrated to
 * t_end, terminateSimulation = true, lastSuccessfulTime = t_end); 0 returns fmi3Discard (a refused step);
 * 2 returns early at t_end without asking to end (earlyReturn = true: not allowed when the importer
 * instantiated it with earlyReturnAllowed = false). k < 0 is refused at exitInitializationMode, with a
 * message in the log. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define TEXT 64

typedef struct {
    double time, k, t_end, u, x;
    float f32;
    int32_t end_mode, i32, steps;
    int8_t gain, i8;
    uint8_t u8;
    int16_t i16;
    uint16_t u16;
    uint32_t u32;
    int64_t i64, e;
    uint64_t u64, seed;
    bool b;
    char label[TEXT], s[TEXT];
} Model;

typedef struct {
    Model m;
    char ys[2 * TEXT + 2];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Inst;

static void say(Inst* in, fmi3Status status, const char* text) {
    if (in->log) in->log(in->env, status, status >= fmi3Error ? "logStatusError" : "logEvents", text);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    Inst* in;
    (void)name, (void)resources, (void)visible, (void)loggingOn, (void)earlyReturnAllowed, (void)required;
    (void)nRequired, (void)update;
    if (!token || strcmp(token, "{gcs-types3-0001}") != 0) return NULL;
    in = (Inst*)calloc(1, sizeof(Inst));
    if (!in) return NULL;
    in->env = env;
    in->log = log;
    if (eventModeUsed) {
        say(in, fmi3Error, "event mode is not supported");
        free(in);
        return NULL;
    }
    in->m.k = 1.0;
    in->m.t_end = 1e300;
    in->m.end_mode = 1;
    in->m.gain = 2;
    in->m.x = 1.0;
    in->m.e = 1;
    strcpy(in->m.label, "u");
    return in;
}

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDefined, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stopDefined, fmi3Float64 stop) {
    (void)tolDefined, (void)tol, (void)stopDefined, (void)stop;
    ((Inst*)c)->m.time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Inst* in = (Inst*)c;
    char text[120];
    if (in->m.k < 0) {
        snprintf(text, sizeof text, "k = %g: the decay rate must be >= 0", in->m.k);
        say(in, fmi3Error, text);
        return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminate, fmi3Boolean* earlyReturn,
                      fmi3Float64* lastSuccessfulTime) {
    Inst* in = (Inst*)c;
    Model* m = &in->m;
    (void)noSetPrior;
    *eventHandlingNeeded = fmi3False;
    *terminate = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = t;
    if (t + h > m->t_end * (1 + 1e-12)) {
        if (m->end_mode == 0) {
            say(in, fmi3Warning, "t_end reached: step refused");
            return fmi3Discard;
        }
        h = m->t_end - t;
        m->x += h * (-m->k * m->x + m->u);
        m->time = m->t_end;
        m->steps += 1;
        *lastSuccessfulTime = m->t_end;
        if (m->end_mode == 2) {
            *earlyReturn = fmi3True;
        } else {
            say(in, fmi3OK, "t_end reached: the simulation ends");
            *terminate = fmi3True;
        }
        return fmi3OK;
    }
    m->x += h * (-m->k * m->x + m->u);
    m->time = t + h;
    m->steps += 1;
    *lastSuccessfulTime = m->time;
    return fmi3OK;
}

/* ------------------------------------------------------------------ getters and setters */
static fmi3Status unknown(Inst* in, const char* fn, fmi3ValueReference vr) {
    char text[120];
    snprintf(text, sizeof text, "%s: no variable of this type has value reference %u", fn, (unsigned)vr);
    say(in, fmi3Error, text);
    return fmi3Error;
}

#define GETTER(T, NAME, CASES)                                                                        \
    fmi3Status fmi3Get##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n, T v[], size_t nv) { \
        Inst* in = (Inst*)c;                                                                          \
        Model* m = &in->m;                                                                            \
        size_t i;                                                                                     \
        (void)nv, (void)m;                                                                            \
        for (i = 0; i < n; i++) {                                                                     \
            switch (vr[i]) {                                                                          \
                CASES                                                                                 \
                default: return unknown(in, "fmi3Get" #NAME, vr[i]);                                  \
            }                                                                                         \
        }                                                                                             \
        return fmi3OK;                                                                                \
    }

#define SETTER(T, NAME, CASES)                                                                              \
    fmi3Status fmi3Set##NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const T v[], size_t nv) { \
        Inst* in = (Inst*)c;                                                                                \
        Model* m = &in->m;                                                                                  \
        size_t i;                                                                                           \
        (void)nv, (void)m;                                                                                  \
        for (i = 0; i < n; i++) {                                                                           \
            switch (vr[i]) {                                                                                \
                CASES                                                                                       \
                default: return unknown(in, "fmi3Set" #NAME, vr[i]);                                        \
            }                                                                                               \
        }                                                                                                   \
        return fmi3OK;                                                                                      \
    }

GETTER(fmi3Float64, Float64, case 0: v[i] = m->time; break; case 1: v[i] = m->k; break;
       case 2: v[i] = m->t_end; break; case 10: v[i] = m->u; break; case 30: v[i] = m->x; break;)
SETTER(fmi3Float64, Float64, case 1: m->k = v[i]; break; case 2: m->t_end = v[i]; break;
       case 10: m->u = v[i]; break; case 30: m->x = v[i]; break;)
GETTER(fmi3Float32, Float32, case 11: v[i] = m->f32; break; case 31: v[i] = 2 * m->f32; break;)
SETTER(fmi3Float32, Float32, case 11: m->f32 = v[i]; break;)
GETTER(fmi3Int8, Int8, case 4: v[i] = m->gain; break; case 12: v[i] = m->i8; break;
       case 32: v[i] = (int8_t)(m->gain * m->i8); break;)
SETTER(fmi3Int8, Int8, case 4: m->gain = v[i]; break; case 12: m->i8 = v[i]; break;)
GETTER(fmi3UInt8, UInt8, case 13: v[i] = m->u8; break; case 33: v[i] = (uint8_t)(m->u8 + 1); break;)
SETTER(fmi3UInt8, UInt8, case 13: m->u8 = v[i]; break;)
GETTER(fmi3Int16, Int16, case 14: v[i] = m->i16; break; case 34: v[i] = (int16_t)(-m->i16); break;)
SETTER(fmi3Int16, Int16, case 14: m->i16 = v[i]; break;)
GETTER(fmi3UInt16, UInt16, case 15: v[i] = m->u16; break; case 35: v[i] = (uint16_t)(m->u16 + 1); break;)
SETTER(fmi3UInt16, UInt16, case 15: m->u16 = v[i]; break;)
GETTER(fmi3Int32, Int32, case 3: v[i] = m->end_mode; break; case 16: v[i] = m->i32; break;
       case 36: v[i] = m->i32 + m->steps; break; case 43: v[i] = m->steps; break;)
SETTER(fmi3Int32, Int32, case 3: m->end_mode = v[i]; break; case 16: m->i32 = v[i]; break;)
GETTER(fmi3UInt32, UInt32, case 17: v[i] = m->u32; break; case 37: v[i] = m->u32 + 1; break;)
SETTER(fmi3UInt32, UInt32, case 17: m->u32 = v[i]; break;)
GETTER(fmi3Int64, Int64, case 18: v[i] = m->i64; break; case 38: v[i] = 2 * m->i64; break;
       case 22: v[i] = m->e; break; case 42: v[i] = m->e; break;)
SETTER(fmi3Int64, Int64, case 18: m->i64 = v[i]; break; case 22: m->e = v[i]; break;)
GETTER(fmi3UInt64, UInt64, case 6: v[i] = m->seed; break; case 19: v[i] = m->u64; break;
       case 39: v[i] = m->u64 + 1; break;)
SETTER(fmi3UInt64, UInt64, case 6: m->seed = v[i]; break; case 19: m->u64 = v[i]; break;)
GETTER(fmi3Boolean, Boolean, case 20: v[i] = m->b; break; case 40: v[i] = !m->b; break;)
SETTER(fmi3Boolean, Boolean, case 20: m->b = v[i]; break;)
GETTER(fmi3String, String, case 5: v[i] = m->label; break; case 21: v[i] = m->s; break;
       case 41: snprintf(in->ys, sizeof in->ys, "%s:%s", m->label, m->s); v[i] = in->ys; break;)
SETTER(fmi3String, String, case 5: snprintf(m->label, TEXT, "%s", v[i] ? v[i] : ""); break;
       case 21: snprintf(m->s, TEXT, "%s", v[i] ? v[i] : ""); break;)

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* state) {
    Model* copy = *state ? (Model*)*state : (Model*)malloc(sizeof(Model));
    if (!copy) return fmi3Error;
    *copy = ((Inst*)c)->m;
    *state = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
    if (!state) return fmi3Error;
    ((Inst*)c)->m = *(Model*)state;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* state) {
    (void)c;
    free(*state);
    *state = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t* size) {
    (void)c, (void)state;
    *size = sizeof(Model);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte out[], size_t size) {
    (void)c;
    if (size != sizeof(Model)) return fmi3Error;
    memcpy(out, state, sizeof(Model));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte data[], size_t size, fmi3FMUState* state) {
    char text[120];
    Model* copy;
    if (size != sizeof(Model)) {
        snprintf(text, sizeof text, "a serialized state of %zu bytes; this FMU's have %zu", size, sizeof(Model));
        say((Inst*)c, fmi3Error, text);
        return fmi3Error;
    }
    copy = (Model*)malloc(sizeof(Model));
    if (!copy) return fmi3Error;
    memcpy(copy, data, sizeof(Model));
    *state = copy;
    return fmi3OK;
}

const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String categories[]) {
    (void)c, (void)on, (void)n, (void)categories;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
    (void)c;
    return fmi3Error;
}
