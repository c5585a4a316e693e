"""A ROS domain no other process of this project on this machine uses at the same time.

A private domain was ``10 + pid % 80`` (bring-up, and each pytest process in test/conftest.py):
two processes whose ids are equal modulo 80 shared a domain and heard each other's topics
(for two concurrent processes 1 chance in 80). :func:`reserve_domain` instead takes an
exclusive, non-blocking ``flock`` on a file per domain id in :data:`LOCK_DIR` and keeps it for
the life of the process (the kernel drops it when the process ends, however it ends); an id
whose file another process holds is skipped for the next one. :func:`process_domain` is the
one private domain of a process. The children a process starts with that ``ROS_DOMAIN_ID`` in
their environment share its domain and reserve none.

Processes that pick a domain otherwise (a user's own ``ROS_DOMAIN_ID``, another project) are
not seen: keep them out of :data:`FIRST`..:data:`LAST`.

Stdlib only (core imports no ROS).
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

#: The domain ids handed out, both included (0, ROS's default, is left to everyone else; ids
#: above 101 take UDP ports from the ephemeral range on Linux).
FIRST, LAST = 10, 89

#: The folder of the lock files, one per domain id: fixed rather than $TMPDIR so that every
#: process on the machine sees the same files whatever its environment (override:
#: MULTIGAIT_DOMAIN_LOCK_DIR).
LOCK_DIR = Path(os.environ.get("MULTIGAIT_DOMAIN_LOCK_DIR", "/tmp/multigait-ros-domains"))

#: (lock folder, domain id) -> the open lock file descriptor of a domain this process holds.
_held: dict[tuple[str, int], int] = {}
#: This process's private domain (process_domain), once reserved.
_private: int | None = None


class NoFreeDomain(RuntimeError):
    """Every id in the range is held by another process."""


def _try_lock(path: Path) -> int | None:
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
    try:
        os.fchmod(fd, 0o666)  # another user's process may take the id after this one ends
    except PermissionError:
        pass  # the file is another user's, created 0o666 already
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def reserve_domain(start: int | None = None, first: int = FIRST, last: int = LAST,
                   lock_dir: Path | str | None = None) -> int:
    """Reserve and return a ROS domain id in [``first``, ``last``] that no other process holds.

    The ids are tried from ``start`` (default: spread by this process's id, so concurrent
    processes rarely contend), wrapping around. The id stays held until the process ends or
    :func:`release_domain`. Raises :class:`NoFreeDomain` when every id is held.
    """
    folder = Path(lock_dir) if lock_dir is not None else LOCK_DIR
    folder.mkdir(parents=True, exist_ok=True)
    try:
        folder.chmod(0o1777)  # shared like /tmp: every user's processes lock their ids here
    except PermissionError:
        pass
    n = last - first + 1
    start = first + os.getpid() % n if start is None else start
    for k in range(n):
        domain = first + (start - first + k) % n
        if (str(folder), domain) in _held:
            continue
        fd = _try_lock(folder / f"{domain}.lock")
        if fd is not None:
            _held[str(folder), domain] = fd
            return domain
    raise NoFreeDomain(f"every ROS domain {first}..{last} is held by another process (lock files in {folder})")


def process_domain() -> int:
    """This process's private domain: the first it holds, else one reserved now (as the pid-based
    choice did, every call in one process gives the same domain, and none is taken twice)."""
    global _private
    if _private is None:
        _private = reserve_domain()
    return _private


def release_domain(domain: int, lock_dir: Path | str | None = None) -> None:
    """Give back a domain :func:`reserve_domain` returned for ``lock_dir`` (no-op if this
    process does not hold it)."""
    fd = _held.pop((str(Path(lock_dir) if lock_dir is not None else LOCK_DIR), domain), None)
    if fd is not None:
        os.close(fd)
