"""Clogging: the arch across an outlet, the kick that breaks a clog, the avalanche log, its
measures, and the two laws for the mean avalanche against the outlet, each against a case
whose answer is known."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import granflow
from granflow.analysis.arches import find_arch
from granflow.analysis.clog_laws import EXPONENTIAL, POWER, compare_laws, fit_power
from granflow.analysis.clogging import (
    avalanche_log,
    avalanche_results,
    exponential_tail,
    outlet_clogging,
)
from granflow.errors import InstabilityError, SceneError
from granflow.geometry import Hopper
from granflow.record.memory import MemoryRecord
from granflow.study.clogging import write_clogging
from granflow.study.table import to_table, write_table

# -- the arch --------------------------------------------------------------------------------
# A 90-degree hopper of outlet 2: walls at 45 degrees through (-1, 0) and (1, 0). Three discs
# of diameter 1 in a row at height 0.69, overlapping a little, the outer two 0.495 from their
# wall: an arch of three, 2.98 wide. Two more discs rest on it without touching a wall.
HOPPER = Hopper(theta=90.0, outlet=2.0, height=10.0)
ROW = np.array([-0.99 + 0.69j, 0.0 + 0.69j, 0.99 + 0.69j])
ABOVE = np.array([-0.5 + 1.55j, 0.5 + 1.55j, 0.0 + 8.0j])


def test_the_arch_is_the_chain_of_touching_discs_from_wall_to_wall() -> None:
    pos = np.concatenate((ABOVE, ROW))
    arch = find_arch(pos, np.ones(len(pos)), HOPPER)
    assert arch is not None
    assert arch.rows.tolist() == [3, 4, 5]  # left to right
    assert arch.count == 3
    assert arch.span == pytest.approx(2.98, abs=1e-12)


def test_the_arch_touches_wall_discs_where_the_walls_are_discs() -> None:
    wall_pos = np.array([-1.98 + 0.69j, 1.98 + 0.69j, -5.0 + 5.0j])
    arch = find_arch(ROW, np.ones(3), HOPPER, wall_pos, np.ones(3))
    assert arch is not None and arch.rows.tolist() == [0, 1, 2]
    # moved 0.1 off the discs, the outer particles touch neither wall
    assert find_arch(ROW, np.ones(3), HOPPER, wall_pos * 1.05, np.ones(3)) is None


def test_an_arch_high_in_the_wedge_is_found_from_the_foot_of_the_pile() -> None:
    """The same arch 20 outlets up (where the walls are 42 apart) in a hopper whose walls
    run parallel: the search starts from the pile's lowest particle, not the outlet."""
    hopper = Hopper(theta=1e-6, outlet=2.0, height=100.0)
    row = ROW.real + 40.0j
    pos = np.concatenate((row, row[:2] + 1.0j))
    arch = find_arch(pos, np.array([1.0, 1.0, 1.0, 1.0, 1.0]), hopper)
    assert arch is not None and arch.rows.tolist() == [0, 1, 2]


def test_no_arch_where_the_chain_is_broken() -> None:
    assert find_arch(ROW[[0, 2]], np.ones(2), HOPPER) is None
    assert find_arch(ROW[:2], np.ones(2), HOPPER) is None  # nothing touches the right wall


def test_of_two_chains_the_one_of_fewer_discs_is_the_arch() -> None:
    big = np.array([-0.9 + 0.9j, 0.9 + 0.9j])  # two discs of 1.8 spanning the outlet at 0.9
    pos = np.concatenate((ROW, big + 0.2j))
    diam = np.array([1.0, 1.0, 1.0, 1.8, 1.8])
    arch = find_arch(pos, diam, HOPPER)
    assert arch is not None and arch.rows.tolist() == [3, 4]


# -- the kick --------------------------------------------------------------------------------
def small(*overrides: str) -> granflow.Scene:
    return granflow.load_scene("small_hopper", ["particles.count=80", *overrides])


