/*
 * The FMI 2.0 side that strict_master.c, me_master.c and controller_master.c share: the
 * FMU's 44 functions and their loading (load_fmi2, by the interfaces the description declares), the logger with the checks of section
 * 2.1.5 (its componentEnvironment, instanceName and category, the '%' and '#' escapes of the
 * message), the instances' environments, and an instance with counting memory callbacks. The
 * program sets log_rules to the rules these checks count for: one for all (log_rules_all) or
 * one per kind of check.
 */
#ifndef MASTER2_H
#define MASTER2_H

#include "master.h"

#include "fmi2Functions.h"

/* The functions of FMI 2.0 by the part of the standard that defines them (common: 2.1, Model
 * Exchange: 3.2, Co-Simulation: 4.2), by name without the "fmi2" prefix; the type of each is
 * fmi2<name>TYPE of fmi2FunctionTypes.h. */
#define FMI2_COMMON(F)                                                                                 \
    F(GetTypesPlatform) F(GetVersion) F(SetDebugLogging) F(Instantiate) F(FreeInstance)                \
    F(SetupExperiment) F(EnterInitializationMode) F(ExitInitializationMode) F(Terminate) F(Reset)      \
    F(GetReal) F(GetInteger) F(GetBoolean) F(GetString) F(SetReal) F(SetInteger) F(SetBoolean)         \
    F(SetString) F(GetFMUstate) F(SetFMUstate) F(FreeFMUstate) F(SerializedFMUstateSize)               \
    F(SerializeFMUstate) F(DeSerializeFMUstate) F(GetDirectionalDerivative)
#define FMI2_MODEL_EXCHANGE(F)                                                                         \
    F(EnterEventMode) F(NewDiscreteStates) F(EnterContinuousTimeMode) F(CompletedIntegratorStep)       \
    F(SetTime) F(SetContinuousStates) F(GetDerivatives) F(GetEventIndicators) F(GetContinuousStates)   \
    F(GetNominalsOfContinuousStates)
#define FMI2_CO_SIMULATION(F)                                                                          \
    F(SetRealInputDerivatives) F(GetRealOutputDerivatives) F(DoStep) F(CancelStep) F(GetStatus)        \
    F(GetRealStatus) F(GetIntegerStatus) F(GetBooleanStatus) F(GetStringStatus)
#define FMI2_FUNCTIONS(F) FMI2_COMMON(F) FMI2_MODEL_EXCHANGE(F) FMI2_CO_SIMULATION(F)

/* The FMU's functions: fmi.DoStep is fmi2DoStep. */
#define FMI2_FIELD(name) fmi2##name##TYPE *name;
typedef struct {
    FMI2_FUNCTIONS(FMI2_FIELD)
} Fmi2;
#undef FMI2_FIELD

/* Opens the binary at `path` and takes the functions of FMI 2.0 from it into `api`: the common
 * ones, and those of each interface the description declares (`me`, `cs`), must be exported
 * (2.1, 3.2, 4.2); those of an interface it does not declare may be, and are NULL where they
 * are not (a check that calls one to see it refused has nothing to call then). On failure says
 * which (the binary, or the missing function and why it is required) as "<program_name>: ..." and
 * exits with 2. The library is never closed: its globals stay reachable for the leak checkers. */
static inline void load_fmi2(const char *path, Fmi2 *api, int me, int cs) {
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s: dlopen %s: %s\n", program_name, path, dlerror());
        exit(2);
    }
