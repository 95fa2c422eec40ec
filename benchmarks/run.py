"""Benchmark of the co-simulation (``make bench``; not part of ``make test``).

Measures, as medians over several repeats (``--quick``: fewer and shorter):

* paper runs: wall time and real-time factor of each controller with the paper's Euler plant
  (scenarios/paper.toml) and with the RK4 plant (scenarios/paper_rk4.toml) through the FMPy
  master, and the same models stepped in one in-process Python loop with no FMI in between, so
  the FMI overhead ratio (co-simulation wall / in-process wall) comes from the same run;
* the cost of one communication step split into master transfer (fmi2SetReal/fmi2GetReal and
  the master's bookkeeping) and each FMU's fmi2DoStep, in an instrumented copy of the master's
  Gauss-Seidel loop, next to the in-process cost of the same models;
* scaling with the number of joints (the paper's 3-DoF arm and a 6-DoF arm: plant + SMC with a
  constant joint-space reference) and with the communication step (1, 0.5, 0.1 ms).

Prints the tables, writes them as CSV to benchmarks/results/ (git-ignored) and the last tables
as benchmarks/RESULTS.md. The FMUs are built from the working tree into a temporary folder.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import ctypes
import importlib.metadata
import io
import os
import platform
import re
import statistics
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ppc_cosim.cosim.build import build_fmus
from ppc_cosim.cosim.fmu_loader import open_fmu
from ppc_cosim.cosim.master import simulate
from ppc_cosim.cosim.scenario import RunPlan, load_scenario, plan_runs
from ppc_cosim.fmi.controller_slave import default_joint_vector
from ppc_cosim.models.laws import LAWS, GainConditionWarning
from ppc_cosim.models.laws.common import field_default
from ppc_cosim.models.paper import paper_initial_state
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters
from ppc_cosim.models.reference import ReferenceTrajectory
from ppc_cosim.models.robot import RobotModel
from ppc_cosim.models.robots import ARM_6DOF_URDF, PAPER_URDF

ROOT = Path(__file__).resolve().parent.parent
RESULTS_DIR = ROOT / "benchmarks" / "results"
RESULTS_MD = ROOT / "benchmarks" / "RESULTS.md"
SCENARIOS = {"euler": ROOT / "scenarios" / "paper.toml", "rk4": ROOT / "scenarios" / "paper_rk4.toml"}
COMM_STEPS = (1.0e-3, 0.5e-3, 0.1e-3)
JOINT_REF_OFFSET = 0.2
"""rad: the joint-scaling runs hold every joint at q_ref = 0.2 rad from q0 = 0."""
JOINT_PLANT = {"coulomb": 0.0, "viscous": 0.0, "disturbance_amplitude": 0.0}
"""No friction or disturbance in the joint-scaling runs: on the 6-DoF arm's light last link the
default viscous term is too stiff for explicit Euler at 1 ms (viscous / inertia = 1.6e4 1/s: it
needs a step below about 0.13 ms) and the plant diverges within a few steps."""

_C_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


# --- measurements ----------------------------------------------------------------------
@dataclass
class Stat:
    """Repeated measurements of one quantity; the table shows the median (min-max in the CSV)."""

    values: list[float] = field(default_factory=list)

    def add(self, value: float) -> None:
        self.values.append(float(value))

    @property
    def median(self) -> float:
        return statistics.median(self.values) if self.values else float("nan")


@dataclass
class Row:
    """One CSV row: section, case, quantity, unit and the repeated values."""

    section: str
    case: str
    quantity: str
    unit: str
    stat: Stat


class Report:
    """Collects the rows (CSV) and the formatted tables (stdout and RESULTS.md)."""

    def __init__(self) -> None:
        self.rows: list[Row] = []
        self.tables: list[str] = []

    def add(self, section: str, case: str, quantity: str, unit: str, stat: Stat) -> None:
        self.rows.append(Row(section, case, quantity, unit, stat))

    def table(self, title: str, header: list[str], lines: list[list[str]], note: str = "") -> None:
        widths = [max(len(str(x)) for x in col) for col in zip(header, *lines, strict=True)]

        def fmt(cells):  # first column left-aligned, numbers right-aligned
            padded = [
                str(c).ljust(w) if i == 0 else str(c).rjust(w)
                for i, (c, w) in enumerate(zip(cells, widths, strict=True))
            ]
            return "| " + " | ".join(padded) + " |"

        rule = [":" + "-" * (widths[0] + 1)] + ["-" * (w + 1) + ":" for w in widths[1:]]
        text = [f"### {title}", "", fmt(header), "|" + "|".join(rule) + "|"]
        text += [fmt(line) for line in lines]
        if note:
            text += ["", note]
        block = "\n".join(text) + "\n"
        self.tables.append(block)
        print(block, flush=True)


def _f(value: float, digits: int = 3) -> str:
    if value != value:  # NaN
        return "-"
    if abs(value) >= 100:
        return f"{value:.0f}"
    return f"{value:.{digits}g}" if abs(value) < 1 else f"{value:.{digits - 1}f}"


# --- machine ---------------------------------------------------------------------------
def machine_info() -> dict[str, str]:
    """CPU (from /proc/cpuinfo), cores and the versions that matter."""
    fields_ = {}
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            fields_.setdefault(key.strip(), value.strip())
    cpu = fields_.get("model name") or platform.processor() or "unknown"
    details = [
        f"family {fields_['cpu family']} model {fields_['model']}" if "cpu family" in fields_ else "",
        f"{float(fields_['cpu MHz']):.0f} MHz" if "cpu MHz" in fields_ else "",
        "virtual machine" if "hypervisor" in fields_.get("flags", "").split() else "",
    ]
    cpu += "".join(f", {d}" for d in details if d)

    def version(name: str) -> str:
        try:
            return importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return "not installed"

    return {
        "cpu": cpu,
        "cores": str(os.cpu_count()),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pin": version("pin"),
        "fmpy": version("fmpy"),
        "pythonfmu": version("pythonfmu"),
        "load average at start": " ".join(f"{x:.2f}" for x in os.getloadavg()),
    }


# --- in-process loops (no FMI) ---------------------------------------------------------
def _quiet_law(name: str, robot: RobotModel):
    """The law with the FMU's default parameters for this robot (per-joint defaults as the FMU sizes them)."""
    law_class = LAWS[name]
    values = {}
    for item in fields(law_class.parameters_class):
        if item.metadata.get("per_joint"):
            values[item.name] = tuple(default_joint_vector(field_default(item), robot.n))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GainConditionWarning)
        return law_class(robot, law_class.parameters_class(**values))


