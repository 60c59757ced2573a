"""The compiled measurement and process models against the numpy reference, and the analytic
process Jacobian against finite differences."""

import numba  # noqa: F401  (a dependency: without it these tests fail, they do not skip)
import numpy as np
import pytest

from seasnake_edu.datasets import synthetic_trial
from seasnake_edu.estimation import BODY_FRAMES, SnakeEstimator, SnakeModel, kernel, quaternion
from seasnake_edu.estimation.chain import chain_frames, virtual_chassis_fast

N = 16


def random_state(model, rng, spread=0.8):
    x = model.initial_state(
        rng.uniform(-spread, spread, N), quaternion.normalize(rng.normal(size=4))
    )
    x[:3], x[7:13] = 3 * rng.normal(size=3), rng.normal(size=6)
    x[13 + N :] = rng.normal(size=2 * N)
    return x


def jacobian_rows(x):
    """The rows of a forward-difference Jacobian: the kernel's shared-chain paths."""
    return np.vstack([x, x + np.diag(1e-6 * np.maximum(np.abs(x), 1.0))])


def models(frame, previous=None):
    fast, ref = SnakeModel(N, body_frame=frame), SnakeModel(N, body_frame=frame, compiled=False)
    assert fast.compiled and not ref.compiled
    if previous is not None:
        fast.previous_body = ref.previous_body = previous
    return fast, ref


def assert_close(fast, ref, what):
    scale = max(1.0, float(np.max(np.abs(ref))))
    np.testing.assert_allclose(fast, ref, rtol=1e-10, atol=1e-10 * scale, err_msg=what)


@pytest.mark.parametrize("frame", BODY_FRAMES)
def test_compiled_measurements_equal_numpy(frame):
    rng = np.random.default_rng(11)
    fast, ref = models(frame)
    x = random_state(ref, rng)
    # Jacobian rows (shared chains), unrelated sigma-point-like rows, and a wide spread.
    X = np.vstack(
        [jacobian_rows(x), x + 0.2 * rng.normal(size=(20, x.size)), random_state(ref, rng, 1.5)]
    )
    for prev in (np.eye(3), quaternion.rotation_matrix(quaternion.normalize(rng.normal(size=4)))):
        fast.previous_body = ref.previous_body = prev
        assert_close(fast.hx(X), ref.hx(X), f"{frame}: batch")
        assert_close(fast.hx(X[5]), ref.hx(X[5]), f"{frame}: one state")
        assert fast.hx(X[5]).shape == (7 * N,)


def test_compiled_measurements_of_straight_and_nearly_straight_snakes():
    # A straight chain has equal spreads across the body: the virtual chassis keeps the
    # previous frame's y axis (projected); nearly straight is the eigenvector gap's edge.
    rng = np.random.default_rng(12)
    prev = quaternion.rotation_matrix(quaternion.from_axis_angle([1.0, 0.2, 0.1], 0.7))
    fast, ref = models("virtual_chassis", prev)
    for spread in (0.0, 1e-7, 1e-3):
        x = random_state(ref, rng)
        x[13 : 13 + N] = spread * rng.normal(size=N)
        X = jacobian_rows(x)
        assert_close(fast.hx(X), ref.hx(X), f"joint angles of size {spread}")


