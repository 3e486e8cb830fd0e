/* The FMI 3.0 layer shared by every model: the fmi3* entry points of Model Exchange and
 * Co-Simulation and the FMI 3.0 state machine (sections 2.3, 3.2 and 4.2 of the standard),
 * mapped onto the instance of fmu_instance.c (values, evaluation, FMU state, integrators:
 * written once for every FMI version), so the FMI 2.0 and 3.0 FMUs of a model compute the
 * same numbers.
 *
 * What FMI 3.0 adds over the FMI 2.0 layer: the independent variable `time` (value
 * reference N_VARS) and the event indicators as Float64 variables (N_VARS + 1 + k), the
 * arrays of values (nValues), adjoint derivatives (from the directional ones), and a
 * discarded Co-Simulation step that leaves the FMU as it was before the call. An error
 * leaves the instance in Terminated (section 2.3.1): getters, fmi3Reset, FMU states.
 * Scheduled Execution, clocks, structural parameters, event mode in Co-Simulation and
 * intermediate updates are not offered (the models have none of them). */

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmi3Functions.h"

#include "fmu_instance.h"

/* ---- the state machine of FMI 3.0 --------------------------------------------------- */

/* Error is the standard's Terminated entered by an error: it bears that name. */
static const char *const STATE_NAME[] = {
    "Instantiated", "InitializationMode", "EventMode", "ContinuousTimeMode", "StepMode",
    "StepDiscarded", "Terminated", "Terminated", "Fatal", "ConfigurationMode",
    "ReconfigurationMode", "ClockActivationMode"};
#define S_CLOCK_ACTIVATION (1 << S_N_STATES)   /* Scheduled Execution: never entered */
static const char *const INTERFACE_NAME[] = {"Model Exchange", "Co-Simulation",
                                             "Scheduled Execution"};
_Static_assert(fmi3OK == (int)ST_OK && fmi3Discard == (int)ST_DISCARD &&
               fmi3Error == (int)ST_ERROR && fmi3Fatal == (int)ST_FATAL,
               "fmi3Status numbers the statuses as the instance does");

/* the states of each interface, and groups of them that many rows share */
#define TERMINATED (S_TERMINATED | S_ERROR)
#define CONFIGURING (S_CONFIGURATION | S_RECONFIGURATION)
/* the super state FMU State Settable (section 2.3.1) */
#define SETTABLE (S_INSTANTIATED | S_INIT | S_EVENT | S_CONTINUOUS | S_STEP | TERMINATED | \
                  CONFIGURING)
#define ME_GET (S_INIT | S_EVENT | S_CONTINUOUS | TERMINATED)
#define CS_GET (S_INIT | S_STEP | TERMINATED)
#define ME_SET (S_INSTANTIATED | S_INIT | S_EVENT | S_CONTINUOUS | CONFIGURING)
#define CS_SET (S_INSTANTIATED | S_INIT | S_STEP | CONFIGURING)
#define CLOCKS (S_INIT | S_EVENT)   /* intervals and shifts: no instance has clocks */
#define CS_EVENT_MODE S_EVENT       /* never entered by Co-Simulation (hasEventMode = false) */
#define NONE 0u    /* not a function of this interface */

/* Where the FMI 3.0 state machine allows each entry point that takes an instance: one row
 * per entry point, the Model Exchange, Co-Simulation and Scheduled Execution states.
 * fmi3GetVersion and the fmi3Instantiate* functions have no instance, hence no state.
 * Event Mode of Co-Simulation (hasEventMode = false) is never entered: the rows that need
 * it name it, so such a call is refused as not allowed in Step Mode. */
