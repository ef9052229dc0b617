"""Figures and tables of the book. One style (``book.mplstyle``) serves every figure;
:func:`book_table` shows every table the same narrow way.

Functions draw onto a matplotlib ``Axes`` they are given (or a new one) and return it, so a
chapter composes figures and the CLI can save the same drawing to a file. One submodule per
family of figures; every public name is importable from here (``squeal.plotting.<name>``):

- :mod:`squeal.plotting.style` -- the book style, the text record of every figure's PNG, the
  figure rules (legible text, one panel-letter style, no axis offsets), panel letters, the
  SYNTHETIC mark;
- :mod:`squeal.plotting.tables` -- :func:`book_table`, :func:`table_number`;
- :mod:`squeal.plotting.mechanics` -- the mechanics chapter (Figures 1-3, stability maps,
  nonlinear runs);
- :mod:`squeal.plotting.criterion` -- the probabilistic criterion (Figure 4, Monte Carlo, the
  shape of X, the P(H) line);
- :mod:`squeal.plotting.field_fit` -- the field fit (Figures 5-7, R^2 of campaigns);
- :mod:`squeal.plotting.trains` -- the R^2 of campaigns that run trains;
- :mod:`squeal.plotting.network` -- a network fit (a panel per site, the pooled beta);
- :mod:`squeal.plotting.beyond` -- beyond the paper (calibration, RH at the rail).
"""

from squeal.plotting.beyond import plot_calibration, plot_rail_humidity
from squeal.plotting.criterion import (
    plot_damping_distributions,
    plot_histogram_with_normal,
    plot_monte_carlo_check,
    plot_normal_qq,
    plot_probability_vs_humidity,
)
from squeal.plotting.field_fit import (
    plot_binned_squeal_probability,
    plot_field_fit,
    plot_friction_vs_humidity,
    plot_holdout_calibration,
    plot_humidity_and_squeal_over_time,
    plot_r2_distribution,
    plot_site_fit,
    plot_squeal_events_vs_humidity,
)
from squeal.plotting.mechanics import (
    plot_creep_force_law,
    plot_curving_schematic,
    plot_effective_damping,
    plot_growth_rate_check,
    plot_peak_envelope,
    plot_slip_velocity_triangle,
    plot_stability_map,
    plot_time_history,
    plot_traction_creepage,
)
from squeal.plotting.network import MAX_PLOT_SITES, plot_network_fit, plot_pooled_beta
from squeal.plotting.style import (
    BOOK_COLUMN_PX,
    MIN_TEXT_PX,
    PANEL_LETTER_GID,
    PNG_TEXT_KEY,
    STYLE,
    SYNTHETIC_MARK,
    figure_png,
    figure_problems,
    figure_rule_problems,
    is_marked_synthetic,
    label_panels,
    legibility_problems,
    mark_synthetic,
    marked_panels,
    panel_label,
    panels,
    png_text_record,
    render_dpi,
    rendered_text_px,
    shown_width_px,
    use_book_style,
)
from squeal.plotting.tables import book_table, table_number
from squeal.plotting.trains import plot_r2_trains

__all__ = [
    "BOOK_COLUMN_PX",
    "MAX_PLOT_SITES",
    "MIN_TEXT_PX",
    "PANEL_LETTER_GID",
    "PNG_TEXT_KEY",
    "STYLE",
    "SYNTHETIC_MARK",
    "book_table",
    "figure_png",
    "figure_problems",
    "figure_rule_problems",
    "is_marked_synthetic",
    "label_panels",
    "legibility_problems",
    "mark_synthetic",
    "marked_panels",
    "panel_label",
    "panels",
    "plot_binned_squeal_probability",
    "plot_calibration",
    "plot_rail_humidity",
    "plot_creep_force_law",
    "plot_curving_schematic",
    "plot_damping_distributions",
    "plot_effective_damping",
    "plot_field_fit",
    "plot_friction_vs_humidity",
    "plot_growth_rate_check",
    "plot_holdout_calibration",
    "plot_histogram_with_normal",
    "plot_humidity_and_squeal_over_time",
    "plot_monte_carlo_check",
    "plot_network_fit",
    "plot_normal_qq",
    "plot_peak_envelope",
    "plot_pooled_beta",
    "plot_probability_vs_humidity",
    "plot_r2_distribution",
    "plot_r2_trains",
    "plot_site_fit",
    "plot_slip_velocity_triangle",
    "plot_squeal_events_vs_humidity",
    "plot_stability_map",
    "plot_time_history",
    "plot_traction_creepage",
    "png_text_record",
    "render_dpi",
    "rendered_text_px",
    "shown_width_px",
    "table_number",
    "use_book_style",
]
