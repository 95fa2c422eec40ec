/*
 * The C host of host.c with one worker thread per FMU, as a C or C++
 * co-simulation engine that steps FMUs in a thread pool does.
 *
 * Each FMU's worker thread makes that FMU's fmi2Instantiate (with
 * setupExperiment and enterInitializationMode), its fmi2DoStep calls and its
 * fmi2Terminate/fmi2FreeInstance; the main thread sets start values, ends
 * initialisation and moves the signals between the steps (FMI 2.0 allows
 * calls from any thread, one at a time per instance). The instances are
 * created one after the other (pythonfmu's binary starts the interpreter
 * without a lock shared between FMUs), the plant and the reference step at the
 * same time, the three instances are freed at the same time, the workers
 * are joined and main returns: the exit handlers finalise the FMUs' libraries.
 * The loop, the command line and the CSV are host.c's, so the rows are
 * identical to host.c's.
 *
 * Build: gcc -std=c99 -O2 -pthread -I <fmpy>/c-code threaded_host.c fmu_host.c -o threaded_host -ldl
 */

#define _XOPEN_SOURCE 700

#include "fmu_host.h"

#include <pthread.h>
#include <stdio.h>

typedef enum { IDLE, INSTANTIATE, STEP, FREE, QUIT } Command;

typedef struct {
    Fmu *fmu;
    pthread_t thread;
    pthread_mutex_t mutex;
    pthread_cond_t changed;
    Command command; /* set by the main thread, back to IDLE when the worker is done */
    double start, t, h;
    int logging;
    const char *failed; /* INSTANTIATE: NULL or the call that failed */
    fmi2Status status;  /* STEP */
} Worker;

static void *work(void *arg)
{
    Worker *w = arg;
    pthread_mutex_lock(&w->mutex);
    for (;;) {
        while (w->command == IDLE) pthread_cond_wait(&w->changed, &w->mutex);
        Command command = w->command;
        if (command == QUIT) break;
        pthread_mutex_unlock(&w->mutex);
        if (command == INSTANTIATE) w->failed = fmu_instantiate(w->fmu, w->start, w->logging);
        else if (command == STEP) w->status = w->fmu->doStep(w->fmu->component, w->t, w->h, fmi2True);
        else fmu_free(w->fmu);
        pthread_mutex_lock(&w->mutex);
        w->command = IDLE;
        pthread_cond_broadcast(&w->changed);
    }
    w->command = IDLE;
    pthread_mutex_unlock(&w->mutex);
    return NULL;
}

static void post(Worker *w, Command command)
{
    pthread_mutex_lock(&w->mutex);
    w->command = command;
    pthread_cond_broadcast(&w->changed);
    pthread_mutex_unlock(&w->mutex);
}

static void await(Worker *w)
{
    pthread_mutex_lock(&w->mutex);
    while (w->command != IDLE) pthread_cond_wait(&w->changed, &w->mutex);
    pthread_mutex_unlock(&w->mutex);
}

static void start_worker(Worker *w, Fmu *fmu, const Options *o)
{
    w->fmu = fmu;
    w->command = IDLE;
    w->start = o->start;
    w->h = o->h;
    w->logging = o->logging;
    pthread_mutex_init(&w->mutex, NULL);
    pthread_cond_init(&w->changed, NULL);
    if (pthread_create(&w->thread, NULL, work, w) != 0) host_fail("cannot start a worker thread for", fmu->role);
}

static void step(Worker *w, double t)
{
    w->t = t;
    post(w, STEP);
}

int main(int argc, char **argv)
{
    Options o;
    host_parse(argc, argv, &o);
    Fmu fmus[3] = {{0}, {0}, {0}};
    const char *roles[3] = {"plant", "reference", "controller"};
    const char *dirs[3] = {o.plant_dir, o.reference_dir, o.controller_dir};
    Fmu *all[3] = {NULL, NULL, NULL};
    Worker workers[3];
    for (int k = 0; k < 3; k++)
        if (dirs[k]) {
            all[k] = &fmus[k];
            fmu_load(all[k], roles[k], dirs[k], o.global);
            start_worker(&workers[k], all[k], &o);
        }
    for (int k = 0; k < 3; k++)
        if (all[k]) {
            post(&workers[k], INSTANTIATE);
            await(&workers[k]);
            if (workers[k].failed) host_fail(workers[k].failed, all[k]->role);
        }
    host_apply_sets(all, &o);
    for (int k = 0; k < 3; k++)
        if (all[k]) fmu_check(all[k]->exitInitializationMode(all[k]->component), "fmi2ExitInitializationMode", all[k]);

    Loop loop;
    loop_prepare(&loop, all[0], all[1], all[2], &o);
    long steps = loop_steps(&o);
    for (long k = 0; k < steps; k++) {
        double t = o.start + (double)k * o.h;
        if (all[2]) {
            loop_feed_controller(&loop);
            step(&workers[2], t);
            await(&workers[2]);
            fmu_check(workers[2].status, "fmi2DoStep", all[2]);
            loop_pass_torque(&loop);
        }
        for (int j = 0; j < 2; j++)
            if (all[j]) step(&workers[j], t);
        for (int j = 0; j < 2; j++)
            if (all[j]) {
                await(&workers[j]);
                fmu_check(workers[j].status, "fmi2DoStep", all[j]);
            }
        loop_read_outputs(&loop, k);
    }

    for (int k = 0; k < 3; k++)
        if (all[k]) post(&workers[k], FREE);
    for (int k = 0; k < 3; k++)
        if (all[k]) {
            await(&workers[k]);
            post(&workers[k], QUIT);
            pthread_join(workers[k].thread, NULL);
        }
    fflush(stdout);
    return 0;
}
