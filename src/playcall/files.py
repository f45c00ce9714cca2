"""Files written so that a reader never sees half of one.

Every output playcall writes (controllers, generated code, pictures, the demo's files,
specifications with ``-o``) goes through :func:`atomic_file`: the bytes go to a temporary
file beside the target, which is renamed over the target only once it is complete, so a
full disk, an interrupt or a crash leaves either the old file or the new one, and never
a temporary file behind. Errors are the ``OSError`` of the operation; the command line
turns them into messages that name the path.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

__all__ = ["atomic_file", "write_atomic"]


@contextlib.contextmanager
def atomic_file(path: str | Path, *, mode: int = 0o644) -> Iterator[BinaryIO]:
    """A binary file to write ``path``'s new contents to; it replaces ``path`` when the
    ``with`` block ends without an exception (the folder is created if needed), and is
    removed otherwise. ``mode``: the new file's permissions (a temporary file is private
    until then)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            yield handle
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text is written as UTF-8) to ``path`` with :func:`atomic_file`."""
    payload = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_file(path) as handle:
        handle.write(payload)
    return Path(path)
