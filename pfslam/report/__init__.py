"""The book and its report: what chapters record (:mod:`.outputs`), the papermill driver that executes
them and builds the book (:mod:`.driver`, ``python -m pfslam.report``), the report's pages
(:mod:`.pages`, :mod:`.summary`, :mod:`.captions`, :mod:`.numbers`) and papermill's engine without the Output-widget deadlock (:mod:`.papermill_engine`).

Chapters import the two recording helpers from here: ``from pfslam.report import save_figure, record_metric``.
"""

from .outputs import load_arrays, load_metrics, output_dir, record_metric, save_arrays, save_figure

__all__ = ["save_figure", "record_metric", "save_arrays", "load_metrics", "load_arrays", "output_dir"]