def inprocess_paper_run(
    controller: str, integrator: str, substeps: int, stop: float, h: float, parts: np.ndarray | None = None
) -> tuple[float, float, np.ndarray]:
    """The paper loop with the plain-Python models, recording what the master records.

    Same data flow as the Gauss-Seidel co-simulation (controller, plant, reference): the law
    samples q(t) and the reference at t, the plant integrates over [t, t + h], the reference
    moves to t + h. Returns (wall time with set-up, loop time, the last plant q). With ``parts``
    (shape (steps, 4)), times the controller, the plant (step, measure, ee), the reference and the
    recording of each step, ns.
    """
    started = time.perf_counter()
    robot = RobotModel.from_urdf(PAPER_URDF)
    q0, dq0 = paper_initial_state(robot)
    params = PlantParameters(integrator=integrator, substeps=substeps)
    plant = ManipulatorPlant(robot, params, q0=q0, dq0=dq0)
    reference = ReferenceTrajectory(robot)
    law = _quiet_law(controller, robot)
    steps = round(stop / h)
    ref = reference.sample(0.0)
    q, dq = plant.measure()
    ee = plant.ee_position()
    extras = law.initial_extras()
    width = (8 + len(extras)) * robot.n + 6  # tau, e, S, extras, q, dq, q_ref, dq_ref, ddq_ref; ee, ee_ref
    data = np.full((steps + 1, width), np.nan)
    clock = time.perf_counter_ns
    loop_start = time.perf_counter()
    for k in range(steps):
        t = k * h
        t0 = clock() if parts is not None else 0
        out = law.compute(t, q, dq, ref.q, ref.dq, ref.ddq)
        law.advance(h)
        t1 = clock() if parts is not None else 0
        plant.step(t, h, out.tau)
        q, dq = plant.measure()
        ee = plant.ee_position()
        t2 = clock() if parts is not None else 0
        ref = reference.sample(t + h)
        t3 = clock() if parts is not None else 0
        np.concatenate(
            (out.tau, out.e, out.S, *out.extras.values(), q, dq, ee, ref.q, ref.dq, ref.ddq, ref.ee),
            out=data[k + 1],
        )
        if parts is not None:
            parts[k] = (t1 - t0, t2 - t1, t3 - t2, clock() - t3)
    done = time.perf_counter()
    return done - started, done - loop_start, q


