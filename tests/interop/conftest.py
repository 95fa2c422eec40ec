"""A small closed loop over fmpy FMU2Slave objects, shared by the interop tests.

It is written here, independent of the project's master, so that the C host
(interop/c_host/host.c) and the FMU-state test compare against a loop whose
every call is visible: per step k, t = t0 + k h, the controller gets the
plant's q, dq and the reference's q_ref, dq_ref, ddq_ref, steps, and its tau
goes to the plant; then the plant and the reference step. The rows have the
C host's columns: time, tau[i], q[i], dq[i] (and q_ref[i] with a reference).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Instance:
    """One instantiated FMU, its value references by name and a setter of start values."""

    def __init__(self, path: Path, role: str, unzip_dir: Path, start: float) -> None:
        self.description = read_model_description(str(path))
        extract(str(path), unzipdir=str(unzip_dir))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.types = {v.name: v.type for v in self.description.modelVariables}
        self.slave = FMU2Slave(
            guid=self.description.guid,
            unzipDirectory=str(unzip_dir),
            modelIdentifier=self.description.coSimulation.modelIdentifier,
            instanceName=role,
        )
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=start)
        self.slave.enterInitializationMode()

    def vector(self, name: str) -> list[int]:
        """Value references of name[1], name[2], ... ."""
        refs = []
        while f"{name}[{len(refs) + 1}]" in self.vr:
            refs.append(self.vr[f"{name}[{len(refs) + 1}]"])
        return refs

    def set_start(self, name: str, value) -> None:
        """Set one start value (before initialisation ends), by the variable's type."""
        setter = {
            "Real": self.slave.setReal,
            "Integer": self.slave.setInteger,
            "Boolean": self.slave.setBoolean,
            "String": self.slave.setString,
        }[self.types[name]]
        setter([self.vr[name]], [value])


class ClosedLoop:
    """Plant, reference and (optionally) a controller FMU in the paper's step order."""

    def __init__(
        self,
        fmus: dict[str, Path],
        folder: Path,
        h: float = 1e-3,
        start: float = 0.0,
        sets: dict[str, dict[str, object]] | None = None,
    ) -> None:
        self.h, self.start = h, start
        self.roles = [role for role in ("plant", "reference", "controller") if role in fmus]
        self.fmus = {
            role: Instance(fmus[role], role, folder / f"{role}_{id(self)}", start) for role in self.roles
        }
        for role, values in (sets or {}).items():
            for name, value in values.items():
                self.fmus[role].set_start(name, value)
        for instance in self.fmus.values():
            instance.slave.exitInitializationMode()
        plant = self.plant = self.fmus["plant"]
        self.p_tau, self.p_q, self.p_dq = plant.vector("tau"), plant.vector("q"), plant.vector("dq")
        self.reference = self.fmus.get("reference")
        self.controller = self.fmus.get("controller")
        if self.reference:
            ref = self.reference
            self.r_q, self.r_dq, self.r_ddq = ref.vector("q_ref"), ref.vector("dq_ref"), ref.vector("ddq_ref")
        if self.controller:
            c = self.controller
            self.c_in = [c.vector(name) for name in ("q", "dq", "q_ref", "dq_ref", "ddq_ref")]
            self.c_tau = c.vector("tau")
        self.k = 0
        self.tau = plant.slave.getReal(self.p_tau)

    def row(self) -> list[float]:
        """time, tau (applied over the last step), q, dq (, q_ref) at the current communication point."""
        values = [self.start + self.k * self.h, *self.tau]
        values += self.plant.slave.getReal(self.p_q) + self.plant.slave.getReal(self.p_dq)
        if self.reference:
            values += self.reference.slave.getReal(self.r_q)
        return values

    def step(self) -> None:
        """One communication step from t = t0 + k h."""
        t, h = self.start + self.k * self.h, self.h
        plant = self.plant.slave
        if self.controller:
            ref = self.reference.slave
            signals = [
                plant.getReal(self.p_q),
                plant.getReal(self.p_dq),
                ref.getReal(self.r_q),
                ref.getReal(self.r_dq),
                ref.getReal(self.r_ddq),
            ]
            controller = self.controller.slave
            for refs, values in zip(self.c_in, signals, strict=True):
                controller.setReal(refs, values)
            controller.doStep(t, h)
            self.tau = controller.getReal(self.c_tau)
            plant.setReal(self.p_tau, self.tau)
        plant.doStep(t, h)
        if self.reference:
            self.reference.slave.doStep(t, h)
        self.k += 1

    def run(self, steps: int, first_row: bool = True) -> np.ndarray:
        """Step ``steps`` times; the rows after each step (and the current one first)."""
        rows = [self.row()] if first_row else []
        for _ in range(steps):
            self.step()
            rows.append(self.row())
        return np.array(rows)

    def get_states(self) -> dict:
        """fmi2GetFMUstate of every FMU, with the loop's own step counter and held tau."""
        return {
            "fmus": {role: inst.slave.getFMUstate() for role, inst in self.fmus.items()},
            "k": self.k,
            "tau": list(self.tau),
        }

    def set_states(self, states: dict) -> None:
        """fmi2SetFMUstate of every FMU and the loop's own counter."""
        for role, state in states["fmus"].items():
            self.fmus[role].slave.setFMUstate(state)
        self.k, self.tau = states["k"], list(states["tau"])

    def free(self) -> None:
        for instance in self.fmus.values():
            instance.slave.terminate()
            instance.slave.freeInstance()


@pytest.fixture
def closed_loop(tmp_path):
    """Factory of :class:`ClosedLoop` objects, freed at the end of the test."""
    loops: list[ClosedLoop] = []

    def make(fmus: dict[str, Path], **kwargs) -> ClosedLoop:
        loop = ClosedLoop(fmus, tmp_path, **kwargs)
        loops.append(loop)
        return loop

    yield make
    for loop in loops:
        loop.free()


@pytest.fixture
def paper_scenario(tmp_path, built_fmus):
    """paper_scenario(controllers, step=0.001, stop=2.0, master="jacobi", plant_start=None) -> a copy of
    scenarios/paper.toml in tmp_path with the session's FMUs, the given runs, grid, master and plant start."""
    import re

    text = (Path(__file__).resolve().parents[2] / "scenarios" / "paper.toml").read_text(encoding="utf-8")
    folder = next(iter(built_fmus.values())).parent
    count = [0]

    def write(
        controllers: list[str],
        step: float = 0.001,
        stop: float = 2.0,
        master: str = "jacobi",
        plant_start: str | None = None,
    ) -> Path:
        fmus = ", ".join(f'"{folder / name}.fmu"' for name in controllers)
        new = text.replace("../fmus/", f"{folder}/")
        for pattern, replacement in (
            (r"fmu = \[[^\]]*\]", f"fmu = [{fmus}]"),
            (r"(?m)^step = .*$", f"step = {step!r}"),
            (r"(?m)^stop = .*$", f"stop = {stop!r}"),
            (r"(?m)^algorithm = .*$", f'algorithm = "{master}"'),
            (r"(?m)^start = \{ integrator.*$", f"start = {plant_start}" if plant_start else None),
        ):
            if replacement is not None:
                new, found = re.subn(pattern, replacement, new)
                assert found == 1, f"scenarios/paper.toml changed: {pattern!r} matched {found} times"
        count[0] += 1
        path = tmp_path / f"paper_{count[0]}.toml"
        path.write_text(new, encoding="utf-8")
        return path

    return write
