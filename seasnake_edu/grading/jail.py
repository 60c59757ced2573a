"""An allow-list view of the filesystem, and the privileges a graded process gives up.

A submission's kernel, and the process that runs the tests, each see only a
*jail*: a fresh tmpfs with, bound read-only at their usual paths,

* the system folders (``/usr``, ``/etc`` and the ``/bin``/``/lib`` family),
* the Python installation the grader runs (``sys.prefix``, ``sys.base_prefix``,
  the interpreter's folder, ``site-packages``),
* the ``seasnake_edu`` package folder only (not the repository around it, so
  no lab master, built grader or git history),
* a minimal ``/dev`` (``null``, ``zero``, ``full``, ``random``, ``urandom``),
  a fresh ``/proc`` (other users' processes hidden), the CPU topology of
  ``/sys`` (read by BLAS and ``os.cpu_count``),
* empty private tmpfs mounts on ``/tmp``, ``/var/tmp`` and ``/dev/shm``,

plus what the caller adds (the kernel's work area, or the tests). Nothing else
of the machine exists there: other students' notebooks, the submissions and
output folders, the course folder, the host's ``/tmp``. Everything is mounted in
the grading worker's private mount namespace (see :mod:`.sandbox`) and vanishes
with it, so nothing is left behind after a batch.

:func:`build` runs as root, or as root of an unprivileged user namespace; a
graded process then calls :func:`enter` (``chroot``) and gives up its
privileges with :func:`drop_to_user` or :func:`drop_capabilities`. A process
that is not root in the namespace that owns its mounts cannot leave a chroot,
and Linux refuses it a new user namespace there.
"""

from __future__ import annotations

import ctypes
import os
import site
import sys
from pathlib import Path

# mount(2) flags (linux/mount.h)
MS_RDONLY = 1
MS_NOSUID = 2
MS_NODEV = 4
MS_NOEXEC = 8
MS_REMOUNT = 32
MS_NOATIME = 1024
MS_NODIRATIME = 2048
MS_BIND = 4096
MS_REC = 16384
MS_RELATIME = 1 << 21

#: Bound read-only when they are folders on the host; recreated when they are symlinks.
SYSTEM_PATHS = ("/usr", "/etc", "/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32")
DEVICES = ("null", "zero", "full", "random", "urandom")
#: Size of each private scratch tmpfs; what a process writes there counts against its
#: memory limit as well.
SCRATCH_SIZE = "256m"

_libc = ctypes.CDLL(None, use_errno=True)
_libc.mount.argtypes = [
    ctypes.c_char_p,
    ctypes.c_char_p,
    ctypes.c_char_p,
    ctypes.c_ulong,
    ctypes.c_char_p,
]


def _encode(value):
    return None if value is None else os.fsencode(str(value))


def mount(source, target, fstype=None, flags=0, data=None):
    """mount(2); raises OSError naming the mount that failed."""
    if _libc.mount(_encode(source), _encode(target), _encode(fstype), flags, _encode(data)) != 0:
        err = ctypes.get_errno()
        what = f"{fstype or 'bind'} {source} on {target}"
        raise OSError(err, f"mount {what}: {os.strerror(err)}")


def _locked_flags(path) -> int:
    """The flags of the mount holding ``path`` that a remount must keep (a user namespace
    may not clear them)."""
    f = os.statvfs(path).f_flag
    pairs = (
        (os.ST_NOSUID, MS_NOSUID),
        (os.ST_NODEV, MS_NODEV),
        (os.ST_NOEXEC, MS_NOEXEC),
        (os.ST_NOATIME, MS_NOATIME),
        (os.ST_NODIRATIME, MS_NODIRATIME),
        (os.ST_RELATIME, MS_RELATIME),
    )
    return sum(ms for st, ms in pairs if f & st)


def bind(source, target, *, writable=False, recursive=False):
    """Bind ``source`` on ``target`` (read-only unless ``writable``); setuid bits never count."""
    mount(source, target, None, MS_BIND | (MS_REC if recursive else 0))
    flags = MS_BIND | MS_REMOUNT | MS_NOSUID | _locked_flags(target)
    mount(None, target, None, flags | (0 if writable else MS_RDONLY))


def tmpfs(target, mode=0o755, size="16m", uid=None):
    """A fresh tmpfs on ``target`` (created if missing)."""
    os.makedirs(target, exist_ok=True)
    data = f"mode={mode:o},size={size}" + (f",uid={uid},gid={uid}" if uid is not None else "")
    mount("tmpfs", target, "tmpfs", MS_NOSUID | MS_NODEV, data)


