"""Tests of ppc_cosim.models.plant: the uncertain manipulator of paper eq. 9 and Table 2."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from ppc_cosim.errors import NonFiniteError, ParameterError
from ppc_cosim.models.plant import ManipulatorPlant, PlantParameters

NO_UNCERTAINTY = {"coulomb": 0.0, "viscous": 0.0, "disturbance_amplitude": 0.0}


def independent_dynamics(model: pin.Model, q, dq, ddq):
    """M(q) ddq + C(q, dq) dq + G(q) from crba and rnea(q, dq, 0), independently of aba."""
    data = model.createData()
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    return mass @ ddq + pin.rnea(model, data, q, dq, np.zeros(model.nv))


@pytest.mark.parametrize("fixture", ["robot", "robot6"])
def test_acceleration_solves_the_equation_of_motion(fixture, request):
    """ddq satisfies M ddq + C dq + G + Fr = tau - tau_d with the true (scaled) model, for 3 and 6 joints."""
    robot = request.getfixturevalue(fixture)
    n = robot.n
    params = PlantParameters(
        mismatch=0.2, coulomb=0.1, viscous=2.0, disturbance_amplitude=np.arange(4, 4 + n)
    )
    plant = ManipulatorPlant(robot, params)
    rng = np.random.default_rng(5)
    q, dq, tau = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-30, 30, n)
    t = 0.7
    ddq = plant.acceleration(t, q, dq, tau)
    true_model = robot.model.copy()
    for i in range(1, true_model.njoints):
        inertia = true_model.inertias[i]
        true_model.inertias[i] = pin.Inertia(inertia.mass / 0.8, inertia.lever, inertia.inertia / 0.8)
    friction = 0.1 * np.sign(dq) + 2.0 * dq
    disturbance = np.arange(4, 4 + n) * np.sin(t)
    np.testing.assert_allclose(
        independent_dynamics(true_model, q, dq, ddq) + friction, tau - disturbance, atol=1e-9
    )


def test_mismatch_scales_the_true_model_by_one_over_one_minus_mismatch(robot):
    """The true M, C dq and G are the nominal ones times exactly 1/(1 - mismatch) (dM = 0.2 M)."""
    plant = ManipulatorPlant(robot, PlantParameters(mismatch=0.2))
    q, dq = np.array([0.3, 0.9, -1.2]), np.array([0.4, -0.2, 0.5])
    true_mass = plant.true_model.mass_matrix(q)
    np.testing.assert_allclose(true_mass - robot.mass_matrix(q), 0.2 * true_mass, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(
        plant.true_model.nonlinear_effects(q, dq), robot.nonlinear_effects(q, dq) / 0.8, rtol=1e-12
    )
    assert plant.params.inertia_scale == 1.0 / 0.8


def test_friction_and_disturbance_follow_table2(robot):
    """Fr = 0.1 sgn(dq) + 2 dq with sgn(0) = 0, and tau_d = [4, 5, 6] sin(t)."""
    plant = ManipulatorPlant(robot)
    np.testing.assert_allclose(plant.friction(np.array([0.5, 0.0, -2.0])), [1.1, 0.0, -4.1])
    np.testing.assert_allclose(plant.disturbance(0.3), np.array([4.0, 5.0, 6.0]) * np.sin(0.3))


def total_energy(plant: ManipulatorPlant) -> float:
    """Kinetic plus potential energy of the true robot, J."""
    model = plant.true_model
    return model.kinetic_energy(plant.q, plant.dq) + model.potential_energy(plant.q)


@pytest.mark.parametrize("fixture", ["robot", "robot6"])
def test_energy_is_conserved_without_friction_disturbance_and_torque(fixture, request):
    """With Fr, tau_d and tau off, RK4 keeps the energy to 1e-9 relative over 2 s of free swinging."""
    robot = request.getfixturevalue(fixture)
    plant = ManipulatorPlant(
        robot,
        PlantParameters(**NO_UNCERTAINTY, substeps=4),
        q0=np.full(robot.n, 0.4),
        dq0=np.full(robot.n, 0.5),
    )
    energy0 = total_energy(plant)
    tau = np.zeros(robot.n)
    worst = 0.0
    for k in range(2000):
        plant.step(k * 1e-3, 1e-3, tau)
        worst = max(worst, abs(total_energy(plant) - energy0))
    assert np.max(np.abs(plant.q - 0.4)) > 0.1, "the arm must actually move for the check to mean something"
    assert worst / abs(energy0) < 1e-9


def test_friction_dissipates_energy(robot):
    """With viscous friction on and no torque or disturbance, the energy never increases."""
    plant = ManipulatorPlant(
        robot, PlantParameters(coulomb=0.1, viscous=2.0, disturbance_amplitude=0.0), dq0=np.full(3, 0.5)
    )
    energy = total_energy(plant)
    for k in range(500):
        plant.step(k * 1e-3, 1e-3, np.zeros(3))
        new = total_energy(plant)
        assert new <= energy + 1e-12
        energy = new


def test_euler_is_the_papers_explicit_euler(robot):
    """The 'euler' integrator is q+ = q + h dq, dq+ = dq + h ddq(t, q, dq) per substep."""
    plant = ManipulatorPlant(robot, PlantParameters(integrator="euler", substeps=1), dq0=np.full(3, 0.1))
    q, dq, tau = plant.q.copy(), plant.dq.copy(), np.array([1.0, 300.0, 50.0])
    ddq = plant.acceleration(0.2, q, dq, tau)
    plant.step(0.2, 1e-3, tau)
    np.testing.assert_array_equal(plant.q, q + 1e-3 * dq)
    np.testing.assert_array_equal(plant.dq, dq + 1e-3 * ddq)


@pytest.mark.parametrize("fixture", ["robot", "robot6"])
def test_rk4_step_is_the_classical_formula_on_acceleration(fixture, request):
    """Without a reversal, a step is classical RK4 of acceleration() on arrays, bit for bit (3, 6 joints)."""
    robot = request.getfixturevalue(fixture)
    n = robot.n
    dq0 = np.linspace(0.5, 1.0, n)  # far enough from zero for no Coulomb reversal within h
    plant = ManipulatorPlant(robot, PlantParameters(disturbance_amplitude=0.5), dq0=dq0)
    q, dq, tau, t, h = plant.q.copy(), plant.dq.copy(), np.linspace(-2.0, 3.0, n), 0.3, 1e-4
    sign = np.sign(dq)
    a1 = plant.acceleration(t, q, dq, tau, sign)
    q2, dq2 = q + 0.5 * h * dq, dq + 0.5 * h * a1
    a2 = plant.acceleration(t + 0.5 * h, q2, dq2, tau, sign)
    q3, dq3 = q + 0.5 * h * dq2, dq + 0.5 * h * a2
    a3 = plant.acceleration(t + 0.5 * h, q3, dq3, tau, sign)
    q4, dq4 = q + h * dq3, dq + h * a3
    a4 = plant.acceleration(t + h, q4, dq4, tau, sign)
    plant.step(t, h, tau)
    np.testing.assert_array_equal(np.sign(plant.dq), sign)  # the premise: no reversal
    np.testing.assert_array_equal(plant.q, q + h / 6.0 * (dq + 2.0 * dq2 + 2.0 * dq3 + dq4))
    np.testing.assert_array_equal(plant.dq, dq + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))


def test_rk4_converges_at_fourth_order_on_smooth_dynamics(robot):
    """Without Coulomb friction, halving the RK4 step divides the error by about 16."""
    params = {"coulomb": 0.0, "viscous": 2.0, "disturbance_amplitude": 5.0}

    def final_q(h: float) -> np.ndarray:
        plant = ManipulatorPlant(robot, PlantParameters(**params, substeps=1), dq0=np.full(3, 1.0))
        for k in range(round(0.5 / h)):
            plant.step(k * h, h, np.zeros(3))
        return plant.q

    exact = final_q(0.5 / 4096)
    errors = [np.max(np.abs(final_q(h) - exact)) for h in (0.02, 0.01, 0.005)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(12.0 < r < 20.0 for r in ratios), ratios


def test_state_save_and_restore_is_exact(robot):
    """get_state/set_state restores the plant so the same steps give identical states."""
    plant = ManipulatorPlant(robot)
    for k in range(10):
        plant.step(k * 1e-3, 1e-3, np.array([0.0, 250.0, 40.0]))
    saved = plant.get_state()
    for k in range(10, 20):
        plant.step(k * 1e-3, 1e-3, np.array([0.0, 250.0, 40.0]))
    first = plant.q.copy()
    plant.set_state(saved)
    for k in range(10, 20):
        plant.step(k * 1e-3, 1e-3, np.array([0.0, 250.0, 40.0]))
    np.testing.assert_array_equal(plant.q, first)


def test_non_finite_torque_and_divergence_are_detected(robot):
    """A NaN torque, or a torque that makes the state diverge, raises NonFiniteError and keeps the state."""
    plant = ManipulatorPlant(robot)
    q = plant.q.copy()
    with pytest.raises(NonFiniteError, match="tau"):
        plant.step(0.0, 1e-3, np.array([np.nan, 0.0, 0.0]))
    for huge in (1e7, 1e12):
        with pytest.raises(NonFiniteError, match="diverged"):
            plant.step(0.0, 1e-3, np.array([0.0, huge, 0.0]))
    np.testing.assert_array_equal(plant.q, q)


def test_a_torque_of_the_wrong_length_is_rejected(robot):
    """A torque vector without one element per joint raises ParameterError naming tau; the state stays."""
    plant = ManipulatorPlant(robot)
    q = plant.q.copy()
    for tau in (np.zeros(2), np.zeros(4), 1.0):
        with pytest.raises(ParameterError, match=r"tau = .* expected 3 numbers"):
            plant.step(0.0, 1e-3, tau)
    np.testing.assert_array_equal(plant.q, q)


def test_the_integrators_friction_branch_is_numpys_sign():
    """The step's sgn, on floats, is np.sign: -1, 0 (also for -0.0), 1, and NaN for NaN."""
    from ppc_cosim.models.plant import _signs

    values = [2.5, -1e-300, 0.0, -0.0, float("inf"), float("-inf"), float("nan")]
    expected = np.sign(np.array(values))
    got = np.array(_signs(values))
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(np.signbit(got), np.signbit(expected))


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("mismatch", 1.0, "mismatch = 1.0 is invalid: expected a number < 1"),
        ("integrator", "rk45", "integrator = 'rk45' is invalid: expected one of rk4, euler"),
        ("substeps", 0, "substeps = 0 is invalid: expected an integer >= 1"),
        ("substeps", 2.5, "substeps = 2.5 is invalid"),
        ("disturbance_frequency", float("nan"), "disturbance_frequency = nan is invalid"),
    ],
)
def test_bad_parameters_name_field_value_and_range(field, value, message):
    """Each bad plant parameter raises ParameterError naming the field, the value and what is allowed."""
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        PlantParameters(**{field: value})


