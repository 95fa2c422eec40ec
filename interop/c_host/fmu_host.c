/*
 * The shared part of the C hosts (see fmu_host.h, host.c, threaded_host.c).
 *
 * Command line: --plant DIR [--reference DIR] [--controller DIR] [--step H]
 *   [--stop T] [--start T0] [--global] [--quiet] [--logging-off]
 *   [--set INSTANCE.NAME=VALUE]...
 *   INSTANCE is plant, reference or controller; NAME a Real, Integer,
 *   Boolean or String variable of that FMU (set before initialisation).
 *   --global dlopens with RTLD_GLOBAL (default RTLD_LOCAL, like most hosts);
 *   --logging-off instantiates with loggingOn = false (the FMUs then log nothing).
 * Output, CSV on stdout: time, plant.tau[i] (the torque applied over the
 * step that ended at this time; the start value in the first row),
 * plant.q[i], plant.dq[i], reference.q_ref[i] (when a reference is loaded),
 * printed with %.17g, so they read back exactly.
 * Exit status 0 on success, 1 on a usage error, 2 on an FMI failure; the hosts
 * leave through exit (or return from main), so the FMUs' exit handlers run.
 */

#define _XOPEN_SOURCE 700

#include "fmu_host.h"

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int quiet = 0;

void host_quit(int status)
{
    fflush(stdout);
    fflush(stderr);
    exit(status);
}

void host_fail(const char *message, const char *detail)
{
    fprintf(stderr, "host: %s%s%s\n", message, detail ? ": " : "", detail ? detail : "");
    host_quit(2);
}

void fmu_check(fmi2Status status, const char *what, const Fmu *fmu)
{
    if (status > fmi2Warning) {
        fprintf(stderr, "host: %s failed for %s (status %d)\n", what, fmu->role, (int)status);
        host_quit(2);
    }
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

static void usage(void)
{
    fprintf(stderr,
            "usage: host --plant DIR [--reference DIR] [--controller DIR] [--step H] [--stop T]\n"
            "            [--start T0] [--global] [--quiet] [--logging-off] [--set INSTANCE.NAME=VALUE]...\n");
    host_quit(1);
}

void host_parse(int argc, char **argv, Options *o)
{
    memset(o, 0, sizeof *o);
    o->h = 1e-3;
    o->stop = 1.0;
    o->logging = 1;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        const char *value = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(arg, "--global") == 0) { o->global = 1; continue; }
        if (strcmp(arg, "--quiet") == 0) { quiet = 1; continue; }
        if (strcmp(arg, "--logging-off") == 0) { o->logging = 0; continue; }
        if (!value) usage();
        if (strcmp(arg, "--plant") == 0) o->plant_dir = value;
        else if (strcmp(arg, "--reference") == 0) o->reference_dir = value;
        else if (strcmp(arg, "--controller") == 0) o->controller_dir = value;
        else if (strcmp(arg, "--step") == 0) o->h = strtod(value, NULL);
        else if (strcmp(arg, "--stop") == 0) o->stop = strtod(value, NULL);
        else if (strcmp(arg, "--start") == 0) o->start = strtod(value, NULL);
        else if (strcmp(arg, "--set") == 0 && o->n_sets < MAX_SETS) o->sets[o->n_sets++] = value;
        else usage();
        i++;
    }
    if (!o->plant_dir || !(o->h > 0.0) || (o->controller_dir && !o->reference_dir)) usage();
}

static char *read_file(const char *path)
{
    FILE *file = fopen(path, "rb");
    if (!file) host_fail("cannot open", path);
    fseek(file, 0, SEEK_END);
    long size = ftell(file);
    fseek(file, 0, SEEK_SET);
    char *text = malloc((size_t)size + 1);
    if (!text || fread(text, 1, (size_t)size, file) != (size_t)size) host_fail("cannot read", path);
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
        if (count == MAX_JOINTS) host_fail("too many elements in", name);
        vr[count++] = (fmi2ValueReference)reference;
    }
    return count;
}

static void *symbol(Fmu *fmu, const char *name)
{
    void *address = dlsym(fmu->library, name);
    if (!address) host_fail("missing FMI function", name);
    return address;
}

