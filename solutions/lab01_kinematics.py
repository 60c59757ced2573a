# ---
# jupyter:
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lab 1 — Modules, URDF and forward kinematics
#
# The SEA Snake is a chain of identical series-elastic modules, each with one
# rotary joint, every module rolled 90° from the one before. In this lab you
# describe the chain, read its URDF, and write its forward kinematics (FK) and
# Jacobian yourself, then check them against Pinocchio.
#
# **Learning goals**
#
# 1. Read a robot description (URDF): links, joints, joint origins, axes.
# 2. Turn URDF's `xyz`/`rpy` origins into homogeneous transforms.
# 3. Write the FK of the snake from its frame conventions by composing transforms.
# 4. Compute the geometric position Jacobian and check it by finite differences.
# 5. See why a straight chain is a singular configuration.
#
# **How this lab works.** Write your code where a cell says `YOUR CODE`. After
# each question, run the test cell: `check("q1")` runs the public tests and
# prints what passed and what did not. Grading adds hidden tests with other
# inputs, so make your functions general (any number of modules, any joint
# angles), not just right for the public examples. Return numpy arrays or
# plain numbers. Keep function names and signatures as given.
#
# A test cell's `teaches(...)` line names what its question asks you to write:
# while that question is graded, those library functions are unavailable to
# your code (calling them raises `ShortcutError`). Use them anywhere else, for
# example to check your work, as section 3 does with Pinocchio.

# %%
import xml.etree.ElementTree as ET

import matplotlib.pyplot as plt
import numpy as np

from seasnake_edu.description import arm, snake
from seasnake_edu.grading import assert_close, check, hidden_rng, points, teaches
from seasnake_edu.kinematics import SnakeKinematics
from seasnake_edu.viz import show_snake

np.set_printoptions(precision=4, suppress=True)

# %% [markdown]
# ## 1. A chain of modules and its URDF
#
# `snake(n)` builds an `Assembly`: a head, `n` modules named `SA01`, `SA02`, …
# and a tail. `to_urdf()` writes it as URDF, the XML format ROS and most
# robotics libraries read. Each `<link>` is a rigid body; each `<joint>`
# connects a parent link to a child link and has a `type` (`revolute` for a
# module's motor, `fixed` for a rigid connection), an `<origin>` and, if it
# moves, an `<axis>`.

# %%
robot = snake(6)
urdf_text = robot.to_urdf()
print(robot)
print("\n".join(urdf_text.splitlines()[:3]))
print([link.name for link in robot.links])

# %% [markdown]
# **Q1 (2 points).** Write `count_urdf(urdf_text)`: parse the URDF with
# `xml.etree.ElementTree` and return a dict with the number of links, of
# revolute joints and of fixed joints:
# `{"links": ..., "revolute": ..., "fixed": ...}`. It must work for any URDF
# (for example `arm(4).to_urdf()`).


# %% tags=["solution"]
def count_urdf(urdf_text):
    root = ET.fromstring(urdf_text)
    types = [joint.get("type") for joint in root.findall("joint")]
    return {
        "links": len(root.findall("link")),
        "revolute": types.count("revolute"),
        "fixed": types.count("fixed"),
    }


# %% tags=["starter"]
def count_urdf(urdf_text):
    # YOUR CODE: parse urdf_text and count <link> elements and <joint> elements by type
    raise NotImplementedError("count_urdf")


# %% tags=["public_test"]
@points(1)
def test_q1_snake_counts(student):
    from seasnake_edu.description import snake

    six = snake(6)
    got = student.call("count_urdf", six.to_urdf())
    assert isinstance(got, dict), f"count_urdf should return a dict, got {type(got).__name__}"
    want = {"links": len(six.links), "revolute": six.n_joints, "fixed": len(six.links) - 1 - 6}
    assert got == want, f"count_urdf(snake(6).to_urdf()) returned {got}, expected {want}"


