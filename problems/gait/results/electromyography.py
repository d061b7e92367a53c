"""Muscle activations against EMG envelopes: correlation and on/off timing.

An EMG channel names a muscle ("gluteus_medius"); the model may split it into several lines of
action (``glmed1_r`` … ``glmed3_r``): the channel is compared with their mean activation.
``electromyography.sto`` of OpenSim's Rajagopal et al. 2016 walk holds envelopes of the right
leg normalized to their maximum (its README.txt); :data:`RAJAGOPAL_CHANNELS` maps its channels to
the muscles of the Rajagopal-derived models.

On/off: a signal is "on" where it exceeds ``ON_THRESHOLD`` of its range over the compared window
(min + threshold · (max - min)), applied to EMG and activation alike; the agreement is the
fraction of the window where both are on or both are off.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from collocation.files import save_figure
from problems.errors import DataError

ON_THRESHOLD = 0.25     # fraction of a signal's range: on/off detection (a choice, not a literature value)

#: EMG channel -> model muscles (right leg) of the Rajagopal et al. 2016 model family.
RAJAGOPAL_CHANNELS = {
    "soleus": ("soleus_r",), "gastrocnemius": ("gasmed_r", "gaslat_r"),
    "tibialis_anterior": ("tibant_r",), "medial_hamstrings": ("semimem_r", "semiten_r"),
    "biceps_femoris": ("bflh_r",), "vastus_lateralis": ("vaslat_r",), "vastus_medius": ("vasmed_r",),
    "rectus_femoris": ("recfem_r",), "gluteus_maximus": ("glmax1_r", "glmax2_r", "glmax3_r"),
    "gluteus_medius": ("glmed1_r", "glmed2_r", "glmed3_r")}


def channel_activations(activations: pd.DataFrame, channels: dict = RAJAGOPAL_CHANNELS) -> pd.DataFrame:
    """Mean activation of each channel's muscles (columns: channels), indexed as `activations`."""
    missing = {ch: [m for m in muscles if m not in activations] for ch, muscles in channels.items()}
    missing = {ch: m for ch, m in missing.items() if m}
    if missing:
        raise DataError(f"activations: no column for the muscles of EMG channel(s) {missing}")
    return pd.DataFrame({ch: activations[list(muscles)].mean(axis=1) for ch, muscles in channels.items()},
                        index=activations.index)


def on_off(signal: np.ndarray, threshold: float = ON_THRESHOLD) -> np.ndarray:
    """Boolean 'on' of a signal (module docstring)."""
    low, high = float(np.min(signal)), float(np.max(signal))
    return signal > low + threshold * (high - low)


def compare(activations: pd.DataFrame, emg: pd.DataFrame, source: str = "EMG",
            channels: dict = RAJAGOPAL_CHANNELS, threshold: float = ON_THRESHOLD) -> dict:
    """{channel: {"muscles", "correlation", "on_off_agreement"}} over the activations' time span.

    activations: time-indexed, one column per muscle; emg: a ``time`` column (or index) and one
    column per channel (channels the file lacks are skipped)."""
    emg = emg.set_index("time") if "time" in emg.columns else emg
    times = activations.index.to_numpy(float)
    if times[0] < emg.index[0] or times[-1] > emg.index[-1]:
        raise DataError(f"{source}: covers {emg.index[0]:g}-{emg.index[-1]:g} s, the activations "
                        f"{times[0]:g}-{times[-1]:g} s")
    present = {ch: muscles for ch, muscles in channels.items() if ch in emg.columns}
    if not present:
        raise DataError(f"{source}: none of the EMG channels {sorted(channels)}; columns are "
                        f"{list(emg.columns)}")
    model = channel_activations(activations, present)
    result = {}
    for channel, muscles in present.items():
        measured = np.interp(times, emg.index.to_numpy(float), emg[channel].to_numpy(float))
        simulated = model[channel].to_numpy(float)
        flat = np.ptp(simulated) == 0 or np.ptp(measured) == 0
        result[channel] = {"muscles": list(muscles),
                           "correlation": None if flat else float(np.corrcoef(measured, simulated)[0, 1]),
                           "on_off_agreement": float(np.mean(on_off(measured, threshold)
                                                             == on_off(simulated, threshold)))}
    return result


def plot(activations: pd.DataFrame, emg: pd.DataFrame, comparison: dict, path) -> None:
    """One panel per compared channel: the mean activation of its muscles and the EMG envelope
    scaled to the activation's peak, on/off bars of both below, in % of the window."""
    from problems.gait.results.plots import pyplot
    plt = pyplot()
    emg = emg.set_index("time") if "time" in emg.columns else emg
    times = activations.index.to_numpy(float)
    percent = 100 * (times - times[0]) / (times[-1] - times[0])
    model = channel_activations(activations, {ch: c["muscles"] for ch, c in comparison.items()})
    columns = 2
    rows = -(-len(comparison) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(10, 2.2 * rows), sharex=True, squeeze=False)
    for ax, (channel, result) in zip(axes.ravel(), comparison.items()):
        simulated = model[channel].to_numpy(float)
        measured = np.interp(times, emg.index.to_numpy(float), emg[channel].to_numpy(float))
        peak = max(float(simulated.max()), 1e-6)
        ax.plot(percent, simulated, color="C0", label="activation")
        ax.plot(percent, measured / max(measured.max(), 1e-12) * peak, color="0.4", ls="--",
                label="EMG (scaled to the activation's peak)")
        for level, signal, colour in ((-0.06, simulated, "C0"), (-0.12, measured, "0.4")):
            on = on_off(signal)
            ax.fill_between(percent, level * peak, (level + 0.04) * peak, where=on, color=colour,
                            step="mid", linewidth=0)
        ax.set_title(f"{channel} ({', '.join(result['muscles'])}): r = {result['correlation'] or 0:.2f}, "
                     f"on/off {100 * result['on_off_agreement']:.0f} %", fontsize=8)
        ax.set_ylabel("activation")
    for ax in axes.ravel()[len(comparison):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("% of the tracked window")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