def test_bad_vectors_name_the_field(robot):
    """A friction vector of the wrong length or a negative coefficient is rejected by name."""
    with pytest.raises(ParameterError, match="coulomb"):
        ManipulatorPlant(robot, PlantParameters(coulomb=(0.1, 0.1)))
    with pytest.raises(ParameterError, match=r"viscous.*>= 0"):
        ManipulatorPlant(robot, PlantParameters(viscous=-1.0))


def test_rk4_resolves_coulomb_velocity_reversals(robot):
    """With sgn friction and joint-speed reversals, 1 RK4 substep per ms agrees with 16 to 1e-10 rad."""
    from ppc_cosim.models.paper import paper_initial_state

    q0, dq0 = paper_initial_state(robot)

    def run(substeps: int) -> tuple[np.ndarray, int]:
        plant = ManipulatorPlant(robot, PlantParameters(substeps=substeps), q0=q0, dq0=dq0)
        reversals = 0
        for k in range(1000):
            t = k * 1e-3
            tau = robot.gravity(plant.q) + 30 * np.sin(3 * np.pi * t) * np.array([1.0, 1.0, 0.5])
            before = np.sign(plant.dq)
            plant.step(t, 1e-3, tau)
            reversals += int(np.sum(np.sign(plant.dq) != before))
        return plant.q, reversals

    coarse, reversals = run(1)
    fine, _ = run(16)
    assert reversals >= 3, "the check needs velocity reversals"
    np.testing.assert_allclose(coarse, fine, atol=1e-10, rtol=0)


