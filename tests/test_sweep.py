"""Sweeps on Dask (issue 14): the spec, the table, resuming after a kill, failures, the summary.

The fast tests use the synthetic room log (seconds, no files) and an in-process Dask cluster; the slow
ones start real 2-worker ``LocalCluster`` s (worker processes), kill a sweep partway and resume it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

from pfslam.eval import sweep as sw
from pfslam.eval import sweep_summary as ss

ROOM_SPEC = """
name = "tiny"
profiles = ["best"]
seeds = [0, 1]
datasets = [{{name = "room", max_scans = {scans}}}]
baseline = "best · weighting.temperature=17"
[set]
particles = {particles}
[grid]
"weighting.temperature" = [{temps}]
"""

MISSING = '{name = "missing", log = "/nonexistent/pfslam-test.bag", relations = "/nonexistent/pfslam-test.relations"}'


def room_spec(scans: int = 60, particles: int = 8, temps: str = "10, 17.0", seeds: str = "0, 1", extra_data: str = "") -> str:
    text = ROOM_SPEC.format(scans=scans, particles=particles, temps=temps).replace("seeds = [0, 1]", f"seeds = [{seeds}]")
    if extra_data:
        text = text.replace(f"max_scans = {scans}}}]", f"max_scans = {scans}}}, {extra_data}]")
    return text


def comparable(table: pa.Table) -> list[dict]:
    """The table's rows without what differs between two executions (timings, host, pid, attempts)."""
    keep = [c for c in table.column_names if c not in sw.TIMING_COLUMNS]
    return table.select(keep).sort_by("run_id").to_pylist()


# --- the spec ------------------------------------------------------------------------------------


def test_spec_expands_profiles_variants_grid_seeds_and_datasets():
    spec = sw.parse_spec("""
name = "s"
profiles = ["best", "study"]
seeds = [0, 3]
datasets = ["room", {name = "data_1", max_scans = 500}, "intel"]
max_scans = 100
[set]
particles = 30
[grid]
"weighting.temperature" = [5, 17.5]
[variants.loose]
base = "best"
"map.sticky" = "none"
""")
    assert [c.name for c in spec.configurations] == [
        "best · weighting.temperature=5", "best · weighting.temperature=17.5",
        "study · weighting.temperature=5", "study · weighting.temperature=17.5",
        "loose · weighting.temperature=5", "loose · weighting.temperature=17.5"]
    runs = spec.runs()
    assert len(runs) == 6 * 2 * 3
    assert [(d.name, d.kind, d.max_scans) for d in spec.datasets] == [
        ("room", "room", 100), ("data_1", "simulated", 500), ("intel", "relations", 100)]
    loose = spec.configurations[4].config
    assert loose.map.sticky is None and loose.particles == 30 and loose.weighting.temperature == 5.0
    assert isinstance(spec.configurations[0].changes["weighting.temperature"], float)  # one column type
    assert spec.params == ["particles", "weighting.temperature", "map.sticky"]
    assert len({r.run_id for r in runs}) == len(runs)


def test_run_identity_is_configuration_seed_and_dataset():
    a = sw.parse_spec(room_spec()).runs()
    b = sw.parse_spec(room_spec()).runs()
    assert [r.run_id for r in a] == [r.run_id for r in b]  # stable across parses (a rerun finds its rows)
    assert a[0].configuration.config_hash == a[1].configuration.config_hash  # seeds share the hash
    assert a[0].run_id != a[1].run_id
    shorter = sw.parse_spec(room_spec(), max_scans=30).runs()
    assert not {r.run_id for r in a} & {r.run_id for r in shorter}  # a cut data set is another run


@pytest.mark.parametrize("text, message", [
    ('profiles = ["nope"]\ndatasets = ["room"]', "profile 'nope'"),
    ('profiles = ["best"]\ndatasets = ["data_9"]', "data_0"),
    ('profiles = ["best"]\ndatasets = ["room"]\nbaseline = "x"', "baseline 'x'"),
    ('profiles = ["best"]\ndatasets = ["room"]\nseeds = [1, 1]', "seeds repeat"),
    ('profiles = ["best"]\ndatasets = ["room"]\n[grid]\n"weighting.temperatur" = [1.0]', "temperatur"),
    ('profiles = ["best"]\ndatasets = ["room"]\nwhat = 1', "unknown key"),
])
def test_bad_specs_say_what_is_wrong(text, message):
    with pytest.raises((KeyError, ValueError, TypeError), match=message):
        sw.parse_spec(text)


# --- the table -----------------------------------------------------------------------------------


