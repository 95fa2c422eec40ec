"""Fixtures shared by the whole test suite: the robots, the FMUs built once per session, one harness
that opens FMUs through the package's loader and runs the paper's closed loop, and scenario texts
derived from the shipped scenarios/paper.toml.

Nothing here imports fmpy or pythonfmu at module level: the plain-Python tests (models and laws)
run without them (tests/test_plain_without_fmi.py proves it).
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import textwrap
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ppc_cosim.cosim.toml_writer import dumps
from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import ARM_6DOF_URDF, PAPER_URDF

TESTS = Path(__file__).resolve().parent
PAPER_TOML = TESTS.parent / "scenarios" / "paper.toml"
TEST_FMU_SCRIPTS = (
    TESTS / "scenario" / "fmus" / "tiny_integrator_slave.py",
    TESTS / "scenario" / "fmus" / "tiny_gain_slave.py",
    TESTS / "sweep" / "fmus" / "crash_once_slave.py",
)
"""The test FMUs' scripts; they share tests/scenario/fmus/slave_variables.py."""
SHARED_TEST_FMU_MODULE = TESTS / "scenario" / "fmus" / "slave_variables.py"


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    """The paper's nominal 3-DoF robot (Table 1)."""
    return RobotModel.from_urdf(PAPER_URDF)


@pytest.fixture(scope="session")
def robot6() -> RobotModel:
    """A generic 6-DoF arm, to show nothing is tied to three joints."""
    return RobotModel.from_urdf(ARM_6DOF_URDF)


# --- FMUs built once per session ----------------------------------------------------------
@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory) -> dict[str, Path]:
    """Every FMU of the package's build recipes, built once per session; a missing script fails the build."""
    from ppc_cosim.cosim.build import RECIPES, build_fmus

    paths = build_fmus(tmp_path_factory.mktemp("fmus"), names=[r.name for r in RECIPES])
    return {path.stem: path for path in paths}


@pytest.fixture(scope="session")
def arm6dof_fmus(tmp_path_factory) -> dict[str, Path]:
    """The FMUs a build of "all" gives the 6-DoF arm (no Reference), built once per session."""
    from ppc_cosim.cosim.build import build_fmus

    paths = build_fmus(
        tmp_path_factory.mktemp("arm6dof_fmus"), robot_urdf=ARM_6DOF_URDF, stream=io.StringIO()
    )
    return {path.stem: path for path in paths}


@pytest.fixture(scope="session")
def fmi3_fmus(tmp_path_factory) -> dict[str, Path]:
    """The six FMUs as FMI 3.0 FMUs (``ppc-cosim build --fmi 3``), built once per session."""
    from ppc_cosim.cosim.build import RECIPES
    from ppc_cosim.cosim.build_fmi3 import build_fmi3_fmus

    paths = build_fmi3_fmus(tmp_path_factory.mktemp("fmus3"), PAPER_URDF, names=[r.name for r in RECIPES])
    return {path.stem: path for path in paths}


@pytest.fixture(scope="session")
def fmu_dir(built_fmus) -> Path:
    """The folder of the package's FMUs built once per session."""
    return built_fmus["Manipulator"].parent


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory) -> Path:
    """TinyIntegrator.fmu, TinyGain.fmu (tests/scenario/fmus) and CrashOnce.fmu (tests/sweep/fmus)."""
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("test_fmus")
    shared = SHARED_TEST_FMU_MODULE
    sys.path.insert(0, str(shared.parent))  # the scripts import it at build time too
    try:
        for script in TEST_FMU_SCRIPTS:
            with contextlib.redirect_stdout(io.StringIO()):
                FmuBuilder.build_FMU(script, dest=out, project_files=[shared])
            sys.modules.pop(script.stem, None)
    finally:
        sys.path.remove(str(shared.parent))
        sys.modules.pop(shared.stem, None)
    return out


@pytest.fixture(autouse=True)
def _pin_fmpy_logger() -> Iterator[None]:
    """After each test that used fmpy, point fmpy's process-wide logger proxy back at a logger that lives.

    fmpy's default FMU2Slave.instantiate() and simulate_fmu register a logger
    owned by their FMU object; once that object is gone, the next FMU message
    would call freed memory (ppc_cosim.cosim.fmu_loader.pin_logger).
    """
    yield
    if sys.modules.get("fmpy.fmi2") is not None:
        from ppc_cosim.cosim.fmu_loader import pin_logger

        pin_logger()


# --- one harness: FMUs opened with ppc_cosim.cosim.fmu_loader.open_fmu ------------------------
_ELEMENT = re.compile(r"^(.+)\[(\d+)\]$")


