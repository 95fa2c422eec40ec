"""A failing FMU says why on stderr, since pythonfmu drops its log when the host's loggingOn is false."""

import os
import subprocess
import sys
import textwrap

HOST = textwrap.dedent(
    """
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path, switch = sys.argv[1], sys.argv[2]
    if switch != "unset":
        import os
        os.environ["PPC_COSIM_FMU_STDERR"] = switch
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ctrl")
    fmu.instantiate(loggingOn=False)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.doStep(0.0, 0.001)  # q = q_ref = 0: e = 0, well inside the envelope
    # then q_ref = 1 rad: |e| / psi(0.001 s) = 1 / 0.34 > 1, outside the envelope
    fmu.setReal([vr["q_ref[1]"]], [1.0])
    try:
        fmu.doStep(0.001, 0.001)
        print("doStep accepted")
    except Exception as exc:
        print("doStep refused:", type(exc).__name__)
    fmu.terminate()
    fmu.freeInstance()
    """
)


def _host(fmu, switch):
    env = {k: v for k, v in os.environ.items() if k != "PPC_COSIM_FMU_STDERR"}  # ppc-cosim's loader sets it
    return subprocess.run(
        [sys.executable, "-c", HOST, str(fmu), switch], capture_output=True, text=True, timeout=120, env=env
    )


def test_an_envelope_exit_is_one_stderr_line_when_logging_is_off(built_fmus):
    """With loggingOn = false the refused doStep still prints one line naming the FMU and the violation."""
    result = _host(built_fmus["PPC_STSMC"], "unset")
    assert "doStep refused" in result.stdout, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("[PPC_STSMC] error:")]
    assert len(lines) == 1, result.stderr
    assert "ctrl: " in lines[0] and "prescribed performance violated at joint 1" in lines[0]


def test_the_stderr_copy_can_be_switched_off(built_fmus):
    """PPC_COSIM_FMU_STDERR=0 (set by hosts that show the FMU log themselves) leaves stderr silent."""
    result = _host(built_fmus["PPC_STSMC"], "0")
    assert "doStep refused" in result.stdout, result.stderr
    assert "[PPC_STSMC] error:" not in result.stderr
