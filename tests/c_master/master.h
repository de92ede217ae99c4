/*
 * What the strict masters share (strict_master.c, me_master.c, fmi3_master.c,
 * controller_master.c; each builds with gcc and with x86_64-w64-mingw32-gcc, and
 * strict_master.c runs under wine): the rule registry and its report, the loader (dlopen, or
 * LoadLibrary under Windows), the reading of modelDescription.xml by element and attribute, the checks
 * of a logged message's escapes (FMI 2.0.4 section 2.1.5), and counting memory callbacks.
 * Nothing here knows the FMU: what it claims is read from its description.
 */
#ifndef MASTER_H
#define MASTER_H

#define _GNU_SOURCE
#ifdef _WIN32
#include <stdio.h>
#include <windows.h>
#define RTLD_NOW 0
#define RTLD_LOCAL 0
static inline void *dlopen(const char *path, int flags) {
    (void)flags;
    return (void *)LoadLibraryA(path);
}
static inline void *dlsym(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
static inline const char *dlerror(void) {
    static char msg[64];
    snprintf(msg, sizeof msg, "Windows error %lu", (unsigned long)GetLastError());
    return msg;
}
#define FMU_BINARY "%s\\binaries\\%s\\%s.dll"
#define FMI2_PLATFORM "win64"
#define FMI3_PLATFORM "x86_64-windows"
#else
#include <dlfcn.h>
#define FMU_BINARY "%s/binaries/%s/%s.so"
#define FMI2_PLATFORM "linux64"
#define FMI3_PLATFORM "x86_64-linux"
#endif
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The program's name, for its messages: each main sets it first. */
static const char *program_name = "master";

/* ---------------------------------------------------------------- rules */

#define MAX_RULES 48
typedef struct {
    const char *id;   /* e.g. "ME03" */
    const char *text; /* what is checked, with the standard's section */
    int checks, fails;
    char first[512];
} Rule;

static Rule rules[MAX_RULES];
static int n_rules;

/* Registers a rule; returns its index for check(). */
static inline int rule(const char *id, const char *text) {
    rules[n_rules].id = id;
    rules[n_rules].text = text;
    return n_rules++;
}

static inline void check(int r, int ok, const char *fmt, ...) {
    rules[r].checks++;
    if (ok) return;
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (rules[r].fails++ == 0) memcpy(rules[r].first, msg, sizeof msg);
    /* STRICT_MASTER_VERBOSE: every failed check, not only the first of each rule. */
    if (getenv("STRICT_MASTER_VERBOSE")) fprintf(stderr, "%s failed: %s\n", rules[r].id, msg);
}

/* Prints every rule PASS or FAIL (a rule with no check fails too) and the closing line;
 * returns the exit status. */
static inline int report(const char *title) {
    int failed = 0;
    printf("%s\n", title);
    for (int r = 0; r < n_rules; r++) {
        int bad = rules[r].fails || !rules[r].checks;
        printf("%s %s (%d checks) %s\n", bad ? "FAIL" : "PASS", rules[r].id, rules[r].checks, rules[r].text);
        if (rules[r].fails) printf("     %d failed, first: %s\n", rules[r].fails, rules[r].first);
        if (!rules[r].checks) printf("     no check ran\n");
        failed += bad;
    }
    printf("%d passed, %d failed\n", n_rules - failed, failed);
    return failed ? 1 : 0;
}

/* ---------------------------------------------------------------- modelDescription.xml */

static inline char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    if (fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        fclose(f);
        return NULL;
    }
    b[n] = 0;
    fclose(f);
    return b;
}

/* The value of attribute `name` in the element starting at `elem` (up to its '>'). */
static inline int attr(const char *elem, const char *name, char *out, size_t n) {
    const char *end = strchr(elem, '>');
    char key[64];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *p = strstr(elem, key);
    if (!p || (end && p > end)) return 0;
    p += strlen(key);
    const char *q = strchr(p, '"');
    if (!q) return 0;
    size_t len = (size_t)(q - p) < n - 1 ? (size_t)(q - p) : n - 1;
    memcpy(out, p, len);
    out[len] = 0;
    return 1;
}

