"""``squeal report``: the report notebook executed as the chapters are (papermill, every figure
legible), one self-contained HTML file that opens offline in Chromium and holds each site's
name, figures and the alpha and beta ``squeal fit --json`` gives, for one site and for a
network; the PDF; one-line errors before and after the notebook starts, no output damaged."""

from __future__ import annotations

import html.parser
import io
import json
from pathlib import Path

import pytest
from chapter_runner import execute_myst, figures
from cli_runner import simulate_campaign, squeal
from html_check import check_single_file

from squeal import report
from squeal.cli import build_parser
from squeal.plotting import legibility_problems
from squeal.report import render


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return simulate_campaign(tmp_path_factory.mktemp("site"), seed=4, years=1)


@pytest.fixture(scope="module")
def network(tmp_path_factory):
    folder = tmp_path_factory.mktemp("network")
    status, _, err = squeal("simulate", "--out", folder, "--sites", 3, "--seed", 2,
                            "--years", 1)
    assert status == 0, err
    return folder


def site_args(folder: Path) -> list:
    return ["--passes", folder / "passes.parquet", "--weather", folder / "weather.csv"]


def network_args(folder: Path) -> list:
    return ["--passes", folder / "passes", "--weather", folder / "weather.csv", "--by", "site"]


def fit_json(*args) -> dict:
    result = squeal("fit", *args, "--json")
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


class Page(html.parser.HTMLParser):
    """The elements of a page that could reach outside it, and its images."""

    def __init__(self, text: str):
        super().__init__()
        self.tags: list[str] = []
        self.sources: list[str] = []
        self.links: list[str] = []
        self.images: list[dict] = []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if "src" in a:
            self.sources.append(a["src"])
        if "href" in a:
            self.links.append(a["href"])
        if tag == "img":
            self.images.append(a)


def assert_self_contained(text: str) -> Page:
    page = Page(text)
    assert not {"script", "link", "iframe", "object", "embed"} & set(page.tags)
    assert page.sources and all(s.startswith("data:image/png;base64,") for s in page.sources)
    assert all(h.startswith("#") for h in page.links)
    assert "http://" not in text and "https://" not in text
    return page


def assert_holds_the_fits(text: str, page: Page, fits: dict) -> None:
    """``fits``: site name -> method -> ``squeal fit --json`` output."""
    for name, by_method in fits.items():
        assert name in text
        for out in by_method.values():
            # every digit, as JSON writes the float
            assert f">{json.dumps(out['alpha'])}<" in text
            assert f">{json.dumps(out['beta'])}<" in text
        shown = [i for i in page.images if i["alt"].startswith(f"{name}:")]
        assert any("Figure 7 analogue" in i["alt"] for i in shown)
        assert len(shown) >= 2


@pytest.mark.chapter
def test_report_notebook_runs_as_a_chapter_and_holds_what_fit_gives(campaign, tmp_path):
    argv = [*map(str, site_args(campaign)), "--title", "Curve 7", "--out", "r.html"]
    notebook = execute_myst(report.TEMPLATE, {"argv": argv}, cwd=tmp_path,
                            name="report-template")
    problems = legibility_problems(figures(notebook), column_px=render.COLUMN_PX)
    assert not problems, problems
    streams = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs
               if o.output_type == "stream"]
    assert not streams, [o.text[:200] for o in streams]  # no warning, nothing printed
    text = render.notebook_html(notebook, "Curve 7")
    page = assert_self_contained(text)
    name = str(campaign / "passes.parquet")
    assert_holds_the_fits(text, page, {name: {m: fit_json(*site_args(campaign), "--method", m)
                                              for m in ("bins", "mle")}})
    assert "<title>Curve 7</title>" in text and "SYNTHETIC data" in text
    assert len(page.images) == 4  # the days, Figure 7, the calibration of each method


@pytest.mark.chapter
def test_report_of_several_passes_files_holds_what_fit_gives_for_them(campaign, tmp_path):
    import pyarrow.parquet as pq

    table = pq.read_table(campaign / "passes.parquet")
    half = table.num_rows // 2
    parts = [tmp_path / "exports" / name for name in ("a.parquet", "b.parquet")]
    parts[0].parent.mkdir()
    pq.write_table(table.slice(0, half), parts[0])
    pq.write_table(table.slice(half), parts[1])
    # two files as two --passes options, and as a folder: one site, read in file order
    two = ["--passes", parts[0], "--passes", parts[1], "--weather", campaign / "weather.csv"]
    out = tmp_path / "r.html"
    result = squeal("report", *two, "--title", "Two exports", "--out", out)
    assert result.returncode == 0, result.stderr
    text = out.read_text(encoding="utf-8")
    page = assert_self_contained(text)
    fits = {m: fit_json(*two, "--method", m) for m in ("bins", "mle")}
    assert fits["bins"] == fit_json("--passes", parts[0].parent, "--weather",
                                    campaign / "weather.csv", "--method", "bins")
    assert fits["bins"]["n_passes_read"] == table.num_rows
    assert_holds_the_fits(text, page, {f"{parts[0]} and 1 more": fits})
    assert f"{half:,d}" in text and f"{table.num_rows - half:,d}" in text  # rows per file