# Pinocchio and MuJoCo read URDF too: here you read it yourself
teaches("q1", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio", "mujoco", "hebi")
check("q1")


# %% tags=["hidden_test"]
@points(1)
def test_q1_other_chains(student):
    from seasnake_edu.description import arm, snake

    rng = hidden_rng("q1")  # the cases follow from the instructor's secret
    robots = (arm(int(rng.integers(2, 7))), snake(int(rng.integers(2, 20)), tail=False))
    for robot in robots:
        got = student.call("count_urdf", robot.to_urdf())
        want = {
            "links": len(robot.links),
            "revolute": robot.n_joints,
            "fixed": len(robot.links) - 1 - robot.n_joints,
        }
        assert got == want, f"count_urdf({robot.name}) returned {got}, expected {want}"


# %% [markdown]
# ## 2. Joint origins as transforms
#
# A joint's `<origin xyz="x y z" rpy="r p y"/>` is the child link's frame in
# the parent link's frame (at zero joint angle). URDF's `rpy` are fixed-axis
# roll, pitch, yaw: the rotation is
# $R = R_z(\text{yaw})\,R_y(\text{pitch})\,R_x(\text{roll})$, and the transform is
#
# $$T = \begin{bmatrix} R & p \\ 0 & 1 \end{bmatrix}, \qquad p = (x, y, z)^T.$$
#
# **Q2 (2 points).** Write `joint_origin(urdf_text, joint_name)` returning this
# 4×4 transform for the named joint. Also write the helpers `rot_x(a)`,
# `rot_y(a)`, `rot_z(a)` (4×4 rotations) and `trans(x, y, z)` (4×4
# translation); you will need them below.


# %% tags=["solution"]
def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def joint_origin(urdf_text, joint_name):
    root = ET.fromstring(urdf_text)
    for joint in root.findall("joint"):
        if joint.get("name") == joint_name:
            origin = joint.find("origin")
            xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
            roll, pitch, yaw = (float(v) for v in origin.get("rpy", "0 0 0").split())
            return trans(*xyz) @ rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)
    raise ValueError(f"no joint named {joint_name!r}")


# %% tags=["starter"]
def rot_x(a):
    raise NotImplementedError("rot_x")  # YOUR CODE


def rot_y(a):
    raise NotImplementedError("rot_y")  # YOUR CODE


def rot_z(a):
    raise NotImplementedError("rot_z")  # YOUR CODE


def trans(x, y, z):
    raise NotImplementedError("trans")  # YOUR CODE


def joint_origin(urdf_text, joint_name):
    # YOUR CODE: find the joint, read its origin's xyz and rpy, build the 4x4 transform
    raise NotImplementedError("joint_origin")


# %% tags=["public_test"]
@points(1)
def test_q2_snake_origins(student):
    from seasnake_edu.description import snake

    six = snake(6)
    for name in ("SA01", "SA02"):
        got = student.call("joint_origin", six.to_urdf(), f"{name}_joint")
        assert_close(got, six.link(name).origin, atol=1e-8, what=f"joint_origin of {name}_joint")


