/* The FMI 3.0 instance of the standalone damper, shared by gcs_fmi3.c and gcs_fmi3_unsupported.c. */
#ifndef GCS_FMI3_INTERNAL_H
#define GCS_FMI3_INTERNAL_H

#include "fmi3Functions.h"
#include "gcs_ersfd_damper.h"

enum { S_INSTANTIATED = 1, S_INIT = 2, S_STEP = 4, S_DISCARDED = 8, S_TERMINATED = 16, S_ERROR = 32 };
#define S_ANY (S_INSTANTIATED | S_INIT | S_STEP | S_DISCARDED | S_TERMINATED | S_ERROR)
#define S_GET (S_INIT | S_STEP | S_DISCARDED | S_TERMINATED | S_ERROR)
#define S_SET (S_INSTANTIATED | S_INIT | S_STEP)

typedef struct {
    GcsDamper* d;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logMessage;
    int state;
    int initialized;
    int log_on[5];
} Instance;

/* Log "<instance> <fn>: <what>" as an error. */
void gcs3_fail(Instance* in, const char* fn, const char* what);
/* NULL check and state check: 0 (and a logged error) when fn may not be called now. */
int gcs3_allowed(fmi3Instance c, const char* fn, int mask);

#endif
