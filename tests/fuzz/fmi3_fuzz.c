/* A fuzzer of the FMI 3.0 C API of one of our FMUs (fmi_fuzz.c does FMI 2.0).
 *
 * It loads the FMU's shared library (dlopen) and drives up to two instances (Model
 * Exchange or Co-Simulation) with random call sequences and hostile arguments: calls in the
 * wrong state, unknown value references (also past the independent variable `time` and the
 * event indicators), nValues that do not match, NaN/Inf/huge values and times, hostile
 * instantiation (token, name, eventModeUsed, intermediate variables), clocks and
 * configuration mode that the FMU does not offer, directional and adjoint derivatives with
 * bad knowns, corrupted and truncated serialized FMU states, pointers that are no FMU state
 * of this binary. Built against fuzz_model.h
 * (tests/fuzz/harness.py, from the model's declaration), never against the FMU's config.h:
 * the oracles below share no table with the layer they test. In the tests it runs with
 * AddressSanitizer and UndefinedBehaviorSanitizer, and under valgrind.
 *
 * Oracles (a failure prints "VIOLATION" and makes the exit code 1):
 *   - a call that the FMI 3.0 state machine forbids, or whose arguments are definitely
 *     invalid, does not return fmi3OK or fmi3Warning;
 *   - every status >= fmi3Discard of an instance comes with a logged message, and a failed
 *     instantiation logs why;
 *   - values returned with fmi3OK are finite; `time` reads the instance's time;
 *   - a discarded fmi3DoStep leaves time and states as they were (section 4.2.1);
 *   - an FMU's own serialized state deserializes, a changed byte or size is rejected, and a
 *     restored state continues bit for bit (mode "cycles");
 *   - the adjoint derivative equals the transposed directional derivatives.
 *
 * usage: fmi3_fuzz LIB.so fuzz SEED N_CALLS STEP
 *        fmi3_fuzz LIB.so cycles N_CYCLES N_STEPS STEP
 * Prints the summary lines of fmi_fuzz.c ("TOTAL", "VIOLATIONS", "CALLS fn total ok
 * warning discard error fatal misuse seconds max_seconds", "MSG\tfn\tstatus\tcount\ttext"). */

#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi3Functions.h"

#include "fuzz_model.h"     /* VARS[], N_VARS, STATE_VR[], ...: from the declaration */

/* ---- the API, loaded by name --------------------------------------------------------- */

#define FMI3_USED(X)                                                                        \
    X(InstantiateModelExchange) X(InstantiateCoSimulation) X(InstantiateScheduledExecution) \
    X(FreeInstance) X(SetDebugLogging) X(EnterInitializationMode) X(ExitInitializationMode) \
    X(EnterEventMode) X(Terminate) X(Reset) X(GetFloat64) X(SetFloat64) X(GetInt32)          \
    X(SetInt32) X(GetBoolean) X(GetFloat32) X(GetClock) X(SetClock) X(GetFMUState)           \
    X(SetFMUState) X(FreeFMUState) X(SerializedFMUStateSize) X(SerializeFMUState)            \
    X(DeserializeFMUState) X(GetDirectionalDerivative) X(GetAdjointDerivative)               \
    X(EnterConfigurationMode) X(GetIntervalDecimal) X(UpdateDiscreteStates)                  \
    X(EnterContinuousTimeMode) X(CompletedIntegratorStep) X(SetTime) X(SetContinuousStates)  \
    X(GetContinuousStateDerivatives) X(GetEventIndicators) X(GetContinuousStates)            \
    X(GetNominalsOfContinuousStates) X(GetNumberOfEventIndicators)                           \
    X(GetNumberOfContinuousStates) X(EnterStepMode) X(GetOutputDerivatives) X(DoStep)

typedef struct Api {
#define FIELD(n) fmi3##n##TYPE *n;
    FMI3_USED(FIELD)
#undef FIELD
} Api;

enum {
#define NUMBER(n) F_##n,
    FMI3_USED(NUMBER)
#undef NUMBER
    F_COUNT
};

static const char *const FN_NAME[F_COUNT] = {
#define NAME(n) "fmi3" #n,
    FMI3_USED(NAME)
#undef NAME
};

static Api api;

static int load(const char *path)
{
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        return 0;
    }
