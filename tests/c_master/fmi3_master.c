/*
 * A strict FMI 3.0 master (Co-Simulation and Model Exchange), written against the official
 * headers (fmi3Functions.h, fmi3FunctionTypes.h, fmi3PlatformTypes.h). It reads the FMU's
 * modelDescription.xml (instantiationToken, the <CoSimulation> and <ModelExchange> flags,
 * the variables with their types and dimensions, the states and event indicators of
 * <ModelStructure>, the log categories) and checks rules of the FMI 3.0 standard. Rules
 * F301-F314 are listed in docs/c-master.md.
 *
 *   fmi3_master <unzipped FMU directory>
 *
 * The scenarios name variables of DEActuator-fmi3.fmu where a physical situation is needed
 * (force mode pushed out of the stroke, the Kalman gain array, the label string).
 */
#include "master.h"

#include "fmi3Functions.h"

typedef struct {
    fmi3GetVersionTYPE *GetVersion;
    fmi3SetDebugLoggingTYPE *SetDebugLogging;
    fmi3InstantiateModelExchangeTYPE *InstantiateModelExchange;
    fmi3InstantiateCoSimulationTYPE *InstantiateCoSimulation;
    fmi3InstantiateScheduledExecutionTYPE *InstantiateScheduledExecution;
    fmi3FreeInstanceTYPE *FreeInstance;
    fmi3EnterInitializationModeTYPE *EnterInitializationMode;
    fmi3ExitInitializationModeTYPE *ExitInitializationMode;
    fmi3EnterEventModeTYPE *EnterEventMode;
    fmi3TerminateTYPE *Terminate;
    fmi3ResetTYPE *Reset;
    fmi3GetFloat64TYPE *GetFloat64;
    fmi3SetFloat64TYPE *SetFloat64;
    fmi3GetInt64TYPE *GetInt64;
    fmi3SetInt64TYPE *SetInt64;
    fmi3SetBooleanTYPE *SetBoolean;
    fmi3GetStringTYPE *GetString;
    fmi3SetStringTYPE *SetString;
    fmi3GetBinaryTYPE *GetBinary;
    fmi3SetBinaryTYPE *SetBinary;
    fmi3GetFMUStateTYPE *GetFMUState;
    fmi3SetFMUStateTYPE *SetFMUState;
    fmi3FreeFMUStateTYPE *FreeFMUState;
    fmi3SerializedFMUStateSizeTYPE *SerializedFMUStateSize;
    fmi3SerializeFMUStateTYPE *SerializeFMUState;
    fmi3DeserializeFMUStateTYPE *DeserializeFMUState;
    fmi3UpdateDiscreteStatesTYPE *UpdateDiscreteStates;
    fmi3EnterContinuousTimeModeTYPE *EnterContinuousTimeMode;
    fmi3CompletedIntegratorStepTYPE *CompletedIntegratorStep;
    fmi3SetTimeTYPE *SetTime;
    fmi3SetContinuousStatesTYPE *SetContinuousStates;
    fmi3GetContinuousStateDerivativesTYPE *GetContinuousStateDerivatives;
    fmi3GetEventIndicatorsTYPE *GetEventIndicators;
    fmi3GetContinuousStatesTYPE *GetContinuousStates;
    fmi3GetNominalsOfContinuousStatesTYPE *GetNominalsOfContinuousStates;
    fmi3GetNumberOfEventIndicatorsTYPE *GetNumberOfEventIndicators;
    fmi3GetNumberOfContinuousStatesTYPE *GetNumberOfContinuousStates;
    fmi3DoStepTYPE *DoStep;
} Api;

static Api fmi;
static char token[128], resource_path[4200], cats[16][64];
static char *description;
static int n_cats, nx, nz, has_cs, has_me, has_se, cs_event_mode, cs_early_return, cs_state, cs_serialize, me_state,
    me_serialize;

static int R_API, R_LOG, R_CS_TABLE, R_ME_TABLE, R_COUNTS, R_ARRAYS, R_ORDER, R_STRINGS, R_BINARY, R_STROKE_CS,
    R_EVENTS, R_MISSED, R_STROKE_ME, R_FMU_STATE;

/* ---------------------------------------------------------------- callbacks */

typedef struct {
    int messages, warnings;
    fmi3Status last_status;
    char last[2048];
} Env;

#define MAX_ENVS 64
static Env *live[MAX_ENVS];
static int foreign;

static void log_message(fmi3InstanceEnvironment ie, fmi3Status status, fmi3String category, fmi3String message) {
    Env *e = NULL;
    for (int i = 0; i < MAX_ENVS; i++)
        if (live[i] && (void *)live[i] == ie) e = live[i];
    check(R_LOG, e != NULL, "logMessage called with instanceEnvironment %p, not an instance's", ie);
    if (!e) {
        foreign++;
        return;
    }
    e->messages++;
    e->warnings += status == fmi3Warning;
    e->last_status = status;
    int known = 0;
    for (int i = 0; i < n_cats; i++) known |= category && !strcmp(category, cats[i]);
    check(R_LOG, known, "category \"%s\" is not declared", category ? category : "(NULL)");
    check(R_LOG, status >= fmi3OK && status <= fmi3Fatal, "status %d in a message", (int)status);
    check(R_LOG, message != NULL, "message is NULL");
    if (message) snprintf(e->last, sizeof e->last, "%s", message);
    if (getenv("STRICT_MASTER_VERBOSE")) fprintf(stderr, "[%s] %s\n", category, message ? message : "");
}

typedef struct {
    fmi3Instance c;
    Env env;
    double t;
} Inst;

static void env_on(Env *e) {
    for (int i = 0; i < MAX_ENVS; i++)
        if (!live[i]) {
            live[i] = e;
            return;
        }
}

static void env_off(Env *e) {
    for (int i = 0; i < MAX_ENVS; i++)
        if (live[i] == e) live[i] = NULL;
}

