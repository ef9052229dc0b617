"""squeal.results: the Summary object (text, HTML, DataFrame) and strict JSON of results."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from squeal import results
from squeal.results import Field, Summary, Table


class Result:
    n_days = 12
    kappa = 1.83946
    interval = (1.0, np.float64(2.5))
    missing = math.nan
    name = "bins"


FIELDS = (Field("n_days", "days", ",d"), Field("kappa", "kappa", ".3f", "-"),
          Field("interval", "interval", ".2f"), Field("missing", "missing", ".2f"),
          Field("name", "method"), Field("doubled", "twice the days", "d",
                                         get=lambda r: 2 * r.n_days))


def test_field_values_are_plain_and_null_where_undefined():
    values = results.field_values(Result(), FIELDS)
    assert values == {"n_days": 12, "kappa": 1.83946, "interval": [1.0, 2.5], "missing": None,
                      "name": "bins", "doubled": 24}
    assert type(values["interval"][1]) is float
    assert json.loads(results.to_json(values)) == values


def test_to_json_refuses_nothing_and_never_writes_nan():
    text = results.to_json({"a": np.nan, "b": [np.inf, 1], "c": np.int64(3)})
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"a": None, "b": [None, 1], "c": 3}


def test_field_table_text_has_one_line_per_field_with_units():
    table = results.field_table(Result(), FIELDS)
    lines = table.text().splitlines()
    assert len(lines) == len(FIELDS)
    assert lines[1].split() == ["kappa", "[-]", "1.839"]
    assert lines[2].endswith("[1.00, 2.50]") and lines[3].endswith("-")


def test_summary_text_html_and_frame():
    frame = pd.DataFrame({"estimate": [1.0, -2.0], "n": [3, 4]},
                         index=pd.Index(["alpha", "beta"], name="coefficient"))
    s = Summary("A title", [Table(frame, "main", {"estimate": ".2f"}),
                            results.field_table(Result(), FIELDS[:1])],
                notes=["a note <b>"], warnings=["SYNTHETIC"])
    text = str(s)
    lines = text.splitlines()
    assert lines[:3] == ["A title", "=======", "SYNTHETIC"]
    assert "alpha" in text and "-2.00" in text and text.endswith("a note <b>")
    # integer columns stay integers in the text (no "3.0")
    assert any(line.split() == ["alpha", "1.00", "3"] for line in lines)
    html = s._repr_html_()
    assert html.count("<table") == 2 and "&lt;b&gt;" in html and "<b>" not in html
    pd.testing.assert_frame_equal(s.to_frame(), frame)
    assert s.to_frame() is not s.tables[0].frame


@pytest.mark.parametrize("value, fmt, text", [(None, ".2f", "-"), (math.nan, ".2f", "-"),
                                              (1234567, ",d", "1,234,567"), ("x", ".2f", "x"),
                                              ([0.5, None], ".1f", "[0.5, -]")])
def test_format_value(value, fmt, text):
    assert results.format_value(value, fmt) == text
