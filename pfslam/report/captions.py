"""What the report shows of each chapter's figures, and the words under them.

The chapters save more figures than a data-set page needs (:func:`pfslam.report.save_figure`); most
illustrate the chapter's idea and look alike on every data set, some are of other data (chapter 1
ends on a Freiburg log). :data:`CAPTIONS` says, for every figure of every chapter that the report
runs, whether a data-set page shows it and with which caption; :func:`caption_for` is the lookup.
A figure missing from the table is an error (a test checks the table against the chapters'
reference figures), so that a new figure is placed on purpose.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Caption:
    """Whether and where a report page shows one figure of a chapter, and its caption in words.

    ``page``: ``"dataset"`` — on the page of the data set the run was made on; ``"chapter"`` — not in the
    report (the figure illustrates the chapter and is the same, or nearly, on every data set);
    ``"param:<name>"`` — on the page of the data set named by the run's parameter ``<name>`` (a figure
    of another log than the run's own data set).
    """

    text: str
    page: str = "dataset"

    def page_for(self, dataset: str, parameters: Mapping[str, Any]) -> str | None:
        """The data set whose page shows the figure, or ``None`` (the chapter only)."""
        if self.page == "dataset":
            return dataset
        if self.page == "chapter":
            return None
        if self.page.startswith("param:"):
            value = parameters.get(self.page.split(":", 1)[1])
            return None if value is None else str(value)
        raise ValueError(f"unknown caption page {self.page!r}")


CHAPTER = "chapter"

CAPTIONS: dict[str, dict[str, Caption]] = {
    "01_problem": {
        "overview": Caption("The data set: the true occupancy grid (walls the lidar saw are darker), the true path "
                            "and dead reckoning, which integrates the odometry alone."),
        "one_scan": Caption("One scan in the lidar frame.", CHAPTER),
        "head_angles": Caption("The head angles of all five recordings.", CHAPTER),
        "benchmark_scans": Caption("A Freiburg log's odometry and scans.", CHAPTER),
    },
    "02_kinematics": {
        "ground_removal": Caption("Where the head pitches down, the scan plane meets the floor: the end points that "
                                  "the filter drops as ground before it weighs and maps the scan."),
        "floor_distance": Caption("How far ahead the scan plane meets the floor.", CHAPTER),
        "scan_in_three_frames": Caption("One scan in the lidar, body and world frames.", CHAPTER),
    },
    "03_prediction": {
        "dead_reckoning_drift": Caption("Dead reckoning's position error over time.", CHAPTER),
        "heading_difference": Caption("The additive and the SE(2) motion model.", CHAPTER),
        "cloud_after_excerpt": Caption("The particle cloud after prediction alone.", CHAPTER),
    },
    "07_full_filter": {
        "final_map": Caption("The filter's map at the end of the log, with its path over it, the true path and dead "
                             "reckoning."),
        "error_over_time": Caption("Position error against the truth over time: the filter's estimate and dead "
                                   "reckoning."),
        "neff_over_time": Caption("The effective number of particles at each update, and where the filter resampled."),
        "maps_over_time": Caption("The map at a few moments of the run.", CHAPTER),
    },
    "08_benchmark": {
        "map_with_trajectory": Caption("The map and trajectory of the benchmark profile, with the odometry; a real "
                                       "log has no ground truth to draw."),
        "error_vs_span": Caption("Error of each benchmark relation against the time it spans: odometry's grows with "
                                 "the span, a consistent map's stays flat."),
    },
    "09_ablations": {
        "ablation_ate": Caption("Each improvement of the best profile switched on in the study's configuration, and "
                                "off in the best one: the trajectory error of each."),
        "ablation_relations": Caption("The same ablation on a real log, scored with the benchmark's relations.",
                                      "param:real_log"),
        # the committed sweep (sweeps/results/ablations) is the same on every run: the chapter shows it
        "sweep_effects_data_0": Caption("Paired effects of each improvement on data_0 excerpts, 5 seeds, with "
                                        "bootstrap intervals.", CHAPTER),
        "sweep_effects_data_2": Caption("Paired effects of each improvement on data_2 excerpts, 5 seeds, with "
                                        "bootstrap intervals.", CHAPTER),
    },
    "10_texture": {
        "texture_maps": Caption("The floor's texture: the truth, the map from the true poses and the map from the "
                                "filter's poses; pose error shows as seams and doubled patterns."),
        "texture_error": Caption("Colour error per floor cell, true poses and filter.", CHAPTER),
        "frame": Caption("One RGB-D frame.", CHAPTER),
        "floor_threshold": Caption("The floor threshold against PSNR and coverage.", CHAPTER),
    },
}
"""``{chapter: {figure name: Caption}}`` for every chapter with report runs."""


CHAPTER_ONLY_METRICS: dict[str, tuple[str, ...]] = {
    "01_problem": ("joint_dropped_*", "*_scans"),
}
"""Metrics (``fnmatch`` patterns) that a chapter records the same on every data set: not in the report."""


def caption_for(chapter: str, figure: str) -> Caption:
    """The caption of ``figure`` of ``chapter``; ``KeyError`` naming both when it has none."""
    try:
        return CAPTIONS[chapter][figure]
    except KeyError:
        raise KeyError(f"figure {figure!r} of chapter {chapter!r} has no entry in pfslam.report.captions.CAPTIONS: "
                       "say whether the report shows it, and with which caption") from None


def report_metric(chapter: str, key: str) -> bool:
    """Whether a data-set page and the summary show metric ``key`` of ``chapter``."""
    from fnmatch import fnmatchcase

    return not any(fnmatchcase(key, pat) for pat in CHAPTER_ONLY_METRICS.get(chapter, ()))
