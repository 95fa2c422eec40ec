"""``ppc-cosim build`` for any robot (ppc_cosim.cosim.robot_build): which FMUs, errors naming the
user's file, and no partial FMU after a failed build."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest

from ppc_cosim.cli import main
from ppc_cosim.cosim import build
from ppc_cosim.cosim.build import RECIPES, build_fmus
from ppc_cosim.cosim.robot_build import fmus_for_robot, in_users_terms
from ppc_cosim.errors import PpcCosimError, RobotDescriptionError
from ppc_cosim.models.robots import ARM_6DOF_URDF, PAPER_URDF

NAMES = [r.name for r in RECIPES]


@pytest.fixture
def my_arm(tmp_path) -> Path:
    """The shipped 6-DoF URDF under a user's own file name."""
    return Path(shutil.copyfile(ARM_6DOF_URDF, tmp_path / "my_arm.urdf"))


def test_all_for_the_paper_arm_is_every_recipe():
    """For the paper's arm "all" is every recipe, Reference included, with nothing to note."""
    assert fmus_for_robot(PAPER_URDF, None, NAMES) == (NAMES, [])


def test_all_for_a_six_joint_arm_leaves_reference_out_in_one_line(my_arm):
    """For a 6-joint arm "all" is every recipe but Reference, and one note says so naming the file."""
    wanted, notes = fmus_for_robot(my_arm, None, NAMES)
    assert wanted == [n for n in NAMES if n != "Reference"]
    (note,) = notes
    assert note.startswith("Reference.fmu not built") and str(my_arm) in note and "JointTrajectory" in note


def test_naming_reference_for_a_six_joint_arm_is_refused_naming_the_file(my_arm, tmp_path, capsys):
    """`build --robot my_arm.urdf Reference` exits 1 with one line naming my_arm.urdf; no FMU is written."""
    out = tmp_path / "out"
    assert main(["build", "--robot", str(my_arm), "--out", str(out), "Reference"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(my_arm) in err and "6 joints" in err and "pythonfmu" not in err
    assert not out.exists()


def test_in_users_terms_names_the_users_file():
    """The build's temporary copies of robot.urdf (pythonfmu's and ours) become the user's path."""
    message = "/tmp/pythonfmu_ab12/robot.urdf has 6 joints; see /tmp/ppc_cosim_build_x9/robot.urdf"
    assert in_users_terms(message, Path("/home/me/arm.urdf")) == (
        "/home/me/arm.urdf has 6 joints; see /home/me/arm.urdf"
    )


def _skip_the_robot_check(monkeypatch) -> None:
    """Let Manipulator and Reference reach pythonfmu for a 6-joint arm: the Reference slave then refuses
    the robot inside pythonfmu's build, on pythonfmu's temporary copy of the URDF."""
    monkeypatch.setattr(build, "fmus_for_robot", lambda robot, names, known: (list(names), []))


def test_a_failure_inside_pythonfmu_names_the_users_file(my_arm, tmp_path, monkeypatch):
    """A slave refusing the robot in pythonfmu's build: one line naming my_arm.urdf, not a temporary copy."""
    _skip_the_robot_check(monkeypatch)
    with pytest.raises(PpcCosimError) as caught:
        build_fmus(tmp_path / "out", robot_urdf=my_arm, names=["Reference"])
    message = str(caught.value)
    assert message.startswith("Reference.fmu: ") and str(my_arm) in message
    assert "pythonfmu_" not in message and "\n" not in message


def test_a_failed_build_leaves_the_out_folder_as_it_was(my_arm, tmp_path, monkeypatch):
    """Manipulator builds, then Reference fails: the existing Manipulator.fmu keeps its bytes, no new
    FMU or staging folder appears."""
    out = tmp_path / "out"
    out.mkdir()
    good = out / "Manipulator.fmu"
    good.write_bytes(b"the good FMU of an earlier build")
    _skip_the_robot_check(monkeypatch)
    with pytest.raises(PpcCosimError):
        build_fmus(out, robot_urdf=my_arm, names=["Manipulator", "Reference"])
    assert sorted(p.name for p in out.iterdir()) == ["Manipulator.fmu"]
    assert good.read_bytes() == b"the good FMU of an earlier build"


def test_a_failed_build_into_a_new_folder_leaves_no_folder(my_arm, tmp_path, monkeypatch):
    """A build that fails into a folder it created removes that folder again."""
    _skip_the_robot_check(monkeypatch)
    with pytest.raises(PpcCosimError):
        build_fmus(tmp_path / "new", robot_urdf=my_arm, names=["Manipulator", "Reference"])
    assert not (tmp_path / "new").exists()


def test_a_successful_build_replaces_the_old_fmu(tmp_path):
    """A build that succeeds replaces an existing FMU of the same name and leaves only the FMUs."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "JointTrajectory.fmu").write_bytes(b"old")
    (path,) = build_fmus(out, robot_urdf=ARM_6DOF_URDF, names=["JointTrajectory"], stream=io.StringIO())
    assert path == out / "JointTrajectory.fmu" and path.read_bytes()[:2] == b"PK"
    assert [p.name for p in out.iterdir()] == ["JointTrajectory.fmu"]


def test_a_urdf_without_an_ee_frame_is_noted(tmp_path):
    """Without a frame named ee the build says which frame is the end effector, naming the file."""
    urdf = tmp_path / "no_ee.urdf"
    urdf.write_text(ARM_6DOF_URDF.read_text().replace('"ee"', '"tool0"'))
    _, notes = fmus_for_robot(urdf, ["Manipulator"], NAMES)
    assert notes == [f"{urdf}: no frame named 'ee': the end effector (ee, ee_ref) is the last frame, 'tool0'"]


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ('<parent link="link5"/>', '<parent link="link4"/>', r"joint 'joint6' does not continue the chain"),
        (
            'name="joint1" type="revolute"',
            'name="joint1" type="continuous"',
            "only revolute/prismatic joints",
        ),
        ('name="joint1" type="revolute"', 'name="joint1" type="floating"', "only revolute/prismatic joints"),
    ],
)
def test_a_bad_robot_is_refused_before_anything_is_built(tmp_path, old, new, expected):
    """A branched chain, a continuous or a floating joint is refused in one line naming the file."""
    urdf = tmp_path / "bad.urdf"
    urdf.write_text(ARM_6DOF_URDF.read_text().replace(old, new, 1))
    with pytest.raises(RobotDescriptionError, match=rf"^{tmp_path}/bad\.urdf: {expected}"):
        fmus_for_robot(urdf, None, NAMES)