def python_paths() -> list[str]:
    """The folders the running interpreter and its packages are imported from."""
    import seasnake_edu

    paths = [
        sys.prefix,
        sys.base_prefix,
        sys.exec_prefix,
        sys.base_exec_prefix,
        os.path.dirname(sys.executable),
        os.path.dirname(os.path.realpath(sys.executable)),
        os.path.dirname(os.path.realpath(seasnake_edu.__file__)),
        *site.getsitepackages(),
    ]
    user_site = site.getusersitepackages()
    if isinstance(user_site, str) and os.path.isdir(user_site):
        paths.append(user_site)
    out = []
    for p in paths:
        for q in (os.path.abspath(p), os.path.realpath(p)):
            if os.path.isdir(q) and q not in out:
                out.append(q)
    return out


def _inside(jail: Path, path: str) -> Path:
    return jail / os.path.relpath(path, "/")


def _covered(path: str, bound: list[str]) -> bool:
    return any(path == b or path.startswith(b.rstrip("/") + "/") for b in bound)


def _make_parents(jail: Path, path: str):
    """Create the folders leading to ``path`` inside the jail (0755, owned by root)."""
    here = jail
    for part in Path(os.path.relpath(path, "/")).parts[:-1]:
        here = here / part
        if here.is_symlink():
            raise OSError(f"{here} is a symlink inside the jail")
        if not here.exists():
            here.mkdir(mode=0o755)


def build(jail, extra=(), size="64m", overlays=()) -> Path:
    """Build the allow-list view at ``jail`` (a folder; a tmpfs is mounted on it).

    Parameters
    ----------
    jail : path
        Where to build it, in this process's (private) mount namespace.
    extra : iterable of (host_path, path_inside, writable)
        More binds: ``host_path`` appears at ``path_inside``.
    size : str
        Size of the jail's own tmpfs (its folders, and whatever the caller writes there).
    overlays : iterable of (host_path, path_inside)
        Bound last, read-only, over what the jail already shows at ``path_inside``
        (a library file replaced, see :mod:`.shortcuts`).

    Returns the jail's path. Needs root in this mount namespace.
    """
    jail = Path(jail)
    tmpfs(jail, 0o755, size)
    bound: list[str] = []
    for name in SYSTEM_PATHS:
        host = Path(name)
        inside = _inside(jail, name)
        if host.is_symlink():
            os.symlink(os.readlink(host), inside)
        elif host.is_dir():
            inside.mkdir(mode=0o755)
            bind(host, inside, recursive=True)
            bound.append(name)
    for name in ("/tmp", "/var/tmp"):
        _make_parents(jail, name)
        tmpfs(_inside(jail, name), 0o1777, SCRATCH_SIZE)
    dev = _inside(jail, "/dev")
    dev.mkdir(mode=0o755)
    for name in DEVICES:
        if os.path.exists(f"/dev/{name}"):
            (dev / name).touch(mode=0o666)
            bind(f"/dev/{name}", dev / name, writable=True)
    tmpfs(dev / "shm", 0o1777, SCRATCH_SIZE)
    for name, target in (
        ("fd", "/proc/self/fd"),
        ("stdin", "/proc/self/fd/0"),
        ("stdout", "/proc/self/fd/1"),
        ("stderr", "/proc/self/fd/2"),
    ):
        os.symlink(target, dev / name)
    proc = _inside(jail, "/proc")
    proc.mkdir(mode=0o555)
    flags = MS_NOSUID | MS_NODEV | MS_NOEXEC
    try:  # other users' processes invisible, where the kernel allows it per mount
        mount("proc", proc, "proc", flags, "hidepid=2")
    except OSError:
        mount("proc", proc, "proc", flags)
    cpu = "/sys/devices/system/cpu"
    if os.path.isdir(cpu):
        _make_parents(jail, cpu + "/x")
        bind(cpu, _inside(jail, cpu), recursive=True)
    binds = [(p, p, False) for p in python_paths()] + [tuple(e) for e in extra]
    for host, inside, writable in sorted(binds, key=lambda b: len(Path(b[1]).parts)):
        inside = os.path.abspath(inside)
        if _covered(inside, bound):
            continue
        _make_parents(jail, inside)
        target = _inside(jail, inside)
        if not target.exists():
            target.mkdir(mode=0o755) if os.path.isdir(host) else target.touch(mode=0o600)
        bind(host, target, writable=writable, recursive=True)
        bound.append(inside)
    for host, inside in overlays:
        target = _inside(jail, os.path.abspath(inside))
        if not target.exists():
            raise FileNotFoundError(f"cannot cover {inside}: the jail does not show it")
        bind(host, target)
    return jail


