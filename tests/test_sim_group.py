"""``sim.Group``: lock-step time, command lifetime, handlers, info, against a recording backend."""

import time

import numpy as np
import pytest

import seasnake_edu.sim as sim


class RecordingBackend:
    """A minimal backend: positions follow the last position target instantly."""

    def __init__(self, n=2):
        self.size, self.names, self.family = n, [f"M{i}" for i in range(n)], "Test"
        self.time = 0.0
        self.position = np.zeros(n)
        self.target = np.full(n, np.nan)
        self.limp_calls = []
        self.advanced = []

    def advance(self, seconds):
        self.advanced.append(seconds)
        self.time += seconds
        self.position = np.where(np.isnan(self.target), self.position, self.target)

    def apply_command(self, cmd):
        self.target = np.asarray(cmd.position, dtype=float).copy()

    def fill_feedback(self, fbk):
        fbk.write(position=self.position, position_command=self.target)

    def set_limp(self, mask):
        self.limp_calls.append((self.time, np.array(mask)))
        self.target = np.where(mask, np.nan, self.target)

    def info(self):
        return {
            "position_kp": np.full(self.size, 10.0),
            "spring_constant": np.full(self.size, 12.0),
        }


def test_lock_step_advances_one_feedback_period_and_stamps_simulated_time():
    backend = RecordingBackend()
    group = sim.Group(backend, feedback_frequency=200.0)
    times = [group.get_next_feedback().hardware_receive_time[0] for _ in range(5)]
    np.testing.assert_allclose(times, [0.005, 0.010, 0.015, 0.020, 0.025])
    assert np.allclose(backend.advanced, 0.005)
    fbk = group.get_next_feedback()
    assert fbk.hardware_receive_time_us[0] == 30000 and fbk.sequence_number[0] == 6


def test_command_lifetime_expires_targets_at_the_right_time():
    backend = RecordingBackend()
    group = sim.Group(backend, feedback_frequency=100.0, command_lifetime=25)
    cmd = sim.GroupCommand(2)
    cmd.position = [0.3, -0.2]
    assert group.send_command(cmd)
    for _ in range(5):
        group.get_next_feedback()
    assert len(backend.limp_calls) == 1
    t_limp, mask = backend.limp_calls[0]
    assert t_limp == pytest.approx(0.025) and mask.all()
    assert np.isnan(group.get_next_feedback().position_command).all()


def test_command_lifetime_zero_never_expires_and_resend_refreshes():
    backend = RecordingBackend()
    group = sim.Group(backend, command_lifetime=0)
    cmd = sim.GroupCommand(2)
    cmd.position = 0.1
    group.send_command(cmd)
    for _ in range(100):
        group.get_next_feedback()
    assert backend.limp_calls == []
    group.command_lifetime = 50
    group.send_command(cmd)
    for _ in range(4):
        group.get_next_feedback()
        group.send_command(cmd)  # refreshed every 10 ms: never expires
    assert backend.limp_calls == []


def test_a_gains_only_command_does_not_refresh_the_lifetime():
    backend = RecordingBackend()
    group = sim.Group(backend, command_lifetime=20)
    cmd = sim.GroupCommand(2)
    cmd.position = 0.1
    group.send_command(cmd)
    gains = sim.GroupCommand(2)
    gains.position_kp = 5.0
    group.get_next_feedback()
    group.send_command(gains)
    group.get_next_feedback()
    group.get_next_feedback()
    assert len(backend.limp_calls) == 1


def test_handlers_receive_every_feedback_and_can_be_cleared():
    group = sim.Group(RecordingBackend())
    seen = []
    group.add_feedback_handler(lambda fbk: seen.append(fbk.hardware_receive_time[0]))
    for _ in range(3):
        group.get_next_feedback()
    group.clear_feedback_handlers()
    group.get_next_feedback()
    np.testing.assert_allclose(seen, [0.01, 0.02, 0.03])
    with pytest.raises(TypeError):
        group.add_feedback_handler("not callable")


def test_reuse_fbk_and_request_info():
    group = sim.Group(RecordingBackend(3))
    fbk = sim.GroupFeedback(3)
    assert group.get_next_feedback(reuse_fbk=fbk) is fbk
    with pytest.raises(ValueError):
        group.get_next_feedback(reuse_fbk=sim.GroupFeedback(2))
    info = group.request_info()
    np.testing.assert_allclose(info.position_kp, 10.0)
    np.testing.assert_allclose(info.spring_constant, 12.0)
    assert info.name == ["M0", "M1", "M2"] and info.family == ["Test"] * 3


@pytest.mark.parametrize("value, error", [(1500, ValueError), (-1, ValueError),
                                          (np.nan, ValueError), ("fast", TypeError)])  # fmt: skip
def test_feedback_frequency_bounds(value, error):
    group = sim.Group(RecordingBackend())
    with pytest.raises(error):
        group.feedback_frequency = value
    assert group.feedback_frequency == 100.0


def test_command_lifetime_validation_and_size_checks():
    group = sim.Group(RecordingBackend())
    with pytest.raises(ValueError):
        group.command_lifetime = -5
    with pytest.raises(ValueError, match="2 modules"):
        group.send_command(sim.GroupCommand(3))
    with pytest.raises(TypeError):
        group.send_command([0.0, 0.0])
    with pytest.raises(TypeError, match="backend protocol"):
        sim.Group(object())
    assert group.size == 2


def test_realtime_mode_paces_to_the_wall_clock():
    # the clock starts with the group, so the wall time is counted from before it is made
    # (counted from after, a loaded machine's delay in between shortened the ten periods)
    start = time.perf_counter()
    group = sim.Group(RecordingBackend(), feedback_frequency=100.0, realtime=True)
    for _ in range(10):
        group.get_next_feedback()
    assert time.perf_counter() - start >= 0.09  # ten periods of 10 ms, never less
    slow = sim.Group(RecordingBackend(), feedback_frequency=2.0, realtime=True)
    assert slow.get_next_feedback(timeout_ms=10) is None  # the first is due in 500 ms
    assert slow.backend.time < 0.1  # the clock's time goes on meanwhile, at the wall's pace
