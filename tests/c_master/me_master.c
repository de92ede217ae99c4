/*
 * A strict FMI 2.0 Model Exchange master, written against the official headers. It loads an
 * unzipped FMU's binary, reads what the FMU claims from its modelDescription.xml (GUID, the
 * <ModelExchange> flags, the number of states from <Derivatives>, numberOfEventIndicators,
 * the variables), and checks rules of the standard (FMI 2.0.4 chapter 3, and 2.1 where the
 * functions are common). Rules ME01-ME14 are listed in docs/c-master.md.
 *
 *   me_master <unzipped FMU directory>
 *
 * The scenarios name variables of DEActuator.fmu where a physical situation is needed (force
 * mode pushed out of the stroke); every capability and count comes from the description.
 */
#include "master2.h"

static Fmi2 fmi;
static char guid[128], resource_uri[4200];
static char *description;
static int nx, nz, can_fmu_state, can_serialize, provides_directional, no_memory_functions;
static int der_index[MAX_UNKNOWNS], der_deps[MAX_UNKNOWNS][MAX_DEPS];

static int R_INSTANTIATE, R_LOG, R_TABLE, R_ITERATION, R_COMPLETED, R_TIME_EVENTS, R_MISSED, R_ARGS,
    R_STATE_EVENT, R_FMU_STATE, R_SERIALIZE, R_DIRECTIONAL, R_MEMORY, R_FMUCHECK;

/* ---------------------------------------------------------------- instances */

static Inst *instantiate(const char *name, int null_memory) {
    return inst_new(fmi.Instantiate, name, fmi2ModelExchange, guid, resource_uri, null_memory, 0);
}

static void release(Inst *x) { inst_free(fmi.FreeInstance, x); }

static fmi2Status set_real(Inst *x, const char *n, double v) {
    unsigned r = vr_of(n);
    return fmi.SetReal(x->c, &r, 1, &v);
}

static double get_real(Inst *x, const char *n) {
    unsigned r = vr_of(n);
    double v = NAN;
    fmi.GetReal(x->c, &r, 1, &v);
    return v;
}

/* Event iteration (3.2.2): fmi2NewDiscreteStates until no new discrete states are needed;
 * returns the last event info. At most 20 iterations. */
static fmi2Status iterate(Inst *x, fmi2EventInfo *info) {
    fmi2Status s = fmi2OK;
    for (int k = 0; k < 20; k++) {
        memset(info, 0, sizeof *info);
        info->newDiscreteStatesNeeded = fmi2True;
        s = fmi.NewDiscreteStates(x->c, info);
        if (s > fmi2Warning || !info->newDiscreteStatesNeeded || info->terminateSimulation) return s;
    }
    check(R_ITERATION, 0, "newDiscreteStatesNeeded still true after 20 iterations");
    return s;
}

/* Setup, initialization, the first event iteration; in event mode when `stay_in_event`. */
static int start(Inst *x, int stay_in_event, fmi2EventInfo *info) {
    fmi2EventInfo local;
    if (!info) info = &local;
    if (fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0) != fmi2OK) return 0;
    if (fmi.EnterInitializationMode(x->c) != fmi2OK || fmi.ExitInitializationMode(x->c) != fmi2OK) return 0;
    x->t = 0;
    if (stay_in_event) return 1;
    if (iterate(x, info) > fmi2Warning) return 0;
    return fmi.EnterContinuousTimeMode(x->c) == fmi2OK;
}

/* Explicit Euler from x->t by at most h, never past `next` (a time event); returns the status
 * of the worst call. */
static fmi2Status euler(Inst *x, double h, double next) {
    double *s = calloc((size_t)nx, sizeof *s), *d = calloc((size_t)nx, sizeof *d);
    fmi2Status w = fmi.GetContinuousStates(x->c, s, (size_t)nx);
    fmi2Status v = fmi.GetDerivatives(x->c, d, (size_t)nx);
    w = v > w ? v : w;
    double t1 = x->t + h < next ? x->t + h : next;
    for (int i = 0; i < nx; i++) s[i] += (t1 - x->t) * d[i];
    v = fmi.SetTime(x->c, t1);
    w = v > w ? v : w;
    v = fmi.SetContinuousStates(x->c, s, (size_t)nx);
    w = v > w ? v : w;
    x->t = t1;
    free(s);
    free(d);
    return w;
}

/* ---------------------------------------------------------------- ME01, ME02 */

static void me_instantiate(void) {
    check(R_INSTANTIATE, !strcmp(fmi.GetVersion(), fmi2Version), "fmi2GetVersion = \"%s\"", fmi.GetVersion());
    Env e = {.name = "wrong-guid"};
    live[MAX_ENVS - 1] = &e;
    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, &e};
    fmi2Component c = fmi.Instantiate(e.name, fmi2ModelExchange, "{00000000-0000-0000-0000-000000000000}",
                                      resource_uri, &cb, fmi2False, fmi2False);
    check(R_INSTANTIATE, c == NULL && e.messages > 0, "a wrong GUID: instance %p, %d messages", (void *)c, e.messages);
    if (c) fmi.FreeInstance(c);
    c = fmi.Instantiate(e.name, fmi2ModelExchange, guid, resource_uri, &cb, fmi2False, fmi2True);
    check(R_INSTANTIATE, c != NULL, "fmi2ModelExchange with the description's GUID refused: %s", e.last);
    if (c) {
        const char *all[16];
        for (int i = 0; i < n_cats; i++) all[i] = cats[i];
        check(R_LOG, fmi.SetDebugLogging(c, fmi2True, (size_t)n_cats, all) == fmi2OK, "SetDebugLogging refused");
        fmi.SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0);
        fmi.EnterInitializationMode(c);
        fmi.ExitInitializationMode(c);
        fmi2EventInfo info;
        fmi.NewDiscreteStates(c, &info);
        fmi.EnterContinuousTimeMode(c);
        fmi.SetTime(c, 5e-4);
        fmi.Terminate(c);
        check(R_LOG, e.messages > 5, "only %d messages with logCalls on", e.messages);
        fmi.FreeInstance(c);
    }
    live[MAX_ENVS - 1] = NULL;
}