def test_parts_round_trip_and_only_ok_rows_count_as_done(tmp_path):
    spec = sw.parse_spec(room_spec(extra_data=MISSING))
    runs = spec.runs()
    ok = sw.make_row(spec.name, runs[0], {"ate_rmse_m": 0.02, "scans": 60, "wall_s": 1.0, "worker_host": "h"}, "ok", None, 1, spec.params)
    bad = sw.make_row(spec.name, runs[1], {}, "error", "FileNotFoundError: x", 2, spec.params)
    sw.write_part(tmp_path, ok)
    sw.write_part(tmp_path, bad)
    (tmp_path / sw.PARTS / ".half-written.123.tmp").write_bytes(b"PAR1")  # what a kill mid-write leaves
    table = sw.read_results(tmp_path)
    assert table.num_rows == 2
    assert sw.done_runs(tmp_path) == {runs[0].run_id}
    rows = {r["run_id"]: r for r in table.to_pylist()}
    assert rows[runs[1].run_id]["ate_rmse_m"] is None and rows[runs[1].run_id]["attempts"] == 2
    assert rows[runs[0].run_id]["param.weighting.temperature"] == 10.0
    assert rows[runs[0].run_id]["param.particles"] == 8


@pytest.mark.slow
def test_in_process_sweep_skips_done_runs_and_records_failures(tmp_path):
    from distributed import Client, LocalCluster

    spec = sw.parse_spec(room_spec(extra_data=MISSING))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as cluster, Client(cluster) as client:
        first = sw.run_sweep(spec, tmp_path, client, log=False)
        again = sw.run_sweep(spec, tmp_path, client, log=False)
    assert (first.total, first.ok, first.failed, first.retried) == (8, 4, 4, 4)
    assert (again.skipped, again.submitted, again.ok, again.failed) == (4, 4, 0, 4)  # failed runs are tried again
    table = sw.read_results(tmp_path)
    assert table.num_rows == 8  # one row per run, whatever the attempts
    errors = [r for r in table.to_pylist() if r["status"] == "error"]
    assert len(errors) == 4 and all("/nonexistent/pfslam-test.bag" in r["error"] and r["attempts"] == 2 for r in errors)
    good = [r for r in table.to_pylist() if r["status"] == "ok"]
    assert all(0 < r["ate_rmse_m"] < 0.5 and r["scans"] == 60 and r["git_commit"] for r in good)


# --- the summary ---------------------------------------------------------------------------------


def _fake_table() -> pa.Table:
    rows = []
    rng = np.random.default_rng(1)
    for seed in range(5):
        base = 0.1 + 0.01 * rng.standard_normal()
        for cfg, value in (("base", base), ("better", base - 0.03)):
            rows.append({"run_id": f"{cfg}{seed}", "config_name": cfg, "dataset": "d", "seed": seed, "status": "ok",
                         "ate_rmse_m": value, "map_f1": 0.8})
    rows.append({"run_id": "x", "config_name": "better", "dataset": "d", "seed": 9, "status": "error",
                 "ate_rmse_m": None, "map_f1": None})
    return pa.Table.from_pylist(rows)


def test_summary_cells_and_paired_effects():
    table = _fake_table()
    s = ss.summarize(table, baseline="base", n_boot=2000, seed=0)
    assert s.metrics == ["ate_rmse_m", "map_f1"]
    cell = next(c for c in s.cells if c.config_name == "better" and c.metric == "ate_rmse_m")
    values = [r["ate_rmse_m"] for r in table.to_pylist() if r["config_name"] == "better" and r["status"] == "ok"]
    assert cell.n == 5 and cell.failed == 1
    assert cell.mean == pytest.approx(np.mean(values)) and cell.median == pytest.approx(np.median(values))
    assert min(values) <= cell.ci_low < cell.mean < cell.ci_high <= max(values)
    eff = next(e for e in s.effects if e.metric == "ate_rmse_m")
    # the difference is -0.03 on every seed: the paired interval is that point, however noisy each cell
    assert (eff.pairs, eff.mean_diff, eff.ci_low, eff.ci_high) == (5, pytest.approx(-0.03), pytest.approx(-0.03), pytest.approx(-0.03))
    assert ss.summarize(table, baseline="base", n_boot=2000, seed=0).markdown == s.markdown  # explicit rng seed
    assert "| better | d | ATE RMSE (m) | 5 |" in s.markdown


