/*
 * A plain C FMI 2.0 co-simulation host for the ppc-cosim FMUs.
 *
 * It loads extracted FMUs (folders holding modelDescription.xml, binaries/
 * and resources/; it unzips nothing), instantiates them with their resources
 * URI and runs the paper's closed loop with a fixed communication step h.
 * Per step k, t = t0 + k h:
 *   controller <- plant q, dq and reference q_ref, dq_ref, ddq_ref (values at t)
 *   controller doStep(t, h); plant tau <- controller tau
 *   plant doStep(t, h); reference doStep(t, h)
 * Without a controller, the plant's tau keeps its start value (set one with
 * --set plant.tau[1]=...): an open loop under a constant torque.
 *
 * Output, CSV on stdout: time, plant.tau[i] (the torque applied over the
 * step that ended at this time; the start value in the first row),
 * plant.q[i], plant.dq[i], reference.q_ref[i] (when a reference is loaded).
 * Numbers are printed with %.17g, so they read back exactly.
 *
 * Build: gcc -std=c99 -O2 -I <fmpy>/c-code host.c -o host -ldl
 * Usage: host --plant DIR [--reference DIR] [--controller DIR] [--step H]
 *             [--stop T] [--start T0] [--global]
 *             [--set INSTANCE.NAME=VALUE]... [--quiet]
 *   INSTANCE is plant, reference or controller; NAME a Real, Integer,
 *   Boolean or String variable of that FMU (set before initialisation).
 *   --global dlopens with RTLD_GLOBAL (default RTLD_LOCAL, like most hosts).
 * Exit status 0 on success, 1 on a usage error, 2 on an FMI failure.
 */

#define _XOPEN_SOURCE 700

#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define MAX_JOINTS 64
#define MAX_SETS 64

typedef struct {
    const char *role; /* instance name: plant, reference, controller */
    char dir[PATH_MAX];
    char *xml;
    char identifier[256];
    char guid[256];
    void *library;
    fmi2Component component;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *getReal;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2DoStepTYPE *doStep;
} Fmu;

static int quiet = 0;

/* Failures end the process with _exit: after a failed fmi2Instantiate, pythonfmu 0.7.0's
   finalisation at exit (Py_Finalize from a static destructor) aborts with a corrupted heap
   ("free(): corrupted unsorted chunks", measured), which would hide the exit status. */
static void quit(int status)
{
    fflush(stdout);
    fflush(stderr);
    _exit(status);
}

static void fail(const char *message, const char *detail)
{
    fprintf(stderr, "host: %s%s%s\n", message, detail ? ": " : "", detail ? detail : "");
    quit(2);
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    if (quiet && status < fmi2Warning) return;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] %s (status %d): ", instance ? instance : "?", category ? category : "", (int)status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static char *read_file(const char *path)
{
    FILE *file = fopen(path, "rb");
    if (!file) fail("cannot open", path);
    fseek(file, 0, SEEK_END);
    long size = ftell(file);
    fseek(file, 0, SEEK_SET);
    char *text = malloc((size_t)size + 1);
    if (!text || fread(text, 1, (size_t)size, file) != (size_t)size) fail("cannot read", path);
    text[size] = '\0';
    fclose(file);
    return text;
}

/* Copy the value of attribute `name` (searched as ` name="`) found between
   start and end into out; return 0 if absent. */
static int attribute(const char *start, const char *end, const char *name, char *out, size_t size)
{
    char key[128];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *found = strstr(start, key);
    if (!found || found >= end) return 0;
    found += strlen(key);
    const char *close = strchr(found, '"');
    if (!close || close >= end) return 0;
    size_t length = (size_t)(close - found);
    if (length >= size) length = size - 1;
    memcpy(out, found, length);
    out[length] = '\0';
    return 1;
}

/* Find the ScalarVariable `name`; return its value reference and type
   ('R', 'I', 'B', 'S'), or -1 if it does not exist. */
static long find_variable(const Fmu *fmu, const char *name, char *type)
{
    const char *cursor = fmu->xml;
    char value[512];
    while ((cursor = strstr(cursor, "<ScalarVariable")) != NULL) {
        const char *tag_end = strchr(cursor, '>');
        const char *element_end = strstr(cursor, "</ScalarVariable>");
        if (!tag_end || !element_end) break;
        if (attribute(cursor, tag_end, "name", value, sizeof value) && strcmp(value, name) == 0) {
            if (!attribute(cursor, tag_end, "valueReference", value, sizeof value)) return -1;
            const char *body = tag_end;
            if (type) {
                *type = '?';
                if (strstr(body, "<Real") && strstr(body, "<Real") < element_end) *type = 'R';
                else if (strstr(body, "<Integer") && strstr(body, "<Integer") < element_end) *type = 'I';
                else if (strstr(body, "<Boolean") && strstr(body, "<Boolean") < element_end) *type = 'B';
                else if (strstr(body, "<String") && strstr(body, "<String") < element_end) *type = 'S';
            }
            return strtol(value, NULL, 10);
        }
        cursor = element_end;
    }
    return -1;
}