/* ---------------------------------------------------------------- ME03: the state table */

enum { S_INST, S_INIT, S_EVENT, S_CT, S_TERM, N_STATES };
#define B(s) (1u << (s))
#define ALL (B(S_INST) | B(S_INIT) | B(S_EVENT) | B(S_CT) | B(S_TERM))
#define GET (B(S_INIT) | B(S_EVENT) | B(S_CT) | B(S_TERM))
#define RUN (B(S_EVENT) | B(S_CT))
static const char *state_name[N_STATES] = {"instantiated", "initializationMode", "eventMode",
                                           "continuousTimeMode", "terminated"};

typedef enum {
    F_SETUP, F_ENTER_INIT, F_EXIT_INIT, F_TERMINATE, F_RESET, F_GET_REAL, F_SET_INPUT, F_GET_STATE, F_SET_TIME,
    F_SET_STATES, F_GET_DERIVATIVES, F_GET_INDICATORS, F_GET_STATES, F_GET_NOMINALS, F_ENTER_EVENT, F_NEW_DISCRETE,
    F_ENTER_CT, F_COMPLETED, F_DIRECTIONAL, F_DO_STEP, N_FUNCS
} Func;

static const char *func_name[N_FUNCS] = {
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
    "fmi2Reset", "fmi2GetReal", "fmi2SetReal (a continuous input)", "fmi2GetFMUstate", "fmi2SetTime",
    "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates", "fmi2EnterEventMode", "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep", "fmi2GetDirectionalDerivative", "fmi2DoStep"};

/* FMI 2.0.4 section 3.2.3, the table of the Model Exchange calling sequence. */
static const unsigned allowed[N_FUNCS] = {
    [F_SETUP] = B(S_INST), [F_ENTER_INIT] = B(S_INST), [F_EXIT_INIT] = B(S_INIT),
    [F_TERMINATE] = B(S_EVENT) | B(S_CT), [F_RESET] = ALL, [F_GET_REAL] = GET,
    [F_SET_INPUT] = B(S_INST) | B(S_INIT) | B(S_EVENT) | B(S_CT), [F_GET_STATE] = ALL,
    /* The derivatives not in initializationMode, the nominals in instantiated but not in
     * initializationMode, fmi2EnterEventMode in eventMode too: so the table marks them. */
    [F_SET_TIME] = RUN, [F_SET_STATES] = B(S_CT), [F_GET_DERIVATIVES] = RUN | B(S_TERM),
    [F_GET_INDICATORS] = GET, [F_GET_STATES] = GET, [F_GET_NOMINALS] = B(S_INST) | RUN | B(S_TERM),
    [F_ENTER_EVENT] = RUN,
    [F_NEW_DISCRETE] = B(S_EVENT), [F_ENTER_CT] = B(S_EVENT), [F_COMPLETED] = B(S_CT), [F_DIRECTIONAL] = GET,
    [F_DO_STEP] = 0, /* a Co-Simulation function: never on a Model Exchange instance */
};

static Inst *in_state(int s) {
    Inst *x = instantiate("table", 0);
    if (s == S_INST) return x;
    fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0);
    fmi.EnterInitializationMode(x->c);
    if (s == S_INIT) return x;
    fmi.ExitInitializationMode(x->c);
    if (s == S_EVENT) return x;
    fmi2EventInfo info;
    iterate(x, &info);
    fmi.EnterContinuousTimeMode(x->c);
    if (s == S_TERM) fmi.Terminate(x->c);
    return x;
}

