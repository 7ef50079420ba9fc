/* A minimal FMI 2.0 co-simulation host in C, for test_c_host.py and docs/fmu_hosts.md.
 *
 * usage: c_host UNZIPPED_FMU_DIR MODEL_IDENTIFIER VR_IN0..VR_IN3 VR_OUT0 VR_OUT1 X Y VX VY VR_STR STR
 * Loads binaries/linux64/<id>.so, sets the String parameter VR_STR to STR in initialization mode,
 * sets the four inputs, does one step of 1e-4 s and prints the two
 * outputs ("out <v0> <v1>", %.17g), sets the first output (a refused call: "refused <status> unchanged"
 * when the outputs read back the same), then "freed" after fmi2Terminate and fmi2FreeInstance. Exit codes:
 * 3 = the library does not load (dlerror on stderr), 4 = a missing symbol, 5 = instantiation failed,
 * 6 = an FMI call failed. It ends with a normal exit (library destructors run: pythonfmu finalizes
 * the embedded interpreter). With C_HOST_FAST_EXIT set it ends with _exit(0) instead, skipping them
 * (the work-around before the FMUs guarded pythonfmu 0.7's teardown; see docs/fmu_hosts.md).
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    /* FMI 2.0: the message is a printf format with its arguments */
    char text[4096];
    va_list args;
    (void)env;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    printf("log [%d] %s %s: %s\n", (int)status, name, category ? category : "", text);
}

#define LOAD(var, type, name)                                        \
    type var = (type)dlsym(lib, name);                               \
    if (!var) { fprintf(stderr, "missing symbol %s\n", name); return 4; }

int main(int argc, char** argv) {
    if (argc != 15) { fprintf(stderr, "usage: see c_host.c\n"); return 2; }
    const char* dir = argv[1];
    const char* id = argv[2];
    char path[4096], uri[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    void* lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen failed: %s\n", dlerror()); return 3; }
    LOAD(instantiate, fmi2InstantiateTYPE*, "fmi2Instantiate");
    LOAD(setup, fmi2SetupExperimentTYPE*, "fmi2SetupExperiment");
    LOAD(enter, fmi2EnterInitializationModeTYPE*, "fmi2EnterInitializationMode");
    LOAD(exit_, fmi2ExitInitializationModeTYPE*, "fmi2ExitInitializationMode");
    LOAD(set_real, fmi2SetRealTYPE*, "fmi2SetReal");
    LOAD(set_string, fmi2SetStringTYPE*, "fmi2SetString");
    LOAD(get_real, fmi2GetRealTYPE*, "fmi2GetReal");
    LOAD(do_step, fmi2DoStepTYPE*, "fmi2DoStep");
    LOAD(terminate, fmi2TerminateTYPE*, "fmi2Terminate");
    LOAD(free_instance, fmi2FreeInstanceTYPE*, "fmi2FreeInstance");

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("c_host", fmi2CoSimulation, "", uri, &cb, fmi2False, fmi2True);
    if (!c) return 5;
    fmi2ValueReference in[4], out[2];
    fmi2Real u[4], y[2];
    for (int i = 0; i < 4; ++i) in[i] = (fmi2ValueReference)atoi(argv[3 + i]);
    for (int i = 0; i < 2; ++i) out[i] = (fmi2ValueReference)atoi(argv[7 + i]);
    for (int i = 0; i < 4; ++i) u[i] = atof(argv[9 + i]);
    if (setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning) return 6;
    fmi2ValueReference str_vr = (fmi2ValueReference)atoi(argv[13]);
    fmi2String str_value = argv[14];
    if (enter(c) > fmi2Warning) return 6;
    if (set_string(c, &str_vr, 1, &str_value) > fmi2Warning) return 6;
    if (exit_(c) > fmi2Warning) return 6;
    if (set_real(c, in, 4, u) > fmi2Warning) return 6;
    if (do_step(c, 0.0, 1e-4, fmi2True) > fmi2Warning) return 6;
    if (get_real(c, out, 2, y) > fmi2Warning) return 6;
    printf("out %.17g %.17g\n", y[0], y[1]);
    fflush(stdout);
    /* a refused call: setting an output is fmi2Error, changes nothing, and the instance goes on */
    fmi2Real bogus = 123.0, again[2];
    fmi2Status refused = set_real(c, out, 1, &bogus);
    if (get_real(c, out, 2, again) > fmi2Warning) return 6;
    printf("refused %d %s\n", (int)refused, again[0] == y[0] && again[1] == y[1] ? "unchanged" : "changed");
    fflush(stdout);
    if (terminate(c) > fmi2Warning) return 6;
    free_instance(c);
    printf("freed\n");
    fflush(stdout);
    if (getenv("C_HOST_FAST_EXIT")) _exit(0);
    return 0;
}
