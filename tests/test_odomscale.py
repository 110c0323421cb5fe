"""The odometry's distance scale, estimated online (pfslam.frontend.odomscale) and in a run."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.frontend.odomscale import OdometryScale, OdometryScaleConfig
from pfslam.geometry import se2_compose
from pfslam.profiles import PROFILES
from pfslam.slam import run


def _walk(est: OdometryScale, steps: list[tuple[float, float]], turn_rad: float = 0.0) -> list[bool]:
    """Feed ``(odometry, path)`` step lengths, each along the body's x after a turn; refit after each."""
    path = [np.zeros(3)]
    fitted = []
    for odo, moved in steps:
        est.observe([odo, 0.0, turn_rad])
        path.append(se2_compose(path[-1], np.array([moved, 0.0, turn_rad])))
        fitted.append(est.refit(np.array(path)))
    return fitted


def test_the_scale_is_the_path_over_the_odometry_once_the_window_is_travelled_and_only_then() -> None:
    est = OdometryScale(OdometryScaleConfig(window_m=4.0, every_updates=5))
    fitted = _walk(est, [(0.2, 0.19)] * 30, turn_rad=0.05)  # turning as it goes: the steps' own frames
    assert not any(fitted[:19]) and est.history[0][0] == 20  # 20 steps of 0.2 m fill the 4 m window
    assert est.scale == pytest.approx(0.95)
    assert est.correct([0.2, -0.1, 0.3]).tolist() == pytest.approx([0.19, -0.095, 0.3])  # the heading as it is
    assert est.summary() == dict(scale=pytest.approx(0.95), min=pytest.approx(0.95), max=pytest.approx(0.95), estimates=3)


def test_with_min_window_the_first_estimate_comes_early_over_all_the_travel_so_far() -> None:
    est = OdometryScale(OdometryScaleConfig(window_m=4.0, min_window_m=1.0, every_updates=5))
    fitted = _walk(est, [(0.2, 0.19)] * 10 + [(0.2, 0.21)] * 20)
    assert fitted[4] and est.history[0] == (5, pytest.approx(0.95))  # 1 m travelled: an estimate over it
    assert est.history[1] == (10, pytest.approx(0.95))  # 2 m: over both metres
    assert est.history[2] == (15, pytest.approx((10 * 0.19 + 5 * 0.21) / 3.0))  # the window not yet full
    assert est.scale == pytest.approx(1.05)  # full: the last 4 m only
    with pytest.raises(ValueError, match="min_window_m"):
        OdometryScaleConfig(window_m=4.0, min_window_m=5.0)


def test_a_relocalisation_is_not_taken_for_the_odometrys_scale() -> None:
    # 1 m of steps with the true scale 1.0, one jump of 0.5 m (a loop closure), then more steps
    est = OdometryScale(OdometryScaleConfig(window_m=2.0, every_updates=1, max_correction_m=0.1))
    _walk(est, [(0.1, 0.1)] * 10 + [(0.1, 0.6)] + [(0.1, 0.1)] * 20)
    assert est.scale == pytest.approx(1.0)
    wide = OdometryScale(OdometryScaleConfig(window_m=1.45, every_updates=1, max_correction_m=1.0))
    _walk(wide, [(0.1, 0.1)] * 10 + [(0.1, 0.6)] + [(0.1, 0.1)] * 5)
    assert wide.scale == pytest.approx(1.25)  # taken, it would pull the scale to the upper bound


def test_the_scale_stays_within_its_bounds_and_refit_checks_the_path() -> None:
    est = OdometryScale(OdometryScaleConfig(window_m=1.0, every_updates=1, bounds=(0.9, 1.1)))
    _walk(est, [(0.1, 0.05)] * 20)
    assert est.scale == pytest.approx(0.9)
    with pytest.raises(ValueError, match="needs 21"):
        est.refit(np.zeros((5, 3)))
    for bad in (dict(window_m=0.0), dict(max_correction_m=-1.0), dict(every_updates=0), dict(bounds=(1.1, 1.2))):
        with pytest.raises(ValueError):
            OdometryScaleConfig(**bad)  # type: ignore[arg-type]


def test_a_shared_map_run_learns_a_short_odometry_from_its_estimates() -> None:
    from pfslam.sim.room import synthetic_log

    # the same room for the one-map filter: the path is the estimate at every update
    log, _ = synthetic_log(scans=1400, beams=361, odom_scale=1.05, odom_yaw_bias_rad_per_s=0.0)
    cfg = PROFILES["benchmark"].with_({"odometry_scale.enabled": True, "odometry_scale.window_m": 6.0,
                                       "time_offset.offset_s": None})
    res = run(log, cfg)
    s = res.odometry_scale
    assert s is not None and s["estimates"] > 0 and s["scale"] == pytest.approx(1 / 1.05, abs=0.01)
    assert run(log, cfg.with_({"odometry_scale.enabled": False})).odometry_scale is None


def test_an_rbpf_run_learns_a_short_odometry_and_says_so() -> None:
    from pfslam.sim.room import synthetic_log

    # the room's odometry reads 5 % long: the scans fix the position, so the path's steps are the true ones
    log, _ = synthetic_log(scans=1400, beams=361, odom_scale=1.05, odom_yaw_bias_rad_per_s=0.0)
    cfg = PROFILES["rbpf"].with_({"odometry_scale.enabled": True, "odometry_scale.window_m": 6.0,
                                  "time_offset.offset_s": None}, particles=5)
    res = run(log, cfg)
    s = res.odometry_scale
    assert s is not None and s["estimates"] > 0 and s["scale"] == pytest.approx(1 / 1.05, abs=0.01)
    assert run(log, cfg.with_({"odometry_scale.enabled": False})).odometry_scale is None


@pytest.mark.parametrize("profile", ["rbpf", "scanmatch"])
def test_the_filter_moves_by_the_corrected_odometry_between_updates(profile: str) -> None:
    from pfslam.sim.room import synthetic_log
    from pfslam.slam import ParticleSlam

    log, _ = synthetic_log(scans=3, beams=361)
    cfg = PROFILES[profile].with_({"odometry_scale.enabled": True}, particles=2 if profile == "rbpf" else 1)
    slam = ParticleSlam.for_log(log, cfg)
    assert slam.odometry_scale is not None
    slam.odometry_scale.scale = 0.5
    slam.update(log.ranges_m[0], [0.0, 0.0, 0.0])
    slam.update(log.ranges_m[1], [0.1, 0.0, 0.02])  # below the 0.2 m gate: the pose follows the odometry
    np.testing.assert_allclose(slam.pose(), [0.05, 0.0, 0.02])