#define FMI2_TAKE(name, required, why)                                                                 \
    *(void **)&api->name = dlsym(lib, "fmi2" #name);                                                   \
    if (!api->name && (required)) {                                                                    \
        fprintf(stderr, "%s: %s does not export fmi2" #name ", which %s\n", program_name, path, why);       \
        exit(2);                                                                                       \
    }
#define FMI2_COMMON_TAKE(name) FMI2_TAKE(name, 1, "every FMI 2.0 FMU exports (2.1)")
#define FMI2_ME_TAKE(name) FMI2_TAKE(name, me, "a Model Exchange FMU exports (3.2)")
#define FMI2_CS_TAKE(name) FMI2_TAKE(name, cs, "a Co-Simulation FMU exports (4.2)")
    FMI2_COMMON(FMI2_COMMON_TAKE)
    FMI2_MODEL_EXCHANGE(FMI2_ME_TAKE)
    FMI2_CO_SIMULATION(FMI2_CS_TAKE)
#undef FMI2_CS_TAKE
#undef FMI2_ME_TAKE
#undef FMI2_COMMON_TAKE
#undef FMI2_TAKE
}

/* The rules the logger's checks count for, one per kind of check. */
typedef struct {
    int env, name, category, percent, hash;
} LogRules;
static LogRules log_rules;

/* Every check of the logger counts for rule `r`. */
static inline void log_rules_all(int r) { log_rules = (LogRules){r, r, r, r, r}; }
static char cats[16][64];
static int n_cats;

/* An instance's environment: what the logger must be called with, and what it received. */
typedef struct {
    const char *name;
    int messages, warnings; /* warnings: messages of status fmi2Warning or worse */
    int step_finished_calls;
    fmi2Status last_status;
    char last[2048];
} Env;

#define MAX_ENVS 64
static Env *live[MAX_ENVS];
static int foreign;

static inline void env_on(Env *e) {
    for (int i = 0; i < MAX_ENVS; i++)
        if (!live[i]) {
            live[i] = e;
            return;
        }
}

static inline void env_off(Env *e) {
    for (int i = 0; i < MAX_ENVS; i++)
        if (live[i] == e) live[i] = NULL;
}

/* The live environment `ce`, or NULL. */
static inline Env *env_find(void *ce) {
    for (int i = 0; i < MAX_ENVS; i++)
        if (live[i] && (void *)live[i] == ce) return live[i];
    return NULL;
}

static inline void logger(fmi2ComponentEnvironment ce, fmi2String name, fmi2Status status, fmi2String category,
                          fmi2String message, ...) {
    Env *e = env_find(ce);
    check(log_rules.env, e != NULL, "logger called with componentEnvironment %p, not an instance's", ce);
    if (!e) {
        foreign++;
        return;
    }
    e->messages++;
    e->warnings += status >= fmi2Warning;
    e->last_status = status;
    check(log_rules.name, name && !strcmp(name, e->name), "instanceName \"%s\" in a message of \"%s\"",
          name ? name : "(NULL)", e->name);
    int known = 0;
    for (int i = 0; i < n_cats; i++) known |= category && !strcmp(category, cats[i]);
    check(log_rules.category, known, "category \"%s\" is not declared", category ? category : "(NULL)");
    check(log_rules.category, status >= fmi2OK && status <= fmi2Fatal, "status %d in a message", (int)status);
    if (!message) {
        check(log_rules.percent, 0, "message is NULL");
        return;
    }
    const char *pp = percent_problem(message), *hp = hash_problem(message);
    if (log_rules.percent == log_rules.hash) {
        check(log_rules.percent, !pp && !hp, "%s: \"%.200s\"", pp ? pp : hp ? hp : "", message);
    } else {
        check(log_rules.percent, !pp, "%s: \"%.200s\"", pp ? pp : "", message);
        check(log_rules.hash, !hp, "%s: \"%.200s\"", hp ? hp : "", message);
    }
    snprintf(e->last, sizeof e->last, "%s", message);
    if (getenv("STRICT_MASTER_VERBOSE")) fprintf(stderr, "[%s] %s: %s\n", name, category, message);
}

typedef struct {
    fmi2Component c;
    Env env;
    fmi2CallbackFunctions cb;
    double t;
} Inst;

/* Instantiates `name` as `type` with counting memory callbacks (NULL ones when
 * `null_memory`); exits when the FMU refuses. */
static inline Inst *inst_new(fmi2InstantiateTYPE *instantiate, const char *name, fmi2Type type, const char *guid,
                             const char *uri, int null_memory, int logging) {
    Inst *x = calloc(1, sizeof *x);
    x->env.name = name;
    env_on(&x->env);
    x->cb.logger = logger;
    x->cb.allocateMemory = null_memory ? NULL : count_alloc;
    x->cb.freeMemory = null_memory ? NULL : count_free;
    x->cb.componentEnvironment = &x->env;
    x->c = instantiate(name, type, guid, uri, &x->cb, fmi2False, logging ? fmi2True : fmi2False);
    if (!x->c) {
        fprintf(stderr, "%s: fmi2Instantiate of %s failed: %s\n", program_name, name, x->env.last);
        exit(2);
    }
    return x;
}

static inline void inst_free(fmi2FreeInstanceTYPE *free_instance, Inst *x) {
    free_instance(x->c);
    env_off(&x->env);
    free(x);
}

#endif
