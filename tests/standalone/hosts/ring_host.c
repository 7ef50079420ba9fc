/* An FMI 2.0 co-simulation host in C that runs the standalone damper FMU's elastic ring, for
 * tests/standalone/test_elastic_ring.py: no Python in the process.
 *
 * usage: ring_host UNZIPPED_FMU_DIR STEPS H
 * Loads binaries/linux64/ErsfdDamperStandalone.so, sets ring = "elastic", backend = "full", film = "2pi"
 * (value references 33, 19, 20), starts the journal on the circle eps 0.5 c1 (c1 = 0.2 mm) at 5000 rpm,
 * takes STEPS steps of H seconds with the inputs at each step's start, and prints after each step
 * "out <t> <Fx> <Fy> <ring_in_0> <ring_out_0>" (%.17g), then "freed". Exit codes: 3 = the library does not
 * load, 4 = a missing symbol, 5 = instantiation failed, 6 = an FMI call failed.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    printf("log [%d] %s %s: %s\n", (int)status, name, category ? category : "", message);
}

#define LOAD(var, type, name)                                        \
    type var = (type)dlsym(lib, name);                               \
    if (!var) { fprintf(stderr, "missing symbol %s\n", name); return 4; }

static void circle(double t, double* u) {
    const double a = 0.5 * 2e-4, w = 5000.0 * 2.0 * 3.14159265358979323846 / 60.0;
    u[0] = a * cos(w * t);
    u[1] = a * sin(w * t);
    u[2] = -a * w * sin(w * t);
    u[3] = a * w * cos(w * t);
}

int main(int argc, char** argv) {
    if (argc != 4) { fprintf(stderr, "usage: see ring_host.c\n"); return 2; }
    char path[4096], uri[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/ErsfdDamperStandalone.so", argv[1]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    const int steps = atoi(argv[2]);
    const double h = atof(argv[3]);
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
    fmi2Component c = instantiate("ring_host", fmi2CoSimulation, "", uri, &cb, fmi2False, fmi2True);
    if (!c) return 5;
    const fmi2ValueReference in[4] = {0, 1, 2, 3}, out[4] = {24, 25, 39, 47}, strs[3] = {33, 19, 20};
    const fmi2String values[3] = {"elastic", "full", "2pi"};
    fmi2Real u[4], y[4];
    if (setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning) return 6;
    if (enter(c) > fmi2Warning) return 6;
    if (set_string(c, strs, 3, values) > fmi2Warning) return 6;
    circle(0.0, u);
    if (set_real(c, in, 4, u) > fmi2Warning) return 6;
    if (exit_(c) > fmi2Warning) return 6;
    for (int k = 0; k < steps; ++k) {
        const double t = k * h;
        circle(t, u);
        if (set_real(c, in, 4, u) > fmi2Warning) return 6;
        if (do_step(c, t, h, fmi2True) > fmi2Warning) return 6;
        if (get_real(c, out, 4, y) > fmi2Warning) return 6;
        printf("out %.17g %.17g %.17g %.17g %.17g\n", t + h, y[0], y[1], y[2], y[3]);
    }
    fflush(stdout);
    if (terminate(c) > fmi2Warning) return 6;
    free_instance(c);
    printf("freed\n");
    return 0;
}
