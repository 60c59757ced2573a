# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lab 2 — The virtual chassis
#
# A snake robot has no chassis: every module moves, and the head swings with
# the gait. To say where "the robot" is and which way it faces, we need a body
# frame that follows the shape as a whole. The *virtual chassis* (Rollinson,
# Buchan & Choset, Advanced Robotics 2012) is that frame: its origin is the
# centre of the modules, and its axes are the principal axes of their
# positions, found with the singular value decomposition (SVD).
#
# **Learning goals**
#
# 1. Write a sidewinding gait from the gait equation and compute the snake's
#    shape over a gait cycle with forward kinematics.
# 2. Find the principal axes of a set of points with the SVD.
# 3. Fix the signs the SVD leaves open, so that the frame is well defined.
# 4. Keep the frame continuous over time.
# 5. Measure how the virtual chassis separates the robot's shape from its motion.
#
# As in Lab 1: write your code where it says `YOUR CODE`, run `check("qN")`
# after each question, keep names and signatures, return numpy arrays or numbers.
# A test cell's `teaches(...)` line names the library functions its question
# asks you to write: while that question is graded they are unavailable to your
# code (calling them raises `ShortcutError`). Elsewhere you may use them freely.

# %%
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import display

from seasnake_edu.description import snake
from seasnake_edu.grading import assert_close, check, hidden_rng, points, teaches
from seasnake_edu.kinematics import SnakeKinematics, in_virtual_chassis
from seasnake_edu.viz import show_snake

np.set_printoptions(precision=4, suppress=True)

N_MODULES = 16
kin = SnakeKinematics(snake(N_MODULES))

# %% [markdown]
# ## 1. A sidewinding gait
#
# Snake gaits are often written as a travelling sine wave of joint angles. On
# the SEA Snake, odd modules bend dorsally (up/down) and even modules
# laterally (left/right). Sidewinding runs both waves at once, with a phase
# offset $\delta$ between them. For module $i = 1 \dots N$ at time $t$:
#
# $$\theta_i(t) = A \sin(\omega t + \nu i + \delta\,[i \text{ odd}]),$$
#
# where $[i \text{ odd}]$ is 1 for odd $i$ and 0 for even $i$. We use the
# SEA Snake's conical-sidewinding values from the public snakelib package
# (`snake_params.yaml`), without the cone's taper: $A = 0.65$ rad,
# $\nu = 0.6$ rad per module, $\omega = 4$ rad/s, $\delta = \pi/4$.

# %%
AMPLITUDE = 0.65  # A, rad
SPATIAL_FREQUENCY = 0.6  # nu, rad per module
TEMPORAL_FREQUENCY = 4.0  # omega, rad/s
OFFSET = np.pi / 4  # delta, rad, added on odd modules
PERIOD = 2 * np.pi / TEMPORAL_FREQUENCY
times = np.linspace(0, PERIOD, 60, endpoint=False)  # one gait cycle, 60 samples

# %% [markdown]
# **Q1 (2 points).** Write `sidewinding(t, n_modules)` returning the `n_modules`
# joint angles at time `t` (shape `(n_modules,)`), using the constants above.


# %% tags=["solution"]
def sidewinding(t, n_modules):
    i = np.arange(1, int(n_modules) + 1)
    phase = TEMPORAL_FREQUENCY * t + SPATIAL_FREQUENCY * i + OFFSET * (i % 2 == 1)
    return AMPLITUDE * np.sin(phase)


# %% tags=["starter"]
def sidewinding(t, n_modules):
    # YOUR CODE
    raise NotImplementedError("sidewinding")


# %% tags=["public_test"]
@points(1)
def test_q1_gait_at_zero(student):
    import numpy as np

    i = np.arange(1, 17)
    want = 0.65 * np.sin(0.6 * i + np.pi / 4 * (i % 2))
    assert_close(student.call("sidewinding", 0.0, 16), want, atol=1e-9, what="sidewinding(0, 16)")


check("q1")


