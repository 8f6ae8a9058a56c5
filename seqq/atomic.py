"""Atomic file writes: a path holds either its old bytes or all of the new ones, never a part."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write", "is_temp_file", "reason"]

#: Temporary files are named ``.<name>.<random>.tmp`` in the target's folder.
TEMP_SUFFIX = ".tmp"


def atomic_write(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` so that ``path`` holds either the old or the new bytes.

    The bytes go to a temporary file in the same folder (created if missing), which is
    flushed, fsynced and renamed over ``path`` (``os.replace``); the folder is then fsynced
    where the system allows it. On any failure, a full disk included, the temporary file is
    removed and the error is raised again, so the folder is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMP_SUFFIX, dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    with contextlib.suppress(OSError):  # not every system can open a folder to sync it
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)


def is_temp_file(path: Path) -> bool:
    """True for a temporary file that :func:`atomic_write` left (only a killed process can)."""
    return path.name.startswith(".") and path.name.endswith(TEMP_SUFFIX)


def reason(exc: BaseException) -> str:
    """Why a file could not be read or written, for a one-line message.

    An :class:`OSError`'s own words (``"Permission denied"``), without the errno and the path
    that the message names already; any other error's text (a decoding error's, say).
    """
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc)