/* The value references of name[1], name[2], ...; return how many exist. */
static size_t vector_references(const Fmu *fmu, const char *name, fmi2ValueReference *vr)
{
    size_t count = 0;
    char element[256];
    for (;;) {
        snprintf(element, sizeof element, "%s[%zu]", name, count + 1);
        long reference = find_variable(fmu, element, NULL);
        if (reference < 0) break;
        if (count == MAX_JOINTS) fail("too many elements in", name);
        vr[count++] = (fmi2ValueReference)reference;
    }
    return count;
}

static void *symbol(Fmu *fmu, const char *name)
{
    void *address = dlsym(fmu->library, name);
    if (!address) fail("missing FMI function", name);
    return address;
}

static void load(Fmu *fmu, const char *role, const char *dir, int global)
{
    char path[PATH_MAX + 300];
    fmu->role = role;
    if (!realpath(dir, fmu->dir)) fail("no such FMU folder", dir);
    snprintf(path, sizeof path, "%s/modelDescription.xml", fmu->dir);
    fmu->xml = read_file(path);
    const char *root = strstr(fmu->xml, "<fmiModelDescription");
    const char *cosim = strstr(fmu->xml, "<CoSimulation");
    if (!root || !cosim) fail("not an FMI 2.0 co-simulation model description", path);
    if (!attribute(root, strchr(root, '>'), "guid", fmu->guid, sizeof fmu->guid)) fail("no guid in", path);
    if (!attribute(cosim, strchr(cosim, '>'), "modelIdentifier", fmu->identifier, sizeof fmu->identifier))
        fail("no modelIdentifier in", path);
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", fmu->dir, fmu->identifier);
    fmu->library = dlopen(path, RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL));
    if (!fmu->library) fail("dlopen failed", dlerror());
    fmu->instantiate = symbol(fmu, "fmi2Instantiate");
    fmu->freeInstance = symbol(fmu, "fmi2FreeInstance");
    fmu->setupExperiment = symbol(fmu, "fmi2SetupExperiment");
    fmu->enterInitializationMode = symbol(fmu, "fmi2EnterInitializationMode");
    fmu->exitInitializationMode = symbol(fmu, "fmi2ExitInitializationMode");
    fmu->terminate = symbol(fmu, "fmi2Terminate");
    fmu->getReal = symbol(fmu, "fmi2GetReal");
    fmu->setReal = symbol(fmu, "fmi2SetReal");
    fmu->setInteger = symbol(fmu, "fmi2SetInteger");
    fmu->setBoolean = symbol(fmu, "fmi2SetBoolean");
    fmu->setString = symbol(fmu, "fmi2SetString");
    fmu->doStep = symbol(fmu, "fmi2DoStep");
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void instantiate(Fmu *fmu, double start)
{
    char uri[PATH_MAX + 32];
    snprintf(uri, sizeof uri, "file://%s/resources", fmu->dir);
    fmu->component = fmu->instantiate(fmu->role, fmi2CoSimulation, fmu->guid, uri, &callbacks, fmi2False,
                                      fmi2True);
    if (!fmu->component) fail("fmi2Instantiate failed for", fmu->role);
    if (fmu->setupExperiment(fmu->component, fmi2False, 0.0, start, fmi2False, 0.0) > fmi2Warning)
        fail("fmi2SetupExperiment failed for", fmu->role);
    if (fmu->enterInitializationMode(fmu->component) > fmi2Warning)
        fail("fmi2EnterInitializationMode failed for", fmu->role);
}

static void check(fmi2Status status, const char *what, const Fmu *fmu)
{
    if (status > fmi2Warning) {
        fprintf(stderr, "host: %s failed for %s (status %d)\n", what, fmu->role, (int)status);
        quit(2);
    }
}

