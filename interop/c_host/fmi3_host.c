/*
 * A minimal FMI 3.0 co-simulation host in C, for the FMI 3.0 FMUs of ppc-cosim build --fmi 3.
 *
 * Command line: DIR MODEL TOKEN VR COUNT STEPS [--global]
 *   DIR the extracted FMU, MODEL its model identifier, TOKEN its instantiationToken,
 *   VR and COUNT the value reference and element count of one Float64 variable;
 *   the host steps the FMU STEPS times from t = 0 by h = 1e-3 (no inputs set).
 *   --global dlopens with RTLD_GLOBAL (default RTLD_LOCAL, like most hosts).
 * Output on stdout: the COUNT values after the last step, comma-separated, %.17g.
 * Exit status 0 on success, 1 on a usage error, 2 on an FMI failure; the host
 * returns from main, so the FMU's exit handlers run.
 */

#define _XOPEN_SOURCE 700

#include "fmi3Functions.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    if (status >= fmi3Warning)
        fprintf(stderr, "[fmu] %s (status %d): %s\n", category ? category : "", (int)status, message);
}

static void *symbol(void *library, const char *name)
{
    void *found = dlsym(library, name);
    if (!found) {
        fprintf(stderr, "host: missing %s: %s\n", name, dlerror());
        exit(2);
    }
    return found;
}

static void check(fmi3Status status, const char *what)
{
    if (status > fmi3Warning) {
        fprintf(stderr, "host: %s failed (status %d)\n", what, (int)status);
        exit(2);
    }
}

int main(int argc, char **argv)
{
    if (argc < 7) {
        fprintf(stderr, "usage: fmi3_host DIR MODEL TOKEN VR COUNT STEPS [--global]\n");
        return 1;
    }
    const char *dir = argv[1], *model = argv[2], *token = argv[3];
    fmi3ValueReference vr = (fmi3ValueReference)strtoul(argv[4], NULL, 10);
    size_t count = strtoul(argv[5], NULL, 10);
    long steps = strtol(argv[6], NULL, 10);
    int mode = (argc > 7 && strcmp(argv[7], "--global") == 0) ? RTLD_GLOBAL : RTLD_LOCAL;

    char path[4096], resources[4096];
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", dir, model);
    snprintf(resources, sizeof resources, "%s/resources/", dir);
    void *library = dlopen(path, RTLD_NOW | mode);
    if (!library) {
        fprintf(stderr, "host: dlopen failed: %s\n", dlerror());
        return 2;
    }
    fmi3InstantiateCoSimulationTYPE *instantiate = symbol(library, "fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE *enter = symbol(library, "fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE *leave = symbol(library, "fmi3ExitInitializationMode");
    fmi3DoStepTYPE *do_step = symbol(library, "fmi3DoStep");
    fmi3GetFloat64TYPE *get_float64 = symbol(library, "fmi3GetFloat64");
    fmi3TerminateTYPE *terminate = symbol(library, "fmi3Terminate");
    fmi3FreeInstanceTYPE *free_instance = symbol(library, "fmi3FreeInstance");

    fmi3Instance instance = instantiate("fmu", token, resources, fmi3False, fmi3True, fmi3False, fmi3False,
                                        NULL, 0, NULL, logger, NULL);
    if (!instance) {
        fprintf(stderr, "host: fmi3InstantiateCoSimulation returned NULL\n");
        return 2;
    }
    check(enter(instance, fmi3False, 0.0, 0.0, fmi3False, 0.0), "fmi3EnterInitializationMode");
    check(leave(instance), "fmi3ExitInitializationMode");
    const double h = 1e-3;
    for (long k = 0; k < steps; k++) {
        fmi3Boolean event = fmi3False, stop = fmi3False, early = fmi3False;
        fmi3Float64 last = 0.0;
        check(do_step(instance, (double)k * h, h, fmi3True, &event, &stop, &early, &last), "fmi3DoStep");
    }
    double *values = calloc(count, sizeof *values);
    check(get_float64(instance, &vr, 1, values, count), "fmi3GetFloat64");
    for (size_t i = 0; i < count; i++)
        printf(i ? ",%.17g" : "%.17g", values[i]);
    printf("\n");
    free(values);
    check(terminate(instance), "fmi3Terminate");
    free_instance(instance);
    return 0;
}
