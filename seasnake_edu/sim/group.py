"""``Group``: hebi-py's group object in front of a simulated backend.

A backend is any object with this protocol (the test stand and the simulated snake both
implement it):

``size`` (int), ``names`` (list of str), ``family`` (str), ``time`` (simulated s),
``advance(seconds)`` (step the physics and firmware), ``apply_command(cmd)`` (a GroupCommand),
``fill_feedback(fbk)`` (write the sensed values into a GroupFeedback), ``set_limp(mask)``
(targets expired: the masked modules go limp) and ``info()`` (a dict of arrays with
:data:`seasnake_edu.sim.info.INFO_FIELDS` names).

In lock-step mode (the default) each :meth:`Group.get_next_feedback` advances simulated time
by one feedback period, so a control loop runs as fast as the computer allows and repeats
exactly; its feedback's ``hardware_receive_time`` and friends are simulated time. With
``realtime=True`` simulated time follows the wall clock instead.
"""

from __future__ import annotations

import time as _time

import numpy as np

from .command import TARGET_FIELDS, GroupCommand
from .feedback import GroupFeedback
from .info import GroupInfo

MAX_FEEDBACK_FREQUENCY = 1000.0


def write_fields(fbk, fields: dict) -> None:
    """``fbk.write(**fields)``, straight into the arrays of one of our GroupFeedbacks.

    The simulator's own values always have the right shapes, so they skip
    :meth:`GroupFeedback.write`'s checks; numpy's assignment converts them to each field's
    dtype exactly as ``astype`` does. Any other feedback object gets ``write``.
    """
    if type(fbk) is not GroupFeedback:
        fbk.write(**fields)
        return
    data = fbk._data
    for name, value in fields.items():
        data[name][...] = value


