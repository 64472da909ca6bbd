"""Fuzzing the command line: whatever a user types, granflow answers with exit 0, 2 or 3 and
lines of its own on stderr (one error line at most), never exit 1 and never a traceback."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from granflow.cli import main

KEYS = [
    "scene.dt",
    "scene.steps",
    "scene.seed",
    "scene.units",
    "scene.gravity",
    "scene.name",
    "hopper.theta",
    "hopper.outlet",
    "hopper.height",
    "particles.count",
    "particles.width",
    "particles.diameter",
    "particles.mass_law",
    "particles.region",
    "walls.model",
    "walls.friction",
    "walls.diameters",
    "forces.hertz.Y",
    "forces.normal_dashpot.gamma",
    "forces.normal_dashpot.clip",
    "forces.cundall.mu",
    "forces.cundall.k_s",
    "forces.hooke.k",
    "sources.outlet.below",
    "sources.outlet.every",
    "sources.outlet.opens_at",
    "sources.refill.every",
    "sources.refill.band",
    "observers.snapshots.at",
    "controllers.clogs.quiet",
    "observers.density.n_avg",
    "integrator.name",
    "neighbours.skin",
    "stability.max_overlap",
    "stability.check_every",
    "stability.preflight",
    "hopper",
    "forces",
    "nonsense.key",
    "forces.hertz.young",
]

NUMBERS = st.one_of(
    st.integers(-(10**6), 10**6),
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from([0, 1, -1, 0.5, 1e-300, 1e300, 2e-4, 180, 360]),
)
WORDS = st.sampled_from(
    [
        "true",
        "False",
        "no",
        '"false"',
        "abc",
        '"gear5"',
        '"semi_implicit_euler"',
        '"line_wall"',
        '"disc"',
        '"warn"',
        '"off"',
        "nan",
        "inf",
        "-inf",
        "[1.0, 2.0]",
        "[]",
        "[[0.0, 1.0]]",
        "[-5.0, 5.0, 1.0, 9.0]",
        "{}",
        "{ x = 1 }",
        "[1,",
        "{",
        '""',
        "1e999",
        "0x10",
    ]
)
VALUES = st.one_of(NUMBERS.map(repr), WORDS)
OVERRIDE = st.tuples(st.sampled_from(KEYS), VALUES).map(lambda kv: f"{kv[0]}={kv[1]}")
OUT = st.sampled_from(["fresh"] * 4 + ["under_file", "is_file", "old_run", "deep"])


def _out(kind: str, root: Path) -> Path:
    blocker = root / "file"
    blocker.write_text("x")
    old = root / "old"
    old.mkdir()
    (old / "summary.json").write_text("{}")
    return {
        "fresh": root / "run",
        "under_file": blocker / "run",
        "is_file": blocker,
        "old_run": old,
        "deep": root / "a" / "b" / "c",
    }[kind]


@settings(
    max_examples=400,
    deadline=None,
    derandomize=True,  # the same cases on every run: CI stays reproducible
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    overrides=st.lists(OVERRIDE, max_size=3),
    steps=st.one_of(st.none(), st.integers(-3, 12)),
    out=OUT,
    record=st.booleans(),
    extra=st.sampled_from(
        [[], ["--force"], ["--dt", "-1e-4"], ["--seed", "-3"], ["--unset", "forces.hertz"]]
    ),
)
def test_the_cli_always_answers_in_one_line(
    capsys: pytest.CaptureFixture[str],
    overrides: list[str],
    steps: int | None,
    out: str,
    record: bool,
    extra: list[str],
) -> None:
    capsys.readouterr()
    with tempfile.TemporaryDirectory() as root:
        args = [
            "run",
            "small_hopper",
            "--set",
            "particles.count=30",
            "--out",
            str(_out(out, Path(root))),
        ]
        for assignment in overrides:
            args += ["--set", assignment]
        args += ["--steps", str(steps if steps is not None else 10)]
        args += [] if record else ["--no-record"]
        code = main(args + extra)
    err = capsys.readouterr().err.splitlines()
    event(f"exit {code}")
    assert code in (0, 2, 3), (args, err)
    assert all(line.startswith("granflow: ") for line in err), (args, err)
    errors = [line for line in err if line.startswith("granflow: error:")]
    assert len(errors) == (0 if code == 0 else 1), (args, err)


EXTREMES = ["0", "-1", "1e-300", "1e300", "1e9", "nan", "true", '"x"', "[]"]


@pytest.mark.parametrize("key", [k for k in KEYS if "." in k])
def test_every_key_at_its_extremes(capsys: pytest.CaptureFixture[str], key: str) -> None:
    """Each key at each extreme value, one at a time: the cases random draws rarely meet."""
    with tempfile.TemporaryDirectory() as root:
        for value in EXTREMES:
            out = Path(root) / f"run{EXTREMES.index(value)}"
            args = ["run", "small_hopper", "--set", "particles.count=30", "--steps", "10"]
            code = main([*args, "--set", f"{key}={value}", "--no-record", "--out", str(out)])
            err = capsys.readouterr().err.splitlines()
            assert code in (0, 2, 3), (key, value, err)
            assert all(line.startswith("granflow: ") for line in err), (key, value, err)
            assert len([e for e in err if e.startswith("granflow: error:")]) == (code != 0)


@pytest.fixture(scope="module")
def records(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A real record and its broken relatives: truncated, garbage, empty, a folder."""
    root = tmp_path_factory.mktemp("records")
    assert main(["run", "small_hopper", "--steps", "200", "--out", str(root / "ok")]) == 0
    good = root / "ok" / "run.mcap"
    data = good.read_bytes()
    paths = {"good": good, "folder": root / "ok", "missing": root / "nope.mcap"}
    for name, content in (
        ("truncated", data[: len(data) // 2]),
        ("header_only", data[:20]),
        ("garbage", bytes(range(256)) * 40),
        ("empty", b""),
    ):
        paths[name] = root / f"{name}.mcap"
        paths[name].write_bytes(content)
    return paths


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    command=st.sampled_from(["analyze", "rerun", "run --resume"]),
    record=st.sampled_from(
        ["good", "folder", "missing", "truncated", "header_only", "garbage", "empty"]
    ),
    out=OUT,
)
def test_record_commands_answer_in_one_line(
    records: dict[str, Path], command: str, record: str, out: str
) -> None:
    import contextlib
    import io

    with tempfile.TemporaryDirectory() as root:
        args = [*command.split(), str(records[record]), "--out", str(_out(out, Path(root)))]
        if command == "run --resume":
            args += ["--steps", "5", "--no-record"]
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(args)
    lines = err.getvalue().splitlines()
    event(f"{command} {record}: exit {code}")
    assert code in (0, 2, 3), (args, lines)
    assert all(line.startswith("granflow: ") for line in lines), (args, lines)
    assert len([e for e in lines if e.startswith("granflow: error:")]) == (code != 0)
