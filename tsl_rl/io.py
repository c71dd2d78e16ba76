"""Atomic file writes: write a temporary file in the same folder, then os.replace it."""

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def atomic_write(path, write: Callable[[str], None]) -> None:
    """Call write(tmp_path) to produce the file, then rename it onto `path`: readers see either
    the old or the new file, never a partial one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    os.close(fd)
    try:
        write(tmp)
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