class FmuInstance:
    """One FMU instance opened by the package's loader, with its variables by name (vectors as name[i])."""

    def __init__(
        self, path: Path, name: str, start: Mapping[str, Any] | None = None, *, initialise: bool = True
    ) -> None:
        from ppc_cosim.cosim.fmu_loader import open_fmu

        self.loaded = open_fmu(path, name, echo_level=9)
        self.slave = self.loaded.fmu
        self.variables = self.loaded.info.by_name()
        self.sizes: dict[str, int] = {}
        self._refs: dict[tuple[str, ...], list[int]] = {}
        for variable in self.variables:
            match = _ELEMENT.match(variable)
            if match:
                self.sizes[match[1]] = max(self.sizes.get(match[1], 0), int(match[2]))
        if initialise:
            self.initialise(start)

    def initialise(self, start: Mapping[str, Any] | None = None, time: float = 0.0) -> None:
        """setupExperiment, enterInitializationMode, the start values, exitInitializationMode."""
        self.slave.setupExperiment(startTime=time)
        self.slave.enterInitializationMode()
        for name, value in (start or {}).items():
            self.set_value(name, value)
        self.slave.exitInitializationMode()

    def set_value(self, name: str, value: Any) -> None:
        """Set one scalar variable through the setter of its declared type."""
        variable = self.variables[name]
        setters = {"Real": (self.slave.setReal, float), "Integer": (self.slave.setInteger, int)}
        setters |= {"Boolean": (self.slave.setBoolean, bool), "String": (self.slave.setString, str)}
        setter, kind = setters[variable.type]
        setter([variable.vr], [kind(value)])

    def refs(self, *names: str) -> list[int]:
        """Value references of name[1..n] for each vector name (a scalar name stands for itself)."""
        if names not in self._refs:
            elements = []
            for name in names:
                count = self.sizes.get(name)
                elements += [f"{name}[{i}]" for i in range(1, count + 1)] if count else [name]
            self._refs[names] = [self.variables[element].vr for element in elements]
        return self._refs[names]

    def get(self, *names: str) -> np.ndarray:
        """The Real values of the named vectors, concatenated."""
        return np.array(self.slave.getReal(self.refs(*names)))

    def set(self, names: str | Sequence[str], values: Sequence[float]) -> None:
        """Set the Real vectors ``names`` (one name or several, concatenated) to ``values``."""
        refs = self.refs(names) if isinstance(names, str) else self.refs(*names)
        self.slave.setReal(refs, [float(v) for v in values])

    def messages(self, status: int | None = None) -> list[str]:
        """The messages the instance logged (only those of one fmi2Status if given)."""
        return [r.message for r in self.loaded.log if status is None or r.status == status]

    @property
    def text(self) -> str:
        """Every logged message, one per line."""
        return "\n".join(self.messages())

    def close(self) -> None:
        """Terminate (unless failed) and free the instance; remove its extracted files."""
        self.loaded.close()


CONTROLLER_INPUTS = ("q", "dq", "q_ref", "dq_ref", "ddq_ref")


