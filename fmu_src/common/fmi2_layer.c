/* The FMI 2.0 layer shared by every model: entry points, the state machine of the
 * standard, logging, FMU state (plain data), Model Exchange and Co-Simulation.
 *
 * A model supplies model.c (see fmu_src/README.md) and config.h (generated). This file
 * knows nothing of any model's physics. */

#include <complex.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define FMI_LAYER_TABLES 1
#include "config.h"
#include "fmi_machine.h"
#include "integrators.h"

#include "model_api.h"     /* the model's functions (model.c and model_cplx.c) */

/* ---- the state machine of FMI 2.0 (figures 6 and 7 of the standard) ---------------- */

typedef enum {
    S_INSTANTIATED = 1 << 0,
    S_INIT = 1 << 1,
    S_EVENT = 1 << 2,          /* ME */
    S_CONTINUOUS = 1 << 3,     /* ME */
    S_STEP_COMPLETE = 1 << 4,  /* CS */
    S_STEP_FAILED = 1 << 5,    /* CS: doStep returned fmi2Discard */
    S_TERMINATED = 1 << 6,
    S_ERROR = 1 << 7,
    S_FATAL = 1 << 8
} MachineState;

static const char *const STATE_NAME[] = {"Instantiated", "InitializationMode", "EventMode",
                                         "ContinuousTimeMode", "StepComplete", "StepFailed",
                                         "Terminated", "Error", "Fatal"};
static const char *const INTERFACE_NAME[] = {"Model Exchange", "Co-Simulation"};
_Static_assert(fmi2ModelExchange == 0 && fmi2CoSimulation == 1,
               "the interface numbers index INTERFACE_NAME and EntryRule.allowed");

/* the states of each interface, and groups of them that many rows share */
#define ME_LIVE (S_INSTANTIATED | S_INIT | S_EVENT | S_CONTINUOUS | S_TERMINATED | S_ERROR)
#define CS_LIVE (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED | \
                 S_ERROR)
#define ME_GET (S_INIT | S_EVENT | S_CONTINUOUS | S_TERMINATED | S_ERROR)
#define CS_GET (S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED | S_ERROR)
#define ME_SET (S_INSTANTIATED | S_INIT | S_EVENT | S_CONTINUOUS)
#define CS_SET (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE)
#define CS_STEP (S_STEP_COMPLETE | S_STEP_FAILED)
#define CS_STATUS (CS_STEP | S_TERMINATED)
#define NONE 0u    /* not a function of this interface */

/* Where the FMI 2.0 state machine (figures 6 and 7, the tables of sections 3.2.3 and 4.2.4)
 * allows each entry point that takes an instance: one row per entry point, the Model
 * Exchange and the Co-Simulation states. fmi2GetTypesPlatform, fmi2GetVersion and
 * fmi2Instantiate have no instance, hence no state. */
#define FMI2_ENTRY_POINTS(X)                                                                   \
    /* entry point                 Model Exchange                 Co-Simulation */             \
    X(FreeInstance,                ME_LIVE | S_FATAL,             CS_LIVE | S_FATAL)           \
    X(SetDebugLogging,             ME_LIVE,                       CS_LIVE)                     \
    X(SetupExperiment,             S_INSTANTIATED,                S_INSTANTIATED)              \
    X(EnterInitializationMode,     S_INSTANTIATED,                S_INSTANTIATED)              \
    X(ExitInitializationMode,      S_INIT,                        S_INIT)                      \
    X(Terminate,                   S_EVENT | S_CONTINUOUS,        CS_STEP)                     \
    X(Reset,                       ME_LIVE,                       CS_LIVE)                     \
    X(GetReal,                     ME_GET,                        CS_GET)                      \
    X(GetInteger,                  ME_GET,                        CS_GET)                      \
    X(GetBoolean,                  ME_GET,                        CS_GET)                      \
    X(GetString,                   ME_GET,                        CS_GET)                      \
    X(SetReal,                     ME_SET,                        CS_SET)                      \
    X(SetInteger,                  ME_SET,                        CS_SET)                      \
    X(SetBoolean,                  ME_SET,                        CS_SET)                      \
    X(SetString,                   ME_SET,                        CS_SET)                      \
    X(GetFMUstate,                 ME_LIVE & ~S_ERROR,            CS_LIVE & ~S_ERROR)          \
    X(SetFMUstate,                 ME_LIVE,                       CS_LIVE)                     \
    X(FreeFMUstate,                ME_LIVE,                       CS_LIVE)                     \
    X(SerializedFMUstateSize,      ME_LIVE,                       CS_LIVE)                     \
    X(SerializeFMUstate,           ME_LIVE,                       CS_LIVE)                     \
    X(DeSerializeFMUstate,         ME_LIVE,                       CS_LIVE)                     \
    X(GetDirectionalDerivative,    ME_GET & ~S_ERROR,             CS_GET & ~S_ERROR)           \
    X(EnterEventMode,              S_EVENT | S_CONTINUOUS,        NONE)                        \
    X(NewDiscreteStates,           S_EVENT,                       NONE)                        \
    X(EnterContinuousTimeMode,     S_EVENT,                       NONE)                        \
    X(CompletedIntegratorStep,     S_CONTINUOUS,                  NONE)                        \
    X(SetTime,                     S_EVENT | S_CONTINUOUS,        NONE)                        \
    X(SetContinuousStates,         S_EVENT | S_CONTINUOUS,        NONE)                        \
    X(GetDerivatives,              ME_GET & ~S_INIT,              NONE)                        \
    X(GetEventIndicators,          ME_GET,                        NONE)                        \
    X(GetContinuousStates,         ME_GET,                        NONE)                        \
    X(GetNominalsOfContinuousStates, ME_LIVE,                     NONE)                        \
    X(SetRealInputDerivatives,     NONE,                          CS_SET)                      \
    X(GetRealOutputDerivatives,    NONE,                          CS_STATUS | S_ERROR)         \
    X(DoStep,                      NONE,                          S_STEP_COMPLETE)             \
    X(CancelStep,                  NONE,                          CS_STEP)                     \
    X(GetStatus,                   NONE,                          CS_STATUS)                   \
    X(GetRealStatus,               NONE,                          CS_STATUS)                   \
    X(GetIntegerStatus,            NONE,                          CS_STATUS)                   \
    X(GetBooleanStatus,            NONE,                          CS_STATUS)                   \
    X(GetStringStatus,             NONE,                          CS_STATUS)

#define ENTRY_NUMBER(name, me, cs) FN_##name,
#define ENTRY_RULE(name, me, cs) {"fmi2" #name, {(me), (cs), 0u}},
enum { FMI2_ENTRY_POINTS(ENTRY_NUMBER) N_ENTRY_POINTS };
static const EntryRule ENTRY_RULES[N_ENTRY_POINTS] = {FMI2_ENTRY_POINTS(ENTRY_RULE)};
#undef ENTRY_NUMBER
#undef ENTRY_RULE