# %% tags=["hidden_test"]
@points(1)
def test_q1_gait_over_time(student):
    import numpy as np

    rng = hidden_rng("q1")
    for t, n in zip(rng.uniform(0.1, 3.0, 3), rng.integers(5, 21, 3), strict=True):
        n = int(n)
        i = np.arange(1, n + 1)
        want = 0.65 * np.sin(4.0 * t + 0.6 * i + np.pi / 4 * (i % 2))
        assert_close(
            student.call("sidewinding", t, n), want, atol=1e-9, what=f"sidewinding({t:.3f}, {n})"
        )


# %% [markdown]
# Here is the gait over one cycle, with the library's forward kinematics. The
# 3-D view plays it in the head frame (drag to orbit).

# %%
try:
    q_cycle = np.array([sidewinding(t, N_MODULES) for t in times])
except NotImplementedError:
    print("Write sidewinding (Q1) to see your gait; showing the straight snake meanwhile.")
    q_cycle = np.zeros((len(times), N_MODULES))
frames_cycle = kin.body_frames(q_cycle)  # (60, 16, 4, 4), in the head frame
points_cycle = frames_cycle[:, :, :3, 3]  # (60, 16, 3) module positions
show_snake(frames_cycle, fps=len(times) / PERIOD)

# %% [markdown]
# ## 2. Principal axes
#
# Stack the $N$ module positions $p_m$ as rows of a matrix, subtract their mean
# $c$ to get $X$ ($N \times 3$), and take its SVD, $X = U \Sigma V^T$. The
# columns of $V$ are the principal axes: the first is the direction of largest
# spread of the points, the last of the smallest. The singular values
# $\sigma_1 \ge \sigma_2 \ge \sigma_3$ measure the spread along each axis.
#
# **Q2 (2 points).** Write `principal_axes(points)` for an `(M, 3)` array,
# returning a dict with `"center"` (shape `(3,)`), `"spreads"` (the singular
# values, largest first, shape `(3,)`) and `"axes"` (a `(3, 3)` array whose
# *columns* are the principal axes in the same order).


# %% tags=["solution"]
def principal_axes(points):
    P = np.asarray(points, dtype=float)
    center = P.mean(axis=0)
    _, spreads, Vt = np.linalg.svd(P - center, full_matrices=False)
    return {"center": center, "spreads": spreads, "axes": Vt.T}


# %% tags=["starter"]
def principal_axes(points):
    # YOUR CODE: centre the points, then np.linalg.svd
    raise NotImplementedError("principal_axes")


# %% tags=["public_test"]
def _wavy_curve(m, phase=0.0, seed=0):
    """m points, the first at the head, on a noisy 3-D sine curve trailing behind it (-x)."""
    import numpy as np

    s = np.linspace(0.0, 1.2, m)  # metres along the body
    wave = 2 * np.pi * s / 0.8 + phase
    P = np.column_stack([-s, 0.15 * np.sin(wave), 0.05 * np.sin(wave + 1.0)])
    return P + 0.003 * np.random.default_rng(seed).normal(size=P.shape)


def _rotation(seed):
    """A random proper rotation (det R = +1)."""
    import numpy as np

    Q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return Q * np.sign(np.linalg.det(Q))


def _covariance_along(P, axes):
    """Covariance of the points P along the columns of axes (about the points' mean)."""
    X = (P - P.mean(axis=0)) @ axes
    return X.T @ X / len(P)


