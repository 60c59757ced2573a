"""Process and measurement models of the snake for the Kalman filters (report §4.2).

State (eq. 4.3), for N modules, ``n = 13 + 3N``::

    x = [a (3), q (4), ω (3), ω̇ (3), θ (N), θ̇ (N), θ̈ (N)]

``a``: world-frame acceleration of the body frame's origin; ``q``: the body
frame's orientation in the world (w, x, y, z); ``ω``, ``ω̇``: its angular
velocity and acceleration in body axes; θ and its rates: the joints.

Measurements (eq. 4.13), ``m = 7N``::

    z = [encoders (N), accelerometers (N × 3, module by module), gyros (N × 3)]

Accelerometers read specific force (``+9.81 m/s²`` up at rest) and gyros the
module's angular velocity, both in the module's body frame (docs/conventions.md).

Examples
--------
>>> import numpy as np
>>> model = SnakeModel(4)
>>> x = model.initial_state()
>>> z = model.hx(x[None])[0]
>>> z.shape, np.round(z[4:7], 2)   # module 1 at rest, level: gravity along its +z
((28,), array([0.  , 0.  , 9.81]))
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from ..specs import SEA_SNAKE_MODULE
from . import quaternion as quat
from .chain import BODY_FRAMES, angular_rate, body_frame, chain_frames

GRAVITY = np.array([0.0, 0.0, -9.81])
"""Gravitational acceleration in the world frame (z up), m/s²."""


def _cross(a, b):
    """Cross product over the last axis (np.cross without its axis juggling; ~3× faster here)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def _rows_differing_from_first(A):
    """Row indices of ``A`` (B, k) to compute: the first and every row unlike it."""
    differ = np.any(A[1:] != A[:1], axis=1)
    return np.concatenate(([0], 1 + np.flatnonzero(differ)))


def _expand(values, rows, B):
    """Results for the rows ``rows`` spread to a batch of ``B`` (other rows copy row 0)."""
    if isinstance(values, tuple):
        return tuple(_expand(v, rows, B) for v in values)
    if rows.size == B:  # every row computed (always so for sigma points)
        return values
    index = np.zeros(B, dtype=int)
    index[rows] = np.arange(rows.size)
    return values[index]


PROCESS_NOISE_FORMS = ("all_states", "report")
"""How the snake filters add process noise (:class:`SnakeModel`'s ``process_noise``):

* ``"all_states"``: a density on every block of the state, added after the propagation,
  ``P⁻ = F P Fᵀ + Q`` (the package's form before the report's was available; the defaults
  of :class:`NoiseSettings` were tuned for it);
* ``"report"``: the report's §4.2.1, noise only on the highest derivatives (``a``, ``ω̇``,
  ``θ̈``), added before the propagation, ``P⁻ = F (P + Q) Fᵀ``, so the process model spreads
  it to ``ω``, ``q``, ``θ̇`` and ``θ``; the densities of the lower blocks are not used."""

HIGHEST_DERIVATIVES = ("a", "wd", "thdd")
"""The state blocks (:attr:`SnakeModel.slices`) that carry process noise in the report's form:
the world acceleration, the body's angular acceleration and the joint accelerations (the
highest derivative of each chain of the third-order model, eqs. 4.4-4.11)."""

START_JOINT_STD = {"measured": 0.05, "commanded": 0.15, "last_estimate": 0.15, "unknown": 0.6}
"""Initial standard deviation (rad) of a joint angle in :meth:`SnakeModel.start_state`, by
where the angle came from: its encoder; its commanded angle (the joints trail their
commands by a few degrees, more under load); the filter's last estimate (a restart); nothing
(0 rad; a joint's range is ±π/2). Assumptions, chosen so that a guessed joint is corrected by
its neighbours' IMUs within a few samples instead of being held near the guess."""

START_ANGLE_LIMIT = np.pi
"""A start value of a joint angle beyond this (rad) is not believed (its range is ±π/2)."""


@dataclass(frozen=True)
class NoiseSettings:
    """Process and measurement noise of the snake filters.

    Process noise is given as spectral densities (variance per second, added
    as ``density · Δt`` each step) on every part of the state; the highest
    derivatives carry most of it. In the report's form (``process_noise="report"`` of
    :class:`SnakeModel`, §4.2.1) only the densities of the highest derivatives
    (``accel_world``, ``body_accel``, ``joint_accel`` and their gains) are used.
    Measurement noise is a standard deviation per sensor. ``*_gain`` terms are the state-based
    inflation of §4.2.6. All values are assumptions tuned on the package's
    synthetic trials (the report gives none).

    ``silent_joint_command_std`` is not in the report: a joint whose encoder has been missing
    for :data:`~seasnake_edu.estimation.snake_estimator.SILENT_JOINT_AFTER` or longer (a
    module that lost its feedback) still follows its commands, so its commanded angle
    (``commanded_position`` of :meth:`SnakeEstimator.update
    <seasnake_edu.estimation.SnakeEstimator.update>`) is read as its encoder, with this
    deviation for the joint's tracking error. It assumes the robot's controller still drives
    the silent module (its feedback is lost, not its power): a module that reboots goes limp
    and does not follow its commands, and there the commands mislead the filter badly
    (``benchmarks/RESULTS.md``: head errors 3.5 / 2.1 / 7.3° became 11.5 / 7.9 / 36° with four
    modules rebooting). So no preset for a robot that may reboot has it: the defaults and
    :data:`SIMULATOR_NOISE` have none; :data:`SIMULATOR_NOISE_DRIVEN_SILENT` has it calibrated
    on the simulator's trials, for modules known to be still driven.

    ``silent_joint_angle`` is the one setting for silent joints in :data:`SIMULATOR_NOISE`
    (0.03). On synthetic trials the same 0.03 lets the EKF's 3σ band, or the SSUKF's with
    ``sigma_alpha=0.1, sigma_beta=2`` (:class:`~seasnake_edu.estimation.SnakeEstimator`),
    cover silent joints 97-99 % of the time; the defaults keep None because with the
    default, unscaled SSUKF it widens the joints' error (1.2 to 5.2°) for 84 % coverage
    (``benchmarks/RESULTS.md``, Estimation, item 2d).
    """

    accel_world: float = 4.0  # (m/s²)²/s  on a
    orientation: float = 1e-6  # 1/s        on q
    body_rate: float = 0.05  # (rad/s)²/s on ω
    body_accel: float = 20.0  # (rad/s²)²/s on ω̇
    body_accel_gain: float = 2.0  # × (|ω̇|² + |ω|²)
    joint_angle: float = 1e-5  # rad²/s (calibration: benchmarks/RESULTS.md, 2026-12-17)
    joint_velocity: float = 0.05  # (rad/s)²/s
    joint_accel: float = 300.0  # (rad/s²)²/s
    joint_accel_gain: float = 2.0  # × (θ̈² + θ̇²)
    encoder_std: float = 0.005  # rad
    accelerometer_std: float = 0.6  # m/s²
    accelerometer_gyro_gain: float = 1.5  # variance added per rad/s of the module's gyro reading
    gyro_std: float = 0.1  # rad/s (white noise, unmodelled bias and model error together)
    accelerometer_std_unadjusted: float | None = None  # m/s², the constant deviation used
    # without the state-based adjustment (noise_adjustment=False); None: accelerometer_std
    silent_joint_angle: float | None = None  # rad²/s on θ of joints without an encoder reading,
    # as a turn of the joint that leaves the head in place (SnakeModel.Q_silent_joints);
    # None: such joints get ``joint_angle`` like the others
    silent_joint_command_std: float | None = None  # rad: a silent joint's commanded angle
    # stands in for its encoder with this deviation, the joint's tracking error
    # (SnakeEstimator.update, given commanded_position); None: no reading of its own