static fmi2Status call(Inst *x, Func f) {
    double buf[64] = {0}, r = 0.0;
    unsigned vr_in = vr_of("F_ext_in"), vr_out = vr_of("F_int");
    fmi2Boolean a = 0, b = 0;
    fmi2FMUstate st = NULL;
    fmi2EventInfo info;
    fmi2Status s;
    switch (f) {
    case F_SETUP: return fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0);
    case F_ENTER_INIT: return fmi.EnterInitializationMode(x->c);
    case F_EXIT_INIT: return fmi.ExitInitializationMode(x->c);
    case F_TERMINATE: return fmi.Terminate(x->c);
    case F_RESET: return fmi.Reset(x->c);
    case F_GET_REAL: return fmi.GetReal(x->c, &vr_out, 1, &r);
    case F_SET_INPUT: r = 0.1; return fmi.SetReal(x->c, &vr_in, 1, &r);
    case F_GET_STATE:
        s = fmi.GetFMUstate(x->c, &st);
        if (st) fmi.FreeFMUstate(x->c, &st);
        return s;
    case F_SET_TIME: return fmi.SetTime(x->c, 0.0);
    case F_SET_STATES:
        /* The states the FMU starts from (its nominal point): valid in any state. */
        {
            Inst *y = in_state(S_EVENT);
            fmi.GetContinuousStates(y->c, buf, (size_t)nx);
            release(y);
        }
        return fmi.SetContinuousStates(x->c, buf, (size_t)nx);
    case F_GET_DERIVATIVES: return fmi.GetDerivatives(x->c, buf, (size_t)nx);
    case F_GET_INDICATORS: return fmi.GetEventIndicators(x->c, buf, (size_t)nz);
    case F_GET_STATES: return fmi.GetContinuousStates(x->c, buf, (size_t)nx);
    case F_GET_NOMINALS: return fmi.GetNominalsOfContinuousStates(x->c, buf, (size_t)nx);
    case F_ENTER_EVENT: return fmi.EnterEventMode(x->c);
    case F_NEW_DISCRETE: return fmi.NewDiscreteStates(x->c, &info);
    case F_ENTER_CT: return fmi.EnterContinuousTimeMode(x->c);
    case F_COMPLETED: return fmi.CompletedIntegratorStep(x->c, fmi2True, &a, &b);
    case F_DIRECTIONAL: {
        unsigned u = vr_of("F_int"), k = vr_in;
        double dv = 1.0;
        return fmi.GetDirectionalDerivative(x->c, &u, 1, &k, 1, &dv, &r);
    }
    case F_DO_STEP: return fmi.DoStep(x->c, 0.0, 1e-3, fmi2True);
    default: return fmi2Fatal;
    }
}

static void me_state_table(void) {
    for (int s = 0; s < N_STATES; s++)
        for (int f = 0; f < N_FUNCS; f++) {
            if (f == F_DIRECTIONAL && !provides_directional) continue;
            if (f == F_DO_STEP && !fmi.DoStep) continue; /* a Model-Exchange-only FMU need not have it */
            Inst *x = in_state(s);
            fmi2Status st = call(x, (Func)f);
            if (allowed[f] & B(s))
                check(R_TABLE, st == fmi2OK || st == fmi2Warning, "%s in %s: status %d where the table allows it",
                      func_name[f], state_name[s], st);
            else
                check(R_TABLE, st == fmi2Error, "%s in %s: status %d where the table forbids it", func_name[f],
                      state_name[s], st);
            release(x);
        }
    /* The transitions: event -> continuous time -> event -> ... -> terminated -> reset. */
    Inst *x = instantiate("transitions", 0);
    check(R_TABLE, start(x, 0, NULL), "instantiated -> initializationMode -> eventMode -> continuousTimeMode");
    check(R_TABLE, fmi.EnterEventMode(x->c) == fmi2OK, "continuousTimeMode -> eventMode");
    fmi2EventInfo info;
    check(R_TABLE, iterate(x, &info) == fmi2OK, "event iteration");
    check(R_TABLE, fmi.EnterContinuousTimeMode(x->c) == fmi2OK, "eventMode -> continuousTimeMode");
    check(R_TABLE, fmi.Terminate(x->c) == fmi2OK, "continuousTimeMode -> terminated");
    check(R_TABLE, fmi.Reset(x->c) == fmi2OK, "terminated -> instantiated (reset)");
    check(R_TABLE, start(x, 0, NULL), "a second run after reset");
    release(x);
}

/* ---------------------------------------------------------------- ME04, ME05 */

static void me_iteration(void) {
    Inst *x = instantiate("iteration", 0);
    fmi2EventInfo info;
    start(x, 1, NULL);
    fmi2Status s = iterate(x, &info);
    check(R_ITERATION, s == fmi2OK, "the first event iteration: status %d", s);
    check(R_ITERATION, !info.newDiscreteStatesNeeded && !info.terminateSimulation,
          "after the iteration: newDiscreteStatesNeeded %d, terminateSimulation %d", info.newDiscreteStatesNeeded,
          info.terminateSimulation);
    check(R_ITERATION, info.nextEventTimeDefined && info.nextEventTime > 0,
          "a sampled FMU defines its next time event after t = 0: defined %d, %g", info.nextEventTimeDefined,
          info.nextEventTime);
    check(R_ITERATION, fmi.NewDiscreteStates(x->c, NULL) == fmi2Error, "fmi2NewDiscreteStates(NULL) not refused");
    /* Another iteration at the same instant: the super-dense time advances, nothing is due. */
    fmi2EventInfo again;
    s = iterate(x, &again);
    check(R_ITERATION, s == fmi2OK && !again.valuesOfContinuousStatesChanged && again.nextEventTime == info.nextEventTime,
          "a second iteration at t = 0: status %d, states changed %d, next %g (was %g)", s,
          again.valuesOfContinuousStatesChanged, again.nextEventTime, info.nextEventTime);
    fmi.EnterContinuousTimeMode(x->c);
    fmi2Boolean enter = 7, term = 7;
    s = fmi.CompletedIntegratorStep(x->c, fmi2True, &enter, &term);
    check(R_COMPLETED, s == fmi2OK && enter == fmi2False && term == fmi2False,
          "before the next time event: status %d, enterEventMode %d, terminateSimulation %d", s, enter, term);
    euler(x, 1e-4, info.nextEventTime);
    s = fmi.CompletedIntegratorStep(x->c, fmi2False, &enter, &term);
    check(R_COMPLETED, s == fmi2OK && enter == fmi2False && term == fmi2False,
          "after a step inside the stroke: status %d, enterEventMode %d, terminateSimulation %d", s, enter, term);
    check(R_COMPLETED, fmi.CompletedIntegratorStep(x->c, fmi2True, NULL, &term) == fmi2Error,
          "enterEventMode NULL not refused");
    check(R_COMPLETED, fmi.CompletedIntegratorStep(x->c, fmi2True, &enter, NULL) == fmi2Error,
          "terminateSimulation NULL not refused");
    release(x);
}

