"""A results folder: which of its files are trajbench's, and how a sweep keeps what a user has.

A folder holds results when it has any of :data:`RESULT_NAMES` (the committed reports have
``results.jsonl``, ``metadata.json`` and ``report.md`` but no store). trajbench's own files are
those names, the store's companions and, in ``trajectories/``, the files named after a run
(``<run_id>.npz`` and the CSVs ``export`` writes); nothing else in the folder is ever moved,
overwritten or deleted. ``--overwrite`` moves trajbench's files aside (:class:`Backup`) and
deletes them only once the new sweep has stored its first run; until then a failure puts them
back, and so does the next run after a killed one (:func:`recover`).
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from bench.errors import InputError
from bench.sweep.files import temporaries
from bench.sweep.results_file import METADATA_FILE, RESULTS_FILE, read_rows
from bench.sweep.store import COMPANION_SUFFIXES, FIELDS, STORE_FILE, ResultStore

REPORT_FILE = "report.md"
FIGURES_DIR = "figures"
TRAJECTORY_DIR = "trajectories"
#: what makes a folder a results folder
RESULT_NAMES = (STORE_FILE, RESULTS_FILE, METADATA_FILE, REPORT_FILE, TRAJECTORY_DIR)
#: where ``--overwrite`` keeps the previous results until the new sweep has stored a run
BACKUP_DIR = ".trajbench-overwritten"
#: files of ``trajectories/`` named after a run: its npz, and the CSVs of ``trajbench export``
_RUN_FILE = re.compile(r"[A-Za-z0-9][^/]*__[^/]+__s\d+(?:\.npz|(?:_controller)?_[0-9.e+-]+hz\.csv)")


def held_results(folder: Path) -> list[str]:
    """The names of :data:`RESULT_NAMES` present in ``folder`` (``trajectories/`` when it holds
    anything)."""
    folder = Path(folder)
    held = [name for name in RESULT_NAMES[:-1] if (folder / name).exists()]
    trajectories = folder / TRAJECTORY_DIR
    if trajectories.is_dir() and any(trajectories.iterdir()):
        held.append(f"{TRAJECTORY_DIR}/")
    return held


def own_files(folder: Path) -> list[Path]:
    """trajbench's files in ``folder`` (see the module docstring), those that exist."""
    folder = Path(folder)
    names = [STORE_FILE, *(STORE_FILE + suffix for suffix in COMPANION_SUFFIXES), RESULTS_FILE, METADATA_FILE,
             REPORT_FILE]
    files = [folder / name for name in names if (folder / name).is_file()]
    trajectories = folder / TRAJECTORY_DIR
    if trajectories.is_dir():
        files += sorted(path for path in trajectories.iterdir() if _RUN_FILE.fullmatch(path.name) and path.is_file())
    return files


def remove_temporaries(folder: Path) -> None:
    """Remove the temporary files a killed writer left (``write_atomic``'s ``.<name>.<pid>.tmp``)
    of trajbench's own files; safe under the folder's lock, which no other writer holds."""
    folder = Path(folder)
    ours = {RESULTS_FILE, METADATA_FILE, REPORT_FILE}
    for path in temporaries(folder, ours.__contains__) + temporaries(folder / TRAJECTORY_DIR, _RUN_FILE.fullmatch):
        path.unlink(missing_ok=True)


def check_export(folder: Path, store_rows: list[dict]) -> None:
    """Refuse a ``results.jsonl`` that the store's rows do not contain unchanged (exporting the
    store over it would lose runs).

    Raises
    ------
    InputError
        naming both files, when results.jsonl is unreadable or holds a run the store lacks or
        holds differently.
    """
    folder = Path(folder)
    if not (folder / RESULTS_FILE).is_file():
        return
    hint = "move one of them away (trajbench keeps both)"
    try:
        exported = read_rows(folder)
    except InputError as error:
        raise InputError(f"{folder / RESULTS_FILE} cannot be read ({error}) but {folder / STORE_FILE} holds "
                         f"{len(store_rows)} runs: {hint}") from None
    stored = {row["run_id"]: _fields(row) for row in store_rows}
    foreign = [row["run_id"] for row in exported if stored.get(row["run_id"]) != _fields(row)]
    if foreign:
        raise InputError(f"{folder / RESULTS_FILE} holds {len(foreign)} run(s) that {folder / STORE_FILE} lacks or "
                         f"holds differently (e.g. {foreign[0]!r}): they do not belong together; {hint}")


def export_store(folder: Path) -> None:
    """Bring ``folder/results.jsonl`` up to date with the store, if the folder has one: only
    ever adding runs (:func:`check_export`), never writing when nothing is new.

    Raises
    ------
    InputError
        naming the files, for a store that is not trajbench's or is damaged, or one that does
        not hold every run of results.jsonl.
    """
    folder = Path(folder)
    if not (folder / STORE_FILE).exists():
        return
    beside = f" (next to {folder / RESULTS_FILE}; move the store away to report from results.jsonl alone)" \
        if (folder / RESULTS_FILE).is_file() else ""
    try:
        store = ResultStore.open(folder)
    except InputError as error:
        raise InputError(f"{error}{beside}") from None
    with store:
        rows = store.rows()
        check_export(folder, rows)
        if not (folder / RESULTS_FILE).is_file() or len(read_rows(folder)) < len(rows):
            store.export(folder)


def _fields(row: dict) -> dict:
    """A row with every field of the store, None where it has none (an older row has no robot)."""
    return {name: row.get(name) for name in FIELDS}


class Backup:
    """Where ``--overwrite`` keeps trajbench's previous files of ``folder`` (see
    :meth:`move_aside`) until :meth:`discard` deletes them (the new sweep has stored a run) or
    :meth:`restore` deletes the new sweep's own files and puts them back."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / BACKUP_DIR
        self.done = False

    @classmethod
    def move_aside(cls, folder: Path, files: list[Path]) -> "Backup":
        """Move ``files`` (inside ``folder``) into ``folder/.trajbench-overwritten/``."""
        backup = cls(folder)
        backup.path.mkdir()
        for file in files:
            target = backup.path / file.relative_to(backup.folder)
            target.parent.mkdir(parents=True, exist_ok=True)
            file.rename(target)
        return backup

    def discard(self) -> None:
        if not self.done:
            shutil.rmtree(self.path)
            self.done = True

    def restore(self) -> None:
        if self.done:
            return
        for file in own_files(self.folder):
            file.unlink()
        for file in sorted(path for path in self.path.rglob("*") if path.is_file()):
            target = self.folder / file.relative_to(self.path)
            target.parent.mkdir(parents=True, exist_ok=True)
            file.rename(target)
        shutil.rmtree(self.path)
        self.done = True


def recover(folder: Path) -> None:
    """Finish an ``--overwrite`` that was killed: keep the new results if their store holds a
    run, else put the previous ones back."""
    backup = Backup(folder)
    if not backup.path.is_dir():
        return
    stored = 0
    if (backup.folder / STORE_FILE).is_file():
        with ResultStore.open(backup.folder) as store:
            stored = store.count()
    if stored:
        backup.discard()
    else:
        backup.restore()


__all__ = ["BACKUP_DIR", "Backup", "FIGURES_DIR", "REPORT_FILE", "RESULT_NAMES", "TRAJECTORY_DIR", "check_export",
           "export_store", "held_results", "own_files", "recover", "remove_temporaries"]
