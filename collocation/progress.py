"""Live progress of a solve and Ctrl-C: an Ipopt iteration callback, the events it reports, a
console reporter.

Every solve runs Ipopt with a :class:`Monitor` as CasADi's ``iteration_callback`` (called once per
Ipopt iteration, restoration phase included; it receives only the objective, so nothing of the
size of the NLP is copied). With a ``progress`` callable, each iteration reports a
:class:`Progress` (the figures are Ipopt's own, those of its ``print_level=5`` table); after the
solve one final Progress carries the verdict (``status`` set). While Ipopt runs, SIGINT (Ctrl-C)
only sets a flag; the callback then asks Ipopt to stop (``User_Requested_Stop``) and the solve
raises :class:`~collocation.errors.SolveInterrupted` — never a result. Without this CasADi turns
Ctrl-C into ``NonIpopt_Exception_Thrown`` (a "KeyboardInterruptException" warning), a status
that cannot be told from a failure. The signal handler is only installed from the main thread
(Python delivers signals there; a solve in another thread stops on Ctrl-C the CasADi way) and
where SIGINT is not ignored (a background job's solves stay uninterruptible by it).
"""
from __future__ import annotations

import contextlib
import math
import shutil
import signal
import sys
import threading
import time
import weakref
from dataclasses import dataclass

import casadi as ca

ESTIMATE_MIN_PROGRESS = 0.05     # below this fraction of the way to ``tol``, no time estimate
TTY_REFRESH_S = 0.1              # a terminal line is redrawn at most this often
LOG_EVERY_S = 10.0               # without a terminal, one line per stage at most this often


@dataclass(frozen=True)
class Progress:
    """One Ipopt iteration of a stage, or (``status`` set) the stage's final verdict.

    objective: unscaled; inf_pr / inf_du: Ipopt's primal (constraint violation) and dual
    infeasibilities; elapsed_s: since the stage began (NLP construction included, so the
    verdict's equals ``Solution.wall_s``); remaining_s: estimate (None when there is none).
    """
    stage: str
    iteration: int
    objective: float
    inf_pr: float
    inf_du: float
    elapsed_s: float
    remaining_s: float | None = None
    status: str | None = None
    success: bool | None = None

    @property
    def final(self) -> bool:
        return self.status is not None

    def line(self) -> str:
        """The console line: an iteration, or the verdict."""
        if self.final:
            return (f"{self.stage}: {self.status}, {self.iteration} iterations, objective "
                    f"{self.objective:.6g}, {self.elapsed_s:.1f} s")
        left = "" if self.remaining_s is None else f", ~{_duration(self.remaining_s)} left"
        return (f"{self.stage}: iteration {self.iteration}, objective {self.objective:.6g}, "
                f"inf_pr {self.inf_pr:.1e}, {self.elapsed_s:.1f} s{left}")


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min"


def remaining_estimate(errors, tol: float, running_s: float) -> float | None:
    """Seconds left, from the optimality error's progress on a log scale from its first value
    to ``tol`` (Ipopt converges roughly linearly in log error, superlinearly at the end, so this
    errs long), given ``running_s`` seconds spent in the iterations so far."""
    first, best = errors[0], min(errors)
    if not (first > tol and best > 0 and math.isfinite(first)):
        return None
    fraction = min(math.log(first / best) / math.log(first / tol), 1.0)
    if fraction < ESTIMATE_MIN_PROGRESS:
        return None
    return running_s * (1.0 - fraction) / fraction


class Monitor(ca.Callback):
    """CasADi iteration callback of one solve: reports progress, stops Ipopt when interrupted or
    when the progress callable raises (kept in ``error``, re-raised by the solve)."""

    def __init__(self, stage: str, progress, tol: float, start: float):
        ca.Callback.__init__(self)
        self.stage, self.progress, self.tol, self.start = stage, progress, float(tol), start
        self.solver, self.interrupted, self.error, self.ipopt_start = None, False, None, None
        self.construct(f"monitor_{id(self)}", {})

    def watch(self, solver) -> None:
        """The solver whose iterations are reported (a weak reference: the solver holds this
        callback, so a strong one would keep both alive after the solve)."""
        self.solver = weakref.ref(solver)

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(1) if ca.nlpsol_out(i) == "f" else ca.Sparsity(0, 0)

    def eval(self, arg):
        if self.interrupted or self.error is not None:
            return [1]
        if self.progress is None:
            return [0]
        now = time.perf_counter()
        self.ipopt_start = self.ipopt_start or now
        try:
            self.progress(self.event(now))
        except BaseException as error:  # noqa: B036 (Ctrl-C in the callable included)
            self.error = error
            return [1]
        return [1 if self.interrupted else 0]

    def _iterations(self) -> dict:
        solver = self.solver() if self.solver is not None else None
        return solver.stats().get("iterations", {}) if solver is not None else {}

    def event(self, now: float, status: str | None = None, success=None, iteration=None,
              objective=None) -> Progress:
        """The current iterate's Progress (the verdict with ``status``)."""
        history = self._iterations()
        inf_pr, inf_du = (history.get(k) or [math.nan] for k in ("inf_pr", "inf_du"))
        errors = [max(p, d) for p, d in zip(inf_pr, inf_du)]
        objective = objective if objective is not None else (history.get("obj") or [math.nan])[-1]
        remaining = None if status or not errors else remaining_estimate(
            errors, self.tol, now - (self.ipopt_start or now))
        return Progress(self.stage, len(inf_pr) - 1 if iteration is None else iteration, float(objective),
                        float(inf_pr[-1]), float(inf_du[-1]), now - self.start, remaining, status, success)


@contextlib.contextmanager
def stop_on_interrupt(monitor: Monitor):
    """While the block runs (Ipopt), SIGINT sets ``monitor.interrupted`` instead of raising;
    a second Ctrl-C meanwhile is ignored. The previous handler is restored afterwards. Where
    SIGINT is ignored (a background job, a study's worker process) it stays ignored."""
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        yield
        return

    def handler(signum, frame):
        monitor.interrupted = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class ConsoleProgress:
    """The default reporter: one line per stage, redrawn in place on a terminal; elsewhere (a
    log file, a pipe) the iteration line every ``every_s`` seconds; the verdict always."""

    def __init__(self, stream=None, every_s: float | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every_s = every_s if every_s is not None else (TTY_REFRESH_S if self.tty else LOG_EVERY_S)
        self.last = None

    def __call__(self, event: Progress) -> None:
        now = time.monotonic()
        if not event.final and self.last is not None and now - self.last < self.every_s:
            return
        self.last = None if event.final else now
        if self.tty and event.final:
            self.stream.write("\r\x1b[K" + event.line() + "\n")
        elif self.tty:         # a line wider than the terminal would wrap and not be redrawn
            self.stream.write("\r\x1b[K" + event.line()[:shutil.get_terminal_size().columns - 1])
        else:
            self.stream.write(event.line() + "\n")
        self.stream.flush()
