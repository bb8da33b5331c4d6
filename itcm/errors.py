"""One exception hierarchy for the model and the testbed.

Every error says what was wrong, where (file, joint, cell) and what would be valid.
"""


class ItcmError(Exception):
    """Base class of every error raised on purpose by `itcm` and `sim`."""


class InvalidSetting(ItcmError, ValueError):
    """A setting (TOML value, argument) is out of range or of the wrong kind."""


class UnknownName(ItcmError, KeyError):
    """A joint, frame, body or topic name that the model does not have."""

    def __str__(self) -> str:  # KeyError would print the repr of the message
        return str(self.args[0]) if self.args else ""


class InvalidRecording(ItcmError, ValueError):
    """A recording (bag, npz) is unreadable, truncated, or lacks what is needed."""


class MapFormatError(ItcmError, ValueError):
    """A map file of another format version, another robot, or a damaged file."""


class GridMismatch(ItcmError, ValueError):
    """Two maps or a map and a task that are not on the same grid."""


class NoFeasibleBase(ItcmError):
    """A task whose per-position maps do not overlap: no base pose can do it."""


class OutputExists(ItcmError):
    """An output path holds something that the command may not replace (`itcm.outputs`)."""
