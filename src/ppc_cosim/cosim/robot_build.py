"""The robot side of ``ppc-cosim build``: which FMUs a URDF gets, errors naming the user's file,
and an output folder that receives the FMUs only when every one of them was built.

Every FMU but ``Reference`` works for any serial arm (docs/robots.md). ``Reference`` is the
paper's task-space path (eq. 33) through the yaw-pitch-pitch inverse kinematics: for another
robot a build of "all" leaves it out with one line saying so, and a build that names it is
refused in one line naming the user's URDF.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from ..errors import PpcCosimError, RobotDescriptionError
from ..models.reference import ReferenceTrajectory
from ..models.robot import RobotModel

__all__ = ["TASK_SPACE_REFERENCE", "fmus_for_robot", "in_users_terms", "staged_output"]

TASK_SPACE_REFERENCE = "Reference"
"""The one FMU tied to the paper's arm (its inverse kinematics needs a 3-joint yaw-pitch-pitch arm)."""

_BUILD_COPIES = re.compile(r"[^\s'\"]*(?:pythonfmu|ppc_cosim_build)_[^/\s'\"]*/robot\.urdf")
"""The robot description as the build's temporary copies name it (pythonfmu's and ours)."""


def fmus_for_robot(
    robot_urdf: Path, names: Sequence[str] | None, known: Sequence[str]
) -> tuple[list[str], list[str]]:
    """(the FMUs to build for ``robot_urdf``, one-line notes to show): ``names`` or, if None, ``known``
    less those the robot cannot have. Raises, naming ``robot_urdf``, for a bad description, an
    unknown name or a named FMU the robot cannot have."""
    unknown = [n for n in names or () if n not in known]
    if unknown:
        raise PpcCosimError(f"unknown FMU name(s) {unknown}: expected some of {sorted(known)}")
    robot = RobotModel.from_urdf(robot_urdf)  # fail early and clearly on a bad description
    notes = [note] if (note := robot.ee_frame_note()) else []
    wanted = list(names or known)
    if TASK_SPACE_REFERENCE in wanted:
        try:
            ReferenceTrajectory(robot)
        except RobotDescriptionError as exc:
            if names:
                raise RobotDescriptionError(f"{TASK_SPACE_REFERENCE}.fmu cannot be built: {exc}") from None
            wanted.remove(TASK_SPACE_REFERENCE)
            notes.append(
                f"{TASK_SPACE_REFERENCE}.fmu not built (the paper's task-space reference): {exc};"
                " JointTrajectory.fmu is the joint-space reference for this arm"
            )
    return wanted, notes


def in_users_terms(message: str, robot_urdf: Path) -> str:
    """``message`` with the build's temporary copies of the robot description named as the user's file."""
    return _BUILD_COPIES.sub(lambda _: str(robot_urdf), message)


@contextlib.contextmanager
def staged_output(out_dir: Path) -> Iterator[Path]:
    """A hidden staging folder inside ``out_dir`` to build the FMUs into.

    When the block ends normally every ``*.fmu`` in it replaces its namesake in ``out_dir``
    (a rename: an existing FMU is never left half written); when it raises, nothing in
    ``out_dir`` changes (and ``out_dir`` is removed again if this call created it empty).
    """
    created = not out_dir.exists()
    out_dir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".ppc_cosim_staging_", dir=out_dir))
    try:
        yield staging
        for fmu in sorted(staging.glob("*.fmu")):
            os.replace(fmu, out_dir / fmu.name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if created:
            with contextlib.suppress(OSError):
                out_dir.rmdir()  # only if empty: a failed build into a new folder leaves no folder
