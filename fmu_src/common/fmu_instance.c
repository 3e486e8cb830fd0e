/* The instance of an FMU, for every FMI version (see fmu_instance.h). A model supplies
 * model.c (see fmu_src/README.md) and config.h (generated); this file knows nothing of any
 * model's physics, and nothing of an FMI version's types. */

#include <complex.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FMI_LAYER_TABLES 1
#include "fmu_instance.h"

#define SNAPSHOT_MAGIC 0x53544631u    /* "STF1", combined with the model's GUID: */
#define SNAPSHOT_MAGIC_OF_MODEL (SNAPSHOT_MAGIC ^ (uint32_t)model_hash())
/* an FMU state of another model (or build) has another size and is refused by its magic */
static uint64_t model_hash(void);
#define SERIAL_MAGIC 0x5354464d55535431ull /* "STFMUST1" */
#define SERIAL_VERSION 1u

/* values_valid bits: what is up to date with the current time, inputs and states. */
enum { VALID_DERIVATIVES = 1, VALID_OUTPUTS = 2 };

/* Right-hand sides one Co-Simulation step in fixed steps may cost (as many as the step
 * budget's DOPRI5 steps): fixed GBS steps cost 1 + k^2 each, so the step count alone let a
 * call run for minutes; a step that needs more is discarded up front, the state kept. */
#define RHS_BUDGET 6000000L

/* Directional derivatives by complex step (exact to rounding). */
static const double COMPLEX_STEP = 1e-30;

static const char *const CS_METHOD_NAME[] = {
    [ODE_DOPRI5] = "dopri5 (Dormand-Prince 5(4))",
    [ODE_GBS] = "gbs (Gragg-Bulirsch-Stoer extrapolation)",
    [ODE_TAYLOR] = "taylor (Taylor series of the generated recurrences)",
    [ODE_SPLITTING] = "splitting (symplectic 4th-order composition of exact sub-flows)"};

/* The integrator the parameter cs_integrator selects (one of CS_INTEGRATOR_MASK's codes). */
#define CS_METHOD ((OdeMethod)(int)inst->s.v[VR_cs_integrator])

/* ---- logging and the guard ---------------------------------------------------------- */

/* The categories of LOG_ALWAYS_MASK (warnings, discards, errors: they say why a call
 * failed) are always reported; the others only when debug logging is on and the category
 * enabled. The categories are generated into config.h from spintether_fmu.codegen. */
