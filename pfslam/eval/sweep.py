"""Sweeps: configurations × seeds × data sets, one ``dask.distributed`` task per run, resumable.

A sweep is written down as a TOML spec (``pfslam sweep SPEC.toml``)::

    name = "best_seeds"
    profiles = ["best"]                       # base configurations (pfslam.profiles.PROFILES)
    seeds = [0, 1, 2, 3, 4]
    datasets = ["data_0", "data_1"]           # simulated data_K (ATE, map F1), "room", or Freiburg logs
    max_scans = 2000                          # optional: the first scans of every data set only
    baseline = "best"                         # optional: what `pfslam sweep summary` compares against

    [set]                                     # optional: changed in every configuration (dotted paths)
    particles = 500

    [grid]                                    # optional: every combination of these values
    "weighting.temperature" = [10.0, 17.0]

    [variants.no-sticky]                      # optional: named configurations beside the profiles
    base = "best"
    "map.sticky" = "none"                     # TOML has no null: "none" is None where a setting may be

A data set is a name or a table: ``"data_K"`` (simulated, made on the worker if missing, scored by ATE
and map F1 against its ground truth), ``"room"`` (:func:`pfslam.sim.room.synthetic_log`, seconds to
make, scored by ATE), a Freiburg log (``"intel"``, ``"fr079"``, ``"mit-csail"``: under
``$PFSLAM_DATA_DIR/freiburg``, scored by the relation error), or ``{name = "mine", log = "x.bag",
relations = "x.relations"}``; any of them with its own ``max_scans``.

:func:`expand` turns a spec into :class:`Run` s (configurations = profiles and variants, each crossed
with the grid, each with ``set`` applied; × seeds × data sets). :func:`run_sweep` submits every run not
yet in the results folder to a ``dask.distributed`` client and writes one Parquet part file per run as
it finishes (``RESULTS/parts/<run id>.parquet``, written to a temporary name and renamed, so a kill
leaves no half file); :func:`read_results` reads the folder back as one table. A run that raises is
submitted once more; if it fails again its row records the error, and the sweep goes on. A rerun of
the same spec skips every run whose row says ``ok`` and tries the failed ones again.

The run's identity (its ``run_id``) is a hash of the configuration (seed aside: ``config_hash``), the
seed and the data set (name, kind, ``max_scans``); file paths and the code's version are recorded in
the row but are not part of it.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import functools
import hashlib
import itertools
import json
import os
import socket
import subprocess
import sys
import time
import tomllib
import traceback
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pyarrow as pa
    from distributed import Client

    from ..config import SlamConfig

PARTS = "parts"
"""The folder of part files inside a results folder."""

PARAM_PREFIX = "param."
"""Columns of the changed settings: ``param.<dotted path>``."""

#: Columns that differ between two executions of the same run (left out when comparing tables).
TIMING_COLUMNS = ("wall_s", "cpu_s", "load_s", "worker_host", "worker_pid", "finished_at", "attempts")

#: The room log's default length (scans) when a spec does not give ``max_scans``.
ROOM_SCANS = 400


# --- the spec ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DataSet:
    """One data set of a sweep.

    Attributes
    ----------
    name : str
        ``data_K``, ``room``, a Freiburg log name, or any name with ``log`` and ``relations``.
    kind : {"simulated", "room", "relations"}
    max_scans : int or None
        Run on the first ``max_scans`` scans only (the room log: its length).
    log, relations : str or None
        Explicit paths of a log with relations (``None``: the Freiburg log of that name).
    """

    name: str
    kind: str
    max_scans: int | None = None
    log: str | None = None
    relations: str | None = None

    def identity(self) -> dict[str, Any]:
        """What makes a run on this data set the same run: name, kind and ``max_scans`` (not paths)."""
        return {"name": self.name, "kind": self.kind, "max_scans": self.max_scans}


@dataclass(frozen=True)
class Configuration:
    """One configuration of a sweep: a label, the base profile, the changes made to it."""

    name: str
    profile: str
    changes: dict[str, Any]
    config: SlamConfig

    @property
    def config_hash(self) -> str:
        """sha256 (16 hex digits) of the configuration without its seed (the seed is a column)."""
        return config_hash(self.config)


@dataclass(frozen=True)
class Run:
    """One run: a configuration with a seed on a data set."""

    configuration: Configuration
    seed: int
    dataset: DataSet

    @property
    def run_id(self) -> str:
        """sha256 (16 hex digits) of the configuration hash, the seed and the data set's identity."""
        key = {"config": self.configuration.config_hash, "seed": self.seed, "dataset": self.dataset.identity()}
        return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]

    def label(self) -> str:
        """``"config | data set | seed S"`` for the terminal."""
        cut = "" if self.dataset.max_scans is None else f"[:{self.dataset.max_scans}]"
        return f"{self.configuration.name} | {self.dataset.name}{cut} | seed {self.seed}"


