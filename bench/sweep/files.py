"""Writing files so that a reader (or a killed writer) never sees half of one, and finding the
temporary files a killed writer left."""

from __future__ import annotations

import os
import re
from pathlib import Path

#: the temporary file of :func:`write_atomic` for ``<name>``: ``.<name>.<pid>.tmp``
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.(?P<pid>\d+)\.tmp")


def write_atomic(path: Path, data: bytes | str) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` through a temporary file in the same
    folder and a rename: readers see the old file or the new one, never a truncated one. If the
    write fails (a full disk ...), the temporary file is removed and the OSError raised."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        temporary.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return path


def temporaries(folder: Path, owns) -> list[Path]:
    """The temporary files of :func:`write_atomic` in ``folder`` whose target name ``owns(name)``
    accepts (so that a user's own ``.notes.1.tmp`` is never taken for one)."""
    found = []
    for path in Path(folder).glob(".*.tmp"):
        match = _TEMPORARY.fullmatch(path.name)
        if match and owns(match["name"]) and path.is_file():
            found.append(path)
    return found
