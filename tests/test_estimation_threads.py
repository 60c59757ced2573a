"""The estimator as a user gets it: one BLAS thread during its calls, the same numbers.

Also the compiled pieces added for speed (process Jacobian, quaternion constraint,
leave-one-out distances of blocks of mixed sizes) against their numpy references.
"""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from seasnake_edu.datasets import synthetic_trial
from seasnake_edu.estimation import (
    SnakeEstimator,
    SnakeModel,
    blas_threads,
    leave_one_out_distances,
    outlier_kernel,
)


@pytest.fixture(scope="module")
def trial():
    # Lost packets, a sign-flipped IMU and a silent encoder: the outlier and Schur paths run.
    t = synthetic_trial("mixed", duration=0.8, seed=3, n_modules=8).with_flipped_imus([5])
    return t.with_dropped_modules([3], start=0.2, stop=0.4)


def _run(trial, kind, probe=None):
    est = SnakeEstimator.for_trial(trial, filter=kind)
    if probe is not None:
        hx = est.model.hx

        def watched(X):
            probe.append(blas_threads.blas_thread_counts())
            return hx(X)

        est.model.hx = watched
    xs, rejected = [], []
    for k in range(trial.n_steps):
        est.update(
            trial.position[k],
            trial.accelerometer[k],
            trial.gyro[k],
            trial.dt,
            trial.commanded_velocity[k],
        )
        xs.append(est.x.copy())
        rejected.append(est.rejected.copy())
    return np.array(xs), np.array(rejected)


@pytest.mark.parametrize("kind", ["ekf", "ssukf"])
def test_same_numbers_with_and_without_the_thread_control(trial, kind):
    with threadpool_limits(limits=2, user_api="blas"):
        assert set(blas_threads.blas_thread_counts().values()) == {2}
        with blas_threads.thread_control(False):
            seen_off = []
            x_off, rej_off = _run(trial, kind, seen_off)
        seen_on = []
        x_on, rej_on = _run(trial, kind, seen_on)
        # The control lowered BLAS to one thread inside the filter and put 2 back after.
        assert all(set(c.values()) == {1} for c in seen_on)
        assert all(set(c.values()) == {2} for c in seen_off)
        assert set(blas_threads.blas_thread_counts().values()) == {2}
    with threadpool_limits(limits=1, user_api="blas"), blas_threads.thread_control(False):
        x_single, rej_single = _run(trial, kind)
    # With the control, the numbers are exactly those of a process with one BLAS thread...
    np.testing.assert_array_equal(x_on, x_single)
    np.testing.assert_array_equal(rej_on, rej_single)
    # ...and those of two threads up to rounding: BLAS splits its sums differently. The
    # first step agrees to 1e-13; the EKF's numerical measurement Jacobian divides rounding
    # by its 1e-6 step, so over the 40 steps its states drift apart by up to 3e-5 of their
    # range (measured), the SSUKF's by 1e-10.
    assert rej_on.any(), "the trial should make outlier detection reject something"
    np.testing.assert_array_equal(rej_on, rej_off)
    scale = np.maximum(np.abs(x_off).max(axis=0), 1.0)
    np.testing.assert_allclose(x_on[0], x_off[0], rtol=0, atol=1e-13 * scale.max())
    tol = 3e-4 if kind == "ekf" else 1e-8
    assert np.all(np.abs(x_on - x_off) <= tol * scale), np.abs(x_on - x_off).max()


def test_thread_counts_are_restored_after_an_error():
    est = SnakeEstimator(4)
    with threadpool_limits(limits=2, user_api="blas"):
        with pytest.raises(ValueError, match="position must have shape"):
            est.update(np.zeros(5), np.zeros((4, 3)), np.zeros((4, 3)), 0.02)
        assert set(blas_threads.blas_thread_counts().values()) == {2}
    with pytest.raises(TypeError, match="True or False"):
        with blas_threads.thread_control("yes"):
            pass


