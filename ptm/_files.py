"""Reading a path a user gave: only a regular file, decided without blocking. Opening a named pipe for
reading waits for a writer (forever, when there is none) and a device such as /dev/zero never ends, so
every path ptmsim reads is opened non-blocking, checked with fstat on the open descriptor (no window for
the path to change between the check and the read), and refused by name if it is not a regular file."""

from __future__ import annotations

import os
import stat

from ._errors import PtmError

__all__ = ["open_regular", "read_regular"]


def open_regular(path, what: str = "a file", *, error_file: str | None = None, label: str | None = None):
    """A binary file object on ``path`` if it is a regular file; else a `PtmError` that names the file
    (``error_file``, e.g. the .lp that names an image, or the path), ``label`` (what the path is to it:
    "image 'a.png' (light 1)") and the kind of file wanted, ``what`` ("give a .ptm file")."""
    name = str(error_file if error_file is not None else path)
    subject = f"{label} " if label else ""
    verb = "cannot be read" if label else "cannot read"
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except ValueError:  # an embedded NUL byte
        raise PtmError(f"{subject}{verb}: the path holds a NUL byte", file=name) from None
    except OSError as e:
        raise PtmError(f"{subject}{verb}: {e.strerror or e}", file=name) from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = ("a directory" if stat.S_ISDIR(mode) else "a named pipe" if stat.S_ISFIFO(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode)
                    else "not a regular file")
            raise PtmError(f"{subject}is {kind}, not a regular file; give {what}", file=name)
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(path, what: str = "a file", *, error_file: str | None = None, label: str | None = None) -> bytes:
    """The bytes of a regular file (see `open_regular`)."""
    with open_regular(path, what, error_file=error_file, label=label) as f:
        return f.read()
