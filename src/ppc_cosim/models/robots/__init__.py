"""Robot descriptions shipped with the package (URDF files)."""

from __future__ import annotations

from pathlib import Path

ROBOTS_DIR = Path(__file__).resolve().parent
PAPER_URDF = ROBOTS_DIR / "paper_3dof.urdf"
"""The paper's 3-DoF RRR arm (Table 1), conventions of docs/paper-model.md section 1."""
ARM_6DOF_URDF = ROBOTS_DIR / "arm_6dof.urdf"
"""A generic 6-DoF serial arm used to show nothing is tied to three joints."""