def test_a_plain_process_keeps_its_threads_outside_the_estimator():
    """No thread variable set, as a new user's ``python``: 1 thread inside, default outside."""
    code = textwrap.dedent(
        """
        import json
        from seasnake_edu.datasets import synthetic_trial
        from seasnake_edu.estimation import SnakeEstimator, blas_threads
        trial = synthetic_trial("slither", duration=0.1)
        est = SnakeEstimator.for_trial(trial, filter="ekf")
        before = set(blas_threads.blas_thread_counts().values())
        inside = []
        hx = est.model.hx
        est.model.hx = lambda X: inside.append(blas_threads.blas_thread_counts()) or hx(X)
        for k in range(trial.n_steps):
            est.update(trial.position[k], trial.accelerometer[k], trial.gyro[k], trial.dt)
        after = set(blas_threads.blas_thread_counts().values())
        print(json.dumps([sorted(before), sorted({n for c in inside for n in c.values()}),
                          sorted(after)]))
        """
    )
    env = {k: v for k, v in os.environ.items() if not k.endswith("NUM_THREADS")}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    before, inside, after = json.loads(out.stdout.strip().splitlines()[-1])
    expected = [os.cpu_count()] if os.cpu_count() > 1 else [1]
    assert before == after == expected
    assert inside == [1]


def test_compiled_process_jacobian_and_constraint_match_numpy():
    rng = np.random.default_rng(7)
    compiled, reference = SnakeModel(16), SnakeModel(16, compiled=False)
    assert compiled.compiled
    for k in range(12):
        x = compiled.initial_state(0.3 * rng.normal(size=16))
        x[3:7] = rng.normal(size=4)  # not of unit length: the constraint's job
        x[7:10] = rng.normal(size=3) * [1e-7, 0.5, 20.0][k % 3]  # all three series branches
        x[13:] = rng.normal(size=48)
        cmd = None if k % 2 else np.where(rng.random(16) < 0.3, np.nan, 0.2)
        np.testing.assert_allclose(
            compiled.F(x, 0.02, cmd), reference.F(x, 0.02, cmd), rtol=1e-13, atol=1e-15
        )
        A = rng.normal(size=(61, 61))
        P = A @ A.T
        if k == 0:
            x[3:7] = 0.0  # a zero quaternion goes to the identity
        xc, Pc = compiled.constrain(x, P)
        xr, Pr = reference.constrain(x, P)
        np.testing.assert_allclose(xc, xr, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(Pc, Pr, rtol=1e-12, atol=1e-12 * np.abs(Pr).max())


def _encoders_and_imus(m=40, n_enc=4, n_imu=12, seed=2):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, m))
    S = A @ A.T + m * np.eye(m)
    r = rng.normal(size=m)
    blocks = [np.array([i]) for i in range(n_enc)]
    blocks += [n_enc + 3 * i + np.arange(3) for i in range(n_imu)]
    return r, S, blocks


def test_woodbury_distances_of_mixed_block_sizes_match_naive(monkeypatch):
    r, S, blocks = _encoders_and_imus()
    naive = leave_one_out_distances(r, S, blocks, method="naive")
    assert outlier_kernel.AVAILABLE
    compiled = leave_one_out_distances(r, S, blocks)
    np.testing.assert_allclose(compiled, naive, rtol=1e-12)
    monkeypatch.setattr(outlier_kernel, "AVAILABLE", False)  # numpy: batched per block size
    np.testing.assert_allclose(leave_one_out_distances(r, S, blocks), naive, rtol=1e-12)
    # Shuffled blocks give the same distances in their own order.
    order = np.random.default_rng(0).permutation(len(blocks))
    shuffled = leave_one_out_distances(r, S, [blocks[i] for i in order])
    np.testing.assert_allclose(shuffled, naive[order], rtol=1e-12)


