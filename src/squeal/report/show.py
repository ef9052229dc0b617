"""How the report notebook displays a :class:`squeal.report.contents.Report`: headings with
anchors, the library's result objects (their ``_repr_html_``), tables and figures.

Each ``*_parts`` function returns the displayable items of one part of the report, in order;
:func:`show` displays them in the notebook. Figures are drawn by :mod:`squeal.plotting` in the
book's style and shown as PNG (:func:`squeal.plotting.figure_png`, with its text-size record)
with a text alternative naming the site.
"""

from __future__ import annotations

import base64
import html
import re

from squeal.report import contents

SYNTHETIC_BANNER = ("SYNTHETIC data: these passes were made by 'squeal simulate' (truth.json "
                    "beside them), not measured at a curve. Every number below is of the "
                    "stand-in; generating values are shown beside the estimates.")


class HTML:
    """An HTML fragment for the notebook (``text/html``)."""

    def __init__(self, text: str):
        self.text = text

    def _repr_html_(self) -> str:
        return self.text


class Figure:
    """A matplotlib figure as the report shows it: the PNG of
    :func:`squeal.plotting.figure_png` and a text alternative (``text/plain``)."""

    def __init__(self, fig, alt: str):
        import matplotlib.pyplot as plt

        from squeal import plotting

        self.png, record = plotting.figure_png(fig)
        self.width_px = record["display_width_px"]
        self.alt = alt
        plt.close(fig)

    def _repr_mimebundle_(self, include=None, exclude=None):
        # The PNG has more pixels than it is shown with: the width to show it at goes along.
        return ({"image/png": base64.b64encode(self.png).decode("ascii"), "text/plain": self.alt},
                {"image/png": {"width": self.width_px}})


def show(items) -> None:
    """Display each item in the notebook."""
    from IPython.display import display

    for item in items:
        display(item)


def anchor(name: str) -> str:
    """An HTML id for a site's section (``site-`` and the name's letters, digits, ``-_.``)."""
    return "site-" + re.sub(r"[^A-Za-z0-9_.-]+", "-", str(name)).strip("-")


def heading(level: int, text: str, ident: str | None = None) -> HTML:
    ident_attr = f' id="{html.escape(ident)}"' if ident else ""
    return HTML(f"<h{level}{ident_attr}>{html.escape(text)}</h{level}>")


def paragraph(text: str, cls: str | None = None) -> HTML:
    cls_attr = f' class="{cls}"' if cls else ""
    return HTML(f"<p{cls_attr}>{html.escape(text)}</p>")


def details(summary: str, body_html: str) -> HTML:
    """A part a reader opens when wanted (``<details>``: no script needed)."""
    return HTML(f"<details><summary>{html.escape(summary)}</summary>{body_html}</details>")


def header_parts(report: contents.Report) -> list:
    """The title, the SYNTHETIC banner (synthetic input only), the inputs and options and, for
    a network, the list of its sites' sections."""
    from squeal import __version__

    where = ("these sites' passes and weather" if report.network is not None
             and len(report.sites) > 1 else "this site's passes and weather")
    parts = [heading(1, report.title),
             paragraph(f"Made by squeal {__version__} ('squeal report'): the paper's analysis "
                       f"(eqs 14-16, Figure 7) of {where}.", "lead")]
    if report.synthetic:
        parts.append(paragraph(SYNTHETIC_BANNER, "synthetic"))
    parts.append(contents.options_table(report.args))
    if report.network is not None and len(report.sites) > 1:
        items = "".join(f'<li><a href="#{anchor(s.name)}">{html.escape(s.name)}</a></li>'
                        for s in report.sites)
        parts.append(HTML(f'<nav class="sites"><p>Sites:</p><ul>{items}</ul></nav>'))
    return parts


def network_parts(report: contents.Report) -> list:
    """A network's part: the accounting of every site, each method's fits with the pooled
    model (the report of ``squeal fit --by site``), and the pooled beta against each site's."""
    from squeal import plotting

    if report.network is None:
        return []
    parts = [heading(2, "The network: every site and the pooled model", "network"),
             report.network.summary()]
    for method, result in report.network_fits.items():
        parts.append(heading(3, f"Fits by method {method}"))
        parts.append(result.summary())
        ax = plotting.plot_pooled_beta(result, synthetic=report.synthetic)
        ax.figure.set_size_inches(6.4, 0.45 * len(report.network.sites) + 2.4)
        parts.append(Figure(ax.figure, f"pooled beta and each site's beta ({method}): "
                                       + ", ".join(report.network.sites)))
    return parts