# Pinocchio and MuJoCo read URDF too: here you read it yourself
teaches("q2", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio", "mujoco", "hebi")
check("q2")


# %% tags=["hidden_test"]
@points(1)
def test_q2_general_rpy(student):
    import numpy as np

    from seasnake_edu.description import hexapod

    rng = hidden_rng("q2")
    robot = hexapod()
    for k in rng.choice(np.arange(1, robot.n_joints + 1), size=3, replace=False):
        name = f"SA{int(k):02d}"
        got = student.call("joint_origin", robot.to_urdf(), f"{name}_joint")
        assert_close(got, robot.link(name).origin, atol=1e-8, what=f"joint_origin of {name}")
    a = float(rng.uniform(-3.0, 3.0))
    c, s = np.cos(a), np.sin(a)
    want = {
        "rot_x": [[1, 0, 0], [0, c, -s], [0, s, c]],
        "rot_y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
        "rot_z": [[c, -s, 0], [s, c, 0], [0, 0, 1]],
    }
    for fn, R in want.items():
        T = np.eye(4)
        T[:3, :3] = R
        assert_close(student.call(fn, a), T, atol=1e-12, what=f"{fn}({a:.3f})")


# %% [markdown]
# ## 3. Forward kinematics of the snake
#
# The head frame $I_1$ is the base: origin on the face where module 1
# attaches, $+x$ out of the nose, $+z$ up, $+y$ left. Every module's input
# frame has $+x$ pointing back toward the head, so the chain extends along
# $-x$. The joint of module $i$ sits 0.0273 m behind its input face and
# 0.0366 m before its output face, and turns about the input frame's $y$ axis.
# With $\theta_i$ the angle of joint $i$:
#
# $$B_i = I_i \,\mathrm{Trans}(-0.0273, 0, 0)\, R_y(\theta_i)$$
# (module $i$'s body frame), and
# $$I_{i+1} = B_i \,\mathrm{Trans}(-0.0366, 0, 0)\, R_x(+\pi/2)$$
# (the next module's input frame: it is rolled 90° about the chain).
#
# **Q3 (3 points).** Write `snake_fk(q)`: for joint angles `q` of any length
# $N$, return the body frames $B_1 \dots B_N$ in the head frame, an array of
# shape `(N, 4, 4)`.

# %% tags=["solution"]
INPUT_TO_JOINT = 0.0273
JOINT_TO_OUTPUT = 0.0366


def snake_fk(q):
    frames = []
    I = np.eye(4)
    for theta in np.asarray(q, dtype=float):
        B = I @ trans(-INPUT_TO_JOINT, 0, 0) @ rot_y(theta)
        frames.append(B)
        I = B @ trans(-JOINT_TO_OUTPUT, 0, 0) @ rot_x(np.pi / 2)
    return np.array(frames)


# %% tags=["starter"]
INPUT_TO_JOINT = 0.0273
JOINT_TO_OUTPUT = 0.0366


def snake_fk(q):
    # YOUR CODE: start from the head frame (identity) and apply the two rules module by module
    raise NotImplementedError("snake_fk")


# %% tags=["public_test"]
@points(1)
def test_q3_home_pose(student):
    import numpy as np

    got = np.asarray(student.call("snake_fk", [0.0] * 6))
    assert got.shape == (6, 4, 4), (
        f"snake_fk of 6 angles should have shape (6, 4, 4), got {got.shape}"
    )
    x = -0.0273 - 0.0639 * np.arange(6)
    assert_close(
        got[:, :3, 3],
        np.c_[x, np.zeros(6), np.zeros(6)],
        atol=1e-9,
        what="body-frame origins in the home pose",
    )


@points(1)
def test_q3_a_bent_pose(student):
    import numpy as np

    q = [0.5, -0.4, 0.3, 0.8, -0.6, 0.2]
    got = np.asarray(student.call("snake_fk", q))
    # reference values, computed once from the frame rules above; the solution reproduces
    # them and the grader's hidden tests check it against Pinocchio
    origins = [
        [-0.0273, 0.0, 0.0],
        [-0.083377525705, 0.0, 0.030635291917],
        [-0.135028347272, 0.024883832074, 0.058852264341],
        [-0.193425609606, 0.048656264843, 0.069236925726],
        [-0.218446026444, 0.107439243084, 0.067913970568],
        [-0.247003041241, 0.151802731225, 0.031864174093],
    ]
    last_rotation = [
        [0.61553983949, -0.040223646417, -0.787078626485],
        [-0.605957092088, 0.614407140346, -0.50529186461],
        [0.503911409425, 0.787963148987, 0.353818268734],
    ]
    assert got.shape == (6, 4, 4), (
        f"snake_fk of 6 angles should have shape (6, 4, 4), got {got.shape}"
    )
    assert_close(got[:, :3, 3], origins, atol=1e-9, what="body-frame origins of the bent pose")
    assert_close(got[-1, :3, :3], last_rotation, atol=1e-9, what="rotation of B_6 in the bent pose")


teaches("q3", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio", "mujoco", "hebi")
check("q3")


# %% tags=["hidden_test"]
@points(1)
def test_q3_longer_snakes(student):
    import numpy as np

    def reference(q):  # the frame rules of section 3, written independently
        def rx(a):
            c, s = np.cos(a), np.sin(a)
            return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

        def ry(a):
            c, s = np.cos(a), np.sin(a)
            return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])

        def tx(x):
            T = np.eye(4)
            T[0, 3] = x
            return T

        out, I = [], np.eye(4)
        for a in q:
            out.append(I @ tx(-0.0273) @ ry(a))
            I = out[-1] @ tx(-0.0366) @ rx(np.pi / 2)
        return np.array(out)

    rng = hidden_rng("q3")
    for n in rng.integers(10, 21, size=3):
        q = rng.uniform(-np.pi / 2, np.pi / 2, int(n))
        assert_close(
            student.call("snake_fk", q.tolist()),
            reference(q),
            atol=1e-9,
            what=f"snake_fk of {n} modules",
        )


# %% [markdown]
# **Check it yourself against Pinocchio.** `SnakeKinematics` builds a
# Pinocchio model from the URDF you read in section 1. If your FK is right,
# the two agree to round-off for any pose. Here are both, in 3-D and from
# above. The 3-D view is interactive: drag to orbit, scroll to zoom.

