"""PPC_STSMC's defaults keep the envelope at the paper's 1 ms step under both couplings (issue: phi growth).

The paper's law (phi_max = 1e6) leaves the envelope at t = 12.0 s under Jacobi coupling and at
t = 26.2 s under Gauss-Seidel (docs/controllers.md, "The adaptive gain at 1 ms sampling"); the
FMU's default phi_max = 20 must hold for 60 s of Jacobi on the paper's path and 120 s of
Gauss-Seidel. The 120 s run uses the paper's path with vx = 0: with vx = -0.01 m/s the path crosses
the base's vertical axis at t = 85 s, a yaw singularity no controller can follow.
"""

import tomllib

from ppc_cosim.cosim.runner import run_scenario
from ppc_cosim.cosim.scenario import load_scenario
from ppc_cosim.cosim.toml_writer import dumps


def _long_run(tmp_path, paper_scenario_text, fmu_dir, algorithm, stop, vx=None, controller_start=None):
    """One PPC_STSMC run of the paper loop (explicit Euler plant, h = 1 ms) for ``stop`` seconds.

    ``controller_start`` None: the FMU's defaults (the paper scenario's phi_max = 1e6 dropped).
    """
    text = paper_scenario_text(
        fmu_dir,
        "PPC_STSMC",
        name="long",
        stop=stop,
        algorithm=algorithm,
        window=[6.0, stop],
        controller_start={} if controller_start is None else controller_start,
    )
    data = tomllib.loads(text)
    if vx is not None:
        data["instances"]["reference"]["start"] = {"vx": vx}
    path = tmp_path / f"{algorithm}.toml"
    path.write_text(dumps(data), encoding="utf-8")
    (result,) = run_scenario(load_scenario(path), tmp_path / algorithm, show_progress=False)
    return result


def test_defaults_keep_the_envelope_for_60_s_of_jacobi_coupling(tmp_path, paper_scenario_text, fmu_dir):
    """With its defaults the controller reaches 60 s under Jacobi with no sample outside the envelope."""
    result = _long_run(tmp_path, paper_scenario_text, fmu_dir, "jacobi", 60.0)
    assert result.ok, result.message
    assert result.summary["envelope_violations"] == 0
    assert result.summary["envelope_worst_margin"] > 0.0


def test_defaults_keep_the_envelope_for_120_s_of_gauss_seidel(tmp_path, paper_scenario_text, fmu_dir):
    """With its defaults the controller reaches 120 s of Gauss-Seidel with no sample outside the envelope."""
    result = _long_run(tmp_path, paper_scenario_text, fmu_dir, "gauss-seidel", 120.0, vx=0.0)
    assert result.ok, result.message
    assert result.summary["envelope_violations"] == 0
    assert result.summary["envelope_worst_margin"] > 0.0


def test_the_papers_law_leaves_the_envelope_under_jacobi_coupling(tmp_path, paper_scenario_text, fmu_dir):
    """phi_max = 1e6 (eq. 6 as printed) fails the 60 s Jacobi run on joint 3 near t = 12.0 s."""
    result = _long_run(
        tmp_path, paper_scenario_text, fmu_dir, "jacobi", 60.0, controller_start={"phi_max": 1e6}
    )
    assert result.status == "failed"
    assert "prescribed performance violated at joint 3" in result.message
    assert result.failure is not None and 11.5 < result.failure.time < 12.5
