"""Data files that ship inside the packages: scenarios (`itcm.scenarios`) and MJCF (`sim.assets`).

In the repository they are the top-level folders `scenarios/` and `assets/`;
pyproject.toml maps them into the packages (setuptools `package-dir`), so a wheel
installs them as `itcm/scenarios/` and `sim/assets/` and they are found with
`importlib.resources`. A source tree (an editable install, or the repository put
on PYTHONPATH) reads its own top-level folder first, so a checkout never reads
the copy of another installation.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

SOURCE_TREE = Path(__file__).resolve().parent.parent


def data_folder(package: str, folder: str) -> Path:
    """The folder of data package `package`, `folder` at the top of a source tree.

    Args:
        package: the installed package, e.g. "itcm.scenarios".
        folder: its folder in the repository, e.g. "scenarios".
    """
    source = SOURCE_TREE / folder
    if (SOURCE_TREE / "pyproject.toml").is_file() and source.is_dir():
        return source
    return Path(str(files(package)))


SCENARIOS = data_folder("itcm.scenarios", "scenarios")
"""The built-in scenario TOML files."""