# %%
kin = SnakeKinematics(robot)
q_test = np.array([0.6, 0.4, -0.5, 0.7, 0.3, -0.6])
frames_pin = kin.body_frames(q_test)
try:
    err = np.abs(snake_fk(q_test) - frames_pin).max()
    print(f"largest difference between your FK and Pinocchio: {err:.2e}")
except NotImplementedError:
    print("Write snake_fk (Q3) to compare it with Pinocchio.")
show_snake(frames_pin)

# %%
fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
p = frames_pin[:, :3, 3]
views = [((0, 1), "top view (x, y)"), ((0, 2), "side view (x, z)")]
for ax, ((a, b), name) in zip(axes, views, strict=True):
    ax.plot(p[:, a], p[:, b], "o-", label="Pinocchio")
    ax.plot(0, 0, "ks", label="head frame origin")
    ax.set_title(name)
    ax.set_aspect("equal")
    ax.grid(True)
axes[0].legend(fontsize=8)
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 4. The tail
#
# **Q4 (2 points).** Write `tail_position(q)`: the position (shape `(3,)`) in
# the head frame of the tail's attach point, the output face of the last
# module, for joint angles `q` of any length.


# %% tags=["solution"]
def tail_position(q):
    B_last = snake_fk(q)[-1]
    return (B_last @ trans(-JOINT_TO_OUTPUT, 0, 0))[:3, 3]


# %% tags=["starter"]
def tail_position(q):
    # YOUR CODE: use snake_fk
    raise NotImplementedError("tail_position")


# %% tags=["public_test"]
@points(1)
def test_q4_tail(student):
    q = [0.3, -0.2, 0.5, 0.1, -0.4, 0.6]
    want = [-0.350160379781, 0.041407383413, -0.042083660195]  # computed once, as in Q3
    assert_close(student.call("tail_position", q), want, atol=1e-9, what="tail_position(q)")


