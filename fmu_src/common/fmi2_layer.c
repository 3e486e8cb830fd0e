/* The FMI 2.0 layer shared by every model: the fmi2* entry points and the FMI 2.0 state
 * machine, mapped onto the instance of fmu_instance.c (values, evaluation, FMU state,
 * integrators: written once for every FMI version).
 *
 * A model supplies model.c (see fmu_src/README.md) and config.h (generated). This file
 * knows nothing of any model's physics. */

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#include "fmu_instance.h"

/* ---- the state machine of FMI 2.0 (figures 6 and 7 of the standard) ---------------- */

#define S_STEP_COMPLETE S_STEP     /* CS */

static const char *const STATE_NAME[] = {"Instantiated", "InitializationMode", "EventMode",
                                         "ContinuousTimeMode", "StepComplete", "StepFailed",
                                         "Terminated", "Error", "Fatal"};
static const char *const INTERFACE_NAME[] = {"Model Exchange", "Co-Simulation"};
_Static_assert((int)fmi2ModelExchange == (int)IF_MODEL_EXCHANGE &&
               (int)fmi2CoSimulation == (int)IF_CO_SIMULATION,
               "the interface numbers index INTERFACE_NAME and EntryRule.allowed");
_Static_assert(fmi2OK == (int)ST_OK && fmi2Discard == (int)ST_DISCARD &&
               fmi2Error == (int)ST_ERROR && fmi2Fatal == (int)ST_FATAL,
               "fmi2Status numbers the statuses as the instance does");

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

/* ---- logging -------------------------------------------------------------------------- */

/* The logger treats its message as a printf format, but some importers (FMPy) print it
 * without formatting: pass the finished text with any '%' doubled. */
static void emit(const Instance *inst, Status status, const char *category, const char *text)
{
    char escaped[2048];
    size_t j = 0;
    for (size_t k = 0; text[k] && j + 2 < sizeof escaped; k++) {
        if (text[k] == '%') escaped[j++] = '%';
        escaped[j++] = text[k];
    }
    escaped[j] = '\0';
    ((fmi2CallbackLogger)inst->logger)(inst->environment, inst->name, (fmi2Status)status,
                                       category, escaped);
}

static const InstanceLayer FMI2_LAYER = {
    &FMI2_MACHINE, emit,
    {S_INSTANTIATED | S_INIT | S_EVENT | S_CONTINUOUS | S_TERMINATED,
     S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_STEP_FAILED | S_TERMINATED},
    0, "Real", "Integer",
    "before fmi2ExitInitializationMode (or after fmi2Reset)",
    "fmi2SetContinuousStates (Model Exchange) or fmi2SetFMUstate"};

#define FAIL(inst, ...) ((fmi2Status)instance_fail(inst, __VA_ARGS__))

/* The guard every entry point with an instance passes first: logs the call and refuses it,
 * with fmi2Error and a message, where ENTRY_RULES does not allow it for the instance's
 * interface and state (fmu_instance.c: instance_enter). A refusal enters the Error state
 * (Fatal stays Fatal). NAME is the entry point's name for the messages of the call. */