/* Instantiates for Co-Simulation (me = 0) or Model Exchange (me = 1). */
static Inst *instantiate(int me, int early_return) {
    Inst *x = calloc(1, sizeof *x);
    env_on(&x->env);
    x->c = me ? fmi.InstantiateModelExchange("me3", token, resource_path, fmi3False, fmi3False, &x->env, log_message)
              : fmi.InstantiateCoSimulation("cs3", token, resource_path, fmi3False, fmi3False, fmi3False,
                                            early_return ? fmi3True : fmi3False, NULL, 0, &x->env, log_message, NULL);
    if (!x->c) {
        fprintf(stderr, "fmi3_master: instantiation (%s) failed: %s\n", me ? "ME" : "CS", x->env.last);
        exit(2);
    }
    return x;
}

static void release(Inst *x) {
    fmi.FreeInstance(x->c);
    env_off(&x->env);
    free(x);
}

static double get(Inst *x, const char *n) {
    fmi3ValueReference r = vr_of(n);
    double v = NAN;
    fmi.GetFloat64(x->c, &r, 1, &v, 1);
    return v;
}

static fmi3Status set(Inst *x, const char *n, double v) {
    fmi3ValueReference r = vr_of(n);
    return fmi.SetFloat64(x->c, &r, 1, &v, 1);
}

static fmi3Status step(Inst *x, double h, fmi3Boolean *term, fmi3Boolean *early, double *last) {
    fmi3Boolean ev = 0;
    fmi3Status s = fmi.DoStep(x->c, x->t, h, fmi3True, &ev, term, early, last);
    return s;
}

/* Event iteration (3.2): fmi3UpdateDiscreteStates until no update is needed. */
static fmi3Status update(Inst *x, fmi3Boolean *term, fmi3Boolean *defined, double *next) {
    fmi3Status s = fmi3OK;
    for (int k = 0; k < 20; k++) {
        fmi3Boolean need = 1, nominals = 0, values = 0;
        s = fmi.UpdateDiscreteStates(x->c, &need, term, &nominals, &values, defined, next);
        if (s > fmi3Warning || !need || *term) return s;
    }
    check(R_EVENTS, 0, "discreteStatesNeedUpdate still true after 20 iterations");
    return s;
}

static int start(Inst *x, int me, int stay_in_event, double *next) {
    x->t = 0;
    if (fmi.EnterInitializationMode(x->c, fmi3False, 0, 0, fmi3False, 0) != fmi3OK) return 0;
    if (fmi.ExitInitializationMode(x->c) != fmi3OK) return 0;
    if (!me || stay_in_event) return 1;
    fmi3Boolean term = 0, defined = 0;
    double n = 0;
    if (update(x, &term, &defined, &n) > fmi3Warning) return 0;
    if (next) *next = defined ? n : INFINITY;
    return fmi.EnterContinuousTimeMode(x->c) == fmi3OK;
}

static fmi3Status euler(Inst *x, double h, double next) {
    double s[64], d[64];
    fmi3Status w = fmi.GetContinuousStates(x->c, s, (size_t)nx), v = fmi.GetContinuousStateDerivatives(x->c, d, (size_t)nx);
    w = v > w ? v : w;
    double t1 = x->t + h < next ? x->t + h : next;
    for (int i = 0; i < nx; i++) s[i] += (t1 - x->t) * d[i];
    v = fmi.SetTime(x->c, t1);
    w = v > w ? v : w;
    v = fmi.SetContinuousStates(x->c, s, (size_t)nx);
    w = v > w ? v : w;
    x->t = t1;
    return w;
}

/* ---------------------------------------------------------------- F301, F302 */

static void api(void) {
    check(R_API, !strcmp(fmi.GetVersion(), fmi3Version), "fmi3GetVersion = \"%s\"", fmi.GetVersion());
    Env e = {0};
    env_on(&e);
    const char *bad = "{00000000-0000-0000-0000-000000000000}";
    fmi3Instance c = fmi.InstantiateCoSimulation("bad", bad, resource_path, 0, 0, 0, 0, NULL, 0, &e, log_message, NULL);
    check(R_API, c == NULL && e.messages > 0, "Co-Simulation with a wrong token: %p, %d messages", (void *)c, e.messages);
    if (c) fmi.FreeInstance(c);
    c = fmi.InstantiateModelExchange("bad", bad, resource_path, 0, 0, &e, log_message);
    check(R_API, c == NULL, "Model Exchange with a wrong token accepted");
    if (c) fmi.FreeInstance(c);
    c = fmi.InstantiateCoSimulation("cs", token, resource_path, 0, 0, 0, 0, NULL, 0, &e, log_message, NULL);
    check(R_API, (c != NULL) == has_cs, "Co-Simulation with the token: %p, declared %d", (void *)c, has_cs);
    if (c) fmi.FreeInstance(c);
    c = fmi.InstantiateModelExchange("me", token, resource_path, 0, 0, &e, log_message);
    check(R_API, (c != NULL) == has_me, "Model Exchange with the token: %p, declared %d", (void *)c, has_me);
    if (c) fmi.FreeInstance(c);
    if (!cs_event_mode) {
        c = fmi.InstantiateCoSimulation("cs", token, resource_path, 0, 0, fmi3True, 0, NULL, 0, &e, log_message, NULL);
        check(R_API, c == NULL, "eventModeUsed accepted with hasEventMode = false");
        if (c) fmi.FreeInstance(c);
    }
    c = fmi.InstantiateScheduledExecution("se", token, resource_path, 0, 0, &e, log_message, NULL, NULL, NULL);
    check(R_API, (c != NULL) == has_se, "Scheduled Execution with the token: %p, declared %d", (void *)c, has_se);
    if (c) fmi.FreeInstance(c);
    env_off(&e);
    /* Logging: every category on, a short run; the messages are checked by F302. */
    Inst *x = instantiate(0, 0);
    const char *all[16];
    for (int i = 0; i < n_cats; i++) all[i] = cats[i];
    check(R_LOG, fmi.SetDebugLogging(x->c, fmi3True, (size_t)n_cats, all) == fmi3OK, "SetDebugLogging refused");
    start(x, 0, 0, NULL);
    fmi3Boolean term, early;
    double last;
    for (int k = 0; k < 5; k++, x->t += 1e-3) step(x, 1e-3, &term, &early, &last);
    check(R_LOG, x->env.messages > 5, "only %d messages with logCalls on", x->env.messages);
    release(x);
}

