"""What every command-line program shares: exit statuses, the start-up checks of ``--out``, the
clean-up of an earlier run's files, and the record of the machine a benchmark ran on.

Exit statuses (every script): 0 done (every solve converged), 1 Ipopt did not converge (the
results are written, with ``"success": false``), 2 bad input (a message naming the file, column
or parameter and what was expected; nothing is solved, nothing is written), 130 interrupted
(Ctrl-C: the running solve stops at its next Ipopt iteration, nothing of it is written and
nothing is recorded as finished; a second Ctrl-C is ignored while the program exits).

Progress: a solving program prints one line per solve (stage) on stderr, redrawn in place on a
terminal, with the final verdict (:class:`collocation.ConsoleProgress`); ``--quiet`` drops it.

``--out`` is checked before any work: an existing file, a directory that cannot be written in,
or a path under a file is bad input. A reused output directory: the files this program wrote
there in its previous run (listed in ``DIR/.outputs.json``) that the new run does not write again
are removed once the new run's files are written, so the directory never mixes two runs (e.g. an
``activations.csv`` of a muscle-driven run next to a torque-driven one). Nothing else in the
directory is touched: files the user put there are never deleted, and a run interrupted while
solving leaves the earlier results in place (one interrupted while writing leaves no
``summary.json``: nothing there claims to be finished).
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import os
import platform
import signal
import sys
import tempfile
import threading
from pathlib import Path

from collocation.errors import CollocationError, SolveInterrupted
from collocation.progress import ConsoleProgress
from collocation.files import write_atomic
from problems.errors import DataError

CONVERGED, NOT_CONVERGED, BAD_INPUT, INTERRUPTED = 0, 1, 2, 130
MANIFEST = ".outputs.json"
MIN_CYCLE_POINTS = 11    # rows of a gait-cycle table: enough to resolve a cycle (every 10 %)


def command(main):
    """Decorate a script's ``main(argv) -> exit status``: the toolbox's errors (bad input) become
    exit 2 with their message, Ctrl-C exit 130, neither with a traceback; after the first Ctrl-C
    further ones are ignored (the clean-up and the exit are not interrupted)."""
    @functools.wraps(main)
    def wrapped(argv=None) -> int:
        try:
            return main(argv)
        except CollocationError as error:
            print(f"error: {error}", file=sys.stderr)
            return BAD_INPUT
        except KeyboardInterrupt as interrupt:
            _ignore_interrupts()
            solve = f": {interrupt}; nothing of it was written" if isinstance(interrupt, SolveInterrupted) else ""
            print(f"interrupted{solve}", file=sys.stderr)
            return INTERRUPTED
    return wrapped


def _ignore_interrupts() -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def add_quiet(parser: argparse.ArgumentParser) -> None:
    """``--quiet``: no progress lines."""
    parser.add_argument("--quiet", action="store_true",
                        help="no progress lines (default: one line per solve on stderr, live on a terminal)")


def progress(args):
    """The progress reporter of a script's solves: none with --quiet or --verbose (Ipopt's own
    table), else the console reporter on stderr."""
    return None if args.quiet or getattr(args, "verbose", False) else ConsoleProgress()


def _number(text: str, convert, valid, expected: str):
    try:
        value = convert(text)
    except ValueError:
        value = None
    if value is None or not valid(value):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
    return value


def integer_at_least(minimum: int):
    """argparse type: an integer >= `minimum` (argparse names the option, exits with status 2)."""
    expected = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    return lambda text: _number(text, int, lambda v: v >= minimum, expected)


positive_int = integer_at_least(1)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    return _number(text, float, lambda v: math.isfinite(v) and v > 0, "a positive finite number")


def exit_status(summary: dict, out_dir) -> int:
    """Say where the results are and whether Ipopt converged (``summary``: success, status,
    message); the exit status, 0 or 1."""
    print(f"results in {out_dir}")
    if summary["success"]:
        return CONVERGED
    print(f"NOT CONVERGED ({summary['status']}): {summary['message']} — results written with "
          "success false", file=sys.stderr)
    return NOT_CONVERGED


def _nearest_existing(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _check_writable(directory: Path, option: str, path: Path) -> None:
    """Create (and remove) a probe file: permissions, read-only mounts, ACLs, root or not."""
    try:
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as error:
        raise DataError(f"{option} {path}: cannot write in {directory} "
                        f"({error.strerror or error})") from None


def check_output_directory(path, option: str = "--out") -> Path:
    """The output directory `path`, checked before any work (it is not created here)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise DataError(f"{option} {path}: is an existing file, expected a directory")
    existing = _nearest_existing(path.absolute())
    if not existing.is_dir():
        raise DataError(f"{option} {path}: {existing} is a file, a directory cannot be created in it")
    _check_writable(existing, option, path)
    return path


def check_output_file(path, option: str = "--out") -> Path:
    """An output file `path` (overwritten if it exists), checked before any work."""
    path = Path(path)
    if path.is_dir():
        raise DataError(f"{option} {path}: is a directory, expected a file name")
    existing = _nearest_existing(path.absolute().parent)
    if not existing.is_dir():
        raise DataError(f"{option} {path}: {existing} is a file, a directory cannot be created in it")
    _check_writable(existing, option, path)
    if path.exists() and not os.access(path, os.W_OK):
        raise DataError(f"{option} {path}: the existing file is read-only")
    return path


class OutputDirectory:
    """``--out`` of a program that writes a directory of results (see the module docstring)."""

    def __init__(self, path, option: str = "--out"):
        self.path = check_output_directory(path, option)
        self.before = self._files()
        self.previous = self._manifest()

    def _files(self) -> dict:
        """Relative path -> (inode, mtime, size): results are written by replacing files
        (collocation.files.write_atomic), so a rewritten file always changes its signature."""
        if not self.path.is_dir():
            return {}
        return {str(p.relative_to(self.path)): (s.st_ino, s.st_mtime_ns, s.st_size)
                for p in self.path.rglob("*") if p.name != MANIFEST
                and p.is_file() and (s := p.stat())}

    def _manifest(self) -> list:
        try:
            files = json.loads((self.path / MANIFEST).read_text())["files"]
        except (OSError, ValueError, KeyError, TypeError):
            return []
        return [f for f in files if isinstance(f, str) and not Path(f).is_absolute()
                and ".." not in Path(f).parts]

    def start_writing(self, marker: str = "summary.json") -> None:
        """Remove the previous run's `marker` (the file that says a run finished) before this run
        replaces any result: a run interrupted while writing leaves no directory that claims to
        be finished; interrupted before (while solving), the previous results stay whole."""
        (self.path / marker).unlink(missing_ok=True)

    def finish(self) -> list:
        """Remove the previous run's files that this run did not write; record this run's.
        Returns the removed files (relative paths)."""
        written = sorted(name for name, signature in self._files().items()
                         if self.before.get(name) != signature)
        stale = [f for f in self.previous if f not in set(written)]
        for name in stale:
            target = self.path / name
            if target.is_file():
                target.unlink()
            for parent in target.parents:
                if parent == self.path or not parent.is_dir() or any(parent.iterdir()):
                    break
                parent.rmdir()
        write_atomic(self.path / MANIFEST, json.dumps({"files": written}, indent=1))
        return stale


def machine() -> dict:
    """The machine and its load, for benchmark reports (wall times depend on both)."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {"platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "python": platform.python_version(),
            "load_average_1_5_15_min": [round(x, 2) for x in load]}
