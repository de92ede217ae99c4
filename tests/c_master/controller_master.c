/*
 * A strict FMI 2.0 Co-Simulation master for a sampled controller FMU (DEController.fmu),
 * written against the official headers. It reads the description (GUID, the <CoSimulation>
 * flags, the variables, <ModelStructure><Outputs> with their dependencies, the
 * DefaultExperiment step) and checks rules of the standard, the dependencies first: an output
 * changes with an input in the same communication step exactly when the description lists
 * that input. Rules C01-C11 are listed in docs/c-master.md.
 *
 *   controller_master <unzipped FMU directory>
 */
#include "master2.h"

static Fmi2 fmi;
static char guid[128], resource_uri[4200];
static int has_me, can_variable_step, can_fmu_state, can_serialize, no_memory_functions;
static double step_size = 1e-3;
static int out_index[MAX_UNKNOWNS], out_deps[MAX_UNKNOWNS][MAX_DEPS], n_out;

static int R_API, R_LOG, R_TABLE, R_FEEDTHROUGH, R_SAMPLED, R_VARIABLE_STEP, R_INPUTS, R_FMU_STATE, R_SERIALIZE,
    R_MEMORY, R_FMUCHECK;

/* ---------------------------------------------------------------- instances */

static Inst *instantiate(const char *name, int null_memory, int logging) {
    return inst_new(fmi.Instantiate, name, fmi2CoSimulation, guid, resource_uri, null_memory, logging);
}

static void release(Inst *x) { inst_free(fmi.FreeInstance, x); }

static int init(Inst *x, int use_input_reference) {
    x->t = 0;
    if (use_input_reference) {
        const Var *u = find_var("reference.use_input");
        fmi2Boolean on = fmi2True;
        if (u && fmi.SetBoolean(x->c, &u->vr, 1, &on) != fmi2OK) return 0;
    }
    return fmi.SetupExperiment(x->c, fmi2False, 0, 0, fmi2False, 0) == fmi2OK &&
           fmi.EnterInitializationMode(x->c) == fmi2OK && fmi.ExitInitializationMode(x->c) == fmi2OK;
}

/* The inputs (the description's causality="input" Reals): input k holds 1e-3 (k + 1), plus
 * `by` for input `perturbed`. */
static int inputs[16], n_in;

static double input_sign = 1.0;

static void set_inputs(Inst *x, int perturbed, double by) {
    for (int k = 0; k < n_in; k++) {
        double u = input_sign * 1e-3 * (k + 1) + (k == perturbed ? by : 0.0);
        fmi.SetReal(x->c, &vars[inputs[k]].vr, 1, &u);
    }
}

/* The outputs of <ModelStructure><Outputs>, as doubles (Booleans as 0/1). */
static void outputs(Inst *x, double *y) {
    for (int k = 0; k < n_out; k++) {
        const Var *v = &vars[out_index[k] - 1];
        if (!strcmp(v->type, "Real"))
            fmi.GetReal(x->c, &v->vr, 1, &y[k]);
        else {
            fmi2Boolean b = 0;
            fmi.GetBoolean(x->c, &v->vr, 1, &b);
            y[k] = b;
        }
    }
}

static int listed(int k, int index) {
    if (out_deps[k][0] == -2) return 1;
    for (int j = 0; out_deps[k][j] >= 0; j++)
        if (out_deps[k][j] == index) return 1;
    return 0;
}

/* ---------------------------------------------------------------- scenarios */

