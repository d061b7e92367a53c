"""Studies: configuration, continuation order, checkpoints, resume, failure isolation, executors.

The orchestration is tested with a fast solver that writes what the real one writes (a result
dict, a gait-cycle table) and logs each call to disk, so recomputation is observable."""
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from collocation.errors import ProblemDefinitionError
from problems.errors import AlterationError, DataError
from problems.gait import studies


def fake_solver(case, settings, warm_dir, directory):
    """Strength factor s of 'weaken:...=s' gives a peak moment 1.5 s; 'fail' raises; logs calls."""
    log = Path(directory).parents[1] / "calls.log"
    with open(log, "a") as handle:
        handle.write(case["name"] + "\n")
    specs = " ".join(case["alterations"])
    if "0.13" in specs:
        raise RuntimeError("solver blew up")
    strength = float(specs.split("=")[-1]) if "weaken" in specs else 1.0
    phase = np.linspace(0, 100, 11)
    pd.DataFrame({"cycle_percent": phase, "grf_y_r_bw": strength * np.sin(phase / 100 * np.pi)}) \
        .to_csv(Path(directory) / studies.CYCLE_TABLE, index=False)
    return {"success": strength != 0.5, "status": "Solve_Succeeded" if strength != 0.5 else
            "Maximum_Iterations_Exceeded", "peak_ankle_plantarflexion_moment_Nm_per_kg": 1.5 * strength,
            "speed_m_per_s": settings.get("speed", 1.3), "warm_from": warm_dir,
            "warm_start": {"iterations": 1}}     # an outcome key the record's own must win over


def calls(out):
    path = Path(out) / "calls.log"
    return path.read_text().split() if path.exists() else []


CONFIG = """
speed = 1.2
intervals = 20

[[case]]
name = "knee_fused"
alter = ["lock:knee=10deg"]

[[sweep]]
name = "pf"
alter = ["weaken:plantarflexors={strength}"]
strength = [0.8, 0.6, 0.4]
"""


def write_config(tmp_path, text=CONFIG):
    path = tmp_path / "study.toml"
    path.write_text(text)
    return path


def test_config_builds_baseline_cases_and_continuation_chain(tmp_path):
    study = studies.study_from_config(write_config(tmp_path))
    names = [c.name for c in study.cases]
    assert names == ["baseline", "knee_fused", "pf_strength0.8", "pf_strength0.6", "pf_strength0.4"]
    after = {c.name: c.after for c in study.cases}
    assert after["knee_fused"] == "baseline"
    assert after["pf_strength0.8"] == "baseline"
    assert after["pf_strength0.6"] == "pf_strength0.8"
    assert after["pf_strength0.4"] == "pf_strength0.6"
    assert study.case("pf_strength0.4").alterations == ("weaken:plantarflexors=0.4",)
    assert study.settings == {"speed": 1.2, "intervals": 20}


def test_grid_sweep_chains_last_axis_and_links_chain_heads(tmp_path):
    text = """
[[sweep]]
name = "g"
alter = ["weaken:soleus={s}", "lock:knee={k}deg"]
k = [0, 20]
s = [0.9, 0.7]
"""
    study = studies.study_from_config(write_config(tmp_path, text))
    cases = {c.name: c for c in study.cases}
    assert list(cases) == ["baseline", "g_k0_s0.9", "g_k0_s0.7", "g_k20_s0.9", "g_k20_s0.7"]
    assert cases["g_k0_s0.7"].after == "g_k0_s0.9"
    assert cases["g_k20_s0.9"].after == "g_k0_s0.9"        # neighbour along the other axis
    assert cases["g_k20_s0.7"].alterations == ("weaken:soleus=0.7", "lock:knee=20deg")


@pytest.mark.parametrize("text, message", [
    ("speed = 1.3\nfoo = 2\n[[case]]\nalter=['weaken:soleus=0.5']", "unknown key"),
    ("[[sweep]]\nalter = ['weaken:soleus={s}']\nt = [1]", "placeholder"),
    ("[[case]]\nalter = ['bend:knee=3']", "unknown kind"),
    ("[[case]]\nalter = 'weaken:soleus=0.5'\nspeed = 9", "speed"),
    ("speed = 4.0\n[[case]]\nalter=['weaken:soleus=0.5']", "speed"),
    ("speed = 1.3", r"no \[\[case\]\]"),
    ("[[case\n", "not valid TOML"),
])
def test_bad_configuration_is_rejected_naming_the_problem(tmp_path, text, message):
    with pytest.raises((DataError, AlterationError, ProblemDefinitionError), match=message):
        studies.study_from_config(write_config(tmp_path, text))


