"""Figures of a gait solution in the clinical gait-report convention
(:mod:`problems.gait.results.convention`): ``kinematics.png``, ``kinetics.png`` (joint moments
and powers per kg), ``grf.png`` and ``activations.png`` (curves against the cycle, EMG on/off
bars where given). Each function returns the figure after saving it (PNG, atomically)."""
from __future__ import annotations

import math
from pathlib import Path

from collocation.files import save_figure
from problems.gait.ocp.naming import split_side
from problems.gait.results import convention
from problems.gait.results.convention import Band


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (imported on first use: it is slow)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


PAGES = {"kinematics": ("Kinematics", convention.KINEMATICS, 4),
         "kinetics": ("Kinetics: net internal joint moments and powers", convention.KINETICS, 3),
         "grf": ("Ground reaction forces", convention.GRF, 3),
         "inverse_dynamics": ("Right leg: angles, net internal joint moments and powers",
                              convention.KINEMATICS[1:] + convention.KINETICS, 3)}


def plot_page(page: str, cycles: dict, toe_off: dict, band: Band | None, path, note: str | None = None):
    """One page (`page` in :data:`PAGES`) of each side's clinical cycle (``{side: frame}`` of
    :func:`problems.gait.results.convention.clinical`) against the grey `band`."""
    title, quantities, columns = PAGES[page]
    quantities = [q for q in quantities if any(q.key in c for c in cycles.values())]
    columns = max(1, min(columns, len(quantities)))
    plt = pyplot()
    rows = max(1, math.ceil(len(quantities) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(3.6 * columns, 2.9 * rows + 1.2), squeeze=False)
    for ax, quantity in zip(axes.flat, quantities):
        convention.draw_band(ax, band, quantity.key)
        for side, cycle in sorted(cycles.items()):       # left first, right on top
            if quantity.key in cycle:
                convention.draw_side(ax, cycle, quantity.key, side, toe_off.get(side))
        convention.format_axes(ax, quantity)
    for ax in list(axes.flat)[len(quantities):]:
        ax.axis("off")
    return _finish(fig, axes.flat, title, band, note, path)


def plot_activations(cycles: dict, toe_off: dict, path, emg: dict | None = None, note: str | None = None):
    """Muscle activations of each side (``{side: frame}`` with one column per muscle, named
    ``<muscle>_<side>``) against % gait cycle, 0..max on a shared scale; `emg`:
    ``{muscle: [(on %, off %), ...]}`` drawn as bars under the curves."""
    muscles = sorted({split_side(c)[0] for cycle in cycles.values() for c in cycle.columns
                      if c != "cycle_percent"})
    top = max(float(cycle.drop(columns="cycle_percent").to_numpy().max()) for cycle in cycles.values())
    top = 1.1 * top if top > 0 else 1.0
    plt = pyplot()
    columns = 3
    rows = max(1, math.ceil(len(muscles) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(3.6 * columns, 2.3 * rows + 1.2), squeeze=False)
    for ax, muscle in zip(axes.flat, muscles):
        for side, cycle in sorted(cycles.items()):
            column = f"{muscle}_{side}"
            if column in cycle:
                ax.plot(cycle["cycle_percent"], cycle[column], color=convention.SIDE_COLOURS[side],
                        lw=convention.SIDE_WIDTHS[side], label=convention.SIDE_NAMES[side])
                if toe_off.get(side) is not None:
                    ax.axvline(toe_off[side], color=convention.SIDE_COLOURS[side], ls="--", lw=0.8,
                               label=f"{convention.SIDE_NAMES[side]} toe-off")
        for on, off in (emg or {}).get(muscle, []):
            ax.plot([on, off], [0.03 * top, 0.03 * top], color="k", lw=4, solid_capstyle="butt",
                    label="EMG on")
        ax.set_ylim(0.0, top)
        ax.set_xlim(0.0, 100.0)
        ax.set_title(muscle, fontsize=9)
        ax.set_xlabel(convention.X_LABEL)
        ax.set_ylabel("activation")
    for ax in list(axes.flat)[len(muscles):]:
        ax.axis("off")
    note = (note + "\n" if note else "") + ("EMG on/off: black bars" if emg else "no EMG in the data")
    return _finish(fig, axes.flat, "Muscle activations", None, note, path, compared=False)


def _finish(fig, axes, title, band, note, path, compared=True):
    """Title with the band's source, one page legend, layout, atomic save, close."""
    axes = list(axes)
    convention.page_title(fig, title, band, note, compared)
    convention.page_legend(fig, axes)
    try:
        height = fig.get_figheight()                 # inches: room for the title and the legend
        fig.tight_layout(rect=(0, 0.45 / height, 1, 1 - 0.7 / height))
        save_figure(fig, path)
    finally:
        pyplot().close(fig)
    return fig


def plot_solution(cycles: dict, toe_off: dict, band: Band | None, kinetics_band: Band | None,
                  directory, note: str | None = None, knee: float = 1.0) -> dict:
    """Every page of a solution's side cycles (model columns, see
    :func:`problems.gait.results.clinical.side_cycles`; `knee`: the model's
    :func:`~problems.gait.results.convention.knee_sign`) in `directory`: {file name: figure}."""
    directory = Path(directory)
    clinical = {side: convention.clinical(cycle, side, knee=knee) for side, cycle in cycles.items()}
    figures = {f"{page}.png": plot_page(page, clinical, toe_off, kinetics_band if page == "kinetics" else band,
                                        directory / f"{page}.png", note) for page in ("kinematics", "kinetics", "grf")}
    muscles = {side: cycle[["cycle_percent"] + [c for c in cycle.columns if c.startswith("act:")]]
               .rename(columns=lambda c: c[4:] if c.startswith("act:") else c)
               for side, cycle in cycles.items()}
    if any(len(m.columns) > 1 for m in muscles.values()):
        figures["activations.png"] = plot_activations(
            {side: m[["cycle_percent"] + [c for c in m.columns if c.endswith(f"_{side}")]]
             for side, m in muscles.items()}, toe_off, directory / "activations.png")
    return figures