#define LOAD(n)                                                           \
    *(void **)(&api.n) = dlsym(lib, "fmi3" #n);                          \
    if (!api.n) {                                                        \
        fprintf(stderr, "%s: no fmi3" #n "\n", path);                    \
        return 0;                                                        \
    }
    FMI3_USED(LOAD)
#undef LOAD
    return 1;   /* never closed: sanitizer reports keep their symbols */
}

/* ---- randomness (xorshift64*, reproducible from the seed) ---------------------------- */

static uint64_t g_rng = 88172645463325252ull;
static uint64_t g_seed;

static uint64_t next64(void)
{
    g_rng ^= g_rng >> 12;
    g_rng ^= g_rng << 25;
    g_rng ^= g_rng >> 27;
    return g_rng * 2685821657736338717ull;
}
static unsigned below(unsigned n) { return n ? (unsigned)(next64() % n) : 0; }
static double uniform01(void) { return (double)(next64() >> 11) / 9007199254740992.0; }
static int percent(unsigned p) { return below(100) < p; }

static double hostile(void)
{
    static const double special[] = {NAN, INFINITY, -INFINITY, DBL_MAX, -DBL_MAX, 1e300,
                                     -1e300, 4.9406564584124654e-324, -0.0, 1e-300, 1e17};
    if (percent(80)) return special[below(sizeof special / sizeof special[0])];
    const uint64_t bits = next64();
    double x;
    memcpy(&x, &bits, sizeof x);
    return x;
}

/* ---- what the FMU said, and the violations ------------------------------------------- */

typedef struct Said {
    int fn, status;
    long count;
    char text[240];
} Said;

static Said g_said[1024];
static int g_n_said;
static int g_fn = -1;          /* the call in progress */
static int g_logged;           /* messages with status >= Warning during it */
static int g_env;              /* our instanceEnvironment */
static long g_calls;
static int g_violations;
static const char *g_where = "";

static void violation(const char *format, ...)
{
    va_list args;
    va_start(args, format);
    fprintf(stderr, "VIOLATION (seed %llu, call %ld, %s, %s): ", (unsigned long long)g_seed,
            g_calls, g_fn >= 0 ? FN_NAME[g_fn] : "-", g_where);
    vfprintf(stderr, format, args);
    fputc('\n', stderr);
    va_end(args);
    if (++g_violations >= 50) {
        fprintf(stderr, "too many violations\n");
        exit(1);
    }
}

/* One kind of message once: digits (outside names) collapse to '#'. */
static void record(int fn, int status, const char *text)
{
    char t[240];
    size_t j = 0;
    for (size_t k = 0; text[k] && j + 1 < sizeof t; k++) {
        const int digit = text[k] >= '0' && text[k] <= '9';
        const int in_name = k > 0 && (text[k - 1] == '_' || (text[k - 1] | 32) >= 'a') &&
                            (text[k - 1] | 32) <= 'z';
        if (digit && !in_name) {
            if (!j || t[j - 1] != '#') t[j++] = '#';
        } else if (!(j && t[j - 1] == '#' && strchr(".e-+", text[k]) && text[k + 1] >= '0'
                     && text[k + 1] <= '9')) {
            t[j++] = text[k];
        }
    }
    t[j] = '\0';
    for (int k = 0; k < g_n_said; k++)
        if (g_said[k].fn == fn && g_said[k].status == status && !strcmp(g_said[k].text, t)) {
            g_said[k].count++;
            return;
        }
    if (g_n_said < (int)(sizeof g_said / sizeof g_said[0])) {
        Said *m = &g_said[g_n_said++];
        m->fn = fn, m->status = status, m->count = 1;
        memcpy(m->text, t, sizeof t);
    }
}

static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                        fmi3String message)
{
    if (env != &g_env) violation("logMessage with a foreign instanceEnvironment");
    if (!category || !message) {
        violation("logMessage with a NULL string");
        return;
    }
    if (status >= fmi3Warning) {
        g_logged++;
        if (!message[0]) violation("an empty message with status %d", (int)status);
        record(g_fn, (int)status, message);
    }
}

/* ---- the FMI 3.0 state machine, from the standard (sections 2.3, 3.2, 4.2) ----------- */

enum { O_INST = 1, O_INIT = 2, O_EVENT = 4, O_CONT = 8, O_STEP = 16, O_TERM = 32,
       O_FATAL = 64 };
#define O_LIVE (O_INST | O_INIT | O_EVENT | O_CONT | O_STEP | O_TERM)

/* Where a call may succeed, for an instance of Model Exchange (me) or Co-Simulation with no
 * event mode. A little permissive where the text is open (fmi3SetTime in Event Mode). */
static unsigned allowed(int fn, int me)
{
    switch (fn) {
    case F_SetDebugLogging: case F_Reset: case F_GetFMUState: case F_SetFMUState:
    case F_FreeFMUState: case F_SerializedFMUStateSize: case F_SerializeFMUState:
    case F_DeserializeFMUState:
        return O_LIVE;
    case F_EnterInitializationMode: return O_INST;
    case F_ExitInitializationMode: return O_INIT;
    case F_Terminate: return me ? (O_EVENT | O_CONT) : O_STEP;
    case F_GetFloat64: case F_GetInt32: case F_GetBoolean: case F_GetFloat32:
    case F_GetDirectionalDerivative: case F_GetAdjointDerivative:
        return me ? (O_INIT | O_EVENT | O_CONT | O_TERM) : (O_INIT | O_STEP | O_TERM);
    case F_SetFloat64: case F_SetInt32:
        return me ? (O_INST | O_INIT | O_EVENT | O_CONT) : (O_INST | O_INIT | O_STEP);
    case F_EnterEventMode: return me ? O_CONT : 0;
    case F_UpdateDiscreteStates: case F_EnterContinuousTimeMode: return me ? O_EVENT : 0;
    case F_CompletedIntegratorStep: case F_SetContinuousStates: return me ? O_CONT : 0;
    case F_SetTime: return me ? (O_EVENT | O_CONT) : 0;
    case F_GetContinuousStateDerivatives: case F_GetEventIndicators:
    case F_GetContinuousStates: case F_GetNominalsOfContinuousStates:
        return me ? (O_INIT | O_EVENT | O_CONT | O_TERM) : 0;
    case F_GetNumberOfEventIndicators: case F_GetNumberOfContinuousStates:
        return me ? O_LIVE : 0;
    case F_DoStep: return me ? 0 : O_STEP;
    case F_GetOutputDerivatives: return me ? 0 : (O_STEP | O_TERM);
    default: return 0;     /* clocks, configuration, step mode: not offered */
    }
}

/* ---- instances ------------------------------------------------------------------------ */

#define VR_TIME N_VARS
#define VR_END (N_VARS + 1 + N_EVENT_INDICATORS)

typedef struct Slot {
    fmi3Instance c;
    int me;
    unsigned mirror;
    double time;
    int time_known;
    double stop;
    int stop_defined;
    fmi3FMUState held;
    double held_time;
    int held_time_known;
    unsigned held_mirror;
    fmi3Byte *blob;
    size_t blob_size;
} Slot;

#define N_SLOTS 2
static Slot slots[N_SLOTS];
static double g_step = 0.01;

typedef struct Stats {
    long total, by_status[5], misuse;
    double seconds, max_seconds;
} Stats;
static Stats g_stats[F_COUNT];
static double g_t0;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void begin(Slot *s, int fn)
{
    static char where[80];
    g_fn = fn;
    g_logged = 0;
    g_calls++;
    snprintf(where, sizeof where, "%s instance", s && s->c ? (s->me ? "ME" : "CS") : "no");
    g_where = where;
    g_t0 = now();
}

