"""Parameter studies: many predictive solves of altered models, with continuation and checkpoints.

A :class:`Study` is a baseline case plus altered cases. Each case names the neighbour whose
solution warm-starts it (``after``; the baseline when None), so a sweep such as plantarflexor
strength 100 % -> 20 % is a chain of small steps, and independent chains run in parallel —
in local processes or on a Dask cluster (``dask.distributed``; a ``LocalCluster`` unless a
scheduler address is given). Every finished case is written to ``DIR/cases/<name>/`` in a
temporary directory renamed into place (atomic), with ``result.json`` holding its definition and
outcome; an interrupted study run again with ``resume=True`` skips the finished cases (failed
ones included: a failure is a result; a case whose worker process died is retried) and
warm-starts the rest from them. A case that fails, raises or loses its worker is recorded with
its status and does not stop the others; Ctrl-C stops the run and records nothing of the cases
it interrupted (resume solves them). A run locks the study directory (:mod:`.lock`); resume
verifies each checkpoint's files (sizes and SHA-256 recorded in ``result.json``); worker
processes end with their parent.

Study configuration (TOML), every key optional except the cases::

    speed = 1.3             # m/s, default of every case (a case or sweep may set its own)
    intervals = 50
    workers = 2             # parallel processes; scheduler = "dask" or "tcp://host:8786"

    [[case]]
    name = "knee_fused"
    alter = ["lock:knee=10deg"]

    [[sweep]]               # one case per value, chained: each warm-starts from the previous
    name = "pf"
    alter = ["weaken:plantarflexors={strength}"]
    strength = [0.8, 0.6, 0.4, 0.2]
"""
from problems.gait.studies.config import (BASELINE, Case, Study, case_directory, config_help,
                                          study_from_alterations, study_from_config, validate_study)
from problems.gait.studies.report import CYCLE_TABLE, SUMMARY_FILE, plot_study, write_summary
from problems.gait.studies.runner import (RESULT_FILE, CheckpointWarning, case_files, load_result,
                                          run_case, run_study, solve_study_case, verify_checkpoint)

__all__ = ["BASELINE", "Case", "Study", "config_help", "study_from_alterations", "study_from_config",
           "validate_study", "CYCLE_TABLE", "SUMMARY_FILE", "plot_study", "write_summary",
           "RESULT_FILE", "CheckpointWarning", "case_directory", "case_files", "load_result",
           "run_case", "run_study", "solve_study_case", "verify_checkpoint"]
