"""Atomic output: a file (or directory) appears whole or not at all, and never destroys what
ptmsim did not write.

Every writer in ptmsim goes through here, so that a crash, a full disk or a refused input never
leaves half a file where a user expects a result:

- the new content is built in a temporary beside the target and renamed over it at the end;
- temporaries are named ``.<target>.ptmsim-<pid>-<random>.tmp``, so a later run removes those left
  by a killed process (the pid is dead) and never touches another live run's;
- outputs get the permissions a plain write would give: a new file 0666 and a new directory 0777
  less the umask, an overwritten file keeps its mode;
- a directory output replaces an existing directory only if it is empty or a previous output of
  the same command (its ``.ptmsim-output.json`` says so), or with ``force``; never a regular file;
- a file output (`check_output`) is never an input of the same command (by path and by inode: a
  symlink or hard link to an input counts), whatever ``force`` says; it replaces an existing file only
  when that file is of the kind written (a .ptm by its magic line, a PNG by its signature, a .npy by
  its header) or empty, or with ``force``; it is never written through a symbolic link, and replaces
  the link itself only with ``force``;
- an OSError (a full disk, a read-only directory) becomes a `PtmError` naming the user's path.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import secrets
import shutil
from pathlib import Path
from typing import Iterator

import numpy as np

from ._errors import PtmError

__all__ = ["atomic_write_bytes", "atomic_path", "atomic_directory", "claim_directory", "write_png", "OUTPUT_MARKER",
           "clean_stale_temporaries", "check_output", "OUTPUT_KINDS", "refuse_inputs_inside"]

#: Written into every output directory: which command made it.
OUTPUT_MARKER = ".ptmsim-output.json"
_TAG = "ptmsim-"


#: What each kind of file output begins with (what it is called in a message, its leading bytes).
OUTPUT_KINDS = {"ptm": ("a .ptm file", (b"PTM_1.0\n", b"PTM_1.1\n", b"PTM_1.2\n", b"PTM_1.0\r\n", b"PTM_1.1\r\n",
                                        b"PTM_1.2\r\n")),
                "png": ("a PNG image", (b"\x89PNG\r\n\x1a\n",)),
                "npy": ("a .npy array", (b"\x93NUMPY",))}


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file: the same resolved path, or the same inode (a hard link)."""
    try:
        if a.resolve() == b.resolve():
            return True
        sa, sb = os.stat(a), os.stat(b)
    except (OSError, ValueError, RuntimeError):
        return False
    return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)


def check_output(target: str | os.PathLike, kind: str, inputs=(), force: bool = False) -> None:
    """Refuse, naming the file and why, a file output ``target`` of ``kind`` (`OUTPUT_KINDS`) that would
    destroy what ptmsim did not write: any of ``inputs`` (whatever ``force`` says), a symbolic link (its
    target is never written; with ``force`` the link itself is replaced), a file of another kind (unless
    ``force``), or anything that is not a regular file. Call it before the work, and writers again before
    they write."""
    target = Path(target)
    what, signatures = OUTPUT_KINDS[kind]
    for inp in inputs:
        if inp is not None and (target.exists() or target.is_symlink()) and _same_file(target, Path(inp)):
            raise PtmError(f"is an input of this command ({inp}); choose another output name", file=str(target))
    if target.is_symlink():
        if not force:
            raise PtmError(f"is a symbolic link (to {os.readlink(target)}); ptmsim does not write through it: choose "
                           "another name, or pass --force to replace the link itself", file=str(target))
        return
    if not target.exists():
        return
    if target.is_dir():
        raise PtmError("is a directory; give a file name", file=str(target))
    if not target.is_file():
        raise PtmError("exists and is not a regular file (a pipe, a device or a socket); choose another name",
                       file=str(target))
    if force:
        return
    try:
        with open(target, "rb") as f:
            head = f.read(16)
    except OSError as e:
        raise PtmError(f"exists and cannot be read to tell what it is: {e.strerror or e}", file=str(target)) from None
    if head and not any(head.startswith(sig) for sig in signatures):  # an empty file holds nothing to lose
        raise PtmError(f"exists and is not {what} (ptmsim replaces only {what} there); choose another name, or pass "
                       "--force to replace it", file=str(target))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale_temporaries(target: Path) -> None:
    """Remove temporaries for ``target`` left by ptmsim processes that no longer run."""
    prefix = f".{target.name}.{_TAG}"
    try:
        entries = list(target.parent.iterdir())
    except OSError:
        return
    for p in entries:
        if not p.name.startswith(prefix):
            continue
        pid = p.name[len(prefix):].split("-", 1)[0]
        if not pid.isdigit() or _pid_alive(int(pid)) or int(pid) == os.getpid():
            continue
        with contextlib.suppress(OSError):
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()


def _temp_name(target: Path, suffix: str) -> Path:
    return target.parent / f".{target.name}.{_TAG}{os.getpid()}-{secrets.token_hex(4)}{suffix}"