/* ---------------------------------------------------------------- F303, F304: state tables */

enum { S_INST, S_INIT, S_STEP, S_EVENT, S_CT, S_TERM, N_STATES };
static const char *state_name[N_STATES] = {"Instantiated", "InitializationMode", "StepMode",
                                           "EventMode", "ContinuousTimeMode", "Terminated"};
#define B(s) (1u << (s))

typedef enum {
    F_ENTER_INIT, F_EXIT_INIT, F_ENTER_EVENT, F_TERMINATE, F_RESET, F_GET_OUTPUT, F_SET_INPUT, F_GET_STATE,
    F_DO_STEP, F_SET_TIME, F_SET_STATES, F_GET_DERIVATIVES, F_GET_INDICATORS, F_GET_STATES, F_GET_NOMINALS,
    F_UPDATE, F_ENTER_CT, F_COMPLETED, N_FUNCS
} Func;

static const char *func_name[N_FUNCS] = {
    "fmi3EnterInitializationMode", "fmi3ExitInitializationMode", "fmi3EnterEventMode", "fmi3Terminate",
    "fmi3Reset", "fmi3GetFloat64 (an output)", "fmi3SetFloat64 (a continuous input)", "fmi3GetFMUState",
    "fmi3DoStep", "fmi3SetTime", "fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators", "fmi3GetContinuousStates", "fmi3GetNominalsOfContinuousStates",
    "fmi3UpdateDiscreteStates", "fmi3EnterContinuousTimeMode", "fmi3CompletedIntegratorStep"};

/* Where each call is allowed (FMI 3.0 sections 4.2 for Co-Simulation without event mode,
 * 3.2 for Model Exchange); the cells the standard leaves to the FMU (getters in
 * Instantiated, the Model Exchange functions' count queries) are not tested. */
#define CS_STATES (B(S_INST) | B(S_INIT) | B(S_STEP) | B(S_TERM))
#define ME_STATES (B(S_INST) | B(S_INIT) | B(S_EVENT) | B(S_CT) | B(S_TERM))
#define EVAL (B(S_INIT) | B(S_EVENT) | B(S_CT) | B(S_TERM))
static const unsigned cs_allowed[N_FUNCS] = {
    [F_ENTER_INIT] = B(S_INST), [F_EXIT_INIT] = B(S_INIT), [F_ENTER_EVENT] = 0, [F_TERMINATE] = B(S_STEP),
    [F_RESET] = CS_STATES, [F_GET_OUTPUT] = B(S_INIT) | B(S_STEP) | B(S_TERM),
    [F_SET_INPUT] = B(S_INST) | B(S_INIT) | B(S_STEP), [F_GET_STATE] = CS_STATES, [F_DO_STEP] = B(S_STEP),
    /* The Model Exchange functions are never allowed on a Co-Simulation instance. */
};
static const unsigned me_allowed[N_FUNCS] = {
    [F_ENTER_INIT] = B(S_INST), [F_EXIT_INIT] = B(S_INIT), [F_ENTER_EVENT] = B(S_CT),
    [F_TERMINATE] = B(S_EVENT) | B(S_CT), [F_RESET] = ME_STATES, [F_GET_OUTPUT] = EVAL,
    [F_SET_INPUT] = B(S_INST) | B(S_INIT) | B(S_EVENT) | B(S_CT), [F_GET_STATE] = ME_STATES, [F_DO_STEP] = 0,
    [F_SET_TIME] = B(S_EVENT) | B(S_CT), [F_SET_STATES] = B(S_CT), [F_GET_DERIVATIVES] = EVAL,
    [F_GET_INDICATORS] = EVAL, [F_GET_STATES] = EVAL, [F_GET_NOMINALS] = EVAL, [F_UPDATE] = B(S_EVENT),
    [F_ENTER_CT] = B(S_EVENT), [F_COMPLETED] = B(S_CT),
};
/* Cells not tested, where implementations read the standard differently: fmi3EnterEventMode in
 * EventMode, and fmi3GetNominalsOfContinuousStates in Instantiated and InitializationMode (the
 * FMI 2.0 table allows the nominals in instantiated but not in initializationMode; this FMU
 * keeps that reading for FMI 3.0, the Reference FMUs the opposite one). */
static const unsigned me_untested[N_FUNCS] = {[F_ENTER_EVENT] = B(S_EVENT), [F_GET_NOMINALS] = B(S_INST) | B(S_INIT)};

static Inst *in_state(int me, int s) {
    Inst *x = instantiate(me, 0);
    if (s == S_INST) return x;
    fmi.EnterInitializationMode(x->c, fmi3False, 0, 0, fmi3False, 0);
    if (s == S_INIT) return x;
    fmi.ExitInitializationMode(x->c);
    if (s == S_EVENT || s == S_STEP) return x;
    if (me) {
        fmi3Boolean term = 0, def = 0;
        double n;
        update(x, &term, &def, &n);
        fmi.EnterContinuousTimeMode(x->c);
    }
    if (s == S_TERM) fmi.Terminate(x->c);
    return x;
}

