"""Comparison bands for the figures: a normative-data file (``data/normative/*.csv``) read as a
:class:`~problems.gait.results.convention.Band`, and the embedded trial's file built from its
raw data.

File format: ``# key: value`` header lines (``source`` is required and named on every figure;
``toe_off_percent`` optional), then CSV columns ``cycle_percent`` and ``<key>`` / ``<key>_sd`` in
the clinical keys and signs of :mod:`problems.gait.results.convention`.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import pandas as pd

from collocation.files import write_atomic
from problems.errors import DataError
from problems.gait.results import convention
from problems.gait.results.convention import Band

DATA = Path(__file__).resolve().parents[3] / "data" / "normative"
EMBEDDED_TRIAL = DATA / "embedded_trial.csv"


def read_normative(path=EMBEDDED_TRIAL) -> Band:
    """The band of a normative-data file (DataError naming the file and what is missing)."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as err:
        raise DataError(f"{path}: cannot read the normative-data file ({err.strerror})") from None
    header = dict(line[1:].split(":", 1) for line in lines if line.startswith("#") and ":" in line)
    header = {k.strip(): v.strip() for k, v in header.items()}
    if "source" not in header:
        raise DataError(f"{path}: the header needs a '# source: ...' line naming where the data come from")
    frame = pd.read_csv(path, comment="#")
    if "cycle_percent" not in frame or not set(frame.columns) & set(convention.QUANTITIES):
        raise DataError(f"{path}: expected a 'cycle_percent' column and some of "
                        f"{sorted(convention.QUANTITIES)}, got {list(frame.columns)}")
    toe_off = float(header["toe_off_percent"]) if "toe_off_percent" in header else None
    return Band(frame, header["source"], tracked=False, toe_off=toe_off)


def embedded_trial_table() -> tuple[pd.DataFrame, dict]:
    """(band columns, header) of the embedded trial: kinematics and GRF of its gait-cycle table,
    link-segment joint moments and powers of its raw data (mean ± SD over its cycles)."""
    from problems.gait.analysis import trial
    from problems.gait.data import dataset
    from problems.gait.data.raw_trial import read_raw_trial
    from problems.gait.data.validation import GapWarning
    from problems.gait.ocp.prediction import embedded_reference
    from problems.gait.results.clinical import reference_band

    reference = embedded_reference()
    kinematics = reference_band(reference, tracked=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GapWarning)
        reduced = trial.reduce_trial(read_raw_trial(dataset.default_raw_trial_path(), dataset.BODY_MASS_KG))
    mean, sd = trial.average_inverse_dynamics(reduced)
    kinetics = clinical_inverse_dynamics(mean, sd)
    header = {"source": f"embedded trial (GaitAnalysisToolKit rawdata.txt, {reduced.events.heel_strikes.size - 1} "
                        f"cycles, treadmill at {reference.speed:.2f} m/s)",
              "toe_off_percent": f"{kinematics.toe_off:.2f}",
              "kinematics_grf": "data/gait_trial/gait_cycle.csv (right side, mean and SD over its cycles)",
              "kinetics": "link-segment inverse dynamics of data/gait_trial/rawdata.txt (Winter 2009), "
                          "problems.gait.analysis.trial.average_inverse_dynamics",
              "signs": "clinical (problems/gait/results/convention.py)"}
    return kinematics.frame.assign(**kinetics.drop(columns="cycle_percent")), header


def clinical_inverse_dynamics(mean: pd.DataFrame, sd: pd.DataFrame) -> pd.DataFrame:
    """Link-segment results (:func:`problems.gait.analysis.trial.average_inverse_dynamics`: right
    hip, knee, ankle moments flexor / dorsiflexor positive, powers) as clinical moments and powers
    with ``<key>_sd`` columns."""
    out = {}
    for frame, suffix in ((mean, ""), (sd, "_sd")):
        model = pd.DataFrame({"cycle_percent": frame["cycle_percent"]})
        for joint, coordinate, sign in (("hip", "hip_flexion_r", 1), ("knee", "knee_angle_r", -1),
                                        ("ankle", "ankle_angle_r", 1)):    # the model's knee: extension +
            model[f"{coordinate}_moment_per_kg"] = sign * frame[f"{joint}_moment_r"]
            model[f"{coordinate}_power_per_kg"] = frame[f"{joint}_power_r"]
        table = convention.clinical(model, "r", convention.KINETICS)
        out.update({f"{k}{suffix}": table[k].abs() if suffix else table[k]
                    for k in table.columns.drop("cycle_percent")})
    return pd.DataFrame({"cycle_percent": mean["cycle_percent"], **out})


def write_embedded_trial(path=EMBEDDED_TRIAL) -> Path:
    """Rebuild the embedded trial's normative-data file (atomically)."""
    table, header = embedded_trial_table()
    text = "".join(f"# {k}: {v}\n" for k, v in header.items())
    return write_atomic(path, text + table.to_csv(index=False, float_format="%.6g"))