def test_flat_circle_is_handed_to_the_numpy_code():
    # Alternate joints bent by ±45° close the chain into a regular octagon: equal spreads
    # in its plane, the case the kernel leaves to the reference code.
    theta = np.zeros(N)
    theta[::2] = np.radians(45.0) * (-1.0) ** np.arange(N // 2)
    _, p = chain_frames(theta[None])
    s = np.linalg.svd(p[0] - p[0].mean(axis=0), compute_uv=False)
    assert s[0] - s[1] <= 1e-4 * s[0], f"not a flat circle: spreads {s}"
    fast, ref = models("virtual_chassis")
    x = ref.initial_state(theta)
    x[13 + N :] = np.random.default_rng(13).normal(size=2 * N)
    Z = np.empty((1, 7 * N))
    status = kernel.measurement_batch(x[None], np.eye(3), 0, N, 0.0273, 0.0366, Z)
    assert status == kernel.FALLBACK
    np.testing.assert_array_equal(fast.hx(x), ref.hx(x))
    np.testing.assert_array_equal(fast.body_rotation(theta), ref.body_rotation(theta))


@pytest.mark.parametrize("frame", BODY_FRAMES)
def test_non_finite_states_behave_as_in_numpy(frame):
    rng = np.random.default_rng(14)
    fast, ref = models(frame)
    x = random_state(ref, rng)
    for column in (0, 4, 8, 11, 13 + 3, 13 + N + 2, 13 + 2 * N + 7):
        for bad in (np.nan, np.inf):
            check_row(fast, ref, x, column, bad)


def check_row(fast, ref, x, column, bad):
    """A non-finite entry gives the numpy code's result (or its error), NaNs and all."""
    X = jacobian_rows(x)[:4].copy()
    X[2, column] = bad
    with np.errstate(all="ignore"):  # the numpy code warns on the NaN arithmetic
        try:
            expected = ref.hx(X)
        except np.linalg.LinAlgError:
            with pytest.raises(np.linalg.LinAlgError):
                fast.hx(X)
            return
        np.testing.assert_array_equal(fast.hx(X), expected, err_msg=f"column {column} = {bad}")


@pytest.mark.parametrize("frame", BODY_FRAMES)
def test_compiled_body_frame_equals_numpy(frame):
    rng = np.random.default_rng(15)
    fast, ref = models(frame)
    for theta in (rng.uniform(-1.2, 1.2, N), np.zeros(N), 1e-4 * rng.normal(size=N)):
        for prev in (np.eye(3), np.diag([-1.0, -1.0, 1.0])):
            assert_close(fast.body_rotation(theta, prev), ref.body_rotation(theta, prev), frame)
    if frame == "virtual_chassis":  # and it is the virtual chassis of the chain's points
        theta = rng.uniform(-1.2, 1.2, N)
        _, p = chain_frames(theta[None])
        V, _ = virtual_chassis_fast(p, np.eye(3))
        np.testing.assert_allclose(fast.body_rotation(theta, np.eye(3)), V[0], atol=1e-12)


def test_compiled_process_model_equals_numpy():
    rng = np.random.default_rng(16)
    fast, ref = SnakeModel(N), SnakeModel(N, compiled=False)
    X = rng.normal(size=(40, fast.dim_x))
    X[:, 7:10] *= rng.choice([0.0, 1e-8, 1e-3, 1.0, 30.0], size=(40, 1))  # every rate branch
    cmd = rng.normal(size=N)
    cmd[[2, 9]] = np.nan  # joints without a command
    for dt in (0.0, 0.02, 0.3):
        for c in (None, cmd):
            np.testing.assert_allclose(fast.fx(X, dt, c), ref.fx(X, dt, c), rtol=1e-14, atol=1e-15)
            np.testing.assert_allclose(fast.fx(X[3], dt, c), ref.fx(X[3], dt, c), rtol=1e-14)
    X[4, 20] = np.nan  # a non-finite row: the numpy code, NaNs where it puts them
    np.testing.assert_array_equal(fast.fx(X, 0.02, cmd), ref.fx(X, 0.02, cmd))


@pytest.mark.parametrize("rate", [0.0, 1e-5, 0.5, 4.0, 60.0])
def test_process_jacobian_equals_central_differences(rate):
    rng = np.random.default_rng(17)
    model = SnakeModel(N, command_blend=0.3)
    x = random_state(model, rng)
    x[3:7] *= 1.3  # off the unit sphere, as a perturbed state is
    x[7:10] = rate * quaternion.normalize(rng.normal(size=3))
    cmd = rng.normal(size=N)
    cmd[[0, 5]] = np.nan
    for c in (None, cmd):
        h = 1e-6
        E = h * np.eye(model.dim_x)
        fd = np.array([model.fx(x + e, 0.02, c) - model.fx(x - e, 0.02, c) for e in E]).T / (2 * h)
        F = model.F(x, 0.02, c)
        np.testing.assert_allclose(F, fd, atol=2e-8, err_msg=f"|ω| = {rate}")


def run_filter(trial, kind, compiled, analytic_F=True, steps=80):
    """Per step: state, standard deviations, flags of the rejected sensors."""
    est = SnakeEstimator(N, filter=kind)
    est.model.compiled = est._outliers.compiled = compiled
    out = []
    for k in range(steps):
        est.update(
            trial.position[k],
            trial.accelerometer[k],
            trial.gyro[k],
            trial.dt,
            trial.commanded_velocity[k],
        )
        if k == 0 and not analytic_F:
            est.filter.F = None  # the filter's own numerical process Jacobian
        out.append(np.concatenate([est.x, np.sqrt(np.diag(est.P)), est.rejected.ravel()]))
    assert est.n_resets == 0
    return np.array(out)


@pytest.fixture(scope="module")
def faulty_trial():
    trial = synthetic_trial("mixed", seed=1, duration=10.0)
    rng = np.random.default_rng(18)
    trial.position[:, 5] = np.nan  # a silent encoder
    trial.accelerometer[:, 9] *= -1.0  # a flipped accelerometer, for the outlier test
    lost = rng.random(trial.gyro.shape[:2]) < 0.2
    trial.gyro[lost] = np.nan  # and many lost gyro readings
    return trial


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["ekf", "ukf", "ssukf"])
def test_filters_agree_step_by_step_with_the_numpy_models(faulty_trial, kind):
    fast = run_filter(faulty_trial, kind, compiled=True)
    ref = run_filter(faulty_trial, kind, compiled=False)
    # The EKF's numerical measurement Jacobian divides rounding by its 1e-6 step.
    tol = 1e-6 if kind == "ekf" else 1e-8
    np.testing.assert_allclose(fast, ref, rtol=0, atol=tol)
    n = fast.shape[1] - 2 * N
    assert fast[:, n:].any(), "no sensor was rejected: the outlier path was not exercised"


