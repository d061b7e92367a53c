"""Ctrl-C in the gait programs: a SIGINT sent to a running solve stops the script with exit status
130 and writes nothing; an interrupted prediction runs no later stage. (Studies: test_studies.)"""
import json
import os
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from collocation import SolveInterrupted
from problems.gait.ocp import prediction

ROOT = Path(__file__).parents[1]
SCRIPTS = {"track_gait": ["--torque-driven", "--intervals", "8"],
           "predict_gait": ["--rigid-tendon", "--intervals", "8"]}


@pytest.mark.parametrize("script", SCRIPTS)
def test_ctrl_c_during_a_solve_exits_130_and_leaves_the_earlier_results(tmp_path, script):
    out = tmp_path / "out"
    out.mkdir()
    earlier = json.dumps({"success": True, "run": "earlier"})
    (out / "summary.json").write_text(earlier)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen([sys.executable, str(ROOT / "scripts" / f"{script}.py"), *SCRIPTS[script],
                              "--out", str(out)], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        lines = []
        for line in child.stderr:                 # not a terminal: plain lines
            lines.append(line)
            if ": iteration 0," in line:
                child.send_signal(signal.SIGINT)
                child.send_signal(signal.SIGINT)  # impatient: the second one is ignored
                break
        assert child.wait(30) == 130, "".join(lines)
        stderr = "".join(lines) + child.stderr.read()
    finally:
        child.kill()
        child.wait()
    assert "Traceback" not in stderr, stderr
    trial_speed = f"{prediction.embedded_reference().speed:g}"       # the first stage's speed
    stage = "tracking" if script == "track_gait" else f"prediction at {trial_speed} m/s, 8 intervals"
    assert f"{stage}: Interrupted" in stderr
    assert f"interrupted: {stage}: interrupted after" in stderr and "nothing of it was written" in stderr
    assert "Solve_Succeeded" not in stderr
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == earlier


def test_an_interrupted_first_stage_stops_the_prediction():
    events = []

    def stop_at_the_second_iteration(event):
        events.append(event)
        if event.iteration == 1:
            raise KeyboardInterrupt

    settings = prediction.PredictionSettings(intervals=8, actuation="rigid")
    with pytest.raises(SolveInterrupted) as caught:
        prediction.predict(None, [], settings, progress=stop_at_the_second_iteration)
    first = prediction.stage_name(replace(settings, speed=prediction.embedded_reference().speed))
    assert caught.value.stage == first and caught.value.iterations == 1
    assert {e.stage for e in events} == {first}              # the 1.3 m/s stage never started
    assert [e.iteration for e in events] == [0, 1]
