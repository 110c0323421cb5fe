"""How well and how fast: metrics, the real benchmark, published numbers, ablations, speed.

* :mod:`.metrics` — ATE, RPE, map F1, benchmark relations;
* :mod:`.evaluate` — ``pfslam evaluate`` (a TUM trajectory against relations);
* :mod:`.benchmark` — the Freiburg logs scored (``python -m pfslam.eval.benchmark``);
* :mod:`.published` — the published scores of other systems on those logs;
* :mod:`.ablation` — what each difference between two configurations is worth;
* :mod:`.bench` — ``pfslam bench`` (kernel and end-to-end speed).
"""