static void set_start(Fmu *fmu, const char *name, const char *text)
{
    char type;
    long reference = find_variable(fmu, name, &type);
    if (reference < 0) {
        fprintf(stderr, "host: %s has no variable %s\n", fmu->identifier, name);
        quit(1);
    }
    fmi2ValueReference vr = (fmi2ValueReference)reference;
    fmi2Status status;
    if (type == 'R') {
        fmi2Real value = strtod(text, NULL);
        status = fmu->setReal(fmu->component, &vr, 1, &value);
    } else if (type == 'I') {
        fmi2Integer value = (fmi2Integer)strtol(text, NULL, 10);
        status = fmu->setInteger(fmu->component, &vr, 1, &value);
    } else if (type == 'B') {
        fmi2Boolean value = (strcmp(text, "true") == 0 || strcmp(text, "1") == 0) ? fmi2True : fmi2False;
        status = fmu->setBoolean(fmu->component, &vr, 1, &value);
    } else {
        fmi2String value = text;
        status = fmu->setString(fmu->component, &vr, 1, &value);
    }
    check(status, "setting a start value", fmu);
}

static void usage(void)
{
    fprintf(stderr,
            "usage: host --plant DIR [--reference DIR] [--controller DIR] [--step H] [--stop T]\n"
            "            [--start T0] [--global] [--quiet] [--set INSTANCE.NAME=VALUE]...\n");
    quit(1);
}

static void print_row(double time, const double *tau, const double *q, const double *dq, const double *q_ref,
                      size_t n, int with_reference)
{
    printf("%.17g", time);
    for (size_t i = 0; i < n; i++) printf(",%.17g", tau[i]);
    for (size_t i = 0; i < n; i++) printf(",%.17g", q[i]);
    for (size_t i = 0; i < n; i++) printf(",%.17g", dq[i]);
    if (with_reference)
        for (size_t i = 0; i < n; i++) printf(",%.17g", q_ref[i]);
    putchar('\n');
}