#define FMI3_ENTRY_POINTS(X)                                                                   \
    /* entry point                  Model Exchange      Co-Simulation       Sched. Exec. */    \
    X(FreeInstance,                 SETTABLE | S_FATAL, SETTABLE | S_FATAL, NONE)              \
    X(SetDebugLogging,              SETTABLE,           SETTABLE,           NONE)              \
    X(EnterInitializationMode,      S_INSTANTIATED,     S_INSTANTIATED,     NONE)              \
    X(ExitInitializationMode,       S_INIT,             S_INIT,             NONE)              \
    X(EnterEventMode,               S_CONTINUOUS,       CS_EVENT_MODE,      NONE)              \
    X(Terminate,                    S_EVENT | S_CONTINUOUS, S_STEP,         NONE)              \
    X(Reset,                        SETTABLE,           SETTABLE,           NONE)              \
    X(GetFloat32,                   ME_GET,             CS_GET,             NONE)              \
    X(GetFloat64,                   ME_GET,             CS_GET,             NONE)              \
    X(GetInt8,                      ME_GET,             CS_GET,             NONE)              \
    X(GetUInt8,                     ME_GET,             CS_GET,             NONE)              \
    X(GetInt16,                     ME_GET,             CS_GET,             NONE)              \
    X(GetUInt16,                    ME_GET,             CS_GET,             NONE)              \
    X(GetInt32,                     ME_GET,             CS_GET,             NONE)              \
    X(GetUInt32,                    ME_GET,             CS_GET,             NONE)              \
    X(GetInt64,                     ME_GET,             CS_GET,             NONE)              \
    X(GetUInt64,                    ME_GET,             CS_GET,             NONE)              \
    X(GetBoolean,                   ME_GET,             CS_GET,             NONE)              \
    X(GetString,                    ME_GET,             CS_GET,             NONE)              \
    X(GetBinary,                    ME_GET,             CS_GET,             NONE)              \
    X(GetClock,                     S_EVENT,            CS_EVENT_MODE,      NONE)              \
    X(SetFloat32,                   ME_SET,             CS_SET,             NONE)              \
    X(SetFloat64,                   ME_SET,             CS_SET,             NONE)              \
    X(SetInt8,                      ME_SET,             CS_SET,             NONE)              \
    X(SetUInt8,                     ME_SET,             CS_SET,             NONE)              \
    X(SetInt16,                     ME_SET,             CS_SET,             NONE)              \
    X(SetUInt16,                    ME_SET,             CS_SET,             NONE)              \
    X(SetInt32,                     ME_SET,             CS_SET,             NONE)              \
    X(SetUInt32,                    ME_SET,             CS_SET,             NONE)              \
    X(SetInt64,                     ME_SET,             CS_SET,             NONE)              \
    X(SetUInt64,                    ME_SET,             CS_SET,             NONE)              \
    X(SetBoolean,                   ME_SET,             CS_SET,             NONE)              \
    X(SetString,                    ME_SET,             CS_SET,             NONE)              \
    X(SetBinary,                    ME_SET,             CS_SET,             NONE)              \
    X(SetClock,                     S_EVENT,            CS_EVENT_MODE,      NONE)              \
    X(GetNumberOfVariableDependencies, SETTABLE,        SETTABLE,           NONE)              \
    X(GetVariableDependencies,      SETTABLE,           SETTABLE,           NONE)              \
    X(GetFMUState,                  SETTABLE,           SETTABLE,           NONE)              \
    X(SetFMUState,                  SETTABLE,           SETTABLE,           NONE)              \
    X(FreeFMUState,                 SETTABLE,           SETTABLE,           NONE)              \
    X(SerializedFMUStateSize,       SETTABLE,           SETTABLE,           NONE)              \
    X(SerializeFMUState,            SETTABLE,           SETTABLE,           NONE)              \
    X(DeserializeFMUState,          SETTABLE,           SETTABLE,           NONE)              \
    X(GetDirectionalDerivative,     ME_GET,             CS_GET,             NONE)              \
    X(GetAdjointDerivative,         ME_GET,             CS_GET,             NONE)              \
    X(EnterConfigurationMode,       S_INSTANTIATED | S_EVENT, S_INSTANTIATED | S_STEP, NONE)   \
    X(ExitConfigurationMode,        CONFIGURING,        CONFIGURING,        NONE)              \
    X(GetIntervalDecimal,           CLOCKS,             CLOCKS,             NONE)              \
    X(GetIntervalFraction,          CLOCKS,             CLOCKS,             NONE)              \
    X(GetShiftDecimal,              CLOCKS,             CLOCKS,             NONE)              \
    X(GetShiftFraction,             CLOCKS,             CLOCKS,             NONE)              \
    X(SetIntervalDecimal,           CLOCKS,             CLOCKS,             NONE)              \
    X(SetIntervalFraction,          CLOCKS,             CLOCKS,             NONE)              \
    X(SetShiftDecimal,              CLOCKS,             CLOCKS,             NONE)              \
    X(SetShiftFraction,             CLOCKS,             CLOCKS,             NONE)              \
    X(EvaluateDiscreteStates,       S_EVENT,            CS_EVENT_MODE,      NONE)              \
    X(UpdateDiscreteStates,         S_EVENT,            CS_EVENT_MODE,      NONE)              \
    X(EnterContinuousTimeMode,      S_EVENT,            NONE,               NONE)              \
    X(CompletedIntegratorStep,      S_CONTINUOUS,       NONE,               NONE)              \
    X(SetTime,                      S_EVENT | S_CONTINUOUS, NONE,           NONE)              \
    X(SetContinuousStates,          S_CONTINUOUS,       NONE,               NONE)              \
    X(GetContinuousStateDerivatives, ME_GET,            NONE,               NONE)              \
    X(GetEventIndicators,           ME_GET,             NONE,               NONE)              \
    X(GetContinuousStates,          ME_GET,             NONE,               NONE)              \
    X(GetNominalsOfContinuousStates, ME_GET,            NONE,               NONE)              \
    X(GetNumberOfEventIndicators,   SETTABLE,           NONE,               NONE)              \
    X(GetNumberOfContinuousStates,  SETTABLE,           NONE,               NONE)              \
    X(EnterStepMode,                NONE,               CS_EVENT_MODE,      NONE)              \
    X(GetOutputDerivatives,         NONE,               S_STEP | TERMINATED, NONE)             \
    X(DoStep,                       NONE,               S_STEP,             NONE)              \
    X(ActivateModelPartition,       NONE,               NONE,               S_CLOCK_ACTIVATION)