@pytest.mark.chapter
def test_report_of_a_network_html_and_pdf(network, tmp_path):
    out = tmp_path / "network.html"
    result = squeal("report", *network_args(network), "--title", "Three curves", "--out", out,
                    "--pdf")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # no progress bar when stderr is not a terminal, no warning
    assert result.stdout.split() == [str(out), str(out.with_suffix(".pdf"))]
    text = out.read_text(encoding="utf-8")
    page = assert_self_contained(text)
    by_method = {m: fit_json(*network_args(network), "--method", m) for m in ("bins", "mle")}
    sites = [s["site"] for s in by_method["bins"]["sites"]]
    assert sites == ["S01", "S02", "S03"]
    assert_holds_the_fits(text, page, {s: {m: next(x for x in by_method[m]["sites"]
                                                    if x["site"] == s) for m in by_method}
                                       for s in sites})
    pooled = by_method["bins"]["pooled"]["beta"]
    assert f"{pooled:.4f}" in text  # the pooled fit's table
    for s in sites:
        assert f'id="site-{s}"' in text and f'href="#site-{s}"' in text
    problems, info = check_single_file(out)
    assert not problems, problems
    assert len(info["images"]) == len(page.images) and all(w > 0 for w, _ in info["images"])
    from pypdf import PdfReader

    pdf = PdfReader(io.BytesIO(out.with_suffix(".pdf").read_bytes()))
    words = "".join(p.extract_text() for p in pdf.pages)
    assert len(pdf.pages) >= 6 and all(f"Site {s}" in words for s in sites)
    assert "Three curves" in words


def test_report_help_lists_fits_input_options():
    fit = build_parser()._subparsers._group_actions[0].choices["fit"]
    rep = build_parser()._subparsers._group_actions[0].choices["report"]
    options = {o for a in fit._actions for o in a.option_strings}
    shared = options - {"--method", "--json", "--plot"}
    assert shared <= {o for a in rep._actions for o in a.option_strings}


@pytest.mark.parametrize("extra, message", [
    (["--title", " ", "--out", "OUT/r.html"], "report: --title must not be empty"),
    (["--title", "t", "--out", "OUT/r.txt"], "name the report with .html"),
    (["--title", "t", "--out", "OUT/r.html", "--lenient"], "--lenient needs --rejects"),
    (["--title", "t", "--out", "OUT/r.html", "--mu1", "0"], "--mu1 must not be 0"),
    (["--title", "t", "--out", "OUT/r.html", "--rejects", "OUT/r.html", "--lenient"],
     "is the output --out"),
])
def test_options_refused_before_anything_is_read(campaign, tmp_path, extra, message):
    extra = [e.replace("OUT", str(tmp_path)) for e in extra]
    result = squeal("report", *site_args(campaign), *extra)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.count("\n") == 1 and message in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_output_over_an_input_is_refused(campaign, tmp_path):
    weather = tmp_path / "weather.html"  # a weather file named like a report
    weather.write_bytes((campaign / "weather.csv").read_bytes())
    before = weather.read_bytes()
    result = squeal("report", "--passes", campaign / "passes.parquet", "--weather", weather,
                    "--title", "t", "--out", weather)
    assert result.returncode == 2 and "is the input --weather" in result.stderr
    assert weather.read_bytes() == before


@pytest.mark.chapter
def test_bad_row_is_the_one_line_error_of_fit_and_no_output_is_touched(tmp_path):
    passes = tmp_path / "passes.csv"
    rows = ["timestamp,speed_kmh,squeal"] + [
        f"2020-01-{d:02d}T08:{m:02d}:00+10:00,{30 + m % 7},{int(m % 9 == 0)}"
        for d in range(1, 21) for m in range(0, 60, 3)]
    rows[57] = "2020-01-03T19:00:00+10:00,fast,0"
    passes.write_text("\n".join(rows) + "\n")
    weather = tmp_path / "weather.csv"
    weather.write_text("date,rh_percent\n" + "".join(
        f"2020-01-{d:02d},{40 + 2 * d}\n" for d in range(1, 21)))
    out = tmp_path / "r.html"
    out.write_text("an earlier report\n")
    fit = squeal("fit", "--passes", passes, "--weather", weather)
    rep = squeal("report", "--passes", passes, "--weather", weather, "--title", "t",
                 "--out", out)
    assert fit.returncode == rep.returncode == 2
    assert rep.stderr == fit.stderr and rep.stderr.count("\n") == 1
    assert "passes.csv:58: column speed_kmh" in rep.stderr
    assert out.read_text() == "an earlier report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["passes.csv", "r.html",
                                                          "weather.csv"]