int main(int argc, char **argv)
{
    const char *plant_dir = NULL, *reference_dir = NULL, *controller_dir = NULL;
    const char *sets[MAX_SETS];
    size_t n_sets = 0;
    double h = 1e-3, stop = 1.0, start = 0.0;
    int global = 0;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        const char *value = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(arg, "--global") == 0) { global = 1; continue; }
        if (strcmp(arg, "--quiet") == 0) { quiet = 1; continue; }
        if (!value) usage();
        if (strcmp(arg, "--plant") == 0) plant_dir = value;
        else if (strcmp(arg, "--reference") == 0) reference_dir = value;
        else if (strcmp(arg, "--controller") == 0) controller_dir = value;
        else if (strcmp(arg, "--step") == 0) h = strtod(value, NULL);
        else if (strcmp(arg, "--stop") == 0) stop = strtod(value, NULL);
        else if (strcmp(arg, "--start") == 0) start = strtod(value, NULL);
        else if (strcmp(arg, "--set") == 0 && n_sets < MAX_SETS) sets[n_sets++] = value;
        else usage();
        i++;
    }
    if (!plant_dir || !(h > 0.0) || (controller_dir && !reference_dir)) usage();

    Fmu plant = {0}, reference = {0}, controller = {0};
    load(&plant, "plant", plant_dir, global);
    if (reference_dir) load(&reference, "reference", reference_dir, global);
    if (controller_dir) load(&controller, "controller", controller_dir, global);
    Fmu *all[3] = {&plant, reference_dir ? &reference : NULL, controller_dir ? &controller : NULL};

    for (int k = 0; k < 3; k++)
        if (all[k]) instantiate(all[k], start);
    for (size_t s = 0; s < n_sets; s++) {
        char instance[64], name[256];
        const char *dot = strchr(sets[s], '.'), *equals = strchr(sets[s], '=');
        if (!dot || !equals || equals < dot || (size_t)(dot - sets[s]) >= sizeof instance) usage();
        memcpy(instance, sets[s], (size_t)(dot - sets[s]));
        instance[dot - sets[s]] = '\0';
        snprintf(name, sizeof name, "%.*s", (int)(equals - dot - 1), dot + 1);
        Fmu *target = NULL;
        for (int k = 0; k < 3; k++)
            if (all[k] && strcmp(all[k]->role, instance) == 0) target = all[k];
        if (!target) usage();
        set_start(target, name, equals + 1);
    }
    for (int k = 0; k < 3; k++)
        if (all[k]) check(all[k]->exitInitializationMode(all[k]->component), "fmi2ExitInitializationMode", all[k]);

    fmi2ValueReference p_tau[MAX_JOINTS], p_q[MAX_JOINTS], p_dq[MAX_JOINTS];
    fmi2ValueReference r_q[MAX_JOINTS], r_dq[MAX_JOINTS], r_ddq[MAX_JOINTS];
    fmi2ValueReference c_q[MAX_JOINTS], c_dq[MAX_JOINTS], c_q_ref[MAX_JOINTS], c_dq_ref[MAX_JOINTS],
        c_ddq_ref[MAX_JOINTS], c_tau[MAX_JOINTS];
    size_t n = vector_references(&plant, "q", p_q);
    if (n == 0 || vector_references(&plant, "dq", p_dq) != n || vector_references(&plant, "tau", p_tau) != n)
        fail("the plant lacks q[i], dq[i] or tau[i]", plant.identifier);
    if (reference_dir && (vector_references(&reference, "q_ref", r_q) != n ||
                          vector_references(&reference, "dq_ref", r_dq) != n ||
                          vector_references(&reference, "ddq_ref", r_ddq) != n))
        fail("the reference's size differs from the plant's", reference.identifier);
    if (controller_dir && (vector_references(&controller, "q", c_q) != n ||
                           vector_references(&controller, "dq", c_dq) != n ||
                           vector_references(&controller, "q_ref", c_q_ref) != n ||
                           vector_references(&controller, "dq_ref", c_dq_ref) != n ||
                           vector_references(&controller, "ddq_ref", c_ddq_ref) != n ||
                           vector_references(&controller, "tau", c_tau) != n))
        fail("the controller's inputs or outputs do not match the plant", controller.identifier);

    double tau[MAX_JOINTS], q[MAX_JOINTS], dq[MAX_JOINTS];
    double q_ref[MAX_JOINTS] = {0}, dq_ref[MAX_JOINTS], ddq_ref[MAX_JOINTS];

    printf("time");
    for (size_t i = 0; i < n; i++) printf(",plant.tau[%zu]", i + 1);
    for (size_t i = 0; i < n; i++) printf(",plant.q[%zu]", i + 1);
    for (size_t i = 0; i < n; i++) printf(",plant.dq[%zu]", i + 1);
    if (reference_dir)
        for (size_t i = 0; i < n; i++) printf(",reference.q_ref[%zu]", i + 1);
    putchar('\n');

    check(plant.getReal(plant.component, p_tau, n, tau), "fmi2GetReal", &plant);
    check(plant.getReal(plant.component, p_q, n, q), "fmi2GetReal", &plant);
    check(plant.getReal(plant.component, p_dq, n, dq), "fmi2GetReal", &plant);
    if (reference_dir) check(reference.getReal(reference.component, r_q, n, q_ref), "fmi2GetReal", &reference);
    print_row(start, tau, q, dq, q_ref, n, reference_dir != NULL);

    long steps = (long)((stop - start) / h + 0.5);
    for (long k = 0; k < steps; k++) {
        double t = start + (double)k * h;
        if (controller_dir) {
            check(reference.getReal(reference.component, r_dq, n, dq_ref), "fmi2GetReal", &reference);
            check(reference.getReal(reference.component, r_ddq, n, ddq_ref), "fmi2GetReal", &reference);
            check(controller.setReal(controller.component, c_q, n, q), "fmi2SetReal", &controller);
            check(controller.setReal(controller.component, c_dq, n, dq), "fmi2SetReal", &controller);
            check(controller.setReal(controller.component, c_q_ref, n, q_ref), "fmi2SetReal", &controller);
            check(controller.setReal(controller.component, c_dq_ref, n, dq_ref), "fmi2SetReal", &controller);
            check(controller.setReal(controller.component, c_ddq_ref, n, ddq_ref), "fmi2SetReal", &controller);
            check(controller.doStep(controller.component, t, h, fmi2True), "fmi2DoStep", &controller);
            check(controller.getReal(controller.component, c_tau, n, tau), "fmi2GetReal", &controller);
            check(plant.setReal(plant.component, p_tau, n, tau), "fmi2SetReal", &plant);
        }
        check(plant.doStep(plant.component, t, h, fmi2True), "fmi2DoStep", &plant);
        if (reference_dir) check(reference.doStep(reference.component, t, h, fmi2True), "fmi2DoStep", &reference);
        check(plant.getReal(plant.component, p_q, n, q), "fmi2GetReal", &plant);
        check(plant.getReal(plant.component, p_dq, n, dq), "fmi2GetReal", &plant);
        if (reference_dir) check(reference.getReal(reference.component, r_q, n, q_ref), "fmi2GetReal", &reference);
        print_row(start + (double)(k + 1) * h, tau, q, dq, q_ref, n, reference_dir != NULL);
    }

    for (int k = 2; k >= 0; k--)
        if (all[k]) {
            all[k]->terminate(all[k]->component);
            all[k]->freeInstance(all[k]->component);
        }
    fflush(stdout);
    /* The libraries are not dlclose'd: the embedded Python interpreter they share
       is finalised by pythonfmu when the process exits. */
    for (int k = 0; k < 3; k++)
        if (all[k]) free(all[k]->xml);
    return 0;
}