/* The generic oracles of a call; `misuse`: the call must fail. Mirrors the new state. */
static fmi3Status finish(Slot *s, fmi3Status status, int misuse)
{
    Stats *st = &g_stats[g_fn];
    const double seconds = now() - g_t0;
    st->total++;
    st->seconds += seconds;
    if (seconds > st->max_seconds) st->max_seconds = seconds;
    if ((int)status < 0 || (int)status > fmi3Fatal) {
        violation("returned %d, not an fmi3Status", (int)status);
        return status;
    }
    st->by_status[status]++;
    if (misuse) {
        st->misuse++;
        if (status <= fmi3Warning) violation("a definite misuse returned %d", (int)status);
    }
    if (s && s->c && status >= fmi3Discard && !g_logged)
        violation("status %d without a log message", (int)status);
    if (s && s->c && status == fmi3Error) s->mirror = O_TERM;
    if (s && s->c && status == fmi3Fatal) s->mirror = O_FATAL;
    return status;
}

static int wrong_state(const Slot *s, int fn) { return !(allowed(fn, s->me) & s->mirror); }

static void require_finite(const char *what, const double *x, size_t n)
{
    for (size_t k = 0; k < n; k++)
        if (!isfinite(x[k])) {
            violation("%s[%zu] = %g with fmi3OK", what, k, x[k]);
            return;
        }
}

/* A value for a variable: mostly plausible, sometimes hostile. */
static double value_for(unsigned vr)
{
    if (vr >= N_VARS) return uniform01();
    const FuzzVar *v = &VARS[vr];
    if (vr == VR_cs_max_step || vr == VR_cs_fixed_step)   /* tiny steps: only slow */
        return percent(60) ? 0.0 : percent(80) ? g_step * (0.1 + uniform01()) : hostile();
    if (v->multiple > 0.0 && percent(60)) return v->multiple * (double)(1 + below(9));
    if (percent(15)) return hostile();
    if (percent(20)) return v->start;
    if (isfinite(v->min) && isfinite(v->max) && percent(70))
        return v->min + (v->max - v->min) * uniform01();
    return v->start + (fabs(v->start) + 1.0) * 0.1 * (uniform01() - 0.5);
}

static int accepted(unsigned vr, double x)
{
    const FuzzVar *v = &VARS[vr];
    return v->accept_lo <= x && x <= v->accept_hi &&
           (v->multiple == 0.0 || fmod(x, v->multiple) == 0.0);
}

/* May fmi3SetFloat64 change variable vr in the slot's state (the declaration's settable
 * flags: before initialization ends, and while running)? */
static int settable(const Slot *s, unsigned vr)
{
    if (vr >= N_VARS) return 0;
    return (s->mirror & (O_INST | O_INIT)) ? VARS[vr].set_before_init : VARS[vr].set_running;
}

static unsigned random_vr(void)
{
    const unsigned r = below(100);
    if (r < 80) return below(N_VARS);
    if (r < 90) return VR_TIME + below(1 + N_EVENT_INDICATORS);
    return r < 95 ? VR_END + below(5) : 0xffffffffu - below(3);
}

static void drop_held(Slot *s)
{
    free(s->blob);
    s->blob = NULL;
    s->blob_size = 0;
    s->held = NULL;      /* freed with the instance, or by fmi3FreeFMUState */
}

/* ---- actions --------------------------------------------------------------------------- */

static void act_instantiate(Slot *s)
{
    const int me = percent(50), hostile_call = percent(15);
    const char *token = MODEL_GUID, *name = "fuzz";
    fmi3Boolean event_mode = fmi3False;
    size_t n_required = 0;
    const fmi3ValueReference required[1] = {0};
    if (hostile_call) {
        switch (below(4)) {
        case 0: token = "{00000000-0000-0000-0000-000000000000}"; break;
        case 1: name = percent(50) ? "" : NULL; break;
        case 2: event_mode = !me; break;
        default: n_required = me ? 0 : 1; break;
        }
    }
    const int must_fail = hostile_call && (strcmp(token, MODEL_GUID) || !name || !*name ||
                                           event_mode || n_required);
    begin(NULL, me ? F_InstantiateModelExchange : F_InstantiateCoSimulation);
    fmi3Instance c = me
        ? api.InstantiateModelExchange(name, token, NULL, fmi3False, percent(30), &g_env,
                                       log_message)
        : api.InstantiateCoSimulation(name, token, NULL, fmi3False, percent(30), event_mode,
                                      percent(50), required, n_required, &g_env, log_message,
                                      NULL);
    g_stats[g_fn].total++;
    if (must_fail && c) violation("a hostile instantiation succeeded");
    if (!c && !g_logged) violation("a failed instantiation logged nothing");
    if (!c) return;
    memset(s, 0, sizeof *s);
    s->c = c;
    s->me = me;
    s->mirror = O_INST;
}

static void act_free_state(Slot *s);

/* Free the instance (and first the FMU state it holds: FMU states outlive nothing). */
static void act_free(Slot *s)
{
    if (s->held) act_free_state(s);
    begin(s, F_FreeInstance);
    api.FreeInstance(s->c);
    g_stats[F_FreeInstance].total++;
    free(s->blob);
    memset(s, 0, sizeof *s);
}

static void act_initialize(Slot *s)
{
    const int bad_tol = percent(10), bad_start = percent(5), bad_stop = percent(5);
    const double tolerance = bad_tol ? (percent(50) ? -1e-6 : hostile()) : 1e-10 * (1 + below(9));
    const double start = bad_start ? hostile() : 0.0;
    const int stop_defined = percent(50) || bad_stop;
    const double stop = bad_stop ? start - 1.0 : start + g_step * (50 + below(500));
    const int invalid = (bad_tol && !(tolerance > 0 && isfinite(tolerance))) ||
                        !isfinite(start) || (stop_defined && !(stop >= start));
    begin(s, F_EnterInitializationMode);
    const fmi3Status st = finish(s, api.EnterInitializationMode(s->c, bad_tol || percent(70),
                                                                tolerance, start, stop_defined,
                                                                stop),
                                 wrong_state(s, F_EnterInitializationMode) || invalid);
    if (st > fmi3Warning) return;
    s->mirror = O_INIT;
    s->time = start, s->time_known = 1, s->stop = stop, s->stop_defined = stop_defined;
}