class SnakeModel:
    """The snake's process model (eqs. 4.4–4.12) and measurement model (4.14–4.19).

    Both work on batches of states ``(B, n)``, so the filters push all sigma
    points (or all Jacobian columns) through at once.

    Parameters
    ----------
    n_modules : int
    body_frame : str
        One of :data:`~seasnake_edu.estimation.chain.BODY_FRAMES`.
    noise : NoiseSettings
    noise_adjustment : bool
        Inflate Q with the estimated rates and each accelerometer's R with its
        gyro's reading (§4.2.6).
    damping : float
        τ of the damped world acceleration ``a_k = e^{−τΔt} a_{k−1}`` (eq. 4.4;
        the report uses about 20 /s).
    command_blend : float
        λ of eq. (4.12): the share of the commanded joint velocity mixed into θ̇.
    derivatives : {"analytic", "finite_difference"}
        How the measurement model gets the modules' rates: exactly, from the
        joint axes and the eigenvector derivatives of the virtual chassis
        (one chain evaluation per state), or by the report's finite differences
        of the kinematics (eq. 4.18; three evaluations). They agree to ~1e-7.
    fd_step : float
        Time step (s) of the finite differences of the kinematics in the
        measurement model; it need not be the filter's Δt (a short step is a
        better derivative).
    process_noise : {"all_states", "report"}
        How process noise enters (:data:`PROCESS_NOISE_FORMS`): ``"all_states"`` (default),
        a density on every state block added after the propagation, ``P⁻ = F P Fᵀ + Q``;
        ``"report"``, the report's §4.2.1, only on the highest derivatives
        (:data:`HIGHEST_DERIVATIVES`) and added before, ``P⁻ = F (P + Q) Fᵀ``. The model
        gives :meth:`Q_diagonal` for the form; the filter must add it at the right time
        (:attr:`noise_before_propagation`, which :class:`SnakeEstimator` passes on).
    compiled : bool, optional
        Evaluate :meth:`hx` (with ``derivatives="analytic"``), :meth:`fx` and
        :meth:`body_rotation` in the numba-compiled kernels of
        :mod:`~seasnake_edu.estimation.kernel`, which give the numpy code's results
        to rounding several times faster. None (the
        default): compiled if numba is installed, else the numpy code with a
        warning; False: the numpy code (the readable reference).
    """

    def __init__(
        self,
        n_modules,
        body_frame="virtual_chassis",
        noise=None,
        noise_adjustment=True,
        damping=20.0,
        command_blend=0.25,
        fd_step=1e-3,
        derivatives="analytic",
        compiled=None,
        process_noise="all_states",
    ):
        if process_noise not in PROCESS_NOISE_FORMS:
            raise ValueError(
                f"process_noise must be one of {PROCESS_NOISE_FORMS}, got {process_noise!r}"
            )
        self.process_noise = process_noise
        if not isinstance(n_modules, (int, np.integer)) or n_modules < 3:
            raise ValueError(f"n_modules must be an integer >= 3, got {n_modules!r}")
        if body_frame not in BODY_FRAMES:
            raise ValueError(f"body_frame must be one of {BODY_FRAMES}, got {body_frame!r}")
        if not 0.0 <= command_blend <= 1.0:
            raise ValueError(f"command_blend must be in [0, 1], got {command_blend!r}")
        if not damping >= 0:
            raise ValueError(f"damping must be >= 0 (1/s), got {damping!r}")
        if derivatives not in ("analytic", "finite_difference"):
            raise ValueError(
                f"derivatives must be 'analytic' or 'finite_difference', got {derivatives!r}"
            )
        self.derivatives = derivatives
        from . import kernel  # numba (about a second to import): only when first needed

        if compiled is None:
            if not kernel.AVAILABLE:
                warnings.warn(
                    "numba is not installed: the snake's measurement and process models run "
                    "their numpy code, several times slower (pip install numba)",
                    RuntimeWarning,
                    stacklevel=2,
                )
            compiled = kernel.AVAILABLE
        elif compiled and not kernel.AVAILABLE:
            raise ValueError("compiled=True needs numba, which is not installed")
        self.compiled = bool(compiled)
        if not fd_step > 0:
            raise ValueError(f"fd_step must be > 0 s, got {fd_step!r}")
        N = self.n_modules = int(n_modules)
        self.body_frame = body_frame
        self.noise = NoiseSettings() if noise is None else noise
        self.noise_adjustment = bool(noise_adjustment)
        self.damping, self.command_blend, self.fd_step = (
            float(damping),
            float(command_blend),
            float(fd_step),
        )
        self.dim_x = 13 + 3 * N
        self.dim_z = 7 * N
        s = self.slices = {
            "a": slice(0, 3),
            "q": slice(3, 7),
            "w": slice(7, 10),
            "wd": slice(10, 13),
            "th": slice(13, 13 + N),
            "thd": slice(13 + N, 13 + 2 * N),
            "thdd": slice(13 + 2 * N, 13 + 3 * N),
        }
        self.z_slices = {"enc": slice(0, N), "acc": slice(N, 4 * N), "gyro": slice(4 * N, 7 * N)}
        self.previous_body = np.eye(
            3
        )  # body-frame rotation (in the head frame) at the last estimate
        self.commanded_velocity = None
        self.silent_joints = np.zeros(N, dtype=bool)  # joints whose encoder the sample lacks
        # silent joints whose encoder row holds their commanded angle this sample
        # (NoiseSettings.silent_joint_command_std; R_diagonal gives those rows its variance)
        self.commanded_rows = np.zeros(N, dtype=bool)
        n = self.noise
        q_diag = np.empty(self.dim_x)
        q_diag[s["a"]] = n.accel_world
        q_diag[s["q"]] = n.orientation
        q_diag[s["w"]] = n.body_rate
        q_diag[s["wd"]] = n.body_accel
        q_diag[s["th"]] = n.joint_angle
        q_diag[s["thd"]] = n.joint_velocity
        q_diag[s["thdd"]] = n.joint_accel
        if process_noise == "report":  # only the highest derivatives (§4.2.1)
            keep = np.zeros(self.dim_x, dtype=bool)
            for key in HIGHEST_DERIVATIVES:
                keep[s[key]] = True
            q_diag[~keep] = 0.0
        self._q_density = q_diag

    @property
    def noise_before_propagation(self):
        """True when :meth:`Q` is to be added before the propagation (the report's form)."""
        return self.process_noise == "report"

    # ----------------------------------------------------------------- state
    def initial_state(self, joint_angles=None, orientation=(1.0, 0, 0, 0)):
        """A state at rest: the given joint angles and body orientation, all rates zero."""
        x = np.zeros(self.dim_x)
        x[self.slices["q"]] = quat.normalize(np.asarray(orientation, dtype=float))
        if joint_angles is not None:
            x[self.slices["th"]] = joint_angles
        return x

    def initial_covariance(
        self,
        orientation_std=0.05,
        joint_std=0.05,
        joint_velocity_std=1.0,
        joint_accel_std=3.0,
        body_rate_std=0.5,
    ):
        """A diagonal covariance for :meth:`initial_state`.

        The rates start unknown (a snake may already be moving when the filter
        starts), so their standard deviations are of the order of a gait's.
        """
        s = self.slices
        d = np.empty(self.dim_x)
        d[s["a"]] = 1.0
        d[s["q"]] = orientation_std**2
        d[s["w"]] = body_rate_std**2
        d[s["wd"]] = 1.0
        d[s["th"]] = joint_std**2
        d[s["thd"]] = joint_velocity_std**2
        d[s["thdd"]] = joint_accel_std**2
        return np.diag(d)

    def start_state(
        self,
        position,
        accelerometer,
        head_yaw=0.0,
        commanded_position=None,
        last_estimate=None,
    ):
        """A state and covariance to start a filter from one feedback sample.

        The joint angles are the encoders where they reported, else the commanded
        angles, else ``last_estimate`` (a restarting filter's), else 0 rad, each with
        its standard deviation from :data:`START_JOINT_STD`. Roll and pitch come from
        the accelerometers: each module's measured "up", turned into the body frame by
        the kinematics, averaged over the modules that agree with the median (a flipped
        IMU does not); the heading is set so the head points at ``head_yaw`` (yaw is not
        observable from gravity). The rates start at zero with the spread of
        :meth:`initial_covariance`. Also sets :attr:`previous_body` to the start's body
        frame, as :meth:`hx` needs.

        Parameters
        ----------
        position : (N,) array
            Encoders, rad (NaN where missing).
        accelerometer : (N, 3) array
            m/s² in module axes (NaN where missing).
        head_yaw : float
            Heading of the head, rad.
        commanded_position, last_estimate : (N,) arrays, optional

        Returns
        -------
        x0 : (n,) array
        P0 : (n, n) array

        Examples
        --------
        >>> import numpy as np
        >>> model = SnakeModel(4)
        >>> up = np.tile([0.0, 0.0, 9.81], (4, 1))  # straight and level: +z up in every module
        >>> x0, P0 = model.start_state([0.0, np.nan, 0.0, 0.0], up, commanded_position=np.zeros(4))
        >>> np.round(x0[3:7], 6).tolist(), round(float(np.sqrt(P0[14, 14])), 2)  # joint 2 guessed
        ([1.0, 0.0, 0.0, 0.0], 0.15)
        """
        N = self.n_modules
        position = np.asarray(position, dtype=float).reshape(N)
        accelerometer = np.asarray(accelerometer, dtype=float).reshape(N, 3)
        theta = np.zeros(N)
        std = np.full(N, START_JOINT_STD["unknown"])
        # Filled from the least to the most trusted source, each overwriting the one before.
        for source, values in (
            ("last_estimate", last_estimate),
            ("commanded", commanded_position),
            ("measured", position),
        ):
            if values is None:
                continue
            values = np.asarray(values, dtype=float).reshape(N)
            ok = np.isfinite(values) & (np.abs(values) <= START_ANGLE_LIMIT)
            theta = np.where(ok, values, theta)
            std = np.where(ok, START_JOINT_STD[source], std)
        R, p = chain_frames(theta[None])
        Rb, _ = body_frame(R, p, self.body_frame, None)
        Rb = Rb[0]
        W = np.swapaxes(Rb, -1, -2) @ R[0]  # modules in the body frame
        ok = np.all(np.isfinite(accelerometer), axis=1)
        if np.any(ok):
            # Each module's "up" in body axes; those far from the consensus (a
            # corrupted or flipped IMU) are left out of the average.
            u = np.einsum("nij,nj->ni", W[ok], accelerometer[ok])
            u = u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
            consensus = np.median(u, axis=0)
            agree = u @ consensus > 0.5 * max(np.linalg.norm(consensus), 1e-12)
            up_body = (u[agree] if np.any(agree) else u).sum(axis=0)
        else:
            up_body = W[0] @ np.array([0.0, 0.0, 1.0])
        up_body = up_body / max(np.linalg.norm(up_body), 1e-12)
        # The smallest rotation taking the measured "up" (body axes) to world +z ...
        z = np.array([0.0, 0.0, 1.0])
        axis = np.cross(up_body, z)
        s, c = np.linalg.norm(axis), float(up_body @ z)
        V = (
            np.eye(3)
            if s < 1e-12
            else quat.rotation_matrix(quat.from_axis_angle(axis, np.arctan2(s, c)))
        )
        if s < 1e-12 and c < 0:
            V = np.diag([1.0, -1.0, -1.0])
        # ... then turned about world z so the head has the requested heading.
        head = V @ Rb.T
        yaw = np.arctan2(head[1, 0], head[0, 0])
        V = quat.rotation_matrix(quat.from_axis_angle(z, float(head_yaw) - yaw)) @ V
        self.previous_body = Rb
        x0 = self.initial_state(theta, quat.from_rotation_matrix(V))
        P0 = self.initial_covariance()
        th = np.arange(N) + self.slices["th"].start
        P0[th, th] = std**2
        return x0, P0

    def head_orientation(self, x):
        """The head's orientation (4,) in the world (w, x, y, z) for one state ``x``.

        The state holds the body frame's orientation ``V``; the head's is ``V R_bᵀ``
        with ``R_b`` the body frame in the head frame from the state's joint angles
        (:meth:`body_rotation`, continuous with :attr:`previous_body`).

        Examples
        --------
        >>> import numpy as np
        >>> model = SnakeModel(16)
        >>> x = model.initial_state(np.zeros(16))   # straight: the body frame is the head's
        >>> np.round(model.head_orientation(x), 6).tolist()
        [1.0, 0.0, 0.0, 0.0]
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.dim_x,):
            raise ValueError(f"x must have shape ({self.dim_x},), got {x.shape}")
        V = quat.rotation_matrix(quat.normalize(x[self.slices["q"]]))
        Rb = self.body_rotation(x[self.slices["th"]])
        return quat.from_rotation_matrix(V @ Rb.T)

    # --------------------------------------------------------- process model
    def fx(self, X, dt, commanded_velocity=None):
        """Process model for a batch ``X`` (B, n) -> (B, n) (or a single state (n,))."""
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        X = np.atleast_2d(X)
        if self.compiled and X.shape[1] == self.dim_x:
            out = self._fx_compiled(X, dt, commanded_velocity)
            if out is not None:
                return out[0] if single else out
        s = self.slices
        out = X.copy()
        out[:, s["a"]] = np.exp(-self.damping * dt) * X[:, s["a"]]
        out[:, s["q"]] = quat.normalize(quat.integrate_body_rate(X[:, s["q"]], X[:, s["w"]], dt))
        out[:, s["w"]] = X[:, s["w"]] + X[:, s["wd"]] * dt
        th, thd, thdd = X[:, s["th"]], X[:, s["thd"]], X[:, s["thdd"]]
        out[:, s["th"]] = th + thd * dt + 0.5 * thdd * dt**2
        v = thd + thdd * dt
        if commanded_velocity is not None:
            cmd = np.asarray(commanded_velocity, dtype=float)
            ok = np.isfinite(cmd)
            lam = self.command_blend
            v = np.where(ok, (1 - lam) * v + lam * np.where(ok, cmd, 0.0), v)
        out[:, s["thd"]] = v
        return out[0] if single else out

    def _fx_compiled(self, X, dt, commanded_velocity):
        """:meth:`fx` through the compiled kernel; None where the numpy code must do it."""
        from . import kernel  # numba (about a second to import): only when first needed

        N = self.n_modules
        if commanded_velocity is None:
            cmd, blend = np.full(N, np.nan), 0.0
        else:
            cmd = np.asarray(commanded_velocity, dtype=float)
            if cmd.shape != (N,):
                return None  # the numpy code broadcasts (or refuses) other shapes
            blend = self.command_blend
        out = np.empty_like(X)
        dt = float(dt)
        status = kernel.process_batch(
            np.ascontiguousarray(X), dt, np.exp(-self.damping * dt), N, cmd, blend, out
        )
        return out if status == kernel.OK else None

    def F(self, x, dt, commanded_velocity=None):
        """Jacobian ``∂fx/∂x`` (n, n) of the process model at one state ``x`` (analytic).

        Every block is linear in the state except the quaternion's: with
        ``u = q ⊗ r(ω Δt)``, ``r(v) = (cos(|v|/2), sin(|v|/2) v/|v|)`` and
        ``q' = u/|u|``, ``∂q'/∂q = N(u) [r]_R`` and ``∂q'/∂ω = N(u) [q]_L ∂r/∂v Δt``
        with ``N(u) = (I − ûûᵀ)/|u|``. A joint with a finite command has
        ``∂θ̇'/∂θ̇ = 1 − λ`` (eq. 4.12).

        Examples
        --------
        >>> import numpy as np
        >>> model = SnakeModel(4)
        >>> x = model.initial_state(np.full(4, 0.2))
        >>> x[7:10] = [0.3, -0.2, 0.5]
        >>> h = 1e-6 * np.eye(model.dim_x)
        >>> fd = np.array([(model.fx(x + e, 0.02) - model.fx(x - e, 0.02)) / 2e-6 for e in h]).T
        >>> bool(np.allclose(model.F(x, 0.02), fd, atol=1e-8))
        True
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.dim_x,):
            raise ValueError(f"x must have shape ({self.dim_x},), got {x.shape}")
        dt = float(dt)
        s, N = self.slices, self.n_modules
        gain = np.ones(N)
        if commanded_velocity is not None:
            ok = np.isfinite(np.asarray(commanded_velocity, dtype=float))
            gain = np.where(ok, 1.0 - self.command_blend, 1.0)
        if self.compiled and gain.shape == (N,) and np.isfinite(x).all():
            from . import kernel  # numba (about a second to import): only when first needed

            J = np.empty((self.dim_x, self.dim_x))
            kernel.process_jacobian(x, dt, np.exp(-self.damping * dt), N, gain, J)
            return J
        J = np.eye(self.dim_x)
        J[s["a"], s["a"]] *= np.exp(-self.damping * dt)
        q, v = x[s["q"]], x[s["w"]] * dt
        angle = float(np.sqrt(v @ v))
        half = 0.5 * angle
        # r(v) = (cos(|v|/2), k v): k and (dk/d|v|)/|v| (series where the closed form cancels).
        if angle < 1e-6:  # quaternion.from_rotation_vector's own series
            k, dk = 0.5 - angle**2 / 48.0, -1.0 / 24.0
        else:
            k = np.sin(half) / angle
            if angle < 0.1:
                a2 = angle * angle
                dk = -1.0 / 24.0 + a2 / 960.0 - a2 * a2 / 107520.0 + a2**3 / 23224320.0
            else:
                dk = (half * np.cos(half) - np.sin(half)) / angle**3
        r = np.concatenate([[np.cos(half)], k * v])
        dr = np.empty((4, 3))
        dr[0] = -0.5 * k * v  # d cos(|v|/2)/dv = −½ sin(|v|/2) v/|v|
        dr[1:] = k * np.eye(3) + dk * np.outer(v, v)
        rw, rx, ry, rz = r
        pw, px, py, pz = q
        # q ⊗ r = [r]_R q = [q]_L r
        right = np.array(
            [[rw, -rx, -ry, -rz], [rx, rw, rz, -ry], [ry, -rz, rw, rx], [rz, ry, -rx, rw]]
        )
        left = np.array(
            [[pw, -px, -py, -pz], [px, pw, -pz, py], [py, pz, pw, -px], [pz, -py, px, pw]]
        )
        u = right @ q  # q ⊗ r
        nu = float(np.sqrt(u @ u))
        if nu > 1e-300:
            uh = u / nu
            norm_j = (np.eye(4) - np.outer(uh, uh)) / nu
        else:  # normalize() maps a zero quaternion to the identity: a constant
            norm_j = np.zeros((4, 4))
        J[s["q"], s["q"]] = norm_j @ right
        J[s["q"], s["w"]] = norm_j @ left @ dr * dt
        J[s["w"], s["wd"]] = dt * np.eye(3)
        th, thd, thdd = (np.arange(N) + s[key].start for key in ("th", "thd", "thdd"))
        J[th, thd] = dt
        J[th, thdd] = 0.5 * dt * dt
        J[thd, thd] = gain
        J[thd, thdd] = gain * dt
        return J

    def Q(self, x, dt):
        """Process noise for one step from state ``x`` (§4.2.6 inflation if enabled).

        With ``process_noise="report"`` only the highest derivatives' entries are nonzero
        and the filter adds Q before propagating, ``P⁻ = F (P + Q) Fᵀ`` (§4.2.1); otherwise
        every block has its density and ``P⁻ = F P Fᵀ + Q``.
        """
        return np.diag(self.Q_diagonal(x, dt))

    def Q_diagonal(self, x, dt):
        """The diagonal of :meth:`Q` (n,), which the filters take as it is (Q is diagonal)."""
        d = self._q_density.copy()
        if self.noise_adjustment:
            s, n = self.slices, self.noise
            rate = float(x[s["wd"]] @ x[s["wd"]] + x[s["w"]] @ x[s["w"]])
            d[s["wd"]] += n.body_accel_gain * min(rate, 1e6)
            d[s["thdd"]] += n.joint_accel_gain * np.minimum(
                x[s["thdd"]] ** 2 + x[s["thd"]] ** 2, 1e6
            )
        d *= dt
        return d

    def Q_silent_joints(self, x, dt, step=1e-4):
        """:meth:`Q_diagonal`, with the joints of :attr:`silent_joints` given
        ``noise.silent_joint_angle`` as turns that leave the head in place: (n, n), or the
        diagonal (n,) when no joint is silent or the setting is None.

        The body frame (the virtual chassis) is computed from all the joint angles, so a joint
        that turns while its encoder is silent also turns the body frame within the robot; for
        the long, thin shapes of the gaits the chassis' roll swings with small joint changes.
        Noise on θ_j alone (the diagonal form) says the body frame stays where it is in the
        world while the joint turns, and the filter then takes the chassis' swing for
        information about the joint (its 3σ band covered a silent joint 70 % of the time on
        simulator trials). Here the joint's noise is the turn ``δθ_j`` together with the turn
        ``δq = (∂q/∂θ_j)|_head δθ_j`` of the body frame that keeps the head's orientation,
        ``Q += d_j Δt g_j g_jᵀ``, ``g_j = e_θj + ∂q/∂θ_j`` (central differences of
        :meth:`body_rotation`, ``step`` rad). In a head-fixed body frame ``∂q/∂θ_j = 0`` and
        this is the diagonal form with the density ``d_j``.

        Examples
        --------
        >>> import numpy as np
        >>> from dataclasses import replace
        >>> model = SnakeModel(6, noise=replace(NoiseSettings(), silent_joint_angle=0.03))
        >>> x = model.initial_state(joint_angles=[0.3, -0.5, 0.4, 0.6, -0.2, 0.5])
        >>> model.Q_silent_joints(x, 0.02).shape        # no joint silent: the diagonal
        (31,)
        >>> model.silent_joints[2] = True
        >>> Q = model.Q_silent_joints(x, 0.02)
        >>> s = model.slices
        >>> float(Q[s["th"], s["th"]][2, 2]) == 0.03 * 0.02
        True
        >>> bool(np.abs(Q[s["q"], s["th"].start + 2]).max() > 0)   # the chassis turns with it
        True
        """
        d = self.Q_diagonal(x, dt)
        density = self.noise.silent_joint_angle
        silent = np.flatnonzero(self.silent_joints)
        if density is None or silent.size == 0:
            return d
        s = self.slices
        x = np.asarray(x, dtype=float)
        theta, q0 = x[s["th"]], x[s["q"]]
        Rb0 = self.body_rotation(theta, self.previous_body)
        head = quat.rotation_matrix(q0) @ Rb0.T  # kept while the joint turns
        Q = np.diag(d)
        for j in silent:
            g = np.zeros(self.dim_x)
            ends = []
            for sign in (1.0, -1.0):
                turned = theta.copy()
                turned[j] += sign * step
                qj = quat.from_rotation_matrix(head @ self.body_rotation(turned, Rb0))
                ends.append(-qj if qj @ q0 < 0 else qj)
            g[s["q"]] = (ends[0] - ends[1]) / (2 * step)
            g[s["th"].start + j] = 1.0
            k = s["th"].start + j
            Q[k, k] -= d[k]
            Q += float(density) * float(dt) * np.outer(g, g)
        return Q

    # ------------------------------------------------- compiled prediction
    def _predict_arguments(self, dt, commanded_velocity):
        """The process model's arguments for :mod:`~seasnake_edu.estimation.predict_kernel`,
        or None where the numpy code must predict: not compiled, a joint silent under
        ``noise.silent_joint_angle`` (a dense Q, :meth:`Q_silent_joints`), or commands of
        another shape than (N,)."""
        if not self.compiled:
            return None
        if self.noise.silent_joint_angle is not None and np.any(self.silent_joints):
            return None
        N, dt = self.n_modules, float(dt)
        if commanded_velocity is None:
            cmd, blend, gain = np.full(N, np.nan), 0.0, np.ones(N)
        else:
            cmd = np.asarray(commanded_velocity, dtype=float)
            if cmd.shape != (N,):
                return None
            blend = self.command_blend
            gain = np.where(np.isfinite(cmd), 1.0 - blend, 1.0)  # as in F
        n = self.noise
        return (
            dt,
            np.exp(-self.damping * dt),
            N,
            gain,
            cmd,
            blend,
            self._q_density,
            self.noise_adjustment,
            float(n.body_accel_gain),
            float(n.joint_accel_gain),
        )

    def propagate_ekf(self, x, P, dt, noise_before_propagation, commanded_velocity=None):
        """The EKF's prediction in one compiled call: ``(fx(x), F P Fᵀ + Q)`` or, with
        ``noise_before_propagation``, ``(fx(x), F (P + Q) Fᵀ)``; Q from :meth:`Q_diagonal`.

        The filters' ``propagate`` hook (:class:`~seasnake_edu.estimation.ExtendedKalmanFilter`)
        through :func:`~seasnake_edu.estimation.predict_kernel.ekf_predict`; :meth:`fx`,
        :meth:`F` and :meth:`Q_diagonal` are its reference. None where the numpy code must do
        it (see :meth:`_predict_arguments`; a state that is not finite). With no joint
        silent, :meth:`Q_silent_joints` is :meth:`Q_diagonal`, so the hook serves either.

        Examples
        --------
        >>> import numpy as np
        >>> model = SnakeModel(4)
        >>> x, P = model.initial_state(np.full(4, 0.2)), 0.01 * np.eye(model.dim_x)
        >>> x_new, P_new = model.propagate_ekf(x, P, 0.02, False)
        >>> F = model.F(x, 0.02)
        >>> bool(np.allclose(P_new, F @ P @ F.T + model.Q(x, 0.02), rtol=1e-12, atol=0))
        True
        """
        args = self._predict_arguments(dt, commanded_velocity)
        if args is None:
            return None
        from . import predict_kernel  # numba (about a second to import): only when first needed

        dt, decay, N, gain, cmd, blend, density, adjust, body_gain, joint_gain = args
        x = np.ascontiguousarray(x, dtype=float)
        P = np.ascontiguousarray(P, dtype=float)
        x_new, P_new = np.empty_like(x), np.empty_like(P)
        status = predict_kernel.ekf_predict(
            x,
            P,
            dt,
            decay,
            N,
            gain,
            cmd,
            blend,
            density,
            adjust,
            body_gain,
            joint_gain,
            bool(noise_before_propagation),
            x_new,
            P_new,
        )
        return (x_new, P_new) if status == predict_kernel.OK else None

    def propagate_sigma_points(
        self, x, P, L, unit, Wm, Wc, dt, noise_before_propagation, commanded_velocity=None
    ):
        """The unscented prediction in one compiled call, with :meth:`mean` as the mean.

        The sigma points ``x + unit Lᵀ`` (L the lower factor of P; with
        ``noise_before_propagation`` L is not read and the points come from ``P + Q``),
        through :meth:`fx`, their :meth:`mean` and ``Σ Wc (χ' − x̄)(χ' − x̄)ᵀ`` (``+ Q`` unless
        the noise came before): the filters' ``propagate`` hook
        (:class:`~seasnake_edu.estimation.UnscentedKalmanFilter`) through
        :func:`~seasnake_edu.estimation.predict_kernel.sigma_point_predict`. None where the
        numpy code must do it (as :meth:`propagate_ekf`; also a ``P + Q`` that needs repair).

        Examples
        --------
        >>> import numpy as np
        >>> from seasnake_edu.estimation import SphericalSimplexSigmaPoints
        >>> model = SnakeModel(4)
        >>> pts = SphericalSimplexSigmaPoints(model.dim_x)
        >>> x, P = model.initial_state(np.full(4, 0.2)), 0.01 * np.eye(model.dim_x)
        >>> x_new, P_new = model.propagate_sigma_points(
        ...     x, P, np.linalg.cholesky(P), pts._unit, pts.Wm, pts.Wc, 0.02, False)
        >>> sf = model.fx(pts.sigma_points(x, P), 0.02)
        >>> bool(np.allclose(x_new, model.mean(sf, pts.Wm), rtol=1e-12, atol=1e-15))
        True
        """
        args = self._predict_arguments(dt, commanded_velocity)
        if args is None:
            return None
        from . import predict_kernel  # numba (about a second to import): only when first needed

        dt, decay, N, _, cmd, blend, density, adjust, body_gain, joint_gain = args
        before = bool(noise_before_propagation)
        x = np.ascontiguousarray(x, dtype=float)
        P = np.ascontiguousarray(P, dtype=float)
        Lt = P if before else np.ascontiguousarray(np.asarray(L, dtype=float).T)  # not read
        x_new, P_new = np.empty_like(x), np.empty_like(P)
        status = predict_kernel.sigma_point_predict(
            x,
            P,
            Lt,
            np.ascontiguousarray(unit, dtype=float),
            np.ascontiguousarray(Wm, dtype=float),
            np.ascontiguousarray(Wc, dtype=float),
            dt,
            decay,
            N,
            cmd,
            blend,
            density,
            adjust,
            body_gain,
            joint_gain,
            before,
            x_new,
            P_new,
        )
        return (x_new, P_new) if status == predict_kernel.OK else None

    # ----------------------------------------------------- measurement model
    def kinematics(self, theta, theta_dot, theta_ddot, previous=None):
        """Module orientations, positions and their rates in the body frame for a batch.

        Returns a dict with ``W`` (B, N, 3, 3) module orientations in the body
        frame, ``p`` (B, N, 3) positions, ``p_dot``, ``p_ddot`` (their rates by
        central differences of the kinematics, step ``fd_step``, as the report's
        §4.2.5), ``w_rel`` (B, N, 3) the modules' angular velocity relative to the
        body frame in their own axes (eq. 4.18; the chain's part from the joint
        rates, the body frame's by a central difference), and ``body`` (B, 3, 3)
        the body frame's rotation in the head frame.
        """
        h = self.fd_step
        prev = self.previous_body if previous is None else previous
        th = np.stack(
            [
                theta - theta_dot * h + 0.5 * theta_ddot * h * h,
                theta,
                theta + theta_dot * h + 0.5 * theta_ddot * h * h,
            ]
        )
        R, p = chain_frames(th)  # (3, B, N, 3, 3), (3, B, N, 3)
        # One body-frame computation for the three instants; signs are kept continuous
        # with the last estimate's frame (the instants are a few ms apart).
        Rb, c = body_frame(R, p, self.body_frame, prev)  # (3, B, 3, 3), (3, B, 3)
        R0 = R[1]
        W = np.swapaxes(Rb[1], -1, -2)[:, None] @ R0  # modules in the body frame, now
        pb = (p - c[:, :, None, :]) @ Rb  # rows: (R_bᵀ (p − c))ᵀ
        # Module angular velocity relative to the body frame, in module axes (eq. 4.18):
        # the chain's own rate, Σ_{j≤i} θ̇_j y_j (joint j turns about its body y axis),
        # less the body frame's rate relative to the head (a central difference).
        w_head = np.cumsum(theta_dot[..., None] * R0[..., :, 1], axis=-2)
        w_body = angular_rate(Rb[0], Rb[2], 2 * h)
        w_rel = np.einsum("bnji,bnj->bni", R0, w_head) - np.einsum("bnji,bj->bni", W, w_body)
        return {
            "W": W,
            "p": pb[1],
            "p_dot": (pb[2] - pb[0]) / (2 * h),
            "p_ddot": (pb[2] - 2 * pb[1] + pb[0]) / (h * h),
            "w_rel": w_rel,
            "body": Rb[1],
        }

    def kinematics_analytic(self, theta, theta_dot, theta_ddot, previous=None):
        """:meth:`kinematics` with exact derivatives instead of finite differences.

        One chain evaluation per state: module velocities and accelerations
        from the joint axes (``ṗ_i = Σ_{j≤i} θ̇_j y_j × (p_i − p_j)`` and its
        derivative), and the virtual chassis' rate from the derivative of the
        eigenvectors of the scatter matrix (``v̇_k = Σ_{l≠k} v_lᵀĊv_k/(λ_k − λ_l) v_l``).
        Where two spreads are equal the frame's rotation within them is taken as
        zero, as the frame itself keeps the previous axes there.
        """
        prev = self.previous_body if previous is None else previous
        B, N = theta.shape
        # The chain and its body frame depend on θ alone; the columns of a numerical
        # Jacobian for θ̇, θ̈ and the rigid-body states share the first row's θ, so
        # those rows are computed once and copied (row by row the same arithmetic).
        distinct = _rows_differing_from_first(theta)
        R, p = _expand(chain_frames(theta[distinct]), distinct, B)  # (B, N, 3, 3), (B, N, 3)
        y = R[..., :, 1]  # joint axes (body y), head frame
        w = np.cumsum(theta_dot[..., None] * y, axis=-2)  # module angular velocities
        # Sums over the joints up to i, Σ_{j≤i} u_j × (p_i − p_j) = (Σ u_j) × p_i − Σ u_j × p_j,
        # are running sums: O(N) per chain.
        ty = theta_dot[..., None] * y  # θ̇_j y_j
        v = _cross(w, p) - np.cumsum(_cross(ty, p), axis=-2)
        a_j = theta_ddot[..., None] * y + theta_dot[..., None] * _cross(w, y)  # d(θ̇_j y_j)/dt
        acc = (
            _cross(np.cumsum(a_j, axis=-2), p)
            - np.cumsum(_cross(a_j, p), axis=-2)
            + _cross(w, v)
            - np.cumsum(_cross(ty, v), axis=-2)
        )
        if self.body_frame == "head":
            Rb, c = np.broadcast_to(np.eye(3), (B, 3, 3)), np.zeros((B, 3))
            cd, cdd = np.zeros((B, 3)), np.zeros((B, 3))
        else:
            prev = np.asarray(prev, dtype=float)
            prev = prev[distinct] if prev.ndim == 3 else prev
            Rb, c = _expand(
                body_frame(R[distinct], p[distinct], self.body_frame, prev), distinct, B
            )
            cd, cdd = v.mean(axis=1), acc.mean(axis=1)
        X = p - c[:, None]
        Xd = v - cd[:, None]
        Xdd = acc - cdd[:, None]
        pb = X @ Rb  # body coordinates (rows)
        pbd_raw = Xd @ Rb  # R_bᵀ(ṗ − ċ)
        pbdd_raw = Xdd @ Rb
        if self.body_frame == "virtual_chassis":
            # Scatter matrix rates in body axes: A = R_bᵀ Ċ R_b, D = R_bᵀ C̈ R_b.
            A = np.swapaxes(pbd_raw, 1, 2) @ pb
            A = A + np.swapaxes(A, 1, 2)
            D = np.swapaxes(pbdd_raw, 1, 2) @ pb
            D = D + np.swapaxes(D, 1, 2) + 2 * (np.swapaxes(pbd_raw, 1, 2) @ pbd_raw)
            lam = (pb * pb).sum(axis=1)  # eigenvalues (the scatter is diagonal in body axes)
            gap = lam[:, None, :] - lam[:, :, None]  # λ_k − λ_l at [l, k]
            ok = np.abs(gap) > 1e-8 * np.maximum(lam[:, :1, None], 1e-12)
            safe = np.where(ok, gap, 1.0)
            Om = np.where(ok, A / safe, 0.0)  # Ω̂_lk: R_b' = R_b Ω̂
            lam_d = np.diagonal(A, axis1=1, axis2=2)
            gap_d = lam_d[:, None, :] - lam_d[:, :, None]
            # d/dt of A in the moving axes: Ȧ_body = D + Ω̂ᵀA + AΩ̂ (R_b turning).
            Ad = D + np.swapaxes(Om, 1, 2) @ A + A @ Om
            Omd = np.where(ok, (Ad - Om * gap_d) / safe, 0.0)
        else:
            Om = np.zeros((B, 3, 3))
            Omd = Om
        # p_b = R_bᵀ(p − c): ṗ_b = −Ω̂ p_b + R_bᵀ(ṗ − ċ), and its derivative.
        pbd = pbd_raw - pb @ np.swapaxes(Om, 1, 2)
        pbdd = (
            pbdd_raw
            - pbd_raw @ np.swapaxes(Om, 1, 2)
            - pb @ np.swapaxes(Omd, 1, 2)
            - pbd @ np.swapaxes(Om, 1, 2)
        )
        W = np.swapaxes(Rb, -1, -2)[:, None] @ R
        w_body = np.stack([Om[:, 2, 1], Om[:, 0, 2], Om[:, 1, 0]], axis=-1)
        # Rᵀw as the row vector wᵀR (small batched matmuls beat einsum here).
        w_rel = (w[..., None, :] @ R)[..., 0, :] - (w_body[:, None, None, :] @ W)[..., 0, :]
        return {"W": W, "p": pb, "p_dot": pbd, "p_ddot": pbdd, "w_rel": w_rel, "body": Rb}

    def hx(self, X):
        """Predicted measurements for a batch ``X`` (B, n) -> (B, 7N) (or (n,) -> (7N,)).

        With ``compiled`` (and exact derivatives) the batch goes through
        :func:`~seasnake_edu.estimation.kernel.measurement_batch`, the same formulas
        in one compiled loop; rows it cannot do send the batch to the numpy code below.
        """
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        X = np.atleast_2d(X)
        if (
            self.compiled
            and self.derivatives == "analytic"
            and X.shape[1] == self.dim_x
            and np.shape(self.previous_body) == (3, 3)
        ):
            Z = self._hx_compiled(X)
            if Z is not None:
                return Z[0] if single else Z
        s = self.slices
        kin = self.kinematics_analytic if self.derivatives == "analytic" else self.kinematics
        # The kinematics depend on the joint states only: rows that share the first
        # row's (the rigid-body columns of a numerical Jacobian) reuse its result.
        joints = X[:, s["th"].start :]
        distinct = _rows_differing_from_first(joints)
        N = self.n_modules
        J = joints[distinct]
        k = kin(J[:, :N], J[:, N : 2 * N], J[:, 2 * N :])
        k = {key: _expand(val, distinct, X.shape[0]) for key, val in k.items()}
        V = quat.rotation_matrix(X[:, s["q"]])
        w, wd = X[:, s["w"]], X[:, s["wd"]]
        # Specific force of each module in body axes (eqs. 4.15-4.17, with the
        # rotating-frame terms of the body's own rotation added).
        f_body = (X[:, s["a"]] - GRAVITY)[:, None, None, :] @ V[:, None]  # Vᵀ(a − g), as rows
        f_body = f_body[:, :, 0, :]
        pb, vb = k["p"], k["p_dot"]
        wb, wdb = w[:, None, :], wd[:, None, :]
        f = f_body + k["p_ddot"] + _cross(wdb, pb) + _cross(wb, _cross(wb, pb)) + 2 * _cross(wb, vb)
        W = k["W"]
        acc = (f[..., None, :] @ W)[..., 0, :]  # Wᵀ f, as rows
        gyro = (w[:, None, None, :] @ W)[..., 0, :] + k["w_rel"]  # eq. 4.19
        B = X.shape[0]
        Z = np.concatenate([X[:, s["th"]], acc.reshape(B, -1), gyro.reshape(B, -1)], axis=1)
        return Z[0] if single else Z

    def _hx_compiled(self, X):
        """:meth:`hx` through the compiled kernel; None where the numpy code must do it."""
        from . import kernel  # numba (about a second to import): only when first needed

        Z = np.empty((X.shape[0], self.dim_z))
        status = kernel.measurement_batch(
            np.ascontiguousarray(X),
            np.ascontiguousarray(self.previous_body, dtype=float),
            kernel.FRAME_CODES[self.body_frame],
            self.n_modules,
            float(SEA_SNAKE_MODULE.input_to_joint),
            float(SEA_SNAKE_MODULE.joint_to_output),
            Z,
        )
        return Z if status == kernel.OK else None

    def body_rotation(self, theta, previous=None):
        """The body frame's rotation (3, 3) in the head frame for one joint vector.

        Signs (and axes within equal spreads) are kept continuous with
        ``previous`` (default: the model's ``previous_body``), as in :meth:`hx`.

        Examples
        --------
        >>> import numpy as np
        >>> model = SnakeModel(16)
        >>> Rb = model.body_rotation(np.zeros(16))  # straight: the head's axes
        >>> bool(np.allclose(Rb, np.eye(3)))
        True
        """
        theta = np.asarray(theta, dtype=float)
        prev = np.asarray(self.previous_body if previous is None else previous, dtype=float)
        if self.compiled and theta.shape == (self.n_modules,):
            from . import kernel  # numba (about a second to import): only when first needed

            Rb, c = np.empty((3, 3)), np.empty(3)
            if kernel.body_frame_of(
                theta,
                kernel.FRAME_CODES[self.body_frame],
                np.ascontiguousarray(prev),
                float(SEA_SNAKE_MODULE.input_to_joint),
                float(SEA_SNAKE_MODULE.joint_to_output),
                Rb,
                c,
            ):
                return Rb
        R, p = chain_frames(theta[None])
        return body_frame(R, p, self.body_frame, prev)[0][0]

    def R(self, x, z):
        """Measurement noise (diagonal); accelerometers inflated by their gyro's reading."""
        return np.diag(self.R_diagonal(x, z))

    def R_diagonal(self, x, z):
        """The diagonal of :meth:`R` (m,), which the filters take as it is (R is diagonal).

        With the state-based adjustment (§4.2.6) each accelerometer's variance grows with
        the magnitude of its module's gyro reading; where that reading is missing and the
        accelerometer's is not, the gyro the state ``x`` predicts (:meth:`hx`) stands in for
        it. (Taking a missing gyro as reading 0 would leave only ``accelerometer_std``, which
        is 0 for :data:`SIMULATOR_NOISE`: the filter then took such accelerometers as exact
        and lost the head with half of the readings missing.)

        An encoder row of :attr:`commanded_rows` holds a silent joint's commanded angle
        (:class:`~seasnake_edu.estimation.SnakeEstimator` puts it there when
        ``noise.silent_joint_command_std`` is set) and takes that deviation's variance.

        With ``compiled``, a sample without such a stand-in goes through
        :func:`~seasnake_edu.estimation.kernel.r_diagonal` (``_R_diagonal_readings`` is its
        reference).
        """
        d = self._R_diagonal_readings(x, z)
        if self.commanded_rows.any():
            d[: self.n_modules][self.commanded_rows] = self.noise.silent_joint_command_std**2
        return d

    def _R_diagonal_readings(self, x, z):
        """:meth:`R_diagonal` of the sensors' own readings (every encoder row an encoder's)."""
        if self.compiled:
            d = self._R_diagonal_compiled(z)
            if d is not None:
                return d
        n, N = self.noise, self.n_modules
        d = np.empty(self.dim_z)
        d[:N] = n.encoder_std**2
        acc_std = n.accelerometer_std
        if not self.noise_adjustment and n.accelerometer_std_unadjusted is not None:
            acc_std = n.accelerometer_std_unadjusted  # the constant fitted on its own
        acc_var = np.full(N, acc_std**2)
        if self.noise_adjustment:
            z = np.asarray(z, dtype=float)
            g = z[self.z_slices["gyro"]].reshape(N, 3)
            g_ok = np.isfinite(g)
            mag = np.linalg.norm(np.where(g_ok, g, 0.0), axis=1)
            stand_in = ~g_ok.all(axis=1) & np.isfinite(z[self.z_slices["acc"]].reshape(N, 3)).any(
                axis=1
            )
            if stand_in.any() and np.all(np.isfinite(x)):
                predicted = self.hx(np.asarray(x, dtype=float)[None])[0, self.z_slices["gyro"]]
                mag[stand_in] = np.linalg.norm(predicted.reshape(N, 3)[stand_in], axis=1)
            acc_var = acc_var + n.accelerometer_gyro_gain * np.minimum(
                np.nan_to_num(mag, nan=0.0, posinf=1e3), 1e3
            )
        d[N : 4 * N] = np.repeat(acc_var, 3)
        d[4 * N :] = n.gyro_std**2
        return d

    def _R_diagonal_compiled(self, z):
        """:meth:`R_diagonal` in one compiled call; None where the numpy code must do it (a
        module whose gyro stands in from the state, or z of another shape)."""
        from . import kernel  # numba (about a second to import): only when first needed

        z = np.asarray(z, dtype=float)
        if z.shape != (self.dim_z,):
            return None
        n = self.noise
        acc_std = n.accelerometer_std  # as R_diagonal chooses it
        if not self.noise_adjustment and n.accelerometer_std_unadjusted is not None:
            acc_std = n.accelerometer_std_unadjusted
        d = np.empty(self.dim_z)
        stand_in = kernel.r_diagonal(
            np.ascontiguousarray(z),
            self.n_modules,
            float(n.encoder_std**2),
            float(acc_std**2),
            float(n.accelerometer_gyro_gain),
            float(n.gyro_std**2),
            self.noise_adjustment,
            d,
        )
        return None if stand_in else d

    def imu_blocks(self):
        """Rows of each accelerometer, then each gyro: the sensors outlier detection tests."""
        N = self.n_modules
        acc = [N + 3 * i + np.arange(3) for i in range(N)]
        gyro = [4 * N + 3 * i + np.arange(3) for i in range(N)]
        return acc + gyro

    # ---------------------------------------------------------- quaternion
    def constrain(self, x, P, radial_var=1e-8):
        """Normalise the quaternion and its covariance.

        The covariance is mapped through the normalisation's Jacobian
        ``(I − q̂q̂ᵀ)/|q|`` and given a tiny radial variance back, so it stays
        positive definite while the quaternion stays on the unit sphere.
        """
        s = self.slices["q"]
        if self.compiled and x.shape == (self.dim_x,) and P.shape == (self.dim_x, self.dim_x):
            from . import kernel  # numba (about a second to import): only when first needed

            x = np.array(x, dtype=float)
            P = np.array(P, dtype=float, order="C")
            kernel.constrain_quaternion(x, P, s.start, float(radial_var))
            return x, P
        q = x[s]
        nq = np.linalg.norm(q)
        if not np.isfinite(nq) or nq < 1e-12:
            q_hat, J = np.array([1.0, 0, 0, 0]), np.eye(4)
        else:
            q_hat = q / nq
            J = (np.eye(4) - np.outer(q_hat, q_hat)) / nq
        x = x.copy()
        x[s] = q_hat
        P = P.copy()
        P[s, :] = J @ P[s, :]
        P[:, s] = P[:, s] @ J.T
        P[s, s] += radial_var * np.outer(q_hat, q_hat)
        return x, P

    def mean(self, sigmas, Wm):
        """Weighted mean of state sigma points with the quaternion averaged on the sphere."""
        s = self.slices["q"]
        q = sigmas[:, s]
        flip = q @ q[0] < 0  # same hemisphere as the first point
        q = np.where(flip[:, None], -q, q)
        x = Wm @ sigmas
        qm = Wm @ q
        norm = float(np.sqrt(qm @ qm))  # quat.normalize for one quaternion, without its overhead
        x[s] = qm / norm if norm > 1e-300 else (1.0, 0.0, 0.0, 0.0)
        return x