def test_a_kick_adds_its_velocity_and_the_energy_balance_counts_it() -> None:
    """Kicked through ``Simulation.kick`` the particles get exactly ``dv`` and the run goes
    on; the same velocity written into the state behind the run's back is energy from
    nowhere, which the stability check refuses: so the balance did count the kick."""
    sim = granflow.Simulation(small())
    sim.run(1000)
    before = sim.state.vel.copy()
    rows = np.arange(sim.state.n)
    sim.kick(rows, 20j)
    np.testing.assert_array_equal(sim.state.vel, before + 20j)
    sim.run(1000)  # no InstabilityError
    behind = granflow.Simulation(small())
    behind.run(1000)
    behind.state.vel[:] += 20j
    with pytest.raises(InstabilityError, match="energy"):
        behind.run(1000)


CLOGGING = [
    "hopper.outlet=3.5",
    "sources.refill.every=100",
    "controllers.clogs.quiet=0.3",
    "controllers.clogs.unclog=remove_arch",
    "controllers.clogs.avalanches=3",
    "scene.steps=40000",
]


def _run(*overrides: str) -> tuple[granflow.Simulation, MemoryRecord, dict]:
    record = MemoryRecord(every=1000)
    sim = granflow.Simulation(small(*CLOGGING, *overrides), observers=[record])
    sim.run()
    return sim, record, sim.finish()


RESUME_AT = 6000  # inside the first clog (5,400 to 6,460)


@pytest.fixture(scope="module")
def clogged_run() -> tuple[granflow.Simulation, MemoryRecord, dict, bytes]:
    """The run of ``CLOGGING``, with its checkpoint at ``RESUME_AT``."""
    record = MemoryRecord(every=1000)
    sim = granflow.Simulation(small(*CLOGGING), observers=[record])
    sim.run(RESUME_AT)
    blob = sim.checkpoint()
    sim.run()
    return sim, record, sim.finish(), blob


def test_removing_arches_breaks_clogs_and_the_run_ends_after_its_avalanches(
    clogged_run,
) -> None:
    sim, record, summary, _ = clogged_run
    events = list(record.events())
    avalanches = [e for e in events if e["type"] == "avalanche"]
    assert summary["stopped"] == "logged 3 avalanches" and len(avalanches) == 3
    (clogs,) = sim.controllers
    assert clogs.unclogs >= 2  # the clogs before the last were broken
    discharged = [e for e in events if e["type"] == "discharged"]
    removed = [e for e in discharged if e["reason"] == "unclog"]
    assert len(removed) == clogs.unclogs
    # every particle that left through the outlet belongs to one avalanche, in order
    through = [e for e in discharged if e["reason"] == "outlet"]
    last = avalanches[-1]["step"]
    assert sum(a["size"] for a in avalanches) == sum(
        len(e["ids"]) for e in through if e["step"] < last
    )
    for a in avalanches:
        inside = [e for e in through if a["started"] <= e["t"] <= a["started"] + a["duration"]]
        assert a["size"] == sum(len(e["ids"]) for e in inside)
        assert a["arch_count"] == len(a["ids"])
    # a removed arch is the one logged when it was found at the clog's start
    for a in avalanches[:-1]:
        if a["arch_count"]:
            (first,) = [e for e in removed if e["step"] == a["step"]]
            assert sorted(first["ids"]) == sorted(a["ids"])


def test_kicks_break_clogs() -> None:
    """A blow through the outlet: the clog after the first avalanche is broken by kicks."""
    sim, record, summary = _run("controllers.clogs.unclog=kick", "controllers.clogs.avalanches=2")
    assert summary["stopped"] == "logged 2 avalanches"
    (clogs,) = sim.controllers
    assert clogs.unclogs >= 1
    assert not [e for e in record.events() if e.get("reason") == "unclog"]  # kicks take none


