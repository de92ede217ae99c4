/*
 * A strict FMI 2.0 Co-Simulation master, written against the official headers
 * (fmi2Functions.h, fmi2FunctionTypes.h, fmi2TypesPlatform.h). It loads an unzipped FMU's
 * binary with dlopen, reads what it needs from the FMU's modelDescription.xml, and checks
 * rules of the standard (not of this FMU's implementation). Each rule is reported PASS or
 * FAIL with its number of checks; the exit status is non-zero if any rule failed.
 *
 *   strict_master <unzipped FMU directory>
 *
 * Built with gcc it loads binaries/linux64/<id>.so; built with x86_64-w64-mingw32-gcc (for
 * Windows, run under wine by tests/windows/run.sh) binaries/win64/<id>.dll, with the same rules.
 *
 * The rules are listed in docs/c-master.md. Everything here is the Co-Simulation face; the
 * rule registry, the loader, the reading of modelDescription.xml, the logger with its checks
 * and the memory callbacks are the ones every master shares (master.h, master2.h).
 */
#include "master2.h"

/* ---------------------------------------------------------------- rules */

enum {
    R_API,
    R_INSTANTIATE,
    R_LOG_ENV,
    R_LOG_NAME,
    R_LOG_CATEGORY,
    R_LOG_PERCENT,
    R_LOG_HASH,
    R_HASH_ESCAPED,
    R_STOP_TIME,
    R_STEP_FINISHED,
    R_OUTPUT_DERIVATIVES,
    R_STATE_TABLE,
    R_TRANSITIONS,
    R_DISCARD,
    R_CAP_VARIABLE_STEP,
    R_CAP_INTERPOLATE,
    R_CAP_INSTANCES,
    R_CAP_FMU_STATE,
    R_CAP_SERIALIZE,
    R_CAP_DIRECTIONAL,
    R_MEMORY,
    N_RULES
};

static const char *rule_text[N_RULES] = {
    [R_API] = "fmi2GetVersion is \"2.0\" and fmi2GetTypesPlatform is fmi2TypesPlatform (2.1.4)",
    [R_INSTANTIATE] = "fmi2Instantiate succeeds for Co-Simulation with the description's GUID, "
                      "and fails (NULL) for a wrong GUID and for an interface the description does not declare (2.1.5)",
    [R_LOG_ENV] = "every logger call carries the componentEnvironment of its instance (2.1.5)",
    [R_LOG_NAME] = "every logger call carries the instanceName given to fmi2Instantiate (2.1.5)",
    [R_LOG_CATEGORY] = "every logger category is one of the description's LogCategories (2.1.5, 2.2.4)",
    [R_LOG_PERCENT] = "every message is a printf format without arguments: '%' only as '%%' (2.1.5)",
    [R_LOG_HASH] = "'#' in a message only as '##' or a reference #<r|i|b|s><vr># to a variable "
                   "of that type in the description (2.1.5)",
    [R_HASH_ESCAPED] = "a '#' in a string value that the FMU logs is written '##' (2.1.5)",
    [R_STOP_TIME] = "with stopTimeDefined, steps up to stopTime (summed step sizes, rounding "
                    "allowed) succeed and a step past it returns fmi2Error; without it, stopTime "
                    "does not limit (2.1.6, 4.2.2)",
    [R_STEP_FINISHED] = "with canRunAsynchronuously = false, fmi2DoStep never returns fmi2Pending, and "
                        "stepFinished (only for an asynchronous step) is never called, NULL or not (2.1.5, 4.2.3)",
    [R_OUTPUT_DERIVATIVES] = "fmi2GetRealOutputDerivatives of order 1..maxOutputDerivativeOrder answers "
                             "fmi2OK and a finite value for every continuous Real output (4.2.1, 4.3.1)",
    [R_STATE_TABLE] = "each function called in each reachable state returns what the CS state table "
                      "allows: a permitted call succeeds, a call the table forbids returns fmi2Error (4.2.4)",
    [R_TRANSITIONS] = "the transitions of the CS state machine: instantiated -> initializationMode -> "
                      "stepComplete -> terminated, Reset to instantiated from every state, SetFMUstate "
                      "back to a saved state (4.2.4)",
    [R_DISCARD] = "after fmi2Discard: fmi2LastSuccessfulTime lies in the step, fmi2Terminated answers, "
                  "fmi2DoStep is refused and fmi2Terminate/fmi2Reset are allowed (4.2.3)",
    [R_CAP_VARIABLE_STEP] = "canHandleVariableCommunicationStepSize: steps of changing size succeed (4.3.1)",
    [R_CAP_INTERPOLATE] = "canInterpolateInputs: fmi2SetRealInputDerivatives of order 1 is accepted for "
                          "every continuous Real input (4.3.1)",
    [R_CAP_INSTANCES] = "canBeInstantiatedOnlyOncePerProcess = false: two instances stepped in turn "
                        "give exactly the results of one alone (4.3.1)",
    [R_CAP_FMU_STATE] = "canGetAndSetFMUstate: a state set back reproduces the run bit for bit (2.1.8)",
    [R_CAP_SERIALIZE] = "canSerializeFMUstate: a state serialized and deserialized into another "
                        "instance reproduces the run bit for bit (2.1.8)",
    [R_CAP_DIRECTIONAL] = "providesDirectionalDerivative = false: the master does not call "
                          "fmi2GetDirectionalDerivative (nothing to check but the flag)",
    [R_MEMORY] = "memory callbacks: with canNotUseMemoryManagementFunctions = true the FMU instantiates with "
                 "NULL allocateMemory/freeMemory and never calls counting ones; every block it "
                 "allocates through them is freed by fmi2FreeInstance (2.1.5, 4.3.1)",
};