/* ---------------------------------------------------------------- ME06, ME07: time events */

static void me_time_events(void) {
    /* Discrete outputs change only at events (3.1: "discrete-time variables change their value
     * only at an event instant"); the master integrates to each nextEventTime exactly. */
    int outs[MAX_VARS], n_out = 0;
    for (int i = 0; i < n_vars; i++)
        if (!strcmp(vars[i].causality, "output") && !strcmp(vars[i].type, "Real") &&
            !strcmp(vars[i].variability, "discrete"))
            outs[n_out++] = i;
    check(R_TIME_EVENTS, n_out > 0, "no discrete Real output to watch");
    Inst *x = instantiate("time-events", 0);
    fmi2EventInfo info;
    check(R_TIME_EVENTS, start(x, 0, &info), "start");
    double held[MAX_VARS], now[MAX_VARS];
    int events = 0, changed = 0;
    for (int k = 0; k < n_out; k++) held[k] = get_real(x, vars[outs[k]].name);
    while (x->t < 0.02 && info.nextEventTimeDefined && !info.terminateSimulation) {
        double next = info.nextEventTime;
        check(R_TIME_EVENTS, next > x->t, "nextEventTime %.17g not after t = %.17g", next, x->t);
        while (x->t < next) {
            fmi2Status s = euler(x, 2.5e-4, next);
            check(R_TIME_EVENTS, s == fmi2OK, "a step to t = %.17g before the event at %.17g: status %d", x->t, next, s);
            for (int k = 0; k < n_out; k++) now[k] = get_real(x, vars[outs[k]].name);
            check(R_TIME_EVENTS, same_bits(now, held, (size_t)n_out),
                  "a discrete output changed at t = %.17g between events", x->t);
        }
        check(R_TIME_EVENTS, fmi.EnterEventMode(x->c) == fmi2OK, "enter event mode at %.17g", next);
        check(R_TIME_EVENTS, iterate(x, &info) == fmi2OK, "the event at %.17g: %s", next, x->env.last);
        fmi.EnterContinuousTimeMode(x->c);
        for (int k = 0; k < n_out; k++) now[k] = get_real(x, vars[outs[k]].name);
        changed += !same_bits(now, held, (size_t)n_out);
        memcpy(held, now, sizeof now);
        events++;
    }
    check(R_TIME_EVENTS, events >= 10, "only %d time events in 20 ms", events);
    check(R_TIME_EVENTS, changed > 0, "no discrete output changed at any of %d events", events);
    check(R_TIME_EVENTS, x->env.warnings == 0, "%d warnings in a run that stops at every event: %s", x->env.warnings,
          x->env.last);
    release(x);

    /* A time event stepped over is told when the step is accepted: fmi2SetTime past it is
     * silent (an interpolating integrator evaluates there and sets the time back); the first
     * fmi2CompletedIntegratorStep past it warns, once, and asks for event mode. */
    x = instantiate("missed", 0);
    start(x, 0, &info);
    double te = info.nextEventTime, past = te + 0.5 * te;
    fmi2Boolean enter = 7, term = 7;
    int before = x->env.messages;
    fmi2Status s = fmi.SetTime(x->c, past);
    char want[64], now_s[64];
    snprintf(want, sizeof want, "%g s", te);
    snprintf(now_s, sizeof now_s, "time = %g", past);
    check(R_MISSED, s == fmi2OK && x->env.messages == before,
          "fmi2SetTime(%g) past the event at %g: status %d, %d messages, last \"%s\"", past, te, s,
          x->env.messages - before, x->env.last);
    double st[64], d[64];
    fmi.GetContinuousStates(x->c, st, (size_t)nx);
    check(R_MISSED, fmi.SetContinuousStates(x->c, st, (size_t)nx) == fmi2OK, "SetContinuousStates past the event");
    check(R_MISSED, fmi.GetDerivatives(x->c, d, (size_t)nx) == fmi2OK, "GetDerivatives past the event");
    check(R_MISSED, x->env.messages == before, "%d messages past the event before the step was completed",
          x->env.messages - before);
    s = fmi.CompletedIntegratorStep(x->c, fmi2True, &enter, &term);
    check(R_MISSED, s == fmi2Warning && enter == fmi2True && term == fmi2False,
          "CompletedIntegratorStep past the event: status %d, enterEventMode %d, terminateSimulation %d", s, enter,
          term);
    check(R_MISSED,
          x->env.messages == before + 1 && x->env.last_status == fmi2Warning && strstr(x->env.last, want) &&
              strstr(x->env.last, now_s),
          "CompletedIntegratorStep past the event at %g: %d messages, last (status %d) \"%s\"", te,
          x->env.messages - before, x->env.last_status, x->env.last);
    before = x->env.messages;
    s = fmi.SetTime(x->c, past + 1e-5);
    check(R_MISSED, s == fmi2OK && x->env.messages == before, "SetTime again: status %d, %d more messages", s,
          x->env.messages - before);
    enter = 7;
    s = fmi.CompletedIntegratorStep(x->c, fmi2True, &enter, &term);
    check(R_MISSED, s == fmi2OK && enter == fmi2True && x->env.messages == before,
          "told twice: CompletedIntegratorStep status %d, enterEventMode %d, %d more messages", s, enter,
          x->env.messages - before);
    fmi.EnterEventMode(x->c);
    check(R_MISSED, fmi.NewDiscreteStates(x->c, &info) == fmi2Error, "an event update past the event accepted");
    check(R_MISSED, fmi.SetTime(x->c, te) == fmi2OK && iterate(x, &info) == fmi2OK && info.nextEventTime > te,
          "the event update at %g after setting the time back", te);
    release(x);
}

