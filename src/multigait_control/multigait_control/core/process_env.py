"""The environment every process of this project runs in, whatever its parent's was.

The ROS 2 wheels find their libraries (this venv's ``lib/``, where ``scripts/build_tf2_msgs.py``
built tf2_msgs, and ``site-packages/ros_*.libs``) through ``LD_LIBRARY_PATH``. Their bootstrap
(``site-packages/ros_wheels_bootstrapper``, run at start-up by a .pth file) re-executes Python
once with those folders added and marks that it did so in ``_ROS_WHEELS_BOOTSTRAP_COMPLETE``.
A child inherits both: one started by a Python process of another venv with the wheels gets
the mark, so it never adds its own folders, and the other venv's library path, which has no
tf2_msgs (the recorder then died with ``Could not load library
libtf2_msgs__rosidl_typesupport_fastrtps_c.so`` and ``invalid allocator``). The dynamic loader
reads ``LD_LIBRARY_PATH`` once, at start, so a process cannot mend its own: its parent must
start it with :func:`project_env`, or it re-executes itself (:func:`reexec_in_project_env`).

Without the wheels' bootstrap (a ROS 2 distribution's Python, whose setup script sets the
path) both leave the environment as it is.

    python src/multigait_control/multigait_control/core/process_env.py
        prints the ``export`` lines of the project's environment, for the scripts' ``eval``
        (stdlib only: it runs before the packages are installed).
"""

from __future__ import annotations

import os
import shlex
import sys
from collections.abc import Mapping
from pathlib import Path

#: The variable in which the wheels' bootstrap marks that it has set the library path.
BOOTSTRAP_MARK = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"


def library_dirs(prefix: str | None = None) -> list[str]:
    """The library folders the wheels' bootstrap of the venv at ``prefix`` (default:
    ``sys.prefix``, this interpreter's) adds: ``<prefix>/lib``, then each
    ``site-packages/ros_*.libs`` (sorted, resolved). [] where that venv has no bootstrap."""
    prefix = Path(prefix or sys.prefix)
    site = prefix / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    if not (site / "ros_wheels_bootstrapper").is_dir():
        return []
    libs = sorted(str(d.resolve()) for d in site.glob("ros_*.libs") if d.is_dir())
    return [str(prefix / "lib"), *libs]


def project_env(base: Mapping[str, str] | None = None, prefix: str | None = None) -> dict[str, str]:
    """A copy of ``base`` (default ``os.environ``) for a child process of this project:
    ``LD_LIBRARY_PATH`` starts with :func:`library_dirs` (so this venv's libraries win over
    any other venv's), then ``base``'s other entries in their order (a user's own libraries
    stay found), and the bootstrap mark is set (the child needs no re-execution). Without the
    wheels' bootstrap: an unchanged copy."""
    env = dict(os.environ if base is None else base)
    own = library_dirs(prefix)
    if not own:
        return env
    rest = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p and p not in own]
    env["LD_LIBRARY_PATH"] = os.pathsep.join(dict.fromkeys(own + rest))
    env[BOOTSTRAP_MARK] = "1"
    return env


def in_project_env(env: Mapping[str, str] | None = None, prefix: str | None = None) -> bool:
    """Whether ``env`` (default ``os.environ``) is a project environment: the mark set and this
    venv's library folders first on ``LD_LIBRARY_PATH`` (in any order: the wheels' own
    bootstrap adds them as a set). True without the wheels' bootstrap."""
    env = os.environ if env is None else env
    own = library_dirs(prefix)
    if not own:
        return True
    first = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p][: len(own)]
    return bool(env.get(BOOTSTRAP_MARK)) and set(first) == set(own)


def reexec_in_project_env() -> None:
    """Re-execute this process (same interpreter, same ``sys.orig_argv``) in
    :func:`project_env` unless it runs there already; returns only when it does. For entry
    points that a process of another environment may start directly."""
    if not in_project_env():
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, sys.orig_argv, project_env())


def export_lines(env: Mapping[str, str] | None = None) -> str:
    """The shell ``export`` lines that make the current shell's environment ``env``'s
    (default: :func:`project_env`) for the variables it sets."""
    env = project_env() if env is None else env
    return "".join(f"export {k}={shlex.quote(env[k])}\n" for k in ("LD_LIBRARY_PATH", BOOTSTRAP_MARK) if k in env)


if __name__ == "__main__":
    sys.stdout.write(export_lines())
