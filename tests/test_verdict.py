"""The one rule from numbers to words (granflow.paper.verdict): agreement, a difference, a
direction, and claims of several parts."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from granflow.ensemble import Estimate
from granflow.paper.verdict import agree, judge, sigmas, verdict

FIG3 = Estimate(0.244, 0.0022, 6)  # the probe's variance/mean with friction


def test_two_numbers_within_two_combined_errors_agree() -> None:
    part = judge("particles left", Estimate(310.0, 3.1, 4), (314.0, 0.0))
    assert part.reproduced is True
    assert part.words == "310 ± 3.1 against 314: agrees (1.3 σ)"
    assert agree(Estimate(1.0, 0.3, 4), (1.0 + 2.0 * 0.5 - 1e-9, 0.4)) is True


def test_a_significant_difference_is_called_one() -> None:
    part = judge("variance/mean at dt = 4e-4", Estimate(0.232, 0.0019, 3), FIG3)
    assert part.reproduced is False
    assert part.words == "0.232 ± 0.0019 against 0.244 ± 0.0022: differs (4.1 σ)"
    assert sigmas(Estimate(0.232, 0.0019, 3), FIG3) == (0.232 - 0.244) / math.hypot(0.0019, 0.0022)


def test_a_direction_is_reproduced_only_beyond_two_errors_and_the_right_way() -> None:
    fewer = judge("no friction", Estimate(0.170, 0.0033, 4), FIG3, "lower")
    assert fewer.reproduced is True
    assert fewer.words == "0.17 ± 0.0033 against 0.244 ± 0.0022: reduced by 30 % (18.7 σ)"
    same = judge("smooth walls", Estimate(0.238, 0.0054, 4), FIG3, "lower")
    assert same.reproduced is False and same.words.endswith("not reduced (1.0 σ)")
    wrong_way = judge("x", Estimate(0.26, 0.002, 4), FIG3, "lower")
    assert wrong_way.reproduced is False and "increased by 7 %" in wrong_way.words
    above = judge("share still flowing", Estimate(0.875, 0.125, 8), (0.0, 0.0), "higher")
    assert above.reproduced is True and above.words.endswith("above (7.0 σ)")
    below = judge("share moving up", Estimate(0.22, 0.012, 8), (0.5, 0.0), "higher")
    assert below.reproduced is False and below.words.endswith("below (23.3 σ)")
    apart = judge("slope", Estimate(-2.42, 0.14, 4), Estimate(-2.22, 0.036, 6), "different")
    assert apart.reproduced is False and apart.words.endswith("agrees (1.4 σ)")


def test_a_claim_of_several_parts_gets_a_verdict_per_part() -> None:
    smooth = judge("smooth walls", Estimate(0.238, 0.0054, 4), FIG3, "lower")
    frictionless = judge("frictionless walls", Estimate(0.212, 0.006, 4), FIG3, "lower")
    assert verdict([smooth, frictionless]) == (
        "partly reproduced: smooth walls: 0.238 ± 0.0054 against 0.244 ± 0.0022: not reduced "
        "(1.0 σ); frictionless walls: 0.212 ± 0.006 against 0.244 ± 0.0022: reduced by 13 % "
        "(5.0 σ)"
    )
    assert verdict([frictionless]).startswith("reproduced: frictionless walls")
    assert verdict([smooth]).startswith("not reproduced: smooth walls")


def test_a_part_without_an_error_is_not_decided() -> None:
    one_seed = judge("rate", Estimate(80.0, None, 1), Estimate(48.0, 1.1, 8))
    assert one_seed.reproduced is None and one_seed.words.endswith("not decidable")
    unmeasured = judge("slope", Estimate(None, None, 0), (-2.7, 0.2), missing="not measurable")
    assert unmeasured.words == "not measurable"
    assert verdict([one_seed]) == "not decidable: rate: 80 against 48 ± 1.1: not decidable"
    decided = judge("x", Estimate(1.0, 0.1, 4), (1.0, 0.0))
    assert verdict([one_seed, decided]).startswith("reproduced: ")
    assert verdict([]) == "not decidable"
    exact = judge("left", Estimate(400.0, 0.0, 2), (314.0, 0.0))
    assert exact.reproduced is False and exact.words.endswith("differs (∞ σ: both without scatter)")


def _ensemble(label: str, dt: float, ratios: list[float]) -> Any:
    from granflow.paper import Ensemble, RunResult

    runs = [
        {
            "seed": k + 1,
            "key": f"{label}{k}",
            "status": "ok",
            "summary": {"dt": dt, "simulated_time": 60.0},
            "analysis": {
                "density_probe_var": ratio,
                "density_probe_mean": 1.0,
                "high_band_hz": [4.0, 12.0],
                "high_band_slope": -2.2 + 0.01 * k,
            },
        }
        for k, ratio in enumerate(ratios)
    ]
    return RunResult(Ensemble(label, "fig3"), runs, Path("."), {})


def test_the_dt_row_calls_a_four_sigma_difference_one() -> None:
    from granflow.paper import Reproduction
    from granflow.paper.variants import dt_claim

    done = Reproduction(
        {
            "fig3": _ensemble("fig3", 2e-4, [0.240, 0.244, 0.248]),
            "fig3_dt4e-4": _ensemble("fig3_dt4e-4", 4e-4, [0.229, 0.232, 0.235]),
        },
        {},
    )
    rows: list[str] = []
    dt_claim(done, lambda claim, measured, verdict, labels, figure: rows.append(verdict))
    (row,) = rows
    assert row.startswith("partly reproduced: dt = 0.0004 high-band slope: ")
    assert (
        "dt = 0.0004 variance/mean: 0.232 ± 0.0017 against 0.244 ± 0.0023: differs (4.2 σ)" in row
    )