def inprocess_joint_run(urdf: Path, stop: float, h: float) -> tuple[float, float, np.ndarray]:
    """Plant (Euler, 1 substep) + SMC in-process, q0 = 0, constant reference q_ref = 0.2 rad."""
    started = time.perf_counter()
    robot = RobotModel.from_urdf(urdf)
    n = robot.n
    plant = ManipulatorPlant(robot, PlantParameters(integrator="euler", substeps=1, **JOINT_PLANT))
    law = _quiet_law("SMC", robot)
    q_ref, zero = np.full(n, JOINT_REF_OFFSET), np.zeros(n)
    steps = round(stop / h)
    data = np.full((steps + 1, 5 * n + 3), np.nan)  # tau, e, S, q, dq, ee
    q, dq = plant.measure()
    loop_start = time.perf_counter()
    for k in range(steps):
        t = k * h
        out = law.compute(t, q, dq, q_ref, zero, zero)
        law.advance(h)
        plant.step(t, h, out.tau)
        q, dq = plant.measure()
        ee = plant.ee_position()
        np.concatenate((out.tau, out.e, out.S, q, dq, ee), out=data[k + 1])
    done = time.perf_counter()
    return done - started, done - loop_start, q


# --- co-simulation through the FMPy master ---------------------------------------------
class _StepClock:
    """progress() callback of the master: the loop's steady per-step time, from the chunk reports."""

    def __init__(self) -> None:
        self.marks: list[tuple[int, float]] = []

    def __call__(self, done: int, total: int) -> None:
        self.marks.append((done, time.perf_counter()))

    def per_step(self) -> float:
        if len(self.marks) < 2:
            return float("nan")
        (k0, t0), (k1, t1) = self.marks[0], self.marks[-1]
        return (t1 - t0) / (k1 - k0)


def cosim_run(plan: RunPlan) -> tuple[float, float, float, np.ndarray]:
    """simulate(plan) once: (wall s, CPU s, loop s/step, the last recorded row)."""
    clock = _StepClock()
    cpu = time.process_time()
    started = time.perf_counter()
    with contextlib.redirect_stderr(io.StringIO()):  # the PPC FMU logs its Lemma 2 warning at every start
        outcome = simulate(plan, None, clock)
    wall = time.perf_counter() - started
    cpu = time.process_time() - cpu
    if not outcome.ok:
        raise RuntimeError(f"co-simulation {plan.name} failed: {outcome.message}")
    return wall, cpu, clock.per_step(), outcome.data[-1]


def _column(plan: RunPlan, name: str) -> int:
    return plan.column_names.index(name)


def _plant_q(plan: RunPlan, row: np.ndarray, n: int, instance: str = "plant") -> np.ndarray:
    return np.array([row[_column(plan, f"{instance}.q[{i}]")] for i in range(1, n + 1)])


def _plans(path: Path, fmu_dir: Path, stop: float) -> list[RunPlan]:
    return plan_runs(load_scenario(path).with_options(stop=stop, fmu_dir=fmu_dir))


def _plant_settings(plan: RunPlan) -> tuple[str, int]:
    plant = next(i for i in plan.instances if i.name == "plant")
    start = {var.name: value for var, value in plant.start_values}
    return str(start.get("integrator", "rk4")), int(start.get("substeps", 1))


def _with_step(path: Path, step: float, out_dir: Path) -> Path:
    """A copy of the scenario file with another communication step (FMU paths made absolute)."""
    text = path.read_text(encoding="utf-8")
    text, count = re.subn(r"(?m)^step\s*=\s*[0-9.eE+-]+", f"step = {step!r}", text)
    if count != 1:
        raise RuntimeError(f"{path}: cannot find the experiment step")
    copy = out_dir / f"{path.stem}_h{step:g}.toml"
    copy.write_text(text, encoding="utf-8")
    return copy


