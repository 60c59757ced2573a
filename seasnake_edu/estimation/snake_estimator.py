"""The snake's state estimator: the report's robust filter as one object."""

from __future__ import annotations

import numpy as np

from . import quaternion as quat
from .blas_threads import single_blas_thread
from .filters import ExtendedKalmanFilter, OutlierRejection, UnscentedKalmanFilter, _check_dt
from .sigma_points import MerweScaledSigmaPoints, SphericalSimplexSigmaPoints
from .snake_model import NOISE_BY_SOURCE, NoiseSettings, SnakeModel, noise_for_source

FILTERS = ("ekf", "ukf", "ssukf")

PLAUSIBLE_RANGE = {"position": np.pi, "accelerometer": 16 * 9.81, "gyro": 35.0}
"""Largest magnitudes a reading can have (rad, m/s² per axis, rad/s per axis): a joint
cannot turn past ±π (its range is ±π/2), and MEMS IMUs saturate at about ±16 g and
±2000 °/s. Readings beyond them cannot be measurements and are treated as missing."""

PLAUSIBLE_STATE = {
    "joint_angle": np.pi,
    "joint_velocity": 15.0,
    "body_rate": 35.0,
    "accel_world": 16 * 9.81,
}
"""Bounds of a state the robot can be in (rad, rad/s, rad/s, m/s²): the joints' range
is ±π/2 and their top speed 33 rpm (3.5 rad/s, Table B.1 of the report); the gyros saturate at
35 rad/s. An estimate outside them has diverged and the filter is restarted."""


def _heading(R):
    """Heading (rad) of a frame's x axis in the world's horizontal plane."""
    return float(np.arctan2(R[1, 0], R[0, 0]))


SILENT_JOINT_AFTER = 0.1
"""Time (s) an encoder must have been missing before its joint counts as silent and takes
the noise of :attr:`NoiseSettings.silent_joint_angle` (:meth:`SnakeModel.Q_silent_joints`):
longer than a lost packet or two (about 5 % of them on the robot, report §4.2.7), far shorter
than a module's reset (2-3 s). A joint missing for a sample or two keeps ``joint_angle``'s
noise, which its next reading corrects."""

HEADING_HOLD_TIME = 0.5
"""Longest time (s) after a (re)start during which corrections of guessed joints keep the
head's heading (see :class:`SnakeEstimator`): long enough for a lost packet or two and for
the neighbours' IMUs to correct a joint that stays silent; after it, a joint that has never
reported is left to the filter."""


def _scaling(name, value, positive):
    """A sigma-point scaling parameter as a float: finite, and > 0 (or >= 0)."""
    allowed = "> 0" if positive else ">= 0"
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = np.nan
    if not (np.isfinite(x) and (x > 0 if positive else x >= 0)):
        raise ValueError(f"{name} must be a finite number {allowed}, got {value!r}")
    return x


