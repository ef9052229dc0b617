"""squeal.io.inputs: the paths a user gave, kept as given through copies and pickles."""

from __future__ import annotations

import copy
import pickle

import pytest

from squeal.io.inputs import InputPaths, specs_of


@pytest.mark.parametrize("clone", [copy.copy, copy.deepcopy,
                                   lambda p: pickle.loads(pickle.dumps(p))],
                         ids=["copy", "deepcopy", "pickle"])
def test_a_copy_keeps_the_paths(clone):
    # A network run on Python 3.13 copies its --passes; a copy made from the joined
    # text read '/tmp/N' as the one-character paths '/', 't', 'm', 'p', ...
    paths = InputPaths(["/data/site a/passes.csv", "/data/b.parquet"])
    copied = clone(clone(paths))
    assert isinstance(copied, InputPaths)
    assert copied.specs == paths.specs == specs_of(copied)
    assert copied == "/data/site a/passes.csv /data/b.parquet"