static const Machine FMI2_MACHINE = {ENTRY_RULES, N_ENTRY_POINTS, STATE_NAME,
                                     (int)(sizeof STATE_NAME / sizeof STATE_NAME[0]),
                                     INTERFACE_NAME, 2};

#define SNAPSHOT_MAGIC 0x53544631u    /* "STF1", combined with the model's GUID: */
#define SNAPSHOT_MAGIC_OF_MODEL (SNAPSHOT_MAGIC ^ (uint32_t)model_hash())
/* an FMU state of another model (or build) has another size and is refused by its magic */
static uint64_t model_hash(void);
#define SERIAL_MAGIC 0x5354464d55535431ull /* "STFMUST1" */
#define SERIAL_VERSION 1u

/* Everything an FMU state holds: plain data, so it can be copied and serialized. */
typedef struct Snapshot {
    uint32_t magic;
    int32_t machine;           /* MachineState */
    int32_t type;              /* fmi2ModelExchange / fmi2CoSimulation */
    int32_t values_valid;      /* VALID_* bits: derivatives, outputs up to date with v */
    double time;
    double last_successful_time;
    double v[N_VARS];
    OdeStats ode;
} Snapshot;

typedef struct Instance {
    Snapshot s;
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    unsigned log_mask;
    double start_time;
    double stop_time;
    int stop_time_defined;
    ModelDiag diag;
    double complex cv[N_VARS];
    double *ode_work;
    double scratch_x[N_STATES > 0 ? N_STATES : 1];
} Instance;

/* ---- logging ----------------------------------------------------------------------- */