static fmi3Status call(Inst *x, Func f) {
    double buf[64] = {0}, r = 0.0;
    fmi3ValueReference in = vr_of("F_ext_in"), out = vr_of("F_int");
    fmi3Boolean a = 0, b = 0, c = 0, d = 0;
    fmi3FMUState st = NULL;
    fmi3Status s;
    switch (f) {
    case F_ENTER_INIT: return fmi.EnterInitializationMode(x->c, fmi3False, 0, 0, fmi3False, 0);
    case F_EXIT_INIT: return fmi.ExitInitializationMode(x->c);
    case F_ENTER_EVENT: return fmi.EnterEventMode(x->c);
    case F_TERMINATE: return fmi.Terminate(x->c);
    case F_RESET: return fmi.Reset(x->c);
    case F_GET_OUTPUT: return fmi.GetFloat64(x->c, &out, 1, &r, 1);
    case F_SET_INPUT: r = 0.1; return fmi.SetFloat64(x->c, &in, 1, &r, 1);
    case F_GET_STATE:
        s = fmi.GetFMUState(x->c, &st);
        if (st) fmi.FreeFMUState(x->c, &st);
        return s;
    case F_DO_STEP: return fmi.DoStep(x->c, 0.0, 1e-3, fmi3True, &a, &b, &c, &r);
    case F_SET_TIME: return fmi.SetTime(x->c, 0.0);
    case F_SET_STATES: {
        Inst *y = in_state(1, S_EVENT);
        fmi.GetContinuousStates(y->c, buf, (size_t)nx);
        release(y);
        return fmi.SetContinuousStates(x->c, buf, (size_t)nx);
    }
    case F_GET_DERIVATIVES: return fmi.GetContinuousStateDerivatives(x->c, buf, (size_t)nx);
    case F_GET_INDICATORS: return fmi.GetEventIndicators(x->c, buf, (size_t)nz);
    case F_GET_STATES: return fmi.GetContinuousStates(x->c, buf, (size_t)nx);
    case F_GET_NOMINALS: return fmi.GetNominalsOfContinuousStates(x->c, buf, (size_t)nx);
    case F_UPDATE: return fmi.UpdateDiscreteStates(x->c, &a, &b, &c, &d, &a, &r);
    case F_ENTER_CT: return fmi.EnterContinuousTimeMode(x->c);
    case F_COMPLETED: return fmi.CompletedIntegratorStep(x->c, fmi3True, &a, &b);
    default: return fmi3Fatal;
    }
}

static void state_tables(void) {
    for (int me = 0; me < 2; me++) {
        if (me ? !has_me : !has_cs) continue;
        const unsigned *allowed = me ? me_allowed : cs_allowed;
        int rule_id = me ? R_ME_TABLE : R_CS_TABLE;
        for (int s = 0; s < N_STATES; s++) {
            if (!((me ? ME_STATES : CS_STATES) & B(s))) continue;
            for (int f = 0; f < N_FUNCS; f++) {
                if (me && (me_untested[f] & B(s))) continue;
                Inst *x = in_state(me, s);
                fmi3Status st = call(x, (Func)f);
                if (allowed[f] & B(s))
                    check(rule_id, st == fmi3OK || st == fmi3Warning, "%s in %s: status %d where the table allows it",
                          func_name[f], state_name[s], st);
                else
                    check(rule_id, st == fmi3Error, "%s in %s: status %d where the table forbids it", func_name[f],
                          state_name[s], st);
                release(x);
            }
        }
        Inst *x = instantiate(me, 0);
        check(rule_id, start(x, me, 0, NULL), "Instantiated -> InitializationMode -> %s", me ? "ContinuousTimeMode" : "StepMode");
        check(rule_id, fmi.Terminate(x->c) == fmi3OK && fmi.Reset(x->c) == fmi3OK && start(x, me, 0, NULL),
              "Terminated -> Reset -> a second run");
        release(x);
    }
}

/* ---------------------------------------------------------------- F305-F309: values */

/* The number of scalar values of array variable `name`: the product of its dimensions. */
static size_t array_size(const char *name) {
    char key[128];
    snprintf(key, sizeof key, "name=\"%s\"", name);
    const char *p = strstr(description, key);
    const char *end = p ? strstr(p, "</Float64>") : NULL;
    size_t m = 1;
    for (const char *d = p; d && (d = strstr(d + 1, "<Dimension ")) && d < end;) {
        char buf[32];
        if (!attr(d, "start", buf, sizeof buf)) return 0;
        m *= (size_t)atoi(buf);
    }
    return m;
}