def test_summary_command_writes_table_html_and_figure(tmp_path, capsys):
    import pyarrow.parquet as pq

    from pfslam.cli import main

    pq.write_table(_fake_table(), tmp_path / "results.parquet")
    assert main(["sweep", "summary", str(tmp_path / "results.parquet"), "--baseline", "base", "--bootstrap", "500"]) == 0
    assert "Against `base`" in capsys.readouterr().out
    for name in ("summary.md", "summary.html", "summary.png"):
        assert (tmp_path / name).stat().st_size > 100


# --- real worker processes -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_workers():
    from distributed import Client

    with sw.local_cluster(2, dashboard_address=None) as cluster, Client(cluster) as client:
        yield client


def _parts(results: Path) -> dict[str, int]:
    return {p.stem: p.stat().st_mtime_ns for p in (results / sw.PARTS).glob("*.parquet")} if (results / sw.PARTS).is_dir() else {}


@pytest.mark.slow
def test_killed_sweep_resumes_without_doing_a_run_twice(tmp_path, two_workers):
    spec_path = tmp_path / "spec.toml"
    spec_path.write_text(room_spec(scans=150, particles=20, temps="8, 10, 12, 14, 17.0", seeds="0, 1"))
    results = tmp_path / "results"
    env = dict(os.environ, NUMBA_NUM_THREADS="1", MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "pfslam.cli", "sweep", str(spec_path), "--out", str(results),
                             "--workers", "2", "--dashboard", "none"], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 300
        while len(_parts(results)) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert proc.poll() is None, "the sweep finished before it could be killed: " + proc.stderr.read().decode()[-2000:]
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its workers, as a crash would
        proc.wait()
        proc.stderr.close()
    before = _parts(results)
    total = 10
    assert 3 <= len(before) < total
    stats = sw.run_sweep(sw.load_spec(spec_path), results, two_workers, log=False)
    assert (stats.skipped, stats.submitted, stats.ok, stats.failed) == (len(before), total - len(before), total - len(before), 0)
    assert not set(stats.run_ids) & set(before)  # nothing done before the kill ran again...
    after = _parts(results)
    assert {k: after[k] for k in before} == before  # ...nor was its row rewritten
    assert set(after) == {r.run_id for r in sw.load_spec(spec_path).runs()}  # and none is lost
    table = sw.read_results(results)
    assert table.num_rows == total and set(table.column("status").to_pylist()) == {"ok"}


@pytest.mark.slow
def test_failing_task_is_recorded_and_the_rest_finish(tmp_path, two_workers):
    spec = sw.parse_spec(room_spec(extra_data=MISSING))
    stats = sw.run_sweep(spec, tmp_path, two_workers, log=False)
    assert (stats.ok, stats.failed, stats.retried) == (4, 4, 4)
    rows = sw.read_results(tmp_path).to_pylist()
    assert sorted(r["status"] for r in rows) == ["error"] * 4 + ["ok"] * 4
    assert all("no such file" in r["error"] and r["attempts"] == 2 for r in rows if r["status"] == "error")  # open_log: InputError


@pytest.mark.slow
def test_same_table_with_one_and_two_workers(tmp_path, two_workers):
    from distributed import Client

    spec = sw.parse_spec(room_spec(scans=120, particles=12, temps="10, 17.0", seeds="0, 1, 2"))
    sw.run_sweep(spec, tmp_path / "two", two_workers, log=False)
    with sw.local_cluster(1, dashboard_address=None) as cluster, Client(cluster) as client:
        sw.run_sweep(spec, tmp_path / "one", client, log=False)
    one, two = sw.read_results(tmp_path / "one"), sw.read_results(tmp_path / "two")
    assert one.num_rows == two.num_rows == 6
    assert comparable(one) == comparable(two)
    hosts = {r["worker_pid"] for r in two.to_pylist()}
    assert len(hosts) <= 2


def test_command_line_refuses_what_the_spec_does_not_have(tmp_path):
    from pfslam.cli import main

    spec = tmp_path / "s.toml"
    spec.write_text(room_spec())
    with pytest.raises(SystemExit, match="not in the spec"):
        main(["sweep", str(spec), "--datasets", "data_0", "--out", str(tmp_path / "r")])
    spec.write_text('profiles = ["best"]\ndatasets = ["room"]\nbaseline = "nope"\n')
    with pytest.raises(SystemExit, match="baseline 'nope'"):
        main(["sweep", str(spec)])
    with pytest.raises(SystemExit, match="give the results folder"):
        main(["sweep", "summary"])


# --- chapter 9's ablation sweep --------------------------------------------------------------------