def test_missing_config_file_is_a_data_error(tmp_path):
    with pytest.raises(DataError, match="not found"):
        studies.study_from_config(tmp_path / "nope.toml")


def test_run_warm_starts_from_neighbours_and_summarizes(tmp_path):
    study = studies.study_from_config(write_config(tmp_path))
    out = tmp_path / "out"
    summary = studies.run_study(study, out, solver=fake_solver, progress=False)
    assert list(summary["case"]) == [c.name for c in study.cases]
    results = {c.name: studies.load_result(out, c.name) for c in study.cases}
    assert results["baseline"]["warm_from"] is None
    assert Path(results["pf_strength0.6"]["warm_from"]).name == "pf_strength0.8"
    assert Path(results["knee_fused"]["warm_from"]).name == "baseline"
    assert Path(results["pf_strength0.6"]["warm_start"]).name == "pf_strength0.8"
    peaks = summary.set_index("case")["peak_ankle_plantarflexion_moment_Nm_per_kg"]
    assert peaks["pf_strength0.4"] < peaks["pf_strength0.6"] < peaks["pf_strength0.8"] < peaks["baseline"]
    assert (out / "summary.csv").exists() and (out / "plots" / "summary.png").exists()
    assert (out / "plots" / "pf_strength0.4_vs_baseline.png").exists()
    assert not list((out / "cases").glob(".*")), "temporary directories left behind"


def test_resume_does_not_recompute_finished_cases(tmp_path):
    study = studies.study_from_config(write_config(tmp_path))
    out = tmp_path / "out"
    partial = studies.Study(study.cases[:3], study.settings)       # "interrupted" after 3 cases
    studies.run_study(partial, out, solver=fake_solver, progress=False)
    assert calls(out) == ["baseline", "knee_fused", "pf_strength0.8"]
    with pytest.raises(DataError, match="--resume"):
        studies.run_study(study, out, solver=fake_solver, progress=False)
    summary = studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
    assert calls(out) == ["baseline", "knee_fused", "pf_strength0.8", "pf_strength0.6", "pf_strength0.4"]
    assert summary["success"].all()
    studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
    assert len(calls(out)) == 5


def test_changed_case_definition_is_recomputed_on_resume(tmp_path):
    study = studies.study_from_alterations([["weaken:soleus=0.9"]])
    out = tmp_path / "out"
    studies.run_study(study, out, solver=fake_solver, progress=False)
    changed = studies.study_from_alterations([["weaken:soleus=0.9"]], {"speed": 1.1})
    studies.run_study(changed, out, resume=True, solver=fake_solver, progress=False)
    assert calls(out) == ["baseline", "weaken_soleus_0.9", "baseline", "weaken_soleus_0.9"]


def test_failed_and_crashing_cases_do_not_stop_the_others(tmp_path):
    groups = [["weaken:soleus=0.13"], ["weaken:soleus=0.5"], ["weaken:soleus=0.7"]]
    study = studies.study_from_alterations(groups)
    out = tmp_path / "out"
    summary = studies.run_study(study, out, solver=fake_solver, progress=False).set_index("case")
    assert not summary.loc["weaken_soleus_0.13", "success"]
    assert "solver blew up" in summary.loc["weaken_soleus_0.13", "status"]
    assert not summary.loc["weaken_soleus_0.5", "success"]
    assert summary.loc["weaken_soleus_0.5", "status"] == "Maximum_Iterations_Exceeded"
    assert summary.loc["weaken_soleus_0.7", "success"] and summary.loc["baseline", "success"]


def test_a_failed_case_is_not_used_as_a_warm_start(tmp_path):
    text = "[[sweep]]\nname='s'\nalter=['weaken:soleus={f}']\nf=[0.5, 0.3]\n"
    out = tmp_path / "out"
    studies.run_study(studies.study_from_config(write_config(tmp_path, text)), out,
                      solver=fake_solver, progress=False)
    assert Path(studies.load_result(out, "s_f0.3")["warm_from"]).name == "baseline"


def test_local_processes_give_the_same_results(tmp_path):
    study = studies.study_from_config(write_config(tmp_path))
    serial = studies.run_study(study, tmp_path / "a", solver=fake_solver, progress=False)
    parallel = studies.run_study(study, tmp_path / "b", solver=fake_solver, progress=False, workers=2)
    columns = ["case", "success", "peak_ankle_plantarflexion_moment_Nm_per_kg"]
    pd.testing.assert_frame_equal(serial[columns], parallel[columns])