/* ---------------------------------------------------------------- ME08: arguments */

static void me_arguments(void) {
    Inst *x = instantiate("arguments", 0);
    start(x, 0, NULL);
    double s0[64], s1[64], d[64], z[64];
    check(R_ARGS, nx > 0 && nx < 64 && nz < 64, "nx = %d, nz = %d", nx, nz);
    check(R_ARGS, fmi.GetContinuousStates(x->c, s0, (size_t)nx) == fmi2OK, "GetContinuousStates");
    check(R_ARGS, fmi.GetNominalsOfContinuousStates(x->c, d, (size_t)nx) == fmi2OK, "GetNominals");
    for (int i = 0; i < nx; i++) check(R_ARGS, d[i] > 0 && isfinite(d[i]), "nominal %d = %g", i, d[i]);
    memcpy(s1, s0, sizeof s1);
    s1[nx / 2] = NAN;
    check(R_ARGS, fmi.SetContinuousStates(x->c, s1, (size_t)nx) == fmi2Error, "a NaN state accepted");
    s1[nx / 2] = INFINITY;
    check(R_ARGS, fmi.SetContinuousStates(x->c, s1, (size_t)nx) == fmi2Error, "an infinite state accepted");
    s1[nx / 2] = s0[nx / 2] + 1e-3;
    check(R_ARGS, fmi.SetContinuousStates(x->c, s1, (size_t)nx - 1) == fmi2Error, "nx - 1 states accepted");
    check(R_ARGS, fmi.SetContinuousStates(x->c, s1, (size_t)nx + 1) == fmi2Error, "nx + 1 states accepted");
    check(R_ARGS, fmi.SetContinuousStates(x->c, NULL, (size_t)nx) == fmi2Error, "NULL states accepted");
    double now[64];
    fmi.GetContinuousStates(x->c, now, (size_t)nx);
    check(R_ARGS, same_bits(now, s0, (size_t)nx), "a refused SetContinuousStates changed the states");
    const char *what[4] = {"GetContinuousStates", "GetDerivatives", "GetNominalsOfContinuousStates",
                           "GetEventIndicators"};
    for (int k = 0; k < 4; k++) {
        size_t n = (size_t)(k == 3 ? nz : nx);
        double *out = k == 3 ? z : d;
        fmi2Status (*g)(fmi2Component, fmi2Real[], size_t) =
            k == 0 ? fmi.GetContinuousStates : k == 1 ? fmi.GetDerivatives
                                             : k == 2 ? fmi.GetNominalsOfContinuousStates
                                                      : fmi.GetEventIndicators;
        check(R_ARGS, g(x->c, out, n) == fmi2OK, "fmi2%s with the right length", what[k]);
        for (size_t i = 0; i < n; i++) check(R_ARGS, isfinite(out[i]), "fmi2%s[%zu] = %g", what[k], i, out[i]);
        check(R_ARGS, g(x->c, out, n + 1) == fmi2Error, "fmi2%s with length + 1 accepted", what[k]);
        if (n > 0) check(R_ARGS, g(x->c, out, n - 1) == fmi2Error, "fmi2%s with length - 1 accepted", what[k]);
        check(R_ARGS, g(x->c, NULL, n) == fmi2Error, "fmi2%s into NULL accepted", what[k]);
    }
    check(R_ARGS, fmi.SetTime(x->c, NAN) == fmi2Error, "fmi2SetTime(NaN) accepted");
    release(x);
}

/* ---------------------------------------------------------------- ME09: the stroke end */

static void me_state_event(void) {
    Inst *x = instantiate("stroke", 0);
    unsigned mode = vr_of("motion.mode"), ctl = vr_of("controller.enabled");
    int force = 3;
    fmi2Boolean off = fmi2False;
    fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0);
    fmi.SetInteger(x->c, &mode, 1, &force);
    fmi.SetBoolean(x->c, &ctl, 1, &off);
    set_real(x, "F_ext_in", 200.0);
    fmi.EnterInitializationMode(x->c);
    fmi.ExitInitializationMode(x->c);
    fmi2EventInfo info;
    check(R_STATE_EVENT, iterate(x, &info) == fmi2OK && !info.terminateSimulation, "the first event");
    fmi.EnterContinuousTimeMode(x->c);
    double z0[64], z1[64];
    fmi.GetEventIndicators(x->c, z0, (size_t)nz);
    for (int i = 0; i < nz; i++) check(R_STATE_EVENT, z0[i] > 0, "indicator %d = %g at the start", i, z0[i]);
    int crossed = 0;
    for (int k = 0; k < 200000 && !crossed; k++) {
        double next = info.nextEventTimeDefined ? info.nextEventTime : INFINITY;
        euler(x, 1e-5, next);
        check(R_STATE_EVENT, fmi.GetEventIndicators(x->c, z1, (size_t)nz) == fmi2OK, "indicators at %g", x->t);
        for (int i = 0; i < nz; i++) crossed |= (z0[i] > 0) != (z1[i] > 0);
        if (crossed || x->t >= next) {
            fmi.EnterEventMode(x->c);
            fmi2Status s = iterate(x, &info);
            if (crossed) {
                check(R_STATE_EVENT, s == fmi2OK && info.terminateSimulation,
                      "at the stroke end (t = %g): status %d, terminateSimulation %d", x->t, s, info.terminateSimulation);
                check(R_STATE_EVENT, fmi.Terminate(x->c) == fmi2OK, "fmi2Terminate after terminateSimulation");
                double v = get_real(x, "delta");
                check(R_STATE_EVENT, isfinite(v), "delta = %g after the run ended", v);
            } else {
                check(R_STATE_EVENT, s == fmi2OK && !info.terminateSimulation, "time event at %g: %s", x->t, x->env.last);
                fmi.EnterContinuousTimeMode(x->c);
            }
        }
    }
    check(R_STATE_EVENT, crossed, "no indicator changed sign with 200 N pushing (t = %g)", x->t);
    release(x);
}