void instance_log(Instance *inst, Status status, int category, const char *format, ...)
{
    if (!inst || !inst->logger) return;
    const int always = (LOG_ALWAYS_MASK >> category) & 1u;
    if (!always && !(inst->logging_on && (inst->log_mask & (1u << category)))) return;
    char buffer[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    inst->layer->emit(inst, status, LOG_CATEGORY[category], buffer);
}

Status instance_fail(Instance *inst, const char *format, ...)
{
    char buffer[900];
    va_list args;
    va_start(args, format);
    vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    instance_log(inst, ST_ERROR, LOG_STATUS_ERROR, "%s", buffer);
    inst->s.machine = S_ERROR;
    return ST_ERROR;
}

const char *instance_category(int category)
{
    return category >= 0 && category < N_LOG_CATEGORIES ? LOG_CATEGORY[category] : "?";
}

const char *instance_fn(const Instance *inst, int fn)
{
    return inst->layer->machine->rules[fn].name;
}

int instance_enter(Instance *inst, int fn)
{
    const Machine *m = inst->layer->machine;
    instance_log(inst, ST_OK, LOG_CALLS, "%s", m->rules[fn].name);
    if (machine_allows(m, fn, inst->s.type, (unsigned)inst->s.machine)) return 1;
    char why[200];
    machine_refusal(m, fn, inst->s.type, (unsigned)inst->s.machine, why, sizeof why);
    if (inst->s.machine == S_FATAL)
        instance_log(inst, ST_ERROR, LOG_STATUS_ERROR, "%s", why);
    else
        instance_fail(inst, "%s", why);
    return 0;
}

Status instance_set_debug_logging(Instance *inst, const char *fn, int logging_on, size_t n,
                                  const char *const categories[])
{
    if (n > 0 && !categories)
        return instance_fail(inst, "%s: categories is NULL with nCategories = %zu", fn, n);
    unsigned mask = 0;
    for (size_t k = 0; k < n; k++) {
        int found = -1;
        for (int j = 0; j < N_LOG_CATEGORIES; j++)
            if (categories[k] && strcmp(categories[k], LOG_CATEGORY[j]) == 0) found = j;
        if (found < 0)
            return instance_fail(inst, "%s: unknown log category \"%s\"", fn,
                                 categories[k] ? categories[k] : "(null)");
        mask |= 1u << found;
    }
    inst->logging_on = logging_on ? 1 : 0;
    inst->log_mask = n == 0 ? ~0u : mask;
    return ST_OK;
}

static const char *vr_name(unsigned vr)
{
    return vr < N_VARS ? VAR_INFO[vr].name : "?";
}

/* ---- evaluation of the model ---------------------------------------------------------- */

static Status model_status(Instance *inst, int status, const char *where)
{
    if (status == MODEL_OK) return ST_OK;
    if (status == MODEL_DISCARD) {
        instance_log(inst, ST_DISCARD, LOG_STATUS_DISCARD, "%s at t = %.17g: %s", where,
                     inst->s.time, inst->diag.message);
        return ST_DISCARD;
    }
    return instance_fail(inst, "%s at t = %.17g: %s", where, inst->s.time, inst->diag.message);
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

/* Derivatives at the current time and values, evaluated once per change (the integrators'
 * path: no outputs). */
static Status evaluate_derivatives(Instance *inst, const char *where)
{
    if (inst->s.values_valid & VALID_DERIVATIVES) return ST_OK;
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = derivatives_real(inst->s.time, inst->s.v, &inst->diag);
    if (status != MODEL_OK) return model_status(inst, status, where);
    for (int i = 0; i < N_STATES; i++) {
        if (!isfinite(inst->s.v[DERIVATIVE_VR[i]])) {
            instance_log(inst, ST_DISCARD, LOG_STATUS_DISCARD,
                         "%s at t = %.17g: %s is not finite (the state left the model's domain)",
                         where, inst->s.time, VAR_INFO[DERIVATIVE_VR[i]].name);
            return ST_DISCARD;
        }
    }
    inst->s.values_valid |= VALID_DERIVATIVES;
    return ST_OK;
}

/* Derivatives and outputs at the current time and values, evaluated once per change. */
static Status evaluate(Instance *inst, const char *where)
{
    if (inst->s.values_valid == (VALID_DERIVATIVES | VALID_OUTPUTS)) return ST_OK;
    const Status st = evaluate_derivatives(inst, where);
    if (st != ST_OK) return st;
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = outputs_real(inst->s.time, inst->s.v, &inst->diag);
    if (status != MODEL_OK) return model_status(inst, status, where);
    const char *bad = NULL;
    if (!check_finite(inst, (1 << KIND_OUTPUT) | (1 << KIND_LOCAL) | (1 << KIND_CALCULATED),
                      &bad)) {
        instance_log(inst, ST_DISCARD, LOG_STATUS_DISCARD,
                     "%s at t = %.17g: %s is not finite (the state left the model's domain)",
                     where, inst->s.time, bad);
        return ST_DISCARD;
    }
    inst->s.values_valid |= VALID_OUTPUTS;
    return ST_OK;
}

static int value_in_range(int vr, double x)
{
    const VarInfo *vi = &VAR_INFO[vr];
    if (!isfinite(x)) return 0;
    if (x < vi->min || ((vi->flags & VAR_MIN_EXCLUSIVE) && x == vi->min)) return 0;
    if (x > vi->max || ((vi->flags & VAR_MAX_EXCLUSIVE) && x == vi->max)) return 0;
    if (vi->multiple > 0.0 && x != vi->multiple * floor(x / vi->multiple)) return 0;
    /* one of this FMU's integrator codes (an integer, by its multiple_of) */
    if (vr == VR_cs_integrator && !((CS_INTEGRATOR_MASK >> (int)x) & 1u)) return 0;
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

static Status reject_value(Instance *inst, const char *fn, int vr, double x)
{
    const VarInfo *vi = &VAR_INFO[vr];
    char range[80], kind[64] = "finite";
    range_text(vr, range, sizeof range);
    if (vi->multiple > 0.0) snprintf(kind, sizeof kind, "an integer multiple of %g", vi->multiple);
    if (vr == VR_cs_integrator && x == floor(x) && x >= vi->min && x <= vi->max) {
        /* an integer in range that names no integrator of this model: list the codes */
        size_t used = (size_t)snprintf(kind, sizeof kind, "one of the integrator codes");
        for (int code = 0; code < 8 && used < sizeof kind; code++)
            if ((CS_INTEGRATOR_MASK >> code) & 1u)
                used += (size_t)snprintf(kind + used, sizeof kind - used, " %d", code);
    }
    return instance_fail(inst, "%s: %s = %.17g is invalid: it must be %s and in %s %s",
                         fn, vi->name, x, kind, range, vi->unit);
}

static void set_start_values(Instance *inst)
{
    for (int k = 0; k < N_VARS; k++) inst->s.v[k] = VAR_INFO[k].start;
    inst->s.values_valid = 0;
    inst->s.cs_tolerance_set = 0;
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

#if CS_HAS_TAYLOR
/* The model's Taylor coefficients at (t, x) (states written into v first, as cs_rhs). */
static int cs_taylor(void *context, double t, const double *x, int order, double *jet,
                     double *work)
{
    Instance *inst = (Instance *)context;
    for (int i = 0; i < N_STATES; i++) inst->s.v[STATE_VR[i]] = x[i];
    inst->diag.status = MODEL_OK;
    return model_taylor(t, inst->s.v, order, jet, work, &inst->diag);
}
#define CS_TAYLOR cs_taylor
#define CS_TAYLOR_NODES model_taylor_nodes
#else
#define CS_TAYLOR NULL
#define CS_TAYLOR_NODES 0
#endif

#if CS_HAS_SPLITTING
/* The model's exact sub-flows for the splitting integrator. */
static int cs_drift(void *context, double t, double h, const double *x, double *dx)
{
    Instance *inst = (Instance *)context;
    inst->diag.status = MODEL_OK;
    return model_drift(t, h, x, dx, inst->s.v, &inst->diag);
}

static int cs_kick(void *context, double t, double h, const double *x, double *dx)
{
    Instance *inst = (Instance *)context;
    inst->diag.status = MODEL_OK;
    return model_kick(t, h, x, dx, inst->s.v, &inst->diag);
}
#define CS_SPLITTING cs_drift, cs_kick, model_split_frequency(inst->s.v)
#else
#define CS_SPLITTING NULL, NULL, 0.0
#endif

/* ---- life cycle ---------------------------------------------------------------------- */

Instance *instance_new(const InstanceLayer *layer, const char *name, int type,
                       void *environment, void (*logger)(void), int logging_on)
{
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    const size_t work = ode_work_size(N_STATES, CS_TAYLOR_NODES);
    double *ode_work = (double *)calloc(work > 0 ? work : 1, sizeof(double));
    char *copy = (char *)malloc(strlen(name) + 1);
    Snapshot *before = layer->discard_restores && type == IF_CO_SIMULATION
        ? (Snapshot *)calloc(1, sizeof(Snapshot)) : NULL;
    if (!inst || !ode_work || !copy || (layer->discard_restores && type == IF_CO_SIMULATION
                                        && !before)) {
        free(inst);
        free(ode_work);
        free(copy);
        free(before);
        return NULL;
    }
    inst->before_step = before;
    strcpy(copy, name);
    inst->layer = layer;
    inst->name = copy;
    inst->environment = environment;
    inst->logger = logger;
    inst->ode_work = ode_work;
    inst->logging_on = logging_on ? 1 : 0;
    inst->log_mask = ~0u;
    inst->s.magic = SNAPSHOT_MAGIC_OF_MODEL;
    inst->s.type = (int32_t)type;
    inst->s.machine = S_INSTANTIATED;
    set_start_values(inst);
    return inst;
}

void instance_free(Instance *inst)
{
    free(inst->before_step);
    free(inst->ode_work);
    free(inst->name);
    free(inst);
}

void instance_reset(Instance *inst, const char *fn)
{
    const int32_t type = inst->s.type;
    memset(&inst->s, 0, sizeof inst->s);
    inst->s.magic = SNAPSHOT_MAGIC_OF_MODEL;
    inst->s.type = type;
    inst->s.machine = S_INSTANTIATED;
    inst->start_time = 0.0;
    inst->stop_time_defined = 0;
    inst->tolerance_defined = 0;
    set_start_values(inst);
    instance_log(inst, ST_OK, LOG_EVENTS, "%s: start values restored", fn);
}

/* ---- experiment and initialization ---------------------------------------------------- */

Status instance_setup(Instance *inst, const char *fn, int tolerance_defined, double tolerance,
                      double start_time, int stop_time_defined, double stop_time)
{
    if (!isfinite(start_time))
        return instance_fail(inst, "%s: startTime = %g is not finite", fn, start_time);
    if (stop_time_defined && !(isfinite(stop_time) && stop_time >= start_time))
        return instance_fail(inst, "%s: stopTime = %g must be finite and >= startTime = %g",
                             fn, stop_time, start_time);
    if (tolerance_defined && !(isfinite(tolerance) && tolerance > 0))
        return instance_fail(inst, "%s: tolerance = %g must be finite and > 0", fn, tolerance);
    inst->start_time = start_time;
    inst->stop_time = stop_time;
    inst->stop_time_defined = stop_time_defined ? 1 : 0;
    inst->tolerance_defined = tolerance_defined ? 1 : 0;
    inst->tolerance = tolerance;
    inst->s.time = start_time;
    inst->s.last_successful_time = start_time;
    inst->s.values_valid = 0;
    return ST_OK;
}

void instance_enter_initialization(Instance *inst)
{
    inst->s.machine = S_INIT;
    inst->s.values_valid = 0;
}

/* Range checks of the declaration, then the model's own checks and calculated values. */
static Status initialize_values(Instance *inst, const char *fn)
{
    for (int k = 0; k < N_VARS; k++) {
        const int kind = VAR_INFO[k].kind;
        if ((kind == KIND_PARAMETER || kind == KIND_INPUT ||
             (kind == KIND_STATE && (VAR_INFO[k].flags & VAR_HAS_START))) &&
            !value_in_range(k, inst->s.v[k]))
            return reject_value(inst, fn, k, inst->s.v[k]);
    }
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = model_initialize(inst->s.time, inst->s.v, &inst->diag);
    if (status != MODEL_OK)
        return instance_fail(inst, "%s: %s", fn, inst->diag.message);
    inst->s.values_valid = 0;
    const Status st = evaluate(inst, fn);
    if (st != ST_OK)
        return instance_fail(inst, "%s: the initial state is not valid", fn);
    return ST_OK;
}

/* The relative tolerance of the Co-Simulation integrator: cs_tolerance where the importer
 * set it, else the experiment's tolerance where it gave one, else cs_tolerance's default. */
static void choose_cs_tolerance(Instance *inst, const char *fn)
{
    const double cs_tolerance = inst->s.v[VR_cs_tolerance];
    const char *from;
    if (inst->s.cs_tolerance_set) {
        inst->s.cs_rtol = cs_tolerance;
        from = "cs_tolerance, as set";
    } else if (inst->tolerance_defined) {
        const double lo = VAR_INFO[VR_cs_tolerance].min, hi = VAR_INFO[VR_cs_tolerance].max;
        inst->s.cs_rtol = inst->tolerance < lo ? lo : inst->tolerance > hi ? hi : inst->tolerance;
        from = inst->s.cs_rtol == inst->tolerance
            ? "the experiment's tolerance (cs_tolerance not set)"
            : "the experiment's tolerance, limited to the range of cs_tolerance";
    } else {
        inst->s.cs_rtol = cs_tolerance;
        from = "cs_tolerance's default (no experiment tolerance, cs_tolerance not set)";
    }
    const double fixed = inst->s.v[VR_cs_fixed_step], max_step = inst->s.v[VR_cs_max_step];
    if (fixed > 0.0) {
#if CS_EXTRAPOLATION
        instance_log(inst, ST_OK, LOG_INTEGRATOR, "%s: Co-Simulation integrator %s with fixed "
                     "steps of at most %g and order %g (cs_fixed_step, "
                     "cs_extrapolation_order), no error control", fn, CS_METHOD_NAME[CS_METHOD],
                     fixed, inst->s.v[VR_cs_extrapolation_order]);
#else
        instance_log(inst, ST_OK, LOG_INTEGRATOR, "%s: Co-Simulation integrator %s with fixed "
                     "steps of at most %g (cs_fixed_step), no error control", fn,
                     CS_METHOD_NAME[CS_METHOD], fixed);
#endif
        return;
    }
    instance_log(inst, ST_OK, LOG_INTEGRATOR, "%s: Co-Simulation integrator %s, relative "
                 "tolerance %g from %s, largest step %g (cs_max_step%s)", fn,
                 CS_METHOD_NAME[CS_METHOD], inst->s.cs_rtol, from, max_step,
                 max_step > 0.0 ? "" : ": no limit");
}

Status instance_exit_initialization(Instance *inst, const char *fn)
{
    const Status status = initialize_values(inst, fn);
    if (status != ST_OK) return status;
    inst->s.last_successful_time = inst->s.time;
    inst->s.machine = inst->s.type == IF_MODEL_EXCHANGE ? S_EVENT : S_STEP;
    inst->s.ode.h = 0.0;
    if (inst->s.type == IF_CO_SIMULATION) choose_cs_tolerance(inst, fn);
    instance_log(inst, ST_OK, LOG_EVENTS, "initialized at t = %.17g", inst->s.time);
    return ST_OK;
}

/* ---- getters and setters ------------------------------------------------------------ */

static int check_vrs(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                     const void *values)
{
    if (nvr == 0) return 1;
    if (!vr || !values) {
        instance_fail(inst, "%s: vr or value is NULL with nvr = %zu", fn, nvr);
        return 0;
    }
    return 1;
}

/* Values a getter returns must be consistent with the current inputs and states. */
static Status refresh_for_get(Instance *inst, const char *fn)
{
    if (inst->s.machine == S_ERROR ||
        inst->s.values_valid == (VALID_DERIVATIVES | VALID_OUTPUTS)) return ST_OK;
    if (inst->s.machine == S_INIT) {
        inst->diag.status = MODEL_OK;
        const int status = model_initialize(inst->s.time, inst->s.v, &inst->diag);
        if (status != MODEL_OK) return instance_fail(inst, "%s: %s", fn, inst->diag.message);
    }
    return evaluate(inst, fn);
}

/* Value references and their array, every one of a variable of `type` (else 0, logged). */
static int typed_vrs(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                     const void *values, int type)
{
    if (!check_vrs(inst, fn, vr, nvr, values)) return 0;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= N_VARS || VAR_INFO[vr[k]].type != type) {
            instance_fail(inst, "%s: %u is not the value reference of %s %s variable", fn,
                          vr[k], type == TYPE_REAL ? "a" : "an",
                          type == TYPE_REAL ? inst->layer->real_type
                                            : inst->layer->integer_type);
            return 0;
        }
    }
    return 1;
}

/* A getter's value references, then the values brought up to date with the current inputs
 * and states: ST_ERROR (logged), or what refresh_for_get gave. */
static Status prepare_get(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                          const void *values, int type)
{
    if (!typed_vrs(inst, fn, vr, nvr, values, type)) return ST_ERROR;
    return nvr > 0 ? refresh_for_get(inst, fn) : ST_OK;
}

Status instance_get_real(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                         double value[])
{
    const Status status = prepare_get(inst, fn, vr, nvr, value, TYPE_REAL);
    if (status == ST_ERROR) return status;
    for (size_t k = 0; k < nvr; k++) value[k] = inst->s.v[vr[k]];
    /* in the Error state values are not re-evaluated: never pass on a failed evaluation */
    for (size_t k = 0; k < nvr && status == ST_OK; k++)
        if (!isfinite(value[k])) {
            instance_log(inst, ST_DISCARD, LOG_STATUS_DISCARD, "%s: %s is not finite (its "
                         "last evaluation failed)", fn, vr_name(vr[k]));
            return ST_DISCARD;
        }
    return status;
}

Status instance_get_integer(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                            int32_t value[])
{
    const Status status = prepare_get(inst, fn, vr, nvr, value, TYPE_INTEGER);
    if (status == ST_ERROR) return status;
    for (size_t k = 0; k < nvr; k++) value[k] = (int32_t)lround(inst->s.v[vr[k]]);
    return status;
}

Status instance_no_variables(Instance *inst, const char *fn, const char *type,
                             const unsigned vr[], size_t nvr, const void *value)
{
    if (!check_vrs(inst, fn, vr, nvr, value)) return ST_ERROR;
    if (nvr > 0)
        return instance_fail(inst, "%s: %u: %s has no %s variables", fn, vr[0],
                             MODEL_IDENTIFIER, type);
    return ST_OK;
}

/* Which variables a setter may change in the current state (FMI 2.0, section 2.2.7; FMI
 * 3.0, section 2.3): parameters and start values before initialization is complete, inputs
 * at any time. */
static const char *why_not_settable(const Instance *inst, int vr, char *why, size_t size)
{
    const int kind = VAR_INFO[vr].kind;
    const int before_init = inst->s.machine & (S_INSTANTIATED | S_INIT);
    switch (kind) {
    case KIND_INPUT:
        return NULL;
    case KIND_PARAMETER:
        if (before_init) return NULL;
        snprintf(why, size, "is a fixed parameter: set it %s",
                 inst->layer->when_to_set_parameters);
        return why;
    case KIND_STATE:
        if (!(VAR_INFO[vr].flags & VAR_HAS_START))
            return "is a state with a calculated initial value";
        if (before_init) return NULL;
        snprintf(why, size, "is a state: after initialization use %s",
                 inst->layer->how_to_set_states);
        return why;
    case KIND_CALCULATED: return "is a calculated parameter";
    case KIND_DERIVATIVE: return "is a derivative";
    case KIND_OUTPUT: return "is an output";
    default: return "is a local variable";
    }
}

Status instance_set_real(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                         const double value[])
{
    if (!check_vrs(inst, fn, vr, nvr, value)) return ST_ERROR;
    /* check everything first: a rejected call changes nothing */
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= N_VARS || VAR_INFO[vr[k]].type != TYPE_REAL)
            return instance_fail(inst, "%s: %u is not the value reference of a %s variable",
                                 fn, vr[k], inst->layer->real_type);
        char text[160];
        const char *why = why_not_settable(inst, (int)vr[k], text, sizeof text);
        if (why) return instance_fail(inst, "%s: %s %s", fn, vr_name(vr[k]), why);
        if (!value_in_range((int)vr[k], value[k]))
            return reject_value(inst, fn, (int)vr[k], value[k]);
    }
    for (size_t k = 0; k < nvr; k++) {
        if (inst->s.v[vr[k]] != value[k]) inst->s.values_valid = 0;
        inst->s.v[vr[k]] = value[k];
        if (vr[k] == VR_cs_tolerance) inst->s.cs_tolerance_set = 1;
    }
    return ST_OK;
}