static void values(void) {
    Inst *x = instantiate(1, 0);
    start(x, 1, 1, NULL);
    size_t n = 0;
    check(R_COUNTS, fmi.GetNumberOfContinuousStates(x->c, &n) == fmi3OK && n == (size_t)nx,
          "fmi3GetNumberOfContinuousStates = %zu, the description has %d", n, nx);
    check(R_COUNTS, fmi.GetNumberOfEventIndicators(x->c, &n) == fmi3OK && n == (size_t)nz,
          "fmi3GetNumberOfEventIndicators = %zu, the description has %d", n, nz);
    double s[64], d[64];
    check(R_COUNTS, fmi.GetContinuousStates(x->c, s, (size_t)nx) == fmi3OK, "the states");
    check(R_COUNTS, fmi.GetContinuousStates(x->c, s, (size_t)nx + 1) == fmi3Error, "nx + 1 states accepted");
    check(R_COUNTS, fmi.GetContinuousStateDerivatives(x->c, d, (size_t)nx - 1) == fmi3Error, "nx - 1 derivatives accepted");
    check(R_COUNTS, fmi.GetEventIndicators(x->c, d, (size_t)nz + 1) == fmi3Error, "nz + 1 indicators accepted");
    check(R_COUNTS, fmi.GetContinuousStates(x->c, NULL, (size_t)nx) == fmi3Error, "states into NULL accepted");
    fmi3Boolean term = 0, def = 0;
    double next;
    update(x, &term, &def, &next);
    fmi.EnterContinuousTimeMode(x->c);
    double bad[64];
    memcpy(bad, s, sizeof bad);
    bad[1] = NAN;
    check(R_COUNTS, fmi.SetContinuousStates(x->c, bad, (size_t)nx) == fmi3Error, "a NaN state accepted");
    check(R_COUNTS, fmi.SetContinuousStates(x->c, s, (size_t)nx - 1) == fmi3Error, "nx - 1 states set");
    double now[64];
    fmi.GetContinuousStates(x->c, now, (size_t)nx);
    check(R_COUNTS, same_bits(now, s, (size_t)nx), "a refused fmi3SetContinuousStates changed the states");

    /* Arrays (2.2.6 in FMI 3.0: nValues is the total number of scalar values, arrays
     * serialized row-major): an array variable and a scalar, in both orders. */
    const Var *arr = NULL, *sc = find_var("controller.G");
    for (int i = 0; i < n_vars; i++)
        if (vars[i].dims > 0 && !strcmp(vars[i].type, "Float64")) arr = &vars[i];
    check(R_ARRAYS, arr && sc, "no Float64 array variable in the description");
    if (arr && sc) {
        size_t m = array_size(arr->name);
        double v[64], w[64], u[64], g = NAN;
        fmi3ValueReference a = arr->vr, both[2] = {arr->vr, sc->vr}, back[2] = {sc->vr, arr->vr};
        check(R_ARRAYS, m > 1 && m < 60, "array %s of %zu values", arr->name, m);
        check(R_ARRAYS, fmi.GetFloat64(x->c, &a, 1, v, m) == fmi3OK, "%s with nValues = %zu", arr->name, m);
        for (size_t k = 0; k < m; k++) check(R_ARRAYS, isfinite(v[k]), "%s[%zu] = %g", arr->name, k, v[k]);
        check(R_ARRAYS, fmi.GetFloat64(x->c, &a, 1, w, m - 1) == fmi3Error, "nValues = %zu accepted for %zu", m - 1, m);
        check(R_ARRAYS, fmi.GetFloat64(x->c, &a, 1, w, m + 1) == fmi3Error, "nValues = %zu accepted for %zu", m + 1, m);
        check(R_ARRAYS, fmi.GetFloat64(x->c, &a, 1, w, 1) == fmi3Error, "nValues = 1 accepted for %zu", m);
        check(R_ARRAYS, fmi.GetFloat64(x->c, both, 2, w, m) == fmi3Error, "nValues = %zu for an array and a scalar", m);
        fmi.GetFloat64(x->c, &both[1], 1, &g, 1);
        check(R_ORDER, fmi.GetFloat64(x->c, both, 2, w, m + 1) == fmi3OK, "array then scalar");
        check(R_ORDER, same_bits(w, v, m) && same_bits(&w[m], &g, 1), "array then scalar: values out of order");
        check(R_ORDER, fmi.GetFloat64(x->c, back, 2, u, m + 1) == fmi3OK, "scalar then array");
        check(R_ORDER, same_bits(u, &g, 1) && same_bits(&u[1], v, m), "scalar then array: values out of order");
        fmi3ValueReference twice[2] = {arr->vr, arr->vr};
        double z[128];
        check(R_ORDER, fmi.GetFloat64(x->c, twice, 2, z, 2 * m) == fmi3OK && same_bits(z, v, m) && same_bits(&z[m], v, m),
              "the array twice");
    }
    release(x);

    /* Strings (2.2.6): set and read back (with '#' and '%', which FMI 3.0 does not escape),
     * NULL and a wrong nValues refused; Binary on a variable of another type refused. */
    const Var *str = NULL;
    for (int i = 0; i < n_vars; i++)
        if (!strcmp(vars[i].type, "String") && !strcmp(vars[i].causality, "parameter")) str = &vars[i];
    check(R_STRINGS, str != NULL, "no String parameter");
    x = instantiate(0, 0);
    if (str) {
        fmi3String text = "a#b %d 100%", got = NULL, none = NULL;
        check(R_STRINGS, fmi.SetString(x->c, &str->vr, 1, &text, 1) == fmi3OK, "fmi3SetString");
        fmi.EnterInitializationMode(x->c, fmi3False, 0, 0, fmi3False, 0);
        check(R_STRINGS, fmi.GetString(x->c, &str->vr, 1, &got, 1) == fmi3OK && got && !strcmp(got, text),
              "read back \"%s\"", got ? got : "(NULL)");
        fmi.Reset(x->c);
        check(R_STRINGS, fmi.SetString(x->c, &str->vr, 1, &none, 1) == fmi3Error, "a NULL string accepted");
        fmi3String two[2] = {text, text};
        check(R_STRINGS, fmi.SetString(x->c, &str->vr, 1, two, 2) == fmi3Error, "nValues = 2 for one string");
        check(R_STRINGS, fmi.SetString(x->c, &str->vr, 1, NULL, 1) == fmi3Error, "NULL values accepted");
        fmi3ValueReference f = vr_of("F_int");
        check(R_STRINGS, fmi.SetString(x->c, &f, 1, &text, 1) == fmi3Error, "a string set into a Float64");
    }
    fmi.EnterInitializationMode(x->c, fmi3False, 0, 0, fmi3False, 0);
    fmi3ValueReference f = vr_of("F_int");
    size_t size = 3;
    fmi3Binary bin = (const fmi3Byte *)"abc", got_bin = NULL;
    check(R_BINARY, fmi.GetBinary(x->c, &f, 1, &size, &got_bin, 1) == fmi3Error, "fmi3GetBinary of a Float64 accepted");
    check(R_BINARY, fmi.GetBinary(x->c, NULL, 0, NULL, NULL, 0) == fmi3OK, "fmi3GetBinary of nothing refused");
    fmi.Reset(x->c);
    check(R_BINARY, fmi.SetBinary(x->c, &f, 1, &size, &bin, 1) == fmi3Error, "fmi3SetBinary into a Float64 accepted");
    if (str) check(R_BINARY, fmi.SetBinary(x->c, &str->vr, 1, &size, &bin, 1) == fmi3Error, "fmi3SetBinary into a String");
    release(x);
}

/* ---------------------------------------------------------------- F310: the stroke end (CS) */

static void stroke_cs(void) {
    for (int early = 0; early < 2; early++) {
        Inst *x = instantiate(0, early);
        fmi3ValueReference mode = vr_of("motion.mode"), ctl = vr_of("controller.enabled");
        fmi3Int64 force = 3;
        fmi3Boolean off = fmi3False;
        fmi.SetInt64(x->c, &mode, 1, &force, 1);
        fmi.SetBoolean(x->c, &ctl, 1, &off, 1);
        set(x, "F_ext_in", 200.0);
        start(x, 0, 0, NULL);
        fmi3Boolean term = 0, er = 0;
        double last = NAN, h = 1e-3;
        int k = 0;
        for (; k < 100000; k++) {
            fmi3Status s = step(x, h, &term, &er, &last);
            check(R_STROKE_CS, s == fmi3OK, "step %d: status %d (%s)", k, s, x->env.last);
            if (s != fmi3OK || term) break;
            check(R_STROKE_CS, !er, "earlyReturn without terminateSimulation");
            x->t += h;
        }
        check(R_STROKE_CS, term, "no terminateSimulation with 200 N pushing out of the stroke");
        check(R_STROKE_CS, early ? er && last > x->t && last < x->t + h : !er,
              "earlyReturnAllowed = %d: earlyReturn %d, lastSuccessfulTime %g in step [%g, %g]", early, er, last, x->t,
              x->t + h);
        check(R_STROKE_CS, !early || cs_early_return, "early return from an FMU without mightReturnEarlyFromDoStep");
        check(R_STROKE_CS, isfinite(get(x, "delta")) && isfinite(get(x, "F_int")), "outputs not finite at the end");
        fmi3Boolean ev = 0;
        check(R_STROKE_CS, fmi.DoStep(x->c, x->t + h, h, fmi3True, &ev, &term, &er, &last) == fmi3Error,
              "a step after terminateSimulation accepted");
        check(R_STROKE_CS, fmi.Terminate(x->c) == fmi3OK, "fmi3Terminate after terminateSimulation");
        release(x);
    }
}