def _joint_scenario(out_dir: Path, fmu_dir: Path, n: int) -> Path:
    """Plant + SMC, constant references as start values of the controller's unconnected inputs."""
    friction = ", ".join(f"{key} = {value}" for key, value in JOINT_PLANT.items())
    text = f"""
name = "joints{n}"
[experiment]
start = 0.0
stop = 1.0
step = 0.001
[master]
algorithm = "gauss-seidel"
order = ["controller", "plant"]
[instances.plant]
fmu = "{(fmu_dir / "Manipulator.fmu").as_posix()}"
start = {{ integrator = "euler", substeps = 1, q0 = 0.0, dq0 = 0.0, {friction} }}
[instances.controller]
fmu = "{(fmu_dir / "SMC.fmu").as_posix()}"
start = {{ q_ref = {JOINT_REF_OFFSET}, dq_ref = 0.0, ddq_ref = 0.0 }}
[[connections]]
from = "plant.q"
to = "controller.q"
[[connections]]
from = "plant.dq"
to = "controller.dq"
[[connections]]
from = "controller.tau"
to = "plant.tau"
"""
    path = out_dir / f"joints{n}.toml"
    path.write_text(text, encoding="utf-8")
    return path


# --- the instrumented master loop ------------------------------------------------------
class _Instance:
    """One FMU instance of a plan with the master's buffers: resolved value references, ctypes."""

    def __init__(self, plan: RunPlan, index: int, values: np.ndarray, offset: int) -> None:
        spec = plan.instances[index]
        self.spec = spec
        self.loaded = open_fmu(spec.fmu, spec.name, echo_level=9)
        dll = self.loaded.fmu.dll
        self.c = self.loaded.component
        self.set_real, self.get_real, self.do_step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep
        self.n_in = len(spec.inputs)
        self.in_vr = (ctypes.c_uint * max(self.n_in, 1))(*(v.vr for v in spec.inputs))
        self.in_buf = np.zeros(max(self.n_in, 1))
        self.in_view = self.in_buf[: self.n_in]
        self.in_ptr = self.in_buf.ctypes.data_as(_C_DOUBLE_P)
        self.src = np.asarray(plan.sources[index], dtype=np.intp)
        self.n_read = len(spec.reads)
        self.read_vr = (ctypes.c_uint * max(self.n_read, 1))(*(v.vr for v in spec.reads))
        self.read_view = values[offset : offset + self.n_read]
        self.read_ptr = self.read_view.ctypes.data_as(_C_DOUBLE_P)

    def initialise(self, plan: RunPlan) -> None:
        fmu = self.loaded.fmu
        e = plan.experiment
        fmu.setupExperiment(startTime=e.start, stopTime=e.stop)
        fmu.enterInitializationMode()
        setters = {"Real": fmu.setReal, "Integer": fmu.setInteger, "String": fmu.setString}
        for var, value in self.spec.start_values:
            setters[var.type]([var.vr], [value])

    def set_inputs(self, values: np.ndarray) -> None:
        if self.n_in:
            np.take(values, self.src, out=self.in_view)
            self.set_real(self.c, self.in_vr, self.n_in, self.in_ptr)

    def read(self) -> None:
        if self.n_read:
            self.get_real(self.c, self.read_vr, self.n_read, self.read_ptr)


def instrumented_run(plan: RunPlan) -> dict[str, np.ndarray]:
    """The master's Gauss-Seidel loop with a timer around every FMI call: ns per step and part."""
    values = np.zeros(sum(len(i.reads) for i in plan.instances))
    instances, offset = [], 0
    for index, spec in enumerate(plan.instances):
        instances.append(_Instance(plan, index, values, offset))
        offset += len(spec.reads)
    try:
        for inst in instances:
            inst.initialise(plan)
        for inst in instances:
            inst.read()
        for inst in instances:
            inst.set_inputs(values)
        for inst in instances:
            inst.loaded.fmu.exitInitializationMode()
        for inst in instances:
            inst.read()
        ordered = [instances[i] for i in plan.order]
        e = plan.experiment
        steps = e.steps
        rec_idx = np.asarray([index for _, index in plan.columns], dtype=np.intp)
        record = np.full((steps + 1, len(rec_idx)), np.nan)
        names = [inst.spec.name for inst in ordered]
        timings = {f"{name} {part}": np.zeros(steps) for name in names for part in ("set", "doStep", "get")}
        timings["loop"] = np.zeros(steps)
        columns = [(timings[f"{n} set"], timings[f"{n} doStep"], timings[f"{n} get"]) for n in names]
        clock = time.perf_counter_ns
        take = np.take
        for k in range(steps):
            t = e.start + k * e.step
            begin = clock()
            for inst, (t_set, t_step, t_get) in zip(ordered, columns, strict=True):
                a = clock()
                if inst.n_in:
                    take(values, inst.src, out=inst.in_view)
                    inst.set_real(inst.c, inst.in_vr, inst.n_in, inst.in_ptr)
                b = clock()
                if inst.do_step(inst.c, t, e.step, 1) > 1:
                    raise RuntimeError(f"{inst.spec.name}: fmi2DoStep failed at t = {t}")
                c = clock()
                if inst.n_read:
                    inst.get_real(inst.c, inst.read_vr, inst.n_read, inst.read_ptr)
                d = clock()
                t_set[k], t_step[k], t_get[k] = b - a, c - b, d - c
            take(values, rec_idx, out=record[k + 1])
            timings["loop"][k] = clock() - begin
        return timings
    finally:
        for inst in instances:
            inst.loaded.close()