static void act_simple(Slot *s, int fn)
{
    begin(s, fn);
    fmi3Status st;
    const int wrong = wrong_state(s, fn);
    switch (fn) {
    case F_ExitInitializationMode: st = api.ExitInitializationMode(s->c); break;
    case F_EnterEventMode: st = api.EnterEventMode(s->c); break;
    case F_EnterContinuousTimeMode: st = api.EnterContinuousTimeMode(s->c); break;
    case F_EnterStepMode: st = api.EnterStepMode(s->c); break;
    case F_EnterConfigurationMode: st = api.EnterConfigurationMode(s->c); break;
    case F_Terminate: st = api.Terminate(s->c); break;
    default: st = api.Reset(s->c); break;
    }
    /* no configuration mode (no structural parameters) and no step mode (no event mode) */
    st = finish(s, st, wrong || fn == F_EnterConfigurationMode || fn == F_EnterStepMode);
    if (st > fmi3Warning) return;
    switch (fn) {
    case F_ExitInitializationMode: s->mirror = s->me ? O_EVENT : O_STEP; break;
    case F_EnterEventMode: s->mirror = O_EVENT; break;
    case F_EnterContinuousTimeMode: s->mirror = O_CONT; break;
    case F_Terminate: s->mirror = O_TERM; break;
    case F_Reset: s->mirror = O_INST; s->time_known = 0; s->stop_defined = 0; break;
    default: break;
    }
}

/* A variable the slot may set now (NULL-free: N_VARS when there is none). */
static unsigned settable_vr(const Slot *s)
{
    for (int tries = 0; tries < 64; tries++) {
        const unsigned vr = below(N_VARS);
        if (settable(s, vr) && VARS[vr].type == TYPE_REAL) return vr;
    }
    return N_VARS;
}

static void act_set_float64(Slot *s)
{
    enum { MAX = 4 };
    fmi3ValueReference vr[MAX];
    double value[MAX];
    const size_t n = 1 + below(MAX);
    const int valid = percent(70);
    int invalid = 0;
    for (size_t k = 0; k < n; k++) {
        vr[k] = valid ? settable_vr(s) : random_vr();
        value[k] = valid && vr[k] < N_VARS && percent(90) ? VARS[vr[k]].start : value_for(vr[k]);
        if (vr[k] >= N_VARS || VARS[vr[k]].type != TYPE_REAL || !settable(s, vr[k]) ||
            !accepted(vr[k], value[k]))
            invalid = 1;
    }
    const size_t n_values = !valid && percent(10) ? n + 1 : n;
    begin(s, F_SetFloat64);
    finish(s, api.SetFloat64(s->c, vr, n, value, n_values),
           wrong_state(s, F_SetFloat64) || invalid || n_values != n);
}

static void act_get_float64(Slot *s)
{
    enum { MAX = 6 };
    fmi3ValueReference vr[MAX];
    double value[MAX];
    const size_t n = below(MAX + 1);
    int invalid = 0, has_time = 0;
    for (size_t k = 0; k < n; k++) {
        vr[k] = percent(15) ? VR_TIME : random_vr();
        if (vr[k] >= VR_END || (vr[k] < N_VARS && VARS[vr[k]].type != TYPE_REAL)) invalid = 1;
        has_time |= vr[k] == VR_TIME;
    }
    const size_t n_values = percent(5) ? n + 2 : n;
    begin(s, F_GetFloat64);
    const fmi3Status st = finish(s, api.GetFloat64(s->c, vr, n, value, n_values),
                                 (n > 0 && wrong_state(s, F_GetFloat64)) || invalid ||
                                 n_values != n);
    if (st != fmi3OK) return;
    require_finite("values", value, n);
    for (size_t k = 0; k < n && has_time && s->time_known; k++)
        if (vr[k] == VR_TIME && value[k] != s->time)
            violation("time = %.17g, the instance's time is %.17g", value[k], s->time);
}

static void act_other_types(Slot *s)
{
    fmi3ValueReference vr[2] = {random_vr(), random_vr()};
    int32_t ints[2];
    fmi3Boolean bools[2];
    float floats[2];
    double intervals[2];
    fmi3IntervalQualifier qualifiers[2];
    const size_t n = below(3);
    int invalid = 0;
    for (size_t k = 0; k < n; k++)
        if (vr[k] >= N_VARS || VARS[vr[k]].type != TYPE_INTEGER) invalid = 1;
    switch (below(6)) {
    case 0:
        begin(s, F_GetInt32);
        finish(s, api.GetInt32(s->c, vr, n, ints, n),
               (n > 0 && wrong_state(s, F_GetInt32)) || invalid);
        break;
    case 1:
        begin(s, F_SetInt32);     /* the Integer variables are outputs */
        ints[0] = ints[1] = (int32_t)below(5);
        finish(s, api.SetInt32(s->c, vr, n, ints, n), n > 0);
        break;
    case 2:
        begin(s, F_GetBoolean);
        finish(s, api.GetBoolean(s->c, vr, n, bools, n), n > 0);
        break;
    case 3:
        begin(s, F_GetFloat32);
        finish(s, api.GetFloat32(s->c, vr, n, floats, n), n > 0);
        break;
    case 4:
        begin(s, F_GetClock);
        finish(s, api.GetClock(s->c, vr, n, bools), n > 0);
        break;
    default:
        begin(s, F_GetIntervalDecimal);
        finish(s, api.GetIntervalDecimal(s->c, vr, n, intervals, qualifiers), n > 0);
        break;
    }
}

