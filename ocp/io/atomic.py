"""Write results so that nothing is ever half-written or silently replaced.

Every file goes to a temporary name in the same directory and is renamed over
the target in one step (``os.replace`` is atomic on POSIX).  Output
directories that already hold a run are refused unless the caller asks to
overwrite or resume.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import OcpError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def check_output_dir(path: str | os.PathLike, *, overwrite: bool = False,
                     resume: bool = False, marker: str = "metrics.json") -> Path:
    """Refuse, before any work, an output directory that already holds a run
    (``marker``) unless ``overwrite`` or ``resume`` is set.  Creates nothing."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise OcpError("exists and is not a directory; give a directory for the results",
                       source=path)
    if path.is_dir() and (path / marker).exists() and not (overwrite or resume):
        raise OcpError(f"already holds a run ({marker}); pass --overwrite to replace it "
                       "or choose another --out", source=path)
    return path


def prepare_output_dir(path: str | os.PathLike, *, overwrite: bool = False,
                       resume: bool = False, marker: str = "metrics.json") -> Path:
    """:func:`check_output_dir`, then create the directory."""
    path = check_output_dir(path, overwrite=overwrite, resume=resume, marker=marker)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OcpError(f"cannot create the results directory: {exc.strerror}", source=str(path)) from None
    if overwrite and (path / marker).exists():
        # The marker goes first: until the new run writes its own, the
        # folder reads as unfinished, never as the old run's results.
        (path / marker).unlink()
    return path
