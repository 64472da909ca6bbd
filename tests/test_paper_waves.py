"""The density-wave rows of the claims table: one per figure, each direction decided by the
table's rule (more than two seed standard errors from zero)."""

from __future__ import annotations

from typing import Any

import numpy as np

from granflow.analysis.axis_waves import bulk_rows
from granflow.paper.waves import (
    FIG1_QUOTE,
    FIG2_QUOTE,
    fig1_verdict,
    fig2_verdict,
    waves_claim,
)


def _numbers(lab: float, relative: float, attenuation: float) -> dict[str, Any]:
    """Figure numbers of four seeds, every error 0.5."""
    n: dict[str, Any] = {"seeds": [1, 2, 3, 4], "duration_s": 28.0, "holes_total": 40}
    for name, value in (
        ("lab_speed", lab),
        ("relative_speed", relative),
        ("attenuation", attenuation),
        ("material_speed", -6.4),
        ("steady_s", 15.0),
    ):
        n[name], n[f"{name}_sem"] = value, 0.5
    return n


def test_fig1_reproduces_only_for_attenuated_holes_rising_in_the_lab() -> None:
    assert fig1_verdict(_numbers(4.0, 10.4, -2.0)).startswith("reproduced: ")
    assert fig1_verdict(_numbers(4.0, 10.4, 0.0)).startswith("partly reproduced: ")
    rising_against_the_flow = fig1_verdict(_numbers(-3.4, 3.0, -2.0))
    assert rising_against_the_flow.startswith("partly reproduced: ")
    assert "speed in the lab (d0/s) upwards: -3.4 ± 0.5 against 0: below (6.8 σ)" in (
        rising_against_the_flow
    )
    assert fig1_verdict(_numbers(-6.4, 0.0, 1.0)).startswith("not reproduced: ")
    one_seed = _numbers(4.0, 10.4, -2.0) | {"lab_speed_sem": None}
    assert "speed in the lab (d0/s) upwards: 4 against 0: one seed: no error" in fig1_verdict(
        one_seed
    )


def test_fig2_reproduces_for_holes_moving_down_in_the_lab() -> None:
    assert fig2_verdict(_numbers(-3.4, 3.0, 0.0)).startswith("reproduced: ")
    assert fig2_verdict(_numbers(0.5, 6.9, 0.0)).startswith("not reproduced: ")


def test_one_row_per_figure_quoting_the_paper() -> None:
    rows: list[tuple[Any, ...]] = []
    theta = {"10": _numbers(-3.0, 1.0, 0.0), "30": _numbers(-2.0, 2.0, 0.0)}
    numbers = {"waves": {"fig1": _numbers(-3.4, 3.0, -2.0), "fig2": _numbers(-8.0, 1.0, 0.0)}}
    numbers["waves"]["theta"] = theta
    waves_claim(numbers, lambda *row: rows.append(row))
    assert [r[0] for r in rows] == [
        f'Fig. 1 (θ = 30°): "{FIG1_QUOTE}"',
        f'Fig. 2 (θ = 10°): "{FIG2_QUOTE}"',
    ]
    measured = rows[0][1]
    assert "4 seeds, 28 s" in measured and "40 holes" in measured and "-3.4 ± 0.5" in measured
    assert "10°: -3 ± 0.5" in measured  # the angle dependence
    assert rows[1][2].startswith("reproduced: ") and rows[0][3] == ["fig1", "waves"]


def test_the_bulk_ends_below_the_first_box_that_empties() -> None:
    """Boxes 0-4 are full for most of the window (box 4 empties in its last quarter, the
    fill's surface passing), box 5 is empty for most of it: the bulk is the lowest five."""
    axis = np.full((100, 7), 2.0)
    axis[75:, 4] = 0.5
    axis[40:, 5] = 0.2
    assert bulk_rows(axis) == 5
    assert bulk_rows(np.full((100, 3), 2.0)) == 3


def test_the_bulk_of_a_shallow_fill_is_its_few_full_boxes() -> None:
    """A wide hopper fills the axis only 3 boxes high: the other 7 boxes are empty, and the
    bulk is the 3 full ones (the median over boxes would be 0 and take them all)."""
    axis = np.zeros((100, 10))
    axis[:, :3] = 2.0
    assert bulk_rows(axis) == 3