def timer_cost() -> float:
    """ns of one perf_counter_ns() call (the instrumented loop makes 4 per FMU and step, +2)."""
    clock = time.perf_counter_ns
    n = 100_000
    start = clock()
    for _ in range(n):
        clock()
    return (clock() - start) / n


# --- sections --------------------------------------------------------------------------
def paper_section(report: Report, fmu_dir: Path, repeats: int, stop: float) -> dict:
    results = {}
    for integrator, path in SCENARIOS.items():
        for plan in _plans(path, fmu_dir, stop):
            results[(integrator, plan.name)] = {
                "plan": plan,
                **{k: Stat() for k in ("wall", "cpu", "step", "in_wall", "in_step", "ratio", "ratio_step")},
            }
    for _ in range(repeats):
        for (_integrator, controller), r in results.items():
            plan = r["plan"]
            plant_integrator, substeps = _plant_settings(plan)
            wall, cpu, per_step, last = cosim_run(plan)
            in_wall, in_loop, q = inprocess_paper_run(
                controller, plant_integrator, substeps, plan.experiment.stop, plan.experiment.step
            )
            deviation = np.max(np.abs(_plant_q(plan, last, 3) - q))
            if not deviation <= 1e-9:
                raise RuntimeError(f"{controller}: co-simulation and in-process loop differ by {deviation:g}")
            steps = plan.experiment.steps
            r["wall"].add(wall)
            r["cpu"].add(cpu)
            r["step"].add(per_step * 1e6)
            r["in_wall"].add(in_wall)
            r["in_step"].add(in_loop / steps * 1e6)
            r["ratio"].add(wall / in_wall)
            r["ratio_step"].add(per_step / (in_loop / steps))
    lines = []
    for (integrator, controller), r in results.items():
        plan = r["plan"]
        plant_integrator, substeps = _plant_settings(plan)
        sim = plan.experiment.stop - plan.experiment.start
        case = f"{controller} {plant_integrator}x{substeps}"
        r["rtf"] = Stat([sim / w for w in r["wall"].values])
        r["rtf_cpu"] = Stat([sim / c for c in r["cpu"].values])
        for key, quantity, unit in (
            ("wall", "co-simulation wall", "s"),
            ("cpu", "co-simulation CPU", "s"),
            ("rtf", "real-time factor (wall)", "1"),
            ("rtf_cpu", "real-time factor (CPU)", "1"),
            ("step", "co-simulation loop per step", "us"),
            ("in_wall", "in-process wall", "s"),
            ("in_step", "in-process loop per step", "us"),
            ("ratio", "FMI overhead ratio (wall)", "1"),
            ("ratio_step", "FMI overhead ratio (per step)", "1"),
        ):
            report.add("paper", case, quantity, unit, r[key])
        lines.append(
            [
                controller,
                f"{plant_integrator} x{substeps}",
                _f(r["wall"].median),
                _f(r["rtf"].median, 3),
                _f(max(r["rtf"].values), 3),
                _f(r["rtf_cpu"].median, 3),
                _f(r["step"].median),
                _f(r["in_wall"].median),
                _f(r["in_step"].median),
                _f(r["ratio"].median),
                _f(r["ratio_step"].median),
            ]
        )
        results[(integrator, controller)]["sim"] = sim
    sim = next(iter(results.values()))["sim"]
    report.table(
        f"Paper runs ({sim:g} s simulated, communication step 1 ms, FMPy master, Gauss-Seidel)",
        [
            "controller",
            "plant",
            "co-sim wall s",
            "RTF",
            "RTF best",
            "RTF (CPU)",
            "co-sim us/step",
            "in-process wall s",
            "in-process us/step",
            "overhead (wall)",
            "overhead (step)",
        ],
        lines,
        "RTF = simulated time / wall time (best: of the repeats; CPU: / CPU time of the process). "
        "Wall times include loading "
        "and initialising the FMUs (co-sim) or building the models (in-process); us/step is the "
        "steady loop. Overhead = co-simulation / in-process of the same models (final states agree "
        "to 1e-9 rad).",
    )
    return results