class Group:
    """A group of (simulated) modules with hebi-py's ``Group`` interface.

    Parameters
    ----------
    backend : object
        The simulated modules (see the module docstring for the protocol).
    feedback_frequency : float, optional
        Hz, in (0, 1000]; hebi-py's default 100.
    command_lifetime : int, optional
        ms after which targets expire and the modules go limp; 0 keeps them forever.
    realtime : bool, optional
        Pace simulated time to the wall clock instead of lock-step.

    Notes
    -----
    Feedback handlers run inside :meth:`get_next_feedback` (there is no background thread),
    after the hooks in ``_feedback_hooks``: that list is where a simulated robot's logger
    (``start_log``/``stop_log``, added by a subclass) attaches, so that it records every
    feedback before user code sees it. ``timeout_ms`` matters only in realtime mode.

    Examples
    --------
    >>> from seasnake_edu.actuator import TestStand
    >>> stand = TestStand(load="free")
    >>> group = stand.group
    >>> import seasnake_edu.sim as hebi
    >>> cmd = hebi.GroupCommand(group.size)
    >>> cmd.position = 0.3
    >>> group.send_command(cmd)
    True
    >>> for _ in range(20):           # 0.2 s at 100 Hz, within the 250 ms command lifetime
    ...     fbk = group.get_next_feedback()
    >>> bool(abs(fbk.position[0] - 0.3) < 0.05)
    True
    """

    DEFAULT_TIMEOUT_MS = 500

    def __init__(self, backend, feedback_frequency: float = 100.0, command_lifetime: int = 250,
                 realtime: bool = False):  # fmt: skip
        for attr in (
            "size",
            "time",
            "advance",
            "apply_command",
            "fill_feedback",
            "set_limp",
            "info",
        ):
            if not hasattr(backend, attr):
                raise TypeError(f"backend {backend!r} lacks {attr!r} of the backend protocol")
        self._backend = backend
        self._n = int(backend.size)
        self._frequency = 100.0
        self._lifetime_ms = 250
        self.feedback_frequency = feedback_frequency
        self.command_lifetime = command_lifetime
        self._realtime = bool(realtime)
        self._handlers = []
        self._feedback_hooks = []  # loggers of the simulated robot attach here
        self._last_target_time = None
        self._expired = True
        self._sequence = 0
        self._wall_start = None
        self._sim_start = None

    # -- properties ----------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of modules (read-only)."""
        return self._n

    @property
    def backend(self):
        """The simulated modules behind this group."""
        return self._backend

    @property
    def feedback_frequency(self) -> float:
        """Feedback rate in Hz (0, 1000]."""
        return self._frequency

    @feedback_frequency.setter
    def feedback_frequency(self, value):
        try:
            f = float(value)
        except (TypeError, ValueError) as err:
            raise TypeError(f"feedback_frequency must be a number in Hz, got {value!r}") from err
        if not 0 < f <= MAX_FEEDBACK_FREQUENCY:
            raise ValueError(
                f"feedback_frequency must lie in (0, {MAX_FEEDBACK_FREQUENCY:g}] Hz, got {value!r}"
            )
        self._frequency = f

    @property
    def command_lifetime(self) -> int:
        """Milliseconds a command's targets stay valid; 0 means forever."""
        return self._lifetime_ms

    @command_lifetime.setter
    def command_lifetime(self, value):
        if isinstance(value, bool) or not isinstance(value, int | np.integer | float):
            raise TypeError(f"command_lifetime must be an int number of ms, got {value!r}")
        if value < 0 or value != int(value):
            raise ValueError(f"command_lifetime must be a whole number of ms >= 0, got {value!r}")
        self._lifetime_ms = int(value)

    # -- commands ------------------------------------------------------------
    def _check_command(self, cmd):
        size = getattr(cmd, "size", None)
        if size is None:
            raise TypeError(f"send_command needs a GroupCommand, got {type(cmd).__name__}")
        if size != self._n:
            raise ValueError(f"command is for {size} modules, this group has {self._n} modules")

    def send_command(self, group_command) -> bool:
        """Send a GroupCommand (ours or hebi-py's) to the modules; returns True."""
        self._check_command(group_command)
        self._backend.apply_command(group_command)
        if _has_targets(group_command):
            self._last_target_time = self._backend.time
            self._expired = False
        return True

    def send_command_with_acknowledgement(self, group_command, timeout_ms=None) -> bool:
        """As :meth:`send_command`; the simulated modules always acknowledge."""
        return self.send_command(group_command)

    # -- feedback ------------------------------------------------------------
    def _advance(self, seconds):
        """Advance the backend, letting targets expire at the right instant."""
        remaining = seconds
        while remaining > 1e-12:
            step = remaining
            if self._lifetime_ms > 0 and not self._expired and self._last_target_time is not None:
                expiry = self._last_target_time + self._lifetime_ms / 1000.0
                until = expiry - self._backend.time
                if until <= 1e-12:
                    self._backend.set_limp(np.ones(self._n, dtype=bool))
                    self._expired = True
                    continue
                step = min(step, until)
            self._backend.advance(step)
            remaining -= step

    def get_next_feedback(self, timeout_ms=None, reuse_fbk=None):
        """Advance to the next feedback instant and return the feedback.

        In lock-step mode simulated time advances by ``1 / feedback_frequency``. In realtime
        mode the call waits for the wall clock; if that would take longer than
        ``timeout_ms`` it returns None.
        """
        if reuse_fbk is not None:
            if not isinstance(reuse_fbk, GroupFeedback) or reuse_fbk.size != self._n:
                raise ValueError(
                    f"reuse_fbk must be a seasnake_edu GroupFeedback of size {self._n}"
                )
        period = 1.0 / self._frequency
        if self._realtime:
            if self._wall_start is None:
                self._wall_start, self._sim_start = _time.perf_counter(), self._backend.time
            due = self._wall_start + (self._backend.time + period - self._sim_start)
            wait = due - _time.perf_counter()
            timeout = (self.DEFAULT_TIMEOUT_MS if timeout_ms is None else timeout_ms) / 1000.0
            if wait > timeout:
                _time.sleep(max(timeout, 0.0))
                return None
            if wait > 0:
                _time.sleep(wait)
        self._advance(period)
        fbk = reuse_fbk if reuse_fbk is not None else GroupFeedback(self._n)
        self._backend.fill_feedback(fbk)
        t = self._backend.time
        self._sequence += 1
        us = np.uint64(round(t * 1e6))
        write_fields(
            fbk,
            {
                "hardware_receive_time": t,
                "hardware_transmit_time": t,
                "receive_time": t,
                "transmit_time": t,
                "hardware_receive_time_us": us,
                "hardware_transmit_time_us": us,
                "receive_time_us": us,
                "transmit_time_us": us,
                "sequence_number": self._sequence,
                "rx_sequence_number": self._sequence,
            },
        )
        for hook in list(self._feedback_hooks):
            hook(fbk)
        for handler in list(self._handlers):
            handler(fbk)
        return fbk

    def add_feedback_handler(self, handler):
        """Call ``handler(fbk)`` with every feedback (in lock-step: from get_next_feedback)."""
        if not callable(handler):
            raise TypeError(f"feedback handler must be callable, got {handler!r}")
        self._handlers.append(handler)

    def clear_feedback_handlers(self):
        """Remove every feedback handler."""
        self._handlers.clear()

    def request_info(self, timeout_ms=None, reuse_info=None):
        """The modules' settings (gains, control strategy, spring constant) as a GroupInfo."""
        names = list(getattr(self._backend, "names", [f"SA{i + 1:02d}" for i in range(self._n)]))
        family = getattr(self._backend, "family", "SEA-Snake")
        return GroupInfo(self._n, self._backend.info(), names=names, family=family)

    def __repr__(self):
        return (f"Group(size={self._n}, feedback_frequency={self._frequency:g} Hz, "
                f"command_lifetime={self._lifetime_ms} ms, "
                f"time={self._backend.time:.3f} s)")  # fmt: skip


def _has_targets(cmd) -> bool:
    """Whether a command carries any target (a settings-only command does not)."""
    if isinstance(cmd, GroupCommand):
        assigned = cmd._assigned
        return any(assigned[name] for name in TARGET_FIELDS)
    from .hebi_fields import hebi_field_mask

    masks = [hebi_field_mask(cmd, name) for name in ("position", "velocity", "effort")]
    if all(m is not None for m in masks):
        return any(m.any() for m in masks)
    for name in ("position", "velocity", "effort"):
        value = getattr(cmd, name, None)
        if value is not None and np.isfinite(np.asarray(value, dtype=float)).any():
            return True
    return False
