"""Output files that are never half-written.

Every file the command line writes goes through :func:`atomic_write` (or :func:`save_figure`):
the contents are written to a temporary file in the target's folder, flushed and synced, and
renamed over the target only when complete. A failure (a full disk, a file-size limit, a
read-only folder, an interrupted run) removes the temporary file, leaves any existing file of
that name as it was, and raises an ``OSError`` that names the file and the reason.
"""

import contextlib
import errno
import itertools
import os
from typing import IO, Any, Callable, Iterator

_counter = itertools.count()


def _temp_name(path: str) -> str:
    folder, name = os.path.split(os.path.abspath(path))
    return os.path.join(folder, f".{name}.{os.getpid()}-{next(_counter)}.tmp")


def _failure(path: str, e: OSError) -> OSError:
    reason, code = (e.strerror or str(e)), e.errno
    if code == errno.EFBIG:
        reason += " (the file-size limit of this process was reached)"
    err = OSError(code, f"cannot write {path}: {reason}; nothing was written there")
    err.filename = path
    return err


def write_with(path: str, write: Callable[[str], Any]) -> str:
    """Calls ``write(temp_path)`` to fill a temporary file beside ``path``, then renames it
    over ``path``. Returns ``path``."""
    temp = _temp_name(path)
    try:
        write(temp)
        fd = os.open(temp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(temp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.remove(temp)
        if isinstance(e, OSError):
            raise _failure(path, e) from e
        raise
    return path


@contextlib.contextmanager
def atomic_write(path: str, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """``with atomic_write(path) as f: f.write(...)``: like ``open(path, mode)``, but ``path``
    appears only when the block finishes without an exception, complete."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write mode must be 'w' or 'wb', got {mode!r}")
    temp = _temp_name(path)
    try:
        with open(temp, "x" + mode[1:], **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(temp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.remove(temp)
        if isinstance(e, OSError):
            raise _failure(path, e) from e
        raise


def save_figure(fig: Any, path: str, **kwargs: Any) -> str:
    """``fig.savefig(path, ...)`` through a temporary file (the format from ``path``'s
    extension)."""
    fmt = os.path.splitext(path)[1].lstrip(".") or None
    return write_with(path, lambda temp: fig.savefig(temp, format=fmt, **kwargs))


__all__ = ["atomic_write", "save_figure", "write_with"]