SIMULATOR_NOISE = NoiseSettings(
    encoder_std=0.0004,
    accelerometer_std=0.0,
    accelerometer_gyro_gain=3.15,
    accelerometer_std_unadjusted=3.05,
    gyro_std=0.53,
    joint_angle=2.6e-3,
    silent_joint_angle=0.03,
    joint_accel=3000.0,
    joint_velocity=1.0,
)
"""Noise settings for trials from the MuJoCo simulator (50 Hz feedback).

Set 2026-12-17 (after the IMUs' low-pass filter and the rubber's damping came in) by
``benchmarks/tune_simulator_noise.py`` on tuning trials that are not among the held-out ones
(the tables use ``mixed`` seeds 0-4, the tests ``mixed_fast`` seed 12):

1. Residual fit (:func:`~seasnake_edu.estimation.tuning.fit_noise`, ``mixed`` seed 10 and
   ``mixed_fast`` seed 11, 20 s): the readings minus the measurement model at the true
   states as the 50 Hz samples resolve them (rates by central differences of the true joint
   angles and body orientations). Accelerometers 3.1 m/s² rms, growing with the module's
   rate: variance ``3.15·|gyro|`` (the constant term fits to 0); gyros 0.53 rad/s rms;
   encoders 0.4 mrad rms; joint-angle process density 2.6·10⁻³ rad²/s (the true angles'
   departure from the third-order prediction, which lets a silent module's angle follow its
   neighbours' IMUs). Without the state-based adjustment (``noise_adjustment=False``, the
   report's Table 4.2) the accelerometers take one constant variance, fitted on its own to the
   same residuals: 3.05 m/s² rms (``accelerometer_std_unadjusted``; the adjusted fit's
   constant term is 0, which would take them for exact).
2. Accuracy, tried and not adopted
   (:func:`~seasnake_edu.estimation.tuning.tune_noise_by_accuracy`, ``mixed`` seeds 10-12,
   20 s, SSUKF): the residual at the true state need not be the noise the filter meets (what
   the chip's filter leaves of the vibration, the chain's spring modes at 11-36 Hz, and its
   lag are correlated from sample to sample and across modules). Of the fitted accelerometer
   variance × 1, 2, 4 and gyro deviation × 0.5, 1, 2, the rule (smallest clean roll + pitch
   + yaw that keeps sign-flipped IMUs rejected) chose accelerometer × 4: 4.9 / 1.6 / 5.8°
   against 4.1 / 1.4 / 17.4° for the fit (means over the three trials). On the five
   held-out trials of the tables (``mixed`` seeds 0-4, 20 s, with the error floor) it was
   worse: clean 5.3 / 2.3 / 12.7° against the fit's 4.5 / 2.2 / 11.3°, four silent modules
   7.5 / 4.5 / 15.9° against 5.8 / 3.5 / 14.6°, flipped IMUs with detection 6.1 / 2.8 /
   22.4° against 5.5 / 2.3 / 27.1°. Three 20 s trials do not resolve yaw (its spread between
   trials is ±4-8°), so the fit is kept (``benchmarks/RESULTS.md``, 2026-12-17).

The other fitted process densities are aliased vibration too (joint accelerations
3·10⁴ (rad/s²)²/s) and a filter given them all forgets too fast to reject corrupted sensors,
so the joint rates keep hand-set densities (3000 (rad/s²)²/s on θ̈, 1 (rad/s)²/s on θ̇) and
the body states those of :class:`NoiseSettings`.

3. Joints without an encoder reading (2026-12-17, ``benchmarks/tune_simulator_noise.py
   silent``, the tuning trials of step 1 with modules 3, 6, 7, 12 silent): their joint-angle
   noise as turns that keep the head in place (:meth:`SnakeModel.Q_silent_joints`) with the
   density the rule of :func:`~seasnake_edu.estimation.tuning.calibrate_joint_angle_noise`
   picks, 0.03 rad²/s: 80 % coverage against 69 % for the diagonal 2.6·10⁻³ (3·10⁻³, 10⁻²,
   10⁻¹: 69, 76, 81 %, the last with the silent joints' error 7.4° against 6.1°), its 3σ
   band 10.0° against 7.1°. 99 % is not reached (``benchmarks/RESULTS.md``). A joint counts
   as silent once its encoder has been missing for
   :data:`~seasnake_edu.estimation.snake_estimator.SILENT_JOINT_AFTER`.
4. Silent joints reading their commanded angle (``silent_joint_command_std``) cover 95 %
   (``benchmarks/tune_simulator_noise.py commands``), but only while the silent modules are
   still driven: with rebooting (limp) modules the commands mislead the filter. Not in this
   preset: see :data:`SIMULATOR_NOISE_DRIVEN_SILENT`.

For ``process_noise="report"`` use :data:`SIMULATOR_NOISE_REPORT_FORM`."""