/* ---------------------------------------------------------------- ME10-ME13 */

/* The value references of the states, in the order of <Derivatives>: each derivative
 * variable's "derivative" attribute is the 1-based index of its state (2.2.7). */
static int state_vrs(unsigned *out) {
    for (int i = 0; i < nx; i++) {
        const char *p = description;
        char key[96];
        snprintf(key, sizeof key, "name=\"%s\"", vars[der_index[i] - 1].name);
        p = strstr(p, key);
        const char *end = p ? strstr(p, "</ScalarVariable>") : NULL;
        const char *d = p ? strstr(p, "derivative=\"") : NULL;
        out[i] = d && d < end ? vars[atoi(d + 12) - 1].vr : 0;
    }
    return nx;
}


static void trace(Inst *x, double *out, int steps) {
    for (int k = 0; k < steps; k++) {
        euler(x, 1e-4, INFINITY);
        fmi.GetContinuousStates(x->c, out + (size_t)k * (size_t)nx, (size_t)nx);
    }
}

static void me_capabilities(void) {
    enum { STEPS = 8 };
    double a[STEPS * 64], b[STEPS * 64];
    if (can_fmu_state) {
        Inst *x = instantiate("state", 0);
        start(x, 0, NULL);
        euler(x, 1e-4, INFINITY);
        fmi2FMUstate st = NULL;
        double t0 = x->t;
        check(R_FMU_STATE, fmi.GetFMUstate(x->c, &st) == fmi2OK, "GetFMUstate in continuousTimeMode");
        trace(x, a, STEPS);
        check(R_FMU_STATE, fmi.SetFMUstate(x->c, st) == fmi2OK, "SetFMUstate");
        x->t = t0;
        trace(x, b, STEPS);
        check(R_FMU_STATE, same_bits(a, b, (size_t)(STEPS * nx)), "the restored run differs");
        if (can_serialize) {
            size_t n = 0;
            check(R_SERIALIZE, fmi.SerializedFMUstateSize(x->c, st, &n) == fmi2OK && n > 0, "size");
            char *buf = malloc(n ? n : 1);
            check(R_SERIALIZE, fmi.SerializeFMUstate(x->c, st, buf, n) == fmi2OK, "serialize");
            Inst *y = instantiate("deserialized", 0);
            fmi2FMUstate st2 = NULL;
            check(R_SERIALIZE, fmi.DeSerializeFMUstate(y->c, buf, n, &st2) == fmi2OK, "deserialize");
            check(R_SERIALIZE, fmi.SetFMUstate(y->c, st2) == fmi2OK, "set the deserialized state");
            y->t = t0;
            trace(y, b, STEPS);
            check(R_SERIALIZE, same_bits(a, b, (size_t)(STEPS * nx)), "the deserialized run differs");
            fmi.FreeFMUstate(y->c, &st2);
            release(y);
            free(buf);
        } else
            check(R_SERIALIZE, 1, "canSerializeFMUstate = false");
        fmi.FreeFMUstate(x->c, &st);
        release(x);
    } else {
        check(R_FMU_STATE, 1, "canGetAndSetFMUstate = false");
        check(R_SERIALIZE, 1, "canGetAndSetFMUstate = false");
    }
    /* Directional derivatives: each state's column of the Jacobian against a central
     * difference of fmi2GetDerivatives (3.2.2, 2.1.9). */
    if (provides_directional) {
        Inst *x = instantiate("directional", 0);
        start(x, 0, NULL);
        euler(x, 1e-4, INFINITY);
        unsigned state_vr[64], der_vr[64];
        for (int i = 0; i < nx; i++) der_vr[i] = vars[der_index[i] - 1].vr;
        state_vrs(state_vr);
        double s0[64], nom[64], dp[64], dm[64], col[64];
        fmi.GetContinuousStates(x->c, s0, (size_t)nx);
        fmi.GetNominalsOfContinuousStates(x->c, nom, (size_t)nx);
        double worst = 0;
        for (int j = 0; j < nx; j++) {
            double h = 1e-6 * nom[j], s[64], one = 1.0;
            memcpy(s, s0, sizeof s);
            s[j] = s0[j] + h;
            fmi.SetContinuousStates(x->c, s, (size_t)nx);
            fmi.GetDerivatives(x->c, dp, (size_t)nx);
            s[j] = s0[j] - h;
            fmi.SetContinuousStates(x->c, s, (size_t)nx);
            fmi.GetDerivatives(x->c, dm, (size_t)nx);
            fmi.SetContinuousStates(x->c, s0, (size_t)nx);
            fmi2Status st = fmi.GetDirectionalDerivative(x->c, der_vr, (size_t)nx, &state_vr[j], 1, &one, col);
            check(R_DIRECTIONAL, st == fmi2OK, "GetDirectionalDerivative along state %d: status %d", j, st);
            for (int i = 0; i < nx; i++) {
                double fd = (dp[i] - dm[i]) / (2 * h), scale = fabs(fd) + fabs(col[i]) + 1e-6 * (1.0 / nom[j]);
                double e = fabs(fd - col[i]) / scale;
                worst = e > worst ? e : worst;
                check(R_DIRECTIONAL, e < 1e-4, "d der[%d] / d x[%d]: %g, central difference %g", i, j, col[i], fd);
            }
        }
        release(x);
    } else
        check(R_DIRECTIONAL, 1, "providesDirectionalDerivative = false");
    /* Memory callbacks (2.1.5). */
    long a0 = alloc_calls;
    Inst *x = instantiate("memory", 0);
    start(x, 0, NULL);
    trace(x, a, 3);
    fmi.Terminate(x->c);
    release(x);
    if (no_memory_functions) {
        check(R_MEMORY, alloc_calls == a0, "%ld allocateMemory calls with canNotUseMemoryManagementFunctions = true",
              alloc_calls - a0);
        Inst *y = instantiate("null-memory", 1);
        check(R_MEMORY, start(y, 0, NULL), "a run with NULL memory callbacks");
        release(y);
    }
    check(R_MEMORY, live_blocks == 0 && bad_frees == 0, "%ld blocks not freed, %ld bad frees", live_blocks, bad_frees);
}