static void act_debug_logging(Slot *s)
{
    const int bad = percent(20);
    const char *categories[2] = {LOG_CATEGORY[below(N_LOG_CATEGORIES)],
                                 bad ? "logNothingOfThat" : LOG_CATEGORY[0]};
    const size_t n = below(3);
    begin(s, F_SetDebugLogging);
    finish(s, api.SetDebugLogging(s->c, percent(50), n, categories),
           wrong_state(s, F_SetDebugLogging) || (bad && n == 2));
}

static void act_me_arrays(Slot *s)
{
    double x[N_STATES + 2], z[N_EVENT_INDICATORS + 2];
    const int wrong_n = percent(10);
    const size_t nx = wrong_n ? N_STATES + 1 : N_STATES;
    size_t count = 0;
    switch (below(6)) {
    case 0:
        begin(s, F_GetContinuousStates);
        if (finish(s, api.GetContinuousStates(s->c, x, nx),
                   wrong_state(s, F_GetContinuousStates) || wrong_n) == fmi3OK)
            require_finite("x", x, nx);
        break;
    case 1:
        begin(s, F_GetContinuousStateDerivatives);
        if (finish(s, api.GetContinuousStateDerivatives(s->c, x, nx),
                   wrong_state(s, F_GetContinuousStateDerivatives) || wrong_n) == fmi3OK)
            require_finite("derivatives", x, nx);
        break;
    case 2:
        begin(s, F_GetEventIndicators);
        if (finish(s, api.GetEventIndicators(s->c, z, wrong_n ? N_EVENT_INDICATORS + 1
                                                              : N_EVENT_INDICATORS),
                   wrong_state(s, F_GetEventIndicators) || wrong_n) == fmi3OK)
            require_finite("eventIndicators", z, N_EVENT_INDICATORS);
        break;
    case 3:
        begin(s, F_GetNominalsOfContinuousStates);
        finish(s, api.GetNominalsOfContinuousStates(s->c, x, nx),
               wrong_state(s, F_GetNominalsOfContinuousStates) || wrong_n);
        break;
    case 4:
        begin(s, F_GetNumberOfEventIndicators);
        if (finish(s, api.GetNumberOfEventIndicators(s->c, &count),
                   wrong_state(s, F_GetNumberOfEventIndicators)) == fmi3OK &&
            count != N_EVENT_INDICATORS)
            violation("%zu event indicators, the declaration has %d", count,
                      N_EVENT_INDICATORS);
        break;
    default:
        begin(s, F_GetNumberOfContinuousStates);
        if (finish(s, api.GetNumberOfContinuousStates(s->c, &count),
                   wrong_state(s, F_GetNumberOfContinuousStates)) == fmi3OK &&
            count != N_STATES)
            violation("%zu states, the declaration has %d", count, N_STATES);
        break;
    }
}

/* Model Exchange: one explicit Euler step of h, as an importer would (hostile: sometimes
 * with a non-finite time or state). */
static void act_me_step(Slot *s, int hostile_values)
{
    double x[N_STATES > 0 ? N_STATES : 1], dx[N_STATES > 0 ? N_STATES : 1];
    const int bad_time = hostile_values && percent(5);
    const int bad_state = hostile_values && percent(5);
    const double h = g_step * 1e-3;
    begin(s, F_GetContinuousStates);
    if (finish(s, api.GetContinuousStates(s->c, x, N_STATES),
               wrong_state(s, F_GetContinuousStates)) != fmi3OK) return;
    begin(s, F_GetContinuousStateDerivatives);
    if (finish(s, api.GetContinuousStateDerivatives(s->c, dx, N_STATES),
               wrong_state(s, F_GetContinuousStateDerivatives)) != fmi3OK) return;
    for (int i = 0; i < N_STATES; i++) x[i] += h * dx[i];
    if (bad_state && N_STATES > 0) x[below(N_STATES)] = hostile();
    const double t = bad_time ? hostile() : s->time + h;
    begin(s, F_SetTime);
    if (finish(s, api.SetTime(s->c, t), wrong_state(s, F_SetTime) || !isfinite(t)) > fmi3Warning)
        return;
    s->time = t;
    int finite = 1;
    for (int i = 0; i < N_STATES; i++) finite &= isfinite(x[i]) != 0;
    begin(s, F_SetContinuousStates);
    finish(s, api.SetContinuousStates(s->c, x, N_STATES),
           wrong_state(s, F_SetContinuousStates) || !finite);
    fmi3Boolean enter_event = fmi3False, terminate = fmi3False;
    begin(s, F_CompletedIntegratorStep);
    finish(s, api.CompletedIntegratorStep(s->c, fmi3True, &enter_event, &terminate),
           wrong_state(s, F_CompletedIntegratorStep));
}

static void act_update_discrete_states(Slot *s)
{
    fmi3Boolean a, b, c, d, e;
    double next;
    begin(s, F_UpdateDiscreteStates);
    finish(s, api.UpdateDiscreteStates(s->c, &a, &b, &c, &d, &e, &next),
           wrong_state(s, F_UpdateDiscreteStates));
}

static int read_time_and_states(Slot *s, double *t, double *x)
{
    fmi3ValueReference vr[N_STATES + 1];
    double v[N_STATES + 1];
    vr[0] = VR_TIME;
    for (int i = 0; i < N_STATES; i++) vr[i + 1] = STATE_VR[i];
    begin(s, F_GetFloat64);
    if (finish(s, api.GetFloat64(s->c, vr, N_STATES + 1, v, N_STATES + 1),
               wrong_state(s, F_GetFloat64)) != fmi3OK)
        return 0;
    *t = v[0];
    memcpy(x, v + 1, sizeof(double) * N_STATES);
    return 1;
}

