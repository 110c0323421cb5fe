"""The real data files pfslam uses: where each comes from, its sha256 and size, how to cite it.

``pfslam data check DIR`` verifies a folder against :data:`REGISTRY` (missing files, wrong sizes, wrong
sha256); ``pfslam data fetch DIR`` downloads what is missing or wrong through ``pooch``, from each file's
public origin or from a mirror (``--mirror URL``: a base URL under which the files sit at their registry
paths, e.g. ``file:///media/usb/pfslam-data``), and checks every download against its sha256. Nothing in
the build or the tests downloads: the tests fetch from a ``file://`` mirror they make.

::

    pfslam data check ../shared/data
    pfslam data fetch ~/pfslam-data            # then: export PFSLAM_DATA_DIR=~/pfslam-data
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError

_KUMMERLE = ("R. Kümmerle, B. Steder, C. Dornhege, M. Ruhnke, G. Grisetti, C. Stachniss, A. Kleiner. On measuring "
             "the accuracy of SLAM algorithms. Autonomous Robots 27(4):387-407, 2009. doi:10.1007/s10514-009-9155-6")  # fmt: skip
_FREIBURG_LICENCE = "free research use with the citation (Freiburg SLAM evaluation data sets)"
_RICOSLAM = ("https://raw.githubusercontent.com/INESCTEC/ricoslam/52bfaa91c8e5e56f119265d409b1692ca29d48d2/"
             "inesctec_mrdt_slam_2d_datasets/")  # fmt: skip
_FREIBURG_SITE = "http://ais.informatik.uni-freiburg.de/slamevaluation/datasets/"
_THOR = ("https://raw.githubusercontent.com/warg15/Sensing-and-Estimation-in-Robotics-276A/"
         "ec08ec01886bfe94a98e1022187a1425a9274a64/Project%202/joint/")  # fmt: skip
_THOR_CITE = "UCSD ECE 276A (2020), Project 2 course data (THOR humanoid), as published by warg15 on GitHub"
_THOR_LICENCE = "no licence stated; use for study with attribution"


@dataclass(frozen=True)
class DataFile:
    """One file pfslam reads from the data folder.

    Attributes
    ----------
    path : str
        Where it sits under the data folder (``freiburg/intel.orig.bag``).
    sha256 : str
    size_bytes : int
    url : str
        Its public origin (what ``pfslam data fetch`` downloads without ``--mirror``).
    what, citation, licence : str
    """

    path: str
    sha256: str
    size_bytes: int
    url: str
    what: str
    citation: str
    licence: str


def _fr(name: str, sha256: str, size: int, url: str, what: str) -> DataFile:
    return DataFile(f"freiburg/{name}", sha256, size, url, what, _KUMMERLE, _FREIBURG_LICENCE)


def _thor(k: int, sha256: str, size: int) -> DataFile:
    return DataFile(f"thor-joint/train_joint{k}.mat", sha256, size, f"{_THOR}train_joint{k}.mat",
                    f"THOR head/neck joint angles of data set {k} (drives the simulated data_{k})", _THOR_CITE,
                    _THOR_LICENCE)  # fmt: skip


#: Every data file pfslam uses, by its path under the data folder.
REGISTRY: dict[str, DataFile] = {f.path: f for f in [
    _fr("intel.orig.bag", "b37cdd3988b49893edb7afe353d55739327a6e68196f257e62e7fb287860fb5d", 3954281,
        _RICOSLAM + "bag/intel.orig.bag", "Intel Research Lab (D. Hähnel), ROS 1 bag of the CARMEN log"),
    _fr("intel.relations", "330378f153eeae652d6756c1746f335801f66c3e097d90611548e6c4f593c359", 265713,
        _FREIBURG_SITE + "intel.relations", "benchmark relations of Intel"),
    _fr("fr079.orig.bag", "50d56192e2d30ca502810b81d00f08a1a6097cf5c8ee172d5dac29a0b2e7abd2", 2235503,
        _RICOSLAM + "bag/fr079.orig.bag", "Freiburg building 079 (C. Stachniss), ROS 1 bag"),
    _fr("fr079.relations", "7e7f06b4aca455cb68f1f23d04e7c7316c5e17773e872734c860ed7a274cdfc7", 133044,
        _FREIBURG_SITE + "fr079.relations", "benchmark relations of FR079"),
    _fr("mit-csail.orig.bag", "d8fde828fa92b605769fac7521cf24111b8f14cdde51b983c8a0614671f76b93", 775841,
        _RICOSLAM + "bag/mit-csail.orig.bag", "MIT CSAIL building (C. Stachniss), ROS 1 bag"),
    _fr("mit-csail.clf", "f40f31cf9e561cb2a0cb0ca2f4a809abb319543cd1b2875f6c8c6a0138559ca4", 3843167,
        _FREIBURG_SITE + "mit-csail.clf", "MIT CSAIL building, the original CARMEN log"),
    _fr("mit-csail.relations", "ffd7ebe97fa1738913931e39ca643ee0a1b67de80499b0197a3d01abad0f589d", 98468,
        _RICOSLAM + "data/mit-csail.relations", "benchmark relations of MIT CSAIL"),
    _fr("mit-killian.clf2bag.bag", "03ed49fe8a7532440d2811bb9f1763684df0a043946c2e4cc8db7be30ee0f223", 3040898,
        _RICOSLAM + "bag/mit-killian.clf2bag.bag", "MIT Killian Court (M. Bosse, J. Leonard), ROS 1 bag; synthetic stamps"),
    _fr("mit-killian.relations", "0b0f8dfc0746f9dee20b9d6d2a47a805674fd2f5be94f0ba11876bc6e97fab4b", 426269,
        _FREIBURG_SITE + "mit-killian.relations", "benchmark relations of MIT Killian"),
    _thor(0, "81072e9b2957c9cab485df9f438f045afe5bdf4c34a05596f045263efc84075c", 154098),
    _thor(1, "080ff8c8b9e2676e6e299842dea84518b33004cc7da0d3f8bef09fd449874a9e", 360974),
    _thor(2, "66a1a10d87c9bd7971e1e29719ad32e38b067ecc81a944c217cb9c0f10500212", 134039),
    _thor(3, "c232f9871b88da77c0a1805aee14e0810743cee4141274e61823873ecf401a8d", 187870),
    _thor(4, "f23190bd6377e606e86dec88541ddecfe23ba343ceb68cf7afc4466eb030a86a", 387706),
]}  # fmt: skip


def sha256_of(path: str | os.PathLike[str]) -> str:
    """The sha256 of a file, hex."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def check_folder(root: str | os.PathLike[str], files: dict[str, DataFile] | None = None) -> dict[str, str]:
    """The state of each registry file under ``root``: ``"ok"``, ``"missing"``, ``"wrong size"`` or ``"wrong sha256"``."""
    out = {}
    for rel, f in (REGISTRY if files is None else files).items():
        p = Path(root) / rel
        if not p.is_file():
            out[rel] = "missing"
        elif p.stat().st_size != f.size_bytes:
            out[rel] = "wrong size"
        else:
            out[rel] = "ok" if sha256_of(p) == f.sha256 else "wrong sha256"
    return out