def enter(jail):
    """chroot into ``jail`` (as root of this mount namespace) and go to its ``/``."""
    os.chroot(jail)
    os.chdir("/")


# --------------------------------------------------------------------- privileges
PR_SET_PDEATHSIG = 1
PR_SET_DUMPABLE = 4
PR_CAPBSET_DROP = 24
PR_SET_CHILD_SUBREAPER = 36
PR_SET_NO_NEW_PRIVS = 38
PR_SET_SECUREBITS = 28
PR_CAP_AMBIENT = 47
PR_CAP_AMBIENT_CLEAR_ALL = 4
SECBIT_NOROOT = 1 << 0
SECBIT_NOROOT_LOCKED = 1 << 1
SECBIT_NO_CAP_AMBIENT_RAISE = 1 << 6
SECBIT_NO_CAP_AMBIENT_RAISE_LOCKED = 1 << 7
_CAPABILITY_VERSION_3 = 0x20080522


class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [
        ("effective", ctypes.c_uint32),
        ("permitted", ctypes.c_uint32),
        ("inheritable", ctypes.c_uint32),
    ]


def _prctl(option, arg2=0, what=""):
    if _libc.prctl(option, ctypes.c_ulong(arg2), 0, 0, 0) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"prctl({what or option}): {os.strerror(err)}")


def not_dumpable():
    """PR_SET_DUMPABLE 0: no other process of this user may trace this one or read its memory
    (``/proc/<pid>/mem``, ``ptrace``), and it leaves no core dump."""
    _prctl(PR_SET_DUMPABLE, 0, what="PR_SET_DUMPABLE")


def no_new_privileges():
    """PR_SET_NO_NEW_PRIVS: no setuid program or file capability can raise privileges."""
    _prctl(PR_SET_NO_NEW_PRIVS, 1, what="PR_SET_NO_NEW_PRIVS")


def _last_capability() -> int:
    try:
        return int(Path("/proc/sys/kernel/cap_last_cap").read_text())
    except (OSError, ValueError):
        return 40


def drop_capabilities():
    """Give up every capability for good, keeping the uid.

    For a process that stays uid 0 of a user namespace: without
    ``SECBIT_NOROOT`` a new program run as uid 0 would get its capabilities back.
    """
    last = _last_capability()
    bits = (
        SECBIT_NOROOT
        | SECBIT_NOROOT_LOCKED
        | SECBIT_NO_CAP_AMBIENT_RAISE
        | SECBIT_NO_CAP_AMBIENT_RAISE_LOCKED
    )
    _prctl(PR_SET_SECUREBITS, bits, what="PR_SET_SECUREBITS")
    for cap in range(last + 1):
        _prctl(PR_CAPBSET_DROP, cap, what="PR_CAPBSET_DROP")
    try:
        _prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL, what="PR_CAP_AMBIENT")
    except OSError:  # kernels before 4.3 have no ambient set
        pass
    header = _CapHeader(_CAPABILITY_VERSION_3, 0)
    data = (_CapData * 2)()
    if _libc.capset(ctypes.byref(header), data) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"capset: {os.strerror(err)}")


def drop_to_user(uid: int):
    """Become ``uid`` (group ``uid``, no supplementary groups) for good; needs root.

    Leaving uid 0 clears every capability; the bounding set is emptied first so
    that nothing can bring one back.
    """
    for cap in range(_last_capability() + 1):
        _prctl(PR_CAPBSET_DROP, cap, what="PR_CAPBSET_DROP")
    os.setgroups([])
    os.setresgid(uid, uid, uid)
    os.setresuid(uid, uid, uid)
    if os.getuid() != uid or os.geteuid() != uid:
        raise OSError(f"could not become uid {uid}")


def capabilities() -> int:
    """This process's effective capabilities (``CapEff`` of /proc/self/status)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("CapEff:"):
            return int(line.split()[1], 16)
    raise OSError("no CapEff line in /proc/self/status")