def split_section(report: Report, fmu_dir: Path, repeats: int, stop: float) -> None:
    plan = next(p for p in _plans(SCENARIOS["euler"], fmu_dir, stop) if p.name == "PPC_STSMC")
    integrator, substeps = _plant_settings(plan)
    cosim: dict[str, Stat] = {}
    inproc = {key: Stat() for key in ("controller", "plant", "reference", "record", "total")}
    for _ in range(repeats):
        with contextlib.redirect_stderr(io.StringIO()):
            timings = instrumented_run(plan)
        for key, values in timings.items():
            cosim.setdefault(key, Stat()).add(np.median(values) / 1000)
        transfer = sum(timings[k] for k in timings if k.endswith(("set", "get")))
        stepping = sum(timings[k] for k in timings if k.endswith("doStep"))
        cosim.setdefault("transfer", Stat()).add(np.median(transfer) / 1000)
        cosim.setdefault("bookkeeping", Stat()).add(np.median(timings["loop"] - transfer - stepping) / 1000)
        parts = np.zeros((plan.experiment.steps, 4))
        inprocess_paper_run(
            "PPC_STSMC", integrator, substeps, plan.experiment.stop, plan.experiment.step, parts
        )
        for key, col in zip(("controller", "plant", "reference", "record"), parts.T, strict=True):
            inproc[key].add(np.median(col) / 1000)
        inproc["total"].add(np.median(parts.sum(axis=1)) / 1000)
    counts = {i.name: (len(i.inputs), len(i.reads)) for i in plan.instances}
    lines = []
    for name in ("controller", "plant", "reference"):
        n_in, n_read = counts[name]
        for part, label in (
            ("set", f"fmi2SetReal ({n_in} values)"),
            ("get", f"fmi2GetReal ({n_read} values)"),
        ):
            stat = cosim[f"{name} {part}"]
            report.add("step split", f"{name} {part}", label, "us", stat)
            if part == "set" and n_in == 0:
                continue
            lines.append([f"transfer: {name} {label}", _f(stat.median), ""])
    report.add("step split", "master", "bookkeeping (np.take, record, loop)", "us", cosim["bookkeeping"])
    lines.append(["transfer: master bookkeeping (take, record, loop)", _f(cosim["bookkeeping"].median), ""])
    report.add("step split", "transfer", "all transfer", "us", cosim["transfer"])
    lines.append(
        [
            "**master transfer, total**",
            _f(cosim["transfer"].median + cosim["bookkeeping"].median),
            _f(inproc["record"].median),
        ]
    )
    labels = {
        "controller": "law compute + advance",
        "plant": "plant step + measure + ee",
        "reference": "reference sample",
    }
    for name in ("controller", "plant", "reference"):
        stat = cosim[f"{name} doStep"]
        report.add("step split", f"{name} doStep", "fmi2DoStep", "us", stat)
        report.add("step split", f"{name} in-process", labels[name], "us", inproc[name])
        lines.append(
            [f"{name} fmi2DoStep (in-process: {labels[name]})", _f(stat.median), _f(inproc[name].median)]
        )
    report.add("step split", "loop", "whole step", "us", cosim["loop"])
    report.add("step split", "in-process", "whole step", "us", inproc["total"])
    lines.append(["**whole step**", _f(cosim["loop"].median), _f(inproc["total"].median)])
    report.table(
        f"One communication step, PPC_STSMC paper run ({integrator} plant), medians over the steps",
        ["part", "co-sim us", "in-process us"],
        lines,
        f"Instrumented copy of the master's Gauss-Seidel loop (same buffers and calls); each part "
        f"includes one perf_counter_ns() call ({timer_cost():.0f} ns). Medians of the parts need not "
        "add up to the median of the whole step. In-process 'record' is the row copy of the loop.",
    )