static void act_do_step(Slot *s)
{
    /* hostile steps that are refused at once: a huge finite step would be a legal request
     * to integrate for ages (up to the FMU's million internal steps per call) */
    static const double refused[] = {NAN, INFINITY, -INFINITY, -1.0, -0.0, 1e-300,
                                     4.9406564584124654e-324};
    const unsigned r = below(100);
    double h = g_step * (0.05 + 2.0 * uniform01()), t = s->time;
    if (r < 3) h = -h;
    else if (r < 6) h = refused[below(sizeof refused / sizeof refused[0])];
    else if (r < 8) t = s->time + 1.0 + fabs(s->time);
    else if (r < 9) h = 0.0;
    const int past_stop = s->stop_defined && t + h > s->stop + 1e-9 * fmax(1.0, fabs(s->stop));
    const int misuse = wrong_state(s, F_DoStep) || !(h > 0 && isfinite(h)) ||
                       (s->time_known && t != s->time) || (past_stop && isfinite(h));
    double t_before = 0.0, x_before[N_STATES > 0 ? N_STATES : 1];
    const int known = !misuse && read_time_and_states(s, &t_before, x_before);
    fmi3Boolean event = fmi3True, terminate = fmi3True, early = fmi3True;
    double last = NAN;
    begin(s, F_DoStep);
    const fmi3Status st = finish(s, api.DoStep(s->c, t, h, fmi3True, &event, &terminate, &early,
                                               &last), misuse);
    if (st == fmi3OK) {
        if (event || terminate || early)
            violation("an FMU without events returned eventHandlingNeeded %d, "
                      "terminateSimulation %d, earlyReturn %d", event, terminate, early);
        s->time = t + h;
        if (last != s->time) violation("lastSuccessfulTime = %.17g after a step to %.17g", last,
                                       s->time);
    } else if (st == fmi3Discard && known) {
        double t_after, x_after[N_STATES > 0 ? N_STATES : 1];
        if (read_time_and_states(s, &t_after, x_after) &&
            (t_after != t_before || memcmp(x_after, x_before, sizeof(double) * N_STATES)))
            violation("a discarded step moved the FMU (time %.17g -> %.17g)", t_before,
                      t_after);
    } else if (st > fmi3Discard) {
        s->time_known = 0;
    }
}

static void act_output_derivatives(Slot *s)
{
    const fmi3ValueReference vr[1] = {random_vr()};
    const fmi3Int32 order[1] = {1};
    double value[1];
    const size_t n = below(2);
    begin(s, F_GetOutputDerivatives);
    finish(s, api.GetOutputDerivatives(s->c, vr, n, order, value, n),
           (n > 0) || wrong_state(s, F_GetOutputDerivatives));
}

/* Directional and adjoint derivatives of the derivatives by the states (the declaration's
 * knowns), sometimes with a parameter as a known or sizes that do not match; the adjoint
 * of a seed equals the directional derivatives it weighs. */
static void act_derivatives(Slot *s)
{
    enum { MAX = 4 };
    fmi3ValueReference unknowns[MAX], knowns[MAX];
    double seed[MAX], out[MAX], columns[MAX][MAX];
    if (N_STATES == 0) return;
    const size_t nu = 1 + below(N_STATES < MAX ? N_STATES : MAX);
    const size_t nk = 1 + below(N_STATES < MAX ? N_STATES : MAX);
    int invalid = 0;
    for (size_t i = 0; i < nu; i++) unknowns[i] = STATE_VR[below(N_STATES)] + N_STATES;
    for (size_t j = 0; j < nk; j++) knowns[j] = STATE_VR[below(N_STATES)];
    for (size_t i = 0; i < nu; i++)   /* derivatives follow the states in value references */
        if (unknowns[i] >= N_VARS || VARS[unknowns[i]].kind != KIND_DERIVATIVE) invalid = 1;
    if (percent(10)) {
        for (unsigned vr = 0; vr < N_VARS; vr++)
            if (VARS[vr].kind == KIND_PARAMETER) {
                knowns[0] = vr, invalid = 1;
                break;
            }
    }
    const int wrong_size = percent(5);
    const int misuse = wrong_state(s, F_GetDirectionalDerivative) || invalid || wrong_size;
    for (size_t j = 0; j < nk; j++) {
        const double one = 1.0;
        begin(s, F_GetDirectionalDerivative);
        if (finish(s, api.GetDirectionalDerivative(s->c, unknowns, nu, knowns + j, 1, &one,
                                                   wrong_size ? 2 : 1, columns[j], nu),
                   misuse) != fmi3OK)
            return;
        require_finite("sensitivity", columns[j], nu);
    }
    for (size_t i = 0; i < nu; i++) seed[i] = uniform01() - 0.5;
    begin(s, F_GetAdjointDerivative);
    if (finish(s, api.GetAdjointDerivative(s->c, unknowns, nu, knowns, nk, seed, nu, out, nk),
               misuse) != fmi3OK)
        return;
    for (size_t j = 0; j < nk; j++) {
        double expected = 0.0, scale = 0.0;
        for (size_t i = 0; i < nu; i++) {
            expected += seed[i] * columns[j][i];
            scale += fabs(seed[i] * columns[j][i]);
        }
        if (fabs(out[j] - expected) > 1e-12 * scale + 1e-300)
            violation("adjoint %zu = %.17g, the directional derivatives give %.17g", j, out[j],
                      expected);
    }
}

static void act_get_state(Slot *s)
{
    begin(s, F_GetFMUState);
    if (finish(s, api.GetFMUState(s->c, &s->held), wrong_state(s, F_GetFMUState)) != fmi3OK)
        return;
    s->held_time = s->time;
    s->held_time_known = s->time_known;
    s->held_mirror = s->mirror;
    size_t size = 0;
    begin(s, F_SerializedFMUStateSize);
    if (finish(s, api.SerializedFMUStateSize(s->c, s->held, &size), 0) != fmi3OK) return;
    free(s->blob);
    s->blob = (fmi3Byte *)malloc(size);
    s->blob_size = size;
    begin(s, F_SerializeFMUState);
    if (finish(s, api.SerializeFMUState(s->c, s->held, s->blob, size), 0) != fmi3OK) {
        free(s->blob);
        s->blob = NULL;
    }
}

