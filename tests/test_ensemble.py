"""One statistics helper: mean, seed standard error and n, the same wherever a result gives
them (the paper's numbers, a study's aggregate table and its Beverloo fits)."""

from __future__ import annotations

import math

import pytest

from granflow.ensemble import Estimate


def test_no_value_has_neither_mean_nor_error() -> None:
    assert Estimate.of([]) == Estimate(None, None, 0)
    assert Estimate.of([]).text() == "n/a"
    assert all(math.isnan(x) for x in Estimate.of([]).floats())


def test_one_value_is_the_mean_without_an_error() -> None:
    one = Estimate.of([7.5])
    assert one == Estimate(7.5, None, 1)
    assert one.text() == "7.5"
    mean, sem = one.floats()
    assert mean == 7.5 and math.isnan(sem)


def test_two_values_give_the_seed_standard_error() -> None:
    two = Estimate.of([1.0, 3.0])
    assert two.mean == 2.0 and two.n == 2
    assert two.sem == pytest.approx(1.0)  # std (ddof = 1) sqrt(2) over sqrt(2)
    assert two.text() == "2 ± 1"


def test_what_is_not_a_finite_number_is_left_out() -> None:
    values = [1.0, math.nan, math.inf, -math.inf, None, "3", 3]
    assert Estimate.of(values) == Estimate.of([1.0, 3.0])
    assert Estimate.of([math.nan, None]) == Estimate(None, None, 0)
    assert Estimate.of([True, False]).mean == 0.5  # flags count as 0 and 1


def test_the_aggregate_table_uses_it_with_nan_where_there_is_none() -> None:
    pytest.importorskip("pyarrow")
    from granflow.study.table import aggregate, to_table

    rows = [
        {"seed": s, "D": D, "status": "ok", "rate": rate}
        for s, D, rate in ((1, 5.0, 10.0), (2, 5.0, 12.0), (1, 6.0, 20.0), (2, 6.0, math.nan))
    ]
    table = aggregate(to_table(rows), ["D"]).to_pylist()
    five, six = sorted(table, key=lambda r: r["D"])
    assert (five["rate.mean"], five["rate.sem"], five["rate.n"]) == (11.0, 1.0, 2)
    assert six["rate.mean"] == 20.0 and six["rate.n"] == 1 and math.isnan(six["rate.sem"])


def test_the_beverloo_fits_of_single_seeds_give_no_error_and_fit_unweighted() -> None:
    pytest.importorskip("pyarrow")
    from granflow.study.beverloo import beverloo_fits

    rows = [{"hopper.outlet": D, "discharge_rate": 2.0 * (D - 1.5) ** 1.5} for D in range(4, 10)]
    (fit,) = beverloo_fits(rows, [], 10.0)
    assert fit["rate_sem"] == [None] * 6
    assert "chi2_per_dof" not in fit["fixed"] and fit["fixed"]["k"] == pytest.approx(1.5)
