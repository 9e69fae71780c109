"""Complete-or-nothing output: one file or one whole folder appears at once, or not at all.

* :func:`write_atomic` writes a file through a temporary file in the same folder and a
  rename, so a reader never sees a half-written file;
* :func:`atomic_folder` builds a folder in a temporary sibling ``.tmp-<name>-XXXX`` and
  renames it into place when the block ends without an exception; an existing folder of
  the same name is renamed aside, the new one renamed in, the old one deleted.  A kill
  leaves either the old folder or the new one (plus, at worst, a ``.tmp-``/``.old-``
  sibling), never a mixture;
* :func:`write_folder_set` writes several sibling folders (``generate``'s ``<robot>_<arm>/``
  and ``<robot>_dual/``) as one set: under an exclusive lock (``flock`` on the parent
  folder: concurrent writers take turns), every folder is written completely under a
  temporary name first, then all are swapped in together — a new output folder as one
  rename, an existing one through a journal (``.screwdq-swap.json``) that the next writer
  completes if the swap was killed halfway.  Ctrl-C during the swap is held until it ends.

Failures to create anything are :class:`~screwdq.errors.InputError` (CLI exit 2).
Used by every layer (code generation, experiments, the CLI); imports nothing of screwdq
but the error type.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import sys
import tempfile
import threading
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


#: The journal of a swap in progress inside an output folder (see :func:`write_folder_set`).
JOURNAL = ".screwdq-swap.json"


@contextmanager
def signals_held():
    """Hold SIGINT/SIGTERM until the block ends (then the first one is acted on as usual).

    Only in the main thread (where Python runs signal handlers); elsewhere a no-op.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got = []
    wanted = [signal.SIGINT, signal.SIGTERM]
    old = {s: signal.getsignal(s) for s in wanted}
    for s in wanted:
        signal.signal(s, lambda num, frame: got.append(num))
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        if got:
            os.kill(os.getpid(), got[0])   # now, with the previous handler in place


@contextmanager
def folder_lock(folder: str, what: str = "output folder"):
    """Exclusive ``flock`` on the folder ``folder`` (it must exist) for the block.

    A second writer waits (saying so on stderr) until the first one is done.
    """
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise _cannot(what, folder, exc) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print(f"waiting for another screwdq writing into {folder} …", file=sys.stderr, flush=True)
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)          # releases the lock


def _write_tree(folder: str, files: dict) -> None:
    os.makedirs(folder, exist_ok=True)
    os.chmod(folder, 0o755)
    for fname, data in sorted(files.items()):
        write_atomic(os.path.join(folder, fname), data)


def complete_swap(out: str) -> None:
    """Finish a folder-set swap that was killed halfway (its journal is in ``out``): roll forward.

    Called by :func:`write_folder_set` under the lock before it writes.
    """
    path = os.path.join(out, JOURNAL)
    if not os.path.lexists(path):
        return
    try:
        with open(path, encoding="utf-8") as fh:
            swaps = json.load(fh)["swaps"]
    except (OSError, ValueError, KeyError, TypeError):
        swaps = []
    for tmp, final, old in swaps:
        tmp, final, old = (os.path.join(out, x) for x in (tmp, final, old))
        if os.path.isdir(tmp):
            if os.path.lexists(final) and not os.path.lexists(old):
                os.rename(final, old)
            elif os.path.lexists(final):
                shutil.rmtree(final)
            os.rename(tmp, final)
    os.unlink(path)
    for _, _, old in swaps:
        shutil.rmtree(os.path.join(out, old), ignore_errors=True)


def write_folder_set(out: str, folders: dict, what: str = "generated folder", marker: str | None = None) -> list[str]:
    """Write ``out/<name>/<file>`` for every ``{name: {file: bytes}}`` of ``folders`` as one set.

    Either every folder of the set is the new one or (on an error, Ctrl-C, a kill before the
    swap) every folder is as before; nothing else in ``out`` is touched.  Existing folders are
    replaced only when they hold ``marker`` (:func:`check_replaceable`).  Returns the paths.
    """
    final = os.path.abspath(out)
    parent = os.path.dirname(final)
    created = []                     # ancestors made here: removed again on failure
    p = parent
    while not os.path.exists(p):
        created.append(p)
        p = os.path.dirname(p)
    staged = []
    try:
        try:
            os.makedirs(parent, exist_ok=True)
        except OSError as exc:
            raise _cannot(what, out, exc) from None
        with folder_lock(parent, what):
            if os.path.isdir(final):
                complete_swap(final)
            for name in folders:
                check_replaceable(os.path.join(final, name), what, marker)
            try:
                if not os.path.lexists(final):        # a new output folder: one rename
                    stage = tempfile.mkdtemp(dir=parent, prefix=f".tmp-{os.path.basename(final)}-")
                    staged.append(stage)
                    for name, files in folders.items():
                        _write_tree(os.path.join(stage, name), files)
                    os.chmod(stage, 0o755)
                    with signals_held():
                        os.rename(stage, final)
                        staged.clear()
                else:
                    if not os.path.isdir(final):
                        raise InputError(f"{what} {out} exists and is not a folder")
                    swaps = []
                    for name, files in folders.items():
                        tmp = tempfile.mkdtemp(dir=final, prefix=f".tmp-{name}-")
                        staged.append(tmp)
                        _write_tree(tmp, files)
                        old = tempfile.mkdtemp(dir=final, prefix=f".old-{name}-")
                        os.rmdir(old)      # a free name for rename()
                        swaps.append((os.path.basename(tmp), name, os.path.basename(old)))
                    with signals_held():
                        write_atomic(os.path.join(final, JOURNAL), json.dumps({"swaps": swaps}))
                        staged.clear()     # from here on the journal owns them
                        complete_swap(final)
            except OSError as exc:
                raise _cannot(what, out, exc) from None
    except BaseException:
        for s in staged:
            shutil.rmtree(s, ignore_errors=True)
        for c in created:               # innermost first
            try:
                os.rmdir(c)
            except OSError:
                break
        raise
    return [os.path.join(final, name) for name in folders]