Status instance_set_integer(Instance *inst, const char *fn, const unsigned vr[], size_t nvr,
                            const void *value)
{
    if (!typed_vrs(inst, fn, vr, nvr, value, TYPE_INTEGER)) return ST_ERROR;
    if (nvr > 0) return instance_fail(inst, "%s: %s is an output", fn, vr_name(vr[0]));
    return ST_OK;
}

/* ---- FMU state ------------------------------------------------------------------------ */

/* Every FMU state this binary handed out, process-wide (states may pass between its
 * instances). An FMU state argument is looked up here before it is read or written: a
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

static int snapshot_valid(const Instance *inst, const Snapshot *s, char *why, size_t size)
{
    const Machine *m = inst->layer->machine;
    if (s->magic != SNAPSHOT_MAGIC_OF_MODEL) {
        snprintf(why, size, "not an FMU state of this model");
        return 0;
    }
    if (s->type != IF_MODEL_EXCHANGE && s->type != IF_CO_SIMULATION) {
        snprintf(why, size, "invalid FMU type %d", (int)s->type);
        return 0;
    }
    const unsigned machine = (unsigned)s->machine;
    if (machine == 0 || (machine & (machine - 1)) || machine >= (1u << S_N_STATES) ||
        !(machine & (inst->layer->snapshot_states[0] | inst->layer->snapshot_states[1]))) {
        snprintf(why, size, "invalid machine state %d", (int)s->machine);
        return 0;
    }
    if (!(machine & inst->layer->snapshot_states[s->type])) {
        snprintf(why, size, "machine state %s does not exist for this FMU type",
                 machine_state_name(m, machine));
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
    const double lo = VAR_INFO[VR_cs_tolerance].min, hi = VAR_INFO[VR_cs_tolerance].max;
    if (s->cs_rtol != 0.0 && !(s->cs_rtol >= lo && s->cs_rtol <= hi)) {
        snprintf(why, size, "invalid integrator tolerance");
        return 0;
    }
    return 1;
}

Status instance_get_state(Instance *inst, const char *fn, void **state)
{
    if (!state) return instance_fail(inst, "%s: FMUstate is NULL", fn);
    Snapshot *snap = (Snapshot *)*state;
    if (!snap) {
        snap = state_new();
        if (!snap) return instance_fail(inst, "%s: out of memory", fn);
    } else if (!state_known(snap) || snap->magic != SNAPSHOT_MAGIC_OF_MODEL) {
        return instance_fail(inst, "%s: *FMUstate " NOT_OURS, fn);
    }
    memcpy(snap, &inst->s, sizeof(Snapshot));
    *state = snap;
    return ST_OK;
}

Status instance_set_state(Instance *inst, const char *fn, const void *state)
{
    const Snapshot *snap = (const Snapshot *)state;
    char why[200];
    if (!snap) return instance_fail(inst, "%s: FMUstate is NULL", fn);
    if (!state_known(snap)) return instance_fail(inst, "%s: FMUstate " NOT_OURS, fn);
    if (!snapshot_valid(inst, snap, why, sizeof why))
        return instance_fail(inst, "%s: %s", fn, why);
    if (snap->type != inst->s.type)
        return instance_fail(inst, "%s: the state was taken from a %s instance", fn,
                             inst->layer->machine->interface_names[snap->type]);
    memcpy(&inst->s, snap, sizeof(Snapshot));
    inst->s.values_valid = 0;     /* re-evaluated, never taken on trust from outside */
    return ST_OK;
}

