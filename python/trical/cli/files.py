"""Outputs written whole or not at all (write_all_atomic), never onto an input whatever path
names it (check_distinct), and checked writable before a long calibration (check_writable)."""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from typing import Dict, List, Optional, Tuple, Union

from .common import EXIT_INPUT, CLIError


def write_atomic(path: str, data: Union[str, bytes]) -> None:
    """Write one output (see :func:`write_all_atomic`)."""
    write_all_atomic({path: data})


def _open_descriptor(path: str) -> Optional[int]:
    """1 or 2 when path names this process's standard output or error (/dev/stdout, /dev/fd/1,
    /proc/self/fd/2, a link to them, or the file or pipe they are), else None."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    for fd in (1, 2):
        try:
            std = os.fstat(fd)
        except OSError:
            continue
        if (info.st_dev, info.st_ino) == (std.st_dev, std.st_ino) and not stat.S_ISREG(info.st_mode):
            return fd
    return None


def to_stdout(path: Optional[str]) -> bool:
    """True when the output path is standard output ('-', /dev/stdout, ...): the summary then
    goes to standard error."""
    return path == "-" or (path is not None and _open_descriptor(path) == 1)


def _write_stream(fd: int, raw: bytes) -> None:
    """raw to standard output (fd 1) or error (2), through Python's stream of it."""
    stream = sys.stdout if fd == 1 else sys.stderr
    if stream is None:
        raise CLIError(EXIT_INPUT, f"standard {'output' if fd == 1 else 'error'} is closed: nothing written")
    stream.flush()
    stream.buffer.write(raw)
    stream.flush()


def write_all_atomic(files: Dict[str, Union[str, bytes]]) -> None:
    """Write every output whole or none: each regular file goes to a temporary file in its
    folder first; then the outputs that are streams ('-' standard output, a pipe, a device such
    as /dev/stdout or /dev/full) are written; only when all of that succeeded are the temporary
    files renamed into place. A failure leaves no file changed (a stream already written to
    keeps what it received). A symbolic link keeps pointing where it did: its target is replaced,
    keeping its mode; a new file gets the umask's."""
    staged: List[Tuple[str, str]] = []
    streams: List[Tuple[str, bytes]] = []
    try:
        for given, data in files.items():
            raw = data.encode("utf-8") if isinstance(data, str) else data
            if given == "-":
                streams.append((given, raw))
                continue
            try:
                info: Optional[os.stat_result] = os.stat(given)
            except OSError:
                info = None
            if info is not None and not stat.S_ISREG(info.st_mode):
                streams.append((given, raw))
                continue
            path = os.path.realpath(given)
            folder = os.path.dirname(path)
            if not os.path.isdir(folder):
                raise CLIError(EXIT_INPUT, f"{given}: the folder {folder} does not exist")
            try:
                fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".",
                                           suffix=".tmp", dir=folder)
            except OSError as exc:
                raise CLIError(EXIT_INPUT, f"{given}: cannot write ({exc.strerror or exc})") from None
            staged.append((tmp, path))
            try:
                with os.fdopen(fd, "wb") as fh:
                    fh.write(raw)
                os.chmod(tmp, stat.S_IMODE(info.st_mode) if info is not None else 0o666 & ~_umask())
            except OSError as exc:
                raise CLIError(EXIT_INPUT, f"{given}: cannot write ({exc.strerror or exc})") from None
        for given, raw in streams:
            fd = 1 if given == "-" else _open_descriptor(given)
            try:
                if fd is not None:
                    _write_stream(fd, raw)
                else:
                    with open(given, "wb") as fh:
                        fh.write(raw)
            except BrokenPipeError:  # a reader that stopped early (| head): main() exits 0
                raise
            except OSError as exc:
                what = "standard output" if given == "-" else given
                raise CLIError(EXIT_INPUT, f"{what}: cannot write ({exc.strerror or exc})") from None
        for tmp, path in staged:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise CLIError(EXIT_INPUT, f"{path}: cannot write ({exc.strerror or exc})") from None
    finally:
        for tmp, _ in staged:
            if os.path.exists(tmp):
                try:
                    os.unlink(tmp)
                except OSError:  # pragma: no cover
                    pass


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_writable(path: Optional[str], what: str) -> None:
    """Fail before the (possibly long) calibration when an output cannot be written."""
    if path is None or path == "-":
        return
    try:
        info: Optional[os.stat_result] = os.stat(path)
    except OSError:
        info = None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise CLIError(EXIT_INPUT, f"{what} {path}: is a directory")
    if info is not None and not stat.S_ISREG(info.st_mode):  # a pipe or a device: written into
        if not os.access(path, os.W_OK):
            raise CLIError(EXIT_INPUT, f"{what} {path}: not writable")
        return
    folder = os.path.dirname(os.path.realpath(path))  # a link's target is replaced in its folder
    if not os.path.isdir(folder):
        raise CLIError(EXIT_INPUT, f"{what} {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise CLIError(EXIT_INPUT, f"{what} {path}: the folder {folder} is not writable")


def _identity(path: str, fd: int) -> Tuple[object, ...]:
    """What path names, links followed ('-': descriptor fd): ("file", device, inode) for a file or
    a pipe, ("device",) for a terminal or another device (reading from one and writing to it
    destroys nothing), ("new", its real path) for a path that does not exist yet."""
    try:
        info = os.fstat(fd) if path == "-" else os.stat(path)
    except OSError:
        return ("new", os.path.realpath(path)) if path != "-" else ("device",)
    if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode):
        return ("device",)
    return ("file", info.st_dev, info.st_ino)


def check_distinct(inputs: Dict[str, Optional[str]], outputs: Dict[str, Optional[str]]) -> None:
    """Exit 2 when an output is an input or another output, whatever path names it (a link, a
    hard link, /dev/stdin, /dev/fd/N, /proc/self/fd/N; '-' is standard input among the inputs,
    standard output among the outputs): writing it would destroy data. what -> path, None skipped."""
    seen = [(w, p, _identity(p, 0)) for w, p in inputs.items() if p is not None]
    for what, path in outputs.items():
        if path is None:
            continue
        ident = _identity(path, 1)
        for other, other_path, other_ident in seen:
            if ident == other_ident and ident != ("device",):
                shown = "(standard input)" if other_path == "-" else other_path
                raise CLIError(EXIT_INPUT, f"{what} {path} is the same file as {other} {shown}: "
                                           "it would be overwritten; give another name")
        seen.append((what, path, ident))

