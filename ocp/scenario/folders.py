"""Which folders a scenario's runs may be written into, and replaced.

A run goes to a new or empty folder, or replaces ocp's own run there
(``--force``, or ``--resume`` of one left unfinished) — never a folder of the
user's, nor files the user has put into a run's folder; a sweep likewise
writes only into its own folder (the one whose ``sweep.json`` ocp wrote).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ..errors import OcpError
from ..io import run_folder
from ..study.manifest import MANIFEST, read_manifest
from ..study.record import MARKER
from .baseline import is_baseline_folder


def check_out(out: Path, *, sweep: bool) -> None:
    """``out`` may take the run (or the sweep's runs): not a symbolic link
    (runs are committed by renaming folders: the link would be replaced by a
    folder, and the run it points to left behind); the folder a run is
    staged in and renamed into place (``out``'s parent), and a sweep's own
    folder, take files (probed, with room); a sweep's folder is its own."""
    if out.is_symlink():
        raise OcpError(f"is a symbolic link (to {os.path.realpath(out)}); give the folder itself as --out",
                       source=out)
    run_folder.check_writable(out)
    if sweep:
        run_folder.check_writable(out / "run")
        check_sweep_folder(out)


def runs_not_in(out: Path, labels) -> list[str]:
    """The run folders in a sweep's folder ``out`` of values no longer in it
    (kept: nothing a run wrote is deleted); its baseline is not one."""
    if not out.is_dir():
        return []
    return sorted(p.name for p in out.iterdir() if p.is_dir() and p.name not in labels
                  and not is_baseline_folder(p.name) and is_ours(p))


def check_sweep_folder(out: Path) -> None:
    """A sweep writes into a new or empty folder, or into its own: one whose
    sweep.json ocp wrote — never into a run's folder or a folder of the
    user's (where it would replace their sweep.json)."""
    if not out.exists():
        return
    if not out.is_dir():
        raise OcpError("exists and is not a folder; give a folder for the sweep's runs", source=out)
    if is_ours(out):
        raise OcpError("holds a single run (manifest.json); a sweep needs a folder of its own: "
                       "choose another --out", source=out)
    if not any(out.iterdir()):
        return
    try:
        record = json.loads((out / "sweep.json").read_text())
    except (OSError, ValueError):
        record = None
    if not (isinstance(record, dict) and {"scenario", "sweep", "runs"} <= set(record)):
        raise OcpError("holds files that are not an ocp sweep (no sweep.json of ocp's); choose "
                       "another --out (nothing a user wrote is overwritten)", source=out)


def is_finished(folder: Path) -> bool:
    return (folder / MARKER).is_file()


def is_ours(folder: Path) -> bool:
    return (folder / MANIFEST).is_file()


def run_files(folder: Path) -> list[str]:
    """Every file and folder under ``folder``, relative to it (a folder with
    a trailing '/'), not following symbolic links: what a manifest lists."""
    out = []
    for root, dirs, files in os.walk(folder):
        rel = Path(root).relative_to(folder)
        out += [f"{(rel / d).as_posix()}/" for d in dirs] + [(rel / f).as_posix() for f in files]
    return sorted(out)


def added_files(target: Path) -> list[str]:
    """What lies in ocp's run folder ``target`` that the run did not write
    (its manifest lists its files; a run from before that lists nothing).
    A folder the run did not write is shown whole, not file by file."""
    listed = (read_manifest(target) or {}).get("files")
    if not isinstance(listed, list):
        return []
    listed = set(listed)
    extra = [f for f in run_files(target) if f not in listed and f.rstrip("/") not in listed]
    return [f for f in extra if not any(f != d and f.startswith(d) for d in extra if d.endswith("/"))]


def replaceable(target: Path) -> str:
    """"run", when ocp may replace its own run in ``target``: not when a
    user has put files of theirs in it, which a replacement would delete."""
    added = added_files(target)
    if added:
        shown = ", ".join(added[:5]) + (f" and {len(added) - 5} more" if len(added) > 5 else "")
        raise OcpError(f"holds files the run did not write ({shown}); running it again would "
                       "delete them: move them out, or choose another --out", source=target)
    return "run"