static void api(void) {
    check(R_API, !strcmp(fmi.GetVersion(), fmi2Version), "fmi2GetVersion = \"%s\"", fmi.GetVersion());
    Env e = {.name = "wrong"};
    live[MAX_ENVS - 1] = &e;
    fmi2CallbackFunctions cb = {logger, NULL, NULL, NULL, &e};
    fmi2Component c = fmi.Instantiate("wrong", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}",
                                      resource_uri, &cb, fmi2False, fmi2False);
    check(R_API, c == NULL && e.messages > 0, "a wrong GUID: %p, %d messages", (void *)c, e.messages);
    if (c) fmi.FreeInstance(c);
    c = fmi.Instantiate("wrong", fmi2ModelExchange, guid, resource_uri, &cb, fmi2False, fmi2False);
    check(R_API, (c != NULL) == has_me, "Model Exchange: instance %p, <ModelExchange> declared %d", (void *)c, has_me);
    if (c) fmi.FreeInstance(c);
    live[MAX_ENVS - 1] = NULL;
    /* Every category on; a label with '#' and '%' logged in a refused call (2.1.5). */
    Inst *x = instantiate("controller#1%", 0, 1);
    const char *all[16];
    for (int i = 0; i < n_cats; i++) all[i] = cats[i];
    check(R_LOG, fmi.SetDebugLogging(x->c, fmi2True, (size_t)n_cats, all) == fmi2OK, "SetDebugLogging refused");
    const Var *label = find_var("label");
    if (label) {
        fmi2String text = "a#b %d";
        fmi.SetString(x->c, &label->vr, 1, &text);
        check(R_TABLE, fmi.DoStep(x->c, 0, step_size, fmi2True) == fmi2Error, "fmi2DoStep in instantiated");
        if (strstr(x->env.last, "a#b") || strstr(x->env.last, "a##b"))
            check(R_LOG, strstr(x->env.last, "a##b %%d") != NULL, "the label logged as \"%s\"", x->env.last);
        fmi.Reset(x->c);
    }
    init(x, 0);
    for (int k = 0; k < 5; k++, x->t += step_size) fmi.DoStep(x->c, x->t, step_size, fmi2True);
    check(R_LOG, x->env.messages > 5, "only %d messages with logCalls on", x->env.messages);
    release(x);
}

static void table(void) {
    /* 4.2.4: the Co-Simulation states, and the Model Exchange functions, never allowed on a
     * Co-Simulation instance. */
    Inst *x = instantiate("table", 0, 0);
    double r = 0;
    unsigned out = vars[out_index[0] - 1].vr;
    check(R_TABLE, fmi.GetReal(x->c, &out, 1, &r) == fmi2Error, "fmi2GetReal of an output in instantiated");
    check(R_TABLE, fmi.ExitInitializationMode(x->c) == fmi2Error, "fmi2ExitInitializationMode in instantiated");
    check(R_TABLE, init(x, 0), "instantiated -> initializationMode -> stepComplete");
    check(R_TABLE, fmi.EnterInitializationMode(x->c) == fmi2Error, "fmi2EnterInitializationMode in stepComplete");
    /* An FMU without <ModelExchange> need not export these (3.2); where it does, they refuse. */
    if (fmi.SetTime) check(R_TABLE, fmi.SetTime(x->c, 0.0) == fmi2Error, "fmi2SetTime on a Co-Simulation instance");
    fmi2EventInfo info;
    if (fmi.NewDiscreteStates)
        check(R_TABLE, fmi.NewDiscreteStates(x->c, &info) == fmi2Error, "fmi2NewDiscreteStates on Co-Simulation");
    double d[8];
    if (fmi.GetDerivatives)
        check(R_TABLE, fmi.GetDerivatives(x->c, d, 0) == fmi2Error, "fmi2GetDerivatives on Co-Simulation");
    check(R_TABLE, fmi.DoStep(x->c, 0, step_size, fmi2True) == fmi2OK, "fmi2DoStep in stepComplete");
    check(R_TABLE, fmi.GetReal(x->c, &out, 1, &r) == fmi2OK && isfinite(r), "an output after a step: %g", r);
    check(R_TABLE, fmi.DoStep(x->c, 0.5, step_size, fmi2True) == fmi2Error, "a step from a time that is not the last end");
    check(R_TABLE, fmi.Terminate(x->c) == fmi2OK, "stepComplete -> terminated");
    check(R_TABLE, fmi.DoStep(x->c, step_size, step_size, fmi2True) == fmi2Error, "fmi2DoStep in terminated");
    check(R_TABLE, fmi.GetReal(x->c, &out, 1, &r) == fmi2OK, "fmi2GetReal in terminated");
    check(R_TABLE, fmi.Reset(x->c) == fmi2OK && init(x, 0), "reset and a second run");
    release(x);
}

