/* The FMI-version-neutral co-simulation core of the standalone ERSFD damper: the state machine, the value
 * getters and setters with their checks, FMU states and their serialised form, logging, the step.
 * gcs_fmi2.c and gcs_fmi3.c call it and only translate the FMI 2.0 / 3.0 types and signatures; what differs
 * between the two standards in wording or rules is data of a GcsFmiVersion each of them defines.
 *
 * Calls go one way: wrapper -> this core -> gcs_ersfd_damper.h. The only calls back up are the wrapper's
 * allocator and logger, through the function pointers of the GcsHost it passes to gcs_core_init.
 *
 * Statuses are GcsStatus, numbered as fmi2Status and fmi3Status (OK, Warning, Discard, Error, Fatal): a
 * wrapper casts them. A function given a NULL core returns GCS_ERROR and logs nothing.
 */
#ifndef GCS_FMI_CORE_H
#define GCS_FMI_CORE_H

#include <stddef.h>
#include <stdint.h>

#include "gcs_ersfd_damper.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The state machine states, as bits (GCS_S_DISCARDED: FMI 2.0's stepFailed, FMI 3.0's Step Mode after a
 * discarded step; GCS_S_ERROR: exitInitializationMode or setFMUstate refused). */
enum {
    GCS_S_INSTANTIATED = 1,
    GCS_S_INIT = 2,
    GCS_S_STEP = 4,
    GCS_S_DISCARDED = 8,
    GCS_S_TERMINATED = 16,
    GCS_S_ERROR = 32
};
#define GCS_S_ANY (GCS_S_INSTANTIATED | GCS_S_INIT | GCS_S_STEP | GCS_S_DISCARDED | GCS_S_TERMINATED | GCS_S_ERROR)

/* What differs between FMI 2.0 and 3.0 beyond types: names in messages and a few rules. */
typedef struct {
    const char* standard;          /* "FMI 2.0" */
    const char* state_names[6];    /* by state bit: instantiated .. terminated, error */
    const char* n_vr;              /* the name of the arrays' length argument ("nvr") */
    int checks_n_values;           /* getters and setters take nValues, which must equal it */
    int time_is_variable;          /* time has a value reference (FMI 3.0), else it is none (FMI 2.0) */
    unsigned bool_saturated_vr;    /* the value reference of saturated in the Boolean calls */
    const char* exit_init;         /* "fmi2ExitInitializationMode" */
    const char* size_fn;           /* "fmi2SerializedFMUstateSize" */
    const char* state_arg;         /* "FMUstate" */
    const char* restore_in_error;  /* why setFMUstate refuses a state taken in the error state */
    unsigned state_magic;          /* marks the FMU states of this binary */
} GcsFmiVersion;

/* The instance; a wrapper's instance struct starts with it (its pointer is the FMI instance). */
typedef struct {
    GcsDamper* d;
    const GcsFmiVersion* ver;
    GcsHost host; /* the wrapper's allocator and logger (the logger sees only the categories turned on) */
    int state;
    int initialized; /* exitInitializationMode succeeded since the last reset */
    int log_on[5];   /* logStatusWarning, Discard, Error, Fatal, logAll */
} GcsCore;

/* Instantiate: the damper with its start values, logging as loggingOn says (errors always); 0 when out of
 * memory (logged). gcs_core_free frees the damper, not c. */
int gcs_core_init(GcsCore* c, const GcsFmiVersion* ver, const GcsHost* host, const char* instance_name,
                  const char* resource_dir, int logging_on);
void gcs_core_free(GcsCore* c);

/* Log "<instance> <fn>: <what>" as an error. */
void gcs_core_fail(GcsCore* c, const char* fn, const char* what);
/* fn is refused in every state with why (logged if c is not NULL): GCS_ERROR. */
GcsStatus gcs_core_refuse(GcsCore* c, const char* fn, const char* why);
/* NULL check and state check: 0 (and a logged error) when fn may not be called now (mask: GCS_S_ bits). */
int gcs_core_allowed(GcsCore* c, const char* fn, int mask);

GcsStatus gcs_core_set_debug_logging(GcsCore* c, const char* fn, int logging_on, size_t n, const char* const* cats);
/* The start time (and the check of the stop time), in state instantiated. */
GcsStatus gcs_core_setup(GcsCore* c, const char* fn, double start, int stop_defined, double stop);
GcsStatus gcs_core_enter_init(GcsCore* c, const char* fn);
GcsStatus gcs_core_exit_init(GcsCore* c, const char* fn);
GcsStatus gcs_core_terminate(GcsCore* c, const char* fn);
GcsStatus gcs_core_reset(GcsCore* c, const char* fn);
/* doStep(t, h): GCS_OK, GCS_DISCARD (time stays at t, the instance waits for a restored state) or GCS_ERROR. */
GcsStatus gcs_core_do_step(GcsCore* c, const char* fn, double t, double h);
/* The time of the last successful step (the independent variable). */
double gcs_core_time(const GcsCore* c);

/* Getters and setters of one type. A typed one checks and copies; gcs_core_get_check / gcs_core_set_check
 * only check (Boolean arrays, whose element type differs between the standards, are copied by the wrapper
 * with gcs_core_boolean / gcs_core_set_boolean). A getter's GCS_WARNING: the outputs could not follow the
 * inputs (logged); the values are still copied. nValues: the FMI 3.0 argument (FMI 2.0: nvr). */
GcsStatus gcs_core_get_check(GcsCore* c, const char* fn, GcsType t, const uint32_t* vr, size_t nvr,
                             const void* values, size_t n_values);
GcsStatus gcs_core_set_check(GcsCore* c, const char* fn, GcsType t, const uint32_t* vr, size_t nvr,
                             const void* values, size_t n_values);
int gcs_core_boolean(GcsCore* c, uint32_t vr);
void gcs_core_set_boolean(GcsCore* c, uint32_t vr, int value);
GcsStatus gcs_core_get_real(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, double* values,
                            size_t n_values);
GcsStatus gcs_core_get_integer(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, int32_t* values,
                               size_t n_values);
GcsStatus gcs_core_get_string(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, const char** values,
                              size_t n_values);
GcsStatus gcs_core_set_real(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, const double* values,
                            size_t n_values);
GcsStatus gcs_core_set_integer(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr, const int32_t* values,
                               size_t n_values);
GcsStatus gcs_core_set_string(GcsCore* c, const char* fn, const uint32_t* vr, size_t nvr,
                              const char* const* values, size_t n_values);

/* FMU states (opaque pointers; *state NULL: a new one, else overwritten). */
GcsStatus gcs_core_get_state(GcsCore* c, const char* fn, void** state);
GcsStatus gcs_core_set_state(GcsCore* c, const char* fn, void* state);
GcsStatus gcs_core_free_state(GcsCore* c, const char* fn, void** state);
GcsStatus gcs_core_state_size(GcsCore* c, const char* fn, void* state, size_t* size);
GcsStatus gcs_core_serialize(GcsCore* c, const char* fn, void* state, unsigned char* buffer, size_t size);
GcsStatus gcs_core_deserialize(GcsCore* c, const char* fn, const unsigned char* buffer, size_t size, void** state);

#ifdef __cplusplus
}
#endif

#endif
