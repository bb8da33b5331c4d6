"""The recordings a command is given: each read once, partial ones read with a warning.

Before `itcm.recording.load_recording` reads them, the paths given to `itcm build`
are checked as a whole: a bag given twice (directly or inside a folder of shards)
would count its samples twice; a folder that is a bag *and* holds shard bags (an
older single bag and a newer sharded recording mixed in one folder) is ambiguous;
a partial recording (`OUT.partial/`, left by a killed `itcm record`) is read as far
as it was committed (`itcm.partial`), with a warning.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from itcm.errors import InvalidRecording
from itcm.outputs import partial_path
from itcm.partial import is_partial, readable_bags
from itcm.recording import JointNames, Recording, expand_paths, load_recording


def _check_unambiguous(path: Path) -> None:
    if not (path.is_dir() and (path / "metadata.yaml").is_file()):
        return
    inner = sorted(c for c in path.iterdir() if (c / "metadata.yaml").is_file())
    if inner:
        raise InvalidRecording(
            f"{path}: is a bag (metadata.yaml) and also holds bags ({inner[0].name}, ...): "
            "two recordings mixed in one folder; give the bag or the shards, not this folder"
        )


def recording_paths(paths: Sequence[str | Path]) -> list[Path]:
    """The bag files and folders that `paths` stand for (`expand_paths`), each once.

    Raises:
        InvalidRecording: a recording is given twice, or a folder mixes a bag with
            shard bags.
    """
    found: dict[str, Path] = {}
    out = []
    for given in map(Path, paths):
        if not os.path.lexists(given) and partial_path(given).is_dir():
            raise InvalidRecording(
                f"{given}: not found, but the partial recording {partial_path(given)} is there "
                f"(a recording killed before it was closed); read it with "
                f"`itcm build {partial_path(given)}`"
            )
        _check_unambiguous(given)
        for p in [given] if is_partial(given) else expand_paths([given]):
            key = os.path.realpath(p)
            if key in found:
                raise InvalidRecording(
                    f"{p}: given twice (also as {found[key]}); its samples would count twice"
                )
            for other, first in found.items():
                if key.startswith(other + os.sep) or other.startswith(key + os.sep):
                    raise InvalidRecording(f"{p}: given twice (it overlaps {first})")
            found[key] = p
            out.append(p)
    return out


def read_recordings(
    paths: Sequence[str | Path],
    topic: str = "/joint_states",
    joints: JointNames | None = None,
    warn: Callable[[str], None] = print,
) -> Recording:
    """`load_recording` of `paths` after `recording_paths`; partial recordings included.

    `warn` receives a sentence for each partial recording read.
    """
    given = recording_paths(paths)
    with tempfile.TemporaryDirectory(prefix="itcm-partial-") as scratch:
        readable: list[Path] = []
        names: dict[str, str] = {}
        for i, p in enumerate(given):
            if not is_partial(p):
                readable.append(p)
                continue
            bags = readable_bags(p, Path(scratch) / str(i))
            warn(
                f"warning: {p} is a partial recording (a recording killed before it was "
                f"closed); reading the {len(bags)} bag(s) in it as far as they were committed"
            )
            for copy, original in bags:
                readable.append(copy)
                names[str(copy)] = str(original)
        try:
            recording = load_recording(readable, topic, joints)
        except InvalidRecording as err:
            message = str(err)
            for copy, original in names.items():
                message = message.replace(copy, original)
            raise InvalidRecording(message) from None
    sources = tuple(names.get(s, s) for s in recording.sources)
    return dataclasses.replace(recording, sources=sources)
