"""Recordings cut short: what a killed `itcm record` left in `OUT.partial/`, made readable.

A bag for OUT is written in `OUT.partial/OUT/` (`itcm.bags.BagWriter`): a sqlite3
database committed every few seconds of samples, and no `metadata.yaml` until it
is closed. A sharded recording keeps its closed shards in `OUT.partial/shard_NNN/`
and the ones cut short in `OUT.partial/shard_NNN.partial/shard_NNN/`.

`readable_bags` copies each unfinished bag into a scratch folder, lets SQLite roll
the copy back to its last commit (the database's journal: the samples of an
unfinished chunk, possibly half-written, go), and writes the `metadata.yaml` that
rosbags needs from the database's own tables, as `ros2 bag reindex` does. The
partial folder itself is only read.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
import time
from pathlib import Path

from itcm.errors import InvalidRecording
from itcm.outputs import PARTIAL_SUFFIX

_METADATA_VERSION = 9  # what BagWriter writes (rosbag2 format version 9)


def is_partial(path: str | Path) -> bool:
    """`path` is, or lies in, the partial folder of a recording."""
    return any(p.name.endswith(PARTIAL_SUFFIX) for p in (Path(path), *Path(path).parents))


def _metadata(db: Path) -> dict:
    """rosbag2 metadata (version 9) of one sqlite3 bag file, from its tables."""
    try:
        con = sqlite3.connect(db)  # a hot journal beside the copy is rolled back here
        try:
            topics = con.execute(
                "SELECT id, name, type, serialization_format, offered_qos_profiles, "
                "type_description_hash FROM topics ORDER BY id"
            ).fetchall()
            stats = {
                tid: (n, lo, hi)
                for tid, n, lo, hi in con.execute(
                    "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) "
                    "FROM messages GROUP BY topic_id"
                )
            }
        finally:
            con.close()
    except sqlite3.Error as err:
        raise InvalidRecording(f"{db}: the partial bag cannot be read: {err}") from err
    count = sum(n for n, _, _ in stats.values())
    start = min((lo for _, lo, _ in stats.values()), default=0)
    end = max((hi for _, _, hi in stats.values()), default=0)
    span = {"nanoseconds": end - start}
    return {
        "rosbag2_bagfile_information": {
            "version": _METADATA_VERSION,
            "storage_identifier": "sqlite3",
            "relative_file_paths": [db.name],
            "duration": span,
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": name,
                        "type": msgtype,
                        "serialization_format": fmt,
                        "offered_qos_profiles": qos,
                        "type_description_hash": digest,
                    },
                    "message_count": stats.get(tid, (0, 0, 0))[0],
                }
                for tid, name, msgtype, fmt, qos, digest in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": db.name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": span,
                    "message_count": count,
                }
            ],
            "custom_data": None,
            "ros_distro": "rosbags",
        }
    }


_SNAPSHOT_TRIES = 5  # file copies of a bag that changes meanwhile (0.05 s apart)
_BUSY_S = 30.0  # [s] SQLite waits this long for a writer's commit to end


def _state(db: Path) -> tuple:
    """What changes when SQLite writes: the database's and its journal's size and mtime."""
    state = []
    for f in (db, db.with_name(db.name + "-journal")):
        try:
            st = f.stat()
        except FileNotFoundError:
            state.append(None)
        else:
            state.append((st.st_size, st.st_mtime_ns))
    return tuple(state)


def _snapshot(db: Path, copy: Path) -> None:
    """Copy the database `db` and its rollback journal (if any) into the folder `copy`.

    A killed recording's files stand still: they are copied as they are (the copy's
    hot journal is rolled back when it is opened; the original is never written). A
    recording still being written may commit while they are copied (the journal
    appears and vanishes), so a file copy is kept only if neither file changed
    while it was made; one that keeps changing is copied by SQLite's online backup
    instead, a read-only reader that sees only committed transactions.

    Raises:
        InvalidRecording: the database cannot be read.
    """
    journal = db.with_name(db.name + "-journal")
    for _ in range(_SNAPSHOT_TRIES):
        shutil.rmtree(copy, ignore_errors=True)
        copy.mkdir(parents=True)
        before = _state(db)
        try:
            shutil.copy2(db, copy / db.name)
            if before[1] is not None:
                shutil.copy2(journal, copy / journal.name)
        except FileNotFoundError:  # the journal went with a commit
            unchanged = False
        else:
            unchanged = _state(db) == before
        if unchanged:
            return
        time.sleep(0.05)
    shutil.rmtree(copy, ignore_errors=True)
    copy.mkdir(parents=True)
    try:
        source = sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True, timeout=_BUSY_S)
        target = sqlite3.connect(copy / db.name)
        try:
            source.backup(target)
        finally:
            source.close()
            target.close()
    except sqlite3.Error as err:
        raise InvalidRecording(f"{db}: the bag being written cannot be copied: {err}") from err


def readable_bags(partial: str | Path, scratch: str | Path) -> list[tuple[Path, Path]]:
    """The bags of a partial recording, as (readable path, path in the partial folder).

    Closed bags (shards that finished) are read where they are; each unfinished one
    is copied into `scratch` and reindexed (see the module docstring).

    Raises:
        InvalidRecording: `partial` holds no bag, or one that cannot be recovered.
    """
    partial, scratch = Path(partial), Path(scratch)
    folders = sorted(
        {db.parent for db in partial.rglob("*.db3")}
        | {m.parent for m in partial.rglob("metadata.yaml")}
    )
    if not folders:
        raise InvalidRecording(f"{partial}: a partial recording without any bag in it")
    bags = []
    for i, folder in enumerate(folders):
        if (folder / "metadata.yaml").is_file():
            bags.append((folder, folder))
            continue
        dbs = sorted(folder.glob("*.db3"))
        if len(dbs) != 1:
            raise InvalidRecording(f"{folder}: expected one .db3 file, found {len(dbs)}")
        copy = scratch / f"{i:03d}" / folder.name
        _snapshot(dbs[0], copy)
        meta = _metadata(copy / dbs[0].name)
        # JSON is YAML: rosbags (and ROS 2) read this metadata.yaml as it is.
        (copy / "metadata.yaml").write_text(json.dumps(meta, indent=1) + "\n")
        bags.append((copy, folder))
    return bags