SIMULATOR_NOISE_REPORT_FORM = replace(
    SIMULATOR_NOISE,
    accelerometer_gyro_gain=12.6,
    joint_accel=3000.0,
    body_accel=2000.0,
    silent_joint_angle=None,
    silent_joint_command_std=None,
)
"""Noise settings for simulator trials with ``process_noise="report"`` (§4.2.1).

The report's form puts process noise on the highest derivatives only (a, ω̇, θ̈), before the
propagation, so the densities of the other form do not carry over (with
:data:`SIMULATOR_NOISE`'s, yaw was lost: 54° on two 20 s trials). Tuned 2026-12-17
(``benchmarks/tune_simulator_noise.py report``, the same tuning trials as
:data:`SIMULATOR_NOISE`'s step 2, ``mixed`` seeds 10-12, SSUKF,
:func:`~seasnake_edu.estimation.tuning.tune_noise_by_accuracy`) on the measurement noise that
step 2 chose (accelerometer variance ``12.6·|gyro|``, four times the
fit; the preset keeps it, being tuned with it, though :data:`SIMULATOR_NOISE` kept the fit): θ̈
density 3·10³, 3·10⁴, 3·10⁵ (rad/s²)²/s times ω̇ density 20, 200, 2000 (rad/s²)²/s. More θ̈
noise was worse everywhere (clean roll 5.4-7.7° at 3·10³, 6.8-7.4° at 3·10⁴, 12.9-15.6° at
3·10⁵); of the six settings with θ̈ 3·10³ or 3·10⁴ only θ̈ 3·10³ with ω̇ 2000 kept sign-flipped
IMUs rejected (roll + pitch within 3° of clean): clean 7.7 / 2.7 / 14.4° (ω̇ 200: 5.4 / 2.2 /
8.0°, but 13.6 / 4.6° with the flipped IMUs). θ̈ below 3·10³ was not tried. The other densities
(a: 4 (m/s²)²/s) are those of :data:`SIMULATOR_NOISE`, unused lower blocks included
(the form ignores them); joints without an encoder reading get no noise of their own
(``silent_joint_angle=None``: the form keeps noise on the highest derivatives alone), and
their commanded angles are not read for them (``silent_joint_command_std=None``: not tuned
for this form)."""

