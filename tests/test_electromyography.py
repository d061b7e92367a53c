"""Activations against EMG envelopes: correlation, on/off agreement, channel means, bad input."""
import numpy as np
import pandas as pd
import pytest

from problems.errors import DataError
from problems.gait.results import electromyography as emg_module

CHANNELS = {"soleus": ("soleus_r",), "gluteus_medius": ("glmed1_r", "glmed2_r")}


def _signals(shift=0.0):
    time = np.linspace(0.0, 2.0, 2001)
    burst = lambda t: np.clip(np.sin(2 * np.pi * t), 0, None)          # noqa: E731 on half the cycle
    emg = pd.DataFrame({"time": time, "soleus": burst(time), "gluteus_medius": burst(time + 0.25)})
    window = np.linspace(0.5, 1.5, 401)
    activations = pd.DataFrame({"soleus_r": 0.3 * burst(window - shift),
                                "glmed1_r": 0.2 * burst(window + 0.25), "glmed2_r": 0.4 * burst(window + 0.25)},
                               index=pd.Index(window, name="time"))
    return activations, emg


def test_identical_timing_correlates_fully_and_agrees_on_and_off():
    activations, emg = _signals()
    result = emg_module.compare(activations, emg, channels=CHANNELS)
    for channel in CHANNELS:
        assert result[channel]["correlation"] == pytest.approx(1.0, abs=1e-9)
        assert result[channel]["on_off_agreement"] == pytest.approx(1.0, abs=0.01)
    assert result["gluteus_medius"]["muscles"] == ["glmed1_r", "glmed2_r"]


def test_a_delayed_activation_loses_agreement_in_proportion_to_the_delay():
    """A burst of period 1 s delayed by 0.1 s: on/off disagree twice per cycle for 0.1 s each."""
    activations, emg = _signals(shift=0.1)
    result = emg_module.compare(activations, emg, channels=CHANNELS)["soleus"]
    assert result["on_off_agreement"] == pytest.approx(0.8, abs=0.02)
    assert result["correlation"] < 0.95


def test_channel_activation_is_the_mean_of_its_muscles():
    activations, _ = _signals()
    mean = emg_module.channel_activations(activations, CHANNELS)["gluteus_medius"]
    assert np.allclose(mean, 0.5 * (activations["glmed1_r"] + activations["glmed2_r"]))


def test_bad_input_names_what_is_missing():
    activations, emg = _signals()
    with pytest.raises(DataError, match="glmed2_r"):
        emg_module.compare(activations.drop(columns="glmed2_r"), emg, channels=CHANNELS)
    with pytest.raises(DataError, match="emg.sto: covers"):
        emg_module.compare(activations, emg[emg["time"] < 1.0], source="emg.sto", channels=CHANNELS)
    with pytest.raises(DataError, match="none of the EMG channels"):
        emg_module.compare(activations, emg.rename(columns={"soleus": "a", "gluteus_medius": "b"}),
                           channels=CHANNELS)


def test_the_figure_has_a_panel_per_channel(tmp_path):
    activations, emg = _signals()
    result = emg_module.compare(activations, emg, channels=CHANNELS)
    emg_module.plot(activations, emg, result, tmp_path / "emg.png")
    assert (tmp_path / "emg.png").stat().st_size > 10_000
