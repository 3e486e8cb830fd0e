/* A fuzzer of the FMI 2.0 C API of one of our FMUs.
 *
 * It loads the FMU's shared library (dlopen) and drives up to three instances with random
 * call sequences and hostile arguments: calls in the wrong state, unknown value references,
 * wrong array sizes, NaN/Inf/huge values for parameters, inputs, states and times, repeated
 * instantiate/free, reset mid-run, corrupted, truncated and forged serialized FMU states,
 * FMU states of another model. Built against fuzz_model.h, which tests/fuzz/harness.py
 * writes from the model's declaration (variables.toml), never against the FMU's config.h:
 * the oracles below share no table and no check with the FMI layer they test. In the
 * tests it runs with AddressSanitizer and UndefinedBehaviorSanitizer.
 *
 * Oracles (a failure prints "VIOLATION" and makes the exit code 1):
 *   - a call that the FMI 2.0 state machine forbids, or whose arguments are definitely
 *     invalid, returns fmi2Discard or fmi2Error (never fmi2OK);
 *   - every fmi2Discard/fmi2Error/fmi2Fatal of an instance comes with a logged message,
 *     and a failed fmi2Instantiate logs why;
 *   - values returned with fmi2OK are finite (never NaN);
 *   - after a discarded step the FMU keeps a finite last valid state;
 *   - an FMU's own serialized state deserializes; any changed byte is rejected;
 *   - restoring a state reproduces the run bit for bit (mode "cycles").
 *
 * usage: fmi_fuzz LIB.so fuzz SEED N_CALLS STEP [OTHER_LIB.so OTHER_GUID]
 *        fmi_fuzz LIB.so cycles N_CYCLES N_STEPS STEP
 *        fmi_fuzz LIB.so threads N_CYCLES N_STEPS STEP N_THREADS   (cycles in parallel)
 * STEP is a typical communication step in FMU time units. FMI_FUZZ_TRACE_STEP=K in the
 * environment prints the instance's variables before call K if it is an fmi2DoStep (to
 * reproduce a slow or failing step). Prints a summary on stdout:
 * "CALLS fn total ok warning discard error fatal misuse" lines and "MSG fn status count
 * text" lines (messages with numbers replaced by '#'). */

#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <pthread.h>
#include <time.h>

#include "fmi2Functions.h"

#include "fuzz_model.h"     /* VARS[], N_VARS, STATE_VR[], ...: from the declaration */

/* ---- the API, loaded by name ------------------------------------------------------- */

#define FMI_FUNCTIONS(X)                                                                 \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance)   \
    X(SetupExperiment) X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate)  \
    X(Reset) X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) X(SetReal) X(SetInteger) \
    X(SetBoolean) X(SetString) X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate)              \
    X(SerializedFMUstateSize) X(SerializeFMUstate) X(DeSerializeFMUstate)                 \
    X(GetDirectionalDerivative) X(EnterEventMode) X(NewDiscreteStates)                    \
    X(EnterContinuousTimeMode) X(CompletedIntegratorStep) X(SetTime)                      \
    X(SetContinuousStates) X(GetDerivatives) X(GetEventIndicators) X(GetContinuousStates) \
    X(GetNominalsOfContinuousStates) X(SetRealInputDerivatives)                           \
    X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) X(GetStatus) X(GetRealStatus)     \
    X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

typedef struct Api {
#define API_FIELD(n) fmi2##n##TYPE *n;
    FMI_FUNCTIONS(API_FIELD)
#undef API_FIELD
} Api;

enum {
#define FN_ENUM(n) F_##n,
    FMI_FUNCTIONS(FN_ENUM)
#undef FN_ENUM
    F_COUNT
};

static const char *const FN_NAME[F_COUNT] = {
#define FN_STR(n) "fmi2" #n,
    FMI_FUNCTIONS(FN_STR)
#undef FN_STR
};

static int load_api(Api *api, const char *path)
{
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        return 0;
    }
