"""The snapshot figure says which run it shows and, given an ensemble, what the ensemble
gives: one seed's count is an anecdote, and on another machine another realisation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from granflow.cli import main
from granflow.inputs import read_npz

RUN = ["run", "small_hopper", "--steps", "400", "--no-record", "--set", "particles.count=40"]
AT = "observers.snapshots.at=[0, 400]"


def _run(root: Path, seed: int) -> Path:
    out = root / f"seed{seed}"
    assert main([*RUN, "--seed", str(seed), "--set", AT, "--out", str(out)]) == 0
    return out


def test_snapshots_record_their_seed_and_platform(tmp_path: Path) -> None:
    data = read_npz(_run(tmp_path, 3) / "snapshots.npz", "snapshots")
    assert int(data["seed"]) == 3
    assert str(data["platform"]).startswith("numpy ")
    assert str(data["scene"]) == "small_hopper"


def test_plot_of_an_ensemble_titles_each_panel_with_its_mean(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    runs = [_run(tmp_path, seed) for seed in (1, 2, 3)]
    titles: list[str] = []
    import granflow.plotting.snapshots as snapshots

    real = snapshots.hopper_panel

    def keep_title(ax, walls, layers, limits, title):  # noqa: ANN001, ANN202
        titles.append(title)
        return real(ax, walls, layers, limits, title)

    monkeypatch.setattr(snapshots, "hopper_panel", keep_title)
    capsys.readouterr()
    assert main(["plot", *map(str, runs)]) == 0
    assert (runs[0] / "snapshots.png").is_file()
    counts = [[len(read_npz(r / "snapshots.npz", "s")[f"pos_{k}"]) for r in runs] for k in range(2)]
    last = np.array(counts[1], float)
    sem = last.std(ddof=1) / np.sqrt(3)
    assert f"seeds 1–3: {last.mean():.4g} ± {sem:.2g}" in titles[1], titles
    assert f"this run: {counts[1][0]}" in titles[1], titles


def test_plot_refuses_an_ensemble_of_other_steps(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first = _run(tmp_path, 1)
    other = tmp_path / "other"
    args = [*RUN, "--set", "observers.snapshots.at=[0, 200]", "--out", str(other)]
    assert main(args) == 0
    capsys.readouterr()
    assert main(["plot", str(first), str(other)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert str(other) in line and "steps" in line, line