/* C04: direct feedthrough. Two instances run the same inputs; before step 6 one input of the
 * second is changed. After that step an output must differ only where the description lists
 * the input among its dependencies (2.2.8: the dependencies of outputs on inputs), and each
 * listed Real output must differ at one of two operating points (inputs of either sign: a
 * command clamped at 0 in one does not move). A Boolean output need not move. */
static void feedthrough(void) {
    int moved_any[MAX_UNKNOWNS][16] = {{0}};
    for (int sign = 0; sign < 2; sign++) {
        input_sign = sign ? -1.0 : 1.0;
        for (int k = 0; k < n_in; k++) {
            Inst *a = instantiate("base", 0, 0), *b = instantiate("perturbed", 0, 0);
            init(a, 1);
            init(b, 1);
            double ya[MAX_UNKNOWNS], yb[MAX_UNKNOWNS];
            for (int s = 0; s < 6; s++) {
                set_inputs(a, -1, 0);
                set_inputs(b, s == 5 ? k : -1, 1e-3);
                fmi.DoStep(a->c, a->t, step_size, fmi2True);
                fmi.DoStep(b->c, b->t, step_size, fmi2True);
                a->t += step_size;
                b->t += step_size;
                if (s == 4) {
                    outputs(a, ya);
                    outputs(b, yb);
                    check(R_FEEDTHROUGH, same_bits(ya, yb, (size_t)n_out), "the two runs differ before the change");
                }
            }
            outputs(a, ya);
            outputs(b, yb);
            const Var *in = &vars[inputs[k]];
            for (int o = 0; o < n_out; o++) {
                int moved = !same_bits(&ya[o], &yb[o], 1);
                moved_any[o][k] |= moved;
                if (!listed(o, in->index))
                    check(R_FEEDTHROUGH, !moved, "%s changed with %s, which its dependencies do not list",
                          vars[out_index[o] - 1].name, in->name);
            }
            release(a);
            release(b);
        }
    }
    input_sign = 1.0;
    for (int o = 0; o < n_out; o++)
        for (int k = 0; k < n_in; k++) {
            const Var *v = &vars[out_index[o] - 1], *in = &vars[inputs[k]];
            if (listed(o, in->index) && !strcmp(v->type, "Real"))
                check(R_FEEDTHROUGH, moved_any[o][k], "%s did not change in the step with %s, which its dependencies list",
                      v->name, in->name);
        }
}

/* C05, C06: the outputs are sampled (discrete): with the inputs held, the outputs at t + h
 * differ from those at t only when a controller tick k Ts lies in (t, t + h] (the outputs at a
 * tick show that tick), also with steps shorter or longer than the period. */
static void sampled(void) {
    const Var *ts = find_var("controller.Ts");
    double period = step_size;
    Inst *x = instantiate("sampled", 0, 0);
    if (ts) {
        fmi2Real p = 0;
        init(x, 1);
        fmi.GetReal(x->c, &ts->vr, 1, &p);
        period = p;
        fmi.Reset(x->c);
    }
    check(R_SAMPLED, period > 0, "controller.Ts = %g", period);
    init(x, 1);
    double hs[] = {0.25, 0.25, 0.25, 0.25, 0.4, 0.3, 0.3, 3.0, 0.1, 1.7, 0.6};
    double y0[MAX_UNKNOWNS], y1[MAX_UNKNOWNS];
    set_inputs(x, -1, 0);
    outputs(x, y0);
    int ticks_seen = 0, changed = 0;
    for (int k = 0; k < (int)(sizeof hs / sizeof *hs); k++) {
        double h = hs[k] * period, t0 = x->t;
        fmi2Status s = fmi.DoStep(x->c, t0, h, fmi2True);
        check(can_variable_step ? R_VARIABLE_STEP : R_SAMPLED, s == fmi2OK, "a step of %g s: status %d", h, s);
        x->t += h;
        outputs(x, y1);
        /* A tick k Ts in (t0, t0 + h], with a relative tolerance. */
        double eps = 1e-9 * period;
        long first = (long)floor((t0 + eps) / period) + 1, last = (long)floor((x->t + eps) / period);
        int tick = last >= first, moved = !same_bits(y0, y1, (size_t)n_out);
        ticks_seen += tick;
        changed += tick && moved;
        if (!tick) check(R_SAMPLED, !moved, "outputs changed in (%g, %g] without a tick", t0, x->t);
        memcpy(y0, y1, sizeof y0);
    }
    check(R_SAMPLED, ticks_seen > 3 && changed > 2, "%d steps with a tick, %d with a change", ticks_seen, changed);
    check(R_VARIABLE_STEP, can_variable_step, "canHandleVariableCommunicationStepSize = false");
    release(x);
}

