"""The output-path rule of every command that writes: never destroy what we did not write.

As `ros2 bag record` has it, an output path that exists is an error, unless the
user passes `--overwrite` *and* the path holds an earlier output of the same kind:
a bag folder with its `metadata.yaml`, a map file that loads, a PNG, JSON or MP4
file of that type, or an output folder that the command itself wrote (marked by
its manifest, `MANIFEST`). Never replaced, whatever the flags: a folder of other
files, a special file (`/dev/null`, a pipe, a socket), a symbolic link (its target
may lie anywhere), and an input of the same command (or a folder holding one).

A command states its outputs once, before any work, with `claimed(...)`; inside
that block `itcm.atomic` may replace exactly those paths (and what lies inside a
claimed output folder). Any other existing path makes `itcm.atomic` refuse: a
writer called outside a command cannot destroy anything either.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import zipfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from itcm.errors import InvalidSetting, ItcmError, OutputExists

MANIFEST = "itcm-output.json"  # marks an output folder: {"command": NAME}
PARTIAL_SUFFIX = ".partial"  # a recording still being written (or cut short) at OUT.partial

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@dataclass(frozen=True)
class OutputKind:
    """What a command writes at a path.

    Attributes:
        name: for messages ("map file", "PNG picture").
        suffixes: the name must end in one of these (empty: any name, e.g. a folder).
        recognise: why the existing `path` is *not* an earlier output of this kind,
            or None if it is one.
    """

    name: str
    suffixes: tuple[str, ...]
    recognise: Callable[[Path], str | None]


def _file_starting(magic: bytes, offset: int = 0) -> Callable[[Path], str | None]:
    def check(path: Path) -> str | None:
        if not path.is_file():
            return "it is a folder"
        with path.open("rb") as f:
            f.seek(offset)
            return None if f.read(len(magic)) == magic else "its content is of another type"

    return check


def _json_file(path: Path) -> str | None:
    if not path.is_file():
        return "it is a folder"
    try:
        json.loads(path.read_text())
    except (UnicodeDecodeError, ValueError):
        return "it is not a JSON file"
    return None


def _map_file(path: Path) -> str | None:
    from itcm.mapfile import load_map  # the map format imports this module (through atomic)

    if not path.is_file():
        return "it is a folder"
    try:
        load_map(path)
    except ItcmError as err:
        return f"it does not load as a map ({err})"
    return None


def _text_map(path: Path) -> str | None:
    if not path.is_file():
        return "it is a folder"
    try:
        rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
        [float(v) for row in rows for v in row]
    except (UnicodeDecodeError, ValueError):
        return "it is not a text map (rows of 13 numbers)"
    return None if rows and {len(r) for r in rows} == {13} else "it is not a text map"


def _npz_recording(path: Path) -> str | None:
    if not path.is_file():
        return "it is a folder"
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
    except (zipfile.BadZipFile, OSError):
        return "it is not an .npz file"
    return None if {"names.npy", "positions.npy"} <= names else "it is not an .npz recording"


def _manifest_command(path: Path) -> str | None:
    try:
        return str(json.loads((path / MANIFEST).read_text())["command"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _output_folder(command: str) -> Callable[[Path], str | None]:
    def check(path: Path) -> str | None:
        if not path.is_dir():
            return "it is a file"
        found = _manifest_command(path)
        if found == command:
            return None
        if found is None:
            return f"it is a folder that `itcm {command}` did not write (no {MANIFEST})"
        return f"it was written by `itcm {found}`"

    return check


def _recording(path: Path) -> str | None:
    """A bag folder (metadata.yaml) or a folder of shard bags that `itcm record` wrote."""
    if not path.is_dir():
        return "it is a file"
    if (path / "metadata.yaml").is_file() or _manifest_command(path) == "record":
        return None
    return "it is a folder that is neither a ROS 2 bag (no metadata.yaml) nor a recording"


def write_manifest(folder: Path, command: str) -> None:
    """Mark `folder` as the output folder of `itcm COMMAND` (what `--overwrite` may replace)."""
    (folder / MANIFEST).write_text(json.dumps({"command": command}) + "\n")


MAP = OutputKind("map file", (".npz",), _map_file)
TEXT_MAP = OutputKind("text map", (".txt",), _text_map)
NPZ_RECORDING = OutputKind("npz recording", (".npz",), _npz_recording)
PNG = OutputKind("PNG picture", (".png",), _file_starting(_PNG_MAGIC))
JSON = OutputKind("JSON file", (".json",), _json_file)
MP4 = OutputKind("MP4 video", (".mp4",), _file_starting(b"ftyp", offset=4))
RECORDING = OutputKind("recording (ROS 2 bag or folder of shard bags)", (), _recording)


def output_folder(command: str) -> OutputKind:
    """The kind of the output folder of `itcm COMMAND` (scene, demo, ...)."""
    return OutputKind(f"output folder of `itcm {command}`", (), _output_folder(command))


_claimed: set[Path] = set()


def _absolute(path: str | Path) -> Path:
    """`path` made absolute without following a symbolic link at its end."""
    path = Path(path)
    return Path(os.path.realpath(path.parent)) / path.name


def _contains(folder: Path, path: Path) -> bool:
    return folder == path or folder in path.parents


def check_kind(path: str | Path, kind: OutputKind) -> Path:
    """`path`, refused (InvalidSetting) if its name does not end as `kind` is written."""
    path = Path(path)
    if kind.suffixes and not path.name.lower().endswith(kind.suffixes):
        raise InvalidSetting(
            f"{path}: a {kind.name} is written here; give a name ending in "
            + " or ".join(kind.suffixes)
        )
    return path


def check_output(
    path: str | Path, kind: OutputKind, *, overwrite: bool, inputs: Sequence[str | Path] = ()
) -> Path:
    """Apply the rule to one output `path` of a command; returns it, or raises.

    Raises:
        InvalidSetting: the name does not end as `kind` is written (`--png x.pdf`).
        OutputExists: the path is an input of the command or holds one; it exists
            and `overwrite` is False; it is a special file, a symbolic link, or not
            an earlier output of `kind`.
    """
    path = check_kind(path, kind)
    target = _absolute(path)
    for given in inputs:
        source = _absolute(given)
        if _contains(target, source) or _contains(source, target):
            what = "is" if target == source else "holds" if _contains(target, source) else "is in"
            raise OutputExists(
                f"{path}: the output {what} an input of this command ({given}); "
                "give another output path"
            )
    if not os.path.lexists(target):
        return path
    mode = target.lstat().st_mode
    if stat.S_ISLNK(mode):
        raise OutputExists(f"{path}: is a symbolic link; an output never replaces one")
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise OutputExists(
            f"{path}: is a special file (device, pipe or socket); an output never replaces one"
        )
    if not overwrite:
        raise OutputExists(
            f"{path}: exists; give --overwrite to replace an earlier {kind.name}, or another path"
        )
    why = kind.recognise(target)
    if why is not None:
        raise OutputExists(
            f"{path}: exists and is not an earlier {kind.name} ({why}); "
            "not replaced, even with --overwrite"
        )
    return path


@contextlib.contextmanager
def claimed(
    outputs: Sequence[tuple[str | Path | None, OutputKind]],
    *,
    overwrite: bool,
    inputs: Sequence[str | Path] = (),
) -> Iterator[None]:
    """Check every output of a command (see `check_output`), then let it write them.

    Args:
        outputs: (path, kind) pairs; a None path (an optional output not asked for)
            is skipped.
        overwrite: the user's `--overwrite`.
        inputs: the paths the command reads.

    Inside the block `itcm.atomic` may replace the existing ones among them.
    """
    given = [(Path(p), k) for p, k in outputs if p is not None]
    targets = [_absolute(p) for p, _ in given]
    for i, t in enumerate(targets):
        for j in range(i):
            if _contains(t, targets[j]) or _contains(targets[j], t):
                raise OutputExists(f"{given[i][0]}: given for two outputs ({given[j][0]})")
    for path, kind in given:
        check_output(path, kind, overwrite=overwrite, inputs=inputs)
    added = {t for t in targets if os.path.lexists(t)} - _claimed
    _claimed.update(added)
    try:
        yield
    finally:
        _claimed.difference_update(added)


def check_replace(target: str | Path) -> None:
    """Raise OutputExists unless `target` (which exists) was claimed, or lies in a claimed folder.

    What `itcm.atomic` asks before it replaces anything.
    """
    path = _absolute(target)
    if not any(_contains(c, path) for c in _claimed):
        raise OutputExists(
            f"{target}: exists; not replaced (a command replaces an earlier output only "
            "with --overwrite)"
        )


def partial_path(out: str | Path) -> Path:
    """Where the recording for `out` is written until it is closed: `OUT.partial`."""
    out = Path(out)
    return out.with_name(out.name + PARTIAL_SUFFIX)


def create_partial(out: str | Path) -> Path:
    """Create the partial folder of `out` exclusively and return it.

    Raises:
        OutputExists: it exists: a recording into `out` is running, or one was cut
            short (killed) and left what it had committed there.
    """
    partial = partial_path(out)
    partial.parent.mkdir(parents=True, exist_ok=True)
    try:
        partial.mkdir()
    except FileExistsError:
        raise OutputExists(
            f"{partial}: a partial recording is there: another `itcm record` is writing "
            f"{out}, or one was killed and left what it had committed (read it with "
            f"`itcm build {partial}`, then remove it)"
        ) from None
    return partial