def test_dask_local_cluster_runs_the_study(tmp_path):
    import cloudpickle
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    study = studies.study_from_alterations([["weaken:soleus=0.9"], ["weaken:soleus=0.8"]])
    summary = studies.run_study(study, tmp_path / "d", solver=fake_solver, progress=False,
                                workers=2, scheduler="dask")
    assert summary["success"].all() and len(summary) == 3
    assert json.loads((tmp_path / "d" / "study.json").read_text())["cases"][1]["after"] == "baseline"


def reporting_solver(case, settings, warm_dir, directory):
    """fake_solver that reports two stages as collocation does, and logs how many cases the
    study had collected (summary.csv rows) when it started."""
    from collocation import Progress
    from problems.gait.studies.progress import case_reporter
    summary = Path(directory).parents[1] / studies.SUMMARY_FILE
    collected = len(pd.read_csv(summary)) if summary.exists() else 0
    with open(Path(directory).parents[1] / "collected.log", "a") as handle:
        handle.write(f"{case['name']} {collected}\n")
    report = case_reporter(case["name"])
    for stage in ("warm start", "prediction"):
        for i in range(3):
            report(Progress(stage, i, 1.0 / (i + 1), 10.0 ** -i, 1.0, 0.01 * i))
        report(Progress(stage, 2, 1 / 3, 1e-2, 1.0, 0.03, status="Solve_Succeeded", success=True))
    return fake_solver(case, settings, warm_dir, directory)


@pytest.mark.parametrize("workers", [1, 2])
def test_progress_shows_every_stage_of_every_case_and_moves_per_case(tmp_path, capsys, workers, no_plots):
    study = studies.study_from_config(write_config(tmp_path))
    out = tmp_path / "out"
    studies.run_study(study, out, solver=reporting_solver, progress=True, workers=workers)
    captured = capsys.readouterr()
    names = [c.name for c in study.cases]
    for name in names:
        for stage in ("warm start", "prediction"):
            assert f"{name}: {stage}: Solve_Succeeded, 2 iterations, objective 0.333333, 0.0 s" in captured.err
    assert "Solve_Succeeded" not in captured.out
    if workers == 1:   # each case is collected before the next starts, not once per generation
        collected = [line.split() for line in (out / "collected.log").read_text().splitlines()]
        assert collected == [[name, str(i)] for i, name in enumerate(names)]


def dying_solver(case, settings, warm_dir, directory):
    """Kills its worker process for one case (a segfault or the OOM killer would)."""
    import os
    if "0.66" in " ".join(case["alterations"]):
        os._exit(1)
    return fake_solver(case, settings, warm_dir, directory)


def test_a_dying_worker_is_recorded_as_failed(tmp_path):
    study = studies.study_from_alterations([["weaken:soleus=0.66"]])
    summary = studies.run_study(study, tmp_path / "out", solver=dying_solver, progress=False,
                                workers=2).set_index("case")
    assert summary.loc["baseline", "success"]
    assert not summary.loc["weaken_soleus_0.66", "success"]
    assert "worker lost" in summary.loc["weaken_soleus_0.66", "status"]
    assert studies.load_result(tmp_path / "out", "weaken_soleus_0.66")["success"] is False
    # resume retries the lost case only (here with a solver that survives it)
    studies.run_study(study, tmp_path / "out", resume=True, solver=fake_solver, progress=False)
    assert calls(tmp_path / "out") == ["baseline", "weaken_soleus_0.66"]   # the dead one never logged
    assert not list((tmp_path / "out" / "cases").glob(".*")), "stale temporary directories kept"


# ----------------------------------------------------------------------------- faults
# A study run in a child process with a slow injectable solver (each case sleeps), so the test can
# kill the parent mid-study. The solver logs calls like fake_solver and writes the same files.
CHILD = '''
import sys, time
from pathlib import Path
import numpy as np, pandas as pd
from problems.gait import cli, studies

def slow_solver(case, settings, warm_dir, directory):
    with open(Path(directory).parents[1] / "calls.log", "a") as handle:
        handle.write(case["name"] + "\\n")
    time.sleep(0.2 if case["name"] == "baseline" else 30.0)
    phase = np.linspace(0, 100, 11)
    pd.DataFrame({"cycle_percent": phase, "grf_y_r_bw": np.sin(phase / 100 * np.pi)}).to_csv(
        Path(directory) / studies.CYCLE_TABLE, index=False)
    return {"success": True, "status": "Solve_Succeeded"}

@cli.command
def main(argv):
    study = studies.study_from_alterations([["weaken:soleus=0.9"], ["weaken:soleus=0.8"]])
    studies.run_study(study, argv[0], solver=slow_solver, progress=False,
                      workers=1 if argv[1] == "serial" else 2,
                      scheduler="dask" if argv[1] == "dask" else None)
    return cli.CONVERGED

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
'''