/* ---------------------------------------------------------------- ME14: fmuCheck's loop */

/* The Model Exchange loop of FMUComplianceChecker 2.0 (its fmi2_me_sim.c, as documented in
 * its README: forward Euler with the fixed step stopTime / 500 of the DefaultExperiment, cut
 * at each nextEventTime, fmi2CompletedIntegratorStep after each step, a state event where an
 * indicator changes sign), run to the DefaultExperiment's stopTime. Every call must succeed;
 * the FMU's own warnings are counted and printed (see docs/c-master.md). Its one call that
 * the 3.2.3 table forbids, fmi2SetTime before fmi2EnterInitializationMode, is left out. */
static char default_stop[32] = "1.0";
static int fmucheck_warnings = -1;

static void me_fmucheck(void) {
    Inst *x = instantiate("Test FMI 2.0 ME", 0);
    double tend = atof(default_stop), h = tend / 500, s[64], d[64], z[64], zp[64], t = 0;
    fmi2EventInfo info;
    check(R_FMUCHECK, start(x, 1, NULL) && iterate(x, &info) <= fmi2Warning &&
                          fmi.EnterContinuousTimeMode(x->c) <= fmi2Warning,
          "initialization: %s", x->env.last);
    check(R_FMUCHECK, fmi.GetContinuousStates(x->c, s, (size_t)nx) <= fmi2Warning &&
                          fmi.GetEventIndicators(x->c, zp, (size_t)nz) <= fmi2Warning,
          "the initial states and indicators");
    int steps = 0, failed = 0;
    while (t < tend && !failed && !info.terminateSimulation && steps < 1000000) {
        failed |= fmi.GetDerivatives(x->c, d, (size_t)nx) > fmi2Warning;
        double tn = t + h < tend - h / 1e16 ? t + h : tend;
        int time_event = info.nextEventTimeDefined && tn >= info.nextEventTime;
        if (time_event) tn = info.nextEventTime;
        for (int k = 0; k < nx; k++) s[k] += (tn - t) * d[k];
        t = tn;
        failed |= fmi.SetTime(x->c, t) > fmi2Warning;
        failed |= fmi.SetContinuousStates(x->c, s, (size_t)nx) > fmi2Warning;
        fmi2Boolean enter = 0, term = 0;
        failed |= fmi.CompletedIntegratorStep(x->c, fmi2True, &enter, &term) > fmi2Warning;
        failed |= fmi.GetEventIndicators(x->c, z, (size_t)nz) > fmi2Warning;
        int crossed = 0;
        for (int k = 0; k < nz; k++) crossed |= z[k] * zp[k] < 0;
        if (enter || crossed || time_event) {
            failed |= fmi.EnterEventMode(x->c) > fmi2Warning;
            failed |= iterate(x, &info) > fmi2Warning;
            if (info.valuesOfContinuousStatesChanged) fmi.GetContinuousStates(x->c, s, (size_t)nx);
            failed |= fmi.EnterContinuousTimeMode(x->c) > fmi2Warning;
            memcpy(zp, z, sizeof zp);
        }
        steps++;
    }
    check(R_FMUCHECK, !failed, "a call failed at t = %g: %s", t, x->env.last);
    check(R_FMUCHECK, t >= tend, "the loop ended at t = %g before stopTime %g (terminateSimulation %d)", t, tend,
          info.terminateSimulation);
    check(R_FMUCHECK, fmi.Terminate(x->c) == fmi2OK, "fmi2Terminate");
    fmucheck_warnings = x->env.warnings;
    release(x);
}

/* ---------------------------------------------------------------- main */