static void log_message(Instance *inst, fmi2Status status, int category, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* The categories of LOG_ALWAYS_MASK (warnings, discards, errors: they say why a call
 * failed) are always reported; the others only when debug logging is on and the category
 * enabled. The categories are generated into config.h from spintether_fmu.codegen. */
static void log_message(Instance *inst, fmi2Status status, int category, const char *format, ...)
{
    if (!inst || !inst->cb.logger) return;
    const int always = (LOG_ALWAYS_MASK >> category) & 1u;
    if (!always && !(inst->logging_on && (inst->log_mask & (1u << category)))) return;
    char buffer[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    /* The logger treats its message as a printf format, but some importers (FMPy) print
     * it without formatting: pass the finished text with any '%' doubled. */
    char escaped[2 * sizeof buffer];
    size_t j = 0;
    for (size_t k = 0; buffer[k] && j + 2 < sizeof escaped; k++) {
        if (buffer[k] == '%') escaped[j++] = '%';
        escaped[j++] = buffer[k];
    }
    escaped[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, LOG_CATEGORY[category],
                    escaped);
}

#define FAIL(inst, ...) fail_call(inst, __VA_ARGS__)
static fmi2Status fail_call(Instance *inst, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* An fmi2Error: log why and enter the Error state (only Reset, SetFMUstate, getters and
 * FreeInstance are then allowed; nothing in the instance is lost). */
static fmi2Status fail_call(Instance *inst, const char *format, ...)
{
    char buffer[900];
    va_list args;
    va_start(args, format);
    vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    log_message(inst, fmi2Error, LOG_STATUS_ERROR, "%s", buffer);
    inst->s.machine = S_ERROR;
    return fmi2Error;
}

/* The guard every entry point with an instance passes first: logs the call and refuses it,
 * with fmi2Error and a message, where ENTRY_RULES does not allow it for the instance's
 * interface and state. A refusal enters the Error state (Fatal stays Fatal). */
static int enter_call(Instance *inst, int fn)
{
    log_message(inst, fmi2OK, LOG_CALLS, "%s", ENTRY_RULES[fn].name);
    if (machine_allows(&FMI2_MACHINE, fn, inst->s.type, (unsigned)inst->s.machine)) return 1;
    char why[200];
    machine_refusal(&FMI2_MACHINE, fn, inst->s.type, (unsigned)inst->s.machine, why, sizeof why);
    if (inst->s.machine == S_FATAL)
        log_message(inst, fmi2Error, LOG_STATUS_ERROR, "%s", why);
    else
        fail_call(inst, "%s", why);
    return 0;
}

#define GUARD(c, fn)                                                    \
    Instance *inst = (Instance *)(c);                                    \
    if (!inst) return fmi2Error;                                         \
    if (!enter_call(inst, FN_##fn)) return fmi2Error

/* A status that an instance without asynchronous steps cannot give (fmi2Discard). */
static fmi2Status no_status(Instance *inst, const char *function, int kind)
{
    log_message(inst, fmi2Discard, LOG_STATUS_DISCARD, "%s: status kind %d is not available (steps "
                "are synchronous; only fmi2LastSuccessfulTime and fmi2Terminated are given)",
                function, kind);
    return fmi2Discard;
}

static const char *vr_name(fmi2ValueReference vr)
{
    return vr < N_VARS ? VAR_INFO[vr].name : "?";
}

/* ---- evaluation of the model ---------------------------------------------------------- */

static fmi2Status model_status(Instance *inst, int status, const char *where)
{
    if (status == MODEL_OK) return fmi2OK;
    if (status == MODEL_DISCARD) {
        log_message(inst, fmi2Discard, LOG_STATUS_DISCARD, "%s at t = %.17g: %s", where,
                    inst->s.time, inst->diag.message);
        return fmi2Discard;
    }
    return fail_call(inst, "%s at t = %.17g: %s", where, inst->s.time, inst->diag.message);
}

static int check_finite(Instance *inst, int kinds_mask, const char **bad)
{
    for (int k = 0; k < N_VARS; k++) {
        if ((1 << VAR_INFO[k].kind) & kinds_mask && !isfinite(inst->s.v[k])) {
            *bad = VAR_INFO[k].name;
            return 0;
        }
    }
    return 1;
}

/* values_valid bits: what is up to date with the current time, inputs and states. */
enum { VALID_DERIVATIVES = 1, VALID_OUTPUTS = 2 };

/* Derivatives at the current time and values, evaluated once per change (the integrators'
 * path: no outputs). */
static fmi2Status evaluate_derivatives(Instance *inst, const char *where)
{
    if (inst->s.values_valid & VALID_DERIVATIVES) return fmi2OK;
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = derivatives_real(inst->s.time, inst->s.v, &inst->diag);
    if (status != MODEL_OK) return model_status(inst, status, where);
    for (int i = 0; i < N_STATES; i++) {
        if (!isfinite(inst->s.v[DERIVATIVE_VR[i]])) {
            log_message(inst, fmi2Discard, LOG_STATUS_DISCARD,
                        "%s at t = %.17g: %s is not finite (the state left the model's domain)",
                        where, inst->s.time, VAR_INFO[DERIVATIVE_VR[i]].name);
            return fmi2Discard;
        }
    }
    inst->s.values_valid |= VALID_DERIVATIVES;
    return fmi2OK;
}

/* Derivatives and outputs at the current time and values, evaluated once per change. */
static fmi2Status evaluate(Instance *inst, const char *where)
{
    if (inst->s.values_valid == (VALID_DERIVATIVES | VALID_OUTPUTS)) return fmi2OK;
    const fmi2Status st = evaluate_derivatives(inst, where);
    if (st != fmi2OK) return st;
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = outputs_real(inst->s.time, inst->s.v, &inst->diag);
    if (status != MODEL_OK) return model_status(inst, status, where);
    const char *bad = NULL;
    if (!check_finite(inst, (1 << KIND_OUTPUT) | (1 << KIND_LOCAL) | (1 << KIND_CALCULATED),
                      &bad)) {
        log_message(inst, fmi2Discard, LOG_STATUS_DISCARD,
                    "%s at t = %.17g: %s is not finite (the state left the model's domain)",
                    where, inst->s.time, bad);
        return fmi2Discard;
    }
    inst->s.values_valid |= VALID_OUTPUTS;
    return fmi2OK;
}

static int value_in_range(int vr, double x)
{
    const VarInfo *vi = &VAR_INFO[vr];
    if (!isfinite(x)) return 0;
    if (x < vi->min || ((vi->flags & VAR_MIN_EXCLUSIVE) && x == vi->min)) return 0;
    if (x > vi->max || ((vi->flags & VAR_MAX_EXCLUSIVE) && x == vi->max)) return 0;
    if (vi->multiple > 0.0 && x != vi->multiple * floor(x / vi->multiple)) return 0;
    return 1;
}

static void range_text(int vr, char *out, size_t size)
{
    const VarInfo *vi = &VAR_INFO[vr];
    char lo[32], hi[32];
    if (isfinite(vi->min)) snprintf(lo, sizeof lo, "%g", vi->min); else snprintf(lo, sizeof lo, "-inf");
    if (isfinite(vi->max)) snprintf(hi, sizeof hi, "%g", vi->max); else snprintf(hi, sizeof hi, "inf");
    snprintf(out, size, "%c%s, %s%c",
             (!isfinite(vi->min) || (vi->flags & VAR_MIN_EXCLUSIVE)) ? '(' : '[', lo, hi,
             (!isfinite(vi->max) || (vi->flags & VAR_MAX_EXCLUSIVE)) ? ')' : ']');
}

static fmi2Status reject_value(Instance *inst, const char *function, int vr, double x)
{
    const VarInfo *vi = &VAR_INFO[vr];
    char range[80], kind[64] = "finite";
    range_text(vr, range, sizeof range);
    if (vi->multiple > 0.0) snprintf(kind, sizeof kind, "an integer multiple of %g", vi->multiple);
    return fail_call(inst, "%s: %s = %.17g is invalid: it must be %s and in %s %s",
                     function, vi->name, x, kind, range, vi->unit);
}

static void set_start_values(Instance *inst)
{
    for (int k = 0; k < N_VARS; k++) inst->s.v[k] = VAR_INFO[k].start;
    inst->s.values_valid = 0;
}

/* ---- Co-Simulation: the ODE seen by the internal integrator --------------------------- */

static int cs_rhs(void *context, double t, const double *x, double *dxdt)
{
    Instance *inst = (Instance *)context;
    for (int i = 0; i < N_STATES; i++) inst->s.v[STATE_VR[i]] = x[i];
    inst->diag.status = MODEL_OK;
    const int status = derivatives_real(t, inst->s.v, &inst->diag);
    if (status != MODEL_OK) return status;
    for (int i = 0; i < N_STATES; i++) {
        dxdt[i] = inst->s.v[DERIVATIVE_VR[i]];
        if (!isfinite(dxdt[i])) {
            snprintf(inst->diag.message, sizeof inst->diag.message,
                     "%s is not finite", VAR_INFO[DERIVATIVE_VR[i]].name);
            return MODEL_DISCARD;
        }
    }
    return MODEL_OK;
}

/* Directional derivatives by complex step (exact to rounding). */
static const double COMPLEX_STEP = 1e-30;

/* ---- instantiation ---------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;
    (void)visible;
    const char *name = instanceName ? instanceName : "?";
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    void *env = functions ? functions->componentEnvironment : NULL;
    if (!functions || !logger) return NULL;   /* the standard requires a logger */
    if (!instanceName || !*instanceName) {
        logger(env, name, fmi2Error, LOG_CATEGORY[LOG_STATUS_ERROR],
               "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        logger(env, name, fmi2Error, LOG_CATEGORY[LOG_STATUS_ERROR],
               "fmi2Instantiate: fmuType is neither fmi2ModelExchange (0) nor "
               "fmi2CoSimulation (1)");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        logger(env, name, fmi2Error, LOG_CATEGORY[LOG_STATUS_ERROR],
               "fmi2Instantiate: the GUID does not match this binary's " MODEL_GUID
               " (the modelDescription.xml belongs to another build)");
        return NULL;
    }
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    const size_t work = ode_work_size(N_STATES);
    double *ode_work = (double *)calloc(work > 0 ? work : 1, sizeof(double));
    char *copy = (char *)malloc(strlen(instanceName) + 1);
    if (!inst || !ode_work || !copy) {
        free(inst);
        free(ode_work);
        free(copy);
        logger(env, name, fmi2Error, LOG_CATEGORY[LOG_STATUS_ERROR], "fmi2Instantiate: out of memory");
        return NULL;
    }
    strcpy(copy, instanceName);
    inst->name = copy;
    inst->cb = *functions;
    inst->ode_work = ode_work;
    inst->logging_on = loggingOn ? 1 : 0;
    inst->log_mask = ~0u;
    inst->s.magic = SNAPSHOT_MAGIC_OF_MODEL;
    inst->s.type = (int32_t)fmuType;
    inst->s.machine = S_INSTANTIATED;
    set_start_values(inst);
    log_message(inst, fmi2OK, LOG_EVENTS, "fmi2Instantiate: %s as %s", MODEL_IDENTIFIER,
                fmuType == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!inst) return;
    (void)enter_call(inst, FN_FreeInstance);    /* allowed in every state: logs the call */
    free(inst->ode_work);
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    GUARD(c, SetDebugLogging);
    if (nCategories > 0 && !categories)
        return FAIL(inst, "fmi2SetDebugLogging: categories is NULL with nCategories = %zu",
                    nCategories);
    unsigned mask = 0;
    for (size_t k = 0; k < nCategories; k++) {
        int found = -1;
        for (int j = 0; j < N_LOG_CATEGORIES; j++)
            if (categories[k] && strcmp(categories[k], LOG_CATEGORY[j]) == 0) found = j;
        if (found < 0)
            return FAIL(inst, "fmi2SetDebugLogging: unknown log category \"%s\"",
                        categories[k] ? categories[k] : "(null)");
        mask |= 1u << found;
    }
    inst->logging_on = loggingOn ? 1 : 0;
    inst->log_mask = nCategories == 0 ? ~0u : mask;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    GUARD(c, SetupExperiment);
    if (!isfinite(startTime))
        return FAIL(inst, "fmi2SetupExperiment: startTime = %g is not finite", startTime);
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return FAIL(inst, "fmi2SetupExperiment: stopTime = %g must be finite and >= startTime"
                    " = %g", stopTime, startTime);
    if (toleranceDefined && !(isfinite(tolerance) && tolerance > 0))
        return FAIL(inst, "fmi2SetupExperiment: tolerance = %g must be finite and > 0", tolerance);
    inst->start_time = startTime;
    inst->stop_time = stopTime;
    inst->stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->s.time = startTime;
    inst->s.last_successful_time = startTime;
    inst->s.values_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    GUARD(c, EnterInitializationMode);
    inst->s.machine = S_INIT;
    inst->s.values_valid = 0;
    return fmi2OK;
}

/* Range checks of the declaration, then the model's own checks and calculated values. */
static fmi2Status initialize_values(Instance *inst, const char *function)
{
    for (int k = 0; k < N_VARS; k++) {
        const int kind = VAR_INFO[k].kind;
        if ((kind == KIND_PARAMETER || kind == KIND_INPUT ||
             (kind == KIND_STATE && (VAR_INFO[k].flags & VAR_HAS_START))) &&
            !value_in_range(k, inst->s.v[k]))
            return reject_value(inst, function, k, inst->s.v[k]);
    }
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = model_initialize(inst->s.time, inst->s.v, &inst->diag);
    if (status != MODEL_OK)
        return fail_call(inst, "%s: %s", function, inst->diag.message);
    inst->s.values_valid = 0;
    const fmi2Status st = evaluate(inst, function);
    if (st != fmi2OK)
        return fail_call(inst, "%s: the initial state is not valid", function);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    GUARD(c, ExitInitializationMode);
    const fmi2Status status = initialize_values(inst, "fmi2ExitInitializationMode");
    if (status != fmi2OK) return status;
    inst->s.last_successful_time = inst->s.time;
    inst->s.machine = inst->s.type == fmi2ModelExchange ? S_EVENT : S_STEP_COMPLETE;
    inst->s.ode.h = 0.0;
    log_message(inst, fmi2OK, LOG_EVENTS, "initialized at t = %.17g", inst->s.time);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    GUARD(c, Terminate);
    inst->s.machine = S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    GUARD(c, Reset);
    const int32_t type = inst->s.type;
    memset(&inst->s, 0, sizeof inst->s);
    inst->s.magic = SNAPSHOT_MAGIC_OF_MODEL;
    inst->s.type = type;
    inst->s.machine = S_INSTANTIATED;
    inst->start_time = 0.0;
    inst->stop_time_defined = 0;
    set_start_values(inst);
    log_message(inst, fmi2OK, LOG_EVENTS, "fmi2Reset: start values restored");
    return fmi2OK;
}

/* ---- getters and setters ------------------------------------------------------------ */

static int check_vrs(Instance *inst, const char *function, const fmi2ValueReference vr[],
                     size_t nvr, const void *values)
{
    if (nvr == 0) return 1;
    if (!vr || !values) {
        fail_call(inst, "%s: vr or value is NULL with nvr = %zu", function, nvr);
        return 0;
    }
    return 1;
}

/* Values a getter returns must be consistent with the current inputs and states. */
static fmi2Status refresh_for_get(Instance *inst, const char *function)
{
    if (inst->s.machine == S_ERROR ||
        inst->s.values_valid == (VALID_DERIVATIVES | VALID_OUTPUTS)) return fmi2OK;
    if (inst->s.machine == S_INIT) {
        inst->diag.status = MODEL_OK;
        const int status = model_initialize(inst->s.time, inst->s.v, &inst->diag);
        if (status != MODEL_OK) return fail_call(inst, "%s: %s", function, inst->diag.message);
    }
    return evaluate(inst, function);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    GUARD(c, GetReal);
    if (!check_vrs(inst, "fmi2GetReal", vr, nvr, value)) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= N_VARS || VAR_INFO[vr[k]].type != TYPE_REAL)
            return FAIL(inst, "fmi2GetReal: %u is not the value reference of a Real variable",
                        vr[k]);
    }
    const fmi2Status status = nvr > 0 ? refresh_for_get(inst, "fmi2GetReal") : fmi2OK;
    if (status == fmi2Error) return status;
    for (size_t k = 0; k < nvr; k++) value[k] = inst->s.v[vr[k]];
    /* in the Error state values are not re-evaluated: never pass on a failed evaluation */
    for (size_t k = 0; k < nvr && status == fmi2OK; k++)
        if (!isfinite(value[k])) {
            log_message(inst, fmi2Discard, LOG_STATUS_DISCARD, "fmi2GetReal: %s is not finite (its "
                        "last evaluation failed)", vr_name(vr[k]));
            return fmi2Discard;
        }
    return status;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    GUARD(c, GetInteger);
    if (!check_vrs(inst, "fmi2GetInteger", vr, nvr, value)) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= N_VARS || VAR_INFO[vr[k]].type != TYPE_INTEGER)
            return FAIL(inst, "fmi2GetInteger: %u is not the value reference of an Integer "
                        "variable", vr[k]);
    }
    const fmi2Status status = nvr > 0 ? refresh_for_get(inst, "fmi2GetInteger") : fmi2OK;
    if (status == fmi2Error) return status;
    for (size_t k = 0; k < nvr; k++) value[k] = (fmi2Integer)lround(inst->s.v[vr[k]]);
    return status;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    GUARD(c, GetBoolean);
    if (!check_vrs(inst, "fmi2GetBoolean", vr, nvr, value)) return fmi2Error;
    if (nvr > 0) return FAIL(inst, "fmi2GetBoolean: %u: %s has no Boolean variables", vr[0],
                             MODEL_IDENTIFIER);
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    GUARD(c, GetString);
    if (!check_vrs(inst, "fmi2GetString", vr, nvr, value)) return fmi2Error;
    if (nvr > 0) return FAIL(inst, "fmi2GetString: %u: %s has no String variables", vr[0],
                             MODEL_IDENTIFIER);
    return fmi2OK;
}

