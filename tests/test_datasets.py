"""Synthetic and simulator trials: fields, shapes, seeding, corruptions, caching."""

import numpy as np
import pytest

from seasnake_edu.datasets import (
    Trial,
    mocap_trial,
    mocap_trial_names,
    synthetic_trial,
    trial_names,
)
from seasnake_edu.estimation import quaternion
from seasnake_edu.estimation.experiments import run_estimator

FIELDS = (
    "time",
    "position",
    "accelerometer",
    "gyro",
    "commanded_velocity",
    "true_joint_angles",
    "true_head_orientation",
)


def check_fields(trial, T, N=16):
    assert trial.time.shape == (T,)
    assert trial.position.shape == (T, N) and trial.commanded_velocity.shape == (T, N)
    assert trial.accelerometer.shape == (T, N, 3) and trial.gyro.shape == (T, N, 3)
    assert trial.true_joint_angles.shape == (T, N)
    assert trial.true_head_orientation.shape == (T, 4)
    np.testing.assert_allclose(np.linalg.norm(trial.true_head_orientation, axis=1), 1.0, atol=1e-6)
    np.testing.assert_allclose(np.diff(trial.time), trial.dt, atol=1e-6)


def test_synthetic_trial_fields_and_seeding():
    a = synthetic_trial("sidewind_left", seed=3, duration=2.0)
    check_fields(a, 100)
    b = synthetic_trial("sidewind_left", seed=3, duration=2.0)
    np.testing.assert_array_equal(np.isnan(a.position), np.isnan(b.position))
    np.testing.assert_array_equal(np.nan_to_num(a.gyro), np.nan_to_num(b.gyro))
    c = synthetic_trial("sidewind_left", seed=4, duration=2.0)
    assert not np.allclose(np.nan_to_num(a.gyro), np.nan_to_num(c.gyro))
    lost = np.isnan(a.position).mean()
    assert 0.02 < lost < 0.09, f"packet loss {lost:.1%}, expected about 5 %"


def test_synthetic_imus_see_gravity_and_the_joints_follow_commands():
    trial = synthetic_trial("slither", duration=4.0)
    g = np.nanmean(np.linalg.norm(trial.accelerometer, axis=2))
    assert 9.0 < g < 10.6, f"mean accelerometer magnitude {g} m/s²"
    lag = np.abs(trial.true_joint_angles - trial.commanded_position).max()
    assert 0.0 < lag < 0.3
    # The commanded velocity is the derivative of the commanded position.
    fd = np.gradient(trial.commanded_position, trial.dt, axis=0)
    np.testing.assert_allclose(fd[2:-2], trial.commanded_velocity[2:-2], atol=0.05)


def test_unknown_names_list_the_known_ones():
    with pytest.raises(ValueError, match="sidewind_right"):
        synthetic_trial("moonwalk")
    with pytest.raises(ValueError, match="sidewinding_reversed"):
        mocap_trial("moonwalk")
    assert "mixed" in trial_names() and "mixed" in mocap_trial_names()


def test_corruptions():
    trial = synthetic_trial("turn_cw", duration=2.0)
    m = trial.with_missing(0.5, seed=1)
    share = np.isnan(m.position).mean()
    assert 0.45 < share < 0.6
    d = trial.with_dropped_modules([3, 7], start=0.5)
    k = int(0.5 / trial.dt)
    assert np.isnan(d.accelerometer[k:, [2, 6]]).all() and np.isnan(d.position[k:, 2]).all()
    np.testing.assert_array_equal(d.gyro[:, 0], trial.gyro[:, 0])
    f = trial.with_flipped_imus([12])
    np.testing.assert_array_equal(f.accelerometer[:, 11], -trial.accelerometer[:, 11])
    only = trial.with_imus_only(4)
    assert np.isnan(only.gyro[:, 4:]).all()
    with pytest.raises(ValueError, match="numbered"):
        trial.with_flipped_imus([0])
    with pytest.raises(ValueError, match="fraction"):
        trial.with_missing(1.5)


