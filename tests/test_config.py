"""The configuration: one section per component, written down and read back, changed by dotted path."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import pfslam
from pfslam.cli import main as cli_main
from pfslam.config import SlamConfig, departures, describe, format_value, from_toml, to_toml
from pfslam.profiles import PROFILES, REASONS
from pfslam.slam import run


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_every_profile_round_trips_through_a_dict_and_toml(name: str) -> None:
    cfg = PROFILES[name]
    assert SlamConfig.from_dict(cfg.to_dict()) == cfg
    assert from_toml(to_toml(cfg)) == cfg
    assert from_toml(to_toml(cfg, base="study")) == cfg  # the short form: only what differs


def test_toml_writes_none_as_a_string_and_reads_it_back() -> None:
    text = to_toml(PROFILES["study"])
    assert 'prior_xy_m = "none"' in text and "[proposal.matcher.field]" in text
    cfg = from_toml('base = "benchmark"\nparticles = 30\n[proposal.matcher.field]\nmin_hit_ratio = "none"\n')
    assert (cfg.particles, cfg.proposal.matcher.field.min_hit_ratio) == (30, None)
    assert cfg.time_offset.offset_s == "auto"  # the rest is the base's


def test_unknown_settings_and_bad_values_are_named() -> None:
    with pytest.raises(KeyError, match="motion.nosie"):
        SlamConfig().with_({"motion.nosie.std": 0.1})
    with pytest.raises(KeyError, match="base"):
        from_toml('base = "fastest"\n')
    with pytest.raises(KeyError, match="weighting.temprature"):
        from_toml("[weighting]\ntemprature = 3.0\n")
    with pytest.raises(ValueError, match="temperature"):
        from_toml("[weighting]\ntemperature = -3.0\n")
    with pytest.raises(TypeError, match="section"):
        SlamConfig().with_({"motion": 3})


def test_changes_that_must_go_together_can() -> None:
    gated = {"gating.travel_m": 0.2, "motion.model": "se2", "motion.noise_at": "update"}
    cfg = PROFILES["study"].with_(gated)
    assert cfg.gating.by_motion and cfg.motion.noise_at == "update"
    with pytest.raises(ValueError, match="noise_at"):
        PROFILES["study"].with_({"gating.travel_m": 0.2})  # one without the other is refused, with the reason


def test_leaves_are_every_setting_by_path() -> None:
    leaves = dict(PROFILES["benchmark"].leaves())
    assert leaves["proposal.matcher.field.min_hit_ratio"] == 0.3 and leaves["particles"] == 1
    assert not any(dataclasses.is_dataclass(v) for v in leaves.values())


def test_no_dataclass_in_the_package_has_more_than_twenty_fields() -> None:
    big = []
    for m in pkgutil.walk_packages(pfslam.__path__, "pfslam."):
        if m.name.endswith("__main__"):
            continue
        module = importlib.import_module(m.name)
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if obj.__module__ == module.__name__ and dataclasses.is_dataclass(obj) and len(dataclasses.fields(obj)) > 20:
                big.append(f"{obj.__module__}.{obj.__name__}")
    assert big == []


def test_run_is_a_short_loop_over_particle_slam_update() -> None:
    source = inspect.getsource(run)
    assert len(source.splitlines()) <= 60
    assert "slam.update(" in source


def test_the_profiles_command_lists_and_prints(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli_main(["profiles"]) == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in PROFILES)
    assert cli_main(["profiles", "benchmark", "--against", "scanmatch"]) == 0
    diff = capsys.readouterr().out
    assert diff.startswith('base = "scanmatch"') and "min_hit_ratio = 0.3" in diff and "particles" not in diff
    assert from_toml(diff) == PROFILES["benchmark"]


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_every_departure_of_every_profile_from_the_study_has_a_reason_and_only_those(name: str) -> None:
    changed = {path for path, v in PROFILES[name].leaves() if dict(PROFILES["study"].leaves())[path] != v}
    assert set(REASONS[name]) == changed
    assert all(d.why for d in departures(PROFILES[name], PROFILES["study"], REASONS[name]))


def test_describe_is_a_table_of_the_departures_with_the_values_and_the_reasons() -> None:
    cfg = PROFILES["best"].with_(particles=1200, seed=4)
    text = describe(cfg, PROFILES["study"], {**REASONS["best"], "particles": "a quicker page"})
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) == len(departures(cfg, PROFILES["study"]))
    assert "| `particles` | 2000 | 1200 | a quicker page |" in rows
    assert "| `seed` | 0 | 4 | — |" in rows  # no reason given: a dash, never an empty cell
    assert "| `weighting.temperature` | 1 | 17 |" in text and "| `estimate.method` | heaviest | mean |" in text
    assert text.rstrip().endswith("Every other setting is the study's.")
    assert describe(PROFILES["study"], PROFILES["study"]) == "Every setting is the study's.\n"
    with pytest.raises(KeyError, match="no.such"):
        describe(cfg, reasons={"no.such": "x"})


def test_counts_print_as_integers() -> None:
    assert [format_value(v) for v in (12886, 12886.0, 1.5e4 + 0.5, 17.0, 0.05)] == ["12886", "12886", "15000", "17", "0.05"]


def test_the_readme_layout_names_every_module() -> None:
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    start = readme.index("## Layout")
    layout = readme[start : readme.index("\n## ", start + 1)]
    modules = [p for p in (root / "pfslam").rglob("*.py") if "__pycache__" not in p.parts and p.stem not in ("__init__", "__main__")]
    assert [str(p.relative_to(root)) for p in modules if p.stem not in layout] == []