/* C07: a NaN or infinite input is refused with fmi2Error and changes nothing (2.1.3). */
static void bad_inputs(void) {
    Inst *x = instantiate("inputs", 0, 0);
    init(x, 1);
    set_inputs(x, -1, 0);
    fmi.DoStep(x->c, 0, step_size, fmi2True);
    x->t = step_size;
    for (int k = 0; k < n_in; k++) {
        const Var *v = &vars[inputs[k]];
        double before = NAN, after = NAN, bad[2] = {NAN, INFINITY};
        fmi.GetReal(x->c, &v->vr, 1, &before);
        for (int j = 0; j < 2; j++) {
            fmi2Status s = fmi.SetReal(x->c, &v->vr, 1, &bad[j]);
            fmi.GetReal(x->c, &v->vr, 1, &after);
            check(R_INPUTS, s == fmi2Error && same_bits(&before, &after, 1), "%s = %g: status %d, now %g", v->name,
                  bad[j], s, after);
        }
    }
    check(R_INPUTS, fmi.DoStep(x->c, x->t, step_size, fmi2True) == fmi2OK, "a step after refused inputs");
    double y[MAX_UNKNOWNS];
    outputs(x, y);
    for (int o = 0; o < n_out; o++) check(R_INPUTS, isfinite(y[o]), "output %d = %g", o, y[o]);
    release(x);
}

/* C08, C09: FMU state (2.1.8), serialization when canSerializeFMUstate. */
static void fmu_state(void) {
    enum { STEPS = 30 };
    double a[STEPS * MAX_UNKNOWNS], b[STEPS * MAX_UNKNOWNS];
    if (!can_fmu_state) {
        check(R_FMU_STATE, 1, "canGetAndSetFMUstate = false");
        check(R_SERIALIZE, 1, "canGetAndSetFMUstate = false");
        return;
    }
    Inst *x = instantiate("state", 0, 0);
    init(x, 1);
    for (int k = 0; k < 10; k++, x->t += step_size) {
        set_inputs(x, k % n_in, 1e-3 * k);
        fmi.DoStep(x->c, x->t, step_size, fmi2True);
    }
    fmi2FMUstate st = NULL;
    check(R_FMU_STATE, fmi.GetFMUstate(x->c, &st) == fmi2OK, "fmi2GetFMUstate");
    double t0 = x->t;
    for (int k = 0; k < STEPS; k++, x->t += step_size) {
        set_inputs(x, k % n_in, 2e-3 * k);
        fmi.DoStep(x->c, x->t, step_size, fmi2True);
        outputs(x, a + (size_t)k * (size_t)n_out);
    }
    check(R_FMU_STATE, fmi.SetFMUstate(x->c, st) == fmi2OK, "fmi2SetFMUstate");
    x->t = t0;
    for (int k = 0; k < STEPS; k++, x->t += step_size) {
        set_inputs(x, k % n_in, 2e-3 * k);
        fmi.DoStep(x->c, x->t, step_size, fmi2True);
        outputs(x, b + (size_t)k * (size_t)n_out);
    }
    check(R_FMU_STATE, same_bits(a, b, (size_t)(STEPS * n_out)), "the restored run differs");
    if (can_serialize) {
        size_t n = 0;
        check(R_SERIALIZE, fmi.SerializedFMUstateSize(x->c, st, &n) == fmi2OK && n > 0, "size");
        char *buf = malloc(n ? n : 1);
        check(R_SERIALIZE, fmi.SerializeFMUstate(x->c, st, buf, n) == fmi2OK, "serialize");
        Inst *y = instantiate("deserialized", 0, 0);
        fmi2FMUstate st2 = NULL;
        check(R_SERIALIZE, fmi.DeSerializeFMUstate(y->c, buf, n, &st2) == fmi2OK, "deserialize");
        check(R_SERIALIZE, fmi.SetFMUstate(y->c, st2) == fmi2OK, "set the deserialized state");
        y->t = t0;
        for (int k = 0; k < STEPS; k++, y->t += step_size) {
            set_inputs(y, k % n_in, 2e-3 * k);
            fmi.DoStep(y->c, y->t, step_size, fmi2True);
            outputs(y, b + (size_t)k * (size_t)n_out);
        }
        check(R_SERIALIZE, same_bits(a, b, (size_t)(STEPS * n_out)), "the deserialized run differs");
        buf[n / 2] ^= 0x5a;
        fmi2FMUstate st3 = NULL;
        check(R_SERIALIZE, fmi.DeSerializeFMUstate(y->c, buf, n, &st3) == fmi2Error && st3 == NULL,
              "a corrupted serialized state accepted");
        fmi.FreeFMUstate(y->c, &st2);
        release(y);
        free(buf);
    } else
        check(R_SERIALIZE, 1, "canSerializeFMUstate = false: not called");
    fmi.FreeFMUstate(x->c, &st);
    release(x);
}

