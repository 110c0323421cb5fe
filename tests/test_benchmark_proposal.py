"""The 'benchmark' profile on a real Freiburg log (skipped without the data, failing under CI)."""

from pathlib import Path

import pytest

from pfslam.eval.benchmark import TARGETS_M, score_log
from pfslam.slam import PROFILES


@pytest.mark.slow
def test_the_benchmark_profile_beats_gmapping_on_mit_csail(freiburg_dir: Path) -> None:
    row = score_log(freiburg_dir / "mit-csail.orig.bag", freiburg_dir / "mit-csail.relations", PROFILES["benchmark"])
    assert row["relations_used"] == 1172 and row["relations_missing"] == 0
    assert row["relations_trans_mean_m"] < TARGETS_M["mit-csail"] == 0.054  # measured 0.0364 ± 0.0314 (scanmatch: 0.0367)
    assert row["relations_rot_mean_deg"] < 1.0  # measured 0.58
