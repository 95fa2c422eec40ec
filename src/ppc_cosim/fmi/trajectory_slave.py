"""Base class of the slaves that publish a reference for the controllers (Reference, JointTrajectory).

Both output q_ref[i], dq_ref[i], ddq_ref[i] (what a controller reads) and ee_ref[1..3] at the
FMU's current time (set by the subclass's :meth:`TrajectorySlave._publish`), keep the experiment's
start and stop time for :meth:`ModelSlave.build`, and have that time as their whole FMU state.
"""

from __future__ import annotations

from .model_slave import ModelSlave

__all__ = ["TrajectorySlave"]


class TrajectorySlave(ModelSlave):
    """A :class:`ModelSlave` with the reference outputs and the experiment's time span."""

    start_time = 0.0
    stop_time: float | None = None
    time = 0.0

    def declare_reference_outputs(self, ee_text: str) -> None:
        """Register q_ref, dq_ref, ddq_ref and ee_ref (set them first); ``ee_text`` describes ee_ref."""
        self.vector("q_ref", "output", "rad", "Reference joint angle")
        self.vector("dq_ref", "output", "rad/s", "Reference joint velocity")
        self.vector("ddq_ref", "output", "rad/s2", "Reference joint acceleration")
        self.vector("ee_ref", "output", "m", ee_text)

    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        self.start_time = float(start_time)
        self.stop_time = None if stop_time is None else float(stop_time)

    def _publish(self, t: float) -> None:  # pragma: no cover - overridden
        """Set the time and the reference outputs at t (s)."""
        raise NotImplementedError

    def model_state(self) -> dict:
        return {"t": self.time}

    def restore_model_state(self, state: dict) -> None:
        self._publish(float(state["t"]))
