"""Live progress and Ctrl-C in the engine: the iteration callback's events against Ipopt's own
iteration table, the verdict against the Solution, SIGINT and a raising callable stopping a solve."""
import io
import os
import re
import signal
from dataclasses import replace

import pytest

from collocation import ConsoleProgress, Progress, SolveInterrupted, refine, solve
from collocation.errors import ProblemDefinitionError
from collocation.progress import remaining_estimate
from problems.benchmarks.kelly import cart_pole, pendulum_swing_up

pytestmark = pytest.mark.filterwarnings("ignore::collocation.AccuracyWarning")
ROW = re.compile(r"^\s*(\d+)r?\s+(\S+)\s+(\S+)\s+(\S+)\s+(-?[\d.]+|-)\s", re.M)


def ipopt_table(text):
    """(iteration, objective, inf_pr, inf_du) rows of Ipopt's print_level-5 table."""
    return [(int(i), float(f), float(p), float(d)) for i, f, p, d, _ in ROW.findall(text)]


def test_events_are_ipopt_iterations_and_the_verdict_is_the_solution(capfd):
    events = []
    sol = solve(cart_pole(), intervals=20, progress=events.append, stage="cart-pole", verbose=True)
    table = ipopt_table(capfd.readouterr().out)
    iterations = [e for e in events if not e.final]
    assert len(table) == sol.iterations + 1 > 30
    assert [e.iteration for e in iterations] == list(range(sol.iterations + 1))   # one per iteration
    for event, (i, objective, inf_pr, inf_du) in zip(iterations, table):
        assert event.stage == "cart-pole" and event.iteration == i
        assert event.objective == pytest.approx(objective, rel=1e-6, abs=1e-12)   # the table's 8 digits
        assert event.inf_pr == pytest.approx(inf_pr, rel=6e-3, abs=1e-300)        # 3 digits printed
        assert event.inf_du == pytest.approx(inf_du, rel=6e-3, abs=1e-300)
    elapsed = [e.elapsed_s for e in iterations]
    assert elapsed == sorted(elapsed) and elapsed[0] > 0
    verdict = events[-1]
    assert verdict.final and [e.final for e in events].count(True) == 1
    assert (verdict.status, verdict.success, verdict.iteration) == (sol.status, sol.success, sol.iterations)
    assert verdict.objective == sol.objective and verdict.elapsed_s == pytest.approx(sol.wall_s)
    assert verdict.line() == (f"cart-pole: Solve_Succeeded, {sol.iterations} iterations, objective "
                              f"{sol.objective:.6g}, {sol.wall_s:.1f} s")


def test_each_refinement_pass_is_a_stage_with_its_verdict():
    events = []
    sol, history = refine(pendulum_swing_up(), intervals=8, tol=1e-4, progress=events.append, stage="swing")
    verdicts = [e for e in events if e.final]
    assert len(history) >= 2
    assert [v.stage for v in verdicts] == [f"swing, {n} intervals" for n in history["intervals"]]
    assert [v.iteration for v in verdicts] == list(history["iterations"])
    assert verdicts[-1].objective == sol.objective


def test_ctrl_c_during_ipopt_raises_solve_interrupted_not_a_result():
    events = []
    handler = signal.getsignal(signal.SIGINT)

    def press_ctrl_c(event):
        events.append(event)
        if event.iteration == 3 and not event.final:
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)          # a second Ctrl-C changes nothing

    with pytest.raises(SolveInterrupted) as caught:
        solve(cart_pole(), intervals=20, progress=press_ctrl_c, stage="cart-pole")
    assert isinstance(caught.value, KeyboardInterrupt)
    assert (caught.value.stage, caught.value.iterations) == ("cart-pole", 3)   # stopped at once
    assert [e.iteration for e in events] == [0, 1, 2, 3, 3]
    assert events[-1].final and events[-1].status == "Interrupted" and events[-1].success is False
    assert signal.getsignal(signal.SIGINT) is handler                     # restored
    assert solve(cart_pole(), intervals=20).success                      # and the next solve runs


def test_an_ignored_sigint_stays_ignored():
    """A background job (or a study's worker) ignores SIGINT: its solves are not interrupted."""
    def press_ctrl_c(event):
        if event.iteration == 1 and not event.final:
            os.kill(os.getpid(), signal.SIGINT)

    handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        sol = solve(cart_pole(), intervals=20, progress=press_ctrl_c)
    finally:
        signal.signal(signal.SIGINT, handler)
    assert sol.success and sol.iterations > 30


def test_the_progress_callable_stops_a_solve_by_raising():
    def interrupt(event):
        if event.iteration == 2:
            raise KeyboardInterrupt

    with pytest.raises(SolveInterrupted, match="after 2 Ipopt iterations"):
        solve(cart_pole(), intervals=20, progress=interrupt)

    def broken(event):
        raise ValueError("reporter bug")

    with pytest.raises(ValueError, match="reporter bug"):
        solve(cart_pole(), intervals=20, progress=broken)
    with pytest.raises(ProblemDefinitionError, match="progress: expected a callable"):
        solve(cart_pole(), intervals=20, progress="yes")


def test_remaining_time_from_the_log_error_progress():
    # half way from 1 to 1e-4 on a log scale after 6 s: 6 s more
    assert remaining_estimate([1.0, 0.1, 0.01], 1e-4, 6.0) == pytest.approx(6.0)
    assert remaining_estimate([1.0, 0.3, 0.001], 1e-4, 6.0) == pytest.approx(2.0)    # 3/4 of the way
    assert remaining_estimate([1.0, 2.0, 1.0], 1e-4, 6.0) is None                   # no progress yet
    assert remaining_estimate([1e-5], 1e-4, 6.0) is None                            # already there
    event = Progress("s", 9, 1.0, 1e-3, 1e-2, 12.34, remaining_s=600.0)
    assert event.line() == "s: iteration 9, objective 1, inf_pr 1.0e-03, 12.3 s, ~10 min left"
    assert replace(event, remaining_s=42.4).line().endswith("12.3 s, ~42 s left")


class Terminal(io.StringIO):
    def isatty(self):
        return True


def _events(n):
    steps = [Progress("stage", i, 1.0 / (i + 1), 10.0 ** -i, 1.0, 0.1 * i) for i in range(n)]
    return steps + [Progress("stage", n - 1, 1.0 / n, 1e-9, 1e-9, 0.1 * n, status="Solve_Succeeded",
                             success=True)]


def test_console_reporter_one_line_per_stage_live_on_a_terminal_plain_in_a_log(monkeypatch):
    log = io.StringIO()
    reporter = ConsoleProgress(log)
    for event in _events(5):
        reporter(event)
    lines = log.getvalue().splitlines()
    assert lines == ["stage: iteration 0, objective 1, inf_pr 1.0e+00, 0.0 s",     # then throttled
                     "stage: Solve_Succeeded, 4 iterations, objective 0.2, 0.5 s"]
    terminal = Terminal()
    reporter = ConsoleProgress(terminal, every_s=0.0)
    for event in _events(5):
        reporter(event)
    text = terminal.getvalue()
    assert text.count("\r\x1b[K") == 6 and text.count("\n") == 1 and text.endswith("0.5 s\n")
    assert text.split("\r\x1b[K")[4].startswith("stage: iteration 3, objective 0.25, inf_pr 1.0e-03")
    monkeypatch.setenv("COLUMNS", "20")                   # a live line never wraps
    narrow = Terminal()
    ConsoleProgress(narrow)(_events(1)[0])
    assert narrow.getvalue() == "\r\x1b[K" + "stage: iteration 0,"[:19]