def _ours(e: OSError, tmp: Path) -> bool:
    """Whether an OSError came from writing the output: no file named, or a file in the temporary."""
    names = [n for n in (e.filename, getattr(e, "filename2", None)) if n is not None]
    return not names or any(str(n) == str(tmp) or str(n).startswith(str(tmp) + os.sep) for n in names)


def _os_error(target: Path, e: OSError) -> PtmError:
    reason = e.strerror or str(e)
    if e.errno == errno.ENOSPC:
        reason = "no space left on the device"
    return PtmError(f"cannot write it: {reason}", file=str(target))


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside `target`; rename it over `target` on success.

    The temporary file is in the same directory so the final rename is atomic on POSIX file
    systems. On any exception the temporary is removed and `target` is untouched.
    """
    target = Path(target)
    if target.is_dir():
        raise PtmError("is a directory; give a file name", file=str(target))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _os_error(target, e) from None
    clean_stale_temporaries(target)
    tmp = _temp_name(target, ".tmp")
    mode = (target.stat().st_mode & 0o7777) if target.exists() else (0o666 & ~_umask())
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        os.close(fd)
        yield tmp
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except OSError as e:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        if _ours(e, tmp):
            raise _os_error(target, e) from None
        raise
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def atomic_write_bytes(target: str | os.PathLike, data: bytes, kind: str | None = None, force: bool = False) -> None:
    """Write `data` to `target` atomically; with ``kind``, only where `check_output` allows."""
    if kind is not None:
        check_output(target, kind, force=force)
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())


def write_png(img, target: str | os.PathLike, compress_level: int = 6, force: bool = False) -> None:
    """An 8- or 16-bit image (H, W) or (H, W, 3) as a PNG file, written atomically (zlib level
    ``compress_level``, 0..9) where `check_output` allows (``force``: over a file of another kind, or a
    symbolic link itself). Through imagecodecs' PNG codec (libpng): Pillow cannot write
    16-bit RGB, and at zlib level 1 libpng encoded a 2048^2 capture image in 0.18 s where
    Pillow took 0.28 s, for the same size within 3%."""
    import imagecodecs

    check_output(target, "png", force=force)
    atomic_write_bytes(target, imagecodecs.png_encode(np.ascontiguousarray(img), level=compress_level))


def _marker(directory: Path) -> dict | None:
    try:
        m = json.loads((directory / OUTPUT_MARKER).read_text())
    except (OSError, ValueError):
        return None
    return m if isinstance(m, dict) else None


def _entries(directory: Path) -> set[str]:
    """Every file (and empty directory) below ``directory``, relative, as the marker lists them."""
    return {p.relative_to(directory).as_posix() for p in directory.rglob("*")
            if not p.is_dir() or not any(p.iterdir())} - {OUTPUT_MARKER}


def _foreign(directory: Path, kind: str) -> list[str] | None:
    """What of an existing ``directory`` ptmsim ``kind`` did not write: None when it is not a ``kind``
    output at all, else the entries its marker does not list (a marker from before the list: none)."""
    m = _marker(directory)
    if m is None or m.get("command") != kind:
        return None
    listed = m.get("files")
    return [] if not isinstance(listed, list) else sorted(_entries(directory) - set(listed))


def _refusal(target: Path, kind: str, force: bool) -> PtmError | None:
    """Why an existing directory ``target`` may not be replaced by a ``kind`` output (None: it may)."""
    if not target.is_dir() or target.is_symlink():
        return PtmError("exists and is not a directory; choose a directory name", file=str(target))
    entries = sorted(p.name for p in target.iterdir())
    if not entries or force:
        return None
    foreign = _foreign(target, kind)
    if foreign is None:
        shown = ", ".join(entries[:3]) + (", ..." if len(entries) > 3 else "")
        return PtmError(f"exists and is not an output of ptmsim {kind} (it holds {len(entries)} entries: {shown}); "
                        "choose an empty or new directory, or pass --force to replace it", file=str(target))
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        return PtmError(f"is an earlier output of ptmsim {kind} that holds {len(foreign)} files it did not write "
                        f"({shown}); move them out, or pass --force to replace the directory with them",
                        file=str(target))
    return None


def refuse_inputs_inside(target: Path, inputs) -> None:
    """A directory output that would hold (and so replace) one of the command's inputs is refused."""
    for inp in inputs:
        if inp is None:
            continue
        try:
            inside = Path(inp).resolve().is_relative_to(Path(target).resolve())
        except (OSError, ValueError, RuntimeError):
            inside = False
        if inside:
            raise PtmError(f"holds an input of this command ({inp}), which replacing it would delete; choose another "
                           "output directory", file=str(target))


_RENAME_NOREPLACE, _RENAME_EXCHANGE = 1, 2