def joints_section(report: Report, fmu_dirs: dict[int, Path], repeats: int, stop: float, work: Path) -> None:
    h = 1e-3
    urdfs = {3: PAPER_URDF, 6: ARM_6DOF_URDF}
    lines = []
    for n, fmu_dir in fmu_dirs.items():
        path = _joint_scenario(work, fmu_dir, n)
        (plan,) = plan_runs(load_scenario(path).with_options(stop=stop))
        stats = {k: Stat() for k in ("wall", "step", "in_wall", "in_step", "ratio_step")}
        for _ in range(repeats):
            wall, _, per_step, last = cosim_run(plan)
            in_wall, in_loop, q = inprocess_joint_run(urdfs[n], stop, h)
            deviation = np.max(np.abs(_plant_q(plan, last, n) - q))
            if not deviation <= 1e-9:
                raise RuntimeError(f"{n} joints: co-simulation and in-process loop differ by {deviation:g}")
            steps = plan.experiment.steps
            stats["wall"].add(wall)
            stats["step"].add(per_step * 1e6)
            stats["in_wall"].add(in_wall)
            stats["in_step"].add(in_loop / steps * 1e6)
            stats["ratio_step"].add(per_step / (in_loop / steps))
        case = f"{n} joints"
        for key, quantity, unit in (
            ("wall", "co-simulation wall", "s"),
            ("step", "co-simulation loop per step", "us"),
            ("in_wall", "in-process wall", "s"),
            ("in_step", "in-process loop per step", "us"),
            ("ratio_step", "FMI overhead ratio (per step)", "1"),
        ):
            report.add("joints", case, quantity, unit, stats[key])
        variables = sum(len(i.reads) + len(i.inputs) for i in plan.instances)
        lines.append(
            [
                f"{n} ({urdfs[n].name})",
                str(variables),
                _f(stats["step"].median),
                _f(stats["in_step"].median),
                _f(stats["ratio_step"].median),
                _f(stop / (stats["step"].median * 1e-6 * plan.experiment.steps), 3),
            ]
        )
    report.table(
        f"Joints: Manipulator (Euler 1 ms) + SMC, constant reference, {stop:g} s",
        [
            "joints",
            "FMI values/step",
            "co-sim us/step",
            "in-process us/step",
            "overhead (step)",
            "RTF (loop)",
        ],
        lines,
        "FMI values/step: the values the master sets and gets per step (every output is read for recording).",
    )


def step_section(report: Report, fmu_dir: Path, repeats: int, stop: float, work: Path) -> None:
    lines = []
    for h in COMM_STEPS:
        path = _with_step(SCENARIOS["euler"], h, work)
        plan = next(p for p in _plans(path, fmu_dir, stop) if p.name == "PPC_STSMC")
        integrator, substeps = _plant_settings(plan)
        stats = {k: Stat() for k in ("wall", "step", "in_wall", "in_step", "ratio")}
        for _ in range(repeats):
            wall, _, per_step, _ = cosim_run(plan)
            in_wall, in_loop, _ = inprocess_paper_run("PPC_STSMC", integrator, substeps, stop, h)
            stats["wall"].add(wall)
            stats["step"].add(per_step * 1e6)
            stats["in_wall"].add(in_wall)
            stats["in_step"].add(in_loop / plan.experiment.steps * 1e6)
            stats["ratio"].add(wall / in_wall)
        case = f"h = {h * 1e3:g} ms"
        rtf = Stat([stop / w for w in stats["wall"].values])
        for stat, quantity, unit in (
            (stats["wall"], "co-simulation wall", "s"),
            (rtf, "real-time factor (wall)", "1"),
            (stats["step"], "co-simulation loop per step", "us"),
            (stats["in_wall"], "in-process wall", "s"),
            (stats["in_step"], "in-process loop per step", "us"),
            (stats["ratio"], "FMI overhead ratio (wall)", "1"),
        ):
            report.add("communication step", case, quantity, unit, stat)
        lines.append(
            [
                f"{h * 1e3:g}",
                str(plan.experiment.steps),
                _f(stats["wall"].median),
                _f(rtf.median, 3),
                _f(stats["step"].median),
                _f(stats["in_step"].median),
                _f(stats["ratio"].median),
            ]
        )
    report.table(
        f"Communication step: PPC_STSMC paper run (Euler plant, 1 substep per step), {stop:g} s simulated",
        [
            "step ms",
            "steps",
            "co-sim wall s",
            "RTF",
            "co-sim us/step",
            "in-process us/step",
            "overhead (wall)",
        ],
        lines,
    )