#define GUARD(c, fn)                                                    \
    Instance *inst = (Instance *)(c);                                    \
    if (!inst) return fmi2Error;                                         \
    if (!instance_enter(inst, FN_##fn)) return fmi2Error;                \
    const char *const NAME = ENTRY_RULES[FN_##fn].name;                  \
    (void)NAME

/* A status that an instance without asynchronous steps cannot give (fmi2Discard). */
static fmi2Status no_status(Instance *inst, const char *function, int kind)
{
    instance_log(inst, ST_DISCARD, LOG_STATUS_DISCARD, "%s: status kind %d is not available "
                 "(steps are synchronous; only fmi2LastSuccessfulTime and fmi2Terminated are "
                 "given)", function, kind);
    return fmi2Discard;
}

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
    const char *error = instance_category(LOG_STATUS_ERROR);
    if (!functions || !logger) return NULL;   /* the standard requires a logger */
    if (!instanceName || !*instanceName) {
        logger(env, name, fmi2Error, error,
               "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        logger(env, name, fmi2Error, error,
               "fmi2Instantiate: fmuType is neither fmi2ModelExchange (0) nor "
               "fmi2CoSimulation (1)");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        logger(env, name, fmi2Error, error,
               "fmi2Instantiate: the GUID does not match this binary's " MODEL_GUID
               " (the modelDescription.xml belongs to another build)");
        return NULL;
    }
    Instance *inst = instance_new(&FMI2_LAYER, instanceName, (int)fmuType, env,
                                  (void (*)(void))logger, loggingOn);
    if (!inst) {
        logger(env, name, fmi2Error, error, "fmi2Instantiate: out of memory");
        return NULL;
    }
    instance_log(inst, ST_OK, LOG_EVENTS, "fmi2Instantiate: %s as %s", MODEL_IDENTIFIER,
                 INTERFACE_NAME[fmuType]);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    if (!inst) return;
    (void)instance_enter(inst, FN_FreeInstance);    /* allowed in every state: logs the call */
    instance_free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    GUARD(c, SetDebugLogging);
    return (fmi2Status)instance_set_debug_logging(inst, NAME, loggingOn, nCategories,
                                                  categories);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    GUARD(c, SetupExperiment);
    return (fmi2Status)instance_setup(inst, NAME, toleranceDefined, tolerance, startTime,
                                      stopTimeDefined, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    GUARD(c, EnterInitializationMode);
    instance_enter_initialization(inst);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    GUARD(c, ExitInitializationMode);
    return (fmi2Status)instance_exit_initialization(inst, NAME);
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
    instance_reset(inst, NAME);
    return fmi2OK;
}

/* ---- getters and setters ------------------------------------------------------------ */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    GUARD(c, GetReal);
    return (fmi2Status)instance_get_real(inst, NAME, vr, nvr, value);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    GUARD(c, GetInteger);
    _Static_assert(sizeof(fmi2Integer) == sizeof(int32_t), "fmi2Integer is 32 bits");
    return (fmi2Status)instance_get_integer(inst, NAME, vr, nvr, (int32_t *)value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    GUARD(c, GetBoolean);
    return (fmi2Status)instance_no_variables(inst, NAME, "Boolean", vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    GUARD(c, GetString);
    return (fmi2Status)instance_no_variables(inst, NAME, "String", vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    GUARD(c, SetReal);
    return (fmi2Status)instance_set_real(inst, NAME, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    GUARD(c, SetInteger);
    return (fmi2Status)instance_set_integer(inst, NAME, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    GUARD(c, SetBoolean);
    return (fmi2Status)instance_no_variables(inst, NAME, "Boolean", vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    GUARD(c, SetString);
    return (fmi2Status)instance_no_variables(inst, NAME, "String", vr, nvr, value);
}

/* ---- FMU state ------------------------------------------------------------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    GUARD(c, GetFMUstate);
    return (fmi2Status)instance_get_state(inst, NAME, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    GUARD(c, SetFMUstate);
    return (fmi2Status)instance_set_state(inst, NAME, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    GUARD(c, FreeFMUstate);
    return (fmi2Status)instance_free_state(inst, NAME, FMUstate);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    GUARD(c, SerializedFMUstateSize);
    return (fmi2Status)instance_serialized_size(inst, NAME, FMUstate, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    GUARD(c, SerializeFMUstate);
    return (fmi2Status)instance_serialize(inst, NAME, FMUstate,
                                          (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    GUARD(c, DeSerializeFMUstate);
    return (fmi2Status)instance_deserialize(inst, NAME, (const unsigned char *)serializedState,
                                            size, FMUstate);
}

/* ---- directional derivatives (exact, by complex step) ------------------------------ */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    GUARD(c, GetDirectionalDerivative);
    return (fmi2Status)instance_directional_derivative(inst, NAME, vUnknown_ref, nUnknown,
                                                       vKnown_ref, nKnown, dvKnown, dvUnknown);
}

/* ---- Model Exchange ------------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    GUARD(c, EnterEventMode);
    inst->s.machine = S_EVENT;
    instance_log(inst, ST_OK, LOG_EVENTS, "event mode at t = %.17g", inst->s.time);
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    GUARD(c, NewDiscreteStates);
    if (!eventInfo) return FAIL(inst, "%s: eventInfo is NULL", NAME);
    const fmi2Status status = (fmi2Status)instance_update_discrete_states(inst, NAME);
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
        return FAIL(inst, "%s: NULL argument", NAME);
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    instance_completed_integrator_step(inst);
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    GUARD(c, SetTime);
    return (fmi2Status)instance_set_time(inst, NAME, time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    GUARD(c, SetContinuousStates);
    return (fmi2Status)instance_set_states(inst, NAME, x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    GUARD(c, GetDerivatives);
    return (fmi2Status)instance_get_derivatives(inst, NAME, derivatives, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    GUARD(c, GetEventIndicators);
    return (fmi2Status)instance_get_event_indicators(inst, NAME, eventIndicators, ni);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    GUARD(c, GetContinuousStates);
    return (fmi2Status)instance_get_states(inst, NAME, x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    GUARD(c, GetNominalsOfContinuousStates);
    return (fmi2Status)instance_get_nominals(inst, NAME, x_nominal, nx);
}

/* ---- Co-Simulation -------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)order; (void)value;
    GUARD(c, SetRealInputDerivatives);
    if (nvr == 0) return fmi2OK;
    return FAIL(inst, "%s: canInterpolateInputs is false (inputs are held constant over a "
                "communication step)", NAME);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)order; (void)value;
    GUARD(c, GetRealOutputDerivatives);
    if (nvr == 0) return fmi2OK;
    return FAIL(inst, "%s: maxOutputDerivativeOrder is 0", NAME);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(c, DoStep);
    double reached;
    return (fmi2Status)instance_do_step(inst, NAME, currentCommunicationPoint,
                                        communicationStepSize, &reached);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    GUARD(c, CancelStep);
    return FAIL(inst, "%s: steps are synchronous (canRunAsynchronuously is false)", NAME);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    GUARD(c, GetStatus);
    (void)s;
    if (!value) return FAIL(inst, "%s: value is NULL", NAME);
    /* no asynchronous steps: there is never a pending status */
    return no_status(inst, NAME, (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    GUARD(c, GetRealStatus);
    if (!value) return FAIL(inst, "%s: value is NULL", NAME);
    if (s != fmi2LastSuccessfulTime) return no_status(inst, NAME, (int)s);
    *value = inst->s.last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    GUARD(c, GetIntegerStatus);
    if (!value) return FAIL(inst, "%s: value is NULL", NAME);
    return no_status(inst, NAME, (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    GUARD(c, GetBooleanStatus);
    if (!value) return FAIL(inst, "%s: value is NULL", NAME);
    if (s != fmi2Terminated) return no_status(inst, NAME, (int)s);
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    GUARD(c, GetStringStatus);
    if (!value) return FAIL(inst, "%s: value is NULL", NAME);
    return no_status(inst, NAME, (int)s);
}
