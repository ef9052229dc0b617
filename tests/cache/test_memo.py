"""The content-keyed result cache: a hit returns exactly what a computation gives; any change of
an argument, of a file's contents, of the code or of a library version misses."""

from __future__ import annotations

import dataclasses
import functools
import pickle

import numpy as np
import pandas as pd
import pytest

from squeal.cache import memo
from squeal.studies import recovery, synthetic


@pytest.fixture(autouse=True)
def cache_on(monkeypatch):
    monkeypatch.setenv(memo.ENV_SWITCH, "on")


def _calls(monkeypatch):
    """Count the real computations behind memo.cached (recovery.campaign_days is wrapped)."""
    calls = []
    original = recovery.campaign_days

    def counted(seed, **kwargs):
        calls.append(seed)
        return original(seed, **kwargs)

    counted.__module__, counted.__qualname__ = original.__module__, original.__qualname__
    monkeypatch.setattr(recovery, "campaign_days", counted)
    return calls, counted


def test_a_hit_returns_the_computed_result_and_computes_nothing(tmp_path, monkeypatch):
    calls, function = _calls(monkeypatch)
    first = memo.cached(function, root=tmp_path, seed=3, n_days=60)
    again = memo.cached(function, root=tmp_path, seed=3, n_days=60)
    assert calls == [3]
    pd.testing.assert_frame_equal(first, again)
    pd.testing.assert_frame_equal(again, recovery.campaign_days(3, n_days=60))


def test_every_argument_is_part_of_the_key(tmp_path, monkeypatch):
    calls, function = _calls(monkeypatch)
    design = synthetic.CampaignDesign()
    base = {"seed": 3, "n_days": 60, "design": design, "dates": True}
    memo.cached(function, root=tmp_path, **base)
    changes = [{"seed": 4}, {"n_days": 61}, {"dates": False},
               {"design": dataclasses.replace(design, contamination_sd=design.contamination_sd
                                              * (1 + 1e-15))}]
    for change in changes:
        memo.cached(function, root=tmp_path, **{**base, **change})
    assert len(calls) == 1 + len(changes)  # each change a miss, computed afresh
    memo.cached(function, root=tmp_path, **base)
    assert len(calls) == 1 + len(changes)  # and the original still a hit


def test_a_change_of_code_or_library_version_misses(tmp_path, monkeypatch):
    calls, function = _calls(monkeypatch)
    memo.cached(function, root=tmp_path, seed=1, n_days=40)
    monkeypatch.setattr(memo, "source_hash", lambda: "0" * 64)  # the package's code changed
    memo.cached(function, root=tmp_path, seed=1, n_days=40)
    assert len(calls) == 2
    versions = memo.library_versions()
    monkeypatch.setattr(memo, "library_versions", lambda: {**versions, "numpy": "0.0"})
    memo.cached(function, root=tmp_path, seed=1, n_days=40)
    assert len(calls) == 3
    # the entries of the older code were removed when the new one was written
    assert len(list((tmp_path / memo.FOLDER_NAME).iterdir())) == 1


def test_files_are_keyed_by_their_path_and_contents(tmp_path):
    a = tmp_path / "a.csv"
    a.write_text("x\n1\n")
    before = memo.key(recovery.campaign_days, {"path": a})
    assert memo.key(recovery.campaign_days, {"path": a}) == before
    a.write_text("x\n2\n")  # same name, new contents
    assert memo.key(recovery.campaign_days, {"path": a}) != before
    b = tmp_path / "b.csv"
    b.write_text("x\n2\n")  # same contents, another file (whose name a result may carry)
    assert memo.key(recovery.campaign_days, {"path": b}) != memo.key(recovery.campaign_days,
                                                                     {"path": a})


def test_arrays_frames_floats_and_partials_are_keyed_exactly():
    k = functools.partial(memo.key, recovery.campaign_days)
    x = np.arange(5.0)
    y = x.copy()
    y[2] = np.nextafter(y[2], 10)
    assert k({"x": x}) != k({"x": y})
    assert k({"x": 0.1}) != k({"x": 0.1 + 1e-17 + 2**-56})
    frame = pd.DataFrame({"a": [1, 2], "b": [0.5, 0.25]})
    changed = frame.copy()
    changed.loc[1, "b"] = 0.26
    assert k({"f": frame}) != k({"f": changed})
    p1 = functools.partial(synthetic.simulate_days, n_days=10)
    p2 = functools.partial(synthetic.simulate_days, n_days=11)
    assert k({"f": p1}) != k({"f": p2})
    assert k({"f": p1}) == k({"f": functools.partial(synthetic.simulate_days, n_days=10)})


def test_what_cannot_be_keyed_exactly_is_refused_and_then_computed_every_time(tmp_path):
    calls = []

    def counted(seed):
        calls.append(seed)
        return recovery.campaign_days(seed, n_days=90)

    for _ in range(2):
        memo.cached(recovery.parameter_recovery.__wrapped__, root=tmp_path,
                    simulate_days=lambda s: counted(s), n_campaigns=1, kappa=1.8,
                    methods=("bins",))
    assert len(calls) == 2  # computed both times
    assert not (tmp_path / memo.FOLDER_NAME).exists()  # nothing kept