@dataclass(frozen=True)
class SweepSpec:
    """A parsed spec (see the module docstring); :func:`expand` makes its runs."""

    name: str
    configurations: list[Configuration]
    seeds: list[int]
    datasets: list[DataSet]
    baseline: str | None = None
    params: list[str] = field(default_factory=list)

    def runs(self) -> list[Run]:
        """Every run, configuration-major, then data set, then seed."""
        return [Run(c, s, d) for c in self.configurations for d in self.datasets for s in self.seeds]


def config_hash(config: SlamConfig) -> str:
    """sha256 (16 hex digits) of a configuration's plain values, its seed left out.

    >>> from pfslam.config import SlamConfig
    >>> config_hash(SlamConfig(seed=0)) == config_hash(SlamConfig(seed=7)) != config_hash(SlamConfig(particles=5))
    True
    """
    plain = config.to_dict()
    plain.pop("seed", None)
    return hashlib.sha256(json.dumps(plain, sort_keys=True).encode()).hexdigest()[:16]


def _field_allows_none(config: Any, path: str) -> bool:
    obj = config
    *heads, leaf = path.split(".")
    for h in heads:
        obj = getattr(obj, h)
    types = {f.name: str(f.type) for f in dataclasses.fields(obj)}
    if leaf not in types:
        raise KeyError(f"unknown setting {path!r}")
    return "None" in types[leaf]