void fmu_load(Fmu *fmu, const char *role, const char *dir, int global)
{
    char path[PATH_MAX + 300];
    fmu->role = role;
    if (!realpath(dir, fmu->dir)) host_fail("no such FMU folder", dir);
    snprintf(path, sizeof path, "%s/modelDescription.xml", fmu->dir);
    fmu->xml = read_file(path);
    const char *root = strstr(fmu->xml, "<fmiModelDescription");
    const char *cosim = strstr(fmu->xml, "<CoSimulation");
    if (!root || !cosim) host_fail("not an FMI 2.0 co-simulation model description", path);
    if (!attribute(root, strchr(root, '>'), "guid", fmu->guid, sizeof fmu->guid)) host_fail("no guid in", path);
    if (!attribute(cosim, strchr(cosim, '>'), "modelIdentifier", fmu->identifier, sizeof fmu->identifier))
        host_fail("no modelIdentifier in", path);
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", fmu->dir, fmu->identifier);
    fmu->library = dlopen(path, RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL));
    if (!fmu->library) host_fail("dlopen failed", dlerror());
#define LOAD(field, name) fmu->field = symbol(fmu, "fmi2" #name)
    LOAD(instantiate, Instantiate); LOAD(freeInstance, FreeInstance); LOAD(terminate, Terminate);
    LOAD(setupExperiment, SetupExperiment); LOAD(enterInitializationMode, EnterInitializationMode);
    LOAD(exitInitializationMode, ExitInitializationMode); LOAD(doStep, DoStep);
    LOAD(getReal, GetReal); LOAD(setReal, SetReal); LOAD(setInteger, SetInteger);
    LOAD(setBoolean, SetBoolean); LOAD(setString, SetString);
#undef LOAD
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

const char *fmu_instantiate(Fmu *fmu, double start, int logging)
{
    char uri[PATH_MAX + 32];
    snprintf(uri, sizeof uri, "file://%s/resources", fmu->dir);
    fmu->component = fmu->instantiate(fmu->role, fmi2CoSimulation, fmu->guid, uri, &callbacks, fmi2False,
                                      logging ? fmi2True : fmi2False);
    if (!fmu->component) return "fmi2Instantiate failed for";
    if (fmu->setupExperiment(fmu->component, fmi2False, 0.0, start, fmi2False, 0.0) > fmi2Warning)
        return "fmi2SetupExperiment failed for";
    if (fmu->enterInitializationMode(fmu->component) > fmi2Warning) return "fmi2EnterInitializationMode failed for";
    return NULL;
}

void fmu_free(Fmu *fmu)
{
    fmu->terminate(fmu->component);
    fmu->freeInstance(fmu->component);
    fmu->component = NULL;
    free(fmu->xml);
    fmu->xml = NULL;
}

