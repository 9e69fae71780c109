"""Reading an input file without trusting it: a regular file, of bounded size, never blocking.

Every file a command reads (robot files, screw tables, URDFs) goes through
:func:`read_input`: the path is opened non-blocking (a FIFO named as ``--model`` would
otherwise wait forever for a writer), must be a regular file (not a FIFO, device,
socket or folder) and at most ``max_bytes`` long.  Failures are one
:class:`~screwdq.errors.InputError` line naming the kind of file and the path.
"""
from __future__ import annotations

import os
import stat

from screwdq.errors import InputError

#: Largest URDF read (the largest of example-robot-data is ~0.2 MB).
MAX_URDF_BYTES = 8 * 1024 * 1024


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


def check_regular(path: str, what: str) -> None:
    """InputError unless ``path`` exists and is a regular file (``stat``, opens nothing).

    >>> check_regular("/", "robot file")
    Traceback (most recent call last):
    ...
    screwdq.errors.InputError: robot file / is a folder, not a regular file
    """
    try:
        st = os.stat(path)
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{what} {path} is {_kind(st.st_mode)}, not a regular file")


def read_input(path: str, what: str, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` (else InputError).

    Opened with ``O_NONBLOCK``, so a FIFO is refused at once instead of waiting for a writer.
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{what} {path} is {_kind(st.st_mode)}, not a regular file")
        if st.st_size > max_bytes:
            raise InputError(f"{what} {path} is larger than {_size(max_bytes)} ({_size(st.st_size)}); refused")
        chunks, total = [], 0
        while True:
            b = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not b:
                break
            chunks.append(b)
            total += len(b)
            if total > max_bytes:   # grew while we read it
                raise InputError(f"{what} {path} is larger than {_size(max_bytes)}; refused")
        return b"".join(chunks)
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    finally:
        os.close(fd)


def _size(n: int) -> str:
    return f"{n / (1024 * 1024):.3g} MiB" if n >= 1024 * 1024 else f"{n} bytes"