/* A boolean or integer attribute; `dflt` when absent. */
static inline int flag(const char *elem, const char *name, int dflt) {
    char v[32];
    if (!elem || !attr(elem, name, v, sizeof v)) return dflt;
    return strcmp(v, "true") == 0 ? 1 : strcmp(v, "false") == 0 ? 0 : atoi(v);
}

/* The names of the description's <LogCategories>. */
static inline int read_categories(const char *xml, char out[][64], int max) {
    const char *lc = strstr(xml, "<LogCategories");
    const char *end = lc ? strstr(lc, "</LogCategories>") : NULL;
    int n = 0;
    for (const char *p = lc; p && (p = strstr(p + 1, "<Category ")) && p < end && n < max;) attr(p, "name", out[n++], 64);
    return n;
}

/* A variable of the description: its element name is its type (FMI 3.0: Float64, Int64,
 * Boolean, String, Binary, Enumeration; FMI 2.0: the child element, Real, Integer, ...). */
typedef struct {
    char name[96];
    unsigned vr;
    int index; /* 1-based position in ModelVariables */
    char causality[24];
    char variability[24];
    char type[24];
    int dims; /* FMI 3.0: number of <Dimension> children */
} Var;

#define MAX_VARS 512
static Var vars[MAX_VARS];
static int n_vars;

static inline const Var *find_var(const char *name) {
    for (int i = 0; i < n_vars; i++)
        if (!strcmp(vars[i].name, name)) return &vars[i];
    return NULL;
}

static inline const Var *var(const char *name) {
    const Var *v = find_var(name);
    if (!v) {
        fprintf(stderr, "%s: no variable %s in the description\n", program_name, name);
        exit(2);
    }
    return v;
}

static inline unsigned vr_of(const char *name) { return var(name)->vr; }

/* Reads the variables: FMI 2.0 <ScalarVariable> elements, or FMI 3.0 typed elements. */
static inline void read_variables(const char *xml) {
    const char *mv = strstr(xml, "<ModelVariables>");
    const char *end = mv ? strstr(mv, "</ModelVariables>") : NULL;
    if (!mv || !end) return;
    int fmi2 = strstr(mv, "<ScalarVariable ") != NULL;
    for (const char *p = mv + 1; (p = strchr(p, '<')) && p < end && n_vars < MAX_VARS; p++) {
        if (p[1] == '/' || p[1] == '!') continue;
        char tag[24];
        size_t k = 0;
        while (p[1 + k] && p[1 + k] != ' ' && p[1 + k] != '>' && p[1 + k] != '/' && k < sizeof tag - 1) {
            tag[k] = p[1 + k];
            k++;
        }
        tag[k] = 0;
        if (fmi2 ? strcmp(tag, "ScalarVariable") : !strcmp(tag, "Dimension") || !strcmp(tag, "Start") ||
                                                       !strcmp(tag, "Alias") || !strcmp(tag, "Annotations") ||
                                                       !strcmp(tag, "Item")) {
            if (!fmi2 && !strcmp(tag, "Dimension") && n_vars) vars[n_vars - 1].dims++;
            continue;
        }
        Var *v = &vars[n_vars];
        memset(v, 0, sizeof *v);
        char buf[32];
        if (!attr(p, "name", v->name, sizeof v->name) || !attr(p, "valueReference", buf, sizeof buf)) continue;
        v->vr = (unsigned)strtoul(buf, NULL, 10);
        v->index = n_vars + 1;
        if (!attr(p, "causality", v->causality, sizeof v->causality)) strcpy(v->causality, "local");
        if (!attr(p, "variability", v->variability, sizeof v->variability))
            strcpy(v->variability, fmi2 || !strncmp(tag, "Float", 5) ? "continuous" : "discrete");
        if (fmi2) {
            const char *t = strchr(p, '>');
            t = t ? strchr(t, '<') : NULL;
            if (!t) continue;
            size_t j = 0;
            while (t[1 + j] && t[1 + j] != ' ' && t[1 + j] != '/' && t[1 + j] != '>' && j < sizeof v->type - 1) {
                v->type[j] = t[1 + j];
                j++;
            }
            v->type[j] = 0;
        } else
            snprintf(v->type, sizeof v->type, "%s", tag);
        n_vars++;
    }
}

