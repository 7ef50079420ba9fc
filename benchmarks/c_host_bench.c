/* A timing host in C for benchmarks/bench_standalone.py: one fmi2SetReal (4 inputs) + fmi2DoStep +
 * fmi2GetReal (9 outputs) per step, for several FMI 2.0 FMUs loaded in this one process, in blocks that
 * alternate between the FMUs (interleaved repeats).
 *
 * usage: c_host_bench N_STEPS N_REPEATS SPEC [SPEC ...]
 *   SPEC = UNZIPPED_DIR,MODEL_ID,VR_X,VR_Y,VR_VX,VR_VY,VR_OUT0,...,VR_OUT8
 * prints, per repeat and FMU, "block <fmu index> <ns per step>", and at the end "last <fmu index> <Fx> <Fy>"
 * (%.17g). The journal follows the same orbit in every FMU. Ends with _exit(0): a pythonfmu FMU in the
 * process (libpython preloaded) may abort in its library destructors at a normal exit (docs/fmus.md).
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fmi2Functions.h"

#define MAX_FMUS 4

typedef struct {
    fmi2Component c;
    fmi2SetRealTYPE* set_real;
    fmi2GetRealTYPE* get_real;
    fmi2DoStepTYPE* do_step;
    fmi2ValueReference vin[4], vout[9];
    double t;
    long k;
    fmi2Real y[9];
} Fmu;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    if (status >= fmi2Warning) fprintf(stderr, "log [%d] %s %s: %s\n", (int)status, name, category, message);
}

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static int load(const char* spec, Fmu* f, fmi2CallbackFunctions* cb) {
    char buf[8192], path[4096], uri[4096];
    char* tok[16];
    int n = 0, i;
    fmi2InstantiateTYPE* instantiate;
    fmi2SetupExperimentTYPE* setup;
    fmi2EnterInitializationModeTYPE* enter;
    fmi2ExitInitializationModeTYPE* exit_init;
    void* lib;
    snprintf(buf, sizeof buf, "%s", spec);
    for (char* s = strtok(buf, ","); s && n < 16; s = strtok(NULL, ",")) tok[n++] = s;
    if (n != 15) {
        fprintf(stderr, "a SPEC has 15 comma-separated fields, got %d\n", n);
        return 0;
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", tok[0], tok[1]);
    snprintf(uri, sizeof uri, "file://%s/resources", tok[0]);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen failed: %s\n", dlerror());
        return 0;
    }
    instantiate = (fmi2InstantiateTYPE*)dlsym(lib, "fmi2Instantiate");
    setup = (fmi2SetupExperimentTYPE*)dlsym(lib, "fmi2SetupExperiment");
    enter = (fmi2EnterInitializationModeTYPE*)dlsym(lib, "fmi2EnterInitializationMode");
    exit_init = (fmi2ExitInitializationModeTYPE*)dlsym(lib, "fmi2ExitInitializationMode");
    f->set_real = (fmi2SetRealTYPE*)dlsym(lib, "fmi2SetReal");
    f->get_real = (fmi2GetRealTYPE*)dlsym(lib, "fmi2GetReal");
    f->do_step = (fmi2DoStepTYPE*)dlsym(lib, "fmi2DoStep");
    if (!instantiate || !setup || !enter || !exit_init || !f->set_real || !f->get_real || !f->do_step) {
        fprintf(stderr, "missing FMI symbols in %s\n", path);
        return 0;
    }
    f->c = instantiate(tok[1], fmi2CoSimulation, "", uri, cb, fmi2False, fmi2False);
    if (!f->c || setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning || enter(f->c) > fmi2Warning ||
        exit_init(f->c) > fmi2Warning) {
        fprintf(stderr, "initialisation of %s failed\n", tok[1]);
        return 0;
    }
    for (i = 0; i < 4; ++i) f->vin[i] = (fmi2ValueReference)atoi(tok[2 + i]);
    for (i = 0; i < 9; ++i) f->vout[i] = (fmi2ValueReference)atoi(tok[6 + i]);
    f->t = 0.0;
    f->k = 0;
    return 1;
}

/* n steps of set + doStep + get; ns per step. */
static double block(Fmu* f, long n) {
    const double t0 = now_ns();
    long i;
    for (i = 0; i < n; ++i) {
        const double a = 0.37 * (double)f->k;
        fmi2Real u[4];
        u[0] = 8e-5 * cos(a);
        u[1] = 8e-5 * sin(a);
        u[2] = -0.03 * sin(a);
        u[3] = 0.03 * cos(a);
        if (f->set_real(f->c, f->vin, 4, u) > fmi2Warning || f->do_step(f->c, f->t, 1e-4, fmi2True) > fmi2Warning ||
            f->get_real(f->c, f->vout, 9, f->y) > fmi2Warning) {
            fprintf(stderr, "an FMI call failed at step %ld\n", f->k);
            _exit(6);
        }
        f->t += 1e-4;
        f->k += 1;
    }
    return (now_ns() - t0) / (double)n;
}

int main(int argc, char** argv) {
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    Fmu fmus[MAX_FMUS];
    long n_steps, n_rep, r;
    int n_fmu = argc - 3, i;
    if (argc < 4 || n_fmu > MAX_FMUS) {
        fprintf(stderr, "usage: see c_host_bench.c\n");
        return 2;
    }
    n_steps = atol(argv[1]);
    n_rep = atol(argv[2]);
    for (i = 0; i < n_fmu; ++i)
        if (!load(argv[3 + i], &fmus[i], &cb)) return 3;
    for (i = 0; i < n_fmu; ++i) block(&fmus[i], n_steps / 10 + 1); /* warm up */
    for (r = 0; r < n_rep; ++r)
        for (i = 0; i < n_fmu; ++i) printf("block %d %.3f\n", i, block(&fmus[i], n_steps));
    for (i = 0; i < n_fmu; ++i) printf("last %d %.17g %.17g\n", i, fmus[i].y[0], fmus[i].y[1]);
    fflush(stdout);
    _exit(0);
}
