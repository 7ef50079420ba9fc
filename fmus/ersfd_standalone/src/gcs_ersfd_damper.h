/* The standalone ERSFD damper instance, independent of the FMI version (gcs_fmi2.c and gcs_fmi3.c wrap it).
 *
 * Same variables, value references, units and semantics as the Python ErsfdDamper.fmu with
 * backend = "surrogate" (docs/fmus.md, docs/standalone_fmu.md): inputs x, y (m), vx, vy (m/s); outputs
 * Fx, Fy (N), eps (1), beta (rad), h_min (m), p_max_inner, p_max_outer (Pa), Fx_outer, Fy_outer (N), and
 * the Boolean saturated; the ERSFDParams geometry, model, backend, film, journal_force, contact, n_theta,
 * n_z as fixed parameters. The surrogates are read from the FMU's resources folder (index file
 * surrogates.txt, one .gcsur file each) at initialisation.
 *
 * Memory comes from the host's allocator (GcsHost); nothing is allocated after initialisation except
 * FMU states, nothing is global, and gcs_damper_step neither allocates nor does I/O.
 */
#ifndef GCS_ERSFD_DAMPER_H
#define GCS_ERSFD_DAMPER_H

#include <stddef.h>
#include <stdint.h>

#include "gcs_ersfd_surrogate.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { GCS_OK = 0, GCS_WARNING = 1, GCS_DISCARD = 2, GCS_ERROR = 3, GCS_FATAL = 4 } GcsStatus;

/* What the FMI wrapper provides: a zeroing allocator, its free, and the host's logger. */
typedef struct {
    void* env;
    void* (*alloc)(void* env, size_t nobj, size_t size);
    void (*release)(void* env, void* p);
    void (*log)(void* env, const char* instance, GcsStatus status, const char* category, const char* message);
} GcsHost;

/* Value references: those of ErsfdDamper.fmu (pythonfmu numbers them in registration order), then the
 * saturation flag and (FMI 3.0 only) the independent variable time. */
enum {
    GCS_VR_X = 0, GCS_VR_Y, GCS_VR_VX, GCS_VR_VY,
    GCS_VR_L = 4, GCS_VR_MU, GCS_VR_H_BOSS, GCS_VR_C1, GCS_VR_C2, GCS_VR_BOSS_WIDTH, GCS_VR_RJ, GCS_VR_T,
    GCS_VR_E, GCS_VR_THETA0, GCS_VR_EPS_LIMIT,
    GCS_VR_N_BOSS = 15, GCS_VR_N_THETA, GCS_VR_N_Z,
    GCS_VR_MODEL = 18, GCS_VR_BACKEND, GCS_VR_FILM, GCS_VR_JOURNAL_FORCE, GCS_VR_CONTACT, GCS_VR_FEED_HOLES,
    GCS_VR_FX = 24, GCS_VR_FY, GCS_VR_EPS, GCS_VR_BETA, GCS_VR_H_MIN, GCS_VR_P_MAX_INNER, GCS_VR_P_MAX_OUTER,
    GCS_VR_FX_OUTER, GCS_VR_FY_OUTER,
    GCS_VR_SATURATED = 33,
    GCS_VR_TIME = 34,
    GCS_N_VR = 35
};

#define GCS_N_REAL_PARAMS 11
#define GCS_N_INT_PARAMS 3
#define GCS_N_STRING_PARAMS 6
#define GCS_N_OUTPUTS 9
#define GCS_STRING_MAX 64 /* longest string parameter value + 1 */

typedef enum { GCS_T_NONE = 0, GCS_T_REAL, GCS_T_INTEGER, GCS_T_BOOLEAN, GCS_T_STRING } GcsType;
typedef enum { GCS_C_INPUT = 0, GCS_C_PARAMETER, GCS_C_OUTPUT, GCS_C_INDEPENDENT } GcsCausality;

/* Type, causality and name of a value reference; GCS_T_NONE for an unknown one. */
GcsType gcs_var_type(unsigned vr);
GcsCausality gcs_var_causality(unsigned vr);
const char* gcs_var_name(unsigned vr);

/* The values of one instance: what an FMU state holds. */
typedef struct {
    double real[GCS_N_VR];    /* by value reference (Real variables and time) */
    int32_t integer[GCS_N_INT_PARAMS];
    char string[GCS_N_STRING_PARAMS][GCS_STRING_MAX];
    int32_t saturated;
} GcsValues;

typedef struct GcsDamper GcsDamper;

/* A new instance with the start values; NULL when out of memory (logged). */
GcsDamper* gcs_damper_new(const GcsHost* host, const char* instance_name, const char* resource_dir);
void gcs_damper_free(GcsDamper* d);
/* Back to the start values; the loaded surrogate is dropped. */
void gcs_damper_reset(GcsDamper* d);

GcsValues* gcs_damper_values(GcsDamper* d);
/* Set a String parameter; 0 if the value is too long (nothing changed, logged). */
int gcs_damper_set_string(GcsDamper* d, unsigned vr, const char* value);

/* exitInitializationMode: check the parameters, load the matching surrogate, evaluate at the start
 * inputs. GCS_OK, or GCS_ERROR with the reason logged. */
GcsStatus gcs_damper_initialize(GcsDamper* d);
/* doStep to t_end: evaluate at the current inputs. GCS_OK, or GCS_DISCARD with the reason logged (the
 * outputs keep their last values). */
GcsStatus gcs_damper_step(GcsDamper* d, double t_end);

/* FMU state: a copy of the values. gcs_damper_restore reloads the surrogate when the restored
 * parameters differ from the loaded ones (only if the instance is initialised). */
void gcs_damper_save(const GcsDamper* d, GcsValues* state);
GcsStatus gcs_damper_restore(GcsDamper* d, const GcsValues* state, int initialized);

/* Serialised FMU state: a fixed size; gcs_state_deserialize returns NULL or the problem. */
size_t gcs_state_serialized_size(void);
void gcs_state_serialize(const GcsValues* state, const char* token, unsigned char* buffer);
const char* gcs_state_deserialize(const unsigned char* buffer, size_t size, const char* token, GcsValues* state);

/* Log through the host: "<message>" with the status and category named after it. */
void gcs_damper_log(GcsDamper* d, GcsStatus status, const char* message);
const char* gcs_damper_instance_name(const GcsDamper* d);

#ifdef __cplusplus
}
#endif

#endif