/* ---------------------------------------------------------------- F311-F313: Model Exchange */

static void me_events(void) {
    Inst *x = instantiate(1, 0);
    fmi3Boolean term = 0, def = 0;
    double next = 0;
    start(x, 1, 1, NULL);
    check(R_EVENTS, update(x, &term, &def, &next) == fmi3OK && !term && def && next > 0,
          "the first update: terminate %d, next defined %d at %g", term, def, next);
    fmi.EnterContinuousTimeMode(x->c);
    fmi3ValueReference meas = vr_of("F_int_meas");
    double held = NAN, now = NAN;
    fmi.GetFloat64(x->c, &meas, 1, &held, 1);
    int events = 0, changed = 0;
    while (x->t < 0.01 && def) {
        while (x->t < next) {
            check(R_EVENTS, euler(x, 2.5e-4, next) == fmi3OK, "a step to %g", x->t);
            fmi.GetFloat64(x->c, &meas, 1, &now, 1);
            check(R_EVENTS, same_bits(&now, &held, 1), "F_int_meas changed between events at %g", x->t);
        }
        fmi3Boolean enter = 7, tsim = 7;
        check(R_EVENTS, fmi.CompletedIntegratorStep(x->c, fmi3True, &enter, &tsim) == fmi3OK && !tsim,
              "CompletedIntegratorStep at the event");
        check(R_EVENTS, fmi.EnterEventMode(x->c) == fmi3OK, "EnterEventMode at %g", next);
        double was = next;
        check(R_EVENTS, update(x, &term, &def, &next) == fmi3OK && !term && next > was, "the event at %g", was);
        fmi.EnterContinuousTimeMode(x->c);
        fmi.GetFloat64(x->c, &meas, 1, &now, 1);
        changed += !same_bits(&now, &held, 1);
        held = now;
        events++;
    }
    check(R_EVENTS, events >= 5 && changed > 0, "%d events, the sample changed at %d", events, changed);
    check(R_EVENTS, x->env.warnings == 0, "%d warnings: %s", x->env.warnings, x->env.last);
    release(x);

    /* The time event stepped over is told when the step is accepted: fmi3SetTime past it is
     * silent; the first fmi3CompletedIntegratorStep past it warns, once, and asks for event mode. */
    x = instantiate(1, 0);
    start(x, 1, 0, &next);
    double past = 1.5 * next;
    char want[64], now_s[64];
    snprintf(want, sizeof want, "%g s", next);
    snprintf(now_s, sizeof now_s, "time = %g", past);
    int before = x->env.messages;
    fmi3Status s = fmi.SetTime(x->c, past);
    check(R_MISSED, s == fmi3OK && x->env.messages == before,
          "fmi3SetTime(%g) past the event at %g: status %d, %d messages, last \"%s\"", past, next, s,
          x->env.messages - before, x->env.last);
    double st[64], d[64];
    fmi.GetContinuousStates(x->c, st, (size_t)nx);
    check(R_MISSED, fmi.SetContinuousStates(x->c, st, (size_t)nx) == fmi3OK &&
                        fmi.GetContinuousStateDerivatives(x->c, d, (size_t)nx) == fmi3OK,
          "the states and derivatives past the event");
    fmi3Boolean enter = 7, tsim = 7;
    s = fmi.CompletedIntegratorStep(x->c, fmi3True, &enter, &tsim);
    check(R_MISSED,
          s == fmi3Warning && enter && !tsim && x->env.messages == before + 1 && x->env.last_status == fmi3Warning &&
              strstr(x->env.last, want) && strstr(x->env.last, now_s),
          "CompletedIntegratorStep past the event at %g: %d, enter %d, terminate %d, %d messages, last \"%s\"", next,
          s, enter, tsim, x->env.messages - before, x->env.last);
    before = x->env.messages;
    check(R_MISSED, fmi.SetTime(x->c, past + 1e-5) == fmi3OK && x->env.messages == before, "SetTime again");
    enter = 7;
    s = fmi.CompletedIntegratorStep(x->c, fmi3True, &enter, &tsim);
    check(R_MISSED, s == fmi3OK && enter && x->env.messages == before,
          "told twice: CompletedIntegratorStep %d, enter %d, %d more messages", s, enter, x->env.messages - before);
    check(R_MISSED, fmi.SetTime(x->c, next) == fmi3OK, "back to the event");
    s = fmi.CompletedIntegratorStep(x->c, fmi3True, &enter, &tsim);
    check(R_MISSED, s == fmi3OK && !enter, "at the event: enterEventMode %d", enter);
    release(x);

    /* The stroke end as a state event. */
    x = instantiate(1, 0);
    fmi3ValueReference mode = vr_of("motion.mode"), ctl = vr_of("controller.enabled");
    fmi3Int64 force = 3;
    fmi3Boolean off = fmi3False;
    fmi.SetInt64(x->c, &mode, 1, &force, 1);
    fmi.SetBoolean(x->c, &ctl, 1, &off, 1);
    set(x, "F_ext_in", 200.0);
    start(x, 1, 0, &next);
    double z0[64], z1[64];
    fmi.GetEventIndicators(x->c, z0, (size_t)nz);
    for (int i = 0; i < nz; i++) check(R_STROKE_ME, z0[i] > 0, "indicator %d = %g at the start", i, z0[i]);
    int crossed = 0;
    for (int k = 0; k < 200000 && !crossed; k++) {
        euler(x, 1e-5, next);
        fmi.GetEventIndicators(x->c, z1, (size_t)nz);
        for (int i = 0; i < nz; i++) crossed |= (z0[i] > 0) != (z1[i] > 0);
        if (crossed || x->t >= next) {
            fmi.EnterEventMode(x->c);
            s = update(x, &term, &def, &next);
            if (!def) next = INFINITY;
            if (crossed)
                check(R_STROKE_ME, s == fmi3OK && term, "at the stroke end (t = %g): status %d, terminate %d", x->t, s, term);
            else {
                check(R_STROKE_ME, s == fmi3OK && !term, "time event at %g", x->t);
                fmi.EnterContinuousTimeMode(x->c);
            }
        }
    }
    check(R_STROKE_ME, crossed, "no indicator changed sign with 200 N (t = %g)", x->t);
    check(R_STROKE_ME, fmi.Terminate(x->c) == fmi3OK, "fmi3Terminate after terminateSimulation");
    release(x);
}

