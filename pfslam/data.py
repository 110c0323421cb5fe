"""Where data lives: the shared real data, and the folder of generated data sets.

Nothing here is a hard-coded absolute path. The real data (THOR joint recordings, Freiburg logs) is
found through the environment variable ``PFSLAM_DATA_DIR`` (``make`` sets it from ``DATA_DIR``,
which defaults to ``../shared/data`` beside the repository).
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError

DATA_ENV = "PFSLAM_DATA_DIR"


def data_dir(explicit: str | os.PathLike[str] | None = None) -> Path | None:
    """The real-data folder: ``explicit`` if given, else ``$PFSLAM_DATA_DIR``, else ``None``."""
    if explicit is not None:
        return Path(explicit)
    env = os.environ.get(DATA_ENV)
    return Path(env) if env else None


def thor_joint_file(dataset: str, explicit_dir: str | os.PathLike[str] | None = None) -> Path | None:
    """The real ``train_jointK.mat`` for ``data_K``, or ``None`` when the shared data is absent.

    ``explicit_dir`` is a folder holding ``train_jointK.mat`` directly (the ``--joint-dir`` option);
    otherwise ``<data dir>/thor-joint`` is used.
    """
    k = dataset_index(dataset)
    if explicit_dir is not None:
        path = Path(explicit_dir) / f"train_joint{k}.mat"
        if not path.exists():
            raise FileNotFoundError(f"{path} does not exist (from --joint-dir)")
        return path
    root = data_dir()
    if root is None:
        return None
    path = root / "thor-joint" / f"train_joint{k}.mat"
    return path if path.exists() else None


def dataset_index(dataset: str) -> int:
    """``'data_3'`` → 3, with a clear error for anything else.

    >>> dataset_index("data_0")
    0
    """
    prefix = "data_"
    if not dataset.startswith(prefix) or not dataset[len(prefix):].isdigit():
        raise InputError(f"data set names are data_0 ... data_4, got {dataset!r}")
    k = int(dataset[len(prefix):])
    if not 0 <= k <= 4:
        raise InputError(f"data set names are data_0 ... data_4, got {dataset!r}")
    return k


SIM_ENV = "PFSLAM_SIM_DIR"


def sim_dir(explicit: str | os.PathLike[str] | None = None) -> Path:
    """The folder of generated (simulated) data sets.

    ``explicit`` if given, else ``$PFSLAM_SIM_DIR`` (``make`` sets it to ``build/sim`` in the
    repository), else ``~/.cache/pfslam/sim``. Data sets there are cheap to regenerate and cached by
    content, so a notebook can always call ``pfslam.sim.make.simulate(dataset, sim_dir())`` first.
    """
    if explicit is not None:
        return Path(explicit)
    env = os.environ.get(SIM_ENV)
    if env:
        return Path(env)
    return Path.home() / ".cache" / "pfslam" / "sim"