/* ---------------------------------------------------------------- the FMU */

static Fmi2 fmi;

/* ---------------------------------------------------------------- modelDescription.xml */

static char guid[128];
static int has_model_exchange;

/* Capability flags of <CoSimulation>. */
static int can_variable_step, can_interpolate, max_deriv_order, can_async, once_per_process,
    no_memory_functions, can_fmu_state, can_serialize, provides_directional;

static int parse_description(const char *path) {
    char *xml = read_file(path);
    if (!xml) return 0;
    const char *root = strstr(xml, "<fmiModelDescription");
    if (!root || !attr(root, "guid", guid, sizeof guid)) return 0;
    has_model_exchange = strstr(xml, "<ModelExchange") != NULL;
    const char *cs = strstr(xml, "<CoSimulation");
    if (!cs) return 0;
    can_variable_step = flag(cs, "canHandleVariableCommunicationStepSize", 0);
    can_interpolate = flag(cs, "canInterpolateInputs", 0);
    max_deriv_order = flag(cs, "maxOutputDerivativeOrder", 0);
    can_async = flag(cs, "canRunAsynchronuously", 0);
    once_per_process = flag(cs, "canBeInstantiatedOnlyOncePerProcess", 0);
    no_memory_functions = flag(cs, "canNotUseMemoryManagementFunctions", 0);
    can_fmu_state = flag(cs, "canGetAndSetFMUstate", 0);
    can_serialize = flag(cs, "canSerializeFMUstate", 0);
    provides_directional = flag(cs, "providesDirectionalDerivative", 0);
    n_cats = read_categories(xml, cats, 16);
    read_variables(xml);
    free(xml);
    return n_vars > 0;
}

/* ---------------------------------------------------------------- callbacks */

static void step_finished(fmi2ComponentEnvironment ce, fmi2Status status) {
    (void)status;
    Env *e = env_find(ce);
    if (e) e->step_finished_calls++;
    else foreign++;
}

/* ---------------------------------------------------------------- helpers */

static char resource_uri[4200];

/* Instantiates `name` with counting memory callbacks (or NULL ones when `null_memory`), and
 * stepFinished when `with_step_finished`. */
static Inst *instantiate(const char *name, int with_step_finished, int null_memory, int logging_on) {
    Inst *x = calloc(1, sizeof *x);
    x->env.name = name;
    env_on(&x->env);
    x->cb.logger = logger;
    x->cb.allocateMemory = null_memory ? NULL : count_alloc;
    x->cb.freeMemory = null_memory ? NULL : count_free;
    x->cb.stepFinished = with_step_finished ? step_finished : NULL;
    x->cb.componentEnvironment = &x->env;
    x->c = fmi.Instantiate(name, fmi2CoSimulation, guid, resource_uri, &x->cb, fmi2False,
                           logging_on ? fmi2True : fmi2False);
    if (!x->c) {
        fprintf(stderr, "strict_master: fmi2Instantiate of %s failed\n", name);
        exit(2);
    }
    return x;
}

static void release(Inst *x) {
    fmi.FreeInstance(x->c);
    env_off(&x->env);
    free(x);
}

static fmi2Status set_real(Inst *x, const char *name, double v) {
    unsigned vr = vr_of(name);
    return fmi.SetReal(x->c, &vr, 1, &v);
}

static double get_real(Inst *x, const char *name) {
    unsigned vr = vr_of(name);
    double v = NAN;
    fmi.GetReal(x->c, &vr, 1, &v);
    return v;
}

static int init(Inst *x, double stop_time, int stop_defined) {
    return fmi.SetupExperiment(x->c, fmi2False, 0.0, 0.0, stop_defined, stop_time) == fmi2OK &&
           fmi.EnterInitializationMode(x->c) == fmi2OK && fmi.ExitInitializationMode(x->c) == fmi2OK;
}

/* Outputs to compare runs by, as bits. */
static const char *trace_names[] = {"F_int", "delta", "F_int_meas", "V1", "F_ref"};
#define N_TRACE 5

static void outputs(Inst *x, uint64_t out[N_TRACE]) {
    for (int i = 0; i < N_TRACE; i++) {
        double v = get_real(x, trace_names[i]);
        memcpy(&out[i], &v, sizeof v);
    }
}

/* Steps n times by h from t and appends the outputs to trace (n * N_TRACE words). */
static int run(Inst *x, double *t, double h, int n, uint64_t *trace) {
    for (int k = 0; k < n; k++) {
        if (fmi.DoStep(x->c, *t, h, fmi2True) != fmi2OK) return 0;
        *t += h;
        if (trace) outputs(x, trace + (size_t)k * N_TRACE);
    }
    return 1;
}

