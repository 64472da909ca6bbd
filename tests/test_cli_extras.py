"""A command whose optional extra is missing says which extra to install, in one line with
exit code 2, before it writes anything."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from granflow.cli import main

TINY = ["small_hopper", "--steps", "20", "--set", "particles.count=10"]


def _one_error_line(capsys: pytest.CaptureFixture[str], *fragments: str) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert all(fragment in err[0] for fragment in fragments), err[0]
    return err[0]


@pytest.mark.parametrize("module", ["dask", "distributed", "pyarrow"])
@pytest.mark.parametrize("command", ["sweep", "reproduce", "compare"])
def test_without_the_sweep_extra_sweep_and_reproduce_name_it(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    command: str,
    module: str,
) -> None:
    spec = tmp_path / "study.toml"
    spec.write_text('[sweep]\nscene = "small_hopper"\nsteps = 20\nseeds = [1]\n')
    out = tmp_path / "out"
    if command == "sweep":
        args = ["sweep", str(spec), "--out", str(out)]
    elif command == "compare":
        args = ["compare", "paper", "--quick", "--out", str(out)]
    else:
        args = ["reproduce", "--quick", "--only", "fig1", "--runs", str(out)]
    monkeypatch.setitem(sys.modules, module, None)  # `import module` raises ImportError
    assert main(args) == 2
    _one_error_line(capsys, command, module, "pip install 'granflow[sweep]'")
    assert not out.exists()


@pytest.mark.parametrize("command", ["plot", "analyze"])
def test_without_the_plot_extra_plot_and_analyze_name_it(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    command: str,
) -> None:
    run = tmp_path / "run"
    snapshots = ["--set", "observers.snapshots.at=[0, 20]"]
    assert main(["run", *TINY, *snapshots, "--out", str(run), "--quiet"]) == 0
    before = sorted(p.name for p in run.iterdir())
    capsys.readouterr()
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    args = ["plot", str(run)] if command == "plot" else ["analyze", str(run / "run.mcap")]
    assert main(args) == 2
    _one_error_line(capsys, command, "matplotlib", "pip install 'granflow[plot]'")
    assert sorted(p.name for p in run.iterdir()) == before


def test_an_analysis_is_written_without_figures_where_matplotlib_is_missing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """What a sweep's worker does with ``analyze = true``: the numbers, and no figures."""
    from granflow.analysis.report import analyze, write
    from granflow.record.reader import read_record

    assert main(["run", *TINY, "--out", str(tmp_path / "run"), "--quiet"]) == 0
    analysis = analyze(read_record(tmp_path / "run" / "run.mcap"))
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.delitem(sys.modules, "granflow.plotting.analysis", raising=False)
    assert write(analysis, tmp_path / "analysis") == [tmp_path / "analysis" / "analysis.json"]
