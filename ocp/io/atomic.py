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


#: The files that mark each kind of ocp result folder, for refusals that
#: name what a folder holds.
KINDS = {"manifest.json": "an `ocp run` record (manifest.json)",
         "series.json": "a repetition series (series.json)",
         "metrics.json": "a conversion result (metrics.json)"}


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
                     resume: bool = False, marker: str = "metrics.json",
                     min_free_bytes: int | None = None) -> Path:
    """Refuse, before any work, an output directory that cannot be written
    (path too long, read-only, ``min_free_bytes`` not free), that holds files
    but no run (``marker``; they are a user's) unless ``overwrite``, or that
    holds a run, unless ``overwrite`` or ``resume`` is set.  Creates nothing.
    (:class:`ocp.io.run_folder.RunFolder` does this and more for a whole run.)"""
    from .run_folder import DEFAULT_MIN_FREE_BYTES, check_path_lengths, check_writable  # run_folder imports us
    if not os.fspath(path).strip():
        raise OcpError("--out is empty; give the name of a folder for the results")
    path = Path(path)
    check_path_lengths(path)
    if path.exists() and not path.is_dir():
        raise OcpError("exists and is not a directory; give a directory for the results",
                       source=path)
    check_writable(path, DEFAULT_MIN_FREE_BYTES if min_free_bytes is None else min_free_bytes)
    if path.is_dir() and not (path / marker).exists() and not overwrite:
        # (--overwrite goes on: it is also how a run whose marker an earlier
        # --overwrite dropped is replaced; RunFolder refuses such folders always)
        others = sorted(p.name for p in path.iterdir())
        kind = next((KINDS[n] for n in others if n in KINDS and n != marker), None)
        if kind:
            raise OcpError(f"holds {kind}, not what this command writes ({marker}); choose another "
                           "--out", source=path)
        if others:
            shown = ", ".join(others[:5]) + (", …" if len(others) > 5 else "")
            raise OcpError(f"holds files but no ocp result ({shown}); they are never replaced: "
                           "choose another --out", source=path)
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