Status instance_free_state(Instance *inst, const char *fn, void **state)
{
    if (!state) return instance_fail(inst, "%s: FMUstate is NULL", fn);
    if (*state && !state_free(*state))
        return instance_fail(inst, "%s: *FMUstate " NOT_OURS, fn);
    *state = NULL;
    return ST_OK;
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

Status instance_serialized_size(Instance *inst, const char *fn, const void *state,
                                size_t *size)
{
    if (!state || !size) return instance_fail(inst, "%s: NULL argument", fn);
    if (!state_known(state)) return instance_fail(inst, "%s: FMUstate " NOT_OURS, fn);
    *size = sizeof(SerialHeader) + sizeof(Snapshot);
    return ST_OK;
}

Status instance_serialize(Instance *inst, const char *fn, const void *state,
                          unsigned char bytes[], size_t size)
{
    if (!state || !bytes) return instance_fail(inst, "%s: NULL argument", fn);
    if (!state_known(state)) return instance_fail(inst, "%s: FMUstate " NOT_OURS, fn);
    if (size < sizeof(SerialHeader) + sizeof(Snapshot))
        return instance_fail(inst, "%s: buffer of %zu bytes is too small (%zu needed)", fn,
                             size, sizeof(SerialHeader) + sizeof(Snapshot));
    const Snapshot *snap = (const Snapshot *)state;
    if (snap->magic != SNAPSHOT_MAGIC_OF_MODEL)
        return instance_fail(inst, "%s: not an FMU state of this model", fn);
    SerialHeader h;
    memset(&h, 0, sizeof h);
    h.magic = SERIAL_MAGIC;
    h.version = SERIAL_VERSION;
    h.payload_size = (uint32_t)sizeof(Snapshot);
    h.model_hash = model_hash();
    h.checksum = fnv1a((const unsigned char *)snap, sizeof(Snapshot), 0xcbf29ce484222325ull);
    memcpy(bytes, &h, sizeof h);
    memcpy(bytes + sizeof h, snap, sizeof(Snapshot));
    return ST_OK;
}

Status instance_deserialize(Instance *inst, const char *fn, const unsigned char bytes[],
                            size_t size, void **state)
{
    if (!bytes || !state) return instance_fail(inst, "%s: NULL argument", fn);
    if (size != sizeof(SerialHeader) + sizeof(Snapshot))
        return instance_fail(inst, "%s: %zu bytes given, a serialized state of %s has %zu "
                             "(truncated or not ours)", fn, size, MODEL_IDENTIFIER,
                             sizeof(SerialHeader) + sizeof(Snapshot));
    SerialHeader h;
    memcpy(&h, bytes, sizeof h);
    if (h.magic != SERIAL_MAGIC || h.version != SERIAL_VERSION)
        return instance_fail(inst, "%s: not a serialized spintether FMU state (format "
                             "version %u)", fn, SERIAL_VERSION);
    if (h.model_hash != model_hash())
        return instance_fail(inst, "%s: the state belongs to another model or build than %s "
                             "(GUID %s)", fn, MODEL_IDENTIFIER, MODEL_GUID);
    if (h.payload_size != sizeof(Snapshot))
        return instance_fail(inst, "%s: payload size %u, expected %zu", fn, h.payload_size,
                             sizeof(Snapshot));
    Snapshot tmp;
    memcpy(&tmp, bytes + sizeof h, sizeof tmp);
    if (fnv1a((const unsigned char *)&tmp, sizeof tmp, 0xcbf29ce484222325ull) != h.checksum)
        return instance_fail(inst, "%s: checksum mismatch (corrupted state)", fn);
    char why[200];
    if (!snapshot_valid(inst, &tmp, why, sizeof why))
        return instance_fail(inst, "%s: %s", fn, why);
    Snapshot *snap = (Snapshot *)*state;
    if (!snap) {
        snap = state_new();
        if (!snap) return instance_fail(inst, "%s: out of memory", fn);
    } else if (!state_known(snap)) {   /* never written into: it may be smaller than ours */
        return instance_fail(inst, "%s: *FMUstate " NOT_OURS, fn);
    }
    memcpy(snap, &tmp, sizeof tmp);
    *state = snap;
    return ST_OK;
}

/* ---- directional derivatives (exact, by complex step) ------------------------------ */

Status instance_directional_derivative(Instance *inst, const char *fn, const unsigned unknowns[],
                                       size_t n_unknowns, const unsigned knowns[],
                                       size_t n_knowns, const double seed[],
                                       double sensitivity[])
{
    if ((n_unknowns > 0 && (!unknowns || !sensitivity)) || (n_knowns > 0 && (!knowns || !seed)))
        return instance_fail(inst, "%s: NULL array with a nonzero length", fn);
    int need_outputs = 0;
    for (size_t k = 0; k < n_unknowns; k++) {
        const unsigned vr = unknowns[k];
        if (vr >= N_VARS || VAR_INFO[vr].type != TYPE_REAL)
            return instance_fail(inst, "%s: unknown %u is not a %s variable", fn, vr,
                                 inst->layer->real_type);
        const int kind = VAR_INFO[vr].kind;
        if (kind == KIND_OUTPUT || kind == KIND_LOCAL) need_outputs = 1;
        else if (kind != KIND_DERIVATIVE && kind != KIND_STATE)
            return instance_fail(inst, "%s: unknown %s must be a derivative, state or output",
                                 fn, VAR_INFO[vr].name);
    }
    for (size_t k = 0; k < n_knowns; k++) {
        const unsigned vr = knowns[k];
        if (vr >= N_VARS || (VAR_INFO[vr].kind != KIND_STATE && VAR_INFO[vr].kind != KIND_INPUT))
            return instance_fail(inst, "%s: known %u (%s) must be a state or an input", fn, vr,
                                 vr_name(vr));
        if (!isfinite(seed[k]))
            return instance_fail(inst, "%s: dvKnown[%zu] = %g is not finite", fn, k, seed[k]);
    }
    Status status = refresh_for_get(inst, fn);
    if (status != ST_OK) return status;
    for (int k = 0; k < N_VARS; k++) inst->cv[k] = inst->s.v[k];
    for (size_t k = 0; k < n_knowns; k++) inst->cv[knowns[k]] += COMPLEX_STEP * seed[k] * I;
    inst->diag.status = MODEL_OK;
    int st = derivatives_cplx(inst->s.time, inst->cv, &inst->diag);
    if (st == MODEL_OK && need_outputs) st = outputs_cplx(inst->s.time, inst->cv, &inst->diag);
    if (st != MODEL_OK) return model_status(inst, st, fn);
    for (size_t k = 0; k < n_unknowns; k++) {
        const unsigned vr = unknowns[k];
        /* a state's derivative with respect to a known is the seed itself */
        sensitivity[k] = cimag(inst->cv[vr]) / COMPLEX_STEP;
        if (!isfinite(sensitivity[k]))
            return instance_fail(inst, "%s: d %s is not finite", fn, vr_name(vr));
    }
    return ST_OK;
}

/* ---- Model Exchange ------------------------------------------------------------------- */

Status instance_update_discrete_states(Instance *inst, const char *fn)
{
    /* the models have no discrete states and no time events: outputs such as slack
     * counts are functions of the continuous states */
    inst->s.values_valid = 0;
    return evaluate(inst, fn);
}

void instance_completed_integrator_step(Instance *inst)
{
    inst->s.last_successful_time = inst->s.time;
}

Status instance_set_time(Instance *inst, const char *fn, double time)
{
    if (!isfinite(time)) return instance_fail(inst, "%s: time = %g is not finite", fn, time);
    if (time != inst->s.time) inst->s.values_valid = 0;
    inst->s.time = time;
    return ST_OK;
}

static int count_matches(Instance *inst, const char *fn, const char *what, size_t n,
                         int expected, const void *array)
{
    if (n != (size_t)expected) {
        instance_fail(inst, "%s: %s = %zu, the model has %d %s", fn, what, n, expected,
                      what[1] == 'x' ? "states" : "event indicators");
        return 0;
    }
    if (n > 0 && !array) {
        instance_fail(inst, "%s: NULL array with %s = %zu", fn, what, n);
        return 0;
    }
    return 1;
}

Status instance_set_states(Instance *inst, const char *fn, const double x[], size_t nx)
{
    if (!count_matches(inst, fn, "nx", nx, N_STATES, x)) return ST_ERROR;
    for (size_t i = 0; i < nx; i++)
        if (!isfinite(x[i]))
            return instance_fail(inst, "%s: %s = %g is not finite (state unchanged)", fn,
                                 VAR_INFO[STATE_VR[i]].name, x[i]);
    for (size_t i = 0; i < nx; i++) inst->s.v[STATE_VR[i]] = x[i];
    inst->s.values_valid = 0;
    return ST_OK;
}

Status instance_get_derivatives(Instance *inst, const char *fn, double dx[], size_t nx)
{
    if (!count_matches(inst, fn, "nx", nx, N_STATES, dx)) return ST_ERROR;
    const Status status = evaluate_derivatives(inst, fn);
    if (status != ST_OK) return status;
    for (size_t i = 0; i < nx; i++) dx[i] = inst->s.v[DERIVATIVE_VR[i]];
    return ST_OK;
}

Status instance_get_event_indicators(Instance *inst, const char *fn, double z[], size_t nz)
{
    if (!count_matches(inst, fn, "ni", nz, N_EVENT_INDICATORS, z)) return ST_ERROR;
    if (nz == 0) return ST_OK;
    inst->diag.status = MODEL_OK;
    const int st = model_event_indicators(inst->s.time, inst->s.v, z, &inst->diag);
    if (st != MODEL_OK) return model_status(inst, st, fn);
    for (size_t k = 0; k < nz; k++)
        if (!isfinite(z[k]))
            return instance_fail(inst, "%s: indicator %zu is not finite", fn, k);
    return ST_OK;
}

Status instance_get_states(Instance *inst, const char *fn, double x[], size_t nx)
{
    if (!count_matches(inst, fn, "nx", nx, N_STATES, x)) return ST_ERROR;
    if (inst->s.machine == S_INIT) {
        const Status status = refresh_for_get(inst, fn);
        if (status == ST_ERROR) return status;
    }
    for (size_t i = 0; i < nx; i++) x[i] = inst->s.v[STATE_VR[i]];
    return ST_OK;
}

Status instance_get_nominals(Instance *inst, const char *fn, double x[], size_t nx)
{
    if (!count_matches(inst, fn, "nx", nx, N_STATES, x)) return ST_ERROR;
    for (size_t i = 0; i < nx; i++) x[i] = NOMINAL[i];
    return ST_OK;
}

/* ---- Co-Simulation -------------------------------------------------------------------- */

/* A failed step: FMI 2.0 keeps the last accepted time (state StepFailed), FMI 3.0 the state
 * from before the call (Step Mode). */
static Status discard_step(Instance *inst, double *t_reached)
{
    if (inst->before_step) {
        memcpy(&inst->s, inst->before_step, sizeof inst->s);
        inst->s.values_valid = 0;
    } else {
        inst->s.machine = S_STEP_FAILED;
    }
    *t_reached = inst->s.time;
    return ST_DISCARD;
}

Status instance_do_step(Instance *inst, const char *fn, double t, double h, double *t_reached)
{
    const double t0 = inst->s.time;
    *t_reached = t0;
    if (!isfinite(t) || fabs(t - t0) > 1e-12 * fmax(1.0, fabs(t0)))
        return instance_fail(inst, "%s: currentCommunicationPoint = %.17g differs from the "
                             "FMU's time %.17g", fn, t, t0);
    if (!(isfinite(h) && h > 0.0))
        return instance_fail(inst, "%s: communicationStepSize = %g must be finite and > 0",
                             fn, h);
    const double t1 = t0 + h;
    if (!(t1 > t0))   /* a step below the resolution of time at t0 would not advance it */
        return instance_fail(inst, "%s: communicationStepSize = %g is below the resolution "
                             "of time at t = %.17g (spacing %g): the step would not advance "
                             "time", fn, h, t0, nextafter(t0, INFINITY) - t0);
    /* importers compute the last communication point with rounding (FMPy accepts 1e-9
     * relative): only a step clearly past stopTime is an error */
    if (inst->stop_time_defined && t1 > inst->stop_time + 1e-9 * fmax(1.0, fabs(inst->stop_time)))
        return instance_fail(inst, "%s: step to t = %.17g passes stopTime = %.17g", fn, t1,
                             inst->stop_time);

    OdeSystem sys = {N_STATES, cs_rhs, inst, NOMINAL, CS_TAYLOR, CS_TAYLOR_NODES,
                     CS_SPLITTING};
    OdeSettings set;
    set.method = CS_METHOD;
    set.rtol = inst->s.cs_rtol;
    set.h_max = inst->s.v[VR_cs_max_step];
    set.h_fixed = inst->s.v[VR_cs_fixed_step];
#if CS_EXTRAPOLATION
    set.columns = (int)(0.5 * inst->s.v[VR_cs_extrapolation_order]);
#else
    set.columns = 0;
#endif
    set.h_min = 1e-14 * fmax(1.0, fabs(t1));
    /* bound the work of one call (seconds, not hours): steps, and the right-hand sides of
     * fixed steps */
    set.max_steps = 1000000L;
    set.rhs_limit = inst->s.ode.n_rhs + RHS_BUDGET;
    if (inst->before_step) memcpy(inst->before_step, &inst->s, sizeof inst->s);
    const char *kept = inst->before_step ? "the start of the step," : "the last accepted time";
    if (!(set.h_fixed > 0) && set.h_max > 0 && h / set.h_max > (double)set.max_steps) {
        instance_log(inst, ST_DISCARD, LOG_STATUS_DISCARD, "%s: a step of %g with cs_max_step"
                     " = %g needs more than %ld internal steps: use smaller communication steps"
                     " or a larger cs_max_step (state kept at t = %.17g)", fn, h, set.h_max,
                     set.max_steps, t0);
        return discard_step(inst, t_reached);
    }
    double *x = inst->scratch_x;
    for (int i = 0; i < N_STATES; i++) x[i] = inst->s.v[STATE_VR[i]];
    double reached = t0;
    char message[400] = "";
    const long steps_before = inst->s.ode.n_steps;
    inst->diag.status = MODEL_OK;
    inst->diag.message[0] = '\0';
    const int status = N_STATES > 0
        ? ode_integrate(&sys, &set, &inst->s.ode, t0, t1, x, inst->ode_work, &reached,
                        message, sizeof message)
        : ODE_OK;
    if (N_STATES == 0) reached = t1;
    /* why the model refused a point, kept before the state is evaluated again */
    const ModelDiag why = inst->diag;
    const char *said = why.message[0] ? why.message : "no reason given";
    for (int i = 0; i < N_STATES; i++) inst->s.v[STATE_VR[i]] = x[i];
    inst->s.time = status == ODE_OK ? t1 : reached;
    inst->s.values_valid = 0;     /* outputs are evaluated when a getter asks for them */
    const Status st = evaluate_derivatives(inst, fn);
    *t_reached = inst->s.time;
    if (status != ODE_OK) {
        inst->s.last_successful_time = reached;
        if (status == ODE_ERROR && why.status == MODEL_ERROR)
            return instance_fail(inst, "%s: %s: %s (state kept at t = %.17g)", fn, message,
                                 said, reached);
        instance_log(inst, ST_DISCARD, LOG_STATUS_DISCARD, "%s: %s%s%s; the state is kept at "
                     "%s t = %.17g", fn, message, why.message[0] ? "; the model: " : "",
                     why.message, kept, inst->before_step ? t0 : reached);
        return discard_step(inst, t_reached);
    }
    if (st == ST_DISCARD) return discard_step(inst, t_reached);
    if (st != ST_OK) return st;
    inst->s.last_successful_time = t1;
    instance_log(inst, ST_OK, LOG_INTEGRATOR, "%s to %.17g: %ld steps (%ld in all, %ld "
                 "rejected, %ld rhs), next h = %g", fn, t1, inst->s.ode.n_steps - steps_before,
                 inst->s.ode.n_steps, inst->s.ode.n_rejected, inst->s.ode.n_rhs, inst->s.ode.h);
    return ST_OK;
}