def _changes(base: SlamConfig, raw: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Dotted-path changes with ``"none"`` read as ``None`` where the setting may be ``None``."""
    from ..config import NONE_IN_TOML

    out: dict[str, Any] = {}
    for path, value in raw.items():
        if isinstance(value, Mapping):
            raise TypeError(f"{where}: {path!r} must be a value; write nested settings as dotted paths (\"a.b\" = ...)")
        if value == NONE_IN_TOML and path not in ("particles", "seed") and _field_allows_none(base, path):
            value = None
        out[path] = tuple(value) if isinstance(value, list) else value
    return out


def _grid_values(values: Any, path: str) -> list[Any]:
    if not isinstance(values, list) or not values:
        raise TypeError(f"grid: {path!r} must be a non-empty list of values")
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values) and any(isinstance(v, float) for v in values):
        values = [float(v) for v in values]  # one column type in the table
    return values


def _short(value: Any) -> str:
    from .ablation import short

    return short(tuple(value) if isinstance(value, list) else value)


def _dataset(entry: Any, max_scans: int | None, override: int | None = None) -> DataSet:
    from .benchmark import FREIBURG_LOGS

    table = {"name": entry} if isinstance(entry, str) else dict(entry)
    unknown = set(table) - {"name", "max_scans", "log", "relations"}
    if unknown or "name" not in table:
        raise KeyError(f"a data set is a name or a table of name, max_scans, log, relations; got {entry!r}")
    name = str(table["name"])
    n = override if override is not None else table.get("max_scans", max_scans)
    if n is not None and not (isinstance(n, int) and n >= 2):
        raise ValueError(f"{name}: max_scans must be an integer of at least 2, got {n!r}")
    if "log" in table or "relations" in table:
        if "log" not in table or "relations" not in table:
            raise KeyError(f"{name}: give both log and relations")
        return DataSet(name, "relations", n, str(table["log"]), str(table["relations"]))
    if name == "room":
        return DataSet(name, "room", n)
    if name in FREIBURG_LOGS:
        return DataSet(name, "relations", n)
    from ..data import dataset_index

    dataset_index(name)  # data_0 ... data_4, or a clear error
    return DataSet(name, "simulated", n)


def parse_spec(text: str, max_scans: int | None = None) -> SweepSpec:
    """A :class:`SweepSpec` from TOML text (see the module docstring).

    ``max_scans`` overrides every ``max_scans`` of the spec (a shorter sweep of the same spec, for a first
    look; its runs are other runs, with other ids).

    >>> s = parse_spec('profiles = ["best"]\\nseeds = [0, 1]\\ndatasets = ["room"]\\n'
    ...                '[set]\\nparticles = 10\\n[grid]\\n"weighting.temperature" = [10, 17.5]\\n')
    >>> [c.name for c in s.configurations], len(s.runs()), s.params
    (['best · weighting.temperature=10', 'best · weighting.temperature=17.5'], 4, ['particles', 'weighting.temperature'])
    """
    from ..profiles import PROFILES

    data = tomllib.loads(text)
    known = {"name", "profiles", "variants", "seeds", "datasets", "max_scans", "baseline", "set", "grid"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise KeyError(f"unknown key(s) {unknown} in the sweep spec; it may have {sorted(known)}")
    seeds = data.get("seeds", [0])
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)):
        raise ValueError(f"seeds must be a non-empty list of non-negative integers, got {seeds!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds repeat: {seeds}")
    datasets = [_dataset(e, data.get("max_scans"), max_scans) for e in data.get("datasets", [])]
    if not datasets:
        raise ValueError("the sweep spec names no datasets")
    bases: list[tuple[str, str, dict[str, Any]]] = []  # (name, profile, changes)
    for p in data.get("profiles", []):
        if p not in PROFILES:
            raise KeyError(f"profile {p!r} is not one of {sorted(PROFILES)}")
        bases.append((p, p, {}))
    for vname, table in data.get("variants", {}).items():
        table = dict(table)
        profile = table.pop("base", "study")
        if profile not in PROFILES:
            raise KeyError(f"variants.{vname}: base {profile!r} is not one of {sorted(PROFILES)}")
        bases.append((vname, profile, _changes(PROFILES[profile], table, f"variants.{vname}")))
    if not bases:
        raise ValueError("the sweep spec names no profiles and no variants")
    fixed = dict(data.get("set", {}))
    grid = {path: _grid_values(v, path) for path, v in data.get("grid", {}).items()}
    configurations: list[Configuration] = []
    for name, profile, changes in bases:
        base = PROFILES[profile]
        fixed_changes = _changes(base, fixed, "set")
        for combo in itertools.product(*grid.values()):
            point = _changes(base, dict(zip(grid, combo)), "grid")
            all_changes = {**fixed_changes, **changes, **point}
            label = " · ".join([name, *(f"{k}={_short(v)}" for k, v in point.items())])
            try:
                cfg = base.with_(all_changes)
            except (ValueError, TypeError, KeyError) as e:
                raise ValueError(f"configuration {label!r}: {e}") from None
            configurations.append(Configuration(label, profile, all_changes, cfg))
    names = [c.name for c in configurations]
    if len(set(names)) != len(names):
        raise ValueError(f"configuration names repeat: {names}")
    params = list(dict.fromkeys(k for c in configurations for k in c.changes))
    baseline = data.get("baseline")
    if baseline is not None and baseline not in names:
        raise KeyError(f"baseline {baseline!r} is not one of the configurations {names}")
    return SweepSpec(str(data.get("name", "sweep")), configurations, list(seeds), datasets, baseline, params)


def load_spec(path: str | os.PathLike[str], max_scans: int | None = None) -> SweepSpec:
    """:func:`parse_spec` of a file."""
    return parse_spec(Path(path).read_text(), max_scans)


# --- one run, on a worker -------------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def code_version() -> dict[str, str | None]:
    """``pfslam_version`` and ``git_commit`` (``-dirty`` when tracked files have changes), read once per process (at its first run)."""
    from .. import __version__

    here = Path(__file__).resolve().parent
    commit: str | None = None
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        if out.returncode == 0:
            commit = out.stdout.strip()
            dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                                   capture_output=True, text=True, timeout=10)
            if dirty.returncode == 0 and dirty.stdout.strip():
                commit += "-dirty"
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"pfslam_version": __version__, "git_commit": commit}


@functools.lru_cache(maxsize=2)
def _load(kind: str, name: str, max_scans: int | None, log_path: str | None, rel_path: str | None,
          sim_dir: str | None, data_dir: str | None) -> tuple[Any, Any]:
    """The log and what scores it (truth or relations), cached per worker process (runs of one data set
    in a row load it once)."""
    if kind == "room":
        from ..sim.room import synthetic_log

        room_log, true_pose = synthetic_log(scans=ROOM_SCANS if max_scans is None else max_scans)
        return room_log, true_pose
    log: Any
    truth: Any
    if kind == "simulated":
        from ..data import sim_dir as find_sim_dir
        from ..sim.make import load_dataset, simulate

        root = find_sim_dir(sim_dir)
        joints = None if data_dir is None else Path(data_dir) / "thor-joint"
        simulate(name, root, joint_dir=joints if joints is not None and joints.is_dir() else None, overview=False)
        log, truth = load_dataset(root, name)
    else:
        from .benchmark import _freiburg_paths, load_log
        from .metrics import read_relations

        if log_path is None or rel_path is None:
            lp, rp = _freiburg_paths(name, data_dir)
        else:
            lp, rp = Path(log_path), Path(rel_path)
        log, truth = load_log(lp), read_relations(rp)
    return (log if max_scans is None else log.slice(0, max_scans)), truth


def execute_run(task: Mapping[str, Any]) -> dict[str, Any]:
    """Run one sweep task (a plain dict made by :func:`task_payload`) and return its metrics.

    Runs on a Dask worker. Raises whatever the run raises (the driver records it).

    Returns
    -------
    dict
        The metrics (``ate_rmse_m`` and ``map_f1`` on simulated sets, ``ate_rmse_m`` on the room log, the
        relation summary on logs with relations), ``scans``, ``wall_s`` and ``cpu_s`` (the run alone),
        ``load_s`` (reading the data set; 0 when the worker had it already), ``worker_host``,
        ``worker_pid``, ``pfslam_version``, ``git_commit``.
    """
    from ..config import SlamConfig
    from .ablation import score_relations, score_simulated

    version = code_version()  # the code this process runs (before anything can change the work tree)
    ds = task["dataset"]
    cfg = SlamConfig.from_dict(task["config"])
    wall0 = time.perf_counter()
    log, truth = _load(ds["kind"], ds["name"], ds["max_scans"], ds["log"], ds["relations"], task["sim_dir"], task["data_dir"])
    load_s = time.perf_counter() - wall0
    if ds["kind"] == "simulated":
        scores = score_simulated(log, truth, cfg)
    elif ds["kind"] == "room":
        from ..slam import run
        from .metrics import ate_rmse

        cpu0, wall1 = time.process_time(), time.perf_counter()
        result = run(log, cfg)
        scores = {"ate_rmse_m": ate_rmse(result.pose, truth), "wall_s": time.perf_counter() - wall1,
                  "cpu_s": time.process_time() - cpu0}
    else:
        scores = score_relations(log, truth, cfg)
    scores.pop("result", None)
    metrics = {k: (float(v) if isinstance(v, float) else v) for k, v in scores.items()}
    return {**metrics, "scans": len(log), "load_s": load_s, "worker_host": socket.gethostname(), "worker_pid": os.getpid(),
            **version}


def run_task(task: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`execute_run`, with an exception returned as ``{"error": type, message and traceback}``
    (and where it ran) instead of raised: the driver decides to retry or record it, and the worker's log
    stays quiet. What Dask submits."""
    wall0 = time.perf_counter()
    try:
        return execute_run(task)
    except Exception as e:  # noqa: BLE001 - every failure of a run is recorded, none stops the sweep
        return {"error": f"{type(e).__name__}: {e}\n{traceback.format_exc()}".strip(), "wall_s": time.perf_counter() - wall0,
                "worker_host": socket.gethostname(), "worker_pid": os.getpid(), **code_version()}


def task_payload(run: Run, sim_dir: str | None, data_dir: str | None) -> dict[str, Any]:
    """The plain values a worker needs for one run (no pfslam objects cross the wire)."""
    return {"run_id": run.run_id, "config": run.configuration.config.with_(seed=run.seed).to_dict(),
            "dataset": dataclasses.asdict(run.dataset), "sim_dir": sim_dir, "data_dir": data_dir}


# --- the table ------------------------------------------------------------------------------------


def _param_value(value: Any) -> Any:
    if isinstance(value, (tuple, list)):
        return json.dumps(list(value))
    return value


def make_row(spec_name: str, run: Run, outcome: Mapping[str, Any], status: str, error: str | None,
             attempts: int, params: Sequence[str]) -> dict[str, Any]:
    """One row of the results table (see :func:`run_sweep`)."""
    cfg = run.configuration
    row: dict[str, Any] = {
        "sweep": spec_name, "run_id": run.run_id, "config_name": cfg.name, "profile": cfg.profile,
        "config_hash": cfg.config_hash, "config_json": json.dumps(cfg.config.with_(seed=run.seed).to_dict(), sort_keys=True),
        "seed": run.seed, "dataset": run.dataset.name, "dataset_kind": run.dataset.kind, "max_scans": run.dataset.max_scans,
        "status": status, "error": error, "attempts": attempts,
    }  # fmt: skip
    for p in params:
        row[PARAM_PREFIX + p] = _param_value(cfg.changes.get(p, dict(cfg.config.leaves()).get(p)))
    row.update(outcome)
    row["finished_at"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    return row


def write_part(results: str | os.PathLike[str], row: Mapping[str, Any]) -> Path:
    """Write one row as ``RESULTS/parts/<run id>.parquet`` (to a temporary name first, then renamed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = Path(results) / PARTS
    parts.mkdir(parents=True, exist_ok=True)
    types = {"max_scans": pa.int64(), "error": pa.string(), "worker_pid": pa.int64(), "scans": pa.int64(),
             "wall_s": pa.float64(), "cpu_s": pa.float64(), "load_s": pa.float64(), "worker_host": pa.string(), "pfslam_version": pa.string(),
             "git_commit": pa.string()}  # fmt: skip
    fields = []
    for k, v in row.items():
        t = types.get(k)
        if t is None:
            t = pa.float64() if v is None or isinstance(v, float) else pa.scalar(v).type
        fields.append(pa.field(k, t))
    table = pa.Table.from_pylist([dict(row)], schema=pa.schema(fields))
    final = parts / f"{row['run_id']}.parquet"
    tmp = parts / f".{row['run_id']}.{os.getpid()}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, final)
    return final


def read_results(results: str | os.PathLike[str]) -> pa.Table:
    """Every finished run of a results folder (or one Parquet file) as one table, sorted by ``run_id``.

    Part files whose columns differ (a failed run has no metrics, a data set of another kind has other
    metrics) are combined with the missing values null.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(results)
    files = [path] if path.is_file() else sorted((path / PARTS).glob("*.parquet"))
    if not files:
        return pa.table({"run_id": pa.array([], pa.string()), "status": pa.array([], pa.string())})
    tables = _common_param_types([pq.read_table(f) for f in files])
    table = pa.concat_tables(tables, promote_options="permissive")
    return table.sort_by("run_id")


def _common_param_types(tables: list[pa.Table]) -> list[pa.Table]:
    """A ``param.`` column that is text in some parts (a tuple, as JSON) and a number in others (a scalar
    of the same setting, e.g. ``motion.noise.std`` = 0.03 beside [0.001, 0.001, 0.001]) becomes text in
    all of them, the numbers written as JSON too; the types the parts agree on are kept."""
    import pyarrow as pa

    kinds: dict[str, set[str]] = {}
    for t in tables:
        for f in t.schema:
            if f.name.startswith(PARAM_PREFIX) and not pa.types.is_null(f.type):
                kinds.setdefault(f.name, set()).add("text" if pa.types.is_string(f.type) else "other")
    mixed = {name for name, k in kinds.items() if k == {"text", "other"}}
    if not mixed:
        return tables
    out = []
    for t in tables:
        for name in mixed & set(t.column_names):
            if not pa.types.is_string(t.schema.field(name).type):
                values = [None if v is None else json.dumps(v) for v in t.column(name).to_pylist()]
                t = t.set_column(t.column_names.index(name), name, pa.array(values, pa.string()))
        out.append(t)
    return out


def done_runs(results: str | os.PathLike[str]) -> set[str]:
    """``run_id`` of every run whose row says ``ok`` (a rerun skips them)."""
    table = read_results(results)
    if table.num_rows == 0:
        return set()
    return {r for r, s in zip(table.column("run_id").to_pylist(), table.column("status").to_pylist()) if s == "ok"}


# --- the driver -----------------------------------------------------------------------------------


@dataclass
class SweepStats:
    """What one call of :func:`run_sweep` did."""

    total: int = 0
    skipped: int = 0
    submitted: int = 0
    ok: int = 0
    failed: int = 0
    retried: int = 0
    run_ids: list[str] = field(default_factory=list)


def _metric_text(outcome: Mapping[str, Any]) -> str:
    keys = [k for k in ("ate_rmse_m", "map_f1", "relations_trans_mean_m") if k in outcome]
    return ", ".join(f"{k} {outcome[k]:.4g}" for k in keys)


def run_sweep(spec: SweepSpec, results: str | os.PathLike[str], client: Client, retries: int = 1,
              sim_dir: str | None = None, data_dir: str | None = None, log: Any = None) -> SweepStats:
    """Run every run of ``spec`` not yet ``ok`` in ``results`` on a Dask ``client``.

    Parameters
    ----------
    spec : SweepSpec
    results : path
        The results folder (made if missing): ``parts/<run id>.parquet`` per finished run.
    client : distributed.Client
        A client of a ``LocalCluster`` or of an existing cluster.
    retries : int
        A failed run is submitted again this many times before its error is recorded.
    sim_dir, data_dir : str, optional
        Where the workers find the simulated data sets and the real data (default: this process's
        ``$PFSLAM_SIM_DIR`` / ``$PFSLAM_DATA_DIR``, resolved here so that every worker uses the same).
    log : file, optional
        Where progress goes, one line per finished run (default: standard error; ``False``: nowhere).

    Returns
    -------
    SweepStats
    """
    from distributed import as_completed

    from ..data import data_dir as find_data_dir, sim_dir as find_sim_dir

    out = (lambda *a: None) if log is False else functools.partial(print, file=log or sys.stderr, flush=True)
    sim = str(Path(sim_dir if sim_dir is not None else find_sim_dir()).resolve())
    found = find_data_dir(data_dir)
    data = None if found is None else str(Path(found).resolve())
    Path(results).mkdir(parents=True, exist_ok=True)
    runs = spec.runs()
    done = done_runs(results)
    todo = [r for r in runs if r.run_id not in done]
    stats = SweepStats(total=len(runs), skipped=len(runs) - len(todo), submitted=len(todo))
    out(f"sweep {spec.name}: {len(runs)} runs, {stats.skipped} already done, {len(todo)} to run on "
        f"{len(client.scheduler_info().get('workers', {}))} worker(s)")
    futures: dict[Any, tuple[Run, int]] = {}
    token = uuid.uuid4().hex[:8]  # task keys of this invocation: two sweeps on one scheduler never share one
    ac = as_completed()
    for run in todo:
        fut = client.submit(run_task, task_payload(run, sim, data), key=f"pfslam-run-{run.run_id}-{token}-1", pure=False)
        futures[fut] = (run, 1)
        ac.add(fut)
    t0, finished = time.perf_counter(), 0
    for fut in ac:
        run, attempt = futures.pop(fut)
        if fut.status == "finished":
            outcome = fut.result()
            error = outcome.pop("error", None)
        else:  # the task itself could not run (a worker died: KilledWorker, a lost connection...)
            exc = fut.exception()
            outcome, error = {}, f"{type(exc).__name__}: {exc}"
        if error is not None and attempt <= retries:
            stats.retried += 1
            out(f"  retry {run.label()}: {error.splitlines()[0]}")
            again = client.submit(run_task, task_payload(run, sim, data), key=f"pfslam-run-{run.run_id}-{token}-{attempt + 1}",
                                  pure=False)
            futures[again] = (run, attempt + 1)
            ac.add(again)
            fut.release()
            continue
        status = "ok" if error is None else "error"
        fut.release()
        write_part(results, make_row(spec.name, run, outcome, status, error, attempt, spec.params))
        finished += 1
        stats.run_ids.append(run.run_id)
        if status == "ok":
            stats.ok += 1
        else:
            stats.failed += 1
        elapsed = time.perf_counter() - t0
        eta = elapsed / finished * (len(todo) - finished)
        what = _metric_text(outcome) if status == "ok" else (error or "").splitlines()[0]
        host = outcome.get("worker_host", "")
        wall = f"{outcome['wall_s']:.1f} s on {host}" if "wall_s" in outcome else "no worker"
        wall += "" if attempt == 1 else f", attempt {attempt}"
        out(f"[{finished}/{len(todo)}] {status:5s} {run.label()}: {what} ({wall}; ETA {eta:.0f} s)")
    out(f"sweep {spec.name}: {stats.ok} ok, {stats.failed} failed, {stats.skipped} skipped -> {results}")
    return stats


#: The workers' environment: one numba thread each (the cluster has one worker per core).
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def local_cluster(workers: int | None = None, dashboard_address: str | None = ":8787") -> Any:
    """A ``LocalCluster``: ``workers`` processes (default: one per core), one thread and one numba
    thread each (:data:`WORKER_ENV`). ``dashboard_address=None``: no dashboard."""
    from distributed import LocalCluster

    n = workers if workers is not None else (os.cpu_count() or 1)
    # without a dashboard the scheduler still serves /health and /metrics, by default on :8787, and warns
    # when another cluster has that port: a random port then
    http = {} if dashboard_address is not None else {"dashboard_address": "127.0.0.1:0"}
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, env=dict(WORKER_ENV),
                        dashboard_address=dashboard_address, host="127.0.0.1", scheduler_kwargs=http)


# --- the command line -----------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``pfslam sweep SPEC.toml`` and ``pfslam sweep summary RESULTS``."""
    parser.add_argument("target", metavar="SPEC.toml | summary", help="a sweep spec to run, or 'summary'")
    parser.add_argument("results_arg", nargs="?", metavar="RESULTS", help="summary: the results folder")
    run = parser.add_argument_group("running a sweep")
    run.add_argument("--out", default=None, help="results folder (default: build/sweeps/<spec name>)")
    run.add_argument("--scheduler", default=None, metavar="ADDRESS",
                     help="an existing Dask scheduler (tcp://host:8786); default: a LocalCluster on this machine")
    run.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one per core)")
    run.add_argument("--dashboard", default=":8787", metavar="ADDRESS",
                     help="LocalCluster dashboard address (default :8787; 'none': off)")
    run.add_argument("--max-scans", type=int, default=None, help="override the spec's max_scans (a shorter sweep)")
    run.add_argument("--datasets", nargs="+", default=None, metavar="NAME",
                     help="run only these of the spec's data sets (their runs are the same runs as in the whole sweep)")
    run.add_argument("--retries", type=int, default=1, help="submit a failed run again this many times (default 1)")
    run.add_argument("--sim-dir", default=None, help="simulated data sets (default $PFSLAM_SIM_DIR)")
    run.add_argument("--data-dir", default=None, help="real data (default $PFSLAM_DATA_DIR)")
    summ = parser.add_argument_group("summary")
    summ.add_argument("--baseline", default=None, help="configuration the effects are measured against (default: the spec's)")
    summ.add_argument("--metrics", nargs="*", default=None, help="metrics to summarise (default: every metric present)")
    summ.add_argument("--bootstrap", type=int, default=10_000, help="bootstrap resamples (default 10000)")
    summ.add_argument("--seed", type=int, default=0, help="the bootstrap's rng seed (default 0)")
    summ.add_argument("--summary-out", default=None, help="where summary.md/.html/.png go (default: RESULTS)")


