"""The ``squeal`` command, run as a user would (a subprocess of the installed script)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SQUEAL = Path(sys.executable).with_name("squeal")


def squeal(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(SQUEAL), *args], capture_output=True, text=True, timeout=120)


def test_predict_json_gives_the_published_models_values():
    result = squeal("predict", "--rh", "0", "100", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert set(out) == {"kappa", "rh_percent", "mu", "p_squeal"}
    assert abs(out["kappa"] - 1.8395) < 5e-5
    assert out["rh_percent"] == [0.0, 100.0]
    assert abs(out["p_squeal"][0] - 0.0264) < 5e-5
    assert abs(out["p_squeal"][1] - 0.0590) < 5e-5


def test_predict_table_lists_each_humidity():
    result = squeal("predict", "--rh", "0", "50", "100")
    assert result.returncode == 0
    lines = result.stdout.strip().splitlines()
    assert lines[0].startswith("kappa = 1.8395")
    assert len(lines) == 2 + 3


def test_predict_overrides_change_the_answer():
    base = json.loads(squeal("predict", "--rh", "50", "--json").stdout)
    faster = json.loads(squeal("predict", "--rh", "50", "--json", "--mean-speed-kmh", "60").stdout)
    assert faster["kappa"] > base["kappa"]
    assert faster["p_squeal"][0] < base["p_squeal"][0]
    beta = json.loads(squeal("predict", "--rh", "50", "--json", "--beta", "0").stdout)
    assert beta["p_squeal"][0] > base["p_squeal"][0]


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--rh", "120"], "within 0-100"),
        (["--rh", "-1"], "within 0-100"),
        (["--rh", "abc"], "not a number"),
        (["--rh", "nan"], "not a finite number"),
        (["--rh", "50", "--sd-speed-kmh", "0"], "must be > 0"),
        (["--rh", "50", "--sd-speed-kmh", "-3"], "must be > 0"),
        (["--rh", "50", "--mean-speed-kmh", "0"], "--mean-speed-kmh: must be > 0"),
        (["--rh", "50", "--alpha", "inf"], "not a finite number"),
        ([], "required"),
    ],
)
def test_predict_bad_arguments_give_one_line_and_status_2(args, fragment):
    result = squeal("predict", *args)
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert fragment in lines[0]
    assert "Traceback" not in result.stderr