@points(1)
def test_q2_clouds(student):
    import numpy as np

    def answer(P, what):
        got = student.call("principal_axes", P.tolist())
        assert isinstance(got, dict) and {"center", "spreads", "axes"} <= set(got), (
            f"principal_axes should return a dict with keys center, spreads, axes; got {got!r:.120}"
        )
        axes = np.asarray(got["axes"], dtype=float)
        assert axes.shape == (3, 3), f"axes of {what} should have shape (3, 3), got {axes.shape}"
        assert_close(axes.T @ axes, np.eye(3), atol=1e-9, what=f"axes^T axes of {what}")
        return got, axes

    # A cloud made from its answer: P = Z diag(s) Q^T + c, Z centred with orthonormal columns.
    A = np.random.default_rng(2).normal(size=(20, 3))
    Z, _ = np.linalg.qr(A - A.mean(axis=0))
    s, Q, c = np.array([2.0, 0.7, 0.25]), _rotation(22), np.array([0.3, -1.2, 0.5])
    got, axes = answer(Z @ np.diag(s) @ Q.T + c, "a cloud with known axes")
    assert_close(got["center"], c, atol=1e-9, what="center of the cloud with known axes")
    assert_close(got["spreads"], s, atol=1e-9, what="spreads of the cloud with known axes")
    assert_close(
        np.abs(np.sum(axes * Q, axis=0)),  # the sign of each axis is still free
        np.ones(3),
        atol=1e-6,
        what="|cos| between your axes (columns) and the known axes",
    )
    # A noisy sine curve: along principal axes the points are uncorrelated (their covariance
    # is diagonal), and each spread is the norm of the centred points along its axis.
    P = _wavy_curve(16)
    got, axes = answer(P, "a wavy curve")
    assert_close(got["center"], P.mean(axis=0), atol=1e-9, what="center of a wavy curve")
    C = _covariance_along(P, axes)
    assert_close(
        (C - np.diag(np.diag(C))) / C.max(),
        np.zeros((3, 3)),
        atol=1e-9,
        what="covariance of a wavy curve along your axes, off its diagonal (relative)",
    )
    assert_close(
        got["spreads"],
        np.linalg.norm((P - P.mean(axis=0)) @ axes, axis=0),
        atol=1e-9,
        what="spreads of a wavy curve, against the norms of its centred points along your axes",
    )
    assert np.all(np.diff(got["spreads"]) < 0), (
        f"spreads should be largest first; for a wavy curve got {np.round(got['spreads'], 6)}"
    )


teaches(
    "q2",
    "seasnake_edu.kinematics.virtual_chassis",
    "seasnake_edu.kinematics.virtual_chassis_sequence",
    "seasnake_edu.kinematics.in_virtual_chassis",
    "seasnake_edu.estimation.chain.virtual_chassis_fast",
)
check("q2")


# %% tags=["hidden_test"]
def _check_principal_axes(student, P, what):
    import numpy as np

    got = student.call("principal_axes", P.tolist())
    assert isinstance(got, dict) and {"center", "spreads", "axes"} <= set(got), (
        f"principal_axes should return a dict with keys center, spreads, axes; got {got!r:.120}"
    )
    c = P.mean(axis=0)
    _, s, Vt = np.linalg.svd(P - c)
    assert_close(got["center"], c, atol=1e-9, what=f"center of {what}")
    assert_close(got["spreads"], s, atol=1e-9, what=f"spreads of {what}")
    axes = np.asarray(got["axes"], dtype=float)
    assert axes.shape == (3, 3), f"axes of {what} should have shape (3, 3), got {axes.shape}"
    cosines = np.abs(np.sum(axes * Vt.T, axis=0))  # the sign of each axis is still free
    assert_close(
        cosines,
        np.ones(3),
        atol=1e-6,
        what=f"|cos| between your axes (columns) and the principal axes of {what}",
    )


@points(1)
def test_q2_random_clouds(student):
    import numpy as np

    rng = hidden_rng("q2")
    for m in (5, 30):
        P = rng.normal(size=(m, 3)) * [1.0, 0.5, 0.2] + rng.normal(size=3)
        _check_principal_axes(student, P, f"{m} random points")


# %% [markdown]
# ## 3. Fixing the signs
#
# The SVD fixes each axis only up to its sign: $v$ and $-v$ are equally
# principal. A body frame needs definite axes, so we choose:
#
# * **x** points toward the head: $x \cdot (p_1 - c) > 0$, where $p_1$ is the
#   first module (the one next to the head);
# * **y** points to the side where the points lie farther out: with
#   $s_m = y \cdot (p_m - c)$, flip $y$ if $\sum_m \operatorname{sign}(s_m)\, s_m^2 < 0$
#   (Bro, Acar & Kolda, J. Chemometrics 2008);
# * **z** $= x \times y$, so that the frame is right-handed.
#
# **Q3 (3 points).** Write `my_virtual_chassis(points)` returning the 4×4
# transform of the virtual chassis in the frame of the points: rotation columns
# $x, y, z$ as above, origin $c$.


