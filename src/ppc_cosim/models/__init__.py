"""The models: plain numpy + Pinocchio, no FMI, no command line.

- :mod:`.robot`: one URDF -> dynamics and end-effector kinematics (:class:`RobotModel`);
- :mod:`.plant`: the uncertain manipulator (paper eq. 9, Table 2);
- :mod:`.reference`: the task (eq. 33) through inverse kinematics, one instant or many at once;
- :mod:`.reference_grid`: the reference looked up on a stepping host's grid, computed a block at a time;
- :mod:`.laws`: the proposed controller and the SMC, TSMC, FTSMC baselines;
- :mod:`.params`: validation helpers of the frozen parameter dataclasses;
- :mod:`.paper`: the paper's initial state and Table 4.

Every FMU carries this package, :mod:`ppc_cosim.fmi` and :mod:`ppc_cosim.errors`, and nothing else.
"""
