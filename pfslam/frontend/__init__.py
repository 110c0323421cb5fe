"""The front end beyond the study: what makes each update's pose good before the weights are taken.

* :mod:`.scanmatch` — likelihood field and scan matching (the improved proposal's matcher);
* :mod:`.hitmiss` — the matcher's own map: hit counts, and hits against misses (people walking by);
* :mod:`.gating` — when an update is due (every few scans, or after enough motion);
* :mod:`.proposal` — the scan-matching proposal as a component of :class:`pfslam.slam.ParticleSlam`;
* :mod:`.timeoffset` — the odometry's time offset against the scans;
* :mod:`.odomscale` — the odometry's distance scale, estimated online from the filter's path.
"""
