"""The one file writer: write to a temporary file in the same folder, then rename.

A reader never sees a half-written file, and a failure leaves the previous file untouched.
``durable=False`` writes straight to the path instead, for a file inside a staging folder that
is itself moved into place only when complete (``catr-fab build``): the folder is the atomic
unit there, and an fsync per file would only cost time.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_bytes", "write_chunks", "write_text", "UMASK"]

#: The process umask, read once at import: ``os.umask`` can only be read by setting it, which
#: is process-wide and would race with threads that create files meanwhile.
UMASK = os.umask(0)
os.umask(UMASK)


def write_chunks(path: str | Path, chunks, durable: bool = True) -> Path:
    """Write the byte strings ``chunks`` to ``path`` atomically, without joining them in memory.

    A same-folder temporary file (the ordinary file mode: 0666 minus the umask), fsynced, then
    ``os.replace``; on any failure the temporary file is removed and ``path`` is untouched.
    ``durable=False``: straight to ``path`` (see the module docstring).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not durable:
        with open(path, "wb") as fh:
            for chunk in chunks:
                fh.write(chunk)
        return path
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp creates 0600; the result should be an ordinary file (0666 minus the umask).
        os.chmod(tmp, 0o666 & ~UMASK)
        with os.fdopen(fd, "wb") as fh:
            for chunk in chunks:
                fh.write(chunk)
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


def write_bytes(path: str | Path, data: bytes, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically (same-folder temporary file + ``os.replace``)."""
    return write_chunks(path, (data,), durable)


def write_text(path: str | Path, text: str, durable: bool = True) -> Path:
    """Write UTF-8 ``text`` atomically; newlines are written as ``\\n`` on every platform."""
    return write_bytes(path, text.encode("utf-8"), durable)