/* Drives a fresh instance into force mode and steps until the stroke is left (fmi2Discard). */
static int drive_to_discard(Inst *x, double *t_step, double *h_step) {
    unsigned mode = vr_of("motion.mode"), ctl = vr_of("controller.enabled");
    int force = 3;
    fmi2Boolean off = fmi2False;
    if (fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0) != fmi2OK) return 0;
    if (fmi.SetInteger(x->c, &mode, 1, &force) != fmi2OK) return 0;
    if (fmi.SetBoolean(x->c, &ctl, 1, &off) != fmi2OK) return 0;
    if (set_real(x, "F_ext_in", 200.0) != fmi2OK) return 0;
    if (fmi.EnterInitializationMode(x->c) != fmi2OK || fmi.ExitInitializationMode(x->c) != fmi2OK) return 0;
    double t = 0, h = 1e-3;
    for (int k = 0; k < 100000; k++) {
        fmi2Status s = fmi.DoStep(x->c, t, h, fmi2True);
        if (s == fmi2Discard) {
            *t_step = t;
            *h_step = h;
            return 1;
        }
        if (s != fmi2OK) return 0;
        t += h;
    }
    return 0;
}

/* ---------------------------------------------------------------- scenarios (Co-Simulation) */

static void cs_api(void) {
    check(R_API, !strcmp(fmi.GetVersion(), fmi2Version), "fmi2GetVersion = \"%s\"", fmi.GetVersion());
    check(R_API, !strcmp(fmi.GetTypesPlatform(), fmi2TypesPlatform), "fmi2GetTypesPlatform = \"%s\"",
          fmi.GetTypesPlatform());
}

static void cs_instantiate(void) {
    Env e = {.name = "wrong#guid"};
    env_on(&e);
    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, &e};
    fmi2Component c = fmi.Instantiate(e.name, fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}",
                                      resource_uri, &cb, fmi2False, fmi2False);
    check(R_INSTANTIATE, c == NULL, "a wrong GUID was accepted");
    check(R_INSTANTIATE, e.messages > 0, "a wrong GUID was refused without a message");
    if (c) fmi.FreeInstance(c);
    if (!has_model_exchange) {
        c = fmi.Instantiate(e.name, fmi2ModelExchange, guid, resource_uri, &cb, fmi2False, fmi2False);
        check(R_INSTANTIATE, c == NULL, "fmi2ModelExchange accepted by an FMU without <ModelExchange>");
        if (c) fmi.FreeInstance(c);
    }
    c = fmi.Instantiate(e.name, fmi2CoSimulation, guid, resource_uri, &cb, fmi2False, fmi2False);
    check(R_INSTANTIATE, c != NULL, "Co-Simulation with the description's GUID refused: %s", e.last);
    if (c) fmi.FreeInstance(c);
    env_off(&e);
}

/* Logging: a name with '#' and '%', every category on, a string value with '#'. */
static void cs_logging(void) {
    Inst *x = instantiate("strict#master%1", 0, 0, 1);
    const char *all[16];
    for (int i = 0; i < n_cats; i++) all[i] = cats[i];
    check(R_LOG_CATEGORY, fmi.SetDebugLogging(x->c, fmi2True, (size_t)n_cats, all) == fmi2OK,
          "fmi2SetDebugLogging of every declared category refused");
    const Var *label = NULL;
    for (int i = 0; i < n_vars; i++)
        if (!strcmp(vars[i].type, "String") && !strcmp(vars[i].causality, "parameter")) label = &vars[i];
    if (label) {
        fmi2String text = "a#b %d 100%";
        check(R_HASH_ESCAPED, fmi.SetString(x->c, &label->vr, 1, &text) == fmi2OK, "fmi2SetString refused");
        /* A call the state table forbids: the FMU logs why, and its messages carry the value. */
        x->env.last[0] = 0;
        check(R_STATE_TABLE, fmi.DoStep(x->c, 0, 1e-3, fmi2True) == fmi2Error,
              "fmi2DoStep in instantiated did not return fmi2Error");
        check(R_HASH_ESCAPED, x->env.last[0] != 0, "a refused call logged nothing");
        if (strstr(x->env.last, "a#b") || strstr(x->env.last, "a##b"))
            check(R_HASH_ESCAPED, strstr(x->env.last, "a##b %%d 100%%") != NULL,
                  "string value logged as \"%s\"", x->env.last);
        fmi.Reset(x->c);
    }
    init(x, 0, 0);
    double t = 0;
    run(x, &t, 1e-3, 20, NULL);
    fmi.Terminate(x->c);
    check(R_LOG_NAME, x->env.messages > 20, "only %d messages with logCalls on", x->env.messages);
    release(x);
}