class SnakeEstimator:
    """Orientation and shape of a snake from its encoders, accelerometers and gyros.

    The filter of the report's chapter "Robust State Estimation": state
    ``[a, q, ω, ω̇, θ, θ̇, θ̈]``, third-order process model, finite-difference
    kinematic measurement model in a chosen body frame, state-based noise,
    missing data skipped, and leave-one-sensor-out outlier rejection of the
    IMUs (:mod:`~seasnake_edu.estimation.outliers`).

    Parameters
    ----------
    n_modules : int
    filter : {"ekf", "ukf", "ssukf"}
        Extended, unscented (2n+1 points) or spherical-simplex unscented
        (n+2 points) Kalman filter; all share the model and noise.
    body_frame : {"virtual_chassis", "head_orientation_centre", "head"}
    outlier_detection : bool
    noise : NoiseSettings or str, optional
        Process and measurement noise. They must suit the data: the defaults of
        :class:`NoiseSettings` were tuned on the synthetic trials, and the simulator's
        feedback needs :data:`~seasnake_edu.estimation.SIMULATOR_NOISE` (with the
        synthetic defaults its pitch and yaw errors are about twice as large). A trial carries
        the settings fitted for its source, ``trial.estimator_noise``: build the estimator
        with :meth:`for_trial`, or pass ``noise=trial.estimator_noise``, or a source's
        name (``"synthetic"``, ``"simulator"``;
        :data:`~seasnake_edu.estimation.NOISE_BY_SOURCE`). A name and :meth:`for_trial`
        take the settings tuned for ``process_noise``'s form
        (:data:`~seasnake_edu.estimation.SIMULATOR_NOISE_REPORT_FORM` for the simulator's
        trials with ``process_noise="report"``).
        Default: the synthetic settings.
    noise_adjustment : bool
        State-based noise (report §4.2.6).
    outlier_threshold : float
        ζ (report: 10–50).
    outlier_discard : int, optional
        Sensors left out of the inlier statistics of each kind (accelerometers,
        gyros), default a quarter of those present: 4 of 16 as in the report
        (see :func:`~seasnake_edu.estimation.outlier_scores`).
    damping, command_blend
        τ of eq. (4.4) (1/s) and λ of eq. (4.12).
    initial_head_yaw : float
        Heading of the head at the first update, rad; roll and pitch come
        from the first accelerometer readings (yaw is not observable from them).
    max_blind_time : float
        After this long (s) without any usable measurement the process model
        has drifted too far to trust; the filter restarts from the next
        sample with data.
    process_noise : {"all_states", "report"}
        How process noise enters the prediction, for every filter
        (:data:`~seasnake_edu.estimation.snake_model.PROCESS_NOISE_FORMS`).
        ``"all_states"`` (default): a density on every state block, added after the
        propagation, ``P⁻ = F P Fᵀ + Q``. ``"report"``: as the report's §4.2.1 says, on the
        highest derivatives only (``a``, ``ω̇``, ``θ̈``: eqs. 4.4, 4.8, 4.11) and before the
        covariance is pushed through the process model (eq. 4.1), ``P⁻ = F (P + Q) Fᵀ``
        for the EKF; the UKF and SSUKF draw their sigma points from ``P + Q``. The
        noise settings' densities of ``q``, ``ω``, ``θ`` and ``θ̇`` are then not used.
    sigma_alpha, sigma_beta : float, optional
        The scaling of the UKF's or SSUKF's sigma points (Julier's scaled transform: the
        points at ``α`` times their unscaled distance, ``β`` in the central point's
        covariance weight). None: each set's own default, unscaled (``α = 1``; ``β`` 2 for
        the UKF's, 0 for the SSUKF's). On the simulator's tuning trials the SSUKF's yaw was
        unsteady unscaled (its n + 2 points lie about 8σ out for the 61 states) and
        ``sigma_alpha=0.1, sigma_beta=2`` gave 3.2 / 1.2 / 2.6° against 4.0 / 1.4 / 17.1°
        (held out, ``mixed`` seeds 0-4 with the error floor: 4.2 / 2.1 / 5.2 ± 3.2° against
        4.5 / 2.2 / 11.3 ± 7.5°); on the synthetic trials it did not help (yaw 2.3 against
        1.3°), so it is not the default (``benchmarks/RESULTS.md``). Not for the EKF.

    Notes
    -----
    Start-up: the first sample gives the joint angles and, with the
    accelerometers, roll and pitch. An encoder missing from it is filled
    with that joint's commanded angle (``commanded_position``), else (after a
    restart) with the last estimate of the joint, else 0 rad, each with a
    wider initial standard deviation (:meth:`SnakeModel.start_state`). The fill
    matters beyond the joint itself: the body frame is computed from all the
    angles, and the heading is set for the head, so when a guessed joint is
    corrected the body frame turns within the robot. Left alone, the head
    would turn with it in the world, and the heading error would stay for
    the whole run (yaw is never observed again). So until every joint
    guessed at the start has reported (at most :data:`HEADING_HOLD_TIME`),
    each update's turn of the body frame within the robot is undone in the
    world: the body's orientation is turned about the vertical so that the
    head keeps the heading it had before the correction.

    Recovery: an estimate outside :data:`PLAUSIBLE_STATE` (after corrupted
    data, a wrong ``dt``...) or a blind spell longer than ``max_blind_time``
    restarts the filter from the current sample, as at the start, keeping
    the last estimated heading; ``n_resets`` counts the restarts.

    Attributes
    ----------
    x, P : arrays
        Filter state and covariance (layout of :class:`SnakeModel`).
    head_orientation, body_orientation : (4,) arrays
        w-x-y-z, world frame.
    joint_angles, joint_angle_std : (N,) arrays
    rejected : (N, 2) bool array
        Which accelerometers (column 0) and gyros (column 1) outlier
        detection excluded at the last update.

    Speed: each :meth:`update` runs BLAS on one thread and restores the process's
    thread count afterwards (:mod:`~seasnake_edu.estimation.blas_threads`): at these
    matrix sizes BLAS threads cost more than they give, ten times more on a busy machine.

    Examples
    --------
    >>> from seasnake_edu.datasets import synthetic_trial
    >>> trial = synthetic_trial("sidewind_right", duration=1.0)
    >>> est = SnakeEstimator.for_trial(trial)       # the noise fitted for the trial's source
    >>> est.model.noise == trial.estimator_noise
    True
    >>> for k in range(trial.n_steps):
    ...     est.update(trial.position[k], trial.accelerometer[k], trial.gyro[k], trial.dt)
    >>> est.head_orientation.shape, est.joint_angles.shape
    ((4,), (16,))
    """

    def __init__(
        self,
        n_modules=16,
        filter="ssukf",
        body_frame="virtual_chassis",
        outlier_detection=True,
        noise=None,
        noise_adjustment=True,
        outlier_threshold=50.0,
        outlier_discard=None,
        damping=20.0,
        command_blend=0.25,
        initial_head_yaw=0.0,
        outlier_method="woodbury",
        max_blind_time=0.5,
        process_noise="all_states",
        sigma_alpha=None,
        sigma_beta=None,
    ):
        if filter not in FILTERS:
            raise ValueError(f"filter must be one of {FILTERS}, got {filter!r}")
        if filter == "ekf" and (sigma_alpha is not None or sigma_beta is not None):
            raise ValueError("sigma_alpha and sigma_beta scale sigma points: only for the UKF "
                             f"and SSUKF, not filter={filter!r}")  # fmt: skip
        self._sigma_scaling = {}
        if sigma_alpha is not None:
            self._sigma_scaling["alpha"] = _scaling("sigma_alpha", sigma_alpha, positive=True)
        if sigma_beta is not None:
            self._sigma_scaling["beta"] = _scaling("sigma_beta", sigma_beta, positive=False)
        if noise is None:
            noise = NoiseSettings()
        elif isinstance(noise, str):
            noise = noise_for_source(noise, process_noise)
        elif not isinstance(noise, NoiseSettings):
            raise TypeError(
                "noise must be a NoiseSettings, a source's name "
                f"({sorted(NOISE_BY_SOURCE)}) or None, got {type(noise).__name__}"
            )
        self.model = SnakeModel(
            n_modules,
            body_frame,
            noise,
            noise_adjustment,
            damping,
            command_blend,
            process_noise=process_noise,
        )
        self.process_noise = process_noise
        self.n_modules = self.model.n_modules
        self.filter_name = filter
        self.body_frame = body_frame
        self.outlier_detection = bool(outlier_detection)
        self._outliers = (
            OutlierRejection(
                self.model.imu_blocks(),
                outlier_threshold,
                outlier_discard,
                outlier_method,
                groups=[np.arange(n_modules), np.arange(n_modules, 2 * n_modules)],
            )
            if outlier_detection
            else None
        )
        self.initial_head_yaw = float(initial_head_yaw)
        self.filter = None
        self.rejected = np.zeros((self.n_modules, 2), dtype=bool)
        self.n_updates = 0
        self.n_implausible = 0
        self.n_resets = 0
        self.max_blind_time = float(max_blind_time)
        self._blind_time = 0.0
        self._guessed = np.zeros(self.n_modules, dtype=bool)  # joints not measured at start
        self._hold_time = 0.0  # time since the (re)start, while some guessed joint is silent
        self._missing_for = np.zeros(self.n_modules)  # time since each encoder last read, s

    @classmethod
    def for_trial(cls, trial, **kwargs):
        """An estimator for ``trial``: its number of modules and the noise fitted for its source.

        Parameters
        ----------
        trial : Trial
            A trial of :mod:`seasnake_edu.datasets` (synthetic or from the simulator).
        **kwargs
            Any other argument of :class:`SnakeEstimator` (``filter``, ``body_frame``...);
            ``noise`` given here overrides ``trial.estimator_noise`` (with
            ``process_noise="report"``, ``trial.estimator_noise_for("report")``: the settings
            tuned for that form).

        Examples
        --------
        >>> from seasnake_edu.datasets import synthetic_trial
        >>> trial = synthetic_trial("slither", duration=0.2)
        >>> est = SnakeEstimator.for_trial(trial, filter="ekf")
        >>> est.n_modules == trial.n_modules, est.filter_name
        (True, 'ekf')
        """
        for attr in ("n_modules", "estimator_noise"):
            if not hasattr(trial, attr):
                raise TypeError(f"trial must be a datasets.Trial (it has no {attr!r})")
        if "n_modules" in kwargs:
            raise TypeError("for_trial takes the number of modules from the trial")
        if "noise" not in kwargs:
            form = kwargs.get("process_noise", "all_states")
            kwargs["noise"] = (
                trial.estimator_noise if form == "all_states" else trial.estimator_noise_for(form)
            )
        return cls(trial.n_modules, **kwargs)

    # ------------------------------------------------------------ helpers
    def _make_filter(self, x0, P0):
        m = self.model
        common = dict(
            fx=m.fx,
            hx=m.hx,
            # joints without an encoder reading turn with the head kept in place, when the
            # noise settings say how much (NoiseSettings.silent_joint_angle)
            Q=m.Q_diagonal if m.noise.silent_joint_angle is None else m.Q_silent_joints,
            R=m.R_diagonal,
            x0=x0,
            P0=P0,
            vectorized=True,
            constrain=m.constrain,
            outliers=self._outliers,
            noise_before_propagation=m.noise_before_propagation,
        )
        # The prediction in one compiled call (the model's fx, F, Q and mean, as above)
        if self.filter_name == "ekf":
            return ExtendedKalmanFilter(**common, F=m.F, propagate=m.propagate_ekf)
        kind = MerweScaledSigmaPoints if self.filter_name == "ukf" else SphericalSimplexSigmaPoints
        points = kind(m.dim_x, **self._sigma_scaling)
        return UnscentedKalmanFilter(
            **common, points=points, mean_fn=m.mean, propagate=m.propagate_sigma_points
        )

    def _with_silent_commands(self, z, commanded_position):
        """``z`` with each silent joint's commanded angle in its encoder's row, when the noise
        settings give the commands a deviation (``silent_joint_command_std``); the model's
        ``commanded_rows`` say which rows (their variance in ``R_diagonal``)."""
        m = self.model
        rows = m.commanded_rows
        rows[:] = False
        if m.noise.silent_joint_command_std is None or commanded_position is None:
            return z
        # a command an encoder could not read is no reading either
        rows[:] = m.silent_joints & (np.abs(commanded_position) <= PLAUSIBLE_RANGE["position"])
        if not rows.any():
            return z
        z = z.copy()
        z[: self.n_modules][rows] = commanded_position[rows]
        return z

    def _check(self, name, a, shape):
        try:
            a = np.asarray(a, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"{name} must be an array of numbers of shape {shape}") from None
        if a.shape != shape:
            raise ValueError(
                f"{name} must have shape {shape} for {self.n_modules} modules, got {a.shape}"
            )
        return a

    def _reading_limits(self):
        """:data:`PLAUSIBLE_RANGE` of each entry of z (7N,), built once."""
        N = self.n_modules
        key = tuple(PLAUSIBLE_RANGE[k] for k in ("position", "accelerometer", "gyro"))
        cached = getattr(self, "_limits", None)
        if cached is None or cached[0] != key:
            limits = np.concatenate(
                [np.full(N, key[0]), np.full(3 * N, key[1]), np.full(3 * N, key[2])]
            )
            self._limits = cached = (key, limits)
        return cached[1]

    def _initial_state(self, position, accelerometer, commanded_position=None, last_estimate=None):
        return self.model.start_state(
            position, accelerometer, self.initial_head_yaw, commanded_position, last_estimate
        )

    # ------------------------------------------------------------- update
    @single_blas_thread
    def update(
        self, position, accelerometer, gyro, dt, commanded_velocity=None, commanded_position=None
    ):
        """One filter step with one feedback sample.

        Parameters
        ----------
        position : (N,) array
            Encoders, rad (NaN where missing).
        accelerometer, gyro : (N, 3) arrays
            m/s² and rad/s in module axes (NaN where missing).
        dt : float
            Time since the last sample, s.
        commanded_velocity : (N,) array, optional
            Joint velocity commands, blended into the prediction (eq. 4.12).
        commanded_position : (N,) array, optional
            Joint angle commands, rad: used when the filter (re)starts, for joints whose
            encoder is missing from that sample (see the class notes), and, if the noise
            settings give ``silent_joint_command_std``, as the reading of each silent
            joint's encoder (missing for :data:`SILENT_JOINT_AFTER` or longer).

        Readings beyond :data:`PLAUSIBLE_RANGE` are treated as missing (and
        counted in ``n_implausible``); infinities are missing too.
        """
        N = self.n_modules
        position = self._check("position", position, (N,))
        accelerometer = self._check("accelerometer", accelerometer, (N, 3))
        gyro = self._check("gyro", gyro, (N, 3))
        if commanded_velocity is not None:
            commanded_velocity = self._check("commanded_velocity", commanded_velocity, (N,))
        if commanded_position is not None:
            commanded_position = self._check("commanded_position", commanded_position, (N,))
        z = np.concatenate([position, accelerometer.ravel(), gyro.ravel()])
        limit = self._reading_limits()
        implausible = np.abs(z) > limit  # NaN compares False: stays missing
        z[implausible] = np.nan
        self.n_implausible += int(np.count_nonzero(implausible))
        dt = _check_dt(dt)
        position, accelerometer = z[:N], z[N : 4 * N].reshape(N, 3)  # cleaned
        has_data = bool(np.isfinite(z).any())  # the method: a third of np.any's overhead
        self.model.commanded_rows[:] = False  # set again by an update that uses commands
        if self.filter is None:
            self._start(position, accelerometer, z, commanded_position)
        elif has_data and self._blind_time > self.max_blind_time:
            self._restart(position, accelerometer, z, commanded_position)
        else:
            self._missing_for = np.where(np.isfinite(position), 0.0, self._missing_for + dt)
            self.model.silent_joints = self._missing_for >= SILENT_JOINT_AFTER
            self.filter.predict(dt, commanded_velocity=commanded_velocity)
            theta_prior = self.filter.x[self.model.slices["th"]].copy()
            self.filter.update(self._with_silent_commands(z, commanded_position))
            if self._guessed.any():
                self._hold_heading(theta_prior, position, dt)
            self._refresh_body_frame()
            if not self._plausible():
                self._restart(position, accelerometer, z, commanded_position)
        used = self.filter.used
        if self.model.commanded_rows.any() and used.size == z.size:
            # commands stand in for silent encoders but are no sensor: a robot with nothing
            # but them is blind
            used = used.copy()
            used[:N][self.model.commanded_rows] = False
        self._blind_time = 0.0 if used.any() else self._blind_time + float(dt)
        rej = self.filter.rejected
        self.rejected = (
            rej.reshape(2, N).T.copy() if rej.size == 2 * N else np.zeros((N, 2), dtype=bool)
        )
        self.n_updates += 1

    @single_blas_thread
    def update_from_feedback(self, fbk, dt, commanded_velocity=None, commanded_position=None):
        """:meth:`update` from a hebi-style ``GroupFeedback`` (position, accelerometer, gyro).

        The commanded velocity and position are taken from ``fbk.velocity_command``
        and ``fbk.position_command`` when they are there and finite, unless given.
        """
        for attr in ("position", "accelerometer", "gyro"):
            if not hasattr(fbk, attr):
                raise TypeError(f"feedback has no {attr!r} field (a hebi GroupFeedback has)")

        def command(field):
            c = getattr(fbk, field, None)
            if c is None:
                return None
            c = np.asarray(c, dtype=float)
            return c if c.shape == (self.n_modules,) and np.any(np.isfinite(c)) else None

        if commanded_velocity is None:
            commanded_velocity = command("velocity_command")
        if commanded_position is None:
            commanded_position = command("position_command")
        self.update(
            fbk.position, fbk.accelerometer, fbk.gyro, dt, commanded_velocity, commanded_position
        )

    def _start(self, position, accelerometer, z, commanded_position=None, last_estimate=None):
        x0, P0 = self._initial_state(position, accelerometer, commanded_position, last_estimate)
        self.filter = self._make_filter(x0, P0)
        self._guessed = ~np.isfinite(position)
        self._hold_time = 0.0
        theta_prior = x0[self.model.slices["th"]].copy()
        self.filter.update(z)
        if self._guessed.any():
            self._hold_heading(theta_prior, position, 0.0)
        self._refresh_body_frame()

    def _hold_heading(self, theta_prior, position, dt):
        """Undo in the world the turn of the body frame that this update's joint corrections
        made within the robot, so the head keeps its heading (see the class notes)."""
        m, kf = self.model, self.filter
        s = m.slices
        prev = m.previous_body
        before = m.body_rotation(theta_prior, prev)
        after = m.body_rotation(kf.x[s["th"]], prev)
        V = quat.rotation_matrix(kf.x[s["q"]])
        yaw_before = _heading(V @ before.T)
        yaw_after = _heading(V @ after.T)
        turn = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), yaw_before - yaw_after)
        # q <- r ⊗ q is linear in q: its matrix carries the covariance along.
        w, x, y, zz = turn
        L = np.array([[w, -x, -y, -zz], [x, w, -zz, y], [y, zz, w, -x], [zz, -y, x, w]])
        x_new, P = kf.x.copy(), kf.P.copy()
        x_new[s["q"]] = L @ kf.x[s["q"]]
        P[s["q"], :] = L @ P[s["q"], :]
        P[:, s["q"]] = P[:, s["q"]] @ L.T
        kf._commit(x_new, P)
        self._guessed &= ~np.isfinite(position)
        self._hold_time += float(dt)
        if self._hold_time >= HEADING_HOLD_TIME:
            self._guessed[:] = False

    def _restart(self, position, accelerometer, z, commanded_position=None):
        yaw = _heading(quat.rotation_matrix(self.head_orientation))
        self.initial_head_yaw = yaw if np.isfinite(yaw) else self.initial_head_yaw
        last = self.joint_angles
        self.n_resets += 1
        self._start(position, accelerometer, z, commanded_position, last)

    def _plausible(self):
        rows, limits = self._state_limits()
        return bool((np.abs(self.filter.x[rows]) <= limits).all())  # NaN: implausible

    def _state_limits(self):
        """The state's rows that :data:`PLAUSIBLE_STATE` bounds and their bounds, built once
        (one comparison per update instead of one per block)."""
        b = PLAUSIBLE_STATE
        key = (b["joint_angle"], b["joint_velocity"], b["body_rate"], b["accel_world"])
        cached = getattr(self, "_limits_of_state", None)
        if cached is None or cached[0] != key:
            s = self.model.slices
            blocks = (("th", key[0]), ("thd", key[1]), ("w", key[2]), ("a", key[3]))
            rows = np.concatenate([np.arange(self.model.dim_x)[s[k]] for k, _ in blocks])
            limits = np.concatenate([np.full(s[k].stop - s[k].start, lim) for k, lim in blocks])
            self._limits_of_state = cached = (key, rows, limits)
        return cached[1], cached[2]

    def _refresh_body_frame(self):
        m = self.model
        m.previous_body = m.body_rotation(self.filter.x[m.slices["th"]], m.previous_body)

    # --------------------------------------------------------- estimates
    def _need(self):
        if self.filter is None:
            raise RuntimeError("no estimate yet: call update() first")
        return self.filter

    @property
    def x(self):
        return self._need().x

    @property
    def P(self):
        return self._need().P

    @property
    def body_orientation(self):
        return self._need().x[self.model.slices["q"]].copy()

    @property
    def head_orientation(self):
        V = quat.rotation_matrix(self.body_orientation)
        return quat.from_rotation_matrix(V @ self.model.previous_body.T)

    @property
    def joint_angles(self):
        return self._need().x[self.model.slices["th"]].copy()

    @property
    def joint_angle_std(self):
        s = self.model.slices["th"]
        return np.sqrt(np.diag(self._need().P)[s])