def fetch(
    root: str | os.PathLike[str], mirror: str | None = None, files: dict[str, DataFile] | None = None
) -> dict[str, str]:
    """Download every registry file missing or wrong under ``root`` through ``pooch``; return the new states.

    ``mirror`` is a base URL (``file:///...``, ``https://...``) under which the files sit at their registry
    paths; without it each file's own ``url`` is used. pooch checks each download's sha256 and keeps a
    wrong one out of the folder.
    """
    import pooch

    reg = REGISTRY if files is None else files
    state = check_folder(root, reg)
    for rel, s in state.items():
        if s == "ok":
            continue
        f = reg[rel]
        url = f.url if mirror is None else mirror.rstrip("/") + "/" + rel
        target = Path(root) / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if target.exists():
            target.unlink()  # a wrong copy: pooch would otherwise refuse to replace it
        try:
            pooch.retrieve(url, known_hash=f"sha256:{f.sha256}", fname=target.name, path=target.parent,
                           downloader=_downloader(url), progressbar=False)  # fmt: skip
            state[rel] = "fetched"
        except ValueError as e:  # pooch: the hash does not match
            state[rel] = f"refused: {' '.join(str(e).split())[:160]}"
        except Exception as e:  # no network, 404, a missing mirror file
            state[rel] = f"failed: {type(e).__name__}: {' '.join(str(e).split())[:160]}"
    return state


def _downloader(url: str) -> object:
    if url.startswith("file://"):
        return _file_download
    return None


def _file_download(url: str, output_file: str, pooch_obj: object, check_only: bool = False) -> bool | None:
    """A pooch downloader for ``file://`` URLs (a local mirror)."""
    import shutil
    from urllib.parse import unquote, urlparse

    src = Path(unquote(urlparse(url).path))
    if check_only:
        return src.is_file()
    shutil.copyfile(src, output_file)
    return None


# --- the command --------------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam data``."""
    parser.add_argument("action", choices=["check", "fetch"], help="check a folder, or fetch what it misses")
    parser.add_argument("dir", type=Path, help="the data folder (what PFSLAM_DATA_DIR names)")
    parser.add_argument("--mirror", help="fetch: a base URL holding the files at their registry paths (file:// too)")


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam data check|fetch``: exit status 1 when a file is not right at the end."""
    if args.action == "check":
        if not args.dir.is_dir():
            raise InputError(f"{args.dir}: no such folder")
        state = check_folder(args.dir)
    else:
        state = fetch(args.dir, args.mirror)
    width = max(len(k) for k in state)
    for rel, s in state.items():
        print(f"{rel:<{width}}  {s}")
    bad = [k for k, s in state.items() if s not in ("ok", "fetched")]
    if bad:
        hint = "pfslam data fetch DIR downloads them" if args.action == "check" else "see the README's Data section"
        print(f"pfslam: {len(bad)} of {len(state)} files are not right ({hint})", file=sys.stderr)
        return 1
    return 0