@pytest.mark.slow
def test_ekf_with_the_analytic_process_jacobian_agrees_with_the_numerical_one(faulty_trial):
    analytic = run_filter(faulty_trial, "ekf", compiled=False)
    numerical = run_filter(faulty_trial, "ekf", compiled=False, analytic_F=False)
    np.testing.assert_allclose(analytic, numerical, rtol=0, atol=1e-5)


# With no sensor discarded from the statistics, one outlier among 16 scores at most
# (16 - 1)² / 16 ≈ 14: a lower threshold lets it be flagged.
@pytest.mark.parametrize(
    "n_discard, threshold, n_bad", [(None, 50.0, 3), (0, 10.0, 1), (3, 50.0, 3)]
)
def test_compiled_outlier_flags_equal_numpy(n_discard, threshold, n_bad):
    from seasnake_edu.estimation import OutlierRejection, leave_one_out_distances
    from seasnake_edu.estimation.outlier_kernel import woodbury_flags

    rng = np.random.default_rng(19)
    blocks = SnakeModel(N).imu_blocks()
    groups = [np.arange(N), np.arange(N, 2 * N)]
    fast = OutlierRejection(blocks, threshold, n_discard, groups=groups)
    ref = OutlierRejection(blocks, threshold, n_discard, groups=groups)
    ref.compiled = False
    assert fast.compiled
    n_flagged = 0
    for trial in range(30):
        used = rng.random(7 * N) > (0.0 if trial < 5 else 0.1)  # some sensors missing
        m = int(used.sum())
        A = rng.normal(size=(m, m))
        S = A @ A.T + m * np.eye(m)
        y = rng.multivariate_normal(np.zeros(m), S)
        pos = np.cumsum(used) - 1
        for b in rng.choice(len(blocks), n_bad, replace=False):  # corrupted sensors
            rows = blocks[b][used[blocks[b]]]
            y[pos[rows]] += 30.0 * np.sqrt(m) * rng.normal(size=rows.size)
        Sinv = np.linalg.inv(S)
        flags = fast(y, S, used, Sinv)
        np.testing.assert_array_equal(flags, ref(y, S, used, Sinv), err_msg=f"case {trial}")
        n_flagged += int(flags.sum())
        # The distances themselves, against one inversion per sensor.
        local = pos[np.stack(blocks)][np.all(used[np.stack(blocks)], axis=1)]
        dist, found = np.empty(len(local)), np.empty(len(local), dtype=bool)
        woodbury_flags(y, Sinv, local, np.zeros(len(local), np.int64), 1, 50.0, -1, found, dist)
        naive = leave_one_out_distances(y, S, list(local), method="naive")
        np.testing.assert_allclose(dist, naive, rtol=1e-9)
    assert n_flagged > 0, "no sensor flagged: the comparison tested nothing"


def test_without_numba_the_numpy_code_runs_with_a_warning(monkeypatch):
    monkeypatch.setattr(kernel, "AVAILABLE", False)
    with pytest.warns(RuntimeWarning, match="numba is not installed"):
        model = SnakeModel(N)
    assert not model.compiled
    with pytest.raises(ValueError, match="compiled=True needs numba"):
        SnakeModel(N, compiled=True)
    x = model.initial_state(np.full(N, 0.3))
    np.testing.assert_array_equal(model.hx(x), SnakeModel(N, compiled=False).hx(x))
