/*
 * The FMI-version-independent part of the wrapper: the instance, its state machine,
 * variable access, the co-simulation step (classic RK4 on equal sub-steps with the
 * Taylor extrapolation of kinematic inputs), the model-exchange calls, FMU states and
 * logging. fmi2Functions.c and fmi3Functions.c map the FMI calls onto these.
 *
 * Status codes are FMI's (identical in 2.0 and 3.0): 0 OK, 1 Warning, 2 Discard,
 * 3 Error, 4 Fatal. Every failure goes through core_fail(), which logs the message
 * through the importer's logger, moves the instance to the Error state and returns
 * S_ERROR.
 */
#ifndef BALLPLATE_FMU_CORE_H
#define BALLPLATE_FMU_CORE_H

#include "model.h"

enum { S_OK = 0, S_WARNING = 1, S_DISCARD = 2, S_ERROR = 3, S_FATAL = 4 };

/* states of the instance, as bits so that each call can name the states it allows */
enum {
    M_INSTANTIATED = 1 << 0,
    M_INIT = 1 << 1,
    M_EVENT = 1 << 2,          /* ME event mode */
    M_CONT = 1 << 3,           /* ME continuous-time mode */
    M_STEP = 1 << 4,           /* CS step complete (FMI 2) / step mode (FMI 3) */
    M_STEP_FAILED = 1 << 5,    /* FMI 2 CS after a discarded step */
    M_TERMINATED = 1 << 6,
    M_ERROR = 1 << 7,
    M_FATAL = 1 << 8
};
#define M_ANY 0x1FF

typedef struct {
    double v[N_VARS];          /* every variable, by value reference */
    double time;               /* s */
    int off_plate;             /* the ball has left the plate */
    int inputs_at_end;         /* CS: since the last doStep no input was set; the
                                  outputs then use w_end, the inputs extrapolated to the
                                  step's end (the plate motion the step integrated) */
    double w_end[N_INPUTS + 1];
} Snapshot;

struct Instance;
typedef void (*CoreLogger)(struct Instance *inst, int status, const char *category,
                           const char *message);
typedef void *(*CoreAlloc)(size_t n, size_t size);
typedef void (*CoreFree)(void *p);

typedef struct Instance {
    Snapshot s;
    int mode;                  /* one M_ bit */
    int fmi_version;           /* 2 or 3 */
    int is_cs;                 /* 1: co-simulation, 0: model exchange */
    int logging_on;
    int dirty;                 /* derived values (derivatives, indicators) out of date */
    double start_time;
    char *name;
    CoreLogger log;
    void *env;                 /* the importer's environment, for the logger */
    void *callbacks;           /* FMI 2: the importer's callback struct */
    CoreAlloc alloc;
    CoreFree dealloc;
} Instance;

Instance *core_new(const char *name, int fmi_version, int is_cs, int logging_on,
                   CoreLogger log, void *env, void *callbacks, CoreAlloc alloc,
                   CoreFree dealloc);
void core_free(Instance *c);

/* logging and errors */
void core_log(Instance *c, int status, const char *category, const char *fmt, ...);
int core_fail(Instance *c, const char *fn, const char *fmt, ...);
int core_allowed(Instance *c, const char *fn, int modes);
const char *core_mode_name(int mode);

/* life cycle */
int core_setup(Instance *c, double start_time);
int core_enter_init(Instance *c);
int core_exit_init(Instance *c);
int core_terminate(Instance *c);
int core_reset(Instance *c);

/* variables: one value, by value reference and the type the caller expects */
int core_set(Instance *c, const char *fn, unsigned vr, VarType type, double value);
int core_get(Instance *c, const char *fn, unsigned vr, VarType type, double *value);
int core_check_parameters(Instance *c, const char *fn);

/* co-simulation */
int core_do_step(Instance *c, double t, double h);

/* model exchange */
int core_set_time(Instance *c, double t);
int core_set_states(Instance *c, const double *x, size_t n);
int core_get_states(Instance *c, double *x, size_t n);
int core_get_derivatives(Instance *c, double *dx, size_t n);
int core_get_indicators(Instance *c, double *z, size_t n);
int core_get_nominals(Instance *c, double *x, size_t n);
int core_event_update(Instance *c, int *terminate);
int core_completed_step(Instance *c, int *enter_event_mode);

/* FMU states */
int core_get_fmu_state(Instance *c, void **state);
int core_set_fmu_state(Instance *c, const void *state);
int core_free_fmu_state(Instance *c, void **state);
size_t core_serialized_size(void);
int core_serialize(Instance *c, const void *state, unsigned char *buf, size_t size);
int core_deserialize(Instance *c, const unsigned char *buf, size_t size, void **state);

#endif