teaches("q4", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio", "mujoco", "hebi")
check("q4")


# %% tags=["hidden_test"]
@points(1)
def test_q4_tail_other_lengths(student):
    import numpy as np

    from seasnake_edu.description import snake
    from seasnake_edu.kinematics import SnakeKinematics

    rng = hidden_rng("q4")
    for n in (1, int(rng.integers(2, 9)), int(rng.integers(9, 21))):
        q = rng.uniform(-1.5, 1.5, n)
        want = SnakeKinematics(snake(n)).frame(q, "tail")[:3, 3]
        assert_close(
            student.call("tail_position", q.tolist()),
            want,
            atol=1e-9,
            what=f"tail_position with {n} modules",
        )


# %% [markdown]
# ## 5. The position Jacobian
#
# The velocity of a point $p$ rigidly attached after joint $j$ is
# $\dot p = \sum_j \dot\theta_j\, a_j \times (p - o_j)$, where $o_j$ is joint
# $j$'s centre and $a_j$ its axis, both in the head frame. Joint $j$ turns
# about the $y$ axis of body frame $B_j$, through $B_j$'s origin. So column $j$
# of the position Jacobian of $p$ is $a_j \times (p - o_j)$ for joints between
# the head and $p$, and zero for joints after it.
#
# **Q5 (3 points).** Write `module_jacobian(q, i)`: the 3×N Jacobian of the
# origin of body frame $B_i$ (modules numbered from 1), so that
# $\dot p_i = J\,\dot\theta$. Mind which columns are zero: does joint $i$
# move $B_i$'s origin?


# %% tags=["solution"]
def module_jacobian(q, i):
    frames = snake_fk(q)
    i = int(i)
    p = frames[i - 1, :3, 3]
    J = np.zeros((3, len(frames)))
    for j in range(i):
        axis, centre = frames[j, :3, 1], frames[j, :3, 3]
        J[:, j] = np.cross(axis, p - centre)
    return J


# %% tags=["starter"]
def module_jacobian(q, i):
    # YOUR CODE: one column per joint, from snake_fk's axes and origins
    raise NotImplementedError("module_jacobian")


# %% tags=["public_test"]
@points(1)
def test_q5_matches_finite_differences(student):
    import numpy as np

    # the Jacobian is the derivative of your own forward kinematics: compare it with
    # central differences of snake_fk (so it is right when Q3 is)
    q = np.array([0.4, -0.3, 0.8, -0.6, 0.2, 0.5])
    h = 1e-6
    numeric = np.zeros((3, 6))
    for j in range(6):
        step = np.zeros(6)
        step[j] = h
        ahead = np.asarray(student.call("snake_fk", (q + step).tolist()))[4, :3, 3]
        behind = np.asarray(student.call("snake_fk", (q - step).tolist()))[4, :3, 3]
        numeric[:, j] = (ahead - behind) / (2 * h)
    got = student.call("module_jacobian", q.tolist(), 5)
    assert_close(got, numeric, atol=1e-6, what="module_jacobian(q, 5) against finite differences")


teaches("q5", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio", "mujoco", "hebi")
check("q5")


# %% tags=["hidden_test"]
@points(2)
def test_q5_finite_differences(student):
    import numpy as np

    from seasnake_edu.description import snake
    from seasnake_edu.kinematics import SnakeKinematics

    rng = hidden_rng("q5")
    n = int(rng.integers(7, 15))
    kin = SnakeKinematics(snake(n))
    q = rng.uniform(-1.2, 1.2, n)
    h = 1e-6
    for i in (1, int(rng.integers(2, n)), n):
        want = np.zeros((3, n))
        for j in range(n):
            dq = np.zeros(n)
            dq[j] = h
            want[:, j] = (kin.body_positions(q + dq)[i - 1] - kin.body_positions(q - dq)[i - 1]) / (
                2 * h
            )
        assert_close(
            student.call("module_jacobian", q.tolist(), i),
            want,
            atol=1e-6,
            what=f"module_jacobian(q, {i}) of a {n}-module snake",
        )


# %% [markdown]
# ## 6. A singular pose
#
# The tail's position Jacobian has the same form, with $p$ the tail point and
# every joint in front of it.
#
# **Q6 (2 points).** Write `tail_jacobian(q)` (shape `(3, N)`). Then set
# `straight_rank` to the rank of the tail Jacobian of the 6-module snake in
# its home pose `q = 0` (compute it with `np.linalg.matrix_rank`), and think
# about why it is less than 3: in which direction can the tail not move?


# %% tags=["solution"]
def tail_jacobian(q):
    frames = snake_fk(q)
    p = tail_position(q)
    return np.stack([np.cross(B[:3, 1], p - B[:3, 3]) for B in frames], axis=1)


straight_rank = int(np.linalg.matrix_rank(tail_jacobian(np.zeros(6))))


# %% tags=["starter"]
def tail_jacobian(q):
    # YOUR CODE
    raise NotImplementedError("tail_jacobian")


straight_rank = None  # YOUR CODE


# %% tags=["public_test"]
@points(1)
def test_q6_tail_jacobian(student):
    import numpy as np

    q = np.array([0.5, 0.2, -0.7, 0.4, -0.1, 0.3])
    h = 1e-6
    numeric = np.zeros((3, 6))
    for j in range(6):
        step = np.zeros(6)
        step[j] = h
        ahead = np.asarray(student.call("tail_position", (q + step).tolist()))
        behind = np.asarray(student.call("tail_position", (q - step).tolist()))
        numeric[:, j] = (ahead - behind) / (2 * h)
    got = student.call("tail_jacobian", q.tolist())
    assert_close(got, numeric, atol=1e-6, what="tail_jacobian(q) against finite differences")


teaches("q6", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio", "mujoco", "hebi")
check("q6")


# %% tags=["hidden_test"]
@points(1)
def test_q6_straight_is_singular(student):
    import numpy as np

    from seasnake_edu.description import snake
    from seasnake_edu.kinematics import SnakeKinematics

    want = int(np.linalg.matrix_rank(SnakeKinematics(snake(6)).jacobian(np.zeros(6), "tail")[:3]))
    got = student.eval("straight_rank")
    assert got == want, f"straight_rank is {got!r}, expected {want}"
    n = int(hidden_rng("q6").integers(3, 17))
    J = np.asarray(student.call("tail_jacobian", [0.0] * n))
    assert_close(
        J[0], np.zeros(n), atol=1e-12, what=f"the x row of a straight {n}-module tail Jacobian"
    )


# %% [markdown]
# **Think about it (not graded).** Look at the columns of the straight tail
# Jacobian: which of their components are zero, and what does that say about
# the directions the tail can move in? Would bending joint 1 alone give the
# missing direction back? Try it with `tail_jacobian` and `np.linalg.matrix_rank`,
# then write your answer in a sentence or two below.
#
# *Your answer:*
#
# **Before you submit:** restart the kernel and run all cells (Kernel →
# Restart & Run All), then check that every test cell prints what you expect.
# Then submit this notebook (`.ipynb`).
