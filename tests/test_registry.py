"""The data registry: a folder checked against it, files fetched through pooch from a file:// mirror."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from pfslam.cli import main
from pfslam.registry import REGISTRY, DataFile, check_folder, fetch


def _files(mirror: Path) -> dict[str, DataFile]:
    out = {}
    for rel, text in (("freiburg/a.relations", "1 2 0 0 0 0 0 0\n"), ("thor-joint/b.mat", "MATLAB 5.0")):
        (mirror / rel).parent.mkdir(parents=True, exist_ok=True)
        (mirror / rel).write_text(text)
        data = text.encode()
        out[rel] = DataFile(rel, hashlib.sha256(data).hexdigest(), len(data), "https://example.invalid/" + rel,
                            "a test file", "cite me", "CC0")  # fmt: skip
    return out


def test_fetch_from_a_file_mirror_and_check(tmp_path: Path) -> None:
    mirror, root = tmp_path / "mirror", tmp_path / "data"
    files = _files(mirror)
    assert set(check_folder(root, files).values()) == {"missing"}
    assert set(fetch(root, mirror.as_uri(), files).values()) == {"fetched"}
    assert set(check_folder(root, files).values()) == {"ok"}
    (root / "freiburg/a.relations").write_text("1 2 0 0 0 0 0 1\n")  # same size, other content
    assert check_folder(root, files)["freiburg/a.relations"] == "wrong sha256"
    assert fetch(root, mirror.as_uri(), files)["freiburg/a.relations"] == "fetched"
    assert check_folder(root, files)["freiburg/a.relations"] == "ok"


def test_a_mirror_with_a_wrong_file_is_refused(tmp_path: Path) -> None:
    mirror, root = tmp_path / "mirror", tmp_path / "data"
    files = _files(mirror)
    (mirror / "thor-joint/b.mat").write_text("tampered!!")
    state = fetch(root, mirror.as_uri(), files)
    assert state["freiburg/a.relations"] == "fetched" and state["thor-joint/b.mat"].startswith("refused")
    assert not (root / "thor-joint/b.mat").exists()


def test_registry_entries_are_complete() -> None:
    assert len(REGISTRY) == 14
    for rel, f in REGISTRY.items():
        assert rel == f.path and len(f.sha256) == 64 and f.size_bytes > 0
        assert f.url.startswith(("https://", "http://")) and f.citation and f.licence


@pytest.mark.realdata
def test_data_check_on_the_shared_folder(freiburg_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["data", "check", str(freiburg_dir.parent)]) == 0
    out = capsys.readouterr().out
    assert "freiburg/intel.orig.bag" in out and "wrong" not in out and "missing" not in out


def test_data_check_reports_missing_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["data", "check", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert "missing" in captured.out and "pfslam data fetch DIR downloads them" in captured.err


def test_fetch_command_with_a_mirror_missing_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    status = main(["data", "fetch", str(tmp_path / "data"), "--mirror", mirror.as_uri()])
    captured = capsys.readouterr()
    assert status == 1 and "Traceback" not in captured.err
    assert captured.out.count("failed: ") == len(REGISTRY) and "14 of 14 files are not right" in captured.err