SIMULATOR_NOISE_DRIVEN_SILENT = replace(
    SIMULATOR_NOISE, silent_joint_angle=0.1, silent_joint_command_std=0.06
)
"""Noise settings for simulator trials whose silent modules are still driven (their feedback
lost, not their power, as in the report's Table 4.4 trials): a joint silent for
:data:`~seasnake_edu.estimation.snake_estimator.SILENT_JOINT_AFTER` reads its commanded angle
with a deviation of 0.06 rad, its own process density 0.1 rad²/s.

Calibrated on the tuning trials (``benchmarks/tune_simulator_noise.py commands``: ``mixed``
seed 10, ``mixed_fast`` seed 11, 20 s, modules 3, 6, 7, 12 silent; the narrowest band that
covers 95 % with the head's errors kept within 1.1× of those without commands): the silent
joints' 3σ band covers 78 → 95 % (error 6.4 → 2.5°), held out (``mixed`` seeds 0-4) 80 → 95 %
(6.7 → 2.4°), because the simulated joints follow their commands to 2-4° rms while the
filter's error through the IMUs is a slow, gait-shaped 6-7°. A rebooting module goes limp
and the commands then mislead: on the tuning trials with four modules rebooting three times
for 3 s, head errors 3.5 / 2.1 / 7.3° (:data:`SIMULATOR_NOISE`) became 11.5 / 7.9 / 36°
(``benchmarks/RESULTS.md``). Use it only where the silent modules are known to be driven."""

