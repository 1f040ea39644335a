"""Host-wide locks on ROS domain ids, so that two cableloop suites on one host never share a
domain by accident (two suites in one domain hear each other's set-points and states: the
drivers reject the other mechanism's joints and the run ends in a timeout that names neither).

One lock file per domain id in the temporary directory, held with ``flock`` for as long as its
owner lives (the kernel releases it when the process dies, even by SIGKILL), holding the owner's
pid for the message. :class:`cableloop_ros.suite.DomainLease` hands out free ids from these
files; :func:`claim_domain` takes one given id or explains who has it.
"""
from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path
from typing import IO

_claims: dict[int, IO[str]] = {}


def domain_lock_path(domain: int) -> Path:
    """The lock file of ROS domain ``domain`` on this host."""
    return Path(tempfile.gettempdir()) / f"cableloop-ros-domain-{domain}.lock"


def try_lock(domain: int) -> IO[str] | None:
    """Lock domain ``domain`` for this process: the open lock file (closing it releases the
    lock), or None when another process holds it."""
    fh = open(domain_lock_path(domain), "a+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        return None
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    return fh


def holder(domain: int) -> str:
    """Who holds domain ``domain``'s lock, as far as its file says ("pid N"), for messages."""
    try:
        text = domain_lock_path(domain).read_text().strip()
    except OSError:
        return "another process"
    return f"pid {text}" if text.isdigit() else "another process"


def claim_domain(domain: int) -> str | None:
    """Hold domain ``domain`` for the rest of this process. Returns None when it is ours now
    (or already was), else a one-line reason naming the process that has it."""
    if domain in _claims:
        return None
    fh = try_lock(domain)
    if fh is None:
        return (f"ROS domain {domain} is in use by another cableloop suite on this host ({holder(domain)}); "
                "two suites in one domain drive each other's robot: give this one its own with "
                "--domain-id N or ROS_DOMAIN_ID=N")
    _claims[domain] = fh
    return None


def release_domain(domain: int) -> None:
    """Give back a domain taken with :func:`claim_domain` (it is also released at exit)."""
    fh = _claims.pop(domain, None)
    if fh is not None:
        fh.close()