static void memory(void) {
    long a0 = alloc_calls;
    Inst *x = instantiate("memory", 0, 0);
    init(x, 0);
    for (int k = 0; k < 20; k++, x->t += step_size) fmi.DoStep(x->c, x->t, step_size, fmi2True);
    fmi.Terminate(x->c);
    release(x);
    if (no_memory_functions) {
        check(R_MEMORY, alloc_calls == a0, "%ld allocateMemory calls with canNotUseMemoryManagementFunctions = true",
              alloc_calls - a0);
        Inst *y = instantiate("null-memory", 1, 0);
        check(R_MEMORY, init(y, 0), "a run with NULL memory callbacks");
        release(y);
    }
    check(R_MEMORY, live_blocks == 0 && bad_frees == 0, "%ld blocks not freed, %ld bad frees", live_blocks, bad_frees);
}

/* C11: the Co-Simulation loop of FMUComplianceChecker 2.0 (its fmi2_cs_sim.c, as documented:
 * the inputs at their start values, fixed steps of stopTime / 500 of the DefaultExperiment
 * to its stopTime): every step succeeds and the FMU logs nothing of status fmi2Warning or
 * worse. */
static char default_stop[32] = "1.0";

static void fmucheck_loop(void) {
    Inst *x = instantiate("Test FMI 2.0 CS", 0, 0);
    double tend = atof(default_stop), h = tend / 500;
    check(R_FMUCHECK, init(x, 0), "initialization: %s", x->env.last);
    int worst = 0, steps = 0;
    fmi2Status s = fmi2OK;
    for (; steps < 500; steps++) {
        s = fmi.DoStep(x->c, steps * h, h, fmi2True);
        worst = (int)s > worst ? (int)s : worst;
        if (s > fmi2Warning) break;
    }
    check(R_FMUCHECK, worst == fmi2OK && steps == 500, "%d steps of %g s, worst status %d: %s", steps, h, worst,
          x->env.last);
    check(R_FMUCHECK, x->env.warnings == 0, "the FMU logged %d warnings: %s", x->env.warnings, x->env.last);
    check(R_FMUCHECK, fmi.Terminate(x->c) == fmi2OK, "fmi2Terminate");
    release(x);
}

/* ---------------------------------------------------------------- main */