def test_the_arch_of_a_logged_avalanche_is_made_of_particles_in_play(clogged_run) -> None:
    _, record, _, _ = clogged_run
    arched = [e for e in record.events() if e["type"] == "avalanche" and e["arch_count"] > 0]
    assert arched, "no clog of the run was held by an arch the finder saw"
    for a in arched:
        assert a["arch_span"] >= 3.5 - 1e-9  # an arch spans the outlet
        assert len(set(a["ids"])) == a["arch_count"]


def test_a_run_resumed_inside_a_clog_logs_what_the_straight_run_logs(clogged_run) -> None:
    """The controller's state (the avalanche so far, the clog, the last attempt at breaking
    it) goes into the checkpoint: resumed inside a clog, the run removes the same arches,
    logs the same avalanches and ends in the same state as the straight run."""
    straight, straight_log, expected, blob = clogged_run
    (clogs,) = straight.controllers
    resumed_log = MemoryRecord(every=1000)
    resumed = granflow.Simulation.from_checkpoint(blob, observers=[resumed_log])
    (resumed_clogs,) = resumed.controllers
    assert resumed_clogs.clogged  # the checkpoint was taken inside a clog
    resumed.run(straight.step - resumed.step)
    got = resumed.finish()
    assert got["state_sha256"] == expected["state_sha256"]
    assert got["stopped"] == expected["stopped"] == "logged 3 avalanches"

    def logged(record: MemoryRecord) -> list[tuple]:
        return [
            (e["type"], e["step"], e["ids"], e.get("size"))
            for e in record.events()
            if e["type"] in ("avalanche", "discharged") and e["step"] > RESUME_AT
        ]

    assert logged(resumed_log) == logged(straight_log) != []


def test_an_unclog_rule_without_a_hopper_is_refused_in_one_line() -> None:
    scene = granflow.load_scene("two_discs", ["controllers.clogs.unclog=kick"])
    with pytest.raises(
        SceneError, match=r"controllers\.clogs\.unclog = 'kick': needs a \[hopper\]"
    ):
        granflow.Simulation(scene)


# -- the measures ----------------------------------------------------------------------------
def test_the_avalanche_log_leaves_out_the_start_up_fall(clogged_run) -> None:
    _, record, _, _ = clogged_run
    events = list(record.events())
    log = avalanche_log(events)
    sizes = [e["size"] for e in events if e["type"] == "avalanche"]
    assert log["avalanche_size"].tolist() == sizes[1:]
    scalars, arrays = avalanche_results(events, list(record.frames()))
    assert scalars["avalanches"] == 2
    assert scalars["mean_avalanche"] == pytest.approx(np.mean(sizes[1:]))
    if "arch_ids" in arrays:  # the snapshot holds the arch it names
        assert set(arrays["arch_ids"].tolist()) <= set(arrays["arch_snap_ids"].tolist())


def _geometric(rng: np.random.Generator, mean: float, n: int) -> np.ndarray:
    return rng.geometric(1.0 / mean, n)


def test_the_exponential_tail_of_geometric_sizes_has_their_scale() -> None:
    """Geometric sizes of mean 40 have survival (1 - p)^(s - 1) = exp(-(s - 1) / scale) with
    scale = -1 / ln(1 - p) = 39.49; the fit from the median on is within 3 of its errors."""
    sizes = _geometric(np.random.default_rng(3), 40.0, 4000)
    tail = exponential_tail(sizes)
    assert tail is not None and tail.n >= 2000
    want = -1.0 / math.log(1.0 - 1.0 / 40.0)
    assert abs(tail.scale - want) < 3 * tail.scale_err
    assert exponential_tail(np.array([1, 2, 3])) is None  # too few for a tail


def test_an_outlets_clogging_probability_and_jamming_probability() -> None:
    sizes = np.array([10, 30, 20, 40])
    point = outlet_clogging(5.0, sizes, np.array([4, 5, 0, 6]), np.array([6.0, 7.0, np.nan, 8.0]))
    assert point.mean == 25.0 and point.p == pytest.approx(0.04)
    assert point.sem == pytest.approx(np.std(sizes, ddof=1) / 2)
    assert point.p_err == pytest.approx(point.sem / 25.0**2)
    assert point.arch_count == 5.0 and point.arch_span == 7.0  # the clog without an arch left out
    assert point.jamming_probability(100) == pytest.approx(1 - 0.96**100)