def _renameat2(src: Path, dst: Path, flags: int) -> bool:
    """Linux's renameat2 (through libc): True when done; False where the kernel, file system or C library
    has no such call (the caller then checks and renames, which leaves a window)."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    if fn(at_fdcwd, os.fsencode(src), at_fdcwd, os.fsencode(dst), flags) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(dst))


def _swap_in(tmp: Path, target: Path, kind: str, force: bool) -> None:
    """Put the finished ``tmp`` at ``target``, judging ``target`` again at that moment: one that appeared
    during the run, or changed, is refused unless it is still what may be replaced (nothing of the
    user's is ever moved aside and deleted)."""
    if not (target.exists() or target.is_symlink()):
        try:
            if _renameat2(tmp, target, _RENAME_NOREPLACE):
                return
        except FileExistsError:
            pass  # it appeared during the run: judged below
        else:
            os.replace(tmp, target)  # no renameat2 here: the check above is the best there is
            return
    why = _refusal(target, kind, force)
    if why is not None:
        raise PtmError(f"{why.detail} (it appeared or changed during the run; nothing was written)", file=str(target))
    try:
        exchanged = _renameat2(tmp, target, _RENAME_EXCHANGE)
    except OSError:
        exchanged = False
    if not exchanged:
        old = _temp_name(target, ".old")
        os.replace(target, old)
        os.replace(tmp, target)
        shutil.rmtree(old, ignore_errors=True)
        return
    # ``tmp`` now holds what was at ``target``: deleted only if it is still what was judged replaceable
    if _refusal(tmp, kind, force) is not None:
        _renameat2(tmp, target, _RENAME_EXCHANGE)  # swapped back: the user's directory as it was
        raise PtmError("changed during the run and now holds files ptmsim did not write; nothing was written",
                       file=str(target))
    shutil.rmtree(tmp, ignore_errors=True)


@contextlib.contextmanager
def atomic_directory(target: str | os.PathLike, kind: str, force: bool = False, inputs=()) -> Iterator[Path]:
    """Yield an empty temporary directory beside `target`; swap it in on success.

    ``kind`` names the command (``report``, ``golden``, ``synth``, ``hdl``), recorded in the
    directory's `OUTPUT_MARKER` with every file it holds. An existing `target` is replaced, only
    after the new one is complete, if it is an empty directory or a previous ``kind`` output holding
    only what that output wrote, or with ``force``; otherwise nothing is written and a PtmError says
    why (naming the files a rerun would delete). The judgement is made again at the final swap
    (Linux's renameat2: no replace, or an exchange checked and undone), so a directory that
    appears or gains a user's file during the run is never replaced. A `target` that holds one of
    ``inputs`` is refused whatever ``force`` says.
    """
    target = Path(target)
    refuse_inputs_inside(target, inputs)
    if target.exists() or target.is_symlink():
        why = _refusal(target, kind, force)
        if why is not None:
            raise why
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _os_error(target, e) from None
    clean_stale_temporaries(target)
    tmp = _temp_name(target, ".tmp")
    try:
        tmp.mkdir(mode=0o777)  # the umask applies, as for any new directory
        yield tmp
        (tmp / OUTPUT_MARKER).write_text(json.dumps({"command": kind, "tool": "ptmsim",
                                                     "files": sorted(_entries(tmp))}) + "\n")
        _swap_in(tmp, target, kind, force)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        if _ours(e, tmp):
            raise _os_error(target, e) from None
        raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def claim_directory(target: str | os.PathLike, kind: str, identity: dict, force: bool = False, inputs=()) -> bool:
    """Make `target` the home of an output written piece by piece (each piece atomically), which a
    later run of the same job resumes. ``identity`` (JSON) says what job it holds.

    Returns True when `target` already holds this job (resume), False when it starts empty. An
    existing directory is taken only if empty or a previous ``kind`` output of the same identity;
    a ``kind`` output of another identity, or anything else, is refused unless ``force``, which
    empties it first (as other outputs replace a directory with ``--force``)."""
    target = Path(target)
    refuse_inputs_inside(target, inputs)
    marker = {"command": kind, "tool": "ptmsim", "identity": identity}
    if target.exists() or target.is_symlink():
        if not target.is_dir() or target.is_symlink():
            raise PtmError("exists and is not a directory; choose a directory name", file=str(target))
        entries = [p.name for p in target.iterdir()]
        if entries:
            try:
                old = json.loads((target / OUTPUT_MARKER).read_text())
            except (OSError, ValueError):
                old = None
            ours = isinstance(old, dict) and old.get("command") == kind
            if ours and old.get("identity") == identity and not force:
                return True
            if not force:
                if ours:
                    raise PtmError(f"holds a ptmsim {kind} of another job ({json.dumps(old.get('identity'))}); "
                                   "choose another directory, or pass --force to start it over", file=str(target))
                shown = ", ".join(sorted(entries)[:3]) + (", ..." if len(entries) > 3 else "")
                raise PtmError(f"exists and is not an output of ptmsim {kind} (it holds {len(entries)} entries: "
                               f"{shown}); choose an empty or new directory, or pass --force to replace it",
                               file=str(target))
            try:
                for name in entries:
                    p = target / name
                    shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
            except OSError as e:
                raise _os_error(target, e) from None
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise _os_error(target, e) from None
    atomic_write_bytes(target / OUTPUT_MARKER, (json.dumps(marker, sort_keys=True) + "\n").encode())
    return False
