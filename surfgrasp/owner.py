"""Which process owns a temporary file or an MLflow run, and whether that process still lives.

A killed stage (SIGKILL, power loss) runs no clean-up code, so what it leaves behind names
its owner: host, pid and the pid's start time (a later process may reuse the pid). The next
start of the stage removes only leftovers whose owner is provably dead on this host; an
owner on another host (a cluster sharing a file system or a tracking server) is left alone.

On Linux the start time is the kernel's own record, in clock ticks since boot (field 22 of
``/proc/<pid>/stat``). A start time in seconds since the epoch is derived from the boot time
that the kernel reports in whole seconds, and that figure moves whenever the wall clock is
stepped (NTP, a virtual machine resumed): a second read of the same process's start could
then differ by a second, judge a live owner dead, or split one ``dvc repro`` into two
pipeline runs. Elsewhere psutil's epoch start time, rounded to seconds, is used.
"""

from __future__ import annotations

import os
import re
import socket
import sys
from dataclasses import dataclass
from pathlib import Path

_TOKEN = re.compile(r"^pid(?P<pid>\d+)-(?P<start>\d+)@(?P<host>[A-Za-z0-9-]+)$")
_LINUX = sys.platform.startswith("linux")
_START_TOLERANCE = 0 if _LINUX else 1  # ticks are exact; epoch seconds were rounded


def hostname() -> str:
    """This host's name, reduced to letters, digits and '-' so it fits file names."""
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:48] or "localhost"


@dataclass(frozen=True)
class Owner:
    host: str
    pid: int
    start: int  # the process's start: clock ticks since boot (Linux), else epoch seconds

    @classmethod
    def current(cls) -> Owner:
        """This process (looked up by pid: a forked worker is an owner of its own)."""
        pid = os.getpid()
        if pid not in _CURRENT:
            _CURRENT[pid] = cls(hostname(), pid, start_time(pid) or 0)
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
        start = start_time(self.pid)
        # A reused pid started later.
        return start is not None and abs(start - self.start) <= _START_TOLERANCE


_CURRENT: dict[int, Owner] = {}


def start_time(pid: int) -> int | None:
    """The start of a live process (see the module docstring for the unit); None if it is gone."""
    if _LINUX:
        return _proc_start_ticks(pid)
    import psutil

    try:
        proc = psutil.Process(pid)
        if proc.status() == psutil.STATUS_ZOMBIE:  # dead, only not yet reaped by its parent
            return None
        return int(proc.create_time())
    except (psutil.Error, OSError):
        return None


def _proc_start_ticks(pid: int) -> int | None:
    """Field 22 (starttime) of /proc/<pid>/stat; None for a missing or zombie process."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    # "pid (comm) state ppid ...": comm may hold spaces and parentheses, so split after the last ')'
    fields = stat[stat.rfind(")") + 2 :].split()
    if len(fields) < 20 or fields[0] in ("Z", "X"):  # dead (Z: not yet reaped by its parent)
        return None
    return int(fields[19])
