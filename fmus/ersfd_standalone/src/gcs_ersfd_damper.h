/* The standalone ERSFD damper instance, independent of the FMI version (gcs_fmi2.c and gcs_fmi3.c wrap it).
 *
 * Same variables, value references, units and semantics as the Python ErsfdDamper.fmu with
 * backend = "surrogate" (docs/fmus.md, docs/standalone_fmu.md): inputs x, y (m), vx, vy (m/s); outputs
 * Fx, Fy (N), eps (1), beta (rad), h_min (m), p_max_inner, p_max_outer (Pa), Fx_outer, Fy_outer (N), the
 * ring's deflections at the bosses ring_in_k, ring_out_k (m) and the Boolean saturated; the ERSFDParams
 * geometry, model, backend, film, journal_force, contact, n_theta, n_z and the elastic ring's ring,
 * k_contact, interference, n_per, ring_inertia, ring_inputs_at_step_end, ring_max_step as fixed parameters.
 * The surrogates (kinematic ring: index surrogates.txt, one .gcsur file each) or the packed elastic rings
 * (rings.txt, one .gcsring file each) are read from the FMU's resources folder at initialisation.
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

/* Value references: those of ErsfdDamper.fmu (pythonfmu numbers them in registration order: inputs,
 * geometry, grid, options, the film's outputs, the elastic ring's parameters and outputs; its 56, the
 * String surrogate_file, is not a variable here: the standalone FMU has its surrogates packed), then the
 * saturation flag and (FMI 3.0 only) the independent variable time. FMI 3.0 value references are unique
 * across all variables, so saturated and time follow the Python FMU's last one (57, 58); FMI 2.0's are
 * unique per type only, and saturated keeps its Boolean value reference 33 there (GCS_FMI2_VR_SATURATED;
 * 33 is the String ring as well). Internally every variable is numbered as in FMI 3.0. */
enum {
    GCS_VR_X = 0, GCS_VR_Y, GCS_VR_VX, GCS_VR_VY,
    GCS_VR_L = 4, GCS_VR_MU, GCS_VR_H_BOSS, GCS_VR_C1, GCS_VR_C2, GCS_VR_BOSS_WIDTH, GCS_VR_RJ, GCS_VR_T,
    GCS_VR_E, GCS_VR_THETA0, GCS_VR_EPS_LIMIT,
    GCS_VR_N_BOSS = 15, GCS_VR_N_THETA, GCS_VR_N_Z,
    GCS_VR_MODEL = 18, GCS_VR_BACKEND, GCS_VR_FILM, GCS_VR_JOURNAL_FORCE, GCS_VR_CONTACT, GCS_VR_FEED_HOLES,
    GCS_VR_FX = 24, GCS_VR_FY, GCS_VR_EPS, GCS_VR_BETA, GCS_VR_H_MIN, GCS_VR_P_MAX_INNER, GCS_VR_P_MAX_OUTER,
    GCS_VR_FX_OUTER, GCS_VR_FY_OUTER,
    GCS_VR_RING = 33, GCS_VR_K_CONTACT, GCS_VR_INTERFERENCE, GCS_VR_N_PER, GCS_VR_RING_INERTIA,
    GCS_VR_RING_STEP_END = 38,
    GCS_VR_RING_IN0 = 39, GCS_VR_RING_OUT0 = 47,
    GCS_VR_RING_MAX_STEP = 55,
    GCS_VR_UNUSED_SURROGATE_FILE = 56,
    GCS_VR_SATURATED = 57,
    GCS_VR_TIME = 58,
    GCS_N_VR = 59
};
#define GCS_FMI2_VR_SATURATED 33u

#define GCS_N_REAL_PARAMS 14   /* L .. eps_limit, k_contact, interference, ring_max_step */
#define GCS_N_INT_PARAMS 4     /* n_boss, n_theta, n_z, n_per */
#define GCS_N_STRING_PARAMS 7  /* model .. feed_holes, ring */
#define GCS_N_BOOL_PARAMS 2    /* ring_inertia, ring_inputs_at_step_end */
#define GCS_N_BOOLEANS 3       /* and saturated */
#define GCS_N_OUTPUTS 9        /* the film's Real outputs (Fx .. Fy_outer) */
#define GCS_N_BOSS_OUTPUTS 8   /* ring_in_k, ring_out_k for k < 8 */
#define GCS_STRING_MAX 64      /* longest string parameter value + 1 */
#define GCS_RING_STATE_MAX 512 /* entries of the elastic ring's state (2 n_nodes) an FMU state holds */

typedef enum { GCS_T_NONE = 0, GCS_T_REAL, GCS_T_INTEGER, GCS_T_BOOLEAN, GCS_T_STRING } GcsType;
typedef enum { GCS_C_INPUT = 0, GCS_C_PARAMETER, GCS_C_OUTPUT, GCS_C_INDEPENDENT } GcsCausality;

/* Type, causality, name and storage slot (the index into the values of its type; Real: the value
 * reference) of a value reference; GCS_T_NONE for an unknown one. */
GcsType gcs_var_type(unsigned vr);
GcsCausality gcs_var_causality(unsigned vr);
const char* gcs_var_name(unsigned vr);
int gcs_var_slot(unsigned vr);
/* The value reference of String slot i / Boolean slot i. */
unsigned gcs_string_vr(int i);

/* The values of one instance: what an FMU state holds. */
typedef struct {
    double real[GCS_N_VR];    /* by value reference (Real variables and time) */
    int32_t integer[GCS_N_INT_PARAMS];
    char string[GCS_N_STRING_PARAMS][GCS_STRING_MAX];
    int32_t boolean[GCS_N_BOOLEANS]; /* ring_inertia, ring_inputs_at_step_end, saturated */
    /* the elastic ring: its state (node displacements, then velocities; ring_n entries, 0 = none) and the
     * inputs of the last step (the start of the next one's journal motion with inputs at the step end) */
    int32_t ring_n;
    double ring_d[GCS_RING_STATE_MAX];
    double u_prev[4];
} GcsValues;
#define GCS_BOOL_RING_INERTIA 0
#define GCS_BOOL_STEP_END 1
#define GCS_BOOL_SATURATED 2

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
/* doStep(t, h): the elastic ring advanced over h, then the outputs at the current inputs (the kinematic
 * ring: evaluated unless a getter already did since the inputs were last set). GCS_OK, or GCS_DISCARD with
 * the reason logged (the outputs and the ring's state keep their last values). */
GcsStatus gcs_damper_step(GcsDamper* d, double t, double h);

/* An input was set: the outputs follow it at the next getter or step (direct feedthrough). */
void gcs_damper_inputs_changed(GcsDamper* d);
/* A getter after initialisation (`where` names it): evaluate the outputs at the current inputs if an
 * input changed since the last evaluation. GCS_OK, or GCS_WARNING with the reason logged: the outputs
 * keep their last values and the next step is refused with the same reason. */
GcsStatus gcs_damper_refresh(GcsDamper* d, const char* where);

/* FMU state: a copy of the values (with the elastic ring's state). gcs_damper_restore reloads the
 * surrogate or the packed ring when the restored parameters differ from the loaded ones (only if the
 * instance is initialised). */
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