def test_sensor_noise_is_gaussian_seeded_and_off_by_default(robot):
    """measure() adds N(0, std^2) noise per joint, reproducible from the seed, exact when std = 0."""
    quiet = ManipulatorPlant(robot)
    q, dq = quiet.measure()
    np.testing.assert_array_equal(q, quiet.q)
    np.testing.assert_array_equal(dq, quiet.dq)
    params = PlantParameters(noise_q_std=(1e-3, 2e-3, 0.0), noise_dq_std=0.01, noise_seed=7)
    noisy = ManipulatorPlant(robot, params)
    samples = np.array([noisy.measure()[0] - noisy.q for _ in range(4000)])
    np.testing.assert_allclose(samples.std(axis=0), [1e-3, 2e-3, 0.0], rtol=0.05, atol=1e-15)
    assert np.all(np.abs(samples.mean(axis=0)) < 1e-4)
    again = ManipulatorPlant(robot, params)
    np.testing.assert_array_equal(again.measure()[0] - again.q, samples[0])
    saved = noisy.get_state()
    first = noisy.measure()
    noisy.set_state(saved)
    np.testing.assert_array_equal(noisy.measure()[0], first[0])


def test_noise_parameters_are_validated(robot):
    """A negative noise level or seed is rejected by name."""
    with pytest.raises(ParameterError, match="noise_seed"):
        PlantParameters(noise_seed=-1)
    with pytest.raises(ParameterError, match="noise_q_std"):
        ManipulatorPlant(robot, PlantParameters(noise_q_std=-1.0))
