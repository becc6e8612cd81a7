"""Which process owns a temporary file or an MLflow run, and whether that process still lives.

A killed stage (SIGKILL, power loss) runs no clean-up code, so what it leaves behind names
its owner: host, pid and the pid's start time (a later process may reuse the pid). The next
start of the stage removes only leftovers whose owner is provably dead on this host; an
owner on another host (a cluster sharing a file system or a tracking server) is left alone.
"""

from __future__ import annotations

import os
import re
import socket
from dataclasses import dataclass

_TOKEN = re.compile(r"^pid(?P<pid>\d+)-(?P<start>\d+)@(?P<host>[A-Za-z0-9-]+)$")


def hostname() -> str:
    """This host's name, reduced to letters, digits and '-' so it fits file names."""
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:48] or "localhost"


@dataclass(frozen=True)
class Owner:
    host: str
    pid: int
    start: int  # the process's start time, whole seconds since the epoch

    @classmethod
    def current(cls) -> Owner:
        """This process (looked up by pid: a forked worker is an owner of its own)."""
        pid = os.getpid()
        if pid not in _CURRENT:
            _CURRENT[pid] = cls(hostname(), pid, _start_time(pid) or 0)
        return _CURRENT[pid]

    @property
    def token(self) -> str:
        """``pid<pid>-<start>@<host>``: the form file names carry."""
        return f"pid{self.pid}-{self.start}@{self.host}"

    @classmethod
    def parse(cls, token: str) -> Owner | None:
        m = _TOKEN.match(token)
        return cls(m["host"], int(m["pid"]), int(m["start"])) if m else None

    def alive(self) -> bool | None:
        """True or False on this host; None when the owner ran on another host (unknown)."""
        if self.host != hostname():
            return None
        start = _start_time(self.pid)
        # Start times are rounded to seconds when recorded; a reused pid started later.
        return start is not None and abs(start - self.start) <= 1


_CURRENT: dict[int, Owner] = {}


def _start_time(pid: int) -> int | None:
    import psutil

    try:
        proc = psutil.Process(pid)
        if proc.status() == psutil.STATUS_ZOMBIE:  # dead, only not yet reaped by its parent
            return None
        return int(proc.create_time())
    except (psutil.Error, OSError):
        return None
