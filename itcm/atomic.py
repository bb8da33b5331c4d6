"""Atomic output: write to a temporary sibling, then rename it onto the target.

A crash or an interrupt leaves either the old output or the new one, never half.
Nothing that sits at the target is ever removed unless the command claimed that
path under the output rule (`itcm.outputs.claimed`: `--overwrite` and an earlier
output of the same kind); otherwise the write is refused before it starts.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from itcm.outputs import check_replace

_RENAME_NOREPLACE, _RENAME_EXCHANGE = 1, 2  # linux/fs.h
_AT_FDCWD = -100


def _renameat2(a: Path, b: Path, flags: int) -> bool:
    """Linux renameat2(a, b, flags); False where the system does not support it.

    Python's `os` has no renameat2, hence ctypes; other systems (and old kernels or
    file systems without it) fall back to plain renames.
    """
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is None:
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), flags) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


def replace_path(new: str | Path, target: str | Path) -> None:
    """Move `new` (a file or folder) onto `target`, under the output rule.

    A target that does not exist is created by one rename. An existing one must have
    been claimed (`itcm.outputs.check_replace`, else OutputExists); it is swapped
    with `new` in one step where the system can, and only then deleted; where it
    cannot, it is renamed aside first and put back if the second rename fails.
    """
    new, target = Path(new), Path(target)
    if not os.path.lexists(target):
        # NOREPLACE: a target created meanwhile is refused (EEXIST), not overwritten.
        if not _renameat2(new, target, _RENAME_NOREPLACE):
            os.rename(new, target)
        return
    check_replace(target)
    if _renameat2(new, target, _RENAME_EXCHANGE):  # swapped: the old output is at `new`
        _remove(new)  # the old output, now at the temporary's name
        return
    aside = new.with_name(new.name + ".old")
    os.rename(target, aside)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(aside, target)
        raise
    _remove(aside)


@contextlib.contextmanager
def atomic_path(target: str | Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside `target`; on success move it onto `target`.

    Works for files and for folders (a ROS 2 bag is a folder). On an exception the
    temporary is removed and `target` is left as it was. `suffix` ends the
    temporary's name, for writers that pick a format by extension (".png", ".mp4").
    An existing `target` is replaced only if it was claimed (see `replace_path`);
    this is checked before the caller writes anything.

    Raises:
        itcm.outputs.OutputExists: `target` exists and was not claimed.
    """
    target = Path(target)
    if os.path.lexists(target):
        check_replace(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp" + suffix, dir=target.parent)
    os.close(fd)
    os.unlink(tmp)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        replace_path(tmp_path, target)
    finally:
        if tmp_path.is_dir():
            shutil.rmtree(tmp_path, ignore_errors=True)
        elif tmp_path.exists():
            tmp_path.unlink()
