"""The back end: a pose graph of the update poses and the loops it closes (one-particle runs).

* :mod:`.posegraph` — sparse Gauss-Newton / Levenberg-Marquardt with robust loop edges;
* :mod:`.loopclosure` — scan-to-submap search (branch and bound) and the closure's gates;
* :mod:`.graphmap` — the graph of one run as a component of :class:`pfslam.slam.ParticleSlam`.
"""