def test_what_cannot_be_keyed_exactly_raises_in_key():
    with pytest.raises(TypeError, match="only module-level squeal functions"):
        memo.key(recovery.campaign_days, {"f": lambda s: s})
    with pytest.raises(TypeError, match="only module-level squeal functions"):
        memo.key(np.mean, {})
    with pytest.raises(TypeError, match="cannot key"):
        memo.key(recovery.campaign_days, {"x": object()})


def test_an_unreadable_entry_is_recomputed_and_switching_off_computes(tmp_path, monkeypatch):
    calls, function = _calls(monkeypatch)
    memo.cached(function, root=tmp_path, seed=2, n_days=30)
    (entry,) = memo.folder(tmp_path).glob("*.pickle")
    entry.write_bytes(pickle.dumps(1)[:3])  # truncated
    value = memo.cached(function, root=tmp_path, seed=2, n_days=30)
    assert len(calls) == 2
    pd.testing.assert_frame_equal(value, synthetic.simulate_days(2, 30))
    monkeypatch.setenv(memo.ENV_SWITCH, "off")
    memo.cached(function, root=tmp_path, seed=2, n_days=30)
    assert len(calls) == 3
    assert not memo.enabled()
    monkeypatch.delenv(memo.ENV_SWITCH)  # off unless asked for: library, CLI and tests compute
    assert not memo.enabled()


def test_source_hash_covers_subpackages():
    # plotting is a package: its files count too
    from pathlib import Path

    package = Path(memo.__file__).parents[1]
    assert any(p.parent.name == "plotting" for p in package.rglob("*.py"))
    assert len(memo.source_hash()) == 64


def test_files_a_function_reads_besides_its_arguments_are_part_of_the_key(tmp_path,
                                                                         monkeypatch):
    calls, function = _calls(monkeypatch)
    truth = tmp_path / "truth.json"
    truth.write_text("{}")
    memo.cached(function, root=tmp_path, depends_on=[truth], seed=1, n_days=20)
    memo.cached(function, root=tmp_path, depends_on=[truth], seed=1, n_days=20)
    truth.write_text('{"seed": 1}')
    memo.cached(function, root=tmp_path, depends_on=[truth], seed=1, n_days=20)
    assert len(calls) == 2


def test_memoize_keys_the_bound_arguments_defaults_and_keyword_arguments(tmp_path, monkeypatch):
    monkeypatch.setattr(memo.paths, "GENERATED", tmp_path)
    calls = []

    def study(seed, n=3, **options):
        calls.append((seed, n, options))
        return [seed, n, options]

    study.__module__, study.__qualname__ = "squeal.studies.recovery", "study_in_a_test"
    wrapped = memo.memoize(study)
    assert wrapped(1) == wrapped(1, 3) == wrapped(seed=1, n=3) == [1, 3, {}]
    assert len(calls) == 1  # the same bound arguments, defaults applied
    assert wrapped(1, scale=2.0) == [1, 3, {"scale": 2.0}]
    assert wrapped(1, scale=2.5) == [1, 3, {"scale": 2.5}]
    assert len(calls) == 3
    monkeypatch.setenv(memo.ENV_SWITCH, "off")
    wrapped(1)
    assert len(calls) == 4  # off: the plain function


def test_a_memoized_study_gives_exactly_the_computed_numbers(tmp_path, monkeypatch):
    monkeypatch.setattr(memo.paths, "GENERATED", tmp_path)
    days = functools.partial(recovery.campaign_days, n_days=365)
    kwargs = {"n_campaigns": 3, "kappa": 1.84, "seed": 5}
    first = recovery.parameter_recovery(days, **kwargs)  # computed and stored
    hit = recovery.parameter_recovery(days, **kwargs)    # read back
    monkeypatch.setenv(memo.ENV_SWITCH, "off")
    plain = recovery.parameter_recovery(days, **kwargs)  # computed, no cache
    pd.testing.assert_frame_equal(first, plain, check_exact=True)
    pd.testing.assert_frame_equal(hit, plain, check_exact=True)
    assert len(list(memo.folder(tmp_path).glob("*.pickle"))) == 1
    assert len(list(memo.folder(tmp_path).iterdir())) == 1  # no lock file beside it


def test_two_processes_asking_for_the_same_entry_compute_it_once(tmp_path):
    import os
    import subprocess
    import sys

    log = tmp_path / "computed.log"
    script = f"""
import time
from pathlib import Path
from squeal.cache import memo
from squeal.studies import recovery

def compute():
    with open({str(log)!r}, "a") as f:
        f.write("computed\\n")
    time.sleep(1.0)
    return 42

print(memo._lookup_or_compute(recovery.campaign_days, {{"seed": 99}}, compute,
                              Path({str(tmp_path)!r}), ()))
"""
    env = {**os.environ, memo.ENV_SWITCH: "on"}
    children = [subprocess.Popen([sys.executable, "-c", script], env=env,
                                 stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [c.communicate(timeout=60)[0].strip() for c in children]
    assert outputs == ["42", "42"]
    assert log.read_text() == "computed\n"  # the second waited and read the first's result
    # the cache holds the entry and nothing else (no lock file left)
    assert [p.suffix for p in memo.folder(tmp_path).iterdir()] == [".pickle"]