static void cs_stop_time(void) {
    /* Ten steps of 1 ms summed in floating point end at 0.010000000000000002 > 0.01. */
    Inst *x = instantiate("stop", 0, 0, 0);
    check(R_STOP_TIME, init(x, 0.01, fmi2True), "initialization with stopTime 0.01 failed");
    double t = 0;
    for (int k = 0; k < 10; k++) {
        fmi2Status s = fmi.DoStep(x->c, t, 1e-3, fmi2True);
        check(R_STOP_TIME, s == fmi2OK, "step %d to %.17g (stopTime 0.01): status %d", k, t + 1e-3, s);
        t += 1e-3;
    }
    fmi2Status s = fmi.DoStep(x->c, t, 1e-3, fmi2True);
    check(R_STOP_TIME, s == fmi2Error, "a step to %.17g past stopTime 0.01 returned %d", t + 1e-3, s);
    release(x);
    x = instantiate("stop2", 0, 0, 0);
    init(x, 0.01, fmi2True);
    s = fmi.DoStep(x->c, 0, 0.0105, fmi2True);
    check(R_STOP_TIME, s == fmi2Error, "one step of 10.5 ms with stopTime 10 ms returned %d", s);
    release(x);
    x = instantiate("nostop", 0, 0, 0);
    init(x, 0.001, fmi2False);
    t = 0;
    check(R_STOP_TIME, run(x, &t, 1e-3, 5, NULL), "stopTime with stopTimeDefined = false limited the run");
    release(x);
}

static void cs_step_finished(void) {
    for (int with = 0; with < 2; with++) {
        Inst *x = instantiate(with ? "async-callback" : "no-callback", with, 0, 0);
        init(x, 0, 0);
        double t = 0;
        int pending = 0;
        for (int k = 0; k < 100; k++) {
            fmi2Status s = fmi.DoStep(x->c, t, 1e-3, fmi2True);
            pending += s == fmi2Pending;
            check(R_STEP_FINISHED, s == fmi2OK, "step %d returned %d", k, s);
            t += 1e-3;
        }
        check(R_STEP_FINISHED, !can_async, "the FMU declares canRunAsynchronuously = true; "
                                           "this master checks only synchronous FMUs");
        check(R_STEP_FINISHED, pending == 0, "fmi2Pending from a synchronous FMU");
        check(R_STEP_FINISHED, x->env.step_finished_calls == pending,
              "stepFinished called %d times for %d asynchronous steps", x->env.step_finished_calls, pending);
        release(x);
    }
}

static void cs_output_derivatives(void) {
    Inst *x = instantiate("derivatives", 0, 0, 0);
    init(x, 0, 0);
    double t = 0;
    check(R_OUTPUT_DERIVATIVES, max_deriv_order >= 1, "maxOutputDerivativeOrder = %d", max_deriv_order);
    for (int when = 0; when < 2; when++) {
        if (when) run(x, &t, 1e-3, 250, NULL);
        for (int i = 0; i < n_vars; i++) {
            const Var *v = &vars[i];
            if (strcmp(v->causality, "output") || strcmp(v->variability, "continuous") || strcmp(v->type, "Real"))
                continue;
            for (int order = 1; order <= max_deriv_order; order++) {
                double d = NAN;
                fmi2Status s = fmi.GetRealOutputDerivatives(x->c, &v->vr, 1, &order, &d);
                check(R_OUTPUT_DERIVATIVES, s == fmi2OK && isfinite(d),
                      "%s: order %d at t = %g: status %d, value %g", v->name, order, t, s, d);
            }
        }
    }
    release(x);
}

/* The CS state table (FMI 2.0.4 section 4.2.4), written from the standard: the states in
 * which each function may be called. */
enum { S_INSTANTIATED, S_INIT, S_STEP_COMPLETE, S_STEP_IN_PROGRESS, S_STEP_FAILED, S_STEP_CANCELED,
       S_TERMINATED, S_ERROR, N_STATES };
#define B(s) (1u << (s))
#define ALIVE (B(S_INSTANTIATED) | B(S_INIT) | B(S_STEP_COMPLETE) | B(S_STEP_IN_PROGRESS) | B(S_STEP_FAILED) | \
               B(S_STEP_CANCELED) | B(S_TERMINATED) | B(S_ERROR))
#define NOT_RUNNING (ALIVE & ~B(S_STEP_IN_PROGRESS))
#define GETTERS (B(S_INIT) | B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_STEP_CANCELED) | B(S_TERMINATED) | B(S_ERROR))
#define SETTERS (B(S_INSTANTIATED) | B(S_INIT) | B(S_STEP_COMPLETE))
#define STATUS_Q (B(S_STEP_COMPLETE) | B(S_STEP_IN_PROGRESS) | B(S_STEP_FAILED) | B(S_TERMINATED))

typedef enum {
    F_SET_DEBUG_LOGGING, F_SETUP_EXPERIMENT, F_ENTER_INIT, F_EXIT_INIT, F_TERMINATE, F_RESET,
    F_GET_REAL, F_GET_INTEGER, F_GET_BOOLEAN, F_GET_STRING, F_SET_REAL, F_SET_INTEGER, F_SET_BOOLEAN,
    F_SET_STRING, F_GET_FMU_STATE, F_SET_FMU_STATE, F_FREE_FMU_STATE, F_SERIALIZED_SIZE, F_SERIALIZE,
    F_DESERIALIZE, F_SET_INPUT_DERIVATIVES, F_GET_OUTPUT_DERIVATIVES, F_DO_STEP, F_CANCEL_STEP,
    F_GET_STATUS, F_GET_REAL_STATUS, F_GET_INTEGER_STATUS, F_GET_BOOLEAN_STATUS, F_GET_STRING_STATUS,
    N_FUNCS
} Func;