# -- the laws --------------------------------------------------------------------------------
OUTLETS = np.array([3.0, 3.5, 4.0, 4.5, 5.0, 5.5])


def _sample(means: np.ndarray, n: int = 300, seed: int = 5) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [_geometric(rng, m, n) for m in means]


def test_the_power_law_is_recovered_and_preferred_where_it_made_the_data() -> None:
    """Means 20 (6 - D)^-2, from 2.2 to 80: D_c = 6 and gamma = 2 within 3 errors, a fit
    that the deviance accepts, and the power law strongly preferred (delta AIC > 10)."""
    means = 20.0 * (6.0 - OUTLETS) ** -2.0
    sizes = _sample(means)
    n = np.array([len(s) for s in sizes], float)
    total = np.array([s.sum() for s in sizes], float)
    fit = fit_power(OUTLETS, n, total)
    assert abs(fit.params["D_c"] - 6.0) < 3 * fit.errors["D_c"]
    assert abs(fit.params["gamma"] - 2.0) < 3 * fit.errors["gamma"]
    assert fit.p_value is not None and fit.p_value > 0.001
    laws = compare_laws(OUTLETS, sizes)
    assert laws["preferred"] == POWER and laws["delta_aic"] > 10
    assert laws["verdict"].startswith("the data strongly prefer <s> = A (D_c - D)^-gamma")


def test_the_exp_d2_law_is_recovered_where_it_made_the_data() -> None:
    """Means 0.2 exp(0.25 D^2), from 1.9 to 385: a = 0.25 within 3 errors and a fit the
    deviance accepts. The power law's third parameter lets it follow so smooth a rise (its
    D_c far beyond the data), so the comparison may not decide: it must not reject exp."""
    means = 0.2 * np.exp(0.25 * OUTLETS**2)
    laws = compare_laws(OUTLETS, _sample(means, seed=8))
    exp = laws[EXPONENTIAL]
    assert abs(exp["params"]["a"] - 0.25) < 3 * exp["errors"]["a"]
    assert exp["p_value"] > 0.001
    assert laws["preferred"] == EXPONENTIAL or laws["delta_aic"] < 2


def test_the_laws_need_four_outlets() -> None:
    assert "error" in compare_laws(OUTLETS[:3], _sample(np.array([2.0, 4.0, 8.0])))


# -- the study -------------------------------------------------------------------------------
def test_a_study_folder_gives_its_clogging_json(tmp_path: Path) -> None:
    """Four outlets, two seeds each: the pooled means and counts per outlet, both laws."""
    rng = np.random.default_rng(11)
    rows = []
    for D, mean in zip([3.0, 4.0, 5.0, 6.0], [2.0, 6.0, 20.0, 80.0], strict=True):
        for seed in (1, 2):
            key = f"D{D}-s{seed}"
            folder = tmp_path / "runs" / key
            folder.mkdir(parents=True)
            sizes = _geometric(rng, mean, 40)
            np.savez(
                folder / "analysis.npz",
                avalanche_size=sizes,
                arch_count=np.full(40, 4),
                arch_span=np.full(40, D + 1.0),
            )
            rows.append(
                {"seed": seed, "hopper.outlet": D, "status": "ok", "key": key, "avalanches": 40}
            )
    write_table(to_table(rows), tmp_path, "results")
    meta = {"columns": ["hopper.outlet"], "gravity": 10.0}
    (tmp_path / "sweep.json").write_text(json.dumps(meta), "utf-8")
    path = write_clogging(tmp_path)
    assert path is not None
    (group,) = json.loads(path.read_text("utf-8"))
    assert group["outlets"] == [3.0, 4.0, 5.0, 6.0]
    assert group["avalanches"] == [80, 80, 80, 80]
    pooled = [
        np.load(tmp_path / "runs" / f"D{D}-s{s}" / "analysis.npz")["avalanche_size"]
        for D in (3.0, 4.0)
        for s in (1, 2)
    ]
    assert group["mean_avalanche"][0] == pytest.approx(np.concatenate(pooled[:2]).mean())
    assert group["laws"]["preferred"] in (POWER, EXPONENTIAL)
    assert set(group["at_paper_outlet"]) == {"outlet", POWER, EXPONENTIAL}