int main(int argc, char **argv) {
    program_name = "controller_master";
    if (argc != 2) {
        fprintf(stderr, "usage: controller_master <unzipped FMU directory>\n");
        return 2;
    }
    R_API = rule("C01", "fmi2GetVersion is \"2.0\"; fmi2Instantiate succeeds for Co-Simulation with the GUID, returns "
                        "NULL with a message for a wrong one, and for Model Exchange unless <ModelExchange> is declared (2.1.5)");
    R_LOG = rule("C02", "every logger call carries its componentEnvironment and instanceName, a declared category, '%' "
                        "as '%%' and '#' as '##' or a variable reference, also in a logged string value (2.1.5)");
    R_TABLE = rule("C03", "the Co-Simulation state table: outputs not readable in instantiated, no second "
                          "initialization, no Model Exchange function, a step only from the last communication point, "
                          "none after fmi2Terminate; reset starts again (4.2.4)");
    R_FEEDTHROUGH = rule("C04", "direct feedthrough: an input changed before a step changes, in that step, exactly the "
                                "outputs whose <ModelStructure> dependencies list it (2.2.8, 4.2.4)");
    R_SAMPLED = rule("C05", "the discrete outputs change only in a step that holds a controller tick, with steps "
                            "shorter and longer than the period (2.2.7 variability, 4.2.2)");
    R_VARIABLE_STEP = rule("C06", "canHandleVariableCommunicationStepSize: steps of 0.1 to 3 periods succeed (4.3.1)");
    R_INPUTS = rule("C07", "a NaN or infinite input is refused with fmi2Error and changes nothing; the run goes on "
                           "with finite outputs (2.1.3)");
    R_FMU_STATE = rule("C08", "canGetAndSetFMUstate: a state set back reproduces the run bit for bit (2.1.8)");
    R_SERIALIZE = rule("C09", "canSerializeFMUstate (checked when true): the state serialized and deserialized into "
                              "another instance reproduces the run bit for bit; corrupted bytes are refused (2.1.8)");
    R_MEMORY = rule("C10", "memory callbacks: never called with canNotUseMemoryManagementFunctions = true, NULL ones "
                           "accepted, nothing left allocated (2.1.5, 4.3.1)");
    log_rules_all(R_LOG);
    R_FMUCHECK = rule("C11", "the Co-Simulation loop of FMUComplianceChecker 2.0 (start values, fixed steps of "
                             "stopTime / 500) runs the DefaultExperiment with every step fmi2OK and no message of "
                             "status fmi2Warning or worse");
    const char *dir = argv[1];
    char path[4096], identifier[128] = "";
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    char *xml = read_file(path);
    const char *root = xml ? strstr(xml, "<fmiModelDescription") : NULL;
    const char *cs = xml ? strstr(xml, "<CoSimulation") : NULL;
    if (!root || !cs || !attr(root, "guid", guid, sizeof guid) || !attr(cs, "modelIdentifier", identifier, sizeof identifier)) {
        fprintf(stderr, "controller_master: %s is not an FMI 2.0 Co-Simulation description\n", path);
        return 2;
    }
    has_me = strstr(xml, "<ModelExchange") != NULL;
    can_variable_step = flag(cs, "canHandleVariableCommunicationStepSize", 0);
    can_fmu_state = flag(cs, "canGetAndSetFMUstate", 0);
    can_serialize = flag(cs, "canSerializeFMUstate", 0);
    no_memory_functions = flag(cs, "canNotUseMemoryManagementFunctions", 0);
    const char *de = strstr(xml, "<DefaultExperiment");
    char buf[32];
    if (de && attr(de, "stepSize", buf, sizeof buf)) step_size = atof(buf);
    if (de) attr(de, "stopTime", default_stop, sizeof default_stop);
    n_cats = read_categories(xml, cats, 16);
    read_variables(xml);
    n_out = unknowns(xml, "Outputs", out_index, out_deps);
    for (int i = 0; i < n_vars && n_in < 16; i++)
        if (!strcmp(vars[i].causality, "input") && !strcmp(vars[i].type, "Real")) inputs[n_in++] = i;
    free(xml);
    if (n_out == 0 || n_in == 0) {
        fprintf(stderr, "controller_master: %d outputs, %d inputs\n", n_out, n_in);
        return 2;
    }
    snprintf(resource_uri, sizeof resource_uri, "file://%s/resources", dir);
    snprintf(path, sizeof path, FMU_BINARY, dir, FMI2_PLATFORM, identifier);
    load_fmi2(path, &fmi, has_me, 1);

    api();
    table();
    feedthrough();
    sampled();
    bad_inputs();
    fmu_state();
    memory();
    fmucheck_loop();
    check(R_LOG, foreign == 0, "%d callbacks with an unknown componentEnvironment", foreign);
    char title[256];
    snprintf(title, sizeof title, "strict FMI 2.0 Co-Simulation master for a sampled controller: %s (%d variables, %d inputs, %d outputs)",
             identifier, n_vars, n_in, n_out);
    int rc = report(title);
    return rc;
}
