"""The published model of eqs (14)-(16) is one value, :data:`squeal.models.PAPER_MODEL`, looked
up once from the paper's table: no signature of the library repeats its numbers as defaults."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import pytest

import squeal
from squeal import models
from squeal.models import PAPER_MODEL, SquealModel
from squeal.paper import PAPER_PARAMETERS

SRC = Path(squeal.__file__).parent
FIELDS = {f.name for f in dataclasses.fields(SquealModel)}
#: A signature may take up to this many of its defaults from the published model: one line of
#: eq (14) (intercept and slope) or the speed statistics of eq (15), or S_crit alone. A function
#: that needs more of the model takes ``model: SquealModel = PAPER_MODEL``.
MAX_MODEL_DEFAULTS = 2


def _defaults(function: ast.FunctionDef | ast.AsyncFunctionDef):
    args = function.args
    positional = args.posonlyargs + args.args
    pairs = list(zip(positional[len(positional) - len(args.defaults):], args.defaults,
                     strict=True))
    pairs += [(a, d) for a, d in zip(args.kwonlyargs, args.kw_defaults, strict=True)
              if d is not None]
    return pairs


def _is_paper_value(node: ast.AST) -> bool:
    return isinstance(node, ast.Call) and "paper_value" in (
        getattr(node.func, "id", None), getattr(node.func, "attr", None))


def _calls_paper_value(node: ast.AST) -> bool:
    return any(_is_paper_value(n) for n in ast.walk(node))


def _from_model(node: ast.AST) -> bool:
    names = {getattr(n, "id", None) or getattr(n, "attr", None) for n in ast.walk(node)}
    return "PAPER_MODEL" in names or _calls_paper_value(node)


def _modules():
    paths = sorted(SRC.rglob("*.py"))
    assert len(paths) > 20
    for path in paths:
        yield path.relative_to(SRC), ast.parse(path.read_text())


def test_no_default_looks_up_a_model_parameter_in_the_table():
    """Defaults come from PAPER_MODEL; only models.SquealModel.published reads the table."""
    found = []
    for rel, tree in _modules():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                values = [d for _, d in _defaults(node)]
            elif isinstance(node, ast.AnnAssign) and node.value is not None:
                values = [node.value]
            else:
                continue
            for value in values:
                for call in ast.walk(value):
                    if (_is_paper_value(call) and call.args
                            and getattr(call.args[0], "value", None) in FIELDS):
                        found.append(f"{rel}:{value.lineno} {ast.unparse(call)}")
    assert not found, "defaults that read the published model from the table: " + ", ".join(found)


def test_no_signature_repeats_the_published_model():
    crowded = {}
    for rel, tree in _modules():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                named = [a.arg for a, d in _defaults(node) if _from_model(d)]
                if len(named) > MAX_MODEL_DEFAULTS:
                    crowded[f"{rel}:{node.lineno} {node.name}"] = named
    assert not crowded, f"take model: SquealModel = PAPER_MODEL instead: {crowded}"


def test_the_check_sees_a_repeated_signature():
    source = ("def f(mu, alpha=PAPER_MODEL.alpha, beta=PAPER_MODEL.beta,\n"
              "      sd_speed_kmh=paper_value('sd_speed_kmh')):\n    pass\n")
    function = ast.parse(source).body[0]
    assert [a.arg for a, d in _defaults(function) if _from_model(d)] == [
        "alpha", "beta", "sd_speed_kmh"]


def test_paper_model_is_the_table():
    assert {name: getattr(PAPER_MODEL, name) for name in FIELDS} == {
        name: PAPER_PARAMETERS[name].value for name in FIELDS}
    assert PAPER_MODEL == SquealModel.published()
    assert PAPER_MODEL.kappa == float(models.speed_ratio_kappa(37.2, 14.3))
    assert round(PAPER_MODEL.kappa, 2) == PAPER_PARAMETERS["kappa"].value


def test_a_fitted_model_is_a_changed_copy():
    fitted = PAPER_MODEL.replace(alpha=1.0, beta=-1.5)
    assert (fitted.alpha, fitted.beta) == (1.0, -1.5)
    assert fitted.mean_speed_kmh == PAPER_MODEL.mean_speed_kmh and PAPER_MODEL.alpha == 1.19
    with pytest.raises(dataclasses.FrozenInstanceError):
        PAPER_MODEL.alpha = 0.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        SquealModel(1.19, -1.2, 0.6, -0.0022, 37.2, 14.3, 0.0)  # keyword-only: no order to confuse
    assert float(models.squeal_probability_vs_humidity(0.0, fitted)) == float(
        models.squeal_probability_complex(0.6, 1.0, -1.5, PAPER_MODEL.kappa))