/* The indices listed in <Unknown index=...> of section `section` (Outputs, Derivatives,
 * InitialUnknowns), each with its dependencies (-1 ends the list; deps[i][0] = -2 when the
 * attribute is absent: depends on everything). Returns the number of unknowns. */
#define MAX_UNKNOWNS 64
#define MAX_DEPS 24
static inline int unknowns(const char *xml, const char *section, int idx[MAX_UNKNOWNS], int deps[MAX_UNKNOWNS][MAX_DEPS]) {
    char open[48], close[48];
    snprintf(open, sizeof open, "<%s>", section);
    snprintf(close, sizeof close, "</%s>", section);
    const char *s = strstr(xml, open);
    const char *e = s ? strstr(s, close) : NULL;
    int n = 0;
    for (const char *p = s; p && (p = strstr(p + 1, "<Unknown ")) && p < e && n < MAX_UNKNOWNS; n++) {
        char buf[512];
        attr(p, "index", buf, sizeof buf);
        idx[n] = atoi(buf);
        if (!attr(p, "dependencies", buf, sizeof buf)) {
            deps[n][0] = -2;
            continue;
        }
        int k = 0;
        for (char *q = strtok(buf, " "); q && k < MAX_DEPS - 1; q = strtok(NULL, " ")) deps[n][k++] = atoi(q);
        deps[n][k] = -1;
    }
    return n;
}

/* ---------------------------------------------------------------- messages (2.1.5) */

/* A message is a printf format without arguments: '%' only as '%%'. NULL if fine. */
static inline const char *percent_problem(const char *m) {
    for (const char *p = m; *p; p++)
        if (*p == '%') {
            if (p[1] != '%') return "a '%' that is not '%%'";
            p++;
        }
    return NULL;
}

/* FMI 2.0: '#' only as '##' or a reference #<r|i|b|s><vr># to a variable of that type. */
static inline int var_of_type(char type, unsigned vr) {
    for (int i = 0; i < n_vars; i++) {
        const char *t = vars[i].type;
        char c = !strcmp(t, "Real") ? 'r' : !strcmp(t, "String") ? 's' : !strcmp(t, "Boolean") ? 'b' : 'i';
        if (vars[i].vr == vr && c == type) return 1;
    }
    return 0;
}

static inline const char *hash_problem(const char *m) {
    for (const char *p = m; *p; p++) {
        if (*p != '#') continue;
        if (p[1] == '#') {
            p++;
            continue;
        }
        char type = p[1];
        const char *q = p + 2;
        unsigned long vr = 0;
        int digits = 0;
        while (*q >= '0' && *q <= '9') {
            vr = vr * 10 + (unsigned long)(*q - '0');
            q++;
            digits++;
        }
        if (!type || !strchr("ribs", type) || !digits || *q != '#')
            return "a '#' that is neither '##' nor #<type><vr>#";
        if (!var_of_type(type, (unsigned)vr)) return "a #<type><vr># reference to no such variable";
        p = q;
    }
    return NULL;
}

/* ---------------------------------------------------------------- memory callbacks */

#define MAX_BLOCKS 4096
static void *blocks[MAX_BLOCKS];
static long alloc_calls, live_blocks, bad_frees;

static inline void *count_alloc(size_t n, size_t size) {
    alloc_calls++;
    void *p = calloc(n ? n : 1, size ? size : 1);
    for (int i = 0; i < MAX_BLOCKS; i++)
        if (!blocks[i]) {
            blocks[i] = p;
            live_blocks++;
            return p;
        }
    return p;
}

static inline void count_free(void *p) {
    if (!p) return;
    for (int i = 0; i < MAX_BLOCKS; i++)
        if (blocks[i] == p) {
            blocks[i] = NULL;
            live_blocks--;
            free(p);
            return;
        }
    bad_frees++;
}

/* ---------------------------------------------------------------- loading */

static inline void *load_symbol(void *lib, const char *sym) {
    void *f = dlsym(lib, sym);
    if (!f) {
        fprintf(stderr, "%s: %s missing: %s\n", program_name, sym, dlerror());
        exit(2);
    }
    return f;
}

#define LOAD(api, field, sym) (*(void **)(&(api).field) = load_symbol(lib, sym))

/* Doubles compared bit for bit. */
static inline int same_bits(const double *a, const double *b, size_t n) { return !memcmp(a, b, n * sizeof *a); }

#endif