/* Which variables fmi2SetReal may change in the current state (FMI 2.0, section 2.2.7 and
 * the state machines): parameters and start values before initialization is complete,
 * inputs at any time. */
static const char *why_not_settable(const Instance *inst, int vr)
{
    const int kind = VAR_INFO[vr].kind;
    const int before_init = inst->s.machine & (S_INSTANTIATED | S_INIT);
    switch (kind) {
    case KIND_INPUT:
        return NULL;
    case KIND_PARAMETER:
        return before_init ? NULL
                           : "is a fixed parameter: set it before fmi2ExitInitializationMode "
                             "(or after fmi2Reset)";
    case KIND_STATE:
        if (!(VAR_INFO[vr].flags & VAR_HAS_START))
            return "is a state with a calculated initial value";
        return before_init ? NULL
                           : "is a state: after initialization use fmi2SetContinuousStates "
                             "(Model Exchange) or fmi2SetFMUstate";
    case KIND_CALCULATED: return "is a calculated parameter";
    case KIND_DERIVATIVE: return "is a derivative";
    case KIND_OUTPUT: return "is an output";
    default: return "is a local variable";
    }
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    GUARD(c, SetReal);
    if (!check_vrs(inst, "fmi2SetReal", vr, nvr, value)) return fmi2Error;
    /* check everything first: a rejected call changes nothing */
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= N_VARS || VAR_INFO[vr[k]].type != TYPE_REAL)
            return FAIL(inst, "fmi2SetReal: %u is not the value reference of a Real variable",
                        vr[k]);
        const char *why = why_not_settable(inst, (int)vr[k]);
        if (why) return FAIL(inst, "fmi2SetReal: %s %s", vr_name(vr[k]), why);
        if (!value_in_range((int)vr[k], value[k]))
            return reject_value(inst, "fmi2SetReal", (int)vr[k], value[k]);
    }
    for (size_t k = 0; k < nvr; k++) {
        if (inst->s.v[vr[k]] != value[k]) inst->s.values_valid = 0;
        inst->s.v[vr[k]] = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    GUARD(c, SetInteger);
    if (!check_vrs(inst, "fmi2SetInteger", vr, nvr, value)) return fmi2Error;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= N_VARS || VAR_INFO[vr[k]].type != TYPE_INTEGER)
            return FAIL(inst, "fmi2SetInteger: %u is not the value reference of an Integer "
                        "variable", vr[k]);
        return FAIL(inst, "fmi2SetInteger: %s is an output", vr_name(vr[k]));
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    GUARD(c, SetBoolean);
    if (!check_vrs(inst, "fmi2SetBoolean", vr, nvr, value)) return fmi2Error;
    if (nvr > 0) return FAIL(inst, "fmi2SetBoolean: %u: %s has no Boolean variables", vr[0],
                             MODEL_IDENTIFIER);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    GUARD(c, SetString);
    if (!check_vrs(inst, "fmi2SetString", vr, nvr, value)) return fmi2Error;
    if (nvr > 0) return FAIL(inst, "fmi2SetString: %u: %s has no String variables", vr[0],
                             MODEL_IDENTIFIER);
    return fmi2OK;
}

