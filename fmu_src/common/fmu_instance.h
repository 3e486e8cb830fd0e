/* The instance of an FMU, written once for every FMI version: values and their checks,
 * evaluation of the model, FMU state (plain data, serialized with checks), directional
 * derivatives, Model Exchange calls and Co-Simulation steps with the internal integrator.
 *
 * An FMI layer (fmi2_layer.c, fmi3_layer.c) maps the entry points of its standard onto
 * these functions and brings what differs between versions (struct InstanceLayer): its
 * state-machine table (fmi_machine.h), the logger callback, where an error leaves the
 * instance, what a discarded step leaves behind. Every function takes the name of the
 * calling entry point for its messages. Nothing here knows an FMI version's types or
 * names: statuses are numbered as fmi2Status and fmi3Status are (0 OK ... 4 Fatal). */
#ifndef SPINTETHER_FMU_INSTANCE_H
#define SPINTETHER_FMU_INSTANCE_H

#include <stddef.h>
#include <stdint.h>

#include "config.h"
#include "fmi_machine.h"
#include "integrators.h"
#include "model_api.h"

/* internal linkage across the FMU's translation units, never exported */
#if defined(__GNUC__)
#define INSTANCE_API __attribute__((visibility("hidden")))
#else
#define INSTANCE_API
#endif

typedef enum {
    ST_OK = 0, ST_WARNING = 1, ST_DISCARD = 2, ST_ERROR = 3, ST_FATAL = 4
} Status;

/* The states of the FMI state machines, one bit each: the union of those of FMI 2.0
 * (figures 6 and 7) and FMI 3.0 (sections 2.3, 3.2, 4.2). A layer names and uses its own. */
enum {
    S_INSTANTIATED = 1 << 0,
    S_INIT = 1 << 1,
    S_EVENT = 1 << 2,            /* Model Exchange */
    S_CONTINUOUS = 1 << 3,       /* Model Exchange */
    S_STEP = 1 << 4,             /* Co-Simulation: FMI 2.0 StepComplete, FMI 3.0 Step Mode */
    S_STEP_FAILED = 1 << 5,      /* FMI 2.0 Co-Simulation: doStep returned fmi2Discard */
    S_TERMINATED = 1 << 6,
    S_ERROR = 1 << 7,            /* after an error (FMI 3.0: part of Terminated) */
    S_FATAL = 1 << 8,
    S_CONFIGURATION = 1 << 9,    /* FMI 3.0: never entered (no structural parameters) */
    S_RECONFIGURATION = 1 << 10, /* FMI 3.0: never entered */
    S_N_STATES = 11
};

enum { IF_MODEL_EXCHANGE = 0, IF_CO_SIMULATION = 1 };

struct Instance;

/* What an FMI layer brings to its instances. */
typedef struct InstanceLayer {
    const Machine *machine;      /* the state-machine table (its entry points, names) */
    /* hand a finished message to the importer's logger */
    void (*emit)(const struct Instance *inst, Status status, const char *category,
                 const char *text);
    /* the states an FMU state may hold, per interface (others are forged) */
    unsigned snapshot_states[2];
    /* Co-Simulation: a discarded step restores the state from before the call (FMI 3.0:
     * the FMU stays in Step Mode) instead of keeping the last accepted time and entering
     * S_STEP_FAILED (FMI 2.0) */
    int discard_restores;
    /* for messages: the standard's names of the variable types (Real or Float64, Integer
     * or Int32), when parameters are set, how states are set after initialization */
    const char *real_type, *integer_type;
    const char *when_to_set_parameters;
    const char *how_to_set_states;
} InstanceLayer;

/* Everything an FMU state holds: plain data, so it can be copied and serialized. */
typedef struct Snapshot {
    uint32_t magic;
    int32_t machine;             /* one state bit */
    int32_t type;                /* IF_MODEL_EXCHANGE / IF_CO_SIMULATION */
    int32_t values_valid;        /* VALID_* bits: derivatives, outputs up to date with v */
    int32_t cs_tolerance_set;    /* cs_tolerance was set by the importer */
    int32_t padding;
    double time;
    double last_successful_time;
    double cs_rtol;              /* the Co-Simulation integrator's relative tolerance */
    double v[N_VARS];
    OdeStats ode;
} Snapshot;

typedef struct Instance {
    Snapshot s;
    const InstanceLayer *layer;
    char *name;
    void *environment;           /* the importer's pointer, handed to its logger */
    void (*logger)(void);        /* the importer's logger (the layer knows its type) */
    int logging_on;
    unsigned log_mask;
    double start_time;
    double stop_time;
    int stop_time_defined;
    int tolerance_defined;       /* the experiment's tolerance (setup/initialization) */
    double tolerance;
    ModelDiag diag;
    double _Complex cv[N_VARS];
    double *ode_work;
    Snapshot *before_step;       /* the state before a step (discard_restores) */
    double scratch_x[N_STATES > 0 ? N_STATES : 1];
} Instance;

/* ---- life cycle -------------------------------------------------------------------- */