#define ENTRY_NUMBER(name, me, cs, se) FN_##name,
#define ENTRY_RULE(name, me, cs, se) {"fmi3" #name, {(me), (cs), (se)}},
enum { FMI3_ENTRY_POINTS(ENTRY_NUMBER) N_ENTRY_POINTS };
static const EntryRule ENTRY_RULES[N_ENTRY_POINTS] = {FMI3_ENTRY_POINTS(ENTRY_RULE)};
#undef ENTRY_NUMBER
#undef ENTRY_RULE

static const Machine FMI3_MACHINE = {ENTRY_RULES, N_ENTRY_POINTS, STATE_NAME,
                                     (int)(sizeof STATE_NAME / sizeof STATE_NAME[0]),
                                     INTERFACE_NAME, 3};

/* ---- logging ------------------------------------------------------------------------ */

/* FMI 3.0 passes the finished text (not a format). */
static void emit(const Instance *inst, Status status, const char *category, const char *text)
{
    ((fmi3LogMessageCallback)inst->logger)(inst->environment, (fmi3Status)status, category,
                                           text);
}

static const InstanceLayer FMI3_LAYER = {
    &FMI3_MACHINE, emit,
    {S_INSTANTIATED | S_INIT | S_EVENT | S_CONTINUOUS | TERMINATED,
     S_INSTANTIATED | S_INIT | S_STEP | TERMINATED},
    1, "Float64", "Int32",
    "before fmi3ExitInitializationMode (or after fmi3Reset)",
    "fmi3SetContinuousStates (Model Exchange) or fmi3SetFMUState"};