/* ---- FMU state ------------------------------------------------------------------------ */

/* Every FMU state this binary handed out, process-wide (states may pass between its
 * instances). An fmi2FMUstate argument is looked up here before it is read or written: a
 * state of another model (another binary), a freed state or any other pointer is refused
 * without touching it, so no call can write past a foreign allocation or free it twice. */
static pthread_mutex_t g_states_lock = PTHREAD_MUTEX_INITIALIZER;
static Snapshot **g_states;
static size_t g_n_states, g_cap_states;

static int state_known(const void *state)
{
    int found = 0;
    pthread_mutex_lock(&g_states_lock);
    for (size_t k = 0; k < g_n_states && !found; k++) found = (const void *)g_states[k] == state;
    pthread_mutex_unlock(&g_states_lock);
    return found;
}

/* a new state (zeroed), registered; NULL when out of memory */
static Snapshot *state_new(void)
{
    Snapshot *snap = (Snapshot *)calloc(1, sizeof(Snapshot));
    if (!snap) return NULL;
    pthread_mutex_lock(&g_states_lock);
    if (g_n_states == g_cap_states) {
        const size_t cap = g_cap_states ? 2 * g_cap_states : 16;
        Snapshot **grown = (Snapshot **)realloc(g_states, cap * sizeof *grown);
        if (!grown) {
            pthread_mutex_unlock(&g_states_lock);
            free(snap);
            return NULL;
        }
        g_states = grown;
        g_cap_states = cap;
    }
    g_states[g_n_states++] = snap;
    pthread_mutex_unlock(&g_states_lock);
    return snap;
}

/* unregister and free; 0 if the pointer is not a live state of this binary */
static int state_free(void *state)
{
    int found = 0;
    pthread_mutex_lock(&g_states_lock);
    for (size_t k = 0; k < g_n_states; k++) {
        if ((void *)g_states[k] == state) {
            g_states[k] = g_states[--g_n_states];
            found = 1;
            break;
        }
    }
    pthread_mutex_unlock(&g_states_lock);
    if (found) free(state);
    return found;
}

#define NOT_OURS "is not a live FMU state of this model (another model's, freed, or not " \
                 "an FMU state)"

