"""The claim rows on how the patterns change (``granflow.paper.patterns``), on Fig. 4's
cause (``fig4``) and on rotation beyond fig1 (``rotation``), from ensembles of known numbers:
each verdict is the table's one rule applied to them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("distributed")

from granflow.paper import Ensemble, Reproduction, RunResult, claims  # noqa: E402
from granflow.paper.numbers import claim_numbers, reference  # noqa: E402


def _ensemble(
    label: str, analyses: list[dict[str, Any]], seconds: float = 60.0, dt: float = 2e-4
) -> RunResult:
    runs = [
        {
            "seed": k + 1,
            "key": f"{label}-{k}",
            "status": "ok",
            "summary": {
                "simulated_time": seconds,
                "particles_remaining": 300,
                "steps": round(seconds / dt),
                "dt": dt,
            },
            "analysis": {"density_probe_mean": 2.0, "jammed_at_s": None} | a,
        }
        for k, a in enumerate(analyses)
    ]
    return RunResult(Ensemble(label, "fig3"), runs, Path("."), {})


def _fig3(
    contrast: float, variance: float = 0.5, slope: float = -2.2, curve: float = 0.0
) -> list[dict[str, Any]]:
    return [
        {
            "pattern_contrast": contrast + d,
            "density_probe_var": variance + d,
            "high_band_hz": [3.6, 12.5],
            "high_band_slope": slope + d,
            "spectrum_slope": -0.05 + d,
            "spectrum_band_hz": [0.036, 0.455],
            "spectrum_band_bins": 35,
            "spectrum_band_decades": 1.1,
            "spectrum_slope_all_bins": -1.4 + d,
            "spectrum_curvature": curve + d,
        }
        for d in (-0.01, 0.0, 0.01)
    ]


def _rows(ensembles: dict[str, RunResult]) -> dict[str, str]:
    done = Reproduction(ensembles, {})
    return {r["claim"].split(":")[0]: r["verdict"] for r in claims(done, claim_numbers(done))}


def test_the_variants_are_held_against_fig3_over_the_same_60_s() -> None:
    long, short = _ensemble("fig3", _fig3(0.2), 340.0), _ensemble("fig3_60s", _fig3(0.2))
    assert reference({"fig3": long}) is long
    assert reference({"fig3": long, "fig3_60s": short}) is short
    dt = _ensemble("fig3_dt4e-4", _fig3(0.2, variance=0.45), dt=4e-4)
    rows = _rows({"fig3": long, "fig3_60s": short, "fig3_dt4e-4": dt})
    verdict = rows["The spectrum does not change for dt < 5·10⁻⁴ s (velocity Verlet here)"]
    assert verdict.startswith("partly reproduced: dt = 0.0004 high-band slope: ")
    assert "variance/mean: 0.225 ± 0.0029 against 0.25 ± 0.0029: differs" in verdict


def test_equal_sizes_and_a_large_outlet() -> None:
    base = _ensemble("fig3_60s", _fig3(0.2))
    rows = _rows(
        {
            "fig3_60s": base,
            "fig3_equal_sizes": _ensemble("fig3_equal_sizes", _fig3(0.2)),
            "fig3_large_outlet": _ensemble("fig3_large_outlet", _fig3(0.15, variance=0.4)),
        }
    )
    assert rows["Equal sizes"].startswith("reproduced: fig3_equal_sizes contrast: 0.2 ± 0.0058")
    assert rows["Equal sizes"].count("agrees (0.0 σ)") == 3
    outlet = rows["Outlet"]
    assert outlet.startswith("reproduced: fig3_large_outlet contrast: 0.15 ± 0.0058 against")
    assert "reduced by 25 % (6.1 σ)" in outlet and "variance/mean" in outlet
    same = _rows(
        {"fig3_60s": base, "fig3_large_outlet": _ensemble("fig3_large_outlet", _fig3(0.2))}
    )
    assert same["Outlet"].startswith("not reproduced: ") and "not reduced (0.0 σ)" in same["Outlet"]


def test_the_smooth_walls_curve_upwards_as_runs_that_block() -> None:
    jammed = [a | {"jammed_at_s": 120.0} for a in _fig3(0.2, curve=0.3)]
    rows = _rows(
        {
            "fig3": _ensemble("fig3", _fig3(0.2, curve=0.0) + jammed, 340.0),
            "fig3_60s": _ensemble("fig3_60s", _fig3(0.2, curve=0.0)),
            "fig3_smooth_walls": _ensemble("fig3_smooth_walls", _fig3(0.2, curve=-0.1)),
        }
    )
    verdict = rows["Smooth walls"]
    assert verdict.startswith("partly reproduced: smooth walls against rough: -0.1 ± 0.0058")
    assert "runs that block against runs that flow: 0.3 ± 0.0058 against 0 ± 0.0058: " in verdict
    assert verdict.endswith("(36.7 σ)")


def test_the_contrast_against_the_angle_from_the_waves_numbers() -> None:
    from granflow.paper.patterns import angle_claim

    got: list[tuple[str, str]] = []

    def theta(contrast: float) -> dict[str, Any]:
        return {
            "seeds": [1, 2, 3, 4],
            "duration_s": 20.0,
            "contrast": contrast,
            "contrast_sem": 0.01,
            "variance_mean": 0.2,
            "variance_mean_sem": 0.01,
        }

    angle_claim({"10": theta(0.14), "30": theta(0.18)}, lambda c, m, v, *rest: got.append((c, v)))
    assert got[0][0].startswith('Angle: "When the opening angle θ of the hopper is reduced')
    assert got[0][1] == (
        "not reproduced: contrast at 10° against 30°: 0.14 ± 0.01 against 0.18 ± 0.01: reduced "
        "by 22 % (2.8 σ); variance/mean at 10° against 30°: 0.2 ± 0.01 against 0.2 ± 0.01: "
        "not increased (0.0 σ)"
    )


def _fig4(label: str, stagnant: list[int]) -> RunResult:
    return _ensemble(label, [{"stagnant_particles": s} for s in stagnant], 20.0)


def test_fig4_without_static_friction_at_the_same_fill() -> None:
    rows = _rows(
        {
            "fig4": _fig4("fig4", [310, 305, 315]),
            "fig4_no_friction": _fig4("fig4_no_friction", [0, 2, 1]),
        }
    )
    verdict = rows["Fig. 4 (θ = 150°)"]
    assert verdict.startswith("reproduced: stagnant particles: 310 ± 2.9 against 0: above")
    assert (
        "stagnant with μ = 0 against μ = 0.5: 1 ± 0.58 against 310 ± 2.9: reduced by 100 %"
        in verdict
    )
    kept = _rows(
        {
            "fig4": _fig4("fig4", [310, 305, 315]),
            "fig4_no_friction": _fig4("fig4_no_friction", [300, 310, 320]),
        }
    )
    assert kept["Fig. 4 (θ = 150°)"].startswith("partly reproduced: ")


def test_rotation_beyond_fig1() -> None:
    def fig1(rate: float) -> list[dict[str, Any]]:
        return [{"discharge_rate": rate + d, "flowing_at_end": True} for d in (-1.0, 0.0, 1.0)]

    ensembles = {
        "fig1": _ensemble("fig1", fig1(48.0), 28.0),
        "fig1_rotation": _ensemble("fig1_rotation", fig1(48.5), 28.0),
        "fig3": _ensemble("fig3", _fig3(0.2), 340.0),
        "fig3_rotation": _ensemble("fig3_rotation", _fig3(0.26), 340.0),
        "fig4": _fig4("fig4", [310, 305, 315]),
        "fig4_rotation": _fig4("fig4_rotation", [309, 306, 314]),
    }
    done = Reproduction(ensembles, {})
    numbers = claim_numbers(done)
    n = numbers["rotation"]
    assert n["fig3"]["labels"] == ["fig3", "fig3_rotation"]
    assert n["fig3"]["on"]["contrast"] == pytest.approx(0.26)
    assert n["fig3"]["off"]["jammed"] == 0.0 and n["fig4"]["on"]["stagnant"] == pytest.approx(
        309.67, abs=0.01
    )
    verdict = _rows(ensembles)["Rotation"]
    assert verdict.startswith(
        "partly reproduced: discharge rate with rotation: 48.5 ± 0.58 against 48 ± 0.58: agrees"
    )
    assert (
        "fig3 contrast with rotation: 0.26 ± 0.0058 against 0.2 ± 0.0058: differs (7.3 σ)"
        in verdict
    )
    assert (
        "fig3 low-band slope with rotation: -0.05 ± 0.0058 against -0.05 ± 0.0058: agrees"
        in verdict
    )
    assert "fig4 stagnant particles with rotation: 310 ± 2.3 against 310 ± 2.9: agrees" in verdict
