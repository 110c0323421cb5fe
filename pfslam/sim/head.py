"""Synthetic head motion, for when the real THOR joint recordings are absent.

The real recordings (``train_joint0.mat`` … ``train_joint4.mat``) hold the head still for tens of seconds
at a few pitch levels and move it in short ramps; the neck yaw is zero except for brief glances (data_3,
data_4). :func:`synthetic_head_motion` draws a recording with those statistics, per data set
(:data:`HEAD_STATS`), at the recorder's rate of about 119 Hz, with clean, strictly increasing stamps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..data import dataset_index

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class HeadStats:
    """How a data set's head moves (numbers read off the real recording of that data set).

    Attributes
    ----------
    duration_s : float
        Length of the recording.
    pitch_levels_rad : tuple of float
        Pitch levels the head dwells at (positive looks down); the recording starts at the first.
    pitch_dwell_s : float
        Mean dwell time at a level (exponential).
    look_down_rad : float
        Pitch of short look-downs (0 for none); ``look_downs`` of them, 2–5 s each.
    look_downs : int
    yaw_glance_rad : float
        Largest neck yaw of a glance (0 for none); glances last 3–10 s, ``glances`` of them.
    glances : int
    jitter_rad : float
        Standard deviation of the sample-to-sample servo jitter.
    rate_rad_s : float
        Speed of the head's moves between levels.
    start_unix_s : float
        First stamp (Unix time, like the course's files).
    """

    duration_s: float
    pitch_levels_rad: tuple[float, ...]
    pitch_dwell_s: float
    look_down_rad: float
    look_downs: int
    yaw_glance_rad: float
    glances: int
    jitter_rad: float
    rate_rad_s: float = 0.6
    start_unix_s: float = 1.4e9


#: Per data set, from the real recordings (see ``thor-joint/README.md`` of the shared data); durations are
#: those of the repaired time lines (a glitch at the end of a raw file hides up to 10 s).
HEAD_STATS: dict[str, HeadStats] = {
    "data_0": HeadStats(322.17, (0.013, 0.19, 0.10), 70.0, 0.71, 1, 0.0, 0, 3e-5, start_unix_s=1230769061.9),
    "data_1": HeadStats(854.52, (0.0, 0.015, 0.03), 120.0, 0.0, 0, 0.022, 6, 1e-4, start_unix_s=1425762818.4),
    "data_2": HeadStats(319.76, (0.0,), 1e9, 0.0, 0, 0.0, 0, 6e-5, start_unix_s=1426613272.3),
    "data_3": HeadStats(296.97, (0.28, 0.37, 0.19, 0.54, 0.63), 25.0, 0.63, 2, 0.436, 3, 2e-4,
                        start_unix_s=1426800945.1),
    "data_4": HeadStats(702.14, (0.19, 0.11, 0.28, 0.45, 0.63), 60.0, 0.63, 2, 1.3, 4, 2e-4,
                        start_unix_s=1427147846.6),
}

SAMPLE_PERIOD_S = 0.0084  # the recorder's median step


def _ramp_track(t: F64, times: list[float], values: list[float], rate: float) -> F64:
    """Piecewise-constant targets ``values[i]`` from ``times[i]``, reached by ramps of slope ``rate``."""
    out = np.full_like(t, values[0])
    for i in range(1, len(times)):
        prev = float(np.interp(times[i], t, out)) if len(t) else values[i - 1]
        dv = values[i] - prev
        dur = abs(dv) / rate if rate > 0 else 0.0
        after = t >= times[i]
        frac = np.clip((t[after] - times[i]) / max(dur, 1e-9), 0.0, 1.0)
        out[after] = prev + frac * dv
    return out


def synthetic_head_motion(dataset: str, rng: np.random.Generator,
                          duration_s: float | None = None) -> tuple[F64, F64]:
    """A head recording for ``dataset`` with the statistics of its real one.

    Parameters
    ----------
    dataset : str
        ``data_0`` … ``data_4``.
    rng : numpy.random.Generator
    duration_s : float, optional
        Shorter (or longer) than the real recording, for tests.

    Returns
    -------
    ts_s : (N,) ndarray of float64
        Strictly increasing Unix stamps, seconds.
    head_angles_rad : (2, N) ndarray of float64
        Row 0 neck yaw, row 1 head pitch.

    Examples
    --------
    >>> ts, ang = synthetic_head_motion("data_3", np.random.default_rng(0), duration_s=10.0)
    >>> ang.shape[0], bool(np.all(np.diff(ts) > 0)), round(float(ts[-1] - ts[0]))
    (2, True, 10)
    """
    dataset_index(dataset)
    st = HEAD_STATS[dataset]
    dur = st.duration_s if duration_s is None else float(duration_s)
    n = int(np.floor(dur / SAMPLE_PERIOD_S)) + 1
    t = np.arange(n) * SAMPLE_PERIOD_S
    t = t + np.concatenate([[0.0], rng.uniform(-2e-4, 2e-4, n - 1)])  # recorder jitter, still increasing
    # pitch: dwell at levels, ramp between them
    times, values = [0.0], [st.pitch_levels_rad[0]]
    while times[-1] < dur and len(st.pitch_levels_rad) > 1:
        times.append(times[-1] + float(rng.exponential(st.pitch_dwell_s)) + 5.0)
        choices = [v for v in st.pitch_levels_rad if v != values[-1]]
        values.append(float(rng.choice(choices)))
    pitch = _ramp_track(t, times, values, st.rate_rad_s)
    for _ in range(st.look_downs):
        t0 = float(rng.uniform(0.1, 0.9) * dur)
        length = float(rng.uniform(2.0, 5.0))
        base = float(np.interp(t0, t, pitch))
        bump = _ramp_track(t, [0.0, t0, t0 + length], [0.0, st.look_down_rad - base, 0.0], st.rate_rad_s)
        pitch = pitch + bump
    top = max(max(st.pitch_levels_rad), st.look_down_rad)
    pitch = np.minimum(pitch, top)  # a look-down during a level change does not overshoot
    yaw = np.zeros_like(t)
    for _ in range(st.glances):
        t0 = float(rng.uniform(0.1, 0.9) * dur)
        length = float(rng.uniform(3.0, 10.0))
        amp = float(rng.uniform(0.4, 1.0) * st.yaw_glance_rad * rng.choice([-1.0, 1.0]))
        yaw = yaw + _ramp_track(t, [0.0, t0, t0 + length], [0.0, amp, 0.0], st.rate_rad_s)
    yaw = yaw + rng.normal(0.0, st.jitter_rad, n)
    pitch = pitch + rng.normal(0.0, st.jitter_rad, n)
    return st.start_unix_s + t, np.stack([yaw, pitch])