static void set_start(Fmu *fmu, const char *name, const char *text)
{
    char type;
    long reference = find_variable(fmu, name, &type);
    if (reference < 0) {
        fprintf(stderr, "host: %s has no variable %s\n", fmu->identifier, name);
        host_quit(1);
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
    fmu_check(status, "setting a start value", fmu);
}

void host_apply_sets(Fmu *const all[3], const Options *o)
{
    for (size_t s = 0; s < o->n_sets; s++) {
        char instance[64], name[256];
        const char *dot = strchr(o->sets[s], '.'), *equals = strchr(o->sets[s], '=');
        if (!dot || !equals || equals < dot || (size_t)(dot - o->sets[s]) >= sizeof instance) usage();
        memcpy(instance, o->sets[s], (size_t)(dot - o->sets[s]));
        instance[dot - o->sets[s]] = '\0';
        snprintf(name, sizeof name, "%.*s", (int)(equals - dot - 1), dot + 1);
        Fmu *target = NULL;
        for (int k = 0; k < 3; k++)
            if (all[k] && strcmp(all[k]->role, instance) == 0) target = all[k];
        if (!target) usage();
        set_start(target, name, equals + 1);
    }
}

static void print_row(const Loop *loop, double time)
{
    printf("%.17g", time);
    for (size_t i = 0; i < loop->n; i++) printf(",%.17g", loop->tau[i]);
    for (size_t i = 0; i < loop->n; i++) printf(",%.17g", loop->q[i]);
    for (size_t i = 0; i < loop->n; i++) printf(",%.17g", loop->dq[i]);
    if (loop->reference)
        for (size_t i = 0; i < loop->n; i++) printf(",%.17g", loop->q_ref[i]);
    putchar('\n');
}

static void read_plant_and_reference(Loop *loop)
{
    fmu_check(loop->plant->getReal(loop->plant->component, loop->p_q, loop->n, loop->q), "fmi2GetReal", loop->plant);
    fmu_check(loop->plant->getReal(loop->plant->component, loop->p_dq, loop->n, loop->dq), "fmi2GetReal",
              loop->plant);
    if (loop->reference)
        fmu_check(loop->reference->getReal(loop->reference->component, loop->r_q, loop->n, loop->q_ref),
                  "fmi2GetReal", loop->reference);
}

void loop_prepare(Loop *loop, Fmu *plant, Fmu *reference, Fmu *controller, const Options *o)
{
    memset(loop, 0, sizeof *loop);
    loop->plant = plant;
    loop->reference = reference;
    loop->controller = controller;
    loop->start = o->start;
    loop->h = o->h;
    size_t n = loop->n = vector_references(plant, "q", loop->p_q);
    if (n == 0 || vector_references(plant, "dq", loop->p_dq) != n || vector_references(plant, "tau", loop->p_tau) != n)
        host_fail("the plant lacks q[i], dq[i] or tau[i]", plant->identifier);
    if (reference && (vector_references(reference, "q_ref", loop->r_q) != n ||
                      vector_references(reference, "dq_ref", loop->r_dq) != n ||
                      vector_references(reference, "ddq_ref", loop->r_ddq) != n))
        host_fail("the reference's size differs from the plant's", reference->identifier);
    if (controller && (vector_references(controller, "q", loop->c_q) != n ||
                       vector_references(controller, "dq", loop->c_dq) != n ||
                       vector_references(controller, "q_ref", loop->c_q_ref) != n ||
                       vector_references(controller, "dq_ref", loop->c_dq_ref) != n ||
                       vector_references(controller, "ddq_ref", loop->c_ddq_ref) != n ||
                       vector_references(controller, "tau", loop->c_tau) != n))
        host_fail("the controller's inputs or outputs do not match the plant", controller->identifier);

    printf("time");
    for (size_t i = 0; i < n; i++) printf(",plant.tau[%zu]", i + 1);
    for (size_t i = 0; i < n; i++) printf(",plant.q[%zu]", i + 1);
    for (size_t i = 0; i < n; i++) printf(",plant.dq[%zu]", i + 1);
    if (reference)
        for (size_t i = 0; i < n; i++) printf(",reference.q_ref[%zu]", i + 1);
    putchar('\n');
    fmu_check(plant->getReal(plant->component, loop->p_tau, n, loop->tau), "fmi2GetReal", plant);
    read_plant_and_reference(loop);
    print_row(loop, o->start);
}

void loop_feed_controller(Loop *loop)
{
    Fmu *r = loop->reference, *c = loop->controller;
    size_t n = loop->n;
    fmu_check(r->getReal(r->component, loop->r_dq, n, loop->dq_ref), "fmi2GetReal", r);
    fmu_check(r->getReal(r->component, loop->r_ddq, n, loop->ddq_ref), "fmi2GetReal", r);
    fmu_check(c->setReal(c->component, loop->c_q, n, loop->q), "fmi2SetReal", c);
    fmu_check(c->setReal(c->component, loop->c_dq, n, loop->dq), "fmi2SetReal", c);
    fmu_check(c->setReal(c->component, loop->c_q_ref, n, loop->q_ref), "fmi2SetReal", c);
    fmu_check(c->setReal(c->component, loop->c_dq_ref, n, loop->dq_ref), "fmi2SetReal", c);
    fmu_check(c->setReal(c->component, loop->c_ddq_ref, n, loop->ddq_ref), "fmi2SetReal", c);
}

void loop_pass_torque(Loop *loop)
{
    Fmu *c = loop->controller, *p = loop->plant;
    fmu_check(c->getReal(c->component, loop->c_tau, loop->n, loop->tau), "fmi2GetReal", c);
    fmu_check(p->setReal(p->component, loop->p_tau, loop->n, loop->tau), "fmi2SetReal", p);
}

void loop_read_outputs(Loop *loop, long k)
{
    read_plant_and_reference(loop);
    print_row(loop, loop->start + (double)(k + 1) * loop->h);
}

long loop_steps(const Options *o)
{
    return (long)((o->stop - o->start) / o->h + 0.5);
}