def test_the_ablation_spec_switches_every_group_on_alone_and_off_alone():
    from pfslam.eval.ablation import ablations, switched_off, switched_on, variant_names
    from pfslam.profiles import PROFILES

    spec = sw.load_spec(Path(__file__).resolve().parents[1] / "sweeps" / "ablations.toml")
    by_name = {c.name: c.config for c in spec.configurations}
    study, best = by_name["study"], by_name["best"]
    assert study.particles == best.particles
    groups = ablations(PROFILES["study"], PROFILES["best"])
    want = {"study", "best"} | {n for g in groups for n in variant_names(g)}
    assert set(by_name) == want  # a group added to the profiles needs its two variants in the spec
    for g in groups:
        on, off = variant_names(g)
        assert by_name[on] == switched_on(study, g) and by_name[off] == switched_off(best, g)
    assert len(spec.seeds) >= 5


def _ablation_table(shift_on: float, shift_off: float, seeds: int = 5) -> pa.Table:
    rng = np.random.default_rng(3)
    rows = []
    base = {"study": 1.0, "best": 0.1, "study + map": 1.0 + shift_on, "best - map": 0.1 + shift_off}
    noise = rng.normal(0, 0.05, seeds)  # shared by every configuration of a seed: pairing removes it
    for name, value in base.items():
        for s in range(seeds):
            rows.append({"config_name": name, "dataset": "d", "seed": s, "status": "ok",
                         "ate_rmse_m": value + noise[s] + 0.001 * rng.normal()})
    return pa.Table.from_pylist(rows)


def test_ablation_verdicts_only_where_the_interval_excludes_zero():
    from pfslam.eval.ablation import Ablation, ablation_effects

    group = [Ablation("map", {"map.sticky": None}, {"map.sticky": 2.0})]
    effects = {e.direction: e for e in ablation_effects(_ablation_table(-0.3, -0.05), group, ["ate_rmse_m"], 2000)}
    assert effects["on"].verdict == "helps" and effects["on"].mean_diff == pytest.approx(-0.3, abs=0.01)
    assert effects["off"].verdict == "hurts"  # the best is better without it
    effects = {e.direction: e for e in ablation_effects(_ablation_table(0.0, 0.2), group, ["ate_rmse_m"], 2000)}
    assert effects["on"].verdict == "no verdict" and effects["on"].ci_low < 0 < effects["on"].ci_high
    assert effects["off"].verdict == "needed"
    few = {e.direction: e for e in ablation_effects(_ablation_table(-0.3, 0.2, seeds=3), group, ["ate_rmse_m"], 2000)}
    assert few["on"].verdict == "too few seeds (3)" and not few["off"].decided


def test_a_setting_that_is_a_tuple_in_one_run_and_a_number_in_another_reads_back(tmp_path):
    # sweeps/ablations.toml: motion.noise.std is (0.001, 0.001, 0.001) in best and 0.03 in study
    sw.write_part(tmp_path, {"run_id": "a", "status": "ok", "param.motion.noise.std": "[0.001, 0.001, 0.001]", "ate_rmse_m": 0.1})
    sw.write_part(tmp_path, {"run_id": "b", "status": "ok", "param.motion.noise.std": 0.03, "ate_rmse_m": 0.2})
    table = sw.read_results(tmp_path)
    assert table.column("param.motion.noise.std").to_pylist() == ["[0.001, 0.001, 0.001]", "0.03"]
    assert table.column("ate_rmse_m").to_pylist() == [0.1, 0.2]


def test_seed_table_medians_each_seed_and_ratio_of_medians() -> None:
    import pyarrow as pa

    from pfslam.eval.sweep_summary import markdown_table, seed_table

    rows = [dict(config_name=c, dataset=d, seed=s, status=st, relations_trans_mean_m=v) for c, d, s, v, st in [
        ("a", "x", 0, 0.1, "ok"), ("a", "x", 1, 0.2, "ok"), ("a", "x", 2, 0.3, "ok"), ("b", "x", 0, 0.5, "ok"),
        ("b", "x", 1, 0.1, "ok"), ("b", "x", 2, 0.5, "ok"), ("b", "y", 0, 1.0, "ok"), ("b", "x", 3, 9.0, "failed")]]
    head, body = seed_table(pa.Table.from_pylist(rows), "a", ["x", "y"], order=["b", "a"])
    assert len(head) == 5 and [r[0] for r in body] == ["b", "a"]
    assert body[0][1:3] == ["0.5000 (0.500 / 0.100 / 0.500)", "**2.50**"]  # median 0.5 against 0.2: more than double
    assert body[1][1:3] == ["0.2000 (0.100 / 0.200 / 0.300)", "1.00"]
    assert body[0][3] == "not run"  # no baseline run on y to compare with
    assert markdown_table(head, body).count("\n") == 3