def test_save_and_load_round_trip(tmp_path):
    trial = synthetic_trial("slither_fast", duration=1.0)
    back = Trial.load(trial.save(tmp_path / "t.npz"))
    assert back.name == trial.name and back.dt == trial.dt and back.info["seed"] == 0
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(back, f), getattr(trial, f))


@pytest.fixture(scope="module")
def trial_cache(tmp_path_factory):
    """An empty trial cache for this module's recordings ($SEASNAKE_EDU_CACHE, restored after)."""
    path = tmp_path_factory.mktemp("trials")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SEASNAKE_EDU_CACHE", str(path))
        yield path


@pytest.fixture(scope="module")
def sim_trial(trial_cache):
    return mocap_trial("sidewinding", seed=2, duration=3.0)


def test_mocap_trial_from_the_simulator(sim_trial):
    check_fields(sim_trial, 150)
    assert sim_trial.source == "simulator"
    lost = np.isnan(sim_trial.position).mean()
    assert 0.01 < lost < 0.1, f"lost packets {lost:.1%}"
    # The encoders read the true joint angles (plus the sensor's small error).
    err = np.nanmedian(np.abs(sim_trial.position - sim_trial.true_joint_angles))
    assert err < 0.02


def test_a_cached_trial_is_read_back_and_a_changed_simulator_records_again(
    sim_trial, trial_cache, monkeypatch
):
    from seasnake_edu.datasets import recording

    (cached,) = trial_cache.glob("*.npz")  # the first call recorded into the empty cache
    fingerprint = recording.simulator_fingerprint()
    assert cached.name.endswith(f"_{fingerprint}.npz")
    stamp = cached.stat().st_mtime_ns

    def no_recording(*args, **kwargs):
        raise AssertionError("recorded again although the trial is cached")

    monkeypatch.setattr(recording, "record_trial", no_recording)
    again = mocap_trial("sidewinding", seed=2, duration=3.0)
    for f in FIELDS:  # (NaN where a packet was lost compares equal)
        np.testing.assert_array_equal(getattr(again, f), getattr(sim_trial, f))
    assert again.info == sim_trial.info

    # Another simulated robot (its fingerprint changed): recorded again, into its own file.
    calls = []

    def stand_in(name, seed=0, duration=60.0, dt=0.02):
        calls.append((name, seed, duration, dt))
        return synthetic_trial("sidewind_left", seed=seed, duration=duration, dt=dt)

    monkeypatch.setattr(recording, "record_trial", stand_in)
    monkeypatch.setattr(recording, "simulator_fingerprint", lambda: "0123456789ab")
    other = mocap_trial("sidewinding", seed=2, duration=3.0)
    assert calls == [("sidewinding", 2, 3.0, 0.02)]
    assert other.name == "sidewind_left"
    new = trial_cache / cached.name.replace(fingerprint, "0123456789ab")
    assert sorted(trial_cache.glob("*.npz")) == sorted([cached, new])
    assert cached.stat().st_mtime_ns == stamp, "the other simulator's trial is left alone"
    # ...and read back from there the next time; refresh=True records once more.
    assert mocap_trial("sidewinding", seed=2, duration=3.0).name == "sidewind_left"
    assert len(calls) == 1
    mocap_trial("sidewinding", seed=2, duration=3.0, refresh=True)
    assert len(calls) == 2


def test_the_estimator_runs_on_simulator_trials(sim_trial):
    run = run_estimator(sim_trial)
    assert np.all(np.isfinite(run.error_series))
    # Roll and pitch of the head from the simulator's IMUs, against its motion capture.
    # Measured (seed 2): mean roll 13.7°, pitch 6.2° over the whole trial, most of it in the
    # first 0.5 s (roll starts ~110° off and converges in ~0.5 s); after 1 s: roll 2.6°,
    # pitch 3.3°. Bounds about 1.5x those (whole trial) and 1.75x (converged).
    assert run.errors[0] < 20 and run.errors[1] < 10, run.errors
    converged = run.error_series[round(1.0 / sim_trial.dt) :].mean(axis=0)
    assert converged[0] < 4.5 and converged[1] < 6.0, converged
    q0 = quaternion.euler_zyx(sim_trial.true_head_orientation[0])
    assert np.all(np.isfinite(q0))
