"""Atomic file writes (write a temporary file in the same folder, then os.replace it) and the
run-directory lock."""

import os
import socket
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path

TEMP_SUFFIX = ".tmp"  # atomic_write's temporary files: .<name>.<random>.tmp beside the target


def remove_stale_temps(folder) -> list[Path]:
    """Delete atomic_write's temporary files in `folder` (left by a writer killed mid-write; call it
    only while holding the folder, e.g. under RunDirLock) and those of checkpoint writes made before
    TEMP_SUFFIX (.iter_*.pt.<random>). Returns what was deleted."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    gone = [p for p in folder.glob(f".*{TEMP_SUFFIX}") if p.is_file()]
    gone += [p for p in folder.glob(".iter_*.pt.*") if p.is_file() and p not in gone]
    for p in gone:
        p.unlink(missing_ok=True)
    return gone


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path, write: Callable[[str], None]) -> None:
    """Call write(tmp_path) to produce the file, then rename it onto `path`: readers see either
    the old or the new file, never a partial one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=TEMP_SUFFIX)
    os.close(fd)
    try:
        write(tmp)
        # mkstemp creates 0600; give the file the mode an ordinary open() would (0666 & ~umask)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path, data: bytes) -> None:
    """Atomically write `data` to `path` (fsynced)."""

    def _write(tmp):
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())

    atomic_write(path, _write)


def atomic_write_text(path, text: str) -> None:
    """Atomically write `text` (UTF-8) to `path` (fsynced)."""
    atomic_write_bytes(path, text.encode())


class RunDirLocked(RuntimeError):
    """Another live process holds the run directory."""


class RunDirLock:
    """`<run_dir>/.lock` holding "host pid" for the life of a run: a second run into the same
    directory is refused while the first lives. A lock left by a process that is gone (same
    host) is taken over with a warning; one from another host is refused (its process cannot be
    checked from here: delete the file if that run is over)."""

    def __init__(self, run_dir):
        self.path = Path(run_dir) / ".lock"
        self.me = f"{socket.gethostname()} {os.getpid()}"

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                self._check_holder()
                continue
            with os.fdopen(fd, "w") as f:
                f.write(self.me)
            return self
        raise RunDirLocked(f"could not take the lock {self.path}")

    def _check_holder(self) -> None:
        try:
            host, pid = self.path.read_text().split()
            pid = int(pid)
        except (OSError, ValueError):  # vanished or torn meanwhile: retry
            self.path.unlink(missing_ok=True)
            return
        if host != socket.gethostname():
            raise RunDirLocked(f"{self.path.parent} is locked by pid {pid} on host {host!r}; if that run is over, "
                               f"delete {self.path}")
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            warnings.warn(f"{self.path}: taking over the lock of pid {pid}, which is gone", RuntimeWarning,
                          stacklevel=3)
            self.path.unlink(missing_ok=True)
            return
        except PermissionError:  # alive, another user's
            pass
        raise RunDirLocked(f"{self.path.parent} is in use by a live run (pid {pid} on this host): two runs in one "
                           f"directory would interleave their metrics and checkpoints; use another run dir")

    def __exit__(self, *exc):
        try:
            if self.path.read_text() == self.me:
                self.path.unlink()
        except OSError:
            pass
        return False
