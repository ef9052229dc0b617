"""Figures of the mechanics chapter (squeal.physics.contact, squeal.physics.dynamics): the paper's
Figures 1-3
(traction law, curving schematic, velocity triangle, creep/force law), the stability maps of
eq (5), time histories and peak envelopes of nonlinear runs, and the finite-kick damping."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from squeal.plotting.style import book_axes


def plot_traction_creepage(creep, ratio, saturation_creep, ax=None, **line_kwargs):
    """Draw the traction ratio Q_y/(mu N) against lateral creepage, regions a, b, c marked
    (the paper's Figure 1).

    Parameters
    ----------
    creep : array_like
        Lateral creepage xi [-], >= 0; drawn in mrad.
    ratio : array_like
        Traction ratio f(xi) = Q_y / (mu N) [-].
    saturation_creep : float
        Creepage at which full sliding begins (point b) [-].
    """
    ax = book_axes(ax)
    xi_mrad = 1e3 * np.asarray(creep)
    ratio = np.asarray(ratio)
    sat_mrad = 1e3 * saturation_creep
    ax.plot(xi_mrad, ratio, color="black", **line_kwargs)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    ax.axvspan(0.0, sat_mrad, color=colors[0], alpha=0.12)
    ax.axvspan(sat_mrad, xi_mrad.max(), color=colors[1], alpha=0.12)
    f_sat = float(np.interp(sat_mrad, xi_mrad, ratio))
    ax.plot([sat_mrad], [f_sat], "o", color=colors[1])
    ax.annotate("region a, adhesion + slip:\nforce rises with creepage", (0.6 * sat_mrad, 0.1),
                ha="center", fontsize=9)
    ax.annotate("region b, full sliding begins", (sat_mrad, f_sat), xytext=(sat_mrad, f_sat + 0.12),
                ha="center", fontsize=9, arrowprops={"arrowstyle": "->"})
    ax.annotate("region c, full sliding:\nnegative slope", (0.5 * (sat_mrad + xi_mrad.max()), 0.55),
                ha="center", fontsize=9)
    ax.set_xlabel("Lateral creepage ξ [mrad]")
    ax.set_ylabel("Traction ratio $Q_y/(\\mu N)$ [-]")
    ax.set_xlim(0, xi_mrad.max())
    ax.set_ylim(0, 1.15)
    return ax


def plot_curving_schematic(ax=None, curve_radius_drawn: float = 8.0,
                           wheelbase_drawn: float = 2.4, gauge_drawn: float = 1.5):
    """Plan view of a rigid bogie in a left-hand curve (the paper's Figure 2 a).

    The trailing axle runs radially; the leading axle, parallel to it, is then yawed against
    its own radial line by the angle of attack psi ~ wheelbase / R, so its wheels roll along
    a heading that crosses the rails and slide sideways. The curve is drawn far tighter than
    a real one (``curve_radius_drawn`` in units of the drawing), which exaggerates psi.
    """
    ax = book_axes(ax)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    radius, gauge = curve_radius_drawn, gauge_drawn
    centre_of_curve = np.array([-radius, 0.0])

    def radial(theta):
        return np.array([np.cos(theta), np.sin(theta)])

    theta = np.linspace(-0.45, 0.55, 200)
    for r in (radius - gauge / 2, radius + gauge / 2):
        ax.plot(centre_of_curve[0] + r * np.cos(theta), r * np.sin(theta), color="0.35",
                linewidth=2.5)
    half = np.arcsin(wheelbase_drawn / (2 * radius))
    trailing = centre_of_curve + radius * radial(-half)
    leading = trailing + wheelbase_drawn * np.array([-np.sin(-half), np.cos(-half)])
    axle_dir = radial(-half)  # both axles of the rigid bogie lie along this line
    heading = np.array([-axle_dir[1], axle_dir[0]])
    # side frames and axles with their wheels
    for side in (-1, 1):
        a, b = trailing + side * 0.5 * gauge * axle_dir, leading + side * 0.5 * gauge * axle_dir
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.55", linewidth=1.2)
    for centre, name in ((trailing, "trailing axle\n(radial)"), (leading, "leading axle")):
        ends = centre[:, None] + np.outer(axle_dir, [-0.62 * gauge, 0.62 * gauge])
        ax.plot(ends[0], ends[1], color=colors[0], linewidth=2)
        for side in (-1, 1):
            wheel = centre + side * 0.5 * gauge * axle_dir
            seg = wheel[:, None] + np.outer(heading, [-0.3, 0.3])
            ax.plot(seg[0], seg[1], color=colors[0], linewidth=6, solid_capstyle="butt")
        ax.annotate(name, centre - 0.62 * gauge * axle_dir, xytext=(-9, 0),
                    textcoords="offset points", ha="right", va="center", fontsize=9)
    # the leading axle's own radial line, and the angle of attack between it and the axle
    theta_lead = np.arctan2(leading[1] - centre_of_curve[1], leading[0] - centre_of_curve[0])
    rad_lead = radial(theta_lead)
    line = leading[:, None] + np.outer(rad_lead, [-0.2, 1.35 * gauge])
    ax.plot(line[0], line[1], "--", color="0.3", linewidth=1)
    psi = np.arctan2(rad_lead[1], rad_lead[0]) - np.arctan2(axle_dir[1], axle_dir[0])
    arc = np.linspace(0, psi, 20) + np.arctan2(axle_dir[1], axle_dir[0])
    ax.plot(leading[0] + 1.1 * gauge * np.cos(arc), leading[1] + 1.1 * gauge * np.sin(arc),
            color="black", linewidth=0.8)
    ax.annotate("ψ", leading + 1.2 * gauge * radial(arc[10]), fontsize=10, va="center")
    # velocities at the leading outer wheel: heading V versus the rail direction
    outer = leading + 0.5 * gauge * axle_dir
    rail_dir = np.array([-rad_lead[1], rad_lead[0]])
    ax.annotate("", outer + 1.8 * heading, outer,
                arrowprops={"arrowstyle": "-|>", "color": colors[1], "linewidth": 1.5})
    ax.annotate("wheel heading V", outer + 1.8 * heading, xytext=(4, 2),
                textcoords="offset points", fontsize=9, color=colors[1])
    ax.annotate("", outer + 1.8 * rail_dir, outer,
                arrowprops={"arrowstyle": "-|>", "color": "0.4", "linewidth": 1.5})
    # The label sits left of both rails, tied to the arrow's tip by a thin leader line.
    ax.annotate("rail direction", outer + 1.8 * rail_dir, xytext=(-78, 26),
                textcoords="offset points", ha="right", va="center", fontsize=9, color="0.4",
                arrowprops={"arrowstyle": "-", "color": "0.6", "linewidth": 0.6,
                            "shrinkA": 2, "shrinkB": 2})
    ax.annotate("outer rail", centre_of_curve + (radius + gauge / 2) * radial(-0.4),
                xytext=(6, 0), textcoords="offset points", fontsize=9, color="0.35")
    ax.annotate("inner rail", centre_of_curve + (radius - gauge / 2) * radial(-0.4),
                xytext=(-6, 0), textcoords="offset points", ha="right", fontsize=9,
                color="0.35")
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("rigid bogie in a left-hand curve, plan view (not to scale)", fontsize=9)
    return ax


def plot_slip_velocity_triangle(ax=None, angle_of_attack_deg_drawn: float = 15.0):
    """The velocity triangle of a wheel yawed by the angle of attack psi (Figure 2 b).

    The wheel rolls at V along its own heading; the rail runs at psi to it, so the contact
    slides sideways at V sin psi ~ V xi_0. The wheel's axial vibration adds p u' to that
    sliding velocity. Angle exaggerated for legibility.
    """
    ax = book_axes(ax)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    psi = np.deg2rad(angle_of_attack_deg_drawn)
    v = np.array([np.cos(psi), np.sin(psi)])  # rolling velocity V along the wheel heading
    along = np.array([np.cos(psi), 0.0])  # its component along the rail, V cos psi
    arrow = {"arrowstyle": "-|>", "linewidth": 1.6}
    ax.annotate("", v, (0, 0), arrowprops={**arrow, "color": colors[1]})
    ax.annotate("", along, (0, 0), arrowprops={**arrow, "color": "0.4"})
    ax.annotate("", v, along, arrowprops={**arrow, "color": colors[0]})
    ax.annotate("V (rolling, along wheel heading)", 0.5 * v + np.array([-0.05, 0.07]),
                fontsize=9, rotation=np.rad2deg(psi), ha="center", color=colors[1])
    ax.annotate("V cos ψ (along the rail)", 0.5 * along + np.array([0, -0.06]), fontsize=9,
                ha="center", color="0.4")
    ax.annotate("lateral slip\nV sin ψ ≈ V ξ₀", along + np.array([0.04, 0.05]), fontsize=9,
                color=colors[0])
    kick = v + np.array([0.09, 0.0])
    ax.annotate("", kick + np.array([0, 0.1]), kick - np.array([0, 0.1]),
                arrowprops={"arrowstyle": "<->", "color": colors[2]})
    ax.annotate("± p u̇ (wheel vibration)", kick + np.array([0.03, 0.08]), fontsize=9,
                color=colors[2])
    arc = np.linspace(0, psi, 30)
    ax.plot(0.35 * np.cos(arc), 0.35 * np.sin(arc), color="black", linewidth=0.8)
    ax.annotate("ψ", (0.38 * np.cos(psi / 2), 0.38 * np.sin(psi / 2)), fontsize=9,
                va="center")
    ax.set_xlim(-0.05, 1.45)
    ax.set_ylim(-0.15, 0.52)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title("yaw angle and lateral slip velocity (angle exaggerated)", fontsize=9)
    return ax


def plot_creep_force_law(creep, force_n, saturation_creep, creep0, slope_n, ax=None,
                         trajectory=None):
    """The creep/force law Q_y(xi) with its saturated regime and its slope at xi_0
    (the paper's Figure 3).

    Parameters
    ----------
    creep, force_n : array_like
        Lateral creepage xi [-] (drawn in mrad) and creep force Q_y [N] (drawn in kN).
    saturation_creep : float
        Creepage beyond which the whole contact slides [-].
    creep0 : float
        Nominal creepage xi_0 [-].
    slope_n : float
        dQ_y/dxi at xi_0 = mu N f'(xi_0) [N] (eq 4).
    trajectory : tuple of array_like, optional
        (creep, force_n) visited during a run, drawn over the law (e.g. a limit cycle).
    """
    ax = book_axes(ax)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    xi_mrad = 1e3 * np.asarray(creep)
    q_kn = 1e-3 * np.asarray(force_n)
    ax.plot(xi_mrad, q_kn, color="black", label="creep law $Q_y(\\xi)$")
    ax.axvspan(1e3 * saturation_creep, xi_mrad.max(), color=colors[1], alpha=0.12,
               label="saturated (full sliding)")
    if trajectory is not None:
        ax.plot(1e3 * np.asarray(trajectory[0]), 1e-3 * np.asarray(trajectory[1]),
                color=colors[2], linewidth=6, alpha=0.45, solid_capstyle="round",
                label="range swept by the limit cycle")
    q0 = float(np.interp(1e3 * creep0, xi_mrad, q_kn))
    half = 0.15 * (xi_mrad.max() - xi_mrad.min())
    xs = np.array([1e3 * creep0 - half, 1e3 * creep0 + half])
    ax.plot(xs, q0 + 1e-3 * slope_n * (xs - 1e3 * creep0) / 1e3, "--", color=colors[0],
            label="slope $\\mu N f'(\\xi_0)$")
    ax.plot([1e3 * creep0], [q0], "o", color=colors[0])
    ax.annotate("$\\xi_0$", (1e3 * creep0, q0), xytext=(0, -16), textcoords="offset points",
                ha="center")
    ax.set_xlabel("Lateral creepage ξ [mrad]")
    ax.set_ylabel("Lateral creep force $Q_y$ [kN]")
    ax.set_xlim(0, xi_mrad.max())
    ax.set_ylim(bottom=0)
    ax.legend(loc="lower right")
    return ax


def plot_stability_map(x, y, growth_rate_per_s, ax=None, xlabel="", ylabel="",
                       x_scale: float = 1.0, colorbar: bool = True, y_band=None,
                       y_band_label=None, points=()):
    """A stability map: the linear growth rate max Re(s) of eq (5) over two parameters, with
    the boundary S = 0 (growth rate 0) drawn in black. Positive (red) = squeal.

    Parameters
    ----------
    x, y : array_like
        Grid axes (1-D), lengths nx and ny.
    growth_rate_per_s : array_like
        Growth rate [1/s], shape (ny, nx).
    x_scale : float
        Factor applied to x for drawing (e.g. 1e3 to draw creepage in mrad).
    y_band : tuple of float, optional
        (low, high) of y to outline with dotted lines, e.g. the paper's friction range.
    points : sequence of (x, y, label)
        Operating points to mark (x in the units of ``x``, before scaling).
    """
    from matplotlib.colors import TwoSlopeNorm

    ax = book_axes(ax)
    x = x_scale * np.asarray(x)
    rate = np.asarray(growth_rate_per_s)
    top = max(float(rate.max()), 1e-9)
    norm = TwoSlopeNorm(vmin=-4 * top, vcenter=0.0, vmax=top)
    mesh = ax.pcolormesh(x, y, np.clip(rate, -4 * top, top), cmap="RdBu_r", norm=norm,
                         shading="auto")
    ax.contour(x, y, rate, levels=[0.0], colors="black", linewidths=1.5)
    if y_band is not None:
        for level in y_band:
            ax.axhline(level, color="0.2", linestyle=":", linewidth=1.2)
        if y_band_label:
            ax.annotate(y_band_label, (x.max(), y_band[1]), xytext=(-4, 3),
                        textcoords="offset points", fontsize=9, color="0.1", ha="right",
                        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "alpha": 0.8,
                              "lw": 0})
    for px, py, plabel in points:
        ax.plot([x_scale * px], [py], "k*", markersize=9)
        ax.annotate(plabel, (x_scale * px, py), xytext=(0, -14), textcoords="offset points",
                    fontsize=9, ha="center",
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.8, "lw": 0})
    if colorbar:
        bar = ax.figure.colorbar(mesh, ax=ax)
        bar.set_label("growth rate max Re(s) [1/s]")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return ax


def plot_time_history(response, ax=None, growth_rate_per_s=None, label=None, color=None,
                      zoom_periods: int = 0):
    """Slip-velocity time history p u'(t) of a nonlinear modal run, optionally with the
    linear envelope exp(sigma t) of eq (5) started from the first peak.

    Parameters
    ----------
    response : squeal.physics.nonlinear.ModalResponse
        The run.
    growth_rate_per_s : float, optional
        Linear prediction sigma = -S/(2m) [1/s] for the envelope.
    zoom_periods : int
        If > 0, an inset shows the last ``zoom_periods`` periods of the run (the period is the
        median spacing of its displacement peaks), so the waveform of a run of thousands of
        cycles stays visible; the main line is drawn lighter, as the envelope it looks like.
    """
    ax = book_axes(ax)
    t_ms = 1e3 * response.time_s
    ax.plot(t_ms, response.slip_velocity_m_s, linewidth=0.6, label=label, color=color,
            alpha=0.45 if zoom_periods else 1.0)
    if zoom_periods:
        period_ms = 1e3 * float(np.median(np.diff(response.peak_time_s)))
        t1 = float(t_ms[-1])
        t0 = t1 - zoom_periods * period_ms
        keep = t_ms >= t0
        inset = ax.inset_axes([0.07, 0.54, 0.24, 0.25])
        inset.plot(t_ms[keep], response.slip_velocity_m_s[keep], linewidth=1.0, color=color)
        inset.set_xlim(t0, t1)
        inset.set_xticks([])
        inset.set_yticks([])
        inset.grid(False)
        for side in ("top", "right"):
            inset.spines[side].set_visible(True)
        inset.set_title(f"last {zoom_periods} periods\n({t1 - t0:.1f} ms, shaded)", fontsize=9,
                        pad=2)
        ax.axvspan(t0, t1, color="0.3", alpha=0.35, linewidth=0)
    if growth_rate_per_s is not None:
        w = np.abs(response.slip_velocity_m_s)
        amplitude0 = float(w[: max(len(w) // 50, 10)].max())
        envelope = amplitude0 * np.exp(growth_rate_per_s * response.time_s)
        cap = 1.3 * w.max()
        keep = envelope <= cap
        ax.plot(t_ms[keep], envelope[keep], "--", color="black", linewidth=1.0,
                label="linear envelope, exp(−S t / 2m)")
        ax.plot(t_ms[keep], -envelope[keep], "--", color="black", linewidth=1.0)
    ax.set_xlabel("Time t [ms]")
    ax.set_ylabel("Slip velocity $p\\dot u$ [m/s]")
    return ax


def plot_growth_rate_check(creep, linear_per_s, simulated_creep, simulated_per_s, ax=None):
    """Growth rate of the mode against nominal creepage: eq (5) as a line over ``creep``,
    the simulation as markers at ``simulated_creep`` (creepages [-], drawn in mrad)."""
    ax = book_axes(ax)
    ax.plot(1e3 * np.asarray(creep), linear_per_s, label="linear theory, −S/(2m) (eq 5)")
    ax.plot(1e3 * np.asarray(simulated_creep), simulated_per_s, "o", mfc="none",
            label="nonlinear simulation")
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_xlabel("Nominal creepage $\\xi_0$ [mrad]")
    ax.set_ylabel("Small-amplitude growth rate [1/s]")
    ax.legend()
    return ax


def plot_peak_envelope(response, ax=None, growth_rate_per_s=None, label=None, color=None):
    """Displacement peaks of a run on a log scale: exponential growth or decay is a straight
    line, the limit cycle a plateau. ``growth_rate_per_s`` adds the linear prediction
    exp(sigma t) of eq (5) through the first peak."""
    ax = book_axes(ax)
    t_ms = 1e3 * response.peak_time_s
    peaks = 1e6 * response.peak_displacement_m
    line = ax.semilogy(t_ms, peaks, ".", markersize=3, label=label, color=color)[0]
    if growth_rate_per_s is not None:
        prediction = peaks[0] * np.exp(growth_rate_per_s * (response.peak_time_s
                                                            - response.peak_time_s[0]))
        keep = prediction <= 3 * peaks.max()
        ax.semilogy(t_ms[keep], prediction[keep], "-", color=line.get_color(), linewidth=0.8,
                    alpha=0.7)
    ax.set_xlabel("Time t [ms]")
    ax.set_ylabel("Displacement peaks $u$ [µm]")
    return ax


def plot_effective_damping(curves, ax=None, linthresh=None):
    """Damping seen by a vibration against its amplitude: lines from harmonic balance, markers
    from nonlinear runs (the finite-kick check of the mechanics chapter).

    Parameters
    ----------
    curves : list of dict
        Each with ``amplitude`` (slip-velocity amplitude over the sliding velocity V xi_0 [-])
        and ``damping`` (S_eff [N s/m]) for the line, ``label``, and optionally ``simulated``:
        a pair (relative amplitudes, damping) drawn as markers in the line's colour.
    ax : matplotlib Axes, optional
    linthresh : float, optional
        If given, a symmetric-log damping axis, linear within +-``linthresh`` [N s/m].
    """
    ax = book_axes(ax)
    for curve in curves:
        line = ax.plot(curve["amplitude"], curve["damping"], label=curve.get("label"))[0]
        if curve.get("simulated") is not None:
            amplitude, damping = curve["simulated"]
            ax.plot(amplitude, damping, "o", mfc="none", markersize=4, color=line.get_color())
    ax.axhline(0.0, color="black", linewidth=0.8)
    if linthresh is not None:
        ax.set_yscale("symlog", linthresh=linthresh)
    ax.set_xlabel("Slip-velocity amplitude $a/(V\\xi_0)$ [-]")
    ax.set_ylabel("Damping seen at that amplitude $S_{eff}$ [N s/m]")
    return ax