#define API_LOAD(n)                                                    \
    *(void **)(&api->n) = dlsym(lib, "fmi2" #n);                       \
    if (!api->n) {                                                     \
        fprintf(stderr, "%s: missing fmi2" #n "\n", path);             \
        return 0;                                                      \
    }
    FMI_FUNCTIONS(API_LOAD)
#undef API_LOAD
    return 1;   /* never dlclose'd: sanitizer reports keep their symbols */
}

/* ---- random numbers (splitmix64: reproducible from the seed) ------------------------- */

static uint64_t rng_state;

static uint64_t rnd64(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static unsigned rnd(unsigned n) { return n ? (unsigned)(rnd64() % n) : 0; }
static double unif(void) { return (double)(rnd64() >> 11) * (1.0 / 9007199254740992.0); }
static double normal(void)
{
    const double u = unif() + 1e-300, v = unif();
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}
static int chance(unsigned percent) { return rnd(100) < percent; }

/* ---- the logger and the record of what the FMU said -------------------------------- */

static int g_env_token;                 /* componentEnvironment we pass */
/* per thread: mode "threads" runs the cycles in parallel (ThreadSanitizer) */
static _Thread_local int g_current_fn = -1;   /* the call in progress */
static _Thread_local int g_messages;          /* messages with status >= Warning in the call */
static int g_violations;
static int g_echo_log;                  /* mode "cycles": print what the FMU says */
static long g_call_index;
static uint64_t g_seed;

#define MAX_TEMPLATES 1024
typedef struct Template {
    int fn, status;
    long count;
    char text[240];
} Template;
static Template g_templates[MAX_TEMPLATES];
static int g_n_templates;

static const char *g_context = "";    /* the instance in use: type and mirror state */

static void violation(const char *format, ...)
{
    va_list args;
    va_start(args, format);
    fprintf(stderr, "VIOLATION (seed %llu, call %ld, %s, %s): ", (unsigned long long)g_seed,
            g_call_index, g_current_fn >= 0 ? FN_NAME[g_current_fn] : "-", g_context);
    vfprintf(stderr, format, args);
    fputc('\n', stderr);
    va_end(args);
    if (++g_violations >= 50) {
        fprintf(stderr, "too many violations, stopping\n");
        exit(1);
    }
}

/* The message with numbers replaced by '#', so that one kind of failure is one template. */
static void remember(int fn, int status, const char *text)
{
    char t[240];
    size_t j = 0;
    for (size_t k = 0; text[k] && j + 1 < sizeof t; k++) {
        const char ch = text[k];
        const int after_name = k > 0 && ((text[k - 1] >= 'a' && text[k - 1] <= 'z') ||
                                         (text[k - 1] >= 'A' && text[k - 1] <= 'Z') ||
                                         text[k - 1] == '_');
        const int numeric = (ch >= '0' && ch <= '9' && !after_name) ||
            ((ch == '.' || ch == '-' || ch == '+' || ch == 'e') && j > 0 && t[j - 1] == '#' &&
             text[k + 1] >= '0' && text[k + 1] <= '9');
        if (numeric) {
            if (j == 0 || t[j - 1] != '#') t[j++] = '#';
        } else {
            t[j++] = ch;
        }
    }
    t[j] = '\0';
    for (int k = 0; k < g_n_templates; k++) {
        Template *m = &g_templates[k];
        if (m->fn == fn && m->status == status && strcmp(m->text, t) == 0) {
            m->count++;
            return;
        }
    }
    if (g_n_templates < MAX_TEMPLATES) {
        Template *m = &g_templates[g_n_templates++];
        m->fn = fn;
        m->status = status;
        m->count = 1;
        memcpy(m->text, t, sizeof t);
    }
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    if (env != (void *)&g_env_token) violation("logger called with a foreign environment");
    if (!name || !category || !message) {
        violation("logger called with a NULL string");
        return;
    }
    char text[2048];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    if (status >= fmi2Warning) {
        if (g_echo_log) fprintf(stderr, "[%s|%d|%s] %s\n", name, (int)status, category, text);
        g_messages++;
        if (!text[0]) violation("empty log message with status %d", (int)status);
        remember(g_current_fn, (int)status, text);
    }
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, &g_env_token};

/* ---- the FMI 2.0 state machine, as the standard gives it (sections 3.2.3, 4.2.4) ----- */

enum {
    M_INST = 1 << 0, M_INIT = 1 << 1, M_CONT = 1 << 2, M_EVENT = 1 << 3, M_STEPC = 1 << 4,
    M_STEPF = 1 << 5, M_TERM = 1 << 6, M_ERROR = 1 << 7, M_FATAL = 1 << 8,
    M_UNKNOWN = 1 << 9       /* after a forged FMU state: no state-machine oracle */
};

/* The states in which the standard allows a function. A little permissive where the
 * tables are open to reading: the oracle only requires failure outside these. */
static unsigned std_allowed(int fn, int type)
{
    const unsigned me_live = M_INST | M_INIT | M_CONT | M_EVENT | M_TERM | M_ERROR;
    const unsigned cs_live = M_INST | M_INIT | M_STEPC | M_STEPF | M_TERM | M_ERROR;
    const int me = type == fmi2ModelExchange;
    switch (fn) {
    case F_GetTypesPlatform: case F_GetVersion: return ~0u;
    case F_SetDebugLogging: case F_FreeInstance: case F_Reset:
    case F_GetFMUstate: case F_SetFMUstate: case F_FreeFMUstate:
    case F_SerializedFMUstateSize: case F_SerializeFMUstate: case F_DeSerializeFMUstate:
        return me ? me_live : cs_live;
    case F_SetupExperiment: case F_EnterInitializationMode: return M_INST;
    case F_ExitInitializationMode: return M_INIT;
    case F_Terminate: return me ? (M_CONT | M_EVENT) : (M_STEPC | M_STEPF);
    case F_GetReal: case F_GetInteger: case F_GetBoolean: case F_GetString:
    case F_GetDirectionalDerivative:
        return me ? (M_INIT | M_CONT | M_EVENT | M_TERM | M_ERROR)
                  : (M_INIT | M_STEPC | M_STEPF | M_TERM | M_ERROR);
    case F_SetReal: case F_SetInteger: case F_SetBoolean: case F_SetString:
        return me ? (M_INST | M_INIT | M_CONT | M_EVENT) : (M_INST | M_INIT | M_STEPC);
    /* Model Exchange only */
    case F_EnterEventMode: return me ? (M_CONT | M_EVENT) : 0;
    case F_NewDiscreteStates: return me ? M_EVENT : 0;
    case F_EnterContinuousTimeMode: return me ? M_EVENT : 0;
    case F_CompletedIntegratorStep: return me ? M_CONT : 0;
    case F_SetTime: case F_SetContinuousStates: return me ? (M_CONT | M_EVENT) : 0;
    case F_GetDerivatives: case F_GetEventIndicators: case F_GetContinuousStates:
        return me ? (M_INIT | M_CONT | M_EVENT | M_TERM | M_ERROR) : 0;
    case F_GetNominalsOfContinuousStates: return me ? me_live : 0;
    /* Co-Simulation only */
    case F_SetRealInputDerivatives: return me ? 0 : (M_INST | M_INIT | M_STEPC);
    case F_GetRealOutputDerivatives: return me ? 0 : (M_STEPC | M_STEPF | M_TERM | M_ERROR);
    case F_DoStep: return me ? 0 : M_STEPC;
    case F_CancelStep: return 0;           /* only while an asynchronous step runs */
    case F_GetStatus: case F_GetRealStatus: case F_GetIntegerStatus: case F_GetBooleanStatus:
    case F_GetStringStatus:
        return me ? 0 : (M_STEPC | M_STEPF | M_TERM);
    default: return 0;
    }
}

/* ---- instances, FMU states and serialized states ----------------------------------- */

#define N_SLOTS 3
#define N_HELD 6

typedef struct Held {          /* an FMU state and what the mirror knew when it was taken */
    fmi2FMUstate state;
    unsigned mirror;
    double time;
    int type, extreme;
} Held;

typedef struct Blob {
    fmi2Byte *data;
    size_t size;
    unsigned mirror;
    double time;
    int type, extreme;
} Blob;

typedef struct Slot {
    fmi2Component c;
    int type;
    unsigned mirror;
    double time;               /* the FMU's time as far as the mirror knows */
    int time_known;
    double stop_time;
    int stop_defined;
    double start_time;
    int extreme;               /* parameters or states far outside their usual scale */
    Held held[N_HELD];
    Blob blob[N_HELD];
} Slot;

static Api api;
static Slot slots[N_SLOTS];
static double g_step = 0.01;

typedef struct Stats {
    long total, by_status[6], misuse, misuse_ok;
    double seconds, max_seconds;
} Stats;
static Stats g_stats[F_COUNT];

static double g_call_start;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Start a call: the logger attributes messages to it. */
static void begin(int fn)
{
    g_current_fn = fn;
    g_messages = 0;
    g_call_index++;
    g_call_start = now();
}

/* Finish a call: the generic oracles, the statistics and the mirror's error states. */
static const char *mirror_name(unsigned m)
{
    switch (m) {
    case M_INST: return "Instantiated";
    case M_INIT: return "InitializationMode";
    case M_CONT: return "ContinuousTimeMode";
    case M_EVENT: return "EventMode";
    case M_STEPC: return "StepComplete";
    case M_STEPF: return "StepFailed";
    case M_TERM: return "Terminated";
    case M_ERROR: return "Error";
    case M_FATAL: return "Fatal";
    default: return "unknown";
    }
}

static fmi2Status finish(Slot *s, fmi2Status status, int misuse)
{
    const int fn = g_current_fn;
    static char context[80];
    if (s && s->c)
        snprintf(context, sizeof context, "%s instance in %s",
                 s->type == fmi2ModelExchange ? "ME" : "CS", mirror_name(s->mirror));
    else
        snprintf(context, sizeof context, "no instance");
    g_context = context;
    Stats *st = &g_stats[fn];
    const double seconds = now() - g_call_start;
    st->seconds += seconds;
    if (seconds > 1.0)
        fprintf(stderr, "SLOW (seed %llu, call %ld): %s took %.1f s\n",
                (unsigned long long)g_seed, g_call_index, FN_NAME[fn], seconds);
    if (seconds > st->max_seconds) st->max_seconds = seconds;
    st->total++;
    if ((int)status < 0 || (int)status > fmi2Pending) {
        violation("returned %d, not an fmi2Status", (int)status);
        return status;
    }
    st->by_status[status]++;
    if (status == fmi2Pending) violation("fmi2Pending from a synchronous FMU");
    if (misuse) {
        st->misuse++;
        if (status <= fmi2Warning) {
            st->misuse_ok++;
            violation("a definite misuse returned %s", status == fmi2OK ? "fmi2OK" : "fmi2Warning");
        }
    }
    if (s && s->c && status >= fmi2Discard && g_messages == 0)
        violation("returned status %d without a log message", (int)status);
    if (s && s->c) {
        if (status == fmi2Error) s->mirror = M_ERROR;
        if (status == fmi2Fatal) s->mirror = M_FATAL;
    }
    return status;
}

/* Is a call in the wrong state for the standard? (unknown mirror: cannot tell) */
static int wrong_state(const Slot *s, int fn)
{
    if (s->mirror & M_UNKNOWN) return 0;
    return !(std_allowed(fn, s->type) & s->mirror);
}

static void require_finite(const char *what, const double *x, size_t n)
{
    for (size_t k = 0; k < n; k++)
        if (!isfinite(x[k])) {
            violation("%s[%zu] = %g returned with fmi2OK", what, k, x[k]);
            return;
        }
}

/* ---- values ------------------------------------------------------------------------- */

static double hostile_double(void)
{
    switch (rnd(13)) {
    case 0: return NAN;
    case 1: return -NAN;
    case 2: return INFINITY;
    case 3: return -INFINITY;
    case 4: return DBL_MAX;
    case 5: return -DBL_MAX;
    case 6: return 1e300;
    case 7: return -1e300;
    case 8: return 4.9406564584124654e-324;   /* the smallest subnormal */
    case 9: return -0.0;
    case 10: return 1e-300;
    case 11: return 1e17 * (chance(50) ? 1 : -1);
    default: {
        uint64_t bits = rnd64();
        double x;
        memcpy(&x, &bits, sizeof x);
        return x;
    }
    }
}

/* A value near the variable's declared start or inside its declared range. */
static double plausible(unsigned vr)
{
    const FuzzVar *vi = &VARS[vr];
    const int lo = isfinite(vi->min), hi = isfinite(vi->max);
    if (lo && hi && chance(70)) return vi->min + (vi->max - vi->min) * unif();
    const double scale = (fabs(vi->start) + 1.0) * pow(10.0, -2.0 + 3.0 * unif());
    double x = vi->start + scale * normal();
    if (lo && x < vi->min) x = vi->min + (vi->min - x);
    if (hi && x > vi->max) x = vi->max - (x - vi->max);
    return x;
}

static double value_for(unsigned vr)
{
    if (vr >= N_VARS) return normal();
    const FuzzVar *vi = &VARS[vr];
    const unsigned r = rnd(100);
    if (vr == VR_cs_max_step || vr == VR_cs_fixed_step) {
        /* a tiny positive step is refused at once; a merely small one would only make
         * the fuzzer slow (a million internal steps per call) */
        if (r < 40) return 0.0;
        if (r < 80) return g_step * pow(10.0, -1.0 + 2.0 * unif());
        if (r < 90) return 1e-10 * g_step * unif();
        return hostile_double();
    }
    if (vi->multiple > 0.0 && r < 60) return vi->multiple * (double)(1 + rnd(9));
    if (r < 55) return plausible(vr);
    if (r < 67) return vi->start;
    if (r < 74) return chance(50) ? vi->min : vi->max;
    if (r < 88) return hostile_double();
    return (chance(50) ? 1 : -1) * pow(10.0, -12.0 + 24.0 * unif());
}

/* Does the declaration accept x for this variable? The closed interval [accept_lo,
 * accept_hi] holds finite numbers only (NaN and +-Inf fall outside), open ends already
 * moved to the next double by the harness. */
static int in_declared_range(unsigned vr, double x)
{
    const FuzzVar *vi = &VARS[vr];
    return vi->accept_lo <= x && x <= vi->accept_hi &&
           (vi->multiple == 0.0 || fmod(x, vi->multiple) == 0.0);
}

/* A value that the FMU accepts but that makes the physics stiff or fast: integrating it
 * is legitimate but slow, so the fuzzer then takes only short steps. */
static int extreme_value(unsigned vr, double x)
{
    if (vr >= N_VARS) return 0;
    const FuzzVar *vi = &VARS[vr];
    if (vr == VR_cs_tolerance) return x < 1e-12;
    if (vi->kind != KIND_PARAMETER && vi->kind != KIND_STATE && vi->kind != KIND_INPUT) return 0;
    return fabs(x) > 1e3 * (fabs(vi->start) + 1.0) ||
           (x != 0.0 && fabs(x) < 1e-6 * fabs(vi->start));
}

static unsigned random_vr(void)
{
    const unsigned r = rnd(100);
    if (r < 82) return rnd(N_VARS);
    if (r < 87) return N_VARS;
    if (r < 92) return N_VARS + 1 + rnd(1000);
    if (r < 96) return UINT_MAX - rnd(3);
    return 0x80000000u + rnd(1000);
}

/* Would the standard let fmi2SetReal change this variable in this state? (the harness
 * derives the two flags from causality, variability and initial) */
static int settable(const Slot *s, unsigned vr)
{
    if (vr >= N_VARS) return 0;
    const unsigned before_init = M_INST | M_INIT | M_UNKNOWN;   /* unknown: cannot tell */
    return VARS[vr].set_running || (VARS[vr].set_before_init && (s->mirror & before_init));
}

static unsigned random_vr_of_kind(int kind)
{
    unsigned found[N_VARS];
    int n = 0;
    for (unsigned k = 0; k < N_VARS; k++)
        if (VARS[k].kind == kind && VARS[k].type == TYPE_REAL) found[n++] = k;
    return n ? found[rnd((unsigned)n)] : rnd(N_VARS);
}

/* ---- actions -------------------------------------------------------------------------- */

static void free_slot(Slot *s);

static void act_instantiate(Slot *s, int hostile)
{
    if (s->c) free_slot(s);
    int type = chance(50) ? fmi2ModelExchange : fmi2CoSimulation;
    const char *name = "fuzz";
    const char *guid = MODEL_GUID;
    const fmi2CallbackFunctions *cb = &CALLBACKS;
    fmi2CallbackFunctions no_logger = CALLBACKS;
    no_logger.logger = NULL;
    char long_name[5000];
    int expect_null = 0;
    if (hostile) {
        switch (rnd(8)) {
        case 0: name = NULL; expect_null = 1; break;
        case 1: name = ""; expect_null = 1; break;
        case 2: guid = "{00000000-0000-0000-0000-000000000000}"; expect_null = 1; break;
        case 3: guid = NULL; expect_null = 1; break;
        case 4: type = (int)rnd(7) + 2; expect_null = 1; break;
        case 5: cb = NULL; expect_null = 1; break;
        case 6: cb = &no_logger; expect_null = 1; break;
        default:
            memset(long_name, '%', sizeof long_name - 1);   /* format characters, long */
            memcpy(long_name, "%s%n%x", 6);
            long_name[sizeof long_name - 1] = '\0';
            name = long_name;
        }
    }
    begin(F_Instantiate);
    fmi2Component c = api.Instantiate(name, (fmi2Type)type, guid, chance(80) ? "file:///nowhere" : NULL,
                                      cb, fmi2False, chance(20) ? fmi2True : fmi2False);
    g_stats[F_Instantiate].total++;
    if (expect_null) g_stats[F_Instantiate].misuse++;
    if (c && expect_null) {
        violation("fmi2Instantiate accepted invalid arguments");
        g_stats[F_Instantiate].misuse_ok++;
    }
    if (!c) {
        g_stats[F_Instantiate].by_status[fmi2Error]++;
        if (cb && cb->logger && g_messages == 0)
            violation("fmi2Instantiate returned NULL without a log message");
        if (!expect_null) violation("fmi2Instantiate failed for valid arguments");
        return;
    }
    g_stats[F_Instantiate].by_status[fmi2OK]++;
    memset(s, 0, sizeof *s);
    s->c = c;
    s->type = type;
    s->mirror = M_INST;
    s->time = 0.0;
    s->time_known = 1;
}

static void free_slot(Slot *s)
{
    if (!s->c) return;
    for (int k = 0; k < N_HELD; k++) {
        if (s->held[k].state) {
            begin(F_FreeFMUstate);
            const int misuse = wrong_state(s, F_FreeFMUstate);
            const fmi2Status st = finish(s, api.FreeFMUstate(s->c, &s->held[k].state), misuse);
            /* a refused free (e.g. after Fatal) leaves the state to the layer, which keeps
             * every live state it handed out (never freed behind its back) */
            (void)st;
            s->held[k].state = NULL;
        }
        free(s->blob[k].data);
        s->blob[k].data = NULL;
    }
    begin(F_FreeInstance);
    api.FreeInstance(s->c);
    g_stats[F_FreeInstance].total++;
    g_stats[F_FreeInstance].by_status[fmi2OK]++;
    memset(s, 0, sizeof *s);
}

static void act_setup(Slot *s)
{
    const int misuse_state = wrong_state(s, F_SetupExperiment);
    fmi2Boolean tol_defined = chance(50), stop_defined = chance(40);
    double tol = chance(80) ? pow(10.0, -12.0 + 10.0 * unif()) : hostile_double();
    double start = chance(70) ? 0.0 : (chance(70) ? g_step * 100 * normal() : hostile_double());
    if (chance(3)) start = 1e16 * (0.5 + unif());   /* huge: a step may not move time at all */
    double stop = start + g_step * pow(10.0, 4.0 * unif());
    if (chance(15)) stop = chance(50) ? hostile_double() : start - 1.0;
    int misuse = misuse_state || !isfinite(start) ||
                 (stop_defined && !(isfinite(stop) && stop >= start)) ||
                 (tol_defined && !(isfinite(tol) && tol > 0));
    begin(F_SetupExperiment);
    const fmi2Status st = finish(s, api.SetupExperiment(s->c, tol_defined, tol, start,
                                                       stop_defined, stop), misuse);
    if (st == fmi2OK) {
        s->start_time = start;
        s->time = start;
        s->time_known = 1;
        s->stop_defined = stop_defined;
        s->stop_time = stop;
    }
}

static void act_simple(Slot *s, int fn)
{
    const int misuse = wrong_state(s, fn);
    fmi2Status st = fmi2Error;
    begin(fn);
    switch (fn) {
    case F_EnterInitializationMode: st = api.EnterInitializationMode(s->c); break;
    case F_ExitInitializationMode: st = api.ExitInitializationMode(s->c); break;
    case F_Terminate: st = api.Terminate(s->c); break;
    case F_Reset: st = api.Reset(s->c); break;
    case F_EnterEventMode: st = api.EnterEventMode(s->c); break;
    case F_EnterContinuousTimeMode: st = api.EnterContinuousTimeMode(s->c); break;
    case F_CancelStep: st = api.CancelStep(s->c); break;
    default: return;
    }
    finish(s, st, misuse);
    if (st > fmi2Warning) return;
    switch (fn) {
    case F_EnterInitializationMode: s->mirror = M_INIT; break;
    case F_ExitInitializationMode:
        s->mirror = s->type == fmi2ModelExchange ? M_EVENT : M_STEPC;
        break;
    case F_Terminate: s->mirror = M_TERM; break;
    case F_Reset:
        s->mirror = M_INST;
        s->extreme = 0;
        s->time = 0.0;
        s->time_known = 1;
        s->stop_defined = 0;
        break;
    case F_EnterEventMode: s->mirror = M_EVENT; break;
    case F_EnterContinuousTimeMode: s->mirror = M_CONT; break;
    default: break;
    }
}

/* A sequence that brings an instantiated FMU into its running state. */
static void act_initialize(Slot *s)
{
    if (s->mirror != M_INST) return;
    begin(F_SetupExperiment);
    s->stop_defined = chance(30);
    s->stop_time = s->stop_defined ? g_step * (10 + rnd(1000)) : 0.0;
    if (finish(s, api.SetupExperiment(s->c, fmi2False, 0.0, 0.0, (fmi2Boolean)s->stop_defined,
                                      s->stop_time), 0) != fmi2OK)
        return;
    s->time = 0.0;
    s->time_known = 1;
    act_simple(s, F_EnterInitializationMode);
    if (s->mirror != M_INIT) return;
    /* a few parameters, mostly valid */
    const int n = (int)rnd(4);
    for (int k = 0; k < n; k++) {
        const unsigned vr = random_vr_of_kind(chance(70) ? KIND_PARAMETER : KIND_STATE);
        const double x = chance(85) ? plausible(vr) : value_for(vr);
        const int misuse = !settable(s, vr) || !in_declared_range(vr, x);
        begin(F_SetReal);
        if (finish(s, api.SetReal(s->c, &vr, 1, &x), misuse) == fmi2OK && extreme_value(vr, x))
            s->extreme = 1;
        if (s->mirror != M_INIT) return;
    }
    act_simple(s, F_ExitInitializationMode);
    if (s->type == fmi2ModelExchange && s->mirror == M_EVENT) {
        fmi2EventInfo info;
        begin(F_NewDiscreteStates);
        finish(s, api.NewDiscreteStates(s->c, &info), 0);
        if (s->mirror == M_EVENT) act_simple(s, F_EnterContinuousTimeMode);
    }
}

static void act_set_debug_logging(Slot *s)
{
    const char *names[8];
    size_t n = rnd(5);
    int misuse = wrong_state(s, F_SetDebugLogging);
    for (size_t k = 0; k < n; k++) {
        const unsigned r = rnd(10);
        if (r < 6) names[k] = LOG_CATEGORY[rnd(N_LOG_CATEGORIES)];
        else if (r < 8) { names[k] = "logNoSuchCategory"; misuse = 1; }
        else if (r < 9) { names[k] = ""; misuse = 1; }
        else { names[k] = NULL; misuse = 1; }
    }
    const int null_array = n > 0 && chance(5);
    if (null_array) misuse = 1;
    begin(F_SetDebugLogging);
    finish(s, api.SetDebugLogging(s->c, chance(50), n, null_array ? NULL : names), misuse);
}

static void act_set_real(Slot *s)
{
    const int fn = F_SetReal;
    size_t n = rnd(6);
    unsigned *vr = malloc((n ? n : 1) * sizeof *vr);
    double *x = malloc((n ? n : 1) * sizeof *x);
    int misuse = wrong_state(s, fn);
    for (size_t k = 0; k < n; k++) {
        vr[k] = chance(60) ? random_vr_of_kind(chance(50) ? KIND_INPUT : KIND_PARAMETER)
                           : random_vr();
        x[k] = value_for(vr[k]);
        if (!settable(s, vr[k]) || !in_declared_range(vr[k], x[k])) misuse = 1;
    }
    const int null_vr = n > 0 && chance(3), null_x = n > 0 && chance(3);
    if (null_vr || null_x) misuse = 1;
    begin(fn);
    const fmi2Status st = finish(s, api.SetReal(s->c, null_vr ? NULL : vr, n, null_x ? NULL : x),
                                 misuse);
    for (size_t k = 0; k < n && st == fmi2OK; k++) s->extreme |= extreme_value(vr[k], x[k]);
    if (st == fmi2OK && n > 0 && !misuse && chance(50)) {
        /* what was set reads back (where reading is allowed) */
        if (std_allowed(F_GetReal, s->type) & s->mirror) {
            double *y = malloc(n * sizeof *y);
            begin(F_GetReal);
            const fmi2Status g = finish(s, api.GetReal(s->c, vr, n, y), 0);
            if (g == fmi2OK)
                for (size_t k = 0; k < n; k++) {
                    int later = 0;      /* a later duplicate vr overrides */
                    for (size_t j = k + 1; j < n; j++) later |= vr[j] == vr[k];
                    if (!later && VARS[vr[k]].kind != KIND_STATE && y[k] != x[k])
                        violation("%s set to %.17g reads back as %.17g", VARS[vr[k]].name,
                                  x[k], y[k]);
                }
            free(y);
        }
    }
    free(vr);
    free(x);
}

static void act_get(Slot *s, int fn)
{
    size_t n = rnd(8);
    unsigned *vr = malloc((n ? n : 1) * sizeof *vr);
    int misuse = wrong_state(s, fn);
    for (size_t k = 0; k < n; k++) {
        vr[k] = random_vr();
        const int real = vr[k] < N_VARS && VARS[vr[k]].type == TYPE_REAL;
        const int integer = vr[k] < N_VARS && VARS[vr[k]].type == TYPE_INTEGER;
        if ((fn == F_GetReal && !real) || (fn == F_GetInteger && !integer) ||
            fn == F_GetBoolean || fn == F_GetString)
            misuse = 1;
    }
    const int null_vr = n > 0 && chance(3);
    if (null_vr) misuse = 1;
    begin(fn);
    fmi2Status st = fmi2Error;
    if (fn == F_GetReal) {
        double *y = malloc((n ? n : 1) * sizeof *y);
        st = finish(s, api.GetReal(s->c, null_vr ? NULL : vr, n, y), misuse);
        if (st == fmi2OK) require_finite("fmi2GetReal value", y, n);
        free(y);
    } else if (fn == F_GetInteger) {
        fmi2Integer *y = malloc((n ? n : 1) * sizeof *y);
        st = finish(s, api.GetInteger(s->c, null_vr ? NULL : vr, n, y), misuse);
        free(y);
    } else if (fn == F_GetBoolean) {
        fmi2Boolean *y = malloc((n ? n : 1) * sizeof *y);
        st = finish(s, api.GetBoolean(s->c, null_vr ? NULL : vr, n, y), misuse || n > 0);
        free(y);
    } else {
        fmi2String *y = malloc((n ? n : 1) * sizeof *y);
        st = finish(s, api.GetString(s->c, null_vr ? NULL : vr, n, y), misuse || n > 0);
        free(y);
    }
    (void)st;
    free(vr);
}

static void act_set_other_types(Slot *s)
{
    const int fn = rnd(3) == 0 ? F_SetInteger : (chance(50) ? F_SetBoolean : F_SetString);
    size_t n = rnd(4);
    unsigned *vr = malloc((n ? n : 1) * sizeof *vr);
    for (size_t k = 0; k < n; k++) vr[k] = random_vr();
    /* we have no settable Integer, Boolean or String variables */
    const int misuse = wrong_state(s, fn) || n > 0;
    begin(fn);
    if (fn == F_SetInteger) {
        fmi2Integer *y = malloc((n ? n : 1) * sizeof *y);
        for (size_t k = 0; k < n; k++) y[k] = (fmi2Integer)rnd64();
        finish(s, api.SetInteger(s->c, vr, n, y), misuse);
        free(y);
    } else if (fn == F_SetBoolean) {
        fmi2Boolean *y = malloc((n ? n : 1) * sizeof *y);
        for (size_t k = 0; k < n; k++) y[k] = (fmi2Boolean)rnd(3);
        finish(s, api.SetBoolean(s->c, vr, n, y), misuse);
        free(y);
    } else {
        fmi2String *y = malloc((n ? n : 1) * sizeof *y);
        for (size_t k = 0; k < n; k++) y[k] = chance(50) ? "%s%s%n" : NULL;
        finish(s, api.SetString(s->c, vr, n, y), misuse);
        free(y);
    }
    free(vr);
}

/* An array of n doubles, allocated with exactly max(n, 1) elements (up to a cap): an FMU
 * that touched more than it was given is caught by AddressSanitizer. */
static double *exact_array(size_t n)
{
    const size_t m = n == 0 ? 1 : (n > 64 ? 64 : n);
    return calloc(m, sizeof(double));
}

static size_t random_count(size_t right)
{
    const unsigned r = rnd(100);
    if (r < 80) return right;
    if (r < 88) return right + 1;
    if (r < 94) return right > 0 ? right - 1 : 0;
    if (r < 97) return 0;
    return SIZE_MAX - rnd(2);
}

static void check_states_kept(Slot *s, const char *after)
{
    if (N_STATES == 0 || !(std_allowed(F_GetReal, s->type) & s->mirror)) return;
    double x[N_STATES > 0 ? N_STATES : 1];
    begin(F_GetReal);
    const fmi2Status st = finish(s, api.GetReal(s->c, STATE_VR, N_STATES, x), 0);
    if (st > fmi2Discard)
        violation("the states cannot be read after %s", after);
    for (int i = 0; i < N_STATES && st <= fmi2Warning; i++)
        if (!isfinite(x[i])) violation("state %s = %g after %s", VARS[STATE_VR[i]].name, x[i],
                                      after);
}

static void act_me_arrays(Slot *s)
{
    const unsigned which = rnd(5);
    const int fn = which == 0 ? F_GetDerivatives : which == 1 ? F_GetContinuousStates
                 : which == 2 ? F_GetEventIndicators : which == 3 ? F_GetNominalsOfContinuousStates
                 : F_SetContinuousStates;
    const size_t right = fn == F_GetEventIndicators ? N_EVENT_INDICATORS : N_STATES;
    const size_t n = random_count(right);
    const int null_array = n > 0 && chance(3);
    double *x = exact_array(n);
    int misuse = wrong_state(s, fn) || n != right || null_array;
    if (fn == F_SetContinuousStates && n == right && !misuse) {
        /* start from the current states, perturbed, sometimes hostile */
        begin(F_GetContinuousStates);
        if (finish(s, api.GetContinuousStates(s->c, x, n), 0) > fmi2Warning) {
            free(x);
            return;
        }
        for (size_t i = 0; i < n; i++) {
            const unsigned r = rnd(100);
            if (r < 50) x[i] += 1e-2 * NOMINAL[i] * normal();
            else if (r < 62) x[i] = hostile_double();
            else if (r < 70) x[i] = NOMINAL[i] * pow(10.0, 6.0 * unif()) * normal();
            if (!isfinite(x[i])) misuse = 1;
            if (fabs(x[i]) > 1e3 * NOMINAL[i]) s->extreme = 1;
        }
    }
    begin(fn);
    fmi2Status st = fmi2Error;
    double *arg = null_array ? NULL : x;
    switch (fn) {
    case F_GetDerivatives: st = api.GetDerivatives(s->c, arg, n); break;
    case F_GetContinuousStates: st = api.GetContinuousStates(s->c, arg, n); break;
    case F_GetEventIndicators: st = api.GetEventIndicators(s->c, arg, n); break;
    case F_GetNominalsOfContinuousStates: st = api.GetNominalsOfContinuousStates(s->c, arg, n); break;
    default: st = api.SetContinuousStates(s->c, arg, n); break;
    }
    finish(s, st, misuse);
    if (st == fmi2OK && fn != F_SetContinuousStates && n == right && n <= 64)
        require_finite(FN_NAME[fn], x, n);
    if (st == fmi2OK && fn == F_GetNominalsOfContinuousStates)
        for (size_t i = 0; i < n && i < 64; i++)
            if (!(x[i] > 0)) violation("nominal %zu = %g is not > 0", i, x[i]);
    if (st == fmi2Discard) check_states_kept(s, FN_NAME[fn]);
    free(x);
}

static void act_set_time(Slot *s)
{
    double t = s->time + g_step * unif();
    if (chance(10)) t = hostile_double();
    const int misuse = wrong_state(s, F_SetTime) || !isfinite(t);
    begin(F_SetTime);
    if (finish(s, api.SetTime(s->c, t), misuse) == fmi2OK) {
        s->time = t;
        s->time_known = 1;
    }
}

/* One explicit Euler step of Model Exchange in continuous-time mode. */
static void act_me_euler(Slot *s)
{
    if (s->mirror != M_CONT || N_STATES == 0) return;
    double x[N_STATES], dx[N_STATES];
    begin(F_GetContinuousStates);
    if (finish(s, api.GetContinuousStates(s->c, x, N_STATES), 0) != fmi2OK) return;
    begin(F_GetDerivatives);
    const fmi2Status st = finish(s, api.GetDerivatives(s->c, dx, N_STATES), 0);
    if (st != fmi2OK) {
        if (st == fmi2Discard) check_states_kept(s, "fmi2GetDerivatives");
        return;
    }
    require_finite("fmi2GetDerivatives", dx, N_STATES);
    const double h = g_step * 0.1 * unif();
    for (int i = 0; i < N_STATES; i++) x[i] += h * dx[i];
    begin(F_SetTime);
    if (finish(s, api.SetTime(s->c, s->time + h), 0) != fmi2OK) return;
    s->time += h;
    int misuse = 0;
    for (int i = 0; i < N_STATES; i++) misuse |= !isfinite(x[i]);
    begin(F_SetContinuousStates);
    if (finish(s, api.SetContinuousStates(s->c, x, N_STATES), misuse) != fmi2OK) return;
    fmi2Boolean enter = fmi2False, terminate = fmi2False;
    begin(F_CompletedIntegratorStep);
    finish(s, api.CompletedIntegratorStep(s->c, fmi2True, &enter, &terminate), 0);
}

static void act_me_event(Slot *s)
{
    fmi2EventInfo info;
    const int null_info = chance(5);
    begin(F_NewDiscreteStates);
    finish(s, api.NewDiscreteStates(s->c, null_info ? NULL : &info),
           wrong_state(s, F_NewDiscreteStates) || null_info);
    if (chance(50)) {
        fmi2Boolean enter, terminate;
        const int null_arg = chance(5);
        begin(F_CompletedIntegratorStep);
        finish(s, api.CompletedIntegratorStep(s->c, fmi2True, null_arg ? NULL : &enter,
                                              &terminate),
               wrong_state(s, F_CompletedIntegratorStep) || null_arg);
    }
}

static int query_time(Slot *s)
{
    if (s->time_known) return 1;
    if (!(std_allowed(F_GetRealStatus, s->type) & s->mirror)) return 0;
    double t = NAN;
    begin(F_GetRealStatus);
    if (finish(s, api.GetRealStatus(s->c, fmi2LastSuccessfulTime, &t), 0) != fmi2OK) return 0;
    if (!isfinite(t)) {
        violation("lastSuccessfulTime = %g", t);
        return 0;
    }
    s->time = t;
    s->time_known = 1;
    return 1;
}

static void act_do_step(Slot *s)
{
    const int known = query_time(s);
    /* mostly short steps: the point is the API, not the cost of integrating the physics */
    double t = s->time, h = g_step * (chance(95) ? pow(10.0, -5.0 + 4.0 * unif()) : 2.0 * unif());
    if (s->extreme) h = g_step * pow(10.0, -9.0 + 3.0 * unif());
    int misuse = wrong_state(s, F_DoStep);
    if (chance(10)) {
        const double off = (chance(50) ? 1 : -1) * fmax(1e-3 * g_step, 1e-6 * fabs(t));
        t = chance(80) ? t + off : hostile_double();
        if (known && !(fabs(t - s->time) <= 1e-9 * fmax(1.0, fabs(s->time)))) misuse = 1;
    }
    if (chance(10)) {
        switch (rnd(6)) {
        case 0: h = 0.0; break;
        case 1: h = -g_step; break;
        case 2: h = NAN; break;
        case 3: h = INFINITY; break;
        case 4: h = -0.0; break;
        default: h = 1e-300; break;          /* a step below the resolution of time */
        }
        if (!(isfinite(h) && h > 0)) misuse = 1;
    }
    /* a step that would not advance the FMU's time (t + h == t: huge t, tiny h) is refused,
     * never answered fmi2OK without advancing */
    if (known && isfinite(h) && h > 0 && !(s->time + h > s->time)) misuse = 1;
    if (known && s->stop_defined && isfinite(h) && s->time + h > s->stop_time * (1 + 1e-9) + 1e-9)
        misuse = 1;
    if (!known && !misuse) return;     /* would be a step from an unknown time */
    if (getenv("FMI_FUZZ_TRACE_STEP") && g_call_index + 1 == atol(getenv("FMI_FUZZ_TRACE_STEP"))) {
        /* reproduce one slow or failing step: print the instance's variables */
        double v[N_VARS];
        unsigned all[N_VARS];
        for (unsigned k = 0; k < N_VARS; k++) all[k] = k;
        api.GetReal(s->c, all, N_VARS, v);
        for (unsigned k = 0; k < N_VARS; k++) fprintf(stderr, "  %s = %.17g\n", VARS[k].name, v[k]);
        fprintf(stderr, "  step t = %.17g, h = %.17g\n", t, h);
    }
    begin(F_DoStep);
    const fmi2Status st = finish(s, api.DoStep(s->c, t, h, chance(50)), misuse);
    if (misuse && st <= fmi2Warning)
        violation("(the step above: t = %.17g, h = %.17g, mirror time %.17g, stop %d %.17g)", t,
                  h, s->time, s->stop_defined, s->stop_time);
    if (st == fmi2OK) {
        const double before = s->time;
        s->mirror = M_STEPC;
        s->time = s->time + h;
        s->time_known = 0;                   /* ask the FMU: it must have moved on */
        if (query_time(s) && !(s->time > before))
            violation("fmi2DoStep returned OK at t = %.17g without advancing time (h = %g)",
                      before, h);
    } else if (st == fmi2Discard) {
        s->mirror = M_STEPF;
        s->time_known = 0;
        check_states_kept(s, "a discarded fmi2DoStep");
        query_time(s);
    }
}

static void act_cs_status(Slot *s)
{
    const fmi2StatusKind kind = (fmi2StatusKind)(chance(85) ? rnd(4) : rnd(1000) + 4);
    const int null_arg = chance(5);
    const int misuse_state = wrong_state(s, F_GetStatus);
    switch (rnd(5)) {
    case 0: {
        fmi2Status v;
        begin(F_GetStatus);
        finish(s, api.GetStatus(s->c, kind, null_arg ? NULL : &v), misuse_state || null_arg);
        break;
    }
    case 1: {
        fmi2Real v = 0;
        begin(F_GetRealStatus);
        const fmi2Status st = finish(s, api.GetRealStatus(s->c, kind, null_arg ? NULL : &v),
                                     misuse_state || null_arg);
        if (st == fmi2OK && !isfinite(v)) violation("fmi2GetRealStatus gave %g", v);
        break;
    }
    case 2: {
        fmi2Integer v;
        begin(F_GetIntegerStatus);
        finish(s, api.GetIntegerStatus(s->c, kind, null_arg ? NULL : &v), misuse_state || null_arg);
        break;
    }
    case 3: {
        fmi2Boolean v;
        begin(F_GetBooleanStatus);
        finish(s, api.GetBooleanStatus(s->c, kind, null_arg ? NULL : &v), misuse_state || null_arg);
        break;
    }
    default: {
        fmi2String v;
        begin(F_GetStringStatus);
        finish(s, api.GetStringStatus(s->c, kind, null_arg ? NULL : &v), misuse_state || null_arg);
        break;
    }
    }
}

static void act_io_derivatives(Slot *s)
{
    const size_t n = rnd(3);
    unsigned vr[2] = {random_vr(), random_vr()};
    fmi2Integer order[2] = {1, (fmi2Integer)rnd(5) - 1};
    double value[2] = {hostile_double(), 1.0};
    if (chance(50)) {
        begin(F_SetRealInputDerivatives);
        /* canInterpolateInputs is false: any nonempty call is a misuse */
        finish(s, api.SetRealInputDerivatives(s->c, vr, n, order, value),
               wrong_state(s, F_SetRealInputDerivatives) || n > 0);
    } else {
        begin(F_GetRealOutputDerivatives);
        finish(s, api.GetRealOutputDerivatives(s->c, vr, n, order, value),
               wrong_state(s, F_GetRealOutputDerivatives) || n > 0);
    }
}

static void act_directional(Slot *s)
{
    const size_t nu = rnd(5), nk = rnd(4);
    unsigned *u = malloc((nu ? nu : 1) * sizeof *u), *k = malloc((nk ? nk : 1) * sizeof *k);
    double *dk = malloc((nk ? nk : 1) * sizeof *dk), *du = malloc((nu ? nu : 1) * sizeof *du);
    int misuse = wrong_state(s, F_GetDirectionalDerivative);
    for (size_t j = 0; j < nu; j++) {
        u[j] = chance(80) ? random_vr_of_kind(chance(50) ? KIND_DERIVATIVE : KIND_OUTPUT)
                          : random_vr();
        if (u[j] >= N_VARS || VARS[u[j]].type != TYPE_REAL) misuse = 1;
    }
    for (size_t j = 0; j < nk; j++) {
        k[j] = chance(80) ? random_vr_of_kind(chance(70) ? KIND_STATE : KIND_INPUT) : random_vr();
        dk[j] = chance(90) ? normal() : hostile_double();
        if (k[j] >= N_VARS || (VARS[k[j]].kind != KIND_STATE && VARS[k[j]].kind != KIND_INPUT))
            misuse = 1;
        if (!isfinite(dk[j])) misuse = 1;
    }
    begin(F_GetDirectionalDerivative);
    const fmi2Status st = finish(s, api.GetDirectionalDerivative(s->c, u, nu, k, nk, dk, du), misuse);
    if (st == fmi2OK) require_finite("dvUnknown", du, nu);
    free(u);
    free(k);
    free(dk);
    free(du);
}

/* ---- FMU states --------------------------------------------------------------------- */

static Slot *random_live_slot(void)
{
    int live[N_SLOTS], n = 0;
    for (int k = 0; k < N_SLOTS; k++)
        if (slots[k].c) live[n++] = k;
    return n ? &slots[live[rnd((unsigned)n)]] : NULL;
}

/* A held FMU state (or serialized state) index: mostly one that exists. */
static int pick_held(const Slot *s, int blobs)
{
    int k = (int)rnd(N_HELD);
    for (int tries = 0; tries < N_HELD && chance(85); tries++) {
        if (blobs ? s->blob[k].data != NULL : s->held[k].state != NULL) break;
        k = (k + 1) % N_HELD;
    }
    return k;
}

static void act_get_state(Slot *s)
{
    const int k = (int)rnd(N_HELD);
    Held *h = &s->held[k];
    const int null_arg = chance(3);
    begin(F_GetFMUstate);
    const fmi2Status st = finish(s, api.GetFMUstate(s->c, null_arg ? NULL : &h->state),
                                 wrong_state(s, F_GetFMUstate) || null_arg);
    if (st == fmi2OK && !null_arg) {
        if (!h->state) violation("fmi2GetFMUstate returned OK and no state");
        h->mirror = s->mirror;
        h->time = s->time_known ? s->time : NAN;
        h->type = s->type;
        h->extreme = s->extreme;
    }
}

static void adopt(Slot *s, unsigned mirror, double time, int type, int extreme)
{
    if (type != s->type) return;
    s->extreme = extreme;
    s->mirror = mirror;
    s->time = time;
    s->time_known = isfinite(time);
}

static void act_set_state(Slot *s)
{
    /* a state of this instance, of another instance (maybe of the other FMU type), or NULL */
    Slot *from = chance(70) ? s : random_live_slot();
    if (!from) from = s;
    Held *h = &from->held[pick_held(from, 0)];
    const int null_state = !h->state;
    const int misuse = wrong_state(s, F_SetFMUstate) || null_state ||
                       (!null_state && h->type != s->type);
    const unsigned mirror = h->mirror;
    const double time = h->time;
    const int type = h->type, extreme = h->extreme;
    begin(F_SetFMUstate);
    if (finish(s, api.SetFMUstate(s->c, h->state), misuse) == fmi2OK)
        adopt(s, mirror, time, type, extreme);
}

static void act_free_state(Slot *s)
{
    Held *h = &s->held[rnd(N_HELD)];
    const int null_arg = chance(5);
    begin(F_FreeFMUstate);
    const fmi2Status st = finish(s, api.FreeFMUstate(s->c, null_arg ? NULL : &h->state),
                                 wrong_state(s, F_FreeFMUstate) || null_arg);
    if (st == fmi2OK && !null_arg && h->state)
        violation("fmi2FreeFMUstate returned OK and left the pointer set");
}

static uint64_t fnv1a(const unsigned char *data, size_t n, uint64_t h)
{
    for (size_t k = 0; k < n; k++) {
        h ^= data[k];
        h *= 0x100000001b3ull;
    }
    return h;
}

enum { HEADER_SIZE = 32, HEADER_CHECKSUM = 24 };   /* the layer's serialized format */

static void act_serialize(Slot *s)
{
    const int k = pick_held(s, 0);
    Held *h = &s->held[k];
    size_t size = 0;
    const int null_size = chance(3);
    begin(F_SerializedFMUstateSize);
    fmi2Status st = finish(s, api.SerializedFMUstateSize(s->c, h->state, null_size ? NULL : &size),
                           wrong_state(s, F_SerializedFMUstateSize) || !h->state || null_size);
    if (st != fmi2OK || null_size) return;
    if (size == 0 || size > (1u << 24)) {
        violation("serialized size %zu", size);
        return;
    }
    const int short_buffer = chance(5);
    const size_t given = short_buffer ? rnd((unsigned)size) : size;
    fmi2Byte *data = malloc(given ? given : 1);
    begin(F_SerializeFMUstate);
    st = finish(s, api.SerializeFMUstate(s->c, h->state, data, given),
                wrong_state(s, F_SerializeFMUstate) || short_buffer);
    if (st != fmi2OK || short_buffer) {
        free(data);
        return;
    }
    Blob *b = &s->blob[k];
    free(b->data);
    b->data = data;
    b->size = size;
    b->mirror = h->mirror;
    b->time = h->time;
    b->type = h->type;
    b->extreme = h->extreme;
}

/* Deserialize a serialized state, intact or damaged; then perhaps restore it. */
static void act_deserialize(Slot *s)
{
    Slot *from = chance(80) ? s : random_live_slot();
    if (!from) from = s;
    Blob *b = &from->blob[pick_held(from, 1)];
    if (!b->data) return;
    size_t size = b->size;
    fmi2Byte *copy = malloc(size + 16);
    memcpy(copy, b->data, size);
    int damaged = 1, forged = 0;
    const unsigned r = rnd(100);
    if (r < 30) {
        damaged = 0;
    } else if (r < 45) {
        size = rnd((unsigned)size);                     /* truncated */
    } else if (r < 50) {
        size += 1 + rnd(16);                            /* trailing bytes */
        for (size_t j = b->size; j < size; j++) copy[j] = (fmi2Byte)rnd(256);
    } else if (r < 70) {
        const size_t at = rnd((unsigned)size);          /* one byte changed */
        copy[at] = (fmi2Byte)(copy[at] ^ (1 + rnd(255)));
    } else if (r < 75) {
        for (size_t j = 0; j < size; j++) copy[j] = (fmi2Byte)rnd(256);   /* garbage */
    } else {
        /* forged: payload fields overwritten, the checksum recomputed, so that only the
         * layer's semantic checks stand between the bytes and the instance */
        forged = 1;
        damaged = 0;
        const size_t payload = size - HEADER_SIZE;
        const int n_changes = 1 + (int)rnd(3);
        for (int c = 0; c < n_changes; c++) {
            const size_t at = HEADER_SIZE + 8 * rnd((unsigned)(payload / 8));
            if (chance(60)) {
                const double x = hostile_double();
                memcpy(copy + at, &x, sizeof x);
            } else {
                const int32_t v = chance(50) ? (int32_t)rnd64() : (int32_t)rnd(600) - 100;
                memcpy(copy + at + 4 * rnd(2), &v, sizeof v);
            }
        }
        const uint64_t sum = fnv1a((const unsigned char *)copy + HEADER_SIZE, payload,
                                   0xcbf29ce484222325ull);
        memcpy(copy + HEADER_CHECKSUM, &sum, sizeof sum);
    }
    const int null_data = chance(3);
    /* into a new state, or into one this slot holds (reused in place) */
    Held *h = &s->held[rnd(N_HELD)];
    const int reuse = h->state && chance(40);
    fmi2FMUstate state = reuse ? h->state : NULL;
    begin(F_DeSerializeFMUstate);
    const fmi2Status st = finish(s, api.DeSerializeFMUstate(s->c, null_data ? NULL : copy, size, &state),
                                 wrong_state(s, F_DeSerializeFMUstate) || damaged || null_data);
    if (!damaged && !forged && !null_data && st != fmi2OK && !wrong_state(s, F_DeSerializeFMUstate) &&
        s->mirror != M_ERROR)
        violation("an intact serialized state was refused");
    free(copy);
    if (st != fmi2OK) return;
    if (!state) {
        violation("fmi2DeSerializeFMUstate returned OK and no state");
        return;
    }
    if (reuse && state != h->state) violation("fmi2DeSerializeFMUstate moved an existing state");
    if (h->state && !reuse) {
        begin(F_FreeFMUstate);
        finish(s, api.FreeFMUstate(s->c, &h->state), wrong_state(s, F_FreeFMUstate));
    }
    h->state = state;
    h->mirror = forged ? M_UNKNOWN : b->mirror;
    h->time = forged ? NAN : b->time;
    h->type = b->type;
    h->extreme = forged || b->extreme;
    if (chance(60)) {
        begin(F_SetFMUstate);
        const int misuse = wrong_state(s, F_SetFMUstate) || (!forged && h->type != s->type);
        if (finish(s, api.SetFMUstate(s->c, h->state), misuse) == fmi2OK) {
            if (forged) {
                s->mirror = M_UNKNOWN;
                s->time_known = 0;
                s->extreme = 1;
            } else {
                adopt(s, h->mirror, h->time, h->type, h->extreme);
            }
        }
    }
}

/* ---- another model's FMU state (states are opaque pointers: never mix them up) ------ */

static Api other;
static const char *other_guid;
static fmi2Component other_c;
static fmi2FMUstate other_state;
static fmi2Byte *other_blob;             /* other_state serialized by the other FMU */
static size_t other_blob_size;

static void act_foreign_state(Slot *s)
{
    if (!other_state) return;
    begin(F_SetFMUstate);
    const fmi2Status st = finish(s, api.SetFMUstate(s->c, other_state), 1);
    (void)st;
    size_t size = 0;
    begin(F_SerializedFMUstateSize);
    finish(s, api.SerializedFMUstateSize(s->c, other_state, &size), 1);
    fmi2Byte buffer[64];
    begin(F_SerializeFMUstate);
    finish(s, api.SerializeFMUstate(s->c, other_state, buffer, sizeof buffer), 1);
    if (other_blob && chance(50)) {
        /* the other model's serialized bytes: refused (another model), into a new state or
         * into the other model's live state (which must not be written: it is smaller) */
        fmi2FMUstate into = chance(50) ? NULL : other_state;
        begin(F_DeSerializeFMUstate);
        finish(s, api.DeSerializeFMUstate(s->c, other_blob, other_blob_size, &into), 1);
        if (into && into != other_state) violation("a foreign blob was deserialized");
    }
    if (chance(30)) {
        /* a valid blob of this model into a state of the other model: refused untouched */
        Slot *from = random_live_slot();
        Blob *b = from ? &from->blob[pick_held(from, 1)] : NULL;
        if (b && b->data) {
            fmi2FMUstate into = other_state;
            begin(F_DeSerializeFMUstate);
            finish(s, api.DeSerializeFMUstate(s->c, b->data, b->size, &into), 1);
            if (into != other_state) violation("fmi2DeSerializeFMUstate replaced a foreign state");
        }
    }
    if (chance(20)) {
        fmi2FMUstate gone = other_state;      /* freeing a foreign state: refused */
        begin(F_FreeFMUstate);
        finish(s, api.FreeFMUstate(s->c, &gone), 1);
    }
    if (chance(50)) {
        Held *h = &s->held[rnd(N_HELD)];
        if (!h->state) {
            fmi2FMUstate foreign = other_state;
            begin(F_GetFMUstate);   /* must not write a state of its size into a foreign one */
            finish(s, api.GetFMUstate(s->c, &foreign), 1);
        }
    }
}

static void setup_other(const char *lib, const char *guid)
{
    if (!load_api(&other, lib)) exit(2);
    other_guid = guid;
    g_current_fn = F_Instantiate;
    other_c = other.Instantiate("other", fmi2CoSimulation, other_guid, NULL, &CALLBACKS, fmi2False,
                                fmi2False);
    if (!other_c || other.GetFMUstate(other_c, &other_state) != fmi2OK) {
        fprintf(stderr, "cannot take a state of the other FMU\n");
        exit(2);
    }
    if (other.SerializedFMUstateSize(other_c, other_state, &other_blob_size) == fmi2OK &&
        other_blob_size > 0 && other_blob_size < (1u << 24)) {
        other_blob = malloc(other_blob_size);
        if (other.SerializeFMUstate(other_c, other_state, other_blob, other_blob_size) != fmi2OK) {
            free(other_blob);
            other_blob = NULL;
        }
    }
}

/* ---- the fuzzing loop ------------------------------------------------------------------- */

static long g_state_histogram[11];    /* by mirror bit (10: no instance) */

static void step(void)
{
    Slot *s = &slots[rnd(N_SLOTS)];
    {
        int bit = 10;
        for (int b = 0; b < 10 && s->c; b++)
            if (s->mirror & (1u << b)) bit = b;
        g_state_histogram[bit]++;
    }
    if (!s->c) {
        act_instantiate(s, chance(15));
        if (s->c && chance(70)) act_initialize(s);
        return;
    }
    if (s->mirror == M_FATAL) {
        free_slot(s);
        return;
    }
    /* an instance in the error state is mostly reset, sometimes poked further */
    if (s->mirror == M_ERROR && chance(70)) {
        if (chance(85)) act_simple(s, F_Reset); else free_slot(s);
        if (s->c && s->mirror == M_INST && chance(80)) act_initialize(s);
        return;
    }
    const unsigned r = rnd(1000);
    if (r < 8) free_slot(s);
    else if (r < 12) act_instantiate(s, chance(30));
    else if (r < 40) act_initialize(s);
    else if (r < 50) act_setup(s);
    else if (r < 58) act_simple(s, F_EnterInitializationMode);
    else if (r < 66) act_simple(s, F_ExitInitializationMode);
    else if (r < 72) act_simple(s, F_Terminate);
    else if (r < 88) act_simple(s, F_Reset);
    else if (r < 92) act_simple(s, F_EnterEventMode);
    else if (r < 96) act_simple(s, F_EnterContinuousTimeMode);
    else if (r < 98) act_simple(s, F_CancelStep);
    else if (r < 110) act_set_debug_logging(s);
    else if (r < 250) act_set_real(s);
    else if (r < 350) act_get(s, F_GetReal);
    else if (r < 365) act_get(s, F_GetInteger);
    else if (r < 372) act_get(s, chance(50) ? F_GetBoolean : F_GetString);
    else if (r < 382) act_set_other_types(s);
    else if (r < 470) act_me_arrays(s);
    else if (r < 485) act_set_time(s);
    else if (r < 560) act_me_euler(s);
    else if (r < 580) act_me_event(s);
    else if (r < 680) act_do_step(s);
    else if (r < 700) act_cs_status(s);
    else if (r < 710) act_io_derivatives(s);
    else if (r < 770) act_directional(s);
    else if (r < 810) act_get_state(s);
    else if (r < 840) act_set_state(s);
    else if (r < 855) act_free_state(s);
    else if (r < 900) act_serialize(s);
    else if (r < 960) act_deserialize(s);
    else if (r < 975) act_foreign_state(s);
    else {
        /* NULL component: nothing to log to, but never a crash */
        begin(F_Reset);
        finish(NULL, api.Reset(NULL), 1);
        begin(F_DoStep);
        finish(NULL, api.DoStep(NULL, 0.0, 1.0, fmi2True), 1);
        begin(F_GetReal);
        unsigned vr = 0;
        double y;
        finish(NULL, api.GetReal(NULL, &vr, 1, &y), 1);
        begin(F_FreeInstance);
        api.FreeInstance(NULL);
    }
}

static void summary(void)
{
    long total = 0;
    for (int f = 0; f < F_COUNT; f++) total += g_stats[f].total;
    printf("TOTAL %ld\n", total);
    printf("VIOLATIONS %d\n", g_violations);
    printf("STATES");
    for (int b = 0; b < 11; b++) printf(" %s=%ld", b < 10 ? mirror_name(1u << b) : "none",
                                        g_state_histogram[b]);
    printf("\n");
    for (int f = 0; f < F_COUNT; f++) {
        const Stats *st = &g_stats[f];
        if (!st->total) continue;
        printf("CALLS %s %ld %ld %ld %ld %ld %ld %ld %.6f %.6f\n", FN_NAME[f], st->total,
               st->by_status[0], st->by_status[1], st->by_status[2], st->by_status[3],
               st->by_status[4], st->misuse, st->seconds, st->max_seconds);
    }
    for (int k = 0; k < g_n_templates; k++) {
        const Template *m = &g_templates[k];
        printf("MSG\t%s\t%d\t%ld\t%s\n", m->fn >= 0 ? FN_NAME[m->fn] : "-", m->status, m->count,
               m->text);
    }
}

static long total_calls(void)
{
    long total = 0;
    for (int f = 0; f < F_COUNT; f++) total += g_stats[f].total;
    return total;
}

static int fuzz(long n_calls)
{
    while (total_calls() < n_calls) step();
    for (int k = 0; k < N_SLOTS; k++) free_slot(&slots[k]);
    if (other_c) {
        other.FreeFMUstate(other_c, &other_state);
        free(other_blob);
        other_blob = NULL;
        other.FreeInstance(other_c);
    }
    summary();
    return g_violations ? 1 : 0;
}

/* ---- cycles: instantiate, simulate, take and serialize a state, restore, free --------- */

#define CHECK_OK(call)                                                                     \
    do {                                                                                   \
        const fmi2Status st_ = (call);                                                     \
        if (st_ != fmi2OK) {                                                               \
            fprintf(stderr, "cycles: %s returned %d\n", #call, (int)st_);                  \
            return 1;                                                                      \
        }                                                                                  \
    } while (0)

#define ME_STEP 1e-3    /* explicit Euler, in communication steps: stable for stiff models */

static int advance(fmi2Component c, int type, double *t, int n_steps, double *x_out)
{
    for (int k = 0; k < n_steps; k++) {
        if (type == fmi2CoSimulation) {
            CHECK_OK(api.DoStep(c, *t, g_step, fmi2True));
        } else if (N_STATES > 0) {
            double x[N_STATES], dx[N_STATES];
            fmi2Boolean enter, terminate;
            CHECK_OK(api.GetContinuousStates(c, x, N_STATES));
            CHECK_OK(api.GetDerivatives(c, dx, N_STATES));
            for (int i = 0; i < N_STATES; i++) x[i] += ME_STEP * g_step * dx[i];
            CHECK_OK(api.SetTime(c, *t + ME_STEP * g_step));
            CHECK_OK(api.SetContinuousStates(c, x, N_STATES));
            CHECK_OK(api.CompletedIntegratorStep(c, fmi2True, &enter, &terminate));
        }
        *t += type == fmi2CoSimulation ? g_step : ME_STEP * g_step;
    }
    if (N_STATES > 0) CHECK_OK(api.GetReal(c, STATE_VR, N_STATES, x_out));
    return 0;
}

static int cycles(int n_cycles, int n_steps)
{
    for (int cycle = 0; cycle < n_cycles; cycle++) {
        for (int type = fmi2ModelExchange; type <= fmi2CoSimulation; type++) {
            g_current_fn = F_Instantiate;
            fmi2Component c = api.Instantiate("cycle", (fmi2Type)type, MODEL_GUID, NULL, &CALLBACKS,
                                              fmi2False, cycle % 2 ? fmi2True : fmi2False);
            if (!c) {
                fprintf(stderr, "cycles: fmi2Instantiate failed\n");
                return 1;
            }
            for (int run = 0; run < 2; run++) {     /* the second run after fmi2Reset */
                double t = 0.0, a[N_STATES > 0 ? N_STATES : 1], b[N_STATES > 0 ? N_STATES : 1];
                CHECK_OK(api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
                CHECK_OK(api.EnterInitializationMode(c));
                CHECK_OK(api.ExitInitializationMode(c));
                if (type == fmi2ModelExchange) {
                    fmi2EventInfo info;
                    CHECK_OK(api.NewDiscreteStates(c, &info));
                    CHECK_OK(api.EnterContinuousTimeMode(c));
                }
                if (advance(c, type, &t, n_steps, a)) return 1;
                fmi2FMUstate state = NULL, restored = NULL;
                size_t size = 0;
                CHECK_OK(api.GetFMUstate(c, &state));
                CHECK_OK(api.SerializedFMUstateSize(c, state, &size));
                fmi2Byte *bytes = malloc(size);
                CHECK_OK(api.SerializeFMUstate(c, state, bytes, size));
                CHECK_OK(api.DeSerializeFMUstate(c, bytes, size, &restored));
                free(bytes);
                const double t_mid = t;
                if (advance(c, type, &t, n_steps, a)) return 1;
                CHECK_OK(api.SetFMUstate(c, restored));
                t = t_mid;
                if (advance(c, type, &t, n_steps, b)) return 1;
                if (memcmp(a, b, sizeof a) != 0) {
                    fprintf(stderr, "cycles: the run from a restored state differs\n");
                    return 1;
                }
                CHECK_OK(api.FreeFMUstate(c, &state));
                CHECK_OK(api.FreeFMUstate(c, &restored));
                if (run == 0) CHECK_OK(api.Reset(c));
                else CHECK_OK(api.Terminate(c));
            }
            api.FreeInstance(c);
        }
    }
    printf("CYCLES %d OK\n", n_cycles);
    return 0;
}

typedef struct CycleJob {
    int n_cycles, n_steps, result;
} CycleJob;

static void *cycle_thread(void *arg)
{
    CycleJob *job = (CycleJob *)arg;
    job->result = cycles(job->n_cycles, job->n_steps);
    return NULL;
}

/* Independent instances in parallel threads, each running the cycles. */
static int threads(int n_threads, int n_cycles, int n_steps)
{
    pthread_t tid[64];
    CycleJob jobs[64];
    if (n_threads < 1 || n_threads > 64) return 2;
    for (int k = 0; k < n_threads; k++) {
        jobs[k] = (CycleJob){n_cycles, n_steps, 1};
        if (pthread_create(&tid[k], NULL, cycle_thread, &jobs[k]) != 0) return 2;
    }
    int failed = 0;
    for (int k = 0; k < n_threads; k++) {
        pthread_join(tid[k], NULL);
        failed |= jobs[k].result;
    }
    printf("THREADS %d %s\n", n_threads, failed ? "FAILED" : "OK");
    return failed;
}

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: %s LIB.so fuzz SEED N_CALLS STEP [OTHER_LIB OTHER_GUID]\n"
                        "       %s LIB.so cycles N_CYCLES N_STEPS STEP\n", argv[0], argv[0]);
        return 2;
    }
    if (!load_api(&api, argv[1])) return 2;
    g_step = atof(argv[5]);
    if (!(g_step > 0)) g_step = 0.01;
    if (strcmp(argv[2], "cycles") == 0) {
        g_echo_log = 1;
        return cycles(atoi(argv[3]), atoi(argv[4]));
    }
    if (strcmp(argv[2], "threads") == 0) {
        g_echo_log = 1;
        return threads(argc > 6 ? atoi(argv[6]) : 4, atoi(argv[3]), atoi(argv[4]));
    }
    g_seed = strtoull(argv[3], NULL, 10);
    rng_state = g_seed;
    if (argc >= 8) setup_other(argv[6], argv[7]);
    return fuzz(atol(argv[4]));
}
