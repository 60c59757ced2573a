"""Groups of the simulated robot: logging on top of :class:`Group`, and groups of some modules.

:class:`SimGroup` is the :class:`~seasnake_edu.sim.group.Group` that
:class:`~seasnake_edu.sim.Lookup` returns, plus hebi-py's ``start_log`` and
``stop_log``. :class:`ModuleView` is the backend of a group of some of the
robot's modules (or all of them in another order): it maps the group's
commands and feedback onto the robot's modules, so that two groups (e.g. the
head module alone and the whole snake) can drive one robot; a command from a
group changes only the targets of that group's modules.
"""

from __future__ import annotations

import numpy as np

from .command import COMMAND_FIELDS, TARGET_FIELDS, GroupCommand
from .feedback import FEEDBACK_FIELDS, GroupFeedback
from .group import Group
from .log import LogWriter, log_path


class SimGroup(Group):
    """A :class:`Group` with hebi-py's logging (``start_log``/``stop_log``)."""

    def __init__(self, backend, **kwargs):
        super().__init__(backend, **kwargs)
        self._log = None

    def start_log(self, directory=None, name=None, mkdirs: bool = False) -> str:
        """Log every feedback of this group until :meth:`stop_log`; returns the file's path.

        Raises
        ------
        OSError
            If the directory does not exist (and ``mkdirs`` is False) or is not writable.
        """
        with self._dispatch_lock:  # (real time: not while the clock's thread logs a sample)
            if self._log is not None:
                self.stop_log()
            path = log_path(directory, name, mkdirs)
            self._log = LogWriter(path, self.size)
            self._feedback_hooks.append(self._log)
        return str(path)

    def stop_log(self):
        """Stop logging; returns the log read back as a LogFile (None when not logging)."""
        with self._dispatch_lock:
            if self._log is None:
                return None
            writer, self._log = self._log, None
            if writer in self._feedback_hooks:
                self._feedback_hooks.remove(writer)
        return writer.close()


def _full_array(name, values, idx, n, fill):
    out = np.array(fill, dtype=COMMAND_FIELDS[name], copy=True)
    if out.shape != (n,):
        out = np.full(n, fill, dtype=COMMAND_FIELDS[name])
    out[idx] = values
    return out


class ModuleView:
    """The backend of a group of some of a robot's modules (``indices``, in the group's order)."""

    def __init__(self, robot, indices):
        self.robot = robot
        self.idx = np.asarray(indices, dtype=int)
        if len(set(self.idx.tolist())) != len(self.idx):
            raise ValueError("a group cannot hold the same module twice")
        self.size = len(self.idx)
        self.names = [robot.names[i] for i in self.idx]
        self.family = robot.family
        self._full_fbk = GroupFeedback(robot.size)

    @property
    def time(self) -> float:
        return self.robot.time

    def advance(self, seconds):
        self.robot.advance(seconds)

    def apply_command(self, cmd):
        """Expand the group's command onto the robot's modules, leaving the others as they are."""
        r = self.robot
        if getattr(cmd, "size", None) != self.size:
            raise ValueError(
                f"command is for {getattr(cmd, 'size', None)} modules, the group has {self.size}"
            )
        ours = hasattr(cmd, "is_set")
        full = GroupCommand(r.size)
        current = r.bank.info() if hasattr(r.bank, "info") else {}
        for name, dtype in COMMAND_FIELDS.items():
            if name in TARGET_FIELDS:
                continue
            try:
                values = np.asarray(getattr(cmd, name))
            except AttributeError:
                continue
            if values.shape != (self.size,):
                raise ValueError(
                    f"command field {name} has shape {values.shape}, expected ({self.size},)"
                )
            if ours and not cmd.is_set(name).any():
                continue
            if np.dtype(dtype).kind == "f":
                mask = cmd.is_set(name) if ours else ~np.isnan(values.astype(float))
                if not mask.any():
                    continue
                arr = np.full(r.size, np.nan)
                arr[self.idx[mask]] = values[mask]
                setattr(full, name, arr)
            elif name in current:  # integers and booleans: the others keep their value
                if not ours and name == "control_strategy" and not values.any():
                    continue  # hebi-py cannot tell an unset strategy from 0
                arr = np.array(current[name], dtype=dtype)
                arr[self.idx] = values
                setattr(full, name, arr)
            elif name == "reset" and values.any():
                arr = np.zeros(r.size, dtype=bool)
                arr[self.idx] = values.astype(bool)
                setattr(full, name, arr)
        # Targets: this group's modules get the command's, the others keep theirs.
        has = False
        for name in TARGET_FIELDS:
            try:
                values = np.asarray(getattr(cmd, name), dtype=float)
            except AttributeError:
                values = np.full(self.size, np.nan)
            if ours:
                values = np.where(cmd.is_set(name), values, np.nan)
            has |= bool(np.isfinite(values).any())
        if has:
            for name in TARGET_FIELDS:
                try:
                    values = np.asarray(getattr(cmd, name), dtype=float)
                except AttributeError:
                    values = np.full(self.size, np.nan)
                if ours:
                    values = np.where(cmd.is_set(name), values, np.nan)
                if np.isinf(values).any():
                    raise ValueError(f"command {name} must be finite or NaN, got {values}")
                arr = np.array(r.bank.targets[name], dtype=float)
                arr[self.idx] = values
                setattr(full, name, arr)
        r.apply_command(full)

    def fill_feedback(self, fbk):
        self.robot.fill_feedback(self._full_fbk)
        full = self._full_fbk._data  # the robot's own arrays: no copy made at each read
        fbk.write(**{name: full[name][self.idx] for name in FEEDBACK_FIELDS})

    def set_limp(self, mask):
        mask = np.asarray(mask, dtype=bool)
        full = self.robot.limp_mask.copy()
        full[self.idx] = mask
        self.robot.set_limp(full)

    def info(self):
        return {k: np.asarray(v)[self.idx] for k, v in self.robot.info().items()}