# %% tags=["solution"]
def my_virtual_chassis(points):
    pa = principal_axes(points)
    X = np.asarray(points, dtype=float) - pa["center"]
    x, y = pa["axes"][:, 0].copy(), pa["axes"][:, 1].copy()
    if x @ X[0] < 0:
        x = -x
    s = X @ y
    if np.sum(np.sign(s) * s**2) < 0:
        y = -y
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, np.cross(x, y)
    T[:3, 3] = pa["center"]
    return T


# %% tags=["starter"]
def my_virtual_chassis(points):
    # YOUR CODE: use principal_axes, then the three sign rules
    raise NotImplementedError("my_virtual_chassis")


# %% tags=["public_test"]
def _check_chassis(T, P, what, signs=True):
    """Check that T is the virtual chassis of the points P: a rigid transform, origin at their
    mean, axes along their principal axes (largest spread first) and, if signs, the sign
    rules of section 3."""
    import numpy as np

    T = np.asarray(T, dtype=float)
    assert T.shape == (4, 4), f"{what} should have shape (4, 4), got {T.shape}"
    R, c = T[:3, :3], P.mean(axis=0)
    assert_close(T[3], [0, 0, 0, 1], atol=1e-12, what=f"last row of {what}")
    assert_close(R.T @ R, np.eye(3), atol=1e-8, what=f"R^T R of {what}")
    assert_close(np.linalg.det(R), 1.0, atol=1e-8, what=f"det R of {what} (right-handed)")
    assert_close(T[:3, 3], c, atol=1e-9, what=f"origin of {what}, against the points' mean")
    C = _covariance_along(P, R)
    assert_close(
        (C - np.diag(np.diag(C))) / C.max(),
        np.zeros((3, 3)),
        atol=1e-8,
        what=f"covariance of the points along the axes of {what}, off its diagonal (relative)",
    )
    assert C[0, 0] > C[1, 1] > C[2, 2], (
        f"the spread along x, y, z of {what} should decrease; variances {np.diag(C)} m^2"
    )
    if signs:
        head = R[:, 0] @ (P[0] - c)
        assert head > 0, f"x of {what} points away from the head: x . (p_1 - c) = {head:.4g} m"
        y = (P - c) @ R[:, 1]
        side = np.sum(np.sign(y) * y**2)
        assert side > 0, f"y of {what} has the wrong sign: sum sign(s) s^2 = {side:.4g} m^2"


@points(1)
def test_q3_wavy_curves(student):
    import numpy as np

    for phase in (0.0, 2.0):
        P = _wavy_curve(16, phase, seed=3)
        T = np.asarray(student.call("my_virtual_chassis", P.tolist()), dtype=float)
        _check_chassis(T, P, f"my_virtual_chassis of a wavy curve (phase {phase})")
    # The frame moves with the points: after a rigid motion M, their chassis is M T.
    M = np.eye(4)
    M[:3, :3], M[:3, 3] = _rotation(33), [0.4, -0.2, 1.0]
    moved = np.asarray(
        student.call("my_virtual_chassis", (P @ M[:3, :3].T + M[:3, 3]).tolist()), dtype=float
    )
    assert_close(moved, M @ T, atol=1e-8, what="my_virtual_chassis of moved points, against M T")


teaches(
    "q3",
    "seasnake_edu.kinematics.virtual_chassis",
    "seasnake_edu.kinematics.virtual_chassis_sequence",
    "seasnake_edu.kinematics.in_virtual_chassis",
    "seasnake_edu.estimation.chain.virtual_chassis_fast",
)
check("q3")


# %% tags=["hidden_test"]
@points(2)
def test_q3_moved_and_random(student):
    import numpy as np

    from seasnake_edu.kinematics import virtual_chassis

    rng = hidden_rng("q3")
    for k in range(4):
        P = rng.normal(size=(12, 3)) * [1.0, 0.45, 0.15]
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        Q *= np.sign(np.linalg.det(Q))  # a proper rotation
        P = P @ Q.T + rng.normal(size=3)
        T = np.asarray(student.call("my_virtual_chassis", P.tolist()), dtype=float)
        assert_close(T, virtual_chassis(P), atol=1e-8, what=f"my_virtual_chassis of cloud {k}")
        R = T[:3, :3]
        assert_close(R.T @ R, np.eye(3), atol=1e-8, what="R^T R of your virtual chassis")
        assert np.linalg.det(R) > 0, "your virtual chassis is not right-handed (det R < 0)"