static void act_set_state(Slot *s)
{
    if (!s->held) return;
    begin(s, F_SetFMUState);
    if (finish(s, api.SetFMUState(s->c, s->held), wrong_state(s, F_SetFMUState)) == fmi3OK) {
        s->time = s->held_time;
        s->time_known = s->held_time_known;
        s->mirror = s->held_mirror;
    }
}

static void act_deserialize(Slot *s)
{
    if (!s->blob) return;
    fmi3Byte *copy = (fmi3Byte *)malloc(s->blob_size + 1);
    memcpy(copy, s->blob, s->blob_size);
    size_t size = s->blob_size;
    const unsigned how = below(3);          /* 0: intact, 1: a byte changed, 2: truncated */
    if (how == 1) copy[below((unsigned)size)] ^= (fmi3Byte)(1 + below(255));
    if (how == 2) size = below((unsigned)size);
    fmi3FMUState state = NULL;
    begin(s, F_DeserializeFMUState);
    const fmi3Status st = finish(s, api.DeserializeFMUState(s->c, copy, size, &state),
                                 wrong_state(s, F_DeserializeFMUState) || how != 0);
    if (st == fmi3OK && state) {
        begin(s, F_SetFMUState);
        if (finish(s, api.SetFMUState(s->c, state), 0) == fmi3OK) {
            s->time = s->held_time;
            s->time_known = s->held_time_known;
            s->mirror = s->held_mirror;
        }
        begin(s, F_FreeFMUState);
        finish(s, api.FreeFMUState(s->c, &state), 0);
    }
    free(copy);
}

/* A pointer that is not an FMU state of this binary (zeroed or random memory, or one the
 * other slot freed): every FMU-state function refuses it without touching it. */
static void act_forged_state(Slot *s)
{
    enum { SIZE = 4096 };
    unsigned char *forged = (unsigned char *)calloc(1, SIZE);
    if (percent(50))
        for (int k = 0; k < SIZE; k++) forged[k] = (unsigned char)below(256);
    fmi3FMUState state = forged;
    size_t size = 0;
    switch (below(4)) {
    case 0:
        begin(s, F_SetFMUState);
        finish(s, api.SetFMUState(s->c, state), 1);
        break;
    case 1:
        begin(s, F_FreeFMUState);
        finish(s, api.FreeFMUState(s->c, &state), 1);
        break;
    case 2:
        begin(s, F_SerializedFMUStateSize);
        finish(s, api.SerializedFMUStateSize(s->c, state, &size), 1);
        break;
    default:
        begin(s, F_GetFMUState);      /* into a state the FMU did not make */
        finish(s, api.GetFMUState(s->c, &state), 1);
        break;
    }
    free(forged);
}

static void act_free_state(Slot *s)
{
    if (!s->held) return;
    begin(s, F_FreeFMUState);
    finish(s, api.FreeFMUState(s->c, &s->held), wrong_state(s, F_FreeFMUState));
    drop_held(s);
}

/* ---- the modes ----------------------------------------------------------------------- */

/* Any action, in any state: the misuse the state machine must refuse. */
static void act_any(Slot *s)
{
    switch (below(23)) {
    case 0: act_initialize(s); break;
    case 1: act_simple(s, F_ExitInitializationMode); break;
    case 2: act_simple(s, F_EnterContinuousTimeMode); break;
    case 3: act_simple(s, F_EnterEventMode); break;
    case 4: act_simple(s, F_Terminate); break;
    case 5: act_simple(s, F_EnterConfigurationMode); break;
    case 6: act_simple(s, F_EnterStepMode); break;
    case 7: act_set_float64(s); break;
    case 8: act_get_float64(s); break;
    case 9: act_other_types(s); break;
    case 10: act_debug_logging(s); break;
    case 11: act_me_step(s, 1); break;
    case 12: act_do_step(s); break;
    case 13: act_me_arrays(s); break;
    case 14: act_update_discrete_states(s); break;
    case 15: act_derivatives(s); break;
    case 16: act_get_state(s); break;
    case 17: act_set_state(s); break;
    case 18: act_deserialize(s); break;
    case 19: act_free_state(s); break;
    case 20: act_output_derivatives(s); break;
    case 21: act_forged_state(s); break;
    default: act_simple(s, F_Reset); break;
    }
}

/* Mostly what moves an instance on from its state, sometimes anything at all. */
static void act_in_state(Slot *s)
{
    const unsigned r = below(100);
    if (r < 12) {
        act_any(s);
        return;
    }
    switch (s->mirror) {
    case O_INST:
        if (r < 45) act_set_float64(s); else if (r < 85) act_initialize(s);
        else if (r < 92) act_debug_logging(s); else act_get_state(s);
        break;
    case O_INIT:
        if (r < 35) act_set_float64(s); else if (r < 50) act_get_float64(s);
        else if (r < 80) act_simple(s, F_ExitInitializationMode);
        else if (r < 90) act_derivatives(s); else act_me_arrays(s);
        break;
    case O_EVENT:
        if (r < 45) act_simple(s, F_EnterContinuousTimeMode);
        else if (r < 65) act_update_discrete_states(s); else if (r < 80) act_get_float64(s);
        else if (r < 90) act_set_float64(s); else act_get_state(s);
        break;
    case O_CONT:
        if (r < 50) act_me_step(s, 1); else if (r < 60) act_get_float64(s);
        else if (r < 66) act_me_arrays(s); else if (r < 72) act_derivatives(s);
        else if (r < 78) act_get_state(s); else if (r < 83) act_set_state(s);
        else if (r < 88) act_deserialize(s); else if (r < 92) act_set_float64(s);
        else if (r < 96) act_simple(s, F_EnterEventMode); else act_simple(s, F_Terminate);
        break;
    case O_STEP:
        if (r < 55) act_do_step(s); else if (r < 64) act_get_float64(s);
        else if (r < 70) act_set_float64(s); else if (r < 76) act_derivatives(s);
        else if (r < 82) act_get_state(s); else if (r < 87) act_set_state(s);
        else if (r < 92) act_deserialize(s); else if (r < 95) act_output_derivatives(s);
        else act_simple(s, F_Terminate);
        break;
    default:      /* Terminated, after the end or an error */
        if (r < 35) act_get_float64(s); else if (r < 70) act_simple(s, F_Reset);
        else if (r < 80) act_set_state(s); else if (r < 88) act_deserialize(s);
        else act_free(s);
        break;
    }
}