/* ---------------------------------------------------------------- F314: FMU state */

static void fmu_state(void) {
    enum { STEPS = 40 };
    double a[STEPS], b[STEPS];
    for (int me = 0; me < 2; me++) {
        int can = me ? me_state : cs_state, ser = me ? me_serialize : cs_serialize;
        if (!can || (me ? !has_me : !has_cs)) continue;
        Inst *x = instantiate(me, 0);
        double next = INFINITY;
        start(x, me, 0, &next);
        fmi3FMUState st = NULL;
        check(R_FMU_STATE, fmi.GetFMUState(x->c, &st) == fmi3OK, "fmi3GetFMUState (%s)", me ? "ME" : "CS");
        double t0 = x->t;
        fmi3Boolean term, er;
        double last;
        for (int k = 0; k < STEPS; k++) {
            if (me) euler(x, 1e-4, INFINITY);
            else
                step(x, 1e-3, &term, &er, &last), x->t += 1e-3;
            a[k] = get(x, "delta") + get(x, "F_int");
        }
        Inst *y = x;
        size_t n = 0;
        char *buf = NULL;
        fmi3FMUState st2 = NULL;
        if (ser) {
            check(R_FMU_STATE, fmi.SerializedFMUStateSize(x->c, st, &n) == fmi3OK && n > 0, "size");
            buf = malloc(n);
            check(R_FMU_STATE, fmi.SerializeFMUState(x->c, st, (fmi3Byte *)buf, n) == fmi3OK, "serialize");
            y = instantiate(me, 0);
            check(R_FMU_STATE, fmi.DeserializeFMUState(y->c, (fmi3Byte *)buf, n, &st2) == fmi3OK, "deserialize");
            check(R_FMU_STATE, fmi.SetFMUState(y->c, st2) == fmi3OK, "set the deserialized state");
        } else
            check(R_FMU_STATE, fmi.SetFMUState(x->c, st) == fmi3OK, "fmi3SetFMUState");
        y->t = t0;
        for (int k = 0; k < STEPS; k++) {
            if (me) euler(y, 1e-4, INFINITY);
            else
                step(y, 1e-3, &term, &er, &last), y->t += 1e-3;
            b[k] = get(y, "delta") + get(y, "F_int");
        }
        check(R_FMU_STATE, same_bits(a, b, STEPS), "the %s run differs (%s)", ser ? "deserialized" : "restored",
              me ? "ME" : "CS");
        if (st2) fmi.FreeFMUState(y->c, &st2);
        if (y != x) release(y);
        free(buf);
        fmi.FreeFMUState(x->c, &st);
        release(x);
    }
}

/* ---------------------------------------------------------------- main */