# -- the paper's row ---------------------------------------------------------------------------
def _entry(group: str, means: list[float], sems: list[float]) -> dict:
    outlets = [4.0, 5.0, 6.0, 7.0]
    sizes = _sample(np.array(means), n=60, seed=2)
    return {
        "group": group,
        "outlets": outlets,
        "mean_avalanche": means,
        "mean_avalanche_sem": sems,
        "avalanches": [60] * 4,
        "points": [],
        "laws": compare_laws(np.array(outlets), sizes),
        "at_paper_outlet": {"outlet": 8.0, POWER: 1e4, EXPONENTIAL: 2e4},
    }


def test_equal_sizes_clogging_more_reproduce_the_arching_statement(tmp_path: Path) -> None:
    """Monodisperse means a third of the polydisperse ones at every outlet (ln of the ratio
    -1.2 +- 0.07), reaching 100 at a larger outlet: the D_0 row says reproduced, and the
    D = 8 check gives the fig3 runs' particles per jam (300 out, 2 jams: 150 +- 106)."""
    from granflow.paper.clogging import clogging_claims, clogging_numbers

    entries = [
        _entry("sizes = polydisperse", [10.0, 50.0, 200.0, 900.0], [1.0, 5.0, 20.0, 90.0]),
        _entry("sizes = monodisperse", [3.0, 15.0, 60.0, 250.0], [0.3, 1.5, 6.0, 25.0]),
    ]
    (tmp_path / "clogging.json").write_text(json.dumps(entries), "utf-8")
    fig3 = [
        {"particles_discharged": 100, "jammed_at_s": 20.0},
        {"particles_discharged": 200, "jammed_at_s": 40.0},
        {"particles_discharged": 0, "jammed_at_s": None},
    ]
    numbers = clogging_numbers(tmp_path, fig3)
    assert numbers["polydisperse"]["avalanches"] == [60] * 4
    assert numbers["monodisperse"]["d0"] == pytest.approx(
        6.0 + math.log(100 / 60) / math.log(250 / 60)
    )
    assert numbers["polydisperse"]["d0"] == pytest.approx(5.0 + math.log(2) / math.log(4))
    jams = numbers["paper_outlet_jams"]
    assert jams["particles_per_jam"] == 150 and jams["particles_per_jam_err"] == pytest.approx(
        150 / math.sqrt(2)
    )
    rows: list[tuple] = []
    clogging_claims({"clogging": numbers}, lambda *row: rows.append(row))
    (arching, laws) = rows
    assert arching[0].startswith('Arching: "If it is too small the flow of sand can entirely stop')
    assert arching[2].startswith("reproduced: ln(<s> mono / <s> poly), weighted over the outlets")
    assert "2 jams in 300 particles out: 150 ± 106 a jam" in laws[1]


def test_equal_sizes_clogging_less_do_not_reproduce_it(tmp_path: Path) -> None:
    from granflow.paper.clogging import clogging_claims, clogging_numbers

    entries = [
        _entry("sizes = polydisperse", [3.0, 15.0, 60.0, 250.0], [0.3, 1.5, 6.0, 25.0]),
        _entry("sizes = monodisperse", [10.0, 50.0, 200.0, 900.0], [1.0, 5.0, 20.0, 90.0]),
    ]
    (tmp_path / "clogging.json").write_text(json.dumps(entries), "utf-8")
    rows: list[tuple] = []
    clogging_claims({"clogging": clogging_numbers(tmp_path, None)}, lambda *row: rows.append(row))
    assert rows[0][2].startswith("not reproduced: ln(<s> mono / <s> poly)")
