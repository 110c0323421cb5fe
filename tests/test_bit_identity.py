"""The filter's outputs are bit-identical to references committed before a refactoring.

``study`` and ``best`` on the first 2,000 scans of the simulated ``data_0`` and ``benchmark`` on the
whole MIT CSAIL log: every pose after every scan and the final log-odds map must equal, bit for bit,
what the code gave when the references were written (``python tests/test_bit_identity.py`` rewrites
them: only on purpose, then review and commit them).

Bit for bit holds on a CPU like the one that wrote them. On another, NumPy's SIMD kernels (chosen for the
host CPU at run time) and numba's machine code (compiled for it) can round the last bit of a sum
differently: on an AMD EPYC host (2026-12-22) the references' own code gave ``data_0``/``best`` poses up to
1.8e-15 m off and MIT CSAIL/``benchmark`` up to 1.1e-12 m, every map cell the same. So the grid and the
log-odds map must be equal bit for bit everywhere, and the poses bit for bit or within
:data:`POSE_ATOL` (a change of the filter's arithmetic moves them by far more, and its maps with them).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

REFS = Path(__file__).parent / "references" / "bit_identity"
CASES = {
    "data_0-study": ("data_0", "study"),
    "data_0-best": ("data_0", "best"),
    "mit-csail-benchmark": ("mit-csail", "benchmark"),
}
DATA_0_SCANS = 2000
#: How far a pose may differ on a CPU other than the references' (metres, radians): rounding, not a change.
POSE_ATOL = 1e-9


def _log(name: str, data_root: Path | None = None):  # type: ignore[no-untyped-def]
    if name == "data_0":
        from pfslam.sim import simulate
        from pfslam.sim.make import load_dataset

        sim_dir = Path(os.environ.get("PFSLAM_SIM_DIR", Path(__file__).parents[1] / "build" / "sim"))
        simulate("data_0", sim_dir)
        log, _ = load_dataset(sim_dir, "data_0")
        return log.slice(0, DATA_0_SCANS)
    from pfslam.eval.benchmark import load_log

    assert data_root is not None
    return load_log(data_root / "mit-csail.orig.bag")


def _outputs(case: str, data_root: Path | None = None) -> dict[str, np.ndarray]:
    from pfslam import PROFILES, run

    log_name, profile = CASES[case]
    result = run(_log(log_name, data_root), PROFILES[profile])
    grid = result.grid
    return {
        "pose": result.pose,
        "logodds": result.logodds,
        "grid": np.array([grid.x_min_m, grid.y_min_m, grid.resolution_m, grid.rows, grid.cols], dtype=np.float64),
    }


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_outputs_are_bit_identical_to_the_references(case: str, request: pytest.FixtureRequest) -> None:
    # data_0 is driven by the real head motion: without it the simulator's fallback makes another log
    request.getfixturevalue("thor_joint_dir")
    data_root = request.getfixturevalue("freiburg_dir") if CASES[case][0] != "data_0" else None
    want = np.load(REFS / f"{case}.npz")
    got = _outputs(case, data_root)
    for key in ("grid", "pose", "logodds"):
        assert got[key].dtype == want[key].dtype, key
        assert got[key].shape == want[key].shape, key
        same = np.array_equal(got[key], want[key], equal_nan=True)
        if key == "pose" and not same:  # another CPU's rounding (module docstring)
            same = bool(np.allclose(got[key], want[key], rtol=0.0, atol=POSE_ATOL, equal_nan=True))
        assert same, f"{case}: {key} differs from the reference (max |diff| {np.nanmax(np.abs(got[key] - want[key]))})"


if __name__ == "__main__":  # rewrite the references (on purpose only)
    from pfslam.data import data_dir

    REFS.mkdir(parents=True, exist_ok=True)
    root = data_dir()
    for case in sys.argv[1:] or sorted(CASES):
        out = _outputs(case, None if root is None else root / "freiburg")
        np.savez_compressed(REFS / f"{case}.npz", **out)
        print(case, {k: v.shape for k, v in out.items()})