static const char *func_name[N_FUNCS] = {
    "fmi2SetDebugLogging", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
    "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus",
    "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus"};

static const unsigned allowed[N_FUNCS] = {
    [F_SET_DEBUG_LOGGING] = ALIVE,
    [F_SETUP_EXPERIMENT] = B(S_INSTANTIATED),
    [F_ENTER_INIT] = B(S_INSTANTIATED),
    [F_EXIT_INIT] = B(S_INIT),
    [F_TERMINATE] = B(S_STEP_COMPLETE) | B(S_STEP_FAILED),
    [F_RESET] = NOT_RUNNING,
    [F_GET_REAL] = GETTERS, [F_GET_INTEGER] = GETTERS, [F_GET_BOOLEAN] = GETTERS, [F_GET_STRING] = GETTERS,
    [F_SET_REAL] = SETTERS, [F_SET_INTEGER] = SETTERS, [F_SET_BOOLEAN] = SETTERS, [F_SET_STRING] = SETTERS,
    [F_GET_FMU_STATE] = NOT_RUNNING, [F_SET_FMU_STATE] = NOT_RUNNING, [F_FREE_FMU_STATE] = NOT_RUNNING,
    [F_SERIALIZED_SIZE] = NOT_RUNNING, [F_SERIALIZE] = NOT_RUNNING, [F_DESERIALIZE] = NOT_RUNNING,
    [F_SET_INPUT_DERIVATIVES] = SETTERS,
    [F_GET_OUTPUT_DERIVATIVES] = B(S_STEP_COMPLETE) | B(S_STEP_FAILED) | B(S_STEP_CANCELED) | B(S_TERMINATED) | B(S_ERROR),
    [F_DO_STEP] = B(S_STEP_COMPLETE),
    [F_CANCEL_STEP] = B(S_STEP_IN_PROGRESS),
    [F_GET_STATUS] = STATUS_Q, [F_GET_REAL_STATUS] = STATUS_Q, [F_GET_INTEGER_STATUS] = STATUS_Q,
    [F_GET_BOOLEAN_STATUS] = STATUS_Q, [F_GET_STRING_STATUS] = STATUS_Q,
};

static const char *state_name[N_STATES] = {"instantiated", "initializationMode", "stepComplete",
                                           "stepInProgress", "stepFailed", "stepCanceled", "terminated", "error"};

/* A fresh instance driven into state s (one of the reachable ones); t is its time. */
static Inst *in_state(int s, double *t) {
    Inst *x = instantiate("table", 0, 0, 0);
    *t = 0;
    if (s == S_INSTANTIATED) return x;
    if (s == S_STEP_FAILED) {
        double h;
        if (!drive_to_discard(x, t, &h)) check(R_DISCARD, 0, "no fmi2Discard in force mode with 200 N");
        return x;
    }
    fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0);
    fmi.EnterInitializationMode(x->c);
    if (s == S_INIT) return x;
    fmi.ExitInitializationMode(x->c);
    run(x, t, 1e-3, 3, NULL);
    if (s == S_TERMINATED) fmi.Terminate(x->c);
    return x;
}

/* Calls f with valid arguments in its instance; returns the status. Statuses that are not
 * what the call is for (fmi2Discard for a status kind the FMU does not provide) count as a
 * success where the standard says so. */