static void fuzz(long n_calls)
{
    for (long k = 0; k < n_calls; k++) {
        Slot *s = &slots[below(N_SLOTS)];
        if (!s->c) act_instantiate(s);
        else if (s->mirror == O_FATAL || percent(1)) act_free(s);
        else act_in_state(s);
    }
    for (int k = 0; k < N_SLOTS; k++)
        if (slots[k].c) act_free(&slots[k]);
}

/* Run n_steps of a fresh initialized instance; returns its states (x) at the end. */
static int run_steps(Slot *s, int n_steps, double *x)
{
    fmi3Boolean a, b, c;
    double next;
    for (int k = 0; k < n_steps; k++) {
        if (s->me) {
            act_me_step(s, 0);
        } else {
            begin(s, F_DoStep);
            if (finish(s, api.DoStep(s->c, s->time, g_step, fmi3True, &a, &b, &c, &next), 0)
                != fmi3OK)
                return 0;
            s->time += g_step;
        }
    }
    double t;
    return read_time_and_states(s, &t, x);
}

/* instantiate / steps / FMU state and its serialized copy / the same steps again, which
 * must give the same bits / reset / free: ME and CS, n_cycles times. */
static void cycles(int n_cycles, int n_steps)
{
    double x1[N_STATES + 1], x2[N_STATES + 1], x3[N_STATES + 1];
    for (int k = 0; k < n_cycles; k++)
        for (int me = 0; me < 2; me++) {
            Slot *s = &slots[0];
            memset(s, 0, sizeof *s);
            begin(NULL, me ? F_InstantiateModelExchange : F_InstantiateCoSimulation);
            s->c = me ? api.InstantiateModelExchange("cycle", MODEL_GUID, NULL, fmi3False,
                                                     fmi3False, &g_env, log_message)
                      : api.InstantiateCoSimulation("cycle", MODEL_GUID, NULL, fmi3False,
                                                    fmi3False, fmi3False, fmi3False, NULL, 0,
                                                    &g_env, log_message, NULL);
            if (!s->c) {
                violation("instantiation failed");
                return;
            }
            s->me = me;
            s->mirror = O_INST;
            begin(s, F_EnterInitializationMode);
            finish(s, api.EnterInitializationMode(s->c, fmi3False, 0.0, 0.0, fmi3False, 0.0), 0);
            begin(s, F_ExitInitializationMode);
            finish(s, api.ExitInitializationMode(s->c), 0);
            s->mirror = me ? O_EVENT : O_STEP;
            if (me) {
                begin(s, F_EnterContinuousTimeMode);
                finish(s, api.EnterContinuousTimeMode(s->c), 0);
                s->mirror = O_CONT;
            }
            s->time = 0.0;
            s->time_known = 1;
            run_steps(s, n_steps, x1);
            act_get_state(s);
            const double t_held = s->time;
            if (!run_steps(s, n_steps, x2)) continue;
            fmi3FMUState copy = NULL;
            begin(s, F_DeserializeFMUState);
            finish(s, api.DeserializeFMUState(s->c, s->blob, s->blob_size, &copy), 0);
            begin(s, F_SetFMUState);
            finish(s, api.SetFMUState(s->c, copy), 0);
            s->time = t_held;
            if (run_steps(s, n_steps, x3) && memcmp(x2, x3, sizeof(double) * N_STATES))
                violation("a deserialized state did not continue bit for bit (%s)",
                          me ? "ME" : "CS");
            begin(s, F_FreeFMUState);
            finish(s, api.FreeFMUState(s->c, &copy), 0);
            act_free_state(s);
            act_simple(s, F_Reset);
            act_free(s);
        }
}

static void report(void)
{
    long total = 0;
    for (int f = 0; f < F_COUNT; f++) {
        const Stats *st = &g_stats[f];
        total += st->total;
        if (!st->total) continue;
        printf("CALLS %s %ld %ld %ld %ld %ld %ld %ld %.6f %.6f\n", FN_NAME[f], st->total,
               st->by_status[0], st->by_status[1], st->by_status[2], st->by_status[3],
               st->by_status[4], st->misuse, st->seconds, st->max_seconds);
    }
    for (int k = 0; k < g_n_said; k++)
        printf("MSG\t%s\t%d\t%ld\t%s\n", g_said[k].fn >= 0 ? FN_NAME[g_said[k].fn] : "-",
               g_said[k].status, g_said[k].count, g_said[k].text);
    printf("TOTAL %ld\nVIOLATIONS %d\n", total, g_violations);
}

int main(int argc, char **argv)
{
    if (argc < 5 || !load(argv[1])) {
        fprintf(stderr, "usage: %s LIB.so fuzz SEED N_CALLS STEP | cycles N_CYCLES N_STEPS "
                "STEP\n", argv[0]);
        return 2;
    }
    if (!strcmp(argv[2], "fuzz") && argc >= 6) {
        g_seed = strtoull(argv[3], NULL, 10);
        g_rng ^= g_seed * 0x9e3779b97f4a7c15ull + 1;
        g_step = atof(argv[5]);
        fuzz(atol(argv[4]));
    } else if (!strcmp(argv[2], "cycles") && argc >= 6) {
        g_step = atof(argv[5]);
        cycles(atoi(argv[3]), atoi(argv[4]));
        if (!g_violations) printf("CYCLES %d OK\n", atoi(argv[3]));
    } else {
        fprintf(stderr, "unknown mode %s\n", argv[2]);
        return 2;
    }
    report();
    return g_violations ? 1 : 0;
}