int main(int argc, char **argv) {
    program_name = "fmi3_master";
    if (argc != 2) {
        fprintf(stderr, "usage: fmi3_master <unzipped FMU directory>\n");
        return 2;
    }
    R_API = rule("F301", "fmi3GetVersion is \"3.0\"; each fmi3Instantiate* succeeds with the description's "
                         "instantiationToken exactly for the interfaces it declares, and returns NULL for a wrong "
                         "token and for eventModeUsed without hasEventMode (2.3.1)");
    R_LOG = rule("F302", "every logMessage call carries its instanceEnvironment, a declared category, a status and a "
                         "message (2.3.1)");
    R_CS_TABLE = rule("F303", "the Co-Simulation state machine: each call in Instantiated, InitializationMode, "
                              "StepMode and Terminated succeeds where allowed and returns fmi3Error where not; no "
                              "Model Exchange function and no fmi3EnterEventMode without event mode (4.2)");
    R_ME_TABLE = rule("F304", "the Model Exchange state machine: each call in Instantiated, InitializationMode, "
                              "EventMode, ContinuousTimeMode and Terminated succeeds where allowed and returns fmi3Error "
                              "where not; fmi3DoStep never (3.2)");
    R_COUNTS = rule("F305", "fmi3GetNumberOfContinuousStates and ...EventIndicators equal the description's "
                            "<ModelStructure>; a wrong nContinuousStates or nEventIndicators, NULL and NaN states are "
                            "refused and change nothing (3.2)");
    R_ARRAYS = rule("F306", "an array variable is read with nValues = the product of its dimensions; a wrong nValues "
                            "is refused (2.2.6)");
    R_ORDER = rule("F307", "values come in the order of the value references, an array's elements together (2.2.6)");
    R_STRINGS = rule("F308", "String values are read back as set ('#' and '%' unchanged); NULL and a wrong nValues are "
                             "refused (2.2.6)");
    R_BINARY = rule("F309", "Binary access to a variable that is not Binary is refused; an empty request succeeds (2.2.6)");
    R_STROKE_CS = rule("F310", "at the stroke end fmi3DoStep returns fmi3OK with terminateSimulation = true, "
                               "earlyReturn only when the importer allowed it (lastSuccessfulTime inside the step); "
                               "a further step is refused, fmi3Terminate allowed (4.2.3)");
    R_EVENTS = rule("F311", "Model Exchange time events: fmi3UpdateDiscreteStates gives the next event after the "
                            "current time, the sampled output holds between events and changes at them, no warning (3.2)");
    R_MISSED = rule("F312", "a time event stepped over is told when the step is accepted: fmi3SetTime past it is "
                            "silent; the first fmi3CompletedIntegratorStep past it returns fmi3Warning naming the event "
                            "time and the time, once, and it asks for event mode until the time is set back (3.2)");
    R_STROKE_ME = rule("F313", "the stroke end is a state event: indicators positive inside, one changes sign, the "
                               "update there returns terminateSimulation = true (3.1, 3.2)");
    R_FMU_STATE = rule("F314", "canGetAndSetFMUState / canSerializeFMUState of each interface: a state set back (or "
                               "serialized into a fresh instance) reproduces the run bit for bit (2.3.6)");
    const char *dir = argv[1];
    char path[4096], identifier[128] = "";
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    description = read_file(path);
    if (!description) {
        fprintf(stderr, "fmi3_master: cannot read %s\n", path);
        return 2;
    }
    const char *root = strstr(description, "<fmiModelDescription");
    const char *cs = strstr(description, "<CoSimulation"), *me = strstr(description, "<ModelExchange");
    has_cs = cs != NULL;
    has_me = me != NULL;
    has_se = strstr(description, "<ScheduledExecution") != NULL;
    if (!root || !attr(root, "instantiationToken", token, sizeof token) ||
        !attr(cs ? cs : me, "modelIdentifier", identifier, sizeof identifier)) {
        fprintf(stderr, "fmi3_master: %s is not an FMI 3.0 description\n", path);
        return 2;
    }
    cs_event_mode = flag(cs, "hasEventMode", 0);
    cs_early_return = flag(cs, "mightReturnEarlyFromDoStep", 0);
    cs_state = flag(cs, "canGetAndSetFMUState", 0);
    cs_serialize = flag(cs, "canSerializeFMUState", 0);
    me_state = flag(me, "canGetAndSetFMUState", 0);
    me_serialize = flag(me, "canSerializeFMUState", 0);
    for (const char *p = description; (p = strstr(p + 1, "<ContinuousStateDerivative "));) nx++;
    for (const char *p = description; (p = strstr(p + 1, "<EventIndicator "));) nz++;
    n_cats = read_categories(description, cats, 16);
    read_variables(description);
    snprintf(resource_path, sizeof resource_path, "%s/resources/", dir);
    snprintf(path, sizeof path, FMU_BINARY, dir, FMI3_PLATFORM, identifier);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "fmi3_master: dlopen %s: %s\n", path, dlerror());
        return 2;
    }
    LOAD(fmi, GetVersion, "fmi3GetVersion");
    LOAD(fmi, SetDebugLogging, "fmi3SetDebugLogging");
    LOAD(fmi, InstantiateModelExchange, "fmi3InstantiateModelExchange");
    LOAD(fmi, InstantiateCoSimulation, "fmi3InstantiateCoSimulation");
    LOAD(fmi, InstantiateScheduledExecution, "fmi3InstantiateScheduledExecution");
    LOAD(fmi, FreeInstance, "fmi3FreeInstance");
    LOAD(fmi, EnterInitializationMode, "fmi3EnterInitializationMode");
    LOAD(fmi, ExitInitializationMode, "fmi3ExitInitializationMode");
    LOAD(fmi, EnterEventMode, "fmi3EnterEventMode");
    LOAD(fmi, Terminate, "fmi3Terminate");
    LOAD(fmi, Reset, "fmi3Reset");
    LOAD(fmi, GetFloat64, "fmi3GetFloat64");
    LOAD(fmi, SetFloat64, "fmi3SetFloat64");
    LOAD(fmi, GetInt64, "fmi3GetInt64");
    LOAD(fmi, SetInt64, "fmi3SetInt64");
    LOAD(fmi, SetBoolean, "fmi3SetBoolean");
    LOAD(fmi, GetString, "fmi3GetString");
    LOAD(fmi, SetString, "fmi3SetString");
    LOAD(fmi, GetBinary, "fmi3GetBinary");
    LOAD(fmi, SetBinary, "fmi3SetBinary");
    LOAD(fmi, GetFMUState, "fmi3GetFMUState");
    LOAD(fmi, SetFMUState, "fmi3SetFMUState");
    LOAD(fmi, FreeFMUState, "fmi3FreeFMUState");
    LOAD(fmi, SerializedFMUStateSize, "fmi3SerializedFMUStateSize");
    LOAD(fmi, SerializeFMUState, "fmi3SerializeFMUState");
    LOAD(fmi, DeserializeFMUState, "fmi3DeserializeFMUState");
    LOAD(fmi, UpdateDiscreteStates, "fmi3UpdateDiscreteStates");
    LOAD(fmi, EnterContinuousTimeMode, "fmi3EnterContinuousTimeMode");
    LOAD(fmi, CompletedIntegratorStep, "fmi3CompletedIntegratorStep");
    LOAD(fmi, SetTime, "fmi3SetTime");
    LOAD(fmi, SetContinuousStates, "fmi3SetContinuousStates");
    LOAD(fmi, GetContinuousStateDerivatives, "fmi3GetContinuousStateDerivatives");
    LOAD(fmi, GetEventIndicators, "fmi3GetEventIndicators");
    LOAD(fmi, GetContinuousStates, "fmi3GetContinuousStates");
    LOAD(fmi, GetNominalsOfContinuousStates, "fmi3GetNominalsOfContinuousStates");
    LOAD(fmi, GetNumberOfEventIndicators, "fmi3GetNumberOfEventIndicators");
    LOAD(fmi, GetNumberOfContinuousStates, "fmi3GetNumberOfContinuousStates");
    LOAD(fmi, DoStep, "fmi3DoStep");

    api();
    state_tables();
    values();
    stroke_cs();
    me_events();
    fmu_state();
    check(R_LOG, foreign == 0, "%d calls with an unknown instanceEnvironment", foreign);
    char title[256];
    snprintf(title, sizeof title, "strict FMI 3.0 master (Co-Simulation and Model Exchange): %s (%d variables, %d states, %d event indicators)",
             identifier, n_vars, nx, nz);
    int rc = report(title);
    free(description);
    (void)lib;
    return rc;
}