static fmi2Status call(Inst *x, Func f, double t, int *discard_ok) {
    unsigned vr_real = vr_of("F_ext_in"), vr_int = vr_of("sensor.seed"), vr_bool = vr_of("sensor.noise"),
             vr_str = 0, vr_out = vr_of("F_int"), vr_in = vr_of("delta_in");
    for (int i = 0; i < n_vars; i++)
        if (!strcmp(vars[i].type, "String")) vr_str = vars[i].vr;
    double r = 0;
    int n = 0, order = 1;
    fmi2Boolean b = 0;
    fmi2String str = NULL;
    fmi2FMUstate st = NULL;
    size_t size = 0;
    fmi2Status s = fmi2OK, s2;
    *discard_ok = 0;
    switch (f) {
    case F_SET_DEBUG_LOGGING: return fmi.SetDebugLogging(x->c, fmi2False, 0, NULL);
    case F_SETUP_EXPERIMENT: return fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0);
    case F_ENTER_INIT: return fmi.EnterInitializationMode(x->c);
    case F_EXIT_INIT: return fmi.ExitInitializationMode(x->c);
    case F_TERMINATE: return fmi.Terminate(x->c);
    case F_RESET: return fmi.Reset(x->c);
    case F_GET_REAL: return fmi.GetReal(x->c, &vr_out, 1, &r);
    case F_GET_INTEGER: return fmi.GetInteger(x->c, &vr_int, 1, &n);
    case F_GET_BOOLEAN: return fmi.GetBoolean(x->c, &vr_bool, 1, &b);
    case F_GET_STRING: return fmi.GetString(x->c, &vr_str, 1, &str);
    /* Settable in every state the table allows: an input; for the other types, no element. */
    case F_SET_REAL: r = 0.1; return fmi.SetReal(x->c, &vr_real, 1, &r);
    case F_SET_INTEGER: return fmi.SetInteger(x->c, &vr_int, 0, &n);
    case F_SET_BOOLEAN: return fmi.SetBoolean(x->c, &vr_bool, 0, &b);
    case F_SET_STRING: return fmi.SetString(x->c, &vr_str, 0, &str);
    case F_GET_FMU_STATE:
        s = fmi.GetFMUstate(x->c, &st);
        if (s == fmi2OK) fmi.FreeFMUstate(x->c, &st);
        return s;
    case F_SET_FMU_STATE:
    case F_FREE_FMU_STATE:
    case F_SERIALIZED_SIZE:
    case F_SERIALIZE:
    case F_DESERIALIZE:
        /* The state comes from an instance where getting it is allowed. */
        {
            double t2;
            Inst *y = in_state(S_STEP_COMPLETE, &t2);
            fmi.GetFMUstate(y->c, &st);
            fmi.SerializedFMUstateSize(y->c, st, &size);
            char *buf = malloc(size ? size : 1);
            fmi.SerializeFMUstate(y->c, st, buf, size);
            fmi.FreeFMUstate(y->c, &st);
            release(y);
            s2 = fmi.DeSerializeFMUstate(x->c, buf, size, &st);
            if (f == F_DESERIALIZE) s = s2;
            else if (s2 == fmi2OK) {
                if (f == F_SET_FMU_STATE) s = fmi.SetFMUstate(x->c, st);
                if (f == F_SERIALIZED_SIZE) s = fmi.SerializedFMUstateSize(x->c, st, &size);
                if (f == F_SERIALIZE) s = fmi.SerializeFMUstate(x->c, st, buf, size);
                if (f == F_FREE_FMU_STATE) s = fmi.FreeFMUstate(x->c, &st);
            } else
                s = s2;
            if (st) fmi.FreeFMUstate(x->c, &st);
            free(buf);
            return s;
        }
    case F_SET_INPUT_DERIVATIVES: r = 0.01; return fmi.SetRealInputDerivatives(x->c, &vr_in, 1, &order, &r);
    case F_GET_OUTPUT_DERIVATIVES: return fmi.GetRealOutputDerivatives(x->c, &vr_out, 1, &order, &r);
    case F_DO_STEP: return fmi.DoStep(x->c, t, 1e-3, fmi2True);
    case F_CANCEL_STEP: return fmi.CancelStep(x->c);
    /* A status kind the FMU cannot give returns fmi2Discard (4.2.3). */
    case F_GET_STATUS: *discard_ok = 1; return fmi.GetStatus(x->c, fmi2DoStepStatus, &s);
    case F_GET_REAL_STATUS: *discard_ok = 1; return fmi.GetRealStatus(x->c, fmi2LastSuccessfulTime, &r);
    case F_GET_INTEGER_STATUS: *discard_ok = 1; return fmi.GetIntegerStatus(x->c, fmi2DoStepStatus, &n);
    case F_GET_BOOLEAN_STATUS: *discard_ok = 1; return fmi.GetBooleanStatus(x->c, fmi2Terminated, &b);
    case F_GET_STRING_STATUS: *discard_ok = 1; return fmi.GetStringStatus(x->c, fmi2PendingStatus, &str);
    default: return fmi2Fatal;
    }
}

static void cs_state_table(void) {
    const int reachable[] = {S_INSTANTIATED, S_INIT, S_STEP_COMPLETE, S_STEP_FAILED, S_TERMINATED};
    for (size_t k = 0; k < sizeof reachable / sizeof *reachable; k++) {
        int s = reachable[k];
        for (int f = 0; f < N_FUNCS; f++) {
            double t;
            Inst *x = in_state(s, &t);
            int discard_ok;
            fmi2Status st = call(x, (Func)f, t, &discard_ok);
            int ok_status = st == fmi2OK || st == fmi2Warning || (discard_ok && st == fmi2Discard);
            if (allowed[f] & B(s))
                check(R_STATE_TABLE, ok_status, "%s in %s: status %d where the table allows the call",
                      func_name[f], state_name[s], st);
            else
                check(R_STATE_TABLE, st == fmi2Error, "%s in %s: status %d where the table forbids the call",
                      func_name[f], state_name[s], st);
            release(x);
        }
    }
}