int main(int argc, char **argv) {
    program_name = "me_master";
    if (argc != 2) {
        fprintf(stderr, "usage: me_master <unzipped FMU directory>\n");
        return 2;
    }
    R_INSTANTIATE = rule("ME01", "fmi2GetVersion is \"2.0\"; fmi2Instantiate(fmi2ModelExchange) succeeds with the "
                                 "description's GUID and returns NULL, with a message, for a wrong one (2.1.4, 2.1.5)");
    R_LOG = rule("ME02", "every logger call of a Model Exchange instance carries its componentEnvironment and "
                         "instanceName, a declared category, and a message with '%' and '#' escaped (2.1.5)");
    R_TABLE = rule("ME03", "the Model Exchange state table: each function in each state (instantiated, "
                           "initializationMode, eventMode, continuousTimeMode, terminated) succeeds where the table "
                           "allows it and returns fmi2Error where it does not; fmi2DoStep never; the transitions (3.2.3)");
    R_ITERATION = rule("ME04", "event iteration: fmi2NewDiscreteStates ends with newDiscreteStatesNeeded = false, "
                               "a next time event after the current time, NULL refused, a repeated iteration at the same "
                               "instant changes nothing (3.2.2)");
    R_COMPLETED = rule("ME05", "fmi2CompletedIntegratorStep: enterEventMode and terminateSimulation false between "
                               "events inside the stroke, NULL flags refused (3.2.2)");
    R_TIME_EVENTS = rule("ME06", "time events honoured: integrated to each nextEventTime exactly, discrete outputs "
                                 "hold between events and change at them, no warning (3.1, 3.2.2)");
    R_MISSED = rule("ME07", "a time event stepped over is told when the step is accepted: fmi2SetTime past it is "
                            "silent; the first fmi2CompletedIntegratorStep past it asks for event mode and returns "
                            "fmi2Warning with a message naming the event time and the time, once; the update past it "
                            "is refused, at it accepted (3.2.2, 2.1.3)");
    R_ARGS = rule("ME08", "states, derivatives, nominals, event indicators: NaN or infinite states, a wrong nx or nz "
                          "and NULL are refused with fmi2Error and change nothing; the values are finite (3.2.2, 2.1.3)");
    R_STATE_EVENT = rule("ME09", "the stroke end is a state event: the indicators are positive inside, one changes "
                                 "sign at the end, the event update there returns terminateSimulation = true, "
                                 "fmi2Terminate follows (3.1, 3.2.2)");
    R_FMU_STATE = rule("ME10", "canGetAndSetFMUstate: a state taken in continuousTimeMode and set back reproduces the "
                               "integration bit for bit (2.1.8)");
    R_SERIALIZE = rule("ME11", "canSerializeFMUstate: the state serialized and deserialized into another instance "
                               "reproduces it bit for bit (2.1.8)");
    R_DIRECTIONAL = rule("ME12", "providesDirectionalDerivative: each column of d der / d x equals a central difference "
                                 "of fmi2GetDerivatives (2.1.9, 3.2.2)");
    R_MEMORY = rule("ME13", "memory callbacks: never called with canNotUseMemoryManagementFunctions = true, NULL ones "
                            "accepted, nothing left allocated after fmi2FreeInstance (2.1.5, 3.3.1)");
    log_rules_all(R_LOG);
    R_FMUCHECK = rule("ME14", "the Model Exchange loop of FMUComplianceChecker 2.0 (forward Euler at stopTime / 500, "
                              "cut at each time event) runs the DefaultExperiment to stopTime with every call "
                              "succeeding; the FMU's warnings are counted");
    const char *dir = argv[1];
    char path[4096], identifier[128] = "";
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    description = read_file(path);
    if (!description) {
        fprintf(stderr, "me_master: cannot read %s\n", path);
        return 2;
    }
    const char *root = strstr(description, "<fmiModelDescription");
    const char *me = strstr(description, "<ModelExchange");
    if (!root || !me || !attr(root, "guid", guid, sizeof guid) || !attr(me, "modelIdentifier", identifier, sizeof identifier)) {
        fprintf(stderr, "me_master: %s declares no <ModelExchange>\n", path);
        return 2;
    }
    nz = flag(root, "numberOfEventIndicators", 0);
    const char *de = strstr(description, "<DefaultExperiment");
    if (de) attr(de, "stopTime", default_stop, sizeof default_stop);
    can_fmu_state = flag(me, "canGetAndSetFMUstate", 0);
    can_serialize = flag(me, "canSerializeFMUstate", 0);
    provides_directional = flag(me, "providesDirectionalDerivative", 0);
    no_memory_functions = flag(me, "canNotUseMemoryManagementFunctions", 0);
    n_cats = read_categories(description, cats, 16);
    read_variables(description);
    nx = unknowns(description, "Derivatives", der_index, der_deps);
    snprintf(resource_uri, sizeof resource_uri, "file://%s/resources", dir);
    snprintf(path, sizeof path, FMU_BINARY, dir, FMI2_PLATFORM, identifier);
    load_fmi2(path, &fmi, 1, strstr(description, "<CoSimulation") != NULL);

    me_instantiate();
    me_state_table();
    me_iteration();
    me_time_events();
    me_arguments();
    me_state_event();
    me_capabilities();
    me_fmucheck();
    check(R_LOG, foreign == 0, "%d callbacks with an unknown componentEnvironment", foreign);
    char title[256];
    snprintf(title, sizeof title, "strict FMI 2.0 Model Exchange master: %s (%d variables, %d states, %d event indicators)",
             identifier, n_vars, nx, nz);
    printf("FMUComplianceChecker's loop (ME14): the FMU logged %d warnings over the DefaultExperiment\n",
           fmucheck_warnings);
    int rc = report(title);
    free(description);
    return rc;
}
