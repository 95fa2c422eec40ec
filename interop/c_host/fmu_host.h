/*
 * What the two C hosts share (fmu_host.c): loading extracted FMI 2.0
 * co-simulation FMUs, instantiating them, setting start values, the command
 * line, and the paper's closed loop split into the exchanges around the
 * doStep calls, which each host makes its own way (host.c in its main
 * thread, threaded_host.c in one worker thread per FMU).
 */
#ifndef FMU_HOST_H
#define FMU_HOST_H

#include <limits.h>
#include <stddef.h>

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

typedef struct {
    const char *plant_dir, *reference_dir, *controller_dir;
    const char *sets[MAX_SETS];
    size_t n_sets;
    double h, stop, start;
    int global;  /* dlopen with RTLD_GLOBAL */
    int logging; /* the loggingOn argument of fmi2Instantiate */
} Options;

/* The FMUs of one run (NULL where not loaded) and the closed loop's signals. */
typedef struct {
    Fmu *plant, *reference, *controller;
    size_t n;
    double start, h;
    fmi2ValueReference p_tau[MAX_JOINTS], p_q[MAX_JOINTS], p_dq[MAX_JOINTS];
    fmi2ValueReference r_q[MAX_JOINTS], r_dq[MAX_JOINTS], r_ddq[MAX_JOINTS];
    fmi2ValueReference c_q[MAX_JOINTS], c_dq[MAX_JOINTS], c_q_ref[MAX_JOINTS], c_dq_ref[MAX_JOINTS],
        c_ddq_ref[MAX_JOINTS], c_tau[MAX_JOINTS];
    double tau[MAX_JOINTS], q[MAX_JOINTS], dq[MAX_JOINTS];
    double q_ref[MAX_JOINTS], dq_ref[MAX_JOINTS], ddq_ref[MAX_JOINTS];
} Loop;

void host_quit(int status);
void host_fail(const char *message, const char *detail);
void host_parse(int argc, char **argv, Options *options);
void fmu_check(fmi2Status status, const char *what, const Fmu *fmu);

void fmu_load(Fmu *fmu, const char *role, const char *dir, int global);
/* fmi2Instantiate, fmi2SetupExperiment and fmi2EnterInitializationMode: NULL, or the call that failed. */
const char *fmu_instantiate(Fmu *fmu, double start, int logging);
void fmu_free(Fmu *fmu); /* fmi2Terminate and fmi2FreeInstance */
void host_apply_sets(Fmu *const all[3], const Options *options);

/* Value references, the initial outputs, the CSV header and the first row. */
void loop_prepare(Loop *loop, Fmu *plant, Fmu *reference, Fmu *controller, const Options *options);
/* Before the controller's doStep: the controller gets q, dq, q_ref, dq_ref, ddq_ref. */
void loop_feed_controller(Loop *loop);
/* After it: the plant gets the controller's tau. */
void loop_pass_torque(Loop *loop);
/* After the plant's and the reference's doStep: read q, dq, q_ref and print the row of step k + 1. */
void loop_read_outputs(Loop *loop, long k);
long loop_steps(const Options *options);

#endif
