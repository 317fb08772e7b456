"""One sweep at a time in an output folder (``.sweep.lock``), and its run settings (``sweep.json``)."""

from __future__ import annotations

import json
import os
import time
from typing import Any

from ..errors import InputError
from .spec import Sweep
from .store import _write_atomic

STATE = "sweep.json"
LOCK = ".sweep.lock"
STARTING = 10.0  # seconds: a lock file without a process id younger than this belongs to a sweep starting up


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class _Lock:
    """``outdir/.sweep.lock``: one sweep at a time in an output folder (stale locks are taken over).

    The lock appears with its process id already in it: the id is written to a file of
    its own and hard-linked to the lock's name, which fails if the lock exists.  Where a
    file system has no hard links the lock is created exclusively and the id written
    after; a lock without an id younger than ``STARTING`` seconds is then taken as a
    sweep starting up, not as stale.
    """

    def __init__(self, outdir: str):
        self.path = os.path.join(outdir, LOCK)
        self.held = False

    def _create(self) -> bool:
        """Create the lock holding this process's id; ``False`` if it exists."""
        own = f"{self.path}.{os.getpid()}"
        with open(own, "w") as handle:
            handle.write(str(os.getpid()))
        try:
            os.link(own, self.path)
            return True
        except FileExistsError:
            return False
        except OSError:  # no hard links here
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                return False
            with os.fdopen(fd, "w") as handle:
                handle.write(str(os.getpid()))
            return True
        finally:
            os.unlink(own)

    def __enter__(self) -> "_Lock":
        folder = os.path.dirname(self.path)
        for _ in range(2):
            if self._create():
                self.held = True
                return self
            try:
                with open(self.path) as handle:
                    pid = int(handle.read().strip() or 0)
                age = time.time() - os.path.getmtime(self.path)
            except FileNotFoundError:
                continue  # released meanwhile
            except (OSError, ValueError):
                pid, age = 0, 0.0
            if pid and pid != os.getpid() and _pid_alive(pid):
                raise InputError(f"another sweep (process {pid}) is running in --outdir {folder!r}; wait for it "
                                 "or use another folder")
            if not pid and age < STARTING:
                raise InputError(f"another sweep is starting in --outdir {folder!r}; wait for it or use another "
                                 "folder")
            try:
                os.unlink(self.path)  # stale
            except FileNotFoundError:
                pass
        raise InputError(f"cannot take the lock {self.path!r}")

    def __exit__(self, *exc: Any) -> None:
        if self.held:
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass


def _check_state(sweep: Sweep, outdir: str) -> None:
    path = os.path.join(outdir, STATE)
    state = {"format": "wrinkle_casadi.sweep/1", "run": sweep.fingerprint()}
    if os.path.exists(path):
        try:
            with open(path) as handle:
                stored = json.load(handle)
        except (OSError, json.JSONDecodeError):
            stored = None
        old, new = (stored or {}).get("run", {}), state["run"]
        # a setting missing from the stored file is one it had at its default, None
        changed = ", ".join(f"{k} {old.get(k)!r} -> {new.get(k)!r}" for k in sorted(set(old) | set(new))
                            if old.get(k) != new.get(k))
        if stored is not None and changed:
            raise InputError(f"--outdir {outdir!r} holds a sweep with other [run] settings ({changed}); "
                             "use another --outdir")
    _write_atomic(path, json.dumps(state, indent=1) + "\n")
