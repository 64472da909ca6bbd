"""Scene and study files are UTF-8 (TOML says so), read as such whatever the locale; bytes
that are not UTF-8 are bad input; and what granflow prints never fails on an ASCII
terminal."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from granflow.cli import main

SCENE = """\
[scene]
name = "{name}"
dt = 1e-4
steps = 20
[particles]
positions = [[0.0, 0.0], [1.5, 0.0]]
[forces.hertz]
Y = 1e6
"""


def test_a_scene_that_is_not_utf8_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(SCENE.format(name="Trichter-\u00fc").encode("latin-1"))
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--no-record"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and str(path) in err[0] and "UTF-8" in err[0], err
    assert "line 2" in err[0], err  # where the first bad byte is
    assert not (tmp_path / "run").exists()


def test_a_study_that_is_not_utf8_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "study.toml"
    path.write_bytes(b'[sweep]\nscene = "small_hopper"\n# \xff\xfe\nseeds = [1]\n')
    assert main(["sweep", str(path), "--out", str(tmp_path / "sweep")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and str(path) in err[0] and "UTF-8" in err[0], err


def _ascii_env() -> dict[str, str]:
    """A C locale without UTF-8 coercion, and an ASCII stdout and stderr."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LC_", "PYTHONUTF8"))}
    return env | {
        "LANG": "C",
        "LC_ALL": "C",
        "PYTHONCOERCECLOCALE": "0",
        "PYTHONUTF8": "0",
        "PYTHONIOENCODING": "ascii",
    }


def test_a_utf8_scene_runs_under_a_c_locale_and_prints_to_an_ascii_stdout(
    tmp_path: Path,
) -> None:
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.format(name="Trichter-\u00fc \u03b8"), encoding="utf-8")
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, "-m", "granflow.cli", "run", str(path), "--out", str(out), "--no-record"],
        capture_output=True,
        env=_ascii_env(),
        timeout=120,
    )
    assert done.returncode == 0, done.stderr.decode(errors="replace")
    assert b"Traceback" not in done.stderr
    assert (
        json.loads((out / "summary.json").read_text("utf-8"))["scene"] == "Trichter-\u00fc \u03b8"
    )
    assert done.stdout.startswith(b"Trichter-\\xfc \\u03b8: 20 steps"), done.stdout