static int snapshot_valid(const Snapshot *s, char *why, size_t size)
{
    if (s->magic != SNAPSHOT_MAGIC_OF_MODEL) {
        snprintf(why, size, "not an FMU state of this model");
        return 0;
    }
    switch (s->machine) {
    case S_INSTANTIATED: case S_INIT: case S_EVENT: case S_CONTINUOUS: case S_STEP_COMPLETE:
    case S_STEP_FAILED: case S_TERMINATED:
        break;
    default:
        snprintf(why, size, "invalid machine state %d", (int)s->machine);
        return 0;
    }
    if (s->type != fmi2ModelExchange && s->type != fmi2CoSimulation) {
        snprintf(why, size, "invalid FMU type %d", (int)s->type);
        return 0;
    }
    if (s->machine & (s->type == fmi2ModelExchange ? (S_STEP_COMPLETE | S_STEP_FAILED)
                                                   : (S_EVENT | S_CONTINUOUS))) {
        snprintf(why, size, "machine state %s does not exist for this FMU type",
                 machine_state_name(&FMI2_MACHINE, (unsigned)s->machine));
        return 0;
    }
    if (!isfinite(s->time) || !isfinite(s->last_successful_time)) {
        snprintf(why, size, "time is not finite");
        return 0;
    }
    for (int k = 0; k < N_VARS; k++) {
        const int kind = VAR_INFO[k].kind;
        if ((kind == KIND_PARAMETER || kind == KIND_INPUT || kind == KIND_STATE) &&
            !isfinite(s->v[k])) {
            snprintf(why, size, "%s is not finite", VAR_INFO[k].name);
            return 0;
        }
        /* the setters keep these in range: a state that says otherwise was forged */
        if ((kind == KIND_PARAMETER || kind == KIND_INPUT) && !value_in_range(k, s->v[k])) {
            snprintf(why, size, "%s = %g is outside its range", VAR_INFO[k].name, s->v[k]);
            return 0;
        }
    }
    if (!isfinite(s->ode.h) || s->ode.h < 0) {
        snprintf(why, size, "invalid integrator step size");
        return 0;
    }
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    GUARD(c, GetFMUstate);
    if (!FMUstate) return FAIL(inst, "fmi2GetFMUstate: FMUstate is NULL");
    Snapshot *snap = (Snapshot *)*FMUstate;
    if (!snap) {
        snap = state_new();
        if (!snap) return FAIL(inst, "fmi2GetFMUstate: out of memory");
    } else if (!state_known(snap) || snap->magic != SNAPSHOT_MAGIC_OF_MODEL) {
        return FAIL(inst, "fmi2GetFMUstate: *FMUstate " NOT_OURS);
    }
    memcpy(snap, &inst->s, sizeof(Snapshot));
    *FMUstate = snap;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    GUARD(c, SetFMUstate);
    const Snapshot *snap = (const Snapshot *)FMUstate;
    char why[200];
    if (!snap) return FAIL(inst, "fmi2SetFMUstate: FMUstate is NULL");
    if (!state_known(snap)) return FAIL(inst, "fmi2SetFMUstate: FMUstate " NOT_OURS);
    if (!snapshot_valid(snap, why, sizeof why))
        return FAIL(inst, "fmi2SetFMUstate: %s", why);
    if (snap->type != inst->s.type)
        return FAIL(inst, "fmi2SetFMUstate: the state was taken from a %s instance",
                    snap->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    memcpy(&inst->s, snap, sizeof(Snapshot));
    inst->s.values_valid = 0;     /* re-evaluated, never taken on trust from outside */
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    GUARD(c, FreeFMUstate);
    if (!FMUstate) return FAIL(inst, "fmi2FreeFMUstate: FMUstate is NULL");
    if (*FMUstate && !state_free(*FMUstate))
        return FAIL(inst, "fmi2FreeFMUstate: *FMUstate " NOT_OURS);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialized form: a header that identifies model, format and size, a checksum, then the
 * snapshot. Every field is checked when deserializing. */
typedef struct SerialHeader {
    uint64_t magic;
    uint32_t version;
    uint32_t payload_size;
    uint64_t model_hash;
    uint64_t checksum;
} SerialHeader;

static uint64_t fnv1a(const unsigned char *data, size_t n, uint64_t h)
{
    for (size_t k = 0; k < n; k++) {
        h ^= data[k];
        h *= 0x100000001b3ull;
    }
    return h;
}

static uint64_t model_hash(void)
{
    return fnv1a((const unsigned char *)MODEL_GUID, strlen(MODEL_GUID), 0xcbf29ce484222325ull);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    GUARD(c, SerializedFMUstateSize);
    if (!FMUstate || !size) return FAIL(inst, "fmi2SerializedFMUstateSize: NULL argument");
    if (!state_known(FMUstate))
        return FAIL(inst, "fmi2SerializedFMUstateSize: FMUstate " NOT_OURS);
    *size = sizeof(SerialHeader) + sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    GUARD(c, SerializeFMUstate);
    if (!FMUstate || !serializedState) return FAIL(inst, "fmi2SerializeFMUstate: NULL argument");
    if (!state_known(FMUstate)) return FAIL(inst, "fmi2SerializeFMUstate: FMUstate " NOT_OURS);
    if (size < sizeof(SerialHeader) + sizeof(Snapshot))
        return FAIL(inst, "fmi2SerializeFMUstate: buffer of %zu bytes is too small (%zu needed)",
                    size, sizeof(SerialHeader) + sizeof(Snapshot));
    const Snapshot *snap = (const Snapshot *)FMUstate;
    if (snap->magic != SNAPSHOT_MAGIC_OF_MODEL)
        return FAIL(inst, "fmi2SerializeFMUstate: not an FMU state of this model");
    SerialHeader h;
    memset(&h, 0, sizeof h);
    h.magic = SERIAL_MAGIC;
    h.version = SERIAL_VERSION;
    h.payload_size = (uint32_t)sizeof(Snapshot);
    h.model_hash = model_hash();
    h.checksum = fnv1a((const unsigned char *)snap, sizeof(Snapshot), 0xcbf29ce484222325ull);
    memcpy(serializedState, &h, sizeof h);
    memcpy(serializedState + sizeof h, snap, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    GUARD(c, DeSerializeFMUstate);
    if (!serializedState || !FMUstate)
        return FAIL(inst, "fmi2DeSerializeFMUstate: NULL argument");
    if (size != sizeof(SerialHeader) + sizeof(Snapshot))
        return FAIL(inst, "fmi2DeSerializeFMUstate: %zu bytes given, a serialized state of %s "
                    "has %zu (truncated or not ours)", size, MODEL_IDENTIFIER,
                    sizeof(SerialHeader) + sizeof(Snapshot));
    SerialHeader h;
    memcpy(&h, serializedState, sizeof h);
    if (h.magic != SERIAL_MAGIC || h.version != SERIAL_VERSION)
        return FAIL(inst, "fmi2DeSerializeFMUstate: not a serialized spintether FMU state "
                    "(format version %u)", SERIAL_VERSION);
    if (h.model_hash != model_hash())
        return FAIL(inst, "fmi2DeSerializeFMUstate: the state belongs to another model or build "
                    "than %s (GUID %s)", MODEL_IDENTIFIER, MODEL_GUID);
    if (h.payload_size != sizeof(Snapshot))
        return FAIL(inst, "fmi2DeSerializeFMUstate: payload size %u, expected %zu",
                    h.payload_size, sizeof(Snapshot));
    Snapshot tmp;
    memcpy(&tmp, serializedState + sizeof h, sizeof tmp);
    if (fnv1a((const unsigned char *)&tmp, sizeof tmp, 0xcbf29ce484222325ull) != h.checksum)
        return FAIL(inst, "fmi2DeSerializeFMUstate: checksum mismatch (corrupted state)");
    char why[200];
    if (!snapshot_valid(&tmp, why, sizeof why))
        return FAIL(inst, "fmi2DeSerializeFMUstate: %s", why);
    Snapshot *snap = (Snapshot *)*FMUstate;
    if (!snap) {
        snap = state_new();
        if (!snap) return FAIL(inst, "fmi2DeSerializeFMUstate: out of memory");
    } else if (!state_known(snap)) {   /* never written into: it may be smaller than ours */
        return FAIL(inst, "fmi2DeSerializeFMUstate: *FMUstate " NOT_OURS);
    }
    memcpy(snap, &tmp, sizeof tmp);
    *FMUstate = snap;
    return fmi2OK;
}

/* ---- directional derivatives (exact, by complex step) ------------------------------ */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    GUARD(c, GetDirectionalDerivative);
    if ((nUnknown > 0 && (!vUnknown_ref || !dvUnknown)) || (nKnown > 0 && (!vKnown_ref || !dvKnown)))
        return FAIL(inst, "fmi2GetDirectionalDerivative: NULL array with a nonzero length");
    int need_outputs = 0;
    for (size_t k = 0; k < nUnknown; k++) {
        const unsigned vr = vUnknown_ref[k];
        if (vr >= N_VARS || VAR_INFO[vr].type != TYPE_REAL)
            return FAIL(inst, "fmi2GetDirectionalDerivative: unknown %u is not a Real variable", vr);
        const int kind = VAR_INFO[vr].kind;
        if (kind == KIND_OUTPUT || kind == KIND_LOCAL) need_outputs = 1;
        else if (kind != KIND_DERIVATIVE && kind != KIND_STATE)
            return FAIL(inst, "fmi2GetDirectionalDerivative: unknown %s must be a derivative, "
                        "state or output", VAR_INFO[vr].name);
    }
    for (size_t k = 0; k < nKnown; k++) {
        const unsigned vr = vKnown_ref[k];
        if (vr >= N_VARS || (VAR_INFO[vr].kind != KIND_STATE && VAR_INFO[vr].kind != KIND_INPUT))
            return FAIL(inst, "fmi2GetDirectionalDerivative: known %u (%s) must be a state or "
                        "an input", vr, vr_name(vr));
        if (!isfinite(dvKnown[k]))
            return FAIL(inst, "fmi2GetDirectionalDerivative: dvKnown[%zu] = %g is not finite",
                        k, dvKnown[k]);
    }
    fmi2Status status = refresh_for_get(inst, "fmi2GetDirectionalDerivative");
    if (status != fmi2OK) return status;
    for (int k = 0; k < N_VARS; k++) inst->cv[k] = inst->s.v[k];
    for (size_t k = 0; k < nKnown; k++) inst->cv[vKnown_ref[k]] += COMPLEX_STEP * dvKnown[k] * I;
    inst->diag.status = MODEL_OK;
    int st = derivatives_cplx(inst->s.time, inst->cv, &inst->diag);
    if (st == MODEL_OK && need_outputs) st = outputs_cplx(inst->s.time, inst->cv, &inst->diag);
    if (st != MODEL_OK) return model_status(inst, st, "fmi2GetDirectionalDerivative");
    for (size_t k = 0; k < nUnknown; k++) {
        const unsigned vr = vUnknown_ref[k];
        /* a state's derivative with respect to a known is the seed itself */
        dvUnknown[k] = cimag(inst->cv[vr]) / COMPLEX_STEP;
        if (!isfinite(dvUnknown[k]))
            return FAIL(inst, "fmi2GetDirectionalDerivative: d %s is not finite", vr_name(vr));
    }
    return fmi2OK;
}

/* ---- Model Exchange ------------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    GUARD(c, EnterEventMode);
    inst->s.machine = S_EVENT;
    log_message(inst, fmi2OK, LOG_EVENTS, "event mode at t = %.17g", inst->s.time);
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    GUARD(c, NewDiscreteStates);
    if (!eventInfo) return FAIL(inst, "fmi2NewDiscreteStates: eventInfo is NULL");
    /* the models have no discrete states and no time events: outputs such as slack
     * counts are functions of the continuous states */
    inst->s.values_valid = 0;
    const fmi2Status status = evaluate(inst, "fmi2NewDiscreteStates");
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    return status;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    GUARD(c, EnterContinuousTimeMode);
    inst->s.machine = S_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(c, CompletedIntegratorStep);
    if (!enterEventMode || !terminateSimulation)
        return FAIL(inst, "fmi2CompletedIntegratorStep: NULL argument");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    inst->s.last_successful_time = inst->s.time;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    GUARD(c, SetTime);
    if (!isfinite(time)) return FAIL(inst, "fmi2SetTime: time = %g is not finite", time);
    if (time != inst->s.time) inst->s.values_valid = 0;
    inst->s.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    GUARD(c, SetContinuousStates);
    if (nx != N_STATES)
        return FAIL(inst, "fmi2SetContinuousStates: nx = %zu, the model has %d states", nx, N_STATES);
    if (nx > 0 && !x) return FAIL(inst, "fmi2SetContinuousStates: x is NULL");
    for (size_t i = 0; i < nx; i++)
        if (!isfinite(x[i]))
            return FAIL(inst, "fmi2SetContinuousStates: %s = %g is not finite (state unchanged)",
                        VAR_INFO[STATE_VR[i]].name, x[i]);
    for (size_t i = 0; i < nx; i++) inst->s.v[STATE_VR[i]] = x[i];
    inst->s.values_valid = 0;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    GUARD(c, GetDerivatives);
    if (nx != N_STATES)
        return FAIL(inst, "fmi2GetDerivatives: nx = %zu, the model has %d states", nx, N_STATES);
    if (nx > 0 && !derivatives) return FAIL(inst, "fmi2GetDerivatives: derivatives is NULL");
    const fmi2Status status = evaluate_derivatives(inst, "fmi2GetDerivatives");
    if (status != fmi2OK) return status;
    for (size_t i = 0; i < nx; i++) derivatives[i] = inst->s.v[DERIVATIVE_VR[i]];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    GUARD(c, GetEventIndicators);
    if (ni != N_EVENT_INDICATORS)
        return FAIL(inst, "fmi2GetEventIndicators: ni = %zu, the model has %d event indicators",
                    ni, N_EVENT_INDICATORS);
    if (ni == 0) return fmi2OK;
    if (!eventIndicators) return FAIL(inst, "fmi2GetEventIndicators: eventIndicators is NULL");
    inst->diag.status = MODEL_OK;
    const int st = model_event_indicators(inst->s.time, inst->s.v, eventIndicators, &inst->diag);
    if (st != MODEL_OK) return model_status(inst, st, "fmi2GetEventIndicators");
    for (size_t k = 0; k < ni; k++)
        if (!isfinite(eventIndicators[k]))
            return FAIL(inst, "fmi2GetEventIndicators: indicator %zu is not finite", k);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    GUARD(c, GetContinuousStates);
    if (nx != N_STATES)
        return FAIL(inst, "fmi2GetContinuousStates: nx = %zu, the model has %d states", nx, N_STATES);
    if (nx > 0 && !x) return FAIL(inst, "fmi2GetContinuousStates: x is NULL");
    if (inst->s.machine == S_INIT) {
        const fmi2Status status = refresh_for_get(inst, "fmi2GetContinuousStates");
        if (status == fmi2Error) return status;
    }
    for (size_t i = 0; i < nx; i++) x[i] = inst->s.v[STATE_VR[i]];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    GUARD(c, GetNominalsOfContinuousStates);
    if (nx != N_STATES)
        return FAIL(inst, "fmi2GetNominalsOfContinuousStates: nx = %zu, the model has %d states",
                    nx, N_STATES);
    if (nx > 0 && !x_nominal) return FAIL(inst, "fmi2GetNominalsOfContinuousStates: NULL array");
    for (size_t i = 0; i < nx; i++) x_nominal[i] = NOMINAL[i];
    return fmi2OK;
}

/* ---- Co-Simulation -------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)order; (void)value;
    GUARD(c, SetRealInputDerivatives);
    if (nvr == 0) return fmi2OK;
    return FAIL(inst, "fmi2SetRealInputDerivatives: canInterpolateInputs is false (inputs are "
                "held constant over a communication step)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)order; (void)value;
    GUARD(c, GetRealOutputDerivatives);
    if (nvr == 0) return fmi2OK;
    return FAIL(inst, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(c, DoStep);
    const double t0 = inst->s.time;
    if (!isfinite(currentCommunicationPoint) ||
        fabs(currentCommunicationPoint - t0) > 1e-12 * fmax(1.0, fabs(t0)))
        return FAIL(inst, "fmi2DoStep: currentCommunicationPoint = %.17g differs from the "
                    "FMU's time %.17g", currentCommunicationPoint, t0);
    if (!(isfinite(communicationStepSize) && communicationStepSize > 0.0))
        return FAIL(inst, "fmi2DoStep: communicationStepSize = %g must be finite and > 0",
                    communicationStepSize);
    const double t1 = t0 + communicationStepSize;
    if (!(t1 > t0))   /* a step below the resolution of time at t0 would not advance it */
        return FAIL(inst, "fmi2DoStep: communicationStepSize = %g is below the resolution of "
                    "time at t = %.17g (spacing %g): the step would not advance time",
                    communicationStepSize, t0, nextafter(t0, INFINITY) - t0);
    if (inst->stop_time_defined && t1 > inst->stop_time * (1 + 1e-12) + 1e-12)
        return FAIL(inst, "fmi2DoStep: step to t = %.17g passes stopTime = %.17g", t1,
                    inst->stop_time);

    OdeSystem sys = {N_STATES, cs_rhs, inst, NOMINAL};
    OdeSettings set;
    set.method = CS_METHOD;
    set.rtol = inst->s.v[VR_cs_tolerance];
    set.h_max = inst->s.v[VR_cs_max_step];
    set.h_fixed = inst->s.v[VR_cs_fixed_step];
#if CS_EXTRAPOLATION
    set.columns = (int)(0.5 * inst->s.v[VR_cs_extrapolation_order]);
#else
    set.columns = 0;
#endif
    set.h_min = 1e-14 * fmax(1.0, fabs(t1));
    set.max_steps = 1000000L;     /* bounds the work of one call (seconds, not hours) */
    if (!(set.h_fixed > 0) && set.h_max > 0 &&
        communicationStepSize / set.h_max > (double)set.max_steps) {
        inst->s.machine = S_STEP_FAILED;
        log_message(inst, fmi2Discard, LOG_STATUS_DISCARD, "fmi2DoStep: a step of %g with cs_max_step"
                    " = %g needs more than %ld internal steps: use smaller communication steps"
                    " or a larger cs_max_step (state kept at t = %.17g)", communicationStepSize,
                    set.h_max, set.max_steps, t0);
        return fmi2Discard;
    }
    double *x = inst->scratch_x;
    for (int i = 0; i < N_STATES; i++) x[i] = inst->s.v[STATE_VR[i]];
    double t_reached = t0;
    char message[400] = "";
    const long steps_before = inst->s.ode.n_steps;
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = N_STATES > 0
        ? ode_integrate(&sys, &set, &inst->s.ode, t0, t1, x, inst->ode_work, &t_reached,
                        message, sizeof message)
        : ODE_OK;
    if (N_STATES == 0) t_reached = t1;
    /* why the model refused a point, kept before the state is evaluated again */
    const ModelDiag why = inst->diag;
    const char *said = why.message[0] ? why.message : "no reason given";
    for (int i = 0; i < N_STATES; i++) inst->s.v[STATE_VR[i]] = x[i];
    inst->s.time = status == ODE_OK ? t1 : t_reached;
    inst->s.values_valid = 0;     /* outputs are evaluated when a getter asks for them */
    const fmi2Status st = evaluate_derivatives(inst, "fmi2DoStep");
    if (status != ODE_OK) {
        inst->s.last_successful_time = t_reached;
        if (status == ODE_ERROR && why.status == MODEL_ERROR)
            return FAIL(inst, "fmi2DoStep: %s: %s (state kept at t = %.17g)", message, said,
                        t_reached);
        inst->s.machine = S_STEP_FAILED;
        log_message(inst, fmi2Discard, LOG_STATUS_DISCARD,
                    "fmi2DoStep: %s%s%s; the state is kept at the last accepted time t = %.17g",
                    message, why.message[0] ? "; the model: " : "", why.message, t_reached);
        return fmi2Discard;
    }
    if (st != fmi2OK) {
        inst->s.machine = st == fmi2Discard ? S_STEP_FAILED : inst->s.machine;
        return st;
    }
    inst->s.last_successful_time = t1;
    log_message(inst, fmi2OK, LOG_INTEGRATOR, "fmi2DoStep to %.17g: %ld steps (%ld in all, "
                "%ld rejected, %ld rhs), next h = %g", t1, inst->s.ode.n_steps - steps_before,
                inst->s.ode.n_steps, inst->s.ode.n_rejected, inst->s.ode.n_rhs, inst->s.ode.h);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    GUARD(c, CancelStep);
    return FAIL(inst, "fmi2CancelStep: steps are synchronous (canRunAsynchronuously is false)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    GUARD(c, GetStatus);
    (void)s;
    if (!value) return FAIL(inst, "fmi2GetStatus: value is NULL");
    /* no asynchronous steps: there is never a pending status */
    return no_status(inst, "fmi2GetStatus", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    GUARD(c, GetRealStatus);
    if (!value) return FAIL(inst, "fmi2GetRealStatus: value is NULL");
    if (s != fmi2LastSuccessfulTime) return no_status(inst, "fmi2GetRealStatus", (int)s);
    *value = inst->s.last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    GUARD(c, GetIntegerStatus);
    if (!value) return FAIL(inst, "fmi2GetIntegerStatus: value is NULL");
    return no_status(inst, "fmi2GetIntegerStatus", (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    GUARD(c, GetBooleanStatus);
    if (!value) return FAIL(inst, "fmi2GetBooleanStatus: value is NULL");
    if (s != fmi2Terminated) return no_status(inst, "fmi2GetBooleanStatus", (int)s);
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    GUARD(c, GetStringStatus);
    if (!value) return FAIL(inst, "fmi2GetStringStatus: value is NULL");
    return no_status(inst, "fmi2GetStringStatus", (int)s);
}