def site_parts(section: contents.SiteSection, report: contents.Report) -> list:
    """One site's section: the day table and its account, the Figure 7 analogue, the fits,
    the rivals' verdict, the speed check and the calibration of held-out days."""
    from squeal import plotting

    name, table = section.name, section.analysis.table
    parts = [heading(2, f"Site {name}", anchor(name))]
    parts += [heading(3, "The day table"),
              paragraph("Passes, squeal events and mean relative humidity per local calendar "
                        "day, and the account of every row read (read = used + rejected + on "
                        "days without weather)."),
              table.summary()]
    for extra in (contents.rejects_table(table), contents.days_without_weather_table(table)):
        if extra is not None:
            parts.append(extra)
    if len(table.days):
        ax_rh, _ = plotting.plot_humidity_and_squeal_over_time(table.days,
                                                               synthetic=report.synthetic)
        ax_rh.set_title(f"{name}: the days")
        parts.append(Figure(ax_rh.figure, f"{name}: daily mean RH and squeal events by day"))
    bins = section.fit("bins")
    parts += [heading(3, "Figure 7 analogue and the fits"),
              Figure(plotting.plot_site_fit(bins, site=name, synthetic=report.synthetic).figure,
                     f"{name}: Figure 7 analogue, bin means, fitted eq (16) and the paper's "
                     "curve at this site's speeds"),
              contents.estimates_table(section.analysis),
              contents.exact_table(section.analysis.fits)]
    for method in contents.METHODS:
        parts.append(details(f"The full report of the {method} fit ('squeal fit --method "
                             f"{method}')", section.fit(method)._repr_html_()))
    parts.append(heading(3, "Rival models ('squeal compare')"))
    if section.comparison is not None:
        parts += [HTML("<ul class=\"findings\">" + "".join(
            f"<li>{html.escape(f)}</li>" for f in section.comparison.findings()) + "</ul>"),
                  details("The comparison table", section.comparison.summary(
                      synthetic=report.synthetic)._repr_html_())]
    else:
        parts.append(paragraph(f"Not made: {section.notes['comparison']}"))
    parts.append(heading(3, "Speed threshold, pass by pass ('squeal check-speed')"))
    if section.speed is not None:
        sp = section.speed
        parts.append(paragraph(f"alpha, beta {sp.alpha_beta}; {sp.n_passes_read:,d} passes "
                               f"read, {sp.n_passes_without_weather:,d} on days without "
                               "weather (not checked)."))
        if report.synthetic:
            parts.append(paragraph("SYNTHETIC input: its squeal IS V < V* (the generator's "
                                   "rule), so the check holds by construction."))
        parts.append(sp.check)
    else:
        parts.append(paragraph(f"Not made: {section.notes['speed']}"))
    parts += calibration_parts(section, report)
    return parts


def calibration_parts(section: contents.SiteSection, report: contents.Report) -> list:
    from squeal import plotting

    name = section.name
    parts = [heading(3, "Held-out days: calibration")]
    if section.holdout is None:
        return parts + [paragraph(f"Not made: {section.notes['holdout']}")]
    first = section.holdout[contents.METHODS[0]].holdout
    default = (" (the default: the first two thirds of the days are fitted)"
               if section.notes.get("holdout_default") else "")
    parts += [paragraph(f"Each method fitted to the days before {first.holdout_from}{default} "
                        f"and scored on the {first.n_days:,d} days from it on. The intervals "
                        "of the observed rates are quasi-binomial at the fit's own dispersion "
                        "(the binomial standard error times √φ)."),
              contents.holdout_table(section.holdout)]
    for method in section.holdout.methods:
        fit = section.holdout[method]
        ax = plotting.plot_holdout_calibration(fit, synthetic=report.synthetic)
        ax.set_title(f"{name}: held-out days, fit {method}")
        parts.append(Figure(ax.figure, f"{name}: calibration of the held-out days, {method} "
                                       "fit"))
    return parts


def setup() -> None:
    """The report's figure style (the book's, :func:`squeal.plotting.use_book_style`) on a
    backend that shows nothing by itself: every figure is shown once, as a :class:`Figure`."""
    import matplotlib

    matplotlib.use("Agg")
    from squeal import plotting

    plotting.use_book_style()