class FmuLoop:
    """Plant, reference and (optionally) a controller FMU in the paper's sampled-data loop.

    Per step k from t = t0 + k h: the controller gets the plant's q, dq and the reference's q_ref,
    dq_ref, ddq_ref (their values at t), steps, and its tau goes to the plant; then the plant and
    the reference step. Rows are read at each communication point: every FMU's outputs at t_k
    (a controller's are those of doStep(t_(k-1)), zero or its initial values at t0).
    ``opener(path, role, initialise=False)`` opens each FMU (default: :class:`FmuInstance`, FMI 2.0).
    """

    def __init__(
        self,
        fmus: Mapping[str, Path],
        h: float = 1e-3,
        start: float = 0.0,
        sets: Mapping[str, Mapping[str, Any]] | None = None,
        opener: Callable[..., Any] = FmuInstance,
    ) -> None:
        self.h, self.start, self.sets = h, start, dict(sets or {})
        roles = [role for role in ("plant", "reference", "controller") if role in fmus]
        self.fmus = {role: opener(fmus[role], role, initialise=False) for role in roles}
        self.plant = self.fmus["plant"]
        self.reference = self.fmus.get("reference")
        self.controller = self.fmus.get("controller")
        self.initialise()

    def initialise(self) -> None:
        """Initialise every FMU with its start values; the loop's clock back to t0."""
        for role, instance in self.fmus.items():
            instance.initialise(self.sets.get(role), self.start)
        self.k = 0
        self.tau = list(self.plant.get("tau"))

    def reset(self) -> None:
        """fmi2Reset of every FMU, then :meth:`initialise` again."""
        for instance in self.fmus.values():
            instance.slave.reset()
        self.initialise()

    def step(self) -> None:
        """One communication step from t = t0 + k h."""
        t = self.start + self.k * self.h
        if self.controller:
            signals = [*self.plant.get("q", "dq"), *self.reference.get("q_ref", "dq_ref", "ddq_ref")]
            self.controller.set(CONTROLLER_INPUTS, signals)
            self.controller.slave.doStep(t, self.h)
            self.tau = list(self.controller.get("tau"))
            self.plant.set("tau", self.tau)
        self.plant.slave.doStep(t, self.h)
        if self.reference:
            self.reference.slave.doStep(t, self.h)
        self.k += 1

    def row(self) -> list[float]:
        """time, tau (applied over the last step), q, dq (, q_ref): the C host's columns."""
        values = [self.start + self.k * self.h, *self.tau, *self.plant.get("q", "dq")]
        return values + (list(self.reference.get("q_ref")) if self.reference else [])

    def run(self, steps: int, first_row: bool = True) -> np.ndarray:
        """Step ``steps`` times; the rows after each step (and the current one first)."""
        rows = [self.row()] if first_row else []
        for _ in range(steps):
            self.step()
            rows.append(self.row())
        return np.array(rows)

    def record(self, steps: int, signals: Sequence[str]) -> dict[str, np.ndarray]:
        """{"role.name": rows} of the vectors ``signals`` (and "time") at t_0 .. t_steps."""
        wanted = [(signal, *signal.split(".")) for signal in signals]
        rows: dict[str, list] = {signal: [] for signal, _, _ in wanted}
        for k in range(steps + 1):
            for signal, role, name in wanted:
                rows[signal].append(self.fmus[role].get(name))
            if k < steps:
                self.step()
        record = {signal: np.array(values) for signal, values in rows.items()}
        record["time"] = self.start + np.arange(steps + 1) * self.h
        return record

    def get_states(self) -> dict:
        """fmi2GetFMUstate of every FMU, with the loop's own step counter and held tau."""
        fmus = {role: instance.slave.getFMUstate() for role, instance in self.fmus.items()}
        return {"fmus": fmus, "k": self.k, "tau": list(self.tau)}

    def set_states(self, states: dict) -> None:
        """fmi2SetFMUstate of every FMU and the loop's own counter."""
        for role, state in states["fmus"].items():
            self.fmus[role].slave.setFMUstate(state)
        self.k, self.tau = states["k"], list(states["tau"])

    def close(self) -> None:
        """Close every FMU."""
        for instance in self.fmus.values():
            instance.close()


@pytest.fixture
def open_fmu_instance() -> Iterator[Callable[..., FmuInstance]]:
    """open_fmu_instance(path, name, start=None, initialise=True, opener=FmuInstance) -> an instance of
    ``opener`` (FMI 2.0 by default), closed after the test."""
    opened: list[Any] = []

    def make(
        path: Path, name: str, start: Mapping[str, Any] | None = None, opener: type = FmuInstance, **options
    ) -> Any:
        instance = opener(path, name, start, **options)
        opened.append(instance)
        return instance

    yield make
    for instance in opened:
        instance.close()


@pytest.fixture
def closed_loop() -> Iterator[Callable[..., FmuLoop]]:
    """closed_loop(fmus, h=1e-3, start=0.0, sets=None) -> FmuLoop over {role: FMU path}, closed after."""
    loops: list[FmuLoop] = []

    def make(fmus: Mapping[str, Path], **options) -> FmuLoop:
        loop = FmuLoop(fmus, **options)
        loops.append(loop)
        return loop

    yield make
    for loop in loops:
        loop.close()


@pytest.fixture(scope="session")
def fmu_instance_class() -> type[FmuInstance]:
    """The FmuInstance class itself, for tests and wider-scoped fixtures that close instances themselves."""
    return FmuInstance


@pytest.fixture(scope="session")
def fmu_loop_class() -> type[FmuLoop]:
    """The FmuLoop class itself, for wider-scoped fixtures that close their loops themselves."""
    return FmuLoop


@pytest.fixture(scope="session")
def paper_loop_fmus(built_fmus) -> Callable[[str], dict[str, Path]]:
    """paper_loop_fmus(controller) -> {"plant": ..., "reference": ..., "controller": ...} FMU paths."""
    return lambda controller: {
        "plant": built_fmus["Manipulator"],
        "reference": built_fmus["Reference"],
        "controller": built_fmus[controller],
    }