# %% [markdown]
# ## 4. Continuity over a gait
#
# Compute the chassis at every sample of the cycle on its own and look at its
# $y$ axis: the sign rule is decided by a sum that changes sign as the wave
# travels, so $y$ (and $z$) can flip from one sample to the next. A controller
# or a state estimator using this frame would see the robot spin by 180°.

# %%
try:
    independent = np.array([my_virtual_chassis(P) for P in points_cycle])
    dots = np.einsum("ti,ti->t", independent[1:, :3, 1], independent[:-1, :3, 1])
    print(f"y flips between consecutive samples, frames computed on their own: {np.sum(dots < 0)}")
except NotImplementedError:
    print("Write my_virtual_chassis (Q3) to count the flips.")

# %% [markdown]
# The fix: compute the first frame with the rules of section 3; for every
# later frame, flip $x$ and $y$ (each on its own) if it points against the same
# axis of the previous frame ($x_t \cdot x_{t-1} < 0$), then set $z = x \times y$.
#
# **Q4 (2 points).** Write `chassis_sequence(points_seq)`: for an array of
# shape `(T, M, 3)`, return the `(T, 4, 4)` frames, continuous in this sense.


# %% tags=["solution"]
def chassis_sequence(points_seq):
    frames = []
    for P in np.asarray(points_seq, dtype=float):
        T = my_virtual_chassis(P)
        if frames:
            for axis in (0, 1):
                if T[:3, axis] @ frames[-1][:3, axis] < 0:
                    T[:3, axis] = -T[:3, axis]
            T[:3, 2] = np.cross(T[:3, 0], T[:3, 1])
        frames.append(T)
    return np.array(frames)


# %% tags=["starter"]
def chassis_sequence(points_seq):
    # YOUR CODE
    raise NotImplementedError("chassis_sequence")


# %% tags=["public_test"]
@points(1)
def test_q4_travelling_wave(student):
    import numpy as np

    # A wave travelling along a body that turns and drifts; its frames, each computed on its
    # own, flip their y axis as the wave travels.
    n = 40
    P = np.empty((n, 16, 3))
    for k in range(n):
        a = 2.0 * k / n  # the body turns by 2 rad about z over the sequence
        turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        P[k] = _wavy_curve(16, 2 * np.pi * k / n, seed=k) @ turn.T + [0.01 * k, 0.005 * k, 0]
    got = np.asarray(student.call("chassis_sequence", P.tolist()), dtype=float)
    assert got.shape == (n, 4, 4), f"chassis_sequence should have shape ({n}, 4, 4): {got.shape}"
    for k in range(n):
        _check_chassis(got[k], P[k], f"frame {k} of chassis_sequence", signs=k == 0)
    for axis in range(3):
        dots = np.einsum("ti,ti->t", got[1:, :3, axis], got[:-1, :3, axis])
        k = int(np.argmin(dots))
        assert dots[k] > 0, (
            f"axis {'xyz'[axis]} flips between frames {k} and {k + 1}: "
            f"the dot product of the two is {dots[k]:.4g}, expected > 0"
        )


teaches(
    "q4",
    "seasnake_edu.kinematics.virtual_chassis",
    "seasnake_edu.kinematics.virtual_chassis_sequence",
    "seasnake_edu.kinematics.in_virtual_chassis",
    "seasnake_edu.estimation.chain.virtual_chassis_fast",
)
check("q4")


# %% tags=["hidden_test"]
def _gait_points(n, t_values):
    import numpy as np

    from seasnake_edu.description import snake
    from seasnake_edu.kinematics import SnakeKinematics

    i = np.arange(1, n + 1)
    q = np.array([0.65 * np.sin(4.0 * t + 0.6 * i + np.pi / 4 * (i % 2)) for t in t_values])
    return SnakeKinematics(snake(n)).body_positions(q)


