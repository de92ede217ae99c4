/*
 * The FMI 2.0 side that strict_master.c, me_master.c and controller_master.c share: the
 * logger with the checks of section 2.1.5 (its componentEnvironment, instanceName and
 * category, the '%' and '#' escapes of the message), the instances' environments, and an
 * instance with counting memory callbacks. The program sets log_rules to the rules these
 * checks count for: one for all (log_rules_all) or one per kind of check.
 */
#ifndef MASTER2_H
#define MASTER2_H

#include "master.h"

#include "fmi2Functions.h"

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
        fprintf(stderr, "master: fmi2Instantiate of %s failed: %s\n", name, x->env.last);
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