NOISE_BY_SOURCE = {"synthetic": NoiseSettings(), "simulator": SIMULATOR_NOISE}
"""The noise settings fitted for each source of trials (``Trial.source``): the defaults of
:class:`NoiseSettings` were tuned on the package's synthetic trials, :data:`SIMULATOR_NOISE`
was fitted to the MuJoCo simulator's 50 Hz feedback. A filter given the other source's
settings is markedly worse: on the simulator's 60 s sidewinding trial (``mocap_trial
("sidewinding", seed=11)``, commands blended in) the SSUKF's mean head roll, pitch and yaw
errors were 5.4°, 3.1°, 10.7° with the synthetic defaults against 3.4°, 1.8°, 12.7° with
:data:`SIMULATOR_NOISE` (measured 2026-12-17, after the IMUs' low-pass filter and the
rubber's damping came in, with the residual fit alone, before the accuracy step of
:data:`SIMULATOR_NOISE`; before the filter, 3.2°, 2.8°, 9.0° against 2.7°, 1.2°, 4.1°)."""


REPORT_FORM_NOISE_BY_SOURCE = {
    "synthetic": NoiseSettings(),
    "simulator": SIMULATOR_NOISE_REPORT_FORM,
}
"""As :data:`NOISE_BY_SOURCE` for the report's process-noise form (``process_noise="report"``):
:data:`SIMULATOR_NOISE_REPORT_FORM` for the simulator; the synthetic defaults serve both forms
(on the synthetic trials the report form is about as accurate with them, see
``benchmarks/RESULTS.md``)."""