/* A new instance in S_INSTANTIATED with the start values, or NULL (out of memory). */
INSTANCE_API Instance *instance_new(const InstanceLayer *layer, const char *name, int type,
                                    void *environment, void (*logger)(void), int logging_on);
INSTANCE_API void instance_free(Instance *inst);
INSTANCE_API void instance_reset(Instance *inst, const char *fn);

/* ---- logging and the guard --------------------------------------------------------- */

INSTANCE_API void instance_log(Instance *inst, Status status, int category,
                               const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* An error: log why and enter S_ERROR. Returns ST_ERROR. */
INSTANCE_API Status instance_fail(Instance *inst, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* The guard of entry point `fn` (a row of the layer's table): logs the call; where the
 * row does not allow the instance's interface and state, logs why, enters S_ERROR (Fatal
 * stays Fatal) and returns 0. */
INSTANCE_API int instance_enter(Instance *inst, int fn);
/* The name of entry point `fn`. */
INSTANCE_API const char *instance_fn(const Instance *inst, int fn);
/* The name of a log category (LOG_STATUS_ERROR, ...: config.h). */
INSTANCE_API const char *instance_category(int category);

INSTANCE_API Status instance_set_debug_logging(Instance *inst, const char *fn, int logging_on,
                                               size_t n, const char *const categories[]);

/* ---- experiment and initialization --------------------------------------------------- */

INSTANCE_API Status instance_setup(Instance *inst, const char *fn, int tolerance_defined,
                                   double tolerance, double start_time, int stop_time_defined,
                                   double stop_time);
INSTANCE_API void instance_enter_initialization(Instance *inst);
/* Checks, calculated values, first evaluation; Model Exchange enters S_EVENT,
 * Co-Simulation S_STEP with its integrator chosen (and logged). */
INSTANCE_API Status instance_exit_initialization(Instance *inst, const char *fn);

/* ---- values -------------------------------------------------------------------------- */

INSTANCE_API Status instance_get_real(Instance *inst, const char *fn, const unsigned vr[],
                                      size_t nvr, double value[]);
INSTANCE_API Status instance_get_integer(Instance *inst, const char *fn, const unsigned vr[],
                                         size_t nvr, int32_t value[]);
INSTANCE_API Status instance_set_real(Instance *inst, const char *fn, const unsigned vr[],
                                      size_t nvr, const double value[]);
INSTANCE_API Status instance_set_integer(Instance *inst, const char *fn, const unsigned vr[],
                                         size_t nvr, const void *value);
/* A getter or setter of a type the model has no variables of ("Boolean", ...). */
INSTANCE_API Status instance_no_variables(Instance *inst, const char *fn, const char *type,
                                          const unsigned vr[], size_t nvr, const void *value);

/* ---- FMU state ----------------------------------------------------------------------- */

INSTANCE_API Status instance_get_state(Instance *inst, const char *fn, void **state);
INSTANCE_API Status instance_set_state(Instance *inst, const char *fn, const void *state);
INSTANCE_API Status instance_free_state(Instance *inst, const char *fn, void **state);
INSTANCE_API Status instance_serialized_size(Instance *inst, const char *fn,
                                             const void *state, size_t *size);
INSTANCE_API Status instance_serialize(Instance *inst, const char *fn, const void *state,
                                       unsigned char bytes[], size_t size);
INSTANCE_API Status instance_deserialize(Instance *inst, const char *fn,
                                         const unsigned char bytes[], size_t size,
                                         void **state);

/* ---- derivatives of the unknowns ------------------------------------------------------ */

/* sensitivity[k] = d unknown[k] / d knowns . seed, exact (complex step) */
INSTANCE_API Status instance_directional_derivative(Instance *inst, const char *fn,
                                                    const unsigned unknowns[], size_t n_unknowns,
                                                    const unsigned knowns[], size_t n_knowns,
                                                    const double seed[], double sensitivity[]);

/* ---- Model Exchange -------------------------------------------------------------------- */

/* Re-evaluates at an event: the models have no discrete states and no time events. */
INSTANCE_API Status instance_update_discrete_states(Instance *inst, const char *fn);
INSTANCE_API void instance_completed_integrator_step(Instance *inst);
INSTANCE_API Status instance_set_time(Instance *inst, const char *fn, double time);
INSTANCE_API Status instance_set_states(Instance *inst, const char *fn, const double x[],
                                        size_t nx);
INSTANCE_API Status instance_get_states(Instance *inst, const char *fn, double x[], size_t nx);
INSTANCE_API Status instance_get_derivatives(Instance *inst, const char *fn, double dx[],
                                             size_t nx);
INSTANCE_API Status instance_get_event_indicators(Instance *inst, const char *fn, double z[],
                                                  size_t nz);
INSTANCE_API Status instance_get_nominals(Instance *inst, const char *fn, double x[], size_t nx);

/* ---- Co-Simulation -------------------------------------------------------------------- */

/* One communication step from `t` over `h` with the internal integrator; *t_reached is
 * the time the FMU is at afterwards. */
INSTANCE_API Status instance_do_step(Instance *inst, const char *fn, double t, double h,
                                     double *t_reached);

#endif
