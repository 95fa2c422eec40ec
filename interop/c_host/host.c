/*
 * A plain C FMI 2.0 co-simulation host for the ppc-cosim FMUs.
 *
 * It loads extracted FMUs (folders holding modelDescription.xml, binaries/
 * and resources/; it unzips nothing), instantiates them with their resources
 * URI and runs the paper's closed loop with a fixed communication step h,
 * every FMI call from the main thread. Per step k, t = t0 + k h:
 *   controller <- plant q, dq and reference q_ref, dq_ref, ddq_ref (values at t)
 *   controller doStep(t, h); plant tau <- controller tau
 *   plant doStep(t, h); reference doStep(t, h)
 * Without a controller, the plant's tau keeps its start value (set one with
 * --set plant.tau[1]=...): an open loop under a constant torque.
 * Command line, output and exit status: fmu_host.c. After the loop every
 * instance is terminated and freed and main returns: the FMUs' libraries stay
 * loaded and are finalised by the exit handlers.
 *
 * Build: gcc -std=c99 -O2 -I <fmpy>/c-code host.c fmu_host.c -o host -ldl
 */

#include "fmu_host.h"

#include <stdio.h>

int main(int argc, char **argv)
{
    Options o;
    host_parse(argc, argv, &o);
    Fmu plant = {0}, reference = {0}, controller = {0};
    fmu_load(&plant, "plant", o.plant_dir, o.global);
    if (o.reference_dir) fmu_load(&reference, "reference", o.reference_dir, o.global);
    if (o.controller_dir) fmu_load(&controller, "controller", o.controller_dir, o.global);
    Fmu *const all[3] = {&plant, o.reference_dir ? &reference : NULL, o.controller_dir ? &controller : NULL};

    for (int k = 0; k < 3; k++) {
        const char *failed = all[k] ? fmu_instantiate(all[k], o.start, o.logging) : NULL;
        if (failed) host_fail(failed, all[k]->role);
    }
    host_apply_sets(all, &o);
    for (int k = 0; k < 3; k++)
        if (all[k]) fmu_check(all[k]->exitInitializationMode(all[k]->component), "fmi2ExitInitializationMode", all[k]);

    Loop loop;
    loop_prepare(&loop, &plant, all[1], all[2], &o);
    long steps = loop_steps(&o);
    for (long k = 0; k < steps; k++) {
        double t = o.start + (double)k * o.h;
        if (all[2]) {
            loop_feed_controller(&loop);
            fmu_check(controller.doStep(controller.component, t, o.h, fmi2True), "fmi2DoStep", &controller);
            loop_pass_torque(&loop);
        }
        fmu_check(plant.doStep(plant.component, t, o.h, fmi2True), "fmi2DoStep", &plant);
        if (all[1]) fmu_check(reference.doStep(reference.component, t, o.h, fmi2True), "fmi2DoStep", &reference);
        loop_read_outputs(&loop, k);
    }

    for (int k = 2; k >= 0; k--)
        if (all[k]) fmu_free(all[k]);
    fflush(stdout);
    return 0;
}