static void cs_transitions(void) {
    Inst *x = instantiate("transitions", 0, 0, 0);
    double t = 0;
    fmi2FMUstate saved = NULL;
    check(R_TRANSITIONS, fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0) == fmi2OK, "setup");
    check(R_TRANSITIONS, fmi.EnterInitializationMode(x->c) == fmi2OK, "instantiated -> initializationMode");
    check(R_TRANSITIONS, fmi.ExitInitializationMode(x->c) == fmi2OK, "initializationMode -> stepComplete");
    check(R_TRANSITIONS, run(x, &t, 1e-3, 5, NULL), "stepComplete -> stepComplete (doStep)");
    check(R_TRANSITIONS, fmi.GetFMUstate(x->c, &saved) == fmi2OK, "getFMUstate in stepComplete");
    double t_saved = t;
    check(R_TRANSITIONS, fmi.Terminate(x->c) == fmi2OK, "stepComplete -> terminated");
    check(R_TRANSITIONS, fmi.DoStep(x->c, t, 1e-3, fmi2True) == fmi2Error, "doStep in terminated");
    check(R_TRANSITIONS, fmi.SetFMUstate(x->c, saved) == fmi2OK, "setFMUstate in terminated");
    t = t_saved;
    check(R_TRANSITIONS, fmi.DoStep(x->c, t, 1e-3, fmi2True) == fmi2OK, "terminated -> stepComplete by setFMUstate");
    check(R_TRANSITIONS, fmi.Reset(x->c) == fmi2OK, "stepComplete -> instantiated (reset)");
    check(R_TRANSITIONS, fmi.ExitInitializationMode(x->c) == fmi2Error, "exitInitializationMode after reset");
    check(R_TRANSITIONS, fmi.Reset(x->c) == fmi2OK, "reset after an error");
    check(R_TRANSITIONS, fmi.EnterInitializationMode(x->c) == fmi2OK, "enter after reset");
    check(R_TRANSITIONS, fmi.Reset(x->c) == fmi2OK, "initializationMode -> instantiated (reset)");
    check(R_TRANSITIONS, init(x, 0, 0), "a second run after reset");
    check(R_TRANSITIONS, fmi.FreeFMUstate(x->c, &saved) == fmi2OK && saved == NULL, "freeFMUstate");
    release(x);
}

static void cs_discard(void) {
    Inst *x = instantiate("discard", 0, 0, 0);
    double t = 0, h = 0, last = NAN;
    fmi2Boolean term = fmi2False;
    check(R_DISCARD, drive_to_discard(x, &t, &h), "no fmi2Discard in force mode with F_ext_in = 200 N");
    check(R_DISCARD, fmi.GetRealStatus(x->c, fmi2LastSuccessfulTime, &last) == fmi2OK, "fmi2LastSuccessfulTime");
    check(R_DISCARD, last >= t && last <= t + h, "fmi2LastSuccessfulTime %g outside [%g, %g]", last, t, t + h);
    check(R_DISCARD, fmi.GetBooleanStatus(x->c, fmi2Terminated, &term) == fmi2OK, "fmi2Terminated");
    check(R_DISCARD, fmi.DoStep(x->c, last, h, fmi2True) == fmi2Error, "fmi2DoStep in stepFailed");
    double v = get_real(x, "delta");
    check(R_DISCARD, isfinite(v), "delta at the last successful time = %g", v);
    check(R_DISCARD, fmi.Terminate(x->c) == fmi2OK, "stepFailed -> terminated");
    check(R_DISCARD, fmi.Reset(x->c) == fmi2OK, "terminated -> instantiated");
    release(x);
}

#define N_STEPS 200

static void cs_capabilities(void) {
    /* Variable step sizes. */
    if (can_variable_step) {
        Inst *x = instantiate("variable-step", 0, 0, 0);
        init(x, 0, 0);
        double t = 0, hs[] = {1e-3, 2.5e-4, 3e-3, 1.7e-3, 1e-5, 0.02};
        for (int k = 0; k < 6; k++) {
            fmi2Status s = fmi.DoStep(x->c, t, hs[k], fmi2True);
            check(R_CAP_VARIABLE_STEP, s == fmi2OK, "step of %g s returned %d", hs[k], s);
            t += hs[k];
        }
        release(x);
    }
    /* Input derivatives of every continuous Real input. */
    if (can_interpolate) {
        Inst *x = instantiate("interpolate", 0, 0, 0);
        init(x, 0, 0);
        for (int i = 0; i < n_vars; i++) {
            const Var *v = &vars[i];
            if (strcmp(v->causality, "input") || strcmp(v->type, "Real") || strcmp(v->variability, "continuous"))
                continue;
            int order = 1;
            double d = 0.0;
            fmi2Status s = fmi.SetRealInputDerivatives(x->c, &v->vr, 1, &order, &d);
            check(R_CAP_INTERPOLATE, s == fmi2OK || s == fmi2Warning, "%s: order 1 returned %d", v->name, s);
        }
        release(x);
    }
    /* One instance alone, then two stepped in turn. */
    static uint64_t alone[N_STEPS * N_TRACE], a[N_STEPS * N_TRACE], b[N_STEPS * N_TRACE];
    Inst *x = instantiate("alone", 0, 0, 0);
    init(x, 0, 0);
    double t = 0;
    run(x, &t, 1e-3, N_STEPS, alone);
    release(x);
    if (!once_per_process) {
        Inst *p = instantiate("first", 0, 0, 0), *q = instantiate("second", 0, 0, 0);
        init(p, 0, 0);
        init(q, 0, 0);
        double tp = 0, tq = 0;
        for (int k = 0; k < N_STEPS; k++) {
            run(p, &tp, 1e-3, 1, a + (size_t)k * N_TRACE);
            run(q, &tq, 1e-3, 1, b + (size_t)k * N_TRACE);
        }
        check(R_CAP_INSTANCES, !memcmp(a, alone, sizeof a) && !memcmp(b, alone, sizeof b),
              "two instances differ from one alone");
        release(p);
        release(q);
    }
    /* Save at step 50, run on, restore, run the rest again. */
    if (can_fmu_state) {
        Inst *y = instantiate("state", 0, 0, 0);
        init(y, 0, 0);
        double ty = 0;
        run(y, &ty, 1e-3, 50, a);
        fmi2FMUstate st = NULL;
        check(R_CAP_FMU_STATE, fmi.GetFMUstate(y->c, &st) == fmi2OK, "fmi2GetFMUstate");
        double t50 = ty;
        run(y, &ty, 1e-3, 30, b);
        check(R_CAP_FMU_STATE, fmi.SetFMUstate(y->c, st) == fmi2OK, "fmi2SetFMUstate");
        ty = t50;
        run(y, &ty, 1e-3, N_STEPS - 50, a + 50 * N_TRACE);
        check(R_CAP_FMU_STATE, !memcmp(a, alone, sizeof a), "the restored run differs");
        if (can_serialize) {
            size_t n = 0;
            check(R_CAP_SERIALIZE, fmi.SerializedFMUstateSize(y->c, st, &n) == fmi2OK && n > 0, "size");
            char *buf = malloc(n);
            check(R_CAP_SERIALIZE, fmi.SerializeFMUstate(y->c, st, buf, n) == fmi2OK, "serialize");
            Inst *z = instantiate("deserialized", 0, 0, 0);
            fmi2FMUstate st2 = NULL;
            check(R_CAP_SERIALIZE, fmi.DeSerializeFMUstate(z->c, buf, n, &st2) == fmi2OK, "deserialize");
            check(R_CAP_SERIALIZE, fmi.SetFMUstate(z->c, st2) == fmi2OK, "set the deserialized state");
            double tz = t50;
            memcpy(b, alone, 50 * N_TRACE * sizeof *b);
            run(z, &tz, 1e-3, N_STEPS - 50, b + 50 * N_TRACE);
            check(R_CAP_SERIALIZE, !memcmp(b, alone, sizeof b), "the deserialized run differs");
            fmi.FreeFMUstate(z->c, &st2);
            release(z);
            free(buf);
        }
        fmi.FreeFMUstate(y->c, &st);
        release(y);
    }
    check(R_CAP_DIRECTIONAL, !provides_directional || fmi.GetDirectionalDerivative != NULL,
          "providesDirectionalDerivative without the function");
}