#define FAIL(inst, ...) ((fmi3Status)instance_fail(inst, __VA_ARGS__))

/* The guard every entry point with an instance passes first (fmu_instance.c:
 * instance_enter, with the table above). NAME is the entry point's name for messages. */
#define GUARD(c, fn)                                                    \
    Instance *inst = (Instance *)(c);                                    \
    if (!inst) return fmi3Error;                                         \
    if (!instance_enter(inst, FN_##fn)) return fmi3Error;                \
    const char *const NAME = ENTRY_RULES[FN_##fn].name;                  \
    (void)NAME

/* ---- the variables FMI 3.0 adds: time and the event indicators ---------------------- */

enum { VR_TIME = N_VARS, VR_FIRST_INDICATOR = N_VARS + 1,
       VR_END = N_VARS + 1 + N_EVENT_INDICATORS };

/* The scalar variables of a getter or setter: nValues must match. */
static int scalars(Instance *inst, const char *fn, size_t nvr, size_t n_values)
{
    if (n_values == nvr) return 1;
    instance_fail(inst, "%s: nValues = %zu for %zu value references: every variable of %s is "
                  "a scalar", fn, n_values, nvr, MODEL_IDENTIFIER);
    return 0;
}

/* fmi3GetFloat64 of the model's variables, of time and of the event indicators. */
static fmi3Status get_float64(Instance *inst, const char *fn, const fmi3ValueReference vr[],
                              size_t nvr, fmi3Float64 values[])
{
    size_t k = 0;
    Status worst = ST_OK;
    while (k < nvr) {
        size_t n = 0;     /* a run of the model's own variables: one call */
        while (k + n < nvr && vr[k + n] < VR_TIME) n++;
        if (n > 0) {
            const Status st = instance_get_real(inst, fn, vr + k, n, values + k);
            if (st > worst) worst = st;
            if (st >= ST_ERROR) return (fmi3Status)st;
            k += n;
            continue;
        }
        if (vr[k] == VR_TIME) {
            values[k] = inst->s.time;
        } else if (vr[k] < VR_END) {
            double z[N_EVENT_INDICATORS > 0 ? N_EVENT_INDICATORS : 1];
            const Status st = instance_get_event_indicators(inst, fn, z, N_EVENT_INDICATORS);
            if (st != ST_OK) return (fmi3Status)st;
            values[k] = z[vr[k] - VR_FIRST_INDICATOR];
        } else {
            return FAIL(inst, "%s: %u is not the value reference of a Float64 variable", fn,
                        vr[k]);
        }
        k++;
    }
    return (fmi3Status)worst;
}

/* ---- instantiation ---------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

static fmi3Instance instantiate(fmi3String instanceName, int type, fmi3String token,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback logger,
                                fmi3Boolean loggingOn, const char *fn)
{
    const char *error = instance_category(LOG_STATUS_ERROR);
    char why[300] = "";
    if (!instanceName || !*instanceName)
        snprintf(why, sizeof why, "%s: instanceName must be a non-empty string", fn);
    else if (!token || strcmp(token, MODEL_GUID) != 0)
        snprintf(why, sizeof why, "%s: the instantiationToken does not match this binary's "
                 MODEL_GUID " (the modelDescription.xml belongs to another build)", fn);
    if (why[0]) {
        if (logger) logger(env, fmi3Error, error, why);
        return NULL;
    }
    Instance *inst = instance_new(&FMI3_LAYER, instanceName, type, env,
                                  (void (*)(void))logger, loggingOn);
    if (!inst) {
        if (logger) logger(env, fmi3Error, error, "fmi3Instantiate: out of memory");
        return NULL;
    }
    instance_log(inst, ST_OK, LOG_EVENTS, "%s: %s as %s", fn, MODEL_IDENTIFIER,
                 INTERFACE_NAME[type]);
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)resourcePath;
    (void)visible;
    return instantiate(instanceName, IF_MODEL_EXCHANGE, instantiationToken, instanceEnvironment,
                       logMessage, loggingOn, "fmi3InstantiateModelExchange");
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;     /* the FMU never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    const char *fn = "fmi3InstantiateCoSimulation";
    const char *refusal = eventModeUsed
        ? "fmi3InstantiateCoSimulation: eventModeUsed is true, but hasEventMode is false "
          "(the model has no events)"
        : nRequiredIntermediateVariables > 0
        ? "fmi3InstantiateCoSimulation: intermediate variables were requested, but "
          "providesIntermediateUpdate is false"
        : NULL;
    if (refusal) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, instance_category(LOG_STATUS_ERROR),
                       refusal);
        return NULL;
    }
    return instantiate(instanceName, IF_CO_SIMULATION, instantiationToken, instanceEnvironment,
                       logMessage, loggingOn, fn);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, instance_category(LOG_STATUS_ERROR),
                   "fmi3InstantiateScheduledExecution: " MODEL_IDENTIFIER " has no "
                   "<ScheduledExecution> interface (no clocks, no model partitions)");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *inst = (Instance *)instance;
    if (!inst) return;
    (void)instance_enter(inst, FN_FreeInstance);    /* allowed in every state: logs the call */
    instance_free(inst);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    GUARD(instance, SetDebugLogging);
    return (fmi3Status)instance_set_debug_logging(inst, NAME, loggingOn, nCategories,
                                                  categories);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    GUARD(instance, EnterInitializationMode);
    const Status st = instance_setup(inst, NAME, toleranceDefined, tolerance, startTime,
                                     stopTimeDefined, stopTime);
    if (st != ST_OK) return (fmi3Status)st;
    instance_enter_initialization(inst);
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    GUARD(instance, ExitInitializationMode);
    return (fmi3Status)instance_exit_initialization(inst, NAME);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    GUARD(instance, EnterEventMode);
    inst->s.machine = S_EVENT;
    instance_log(inst, ST_OK, LOG_EVENTS, "event mode at t = %.17g", inst->s.time);
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    GUARD(instance, Terminate);
    inst->s.machine = S_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    GUARD(instance, Reset);
    instance_reset(inst, NAME);
    return fmi3OK;
}

/* ---- getters and setters ------------------------------------------------------------ */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    GUARD(instance, GetFloat64);
    if (!scalars(inst, NAME, nValueReferences, nValues)) return fmi3Error;
    if (nValueReferences > 0 && (!valueReferences || !values))
        return FAIL(inst, "%s: valueReferences or values is NULL with nValueReferences = %zu",
                    NAME, nValueReferences);
    return get_float64(inst, NAME, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    GUARD(instance, SetFloat64);
    if (!scalars(inst, NAME, nValueReferences, nValues)) return fmi3Error;
    for (size_t k = 0; k < nValueReferences && valueReferences; k++)
        if (valueReferences[k] >= VR_TIME && valueReferences[k] < VR_END)
            return FAIL(inst, "%s: %s", NAME, valueReferences[k] == VR_TIME
                        ? "time is the independent variable: it cannot be set"
                        : "an event indicator cannot be set");
    return (fmi3Status)instance_set_real(inst, NAME, valueReferences, nValueReferences, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues)
{
    GUARD(instance, GetInt32);
    if (!scalars(inst, NAME, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)instance_get_integer(inst, NAME, valueReferences, nValueReferences,
                                            values);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues)
{
    GUARD(instance, SetInt32);
    if (!scalars(inst, NAME, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)instance_set_integer(inst, NAME, valueReferences, nValueReferences,
                                            values);
}

/* The types the models have no variables of: only empty calls succeed. */
#define NO_VARIABLES(Fn, Type, ValueType)                                                    \
    fmi3Status fmi3##Fn(fmi3Instance instance, const fmi3ValueReference valueReferences[],  \
                        size_t nValueReferences, ValueType values[], size_t nValues)         \
    {                                                                                        \
        GUARD(instance, Fn);                                                                 \
        if (!scalars(inst, NAME, nValueReferences, nValues)) return fmi3Error;               \
        return (fmi3Status)instance_no_variables(inst, NAME, Type, valueReferences,          \
                                                 nValueReferences, values);                  \
    }
NO_VARIABLES(GetFloat32, "Float32", fmi3Float32)
NO_VARIABLES(GetInt8, "Int8", fmi3Int8)
NO_VARIABLES(GetUInt8, "UInt8", fmi3UInt8)
NO_VARIABLES(GetInt16, "Int16", fmi3Int16)
NO_VARIABLES(GetUInt16, "UInt16", fmi3UInt16)
NO_VARIABLES(GetUInt32, "UInt32", fmi3UInt32)
NO_VARIABLES(GetInt64, "Int64", fmi3Int64)
NO_VARIABLES(GetUInt64, "UInt64", fmi3UInt64)
NO_VARIABLES(GetBoolean, "Boolean", fmi3Boolean)
NO_VARIABLES(GetString, "String", fmi3String)
NO_VARIABLES(SetFloat32, "Float32", const fmi3Float32)
NO_VARIABLES(SetInt8, "Int8", const fmi3Int8)
NO_VARIABLES(SetUInt8, "UInt8", const fmi3UInt8)
NO_VARIABLES(SetInt16, "Int16", const fmi3Int16)
NO_VARIABLES(SetUInt16, "UInt16", const fmi3UInt16)
NO_VARIABLES(SetUInt32, "UInt32", const fmi3UInt32)
NO_VARIABLES(SetInt64, "Int64", const fmi3Int64)
NO_VARIABLES(SetUInt64, "UInt64", const fmi3UInt64)
NO_VARIABLES(SetBoolean, "Boolean", const fmi3Boolean)
NO_VARIABLES(SetString, "String", const fmi3String)
#undef NO_VARIABLES

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    (void)valueSizes;
    GUARD(instance, GetBinary);
    if (!scalars(inst, NAME, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)instance_no_variables(inst, NAME, "Binary", valueReferences,
                                             nValueReferences, values);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    GUARD(instance, SetBinary);
    if (!scalars(inst, NAME, nValueReferences, nValues)) return fmi3Error;
    return (fmi3Status)instance_no_variables(inst, NAME, "Binary", valueReferences,
                                             nValueReferences, values);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    GUARD(instance, GetClock);
    return (fmi3Status)instance_no_variables(inst, NAME, "Clock", valueReferences,
                                             nValueReferences, values);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    GUARD(instance, SetClock);
    return (fmi3Status)instance_no_variables(inst, NAME, "Clock", valueReferences,
                                             nValueReferences, values);
}

/* ---- dependencies: in modelDescription.xml, not per element -------------------------- */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    GUARD(instance, GetNumberOfVariableDependencies);
    return FAIL(inst, "%s: providesPerElementDependencies is false (the dependencies are in "
                "the <ModelStructure> of modelDescription.xml)", NAME);
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    GUARD(instance, GetVariableDependencies);
    return FAIL(inst, "%s: providesPerElementDependencies is false (the dependencies are in "
                "the <ModelStructure> of modelDescription.xml)", NAME);
}

/* ---- FMU state ------------------------------------------------------------------------ */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    GUARD(instance, GetFMUState);
    return (fmi3Status)instance_get_state(inst, NAME, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    GUARD(instance, SetFMUState);
    return (fmi3Status)instance_set_state(inst, NAME, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    GUARD(instance, FreeFMUState);
    return (fmi3Status)instance_free_state(inst, NAME, FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    GUARD(instance, SerializedFMUStateSize);
    return (fmi3Status)instance_serialized_size(inst, NAME, FMUState, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    GUARD(instance, SerializeFMUState);
    return (fmi3Status)instance_serialize(inst, NAME, FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    GUARD(instance, DeserializeFMUState);
    return (fmi3Status)instance_deserialize(inst, NAME, serializedState, size, FMUState);
}

/* ---- directional and adjoint derivatives (exact, by complex step) -------------------- */

static int derivative_sizes(Instance *inst, const char *fn, size_t n_unknowns, size_t n_knowns,
                            size_t n_seed, size_t n_sensitivity, int adjoint)
{
    const size_t seeds = adjoint ? n_unknowns : n_knowns;
    const size_t results = adjoint ? n_knowns : n_unknowns;
    if (n_seed == seeds && n_sensitivity == results) return 1;
    instance_fail(inst, "%s: nSeed = %zu and nSensitivity = %zu, expected %zu and %zu (the "
                  "number of %s and of %s: every variable is a scalar)", fn, n_seed,
                  n_sensitivity, seeds, results, adjoint ? "unknowns" : "knowns",
                  adjoint ? "knowns" : "unknowns");
    return 0;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    GUARD(instance, GetDirectionalDerivative);
    if (!derivative_sizes(inst, NAME, nUnknowns, nKnowns, nSeed, nSensitivity, 0))
        return fmi3Error;
    return (fmi3Status)instance_directional_derivative(inst, NAME, unknowns, nUnknowns, knowns,
                                                       nKnowns, seed, sensitivity);
}

/* sensitivity_j = sum_i seed_i d unknown_i / d known_j: one directional derivative (one
 * complex evaluation of the model) per known. */
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    GUARD(instance, GetAdjointDerivative);
    if (!derivative_sizes(inst, NAME, nUnknowns, nKnowns, nSeed, nSensitivity, 1))
        return fmi3Error;
    if ((nUnknowns > 0 && (!unknowns || !seed)) || (nKnowns > 0 && (!knowns || !sensitivity)))
        return FAIL(inst, "%s: NULL array with a nonzero length", NAME);
    if (nUnknowns > N_VARS)
        return FAIL(inst, "%s: nUnknowns = %zu exceeds the %d variables of %s", NAME,
                    nUnknowns, N_VARS, MODEL_IDENTIFIER);
    for (size_t i = 0; i < nUnknowns; i++)
        if (!isfinite(seed[i]))
            return FAIL(inst, "%s: seed[%zu] = %g is not finite", NAME, i, seed[i]);
    double column[N_VARS];
    for (size_t j = 0; j < nKnowns; j++) {
        const double one = 1.0;
        const Status st = instance_directional_derivative(inst, NAME, unknowns, nUnknowns,
                                                          knowns + j, 1, &one, column);
        if (st != ST_OK) return (fmi3Status)st;
        double sum = 0.0;
        for (size_t i = 0; i < nUnknowns; i++) sum += seed[i] * column[i];
        sensitivity[j] = sum;
    }
    return fmi3OK;
}

/* ---- configuration, clocks: not offered ---------------------------------------------- */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    GUARD(instance, EnterConfigurationMode);
    return FAIL(inst, "%s: %s has no structural parameters", NAME, MODEL_IDENTIFIER);
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    GUARD(instance, ExitConfigurationMode);
    return fmi3OK;    /* unreachable: Configuration Mode is never entered */
}

#define PARAMETERS(...) __VA_ARGS__
#define NO_CLOCKS(Fn, parameters, unused)                                                    \
    fmi3Status fmi3##Fn(fmi3Instance instance, const fmi3ValueReference valueReferences[],  \
                        size_t nValueReferences, PARAMETERS parameters)                      \
    {                                                                                        \
        unused;                                                                              \
        GUARD(instance, Fn);                                                                 \
        return (fmi3Status)instance_no_variables(inst, NAME, "Clock", valueReferences,       \
                                                 nValueReferences, valueReferences);         \
    }
NO_CLOCKS(GetIntervalDecimal, (fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]),
          (void)intervals; (void)qualifiers)
NO_CLOCKS(GetIntervalFraction, (fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                fmi3IntervalQualifier qualifiers[]),
          (void)counters; (void)resolutions; (void)qualifiers)
NO_CLOCKS(GetShiftDecimal, (fmi3Float64 shifts[]), (void)shifts)
NO_CLOCKS(GetShiftFraction, (fmi3UInt64 counters[], fmi3UInt64 resolutions[]),
          (void)counters; (void)resolutions)
NO_CLOCKS(SetIntervalDecimal, (const fmi3Float64 intervals[]), (void)intervals)
NO_CLOCKS(SetIntervalFraction, (const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          (void)counters; (void)resolutions)
NO_CLOCKS(SetShiftDecimal, (const fmi3Float64 shifts[]), (void)shifts)
NO_CLOCKS(SetShiftFraction, (const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
          (void)counters; (void)resolutions)
#undef PARAMETERS
#undef NO_CLOCKS

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    GUARD(instance, EvaluateDiscreteStates);
    return fmi3OK;    /* no discrete states */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    GUARD(instance, UpdateDiscreteStates);
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged
        || !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime)
        return FAIL(inst, "%s: NULL argument", NAME);
    const fmi3Status status = (fmi3Status)instance_update_discrete_states(inst, NAME);
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return status;
}

/* ---- Model Exchange ------------------------------------------------------------------- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    GUARD(instance, EnterContinuousTimeMode);
    inst->s.machine = S_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(instance, CompletedIntegratorStep);
    if (!enterEventMode || !terminateSimulation)
        return FAIL(inst, "%s: NULL argument", NAME);
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    instance_completed_integrator_step(inst);
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    GUARD(instance, SetTime);
    return (fmi3Status)instance_set_time(inst, NAME, time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    GUARD(instance, SetContinuousStates);
    return (fmi3Status)instance_set_states(inst, NAME, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    GUARD(instance, GetContinuousStateDerivatives);
    return (fmi3Status)instance_get_derivatives(inst, NAME, derivatives, nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    GUARD(instance, GetEventIndicators);
    return (fmi3Status)instance_get_event_indicators(inst, NAME, eventIndicators,
                                                     nEventIndicators);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    GUARD(instance, GetContinuousStates);
    return (fmi3Status)instance_get_states(inst, NAME, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    GUARD(instance, GetNominalsOfContinuousStates);
    return (fmi3Status)instance_get_nominals(inst, NAME, nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    GUARD(instance, GetNumberOfEventIndicators);
    if (!nEventIndicators) return FAIL(inst, "%s: nEventIndicators is NULL", NAME);
    *nEventIndicators = N_EVENT_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    GUARD(instance, GetNumberOfContinuousStates);
    if (!nContinuousStates) return FAIL(inst, "%s: nContinuousStates is NULL", NAME);
    *nContinuousStates = N_STATES;
    return fmi3OK;
}

/* ---- Co-Simulation -------------------------------------------------------------------- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    GUARD(instance, EnterStepMode);
    return fmi3OK;    /* unreachable: Event Mode is not used in Co-Simulation */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    (void)valueReferences; (void)orders; (void)values; (void)nValues;
    GUARD(instance, GetOutputDerivatives);
    if (nValueReferences == 0) return fmi3OK;
    return FAIL(inst, "%s: maxOutputDerivativeOrder is 0", NAME);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    GUARD(instance, DoStep);
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return FAIL(inst, "%s: NULL argument", NAME);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    double reached;
    const fmi3Status st = (fmi3Status)instance_do_step(inst, NAME, currentCommunicationPoint,
                                                       communicationStepSize, &reached);
    *lastSuccessfulTime = reached;
    return st;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    GUARD(instance, ActivateModelPartition);
    return fmi3OK;    /* unreachable: no Scheduled Execution instance exists */
}