# --- scenario texts ---------------------------------------------------------------------------
def paper_scenario(
    fmus: Path,
    controllers: str | Sequence[str] = ("PPC_STSMC", "SMC", "TSMC", "FTSMC"),
    *,
    name: str | None = None,
    stop: float | None = None,
    step: float | None = None,
    algorithm: str | None = None,
    plant_start: Mapping[str, Any] | None = None,
    controller_start: Mapping[str, Any] | None = None,
    record: Mapping[str, list[str]] | None = None,
    window: Sequence[float] | None = None,
) -> str:
    """scenarios/paper.toml with the FMUs in ``fmus`` and what is given replaced, as TOML text.

    ``controllers``: one name (``fmu`` is then a single file: one run named after the scenario) or a
    list (one run per controller). The file's ``run_start`` values (the paper's law for PPC_STSMC)
    stay with their runs; ``plant_start`` / ``controller_start`` replace the start tables.
    """
    data = tomllib.loads(PAPER_TOML.read_text(encoding="utf-8"))
    instances = data["instances"]
    for instance in instances.values():
        if isinstance(instance["fmu"], str):
            instance["fmu"] = str(fmus / Path(instance["fmu"]).name)
    files = [str(fmus / f"{c}.fmu") for c in ([controllers] if isinstance(controllers, str) else controllers)]
    instances["controller"]["fmu"] = files[0] if isinstance(controllers, str) else files
    names = [controllers] if isinstance(controllers, str) else list(controllers)
    controller = instances["controller"]
    run_start = controller.pop("run_start", {})
    if len(names) == 1:  # one FMU, one run: its run_start values become the instance's start
        controller["start"] = controller.get("start", {}) | run_start.get(names[0], {})
    elif kept := {run: values for run, values in run_start.items() if run in names}:
        controller["run_start"] = kept
    changes = {"name": name, "record": record}
    data |= {key: value for key, value in changes.items() if value is not None}
    experiment = {"stop": stop, "step": step}
    data["experiment"] |= {key: value for key, value in experiment.items() if value is not None}
    if algorithm is not None:
        data["master"]["algorithm"] = algorithm
    if plant_start is not None:
        instances["plant"]["start"] = dict(plant_start)
    if controller_start is not None:
        instances["controller"]["start"] = dict(controller_start)
    if window is not None:
        data["metrics"]["window"] = list(window)
    return dumps(data)


def tiny_scenario(
    fmus: Path,
    *,
    name: str | None = "tiny",
    algorithm: str | None = None,
    start: float | None = None,
    stop: float = 0.1,
    step: float = 0.01,
    gain: Mapping[str, Any] | None = None,
    integrator: Mapping[str, Any] | None = None,
    record: bool = False,
) -> str:
    """TinyGain feeding TinyIntegrator (y = -k x, x' = u), gain first, as TOML text.

    ``gain`` / ``integrator``: the instance's start values; ``gain=None`` leaves out the gain
    (and the connections); ``integrator=None`` gives it none. ``record`` adds a [record] table.
    """
    data: dict[str, Any] = {}
    if name is not None:
        data["name"] = name
    if algorithm is not None:
        data["master"] = algorithm
    data["experiment"] = ({"start": start} if start is not None else {}) | {"stop": stop, "step": step}
    instances = data["instances"] = {}
    if gain is not None:
        instances["gain"] = {"fmu": str(fmus / "TinyGain.fmu")} | ({"start": dict(gain)} if gain else {})
    instances["integrator"] = {"fmu": str(fmus / "TinyIntegrator.fmu")}
    if integrator:
        instances["integrator"]["start"] = dict(integrator)
    if gain is not None:
        data["connections"] = [
            {"from": "integrator.x", "to": "gain.x"},
            {"from": "gain.y", "to": "integrator.u"},
        ]
    if record:
        data["record"] = {"integrator": ["x", "u", "t_seen"], "gain": ["y"]}
    return dumps(data)


@pytest.fixture(scope="session")
def paper_scenario_text() -> Callable[..., str]:
    """paper_scenario_text(fmus, controllers, name=, stop=, step=, algorithm=, plant_start=, ...) -> TOML."""
    return paper_scenario


@pytest.fixture(scope="session")
def tiny_scenario_text() -> Callable[..., str]:
    """tiny_scenario_text(fmus, name=, algorithm=, start=, stop=, step=, gain=, integrator=, record=)."""
    return tiny_scenario


@pytest.fixture
def write_scenario(tmp_path) -> Callable[..., Path]:
    """write_scenario(text, name="scenario.toml") -> path of a scenario file in tmp_path."""

    def write(text: str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write