def main(args: argparse.Namespace) -> int:
    """Run ``pfslam sweep``."""
    if args.target == "summary":
        from .sweep_summary import main_summary

        if args.results_arg is None:
            raise SystemExit("pfslam sweep summary RESULTS: give the results folder")
        return main_summary(args)
    if args.results_arg is not None:
        raise SystemExit(f"pfslam sweep SPEC.toml takes one spec; got also {args.results_arg!r}")
    try:
        spec = load_spec(args.target, args.max_scans)
    except (KeyError, ValueError, TypeError, tomllib.TOMLDecodeError) as e:
        raise SystemExit(f"pfslam sweep {args.target}: {e}") from None
    if args.datasets is not None:
        unknown = sorted(set(args.datasets) - {d.name for d in spec.datasets})
        if unknown:
            raise SystemExit(f"pfslam sweep: --datasets {unknown} are not in the spec ({[d.name for d in spec.datasets]})")
        spec = dataclasses.replace(spec, datasets=[d for d in spec.datasets if d.name in args.datasets])
    results = Path(args.out) if args.out is not None else Path("build") / "sweeps" / spec.name
    results.mkdir(parents=True, exist_ok=True)
    (results / "spec.toml").write_text(Path(args.target).read_text())
    from distributed import Client

    if args.scheduler is not None:
        with Client(args.scheduler) as client:
            print(f"scheduler {args.scheduler}; dashboard {client.dashboard_link}", file=sys.stderr, flush=True)
            stats = run_sweep(spec, results, client, args.retries, args.sim_dir, args.data_dir)
    else:
        dash = None if str(args.dashboard).lower() == "none" else args.dashboard
        with local_cluster(args.workers, dash) as cluster, Client(cluster) as client:
            if dash is not None:
                print(f"dashboard {client.dashboard_link}", file=sys.stderr, flush=True)
            stats = run_sweep(spec, results, client, args.retries, args.sim_dir, args.data_dir)
    return 0 if stats.failed == 0 else 1


__all__ = ["SweepSpec", "Run", "DataSet", "Configuration", "parse_spec", "load_spec", "expand", "run_sweep",
           "read_results", "done_runs", "local_cluster", "execute_run", "config_hash"]


def expand(spec: SweepSpec) -> list[Run]:
    """Every run of a spec (:meth:`SweepSpec.runs`)."""
    return spec.runs()