@pytest.fixture
def no_plots(monkeypatch):
    """The fault tests are about checkpoints, not figures (a figure takes seconds to render)."""
    from problems.gait.studies import runner
    monkeypatch.setattr(runner, "plot_study", lambda *args: [])


def start_child_study(tmp_path, out, scheduler):
    import os
    import subprocess
    script = tmp_path / "child_study.py"
    script.write_text(CHILD)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parents[1]), str(tmp_path)])}
    return subprocess.Popen([sys.executable, str(script), str(out), scheduler], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)


def wait_for(condition, timeout, what):
    import time
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.1)


@pytest.mark.parametrize("scheduler", ["local", "dask"])
def test_killed_study_leaves_no_workers_and_resumes_without_recomputing(tmp_path, scheduler, no_plots):
    """SIGKILL of the parent while both workers solve: the workers exit, the next run is not
    refused by the dead run's lock, keeps the finished baseline and solves the two others."""
    import signal
    import psutil
    out = tmp_path / "out"
    child = start_child_study(tmp_path, out, scheduler)
    workers = []

    def alive():
        return [p for p in workers if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    try:
        wait_for(lambda: len(calls(out)) == 3 or child.poll() is not None, 60, "both cases to start")
        assert child.poll() is None, child.stderr.read().decode()
        workers = psutil.Process(child.pid).children(recursive=True)
        assert workers
        child.send_signal(signal.SIGKILL)
        child.wait(10)
        wait_for(lambda: not alive(), 20, "the workers to exit with their parent")
    finally:
        if child.poll() is None:
            child.kill()
        for process in alive():             # a failed test leaves no orphans behind
            process.kill()
    assert studies.load_result(out, "baseline")["success"]
    assert studies.load_result(out, "weaken_soleus_0.9") is None          # killed mid-solve
    study = studies.study_from_alterations([["weaken:soleus=0.9"], ["weaken:soleus=0.8"]])
    summary = studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
    assert summary["success"].all()
    assert sorted(calls(out)[3:]) == ["weaken_soleus_0.8", "weaken_soleus_0.9"]   # baseline kept
    assert not list((out / "cases").glob(".*")), "temporary directories of the killed run kept"


@pytest.mark.parametrize("workers", ["serial", "local"])
def test_ctrl_c_stops_the_study_records_nothing_running_and_resume_solves_it(tmp_path, workers, no_plots):
    """SIGINT to the study's process group (a terminal's Ctrl-C, twice) while cases solve: exit
    130 without a traceback, the workers end, the running cases are not recorded (neither done
    nor failed) and resume solves exactly them."""
    import os
    import signal
    import psutil
    out = tmp_path / "out"
    child = start_child_study(tmp_path, out, workers)
    running = 2 if workers == "local" else 1
    try:
        wait_for(lambda: len(calls(out)) == 1 + running or child.poll() is not None, 60, "the cases to start")
        assert child.poll() is None, child.stderr.read().decode()
        workers = psutil.Process(child.pid).children(recursive=True)
        os.killpg(child.pid, signal.SIGINT)
        os.killpg(child.pid, signal.SIGINT)
        assert child.wait(20) == 130
        stderr = child.stderr.read().decode()
        wait_for(lambda: not [p for p in workers if p.is_running() and p.status() != psutil.STATUS_ZOMBIE],
                 20, "the workers to end")
    finally:
        if child.poll() is None:
            child.kill()
    assert "Traceback" not in stderr and "interrupted" in stderr, stderr
    assert studies.load_result(out, "baseline")["success"]
    assert studies.load_result(out, "weaken_soleus_0.9") is None
    assert studies.load_result(out, "weaken_soleus_0.8") is None
    assert list(pd.read_csv(out / studies.SUMMARY_FILE)["case"]) == ["baseline"]
    study = studies.study_from_alterations([["weaken:soleus=0.9"], ["weaken:soleus=0.8"]])
    summary = studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
    assert summary["success"].all() and len(summary) == 3
    assert sorted(calls(out)[1 + running:]) == ["weaken_soleus_0.8", "weaken_soleus_0.9"]
    assert not list((out / "cases").glob(".*"))


def interrupted_solver(case, settings, warm_dir, directory):
    """fake_solver, but Ctrl-C arrives during the 0.6 case's solve (as collocation raises it)."""
    from collocation import SolveInterrupted
    if "0.6" in " ".join(case["alterations"]):
        calls_log = Path(directory).parents[1] / "calls.log"
        calls_log.write_text(calls_log.read_text() + case["name"] + "\n")
        raise SolveInterrupted("prediction at 1.2 m/s, 20 intervals", 7)
    return fake_solver(case, settings, warm_dir, directory)


def test_an_interrupted_case_stops_the_study_and_is_solved_on_resume(tmp_path, no_plots):
    study = studies.study_from_config(write_config(tmp_path))
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt, match="after 7 Ipopt iterations"):
        studies.run_study(study, out, solver=interrupted_solver, progress=False)
    assert calls(out) == ["baseline", "knee_fused", "pf_strength0.8", "pf_strength0.6"]   # then stop
    assert studies.load_result(out, "pf_strength0.6") is None
    assert not list((out / "cases").glob(".*")), "the interrupted case's temporary directory kept"
    summary = studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
    assert calls(out)[4:] == ["pf_strength0.6", "pf_strength0.4"] and summary["success"].all()