@points(1)
def test_q4_other_snake_is_continuous(student):
    import numpy as np

    from seasnake_edu.kinematics import virtual_chassis_sequence

    n = int(hidden_rng("q4").integers(8, 15))
    P = _gait_points(n, np.linspace(0.3, 3.5, 45))
    got = np.asarray(student.call("chassis_sequence", P.tolist()), dtype=float)
    want = virtual_chassis_sequence(P)
    assert_close(got, want, atol=1e-8, what=f"chassis_sequence, {n} modules")
    for axis in range(3):
        dots = np.einsum("ti,ti->t", got[1:, :3, axis], got[:-1, :3, axis])
        assert np.all(dots > 0), f"axis {axis} of your frames flips between samples"


# %% [markdown]
# ## 5. The shape in the virtual chassis
#
# A point $p$ in the head frame has coordinates $R^T (p - c)$ in the virtual
# chassis $(R, c)$.
#
# **Q5 (2 points).** Write `in_chassis(points, T_vc)` returning the `(M, 3)`
# coordinates of `points` in the frame `T_vc`.


# %% tags=["solution"]
def in_chassis(points, T_vc):
    T_vc = np.asarray(T_vc, dtype=float)
    return (np.asarray(points, dtype=float) - T_vc[:3, 3]) @ T_vc[:3, :3]


# %% tags=["starter"]
def in_chassis(points, T_vc):
    # YOUR CODE
    raise NotImplementedError("in_chassis")


# %% tags=["public_test"]
@points(1)
def test_q5_positions(student):
    import numpy as np

    # A frame turned by 90 degrees about z, at (1, 2, 3): points 1 m along its x, y, z and -y.
    T = np.array([[0, -1, 0, 1], [1, 0, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]], dtype=float)
    P = np.array([[1, 3, 3], [0, 2, 3], [1, 2, 4], [2, 2, 3]], dtype=float)
    got = student.call("in_chassis", P.tolist(), T.tolist())
    want = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0]]
    assert_close(got, want, atol=1e-12, what="in_chassis in a frame turned about z")
    # Any frame: mapping the coordinates back, R s + c, gives the points again.
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = _rotation(55), [0.5, -1.0, 0.2]
    P = _wavy_curve(16, seed=5)
    S = np.asarray(student.call("in_chassis", P.tolist(), T.tolist()), dtype=float)
    assert S.shape == P.shape, f"in_chassis of {len(P)} points should be {P.shape}, got {S.shape}"
    assert_close(
        S @ T[:3, :3].T + T[:3, 3],
        P,
        atol=1e-9,
        what="in_chassis(points, T_vc) mapped back through T_vc (R s + c), against the points",
    )


teaches(
    "q5",
    "seasnake_edu.kinematics.virtual_chassis",
    "seasnake_edu.kinematics.virtual_chassis_sequence",
    "seasnake_edu.kinematics.in_virtual_chassis",
    "seasnake_edu.estimation.chain.virtual_chassis_fast",
)
check("q5")


# %% tags=["hidden_test"]
@points(1)
def test_q5_any_frame(student):
    import numpy as np

    rng = hidden_rng("q5")
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Q *= np.sign(np.linalg.det(Q))
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = Q, rng.normal(size=3)
    P = rng.normal(size=(9, 3))
    want = np.linalg.solve(T, np.c_[P, np.ones(9)].T).T[:, :3]
    assert_close(
        student.call("in_chassis", P.tolist(), T.tolist()),
        want,
        atol=1e-9,
        what="in_chassis with a general frame",
    )


# %% [markdown]
# ## 6. Shape versus motion
#
# Plot the modules over one cycle, seen from above, in the head frame and in
# the virtual chassis. In the head frame the whole body sweeps around, because
# the head itself swings with the gait. In the virtual chassis what remains is
# the shape: the travelling wave, around a steady frame. (Compare Fig. 4.2–4.3
# of the SEA Snake report.)

# %%
chassis_cycle = None
try:
    chassis_cycle = chassis_sequence(points_cycle)
    shape_cycle = np.array(
        [in_chassis(P, T) for P, T in zip(points_cycle, chassis_cycle, strict=True)]
    )
except NotImplementedError:
    print("Write Q4 and Q5 to see the shape in the virtual chassis.")
    shape_cycle = None
fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
panels = ((points_cycle, "head frame"), (shape_cycle, "virtual chassis"))
for ax, (data, title) in zip(axes, panels, strict=True):
    if data is None:
        continue
    for k in range(0, len(data), 6):
        ax.plot(data[k, :, 0], data[k, :, 1], "-", color=plt.cm.viridis(k / len(data)), lw=1)
    ax.set_title(f"modules over one cycle, {title} (x, y)")
    ax.set_aspect("equal")
    ax.grid(True)
plt.tight_layout()
plt.show()
if chassis_cycle is not None:  # the gait as seen from the virtual chassis
    display(show_snake(in_virtual_chassis(frames_cycle, chassis_cycle), fps=len(times) / PERIOD))

# %% [markdown]
# To put a number on it, measure how much each module moves around its
# average position over the cycle:
#
# $$w = \sqrt{\frac{1}{T M} \sum_{t=1}^{T} \sum_{m=1}^{M} \lVert p_m(t) - \bar p_m \rVert^2},
# \qquad \bar p_m = \frac{1}{T}\sum_t p_m(t).$$
#
# **Q6 (2 points).** Write `wobble(points_seq)` (for shape `(T, M, 3)`, returns
# a number). Then set `wobble_head` to the wobble of `points_cycle` (head
# frame) and `wobble_chassis` to the wobble of the same positions expressed in
# the virtual chassis of each sample (use your Q4 and Q5).


# %% tags=["solution"]
def wobble(points_seq):
    P = np.asarray(points_seq, dtype=float)
    return float(np.sqrt(np.mean(np.sum((P - P.mean(axis=0)) ** 2, axis=-1))))


wobble_head = wobble(points_cycle)
wobble_chassis = wobble(
    [in_chassis(P, T) for P, T in zip(points_cycle, chassis_sequence(points_cycle), strict=True)]
)
print(
    f"wobble: head frame {wobble_head:.4f} m, virtual chassis {wobble_chassis:.4f} m, "
    f"ratio {wobble_head / wobble_chassis:.1f}"
)


# %% tags=["starter"]
def wobble(points_seq):
    # YOUR CODE
    raise NotImplementedError("wobble")


wobble_head = None  # YOUR CODE
wobble_chassis = None  # YOUR CODE


# %% tags=["public_test"]
@points(1)
def test_q6_wobble(student):
    import numpy as np

    P = np.zeros((4, 2, 3))
    P[:, 0, 0] = [1.0, -1.0, 1.0, -1.0]  # module 0 moves by 1 m around its mean; module 1 still
    got = student.call("wobble", P.tolist())
    assert_close(got, np.sqrt(0.5), atol=1e-12, what="wobble of the example")


teaches(
    "q6",
    "seasnake_edu.kinematics.virtual_chassis",
    "seasnake_edu.kinematics.virtual_chassis_sequence",
    "seasnake_edu.kinematics.in_virtual_chassis",
    "seasnake_edu.estimation.chain.virtual_chassis_fast",
)
check("q6")


# %% tags=["hidden_test"]
@points(1)
def test_q6_head_versus_chassis(student):
    import numpy as np

    from seasnake_edu.kinematics import virtual_chassis_sequence

    P = _gait_points(16, np.linspace(0, 2 * np.pi / 4.0, 60, endpoint=False))
    V = virtual_chassis_sequence(P)
    S = np.einsum("tji,tmj->tmi", V[:, :3, :3], P - V[:, None, :3, 3])

    def w(X):
        return np.sqrt(np.mean(np.sum((X - X.mean(axis=0)) ** 2, axis=-1)))

    got = student.eval("[wobble_head, wobble_chassis]")
    assert_close(got, [w(P), w(S)], atol=1e-6, what="[wobble_head, wobble_chassis]")
    rng = hidden_rng("q6")
    X = rng.normal(size=(7, 5, 3))
    assert_close(student.call("wobble", X.tolist()), w(X), atol=1e-9, what="wobble of random data")


# %% [markdown]
# Over the cycle the modules move about nine times less in the virtual chassis
# than in the head frame. What is left is the gait's own shape change; the
# motion of the body as a whole is in the frame itself. This is why the
# virtual chassis is a good body frame for describing and estimating the
# motion of a snake robot: a filter can model the frame's motion with a simple
# model, and the shape with the joint angles it measures.
#
# **Before you submit:** restart the kernel and run all cells, check the test
# output, and submit this notebook (`.ipynb`).