static void cs_memory(void) {
    long a0 = alloc_calls;
    Inst *x = instantiate("memory", 0, 0, 0);
    init(x, 0, 0);
    double t = 0;
    run(x, &t, 1e-3, 50, NULL);
    fmi2FMUstate st = NULL;
    fmi.GetFMUstate(x->c, &st);
    fmi.FreeFMUstate(x->c, &st);
    fmi.Terminate(x->c);
    release(x);
    long used = alloc_calls - a0;
    if (no_memory_functions)
        check(R_MEMORY, used == 0, "%ld allocateMemory calls with canNotUseMemoryManagementFunctions = true", used);
    check(R_MEMORY, live_blocks == 0, "%ld blocks not freed after fmi2FreeInstance", live_blocks);
    check(R_MEMORY, bad_frees == 0, "%ld freeMemory calls on blocks never allocated", bad_frees);
    if (no_memory_functions) {
        Inst *y = instantiate("null-memory", 0, 1, 0);
        check(R_MEMORY, init(y, 0, 0), "a run with NULL memory callbacks");
        release(y);
    }
}

/* ---------------------------------------------------------------- main */

int main(int argc, char **argv) {
    program_name = "strict_master";
    if (argc != 2) {
        fprintf(stderr, "usage: strict_master <unzipped FMU directory>\n");
        return 2;
    }
    const char *dir = argv[1];
    /* The rules R01..R21, registered in the order of their enum (check() takes the enum). */
    static char ids[N_RULES][16];
    for (int r = 0; r < N_RULES; r++) {
        snprintf(ids[r], sizeof ids[r], "R%02d", r + 1);
        rule(ids[r], rule_text[r]);
    }
    log_rules = (LogRules){R_LOG_ENV, R_LOG_NAME, R_LOG_CATEGORY, R_LOG_PERCENT, R_LOG_HASH};
    char path[4096], identifier[128] = "";
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    if (!parse_description(path)) {
        fprintf(stderr, "strict_master: cannot read %s\n", path);
        return 2;
    }
    char *xml = read_file(path);
    const char *cs = strstr(xml, "<CoSimulation");
    attr(cs, "modelIdentifier", identifier, sizeof identifier);
    free(xml);
    snprintf(resource_uri, sizeof resource_uri, "file://%s/resources", dir);
    snprintf(path, sizeof path, FMU_BINARY, dir, FMI2_PLATFORM, identifier);
    load_fmi2(path, &fmi, has_model_exchange, 1);

    cs_api();
    cs_instantiate();
    cs_logging();
    cs_stop_time();
    cs_step_finished();
    cs_output_derivatives();
    cs_state_table();
    cs_transitions();
    cs_discard();
    cs_capabilities();
    cs_memory();
    check(R_LOG_ENV, foreign == 0, "%d callbacks with an unknown componentEnvironment",
          foreign);

    char title[256];
    snprintf(title, sizeof title, "strict FMI 2.0 Co-Simulation master: %s (%d variables)", identifier, n_vars);
    int status = report(title);
    return status;
}