def test_a_second_run_on_a_running_study_is_refused(tmp_path, capsys, no_plots):
    out = tmp_path / "out"
    child = start_child_study(tmp_path, out, "local")
    try:
        wait_for(lambda: len(calls(out)) == 3 or child.poll() is not None, 60, "the cases to start")
        study = studies.study_from_alterations([["weaken:soleus=0.9"]])
        with pytest.raises(DataError, match=rf"another run \(pid {child.pid} on .*\) is working"):
            studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
        script = Path(__file__).parents[1] / "scripts" / "what_if.py"
        spec = importlib.util.spec_from_file_location("what_if", script)
        what_if = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(what_if)
        assert what_if.main(["--alter", "weaken:soleus=0.9", "--out", str(out), "--resume"]) == 2
        assert "another run" in capsys.readouterr().err
        assert len(calls(out)) == 3 and child.poll() is None     # nothing of the first run touched
    finally:
        child.kill()
        child.wait(10)


def test_resume_solves_again_a_case_whose_files_changed_or_vanished(tmp_path, no_plots):
    study = studies.study_from_alterations([["weaken:soleus=0.9"], ["weaken:soleus=0.8"]])
    out = tmp_path / "out"
    studies.run_study(study, out, solver=fake_solver, progress=False)
    table = studies.case_directory(out, "weaken_soleus_0.9") / studies.CYCLE_TABLE
    table.write_text(table.read_text()[:40])                            # truncated
    (studies.case_directory(out, "weaken_soleus_0.8") / studies.CYCLE_TABLE).unlink()
    result = studies.case_directory(out, "baseline") / studies.RESULT_FILE
    with pytest.warns(studies.CheckpointWarning) as caught:
        studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
    messages = " ".join(str(w.message) for w in caught)
    assert "gait_cycle.csv differs" in messages and "gait_cycle.csv is missing" in messages
    assert calls(out)[3:] == ["weaken_soleus_0.9", "weaken_soleus_0.8"]   # baseline verified, kept
    result.write_text(result.read_text()[:30])                           # a torn result.json
    with pytest.warns(studies.CheckpointWarning, match="unreadable"):
        studies.run_study(study, out, resume=True, solver=fake_solver, progress=False)
    assert calls(out)[5:] == ["baseline"]


def test_case_files_honour_the_umask(tmp_path, no_plots):
    import os
    study = studies.study_from_alterations([["weaken:soleus=0.9"]])
    previous = os.umask(0o027)
    try:
        studies.run_study(study, tmp_path / "out", solver=fake_solver, progress=False)
    finally:
        os.umask(previous)
    case = studies.case_directory(tmp_path / "out", "baseline")
    assert case.stat().st_mode & 0o777 == 0o750
    assert (case / studies.RESULT_FILE).stat().st_mode & 0o777 == 0o640
    assert (tmp_path / "out" / "summary.csv").stat().st_mode & 0o777 == 0o640


@pytest.mark.parametrize("name", ["../../escape", "a/b", ".hidden", "", "x" * 101, 7])
def test_unsafe_case_names_are_refused(tmp_path, name):
    text = f"[[case]]\nname = {json.dumps(name)}\nalter = ['weaken:soleus=0.5']\n"
    with pytest.raises(DataError, match="not a safe case name"):
        studies.study_from_config(write_config(tmp_path, text))