def noise_for_source(source, process_noise="all_states"):
    """The noise settings fitted for trials from ``source`` (see :data:`NOISE_BY_SOURCE`).

    Parameters
    ----------
    source : str
        ``"synthetic"`` or ``"simulator"`` (a trial's ``source``).
    process_noise : {"all_states", "report"}
        The estimator's process-noise form (:data:`PROCESS_NOISE_FORMS`): the densities were
        tuned for one form, so each form has its own settings
        (:data:`REPORT_FORM_NOISE_BY_SOURCE` for ``"report"``).

    Returns
    -------
    NoiseSettings

    Raises
    ------
    ValueError
        For a source no settings were fitted for (real modules, say): pass a
        :class:`NoiseSettings` of your own, e.g. fitted with
        :func:`~seasnake_edu.estimation.tuning.fit_noise`.

    Examples
    --------
    >>> noise_for_source("simulator") == SIMULATOR_NOISE
    True
    >>> noise_for_source("synthetic") == NoiseSettings()
    True
    >>> noise_for_source("simulator", "report") == SIMULATOR_NOISE_REPORT_FORM
    True
    """
    if process_noise not in PROCESS_NOISE_FORMS:
        raise ValueError(
            f"process_noise must be one of {PROCESS_NOISE_FORMS}, got {process_noise!r}"
        )
    table = REPORT_FORM_NOISE_BY_SOURCE if process_noise == "report" else NOISE_BY_SOURCE
    try:
        return table[source]
    except (KeyError, TypeError):
        raise ValueError(
            f"no noise settings are fitted for trials from {source!r} (known: "
            f"{sorted(NOISE_BY_SOURCE)}); pass a NoiseSettings of your own, e.g. fitted "
            "with seasnake_edu.estimation.tuning.fit_noise"
        ) from None