def targets_section(report: Report, paper: dict) -> None:
    ppc = paper[("euler", "PPC_STSMC")]
    worst = max(paper.values(), key=lambda r: r["ratio"].median)
    lines = [
        [
            "FMI overhead, co-sim wall / in-process wall <= 1.15",
            f"{_f(min(r['ratio'].median for r in paper.values()))} to {_f(worst['ratio'].median)} "
            f"(PPC_STSMC Euler {_f(ppc['ratio'].median)})",
            "met" if worst["ratio"].median <= 1.15 else "not met",
        ],
        [
            "Paper run, PPC_STSMC: real-time factor >= 10 on one core",
            f"{_f(ppc['rtf'].median, 3)} (wall), {_f(ppc['rtf_cpu'].median, 3)} (CPU), {ppc['sim']:g} s runs",
            "met" if ppc["rtf"].median >= 10 else "not met",
        ],
    ]
    report.table("Targets (issue 6)", ["target", "measured (median)", ""], lines)


# --- output ----------------------------------------------------------------------------
def write_outputs(report: Report, machine: dict[str, str], args: argparse.Namespace, elapsed: float) -> Path:
    """The CSV (always) and, unless --no-markdown, benchmarks/RESULTS.md; returns the CSV path."""
    RESULTS_DIR.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    path = RESULTS_DIR / f"bench-{stamp}{'-quick' if args.quick else ''}.csv"
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(["section", "case", "quantity", "unit", "median", "min", "max", "repeats", "values"])
        for key, value in machine.items():
            writer.writerow(["machine", key, "", "", "", "", "", "", value])
        for row in report.rows:
            v = row.stat.values
            writer.writerow(
                [
                    row.section,
                    row.case,
                    row.quantity,
                    row.unit,
                    f"{row.stat.median:.6g}",
                    f"{min(v):.6g}" if v else "",
                    f"{max(v):.6g}" if v else "",
                    len(v),
                    " ".join(f"{x:.6g}" for x in v),
                ]
            )
    header = [
        "# Benchmark results",
        "",
        f"`make bench` (`.venv/bin/python benchmarks/run.py{' --quick' if args.quick else ''}`), "
        f"{time.strftime('%Y-%m-%d %H:%M')}, {args.repeats} repeats, medians; {elapsed / 60:.1f} min. "
        f"Raw values: `benchmarks/results/{path.name}`.",
        "",
        "Machine:",
        "",
        *(f"- {k}: {v}" for k, v in machine.items()),
        f"- load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())} (other processes "
        "may share the cores: wall times are then noisy, CPU times less so)",
        "",
    ]
    if not args.no_markdown:
        RESULTS_MD.write_text("\n".join(header) + "\n" + "\n".join(report.tables), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 repeats and shorter runs (a smoke test)")
    parser.add_argument(
        "--repeats", type=int, default=None, help="repeats per measurement (default 5; quick 3)"
    )
    parser.add_argument("--stop", type=float, default=None, help="simulated time of the paper runs, s (20)")
    parser.add_argument("--no-markdown", action="store_true", help="write the CSV only, not RESULTS.md")
    args = parser.parse_args(argv)
    args.repeats = args.repeats or (3 if args.quick else 5)
    stop = args.stop or (2.0 if args.quick else 20.0)
    short = 0.5 if args.quick else 2.0
    started = time.perf_counter()
    machine = machine_info()
    print("\n".join(f"{k}: {v}" for k, v in machine.items()), flush=True)
    report = Report()
    with tempfile.TemporaryDirectory(prefix="ppc_cosim_bench_") as tmp:
        work = Path(tmp)
        fmus3, fmus6 = work / "fmus3", work / "fmus6"
        print(f"building the FMUs from {Path(build_fmus.__code__.co_filename).parent} ...", flush=True)
        build_fmus(fmus3)
        build_fmus(fmus6, robot_urdf=ARM_6DOF_URDF, names=["Manipulator", "SMC"])
        paper = paper_section(report, fmus3, args.repeats, stop)
        split_section(report, fmus3, args.repeats, stop)
        joints_section(report, {3: fmus3, 6: fmus6}, args.repeats, short, work)
        step_section(report, fmus3, args.repeats, short, work)
        targets_section(report, paper)
    path = write_outputs(report, machine, args, time.perf_counter() - started)
    print(f"written {path}" + ("" if args.no_markdown else f" and {RESULTS_MD}"), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