@pytest.mark.parametrize(
    "blocks, message",
    [
        ([[0], [1, 1]], "block 1 repeats an index"),
        ([[0], [3, 40]], "block 1 has indices outside 0..39"),
        ([[0], []], "block 1 is empty"),
        ([[-1, 2]], "block 0 has indices outside"),
    ],
)
def test_blocks_are_checked_all_at_once(blocks, message):
    r, S, _ = _encoders_and_imus()
    with pytest.raises(ValueError, match=message):
        leave_one_out_distances(r, S, blocks)
    # The same index in two different blocks is allowed (blocks may overlap).
    assert leave_one_out_distances(r, S, [[0, 1], [1, 2], [2, 3]]).shape == (3,)


# ---------------------------------------------------------------- noise for the trial's source
def test_a_trial_carries_the_noise_fitted_for_its_source(tmp_path):
    from dataclasses import replace

    from seasnake_edu.datasets import Trial
    from seasnake_edu.estimation import SIMULATOR_NOISE, NoiseSettings

    synthetic = synthetic_trial("slither", duration=0.2)
    assert synthetic.estimator_noise == NoiseSettings()
    simulated = replace(synthetic, source="simulator")
    assert simulated.estimator_noise == SIMULATOR_NOISE
    assert Trial.load(simulated.save(tmp_path / "t.npz")).estimator_noise == SIMULATOR_NOISE
    with pytest.raises(ValueError, match="no noise settings are fitted for trials from 'robot'"):
        _ = replace(synthetic, source="robot").estimator_noise


def test_for_trial_and_noise_by_name_lead_to_the_fitted_settings():
    from dataclasses import replace

    from seasnake_edu.estimation import SIMULATOR_NOISE, NoiseSettings

    simulated = replace(synthetic_trial("slither", duration=0.2, n_modules=8), source="simulator")
    est = SnakeEstimator.for_trial(simulated, filter="ekf", outlier_threshold=20.0)
    assert est.model.noise == SIMULATOR_NOISE and est.n_modules == 8
    assert est.filter_name == "ekf" and est._outliers.threshold == 20.0
    mine = NoiseSettings(gyro_std=0.3)
    assert SnakeEstimator.for_trial(simulated, noise=mine).model.noise == mine
    assert SnakeEstimator(8, noise="simulator").model.noise == SIMULATOR_NOISE
    assert SnakeEstimator(8, noise="synthetic").model.noise == NoiseSettings()
    assert SnakeEstimator(8).model.noise == NoiseSettings()  # the old call still works
    with pytest.raises(ValueError, match="known: \\['simulator', 'synthetic'\\]"):
        SnakeEstimator(8, noise="hardware")
    with pytest.raises(TypeError, match="noise must be a NoiseSettings"):
        SnakeEstimator(8, noise={"gyro_std": 0.3})
    with pytest.raises(TypeError, match="from the trial"):
        SnakeEstimator.for_trial(simulated, n_modules=8)
    with pytest.raises(TypeError, match="must be a datasets.Trial"):
        SnakeEstimator.for_trial("sidewinding")


def test_run_estimator_uses_the_trial_s_noise(monkeypatch):
    from dataclasses import replace

    from seasnake_edu.estimation import SIMULATOR_NOISE, NoiseSettings, experiments

    made = []

    class Recording(SnakeEstimator):
        def __init__(self, *args, **kwargs):
            made.append(kwargs.get("noise"))
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(experiments, "SnakeEstimator", Recording)
    trial = synthetic_trial("slither", duration=0.1, n_modules=6)
    experiments.run_estimator(replace(trial, source="simulator"))
    experiments.run_estimator(trial)
    experiments.run_estimator(replace(trial, source="robot"))  # no fitted settings: defaults
    assert made == [SIMULATOR_NOISE, NoiseSettings(), None]


def test_the_module_functions_keep_their_own_source_file():
    """The grader finds a taught function through its source file (grading.shortcuts)."""
    import inspect

    from seasnake_edu.estimation import detect_outliers, outliers

    for f in (leave_one_out_distances, detect_outliers):
        assert inspect.getsourcefile(f) == inspect.getsourcefile(outliers)
