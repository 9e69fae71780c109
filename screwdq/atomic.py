"""Complete-or-nothing output: one file or one whole folder appears at once, or not at all.

* :func:`write_atomic` writes a file through a temporary file in the same folder and a
  rename, so a reader never sees a half-written file;
* :func:`atomic_folder` builds a folder in a temporary sibling ``.tmp-<name>-XXXX`` and
  renames it into place when the block ends without an exception; an existing folder of
  the same name is renamed aside, the new one renamed in, the old one deleted.  A kill
  leaves either the old folder or the new one (plus, at worst, a ``.tmp-``/``.old-``
  sibling), never a mixture.

Failures to create anything are :class:`~screwdq.errors.InputError` (CLI exit 2).
Used by every layer (code generation, experiments, the CLI); imports nothing of screwdq
but the error type.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager

from screwdq.errors import InputError


def _cannot(what: str, path: str, exc: OSError) -> InputError:
    return InputError(f"cannot write {what} {path}: {exc.strerror or exc}")


def write_atomic(path: str, data: bytes | str, what: str = "file") -> str:
    """Write ``data`` (bytes, or text as UTF-8) to ``path`` via a temporary file and a rename.

    The file gets mode 0644 (less the umask of no one: generated files are meant to be
    read by everyone).  Returns ``path``.
    """
    if isinstance(data, str):
        data = data.encode("utf-8")
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise InputError(f"{what} {path} is a folder, not a file")
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-")
    except OSError as exc:
        raise _cannot(what, path, exc) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _cannot(what, path, exc) from None
        raise
    return path


def check_replaceable(path: str, what: str = "output folder", marker: str | None = None) -> None:
    """InputError unless ``path`` is absent, an empty folder, or a folder holding ``marker``.

    Guards :func:`atomic_folder` against replacing (deleting) a folder that is not a
    previous output, e.g. ``--out ~``.
    """
    if not os.path.lexists(path):
        return
    if os.path.islink(path) or not os.path.isdir(path):
        raise InputError(f"{what} {path} exists and is not a folder")
    if marker is None:
        return
    try:
        entries = os.listdir(path)
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot list it ({exc.strerror or exc})") from None
    if entries and marker not in entries:
        raise InputError(f"{what} {path} exists and is not a previous output (no {marker}); "
                         "refusing to replace it: choose another folder or remove it")


@contextmanager
def atomic_folder(path: str, what: str = "output folder", marker: str | None = None):
    """Context manager: yields a fresh temporary folder; on success it becomes ``path``.

    ``marker``: a file name an existing ``path`` must contain to be replaced (see
    :func:`check_replaceable`).  On an exception the temporary folder is deleted and
    ``path`` is untouched.

    >>> import os, tempfile
    >>> root = tempfile.mkdtemp()
    >>> with atomic_folder(os.path.join(root, "out")) as tmp:
    ...     _ = write_atomic(os.path.join(tmp, "a.txt"), "1")
    >>> sorted(os.listdir(root)), open(os.path.join(root, "out", "a.txt")).read()
    (['out'], '1')
    """
    final = os.path.abspath(path)
    parent, name = os.path.split(final)
    check_replaceable(final, what, marker)
    try:
        os.makedirs(parent, exist_ok=True)
        tmp = tempfile.mkdtemp(dir=parent, prefix=f".tmp-{name}-")
    except OSError as exc:
        raise _cannot(what, path, exc) from None
    try:
        yield tmp
        os.chmod(tmp, 0o755)
        _swap_in(tmp, final)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            raise _cannot(what, path, exc) from None
        raise


def _swap_in(tmp: str, final: str) -> None:
    """Rename ``tmp`` to ``final``; an existing ``final`` is renamed aside first, then deleted."""
    if not os.path.lexists(final):
        os.rename(tmp, final)
        return
    parent, name = os.path.split(final)
    old = tempfile.mkdtemp(dir=parent, prefix=f".old-{name}-")
    os.rmdir(old)  # a unique free name: rename() needs the target absent (or an empty folder)
    os.rename(final, old)
    try:
        os.rename(tmp, final)
    except BaseException:
        os.rename(old, final)
        raise
    shutil.rmtree(old, ignore_errors=True)
