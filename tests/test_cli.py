"""What the command-line programs share (problems.gait.cli): a reused --out directory loses the
files of the previous run that the new run does not write, and nothing else; output files get
the user's umask; the exit statuses."""
import json
import os
import signal

import pytest

from collocation.files import write_atomic
from problems.errors import DataError
from problems.gait import cli


def test_a_reused_out_directory_loses_only_the_previous_runs_unwritten_files(tmp_path):
    first = cli.OutputDirectory(tmp_path / "out")
    for name in ("angles.csv", "activations.csv", "solution/states.csv", "plots/activations.png"):
        write_atomic(first.path / name, "first run")
    first.finish()
    (first.path / "notes.txt").write_text("the user's own file")
    # a torque-driven run: no activations
    second = cli.OutputDirectory(tmp_path / "out")
    for name in ("angles.csv", "solution/states.csv"):
        write_atomic(second.path / name, "second run")
    removed = second.finish()
    assert sorted(removed) == ["activations.csv", "plots/activations.png"]
    remaining = sorted(str(p.relative_to(second.path)) for p in second.path.rglob("*") if p.is_file())
    assert remaining == [cli.MANIFEST, "angles.csv", "notes.txt", "solution/states.csv"]
    assert not (second.path / "plots").exists()                   # emptied by the clean-up
    assert json.loads((second.path / cli.MANIFEST).read_text())["files"] == ["angles.csv",
                                                                             "solution/states.csv"]


def test_a_run_interrupted_while_writing_leaves_no_summary_claiming_success(tmp_path):
    first = cli.OutputDirectory(tmp_path / "out")
    write_atomic(first.path / "angles.csv", "first run")
    write_atomic(first.path / "summary.json", '{"success": true}')
    first.finish()
    second = cli.OutputDirectory(tmp_path / "out")
    second.start_writing()
    write_atomic(second.path / "angles.csv", "second run")      # then Ctrl-C: no finish()
    assert not (second.path / "summary.json").exists()
    assert (second.path / "angles.csv").read_text() == "second run"


def test_a_manifest_never_reaches_outside_the_directory(tmp_path):
    outside = tmp_path / "precious.txt"
    outside.write_text("keep")
    out = tmp_path / "out"
    out.mkdir()
    absolute = tmp_path / "absolute.txt"
    absolute.write_text("keep")
    (out / cli.MANIFEST).write_text(json.dumps({"files": ["../precious.txt", str(absolute)]}))
    run = cli.OutputDirectory(out)
    write_atomic(out / "summary.json", "{}")
    assert run.finish() == []
    assert outside.read_text() == "keep" and absolute.read_text() == "keep"


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_written_files_honour_the_umask(tmp_path, mask, mode):
    previous = os.umask(mask)
    try:
        path = write_atomic(tmp_path / "result.csv", "a,b\n")
    finally:
        os.umask(previous)
    assert path.stat().st_mode & 0o777 == mode


def test_exit_statuses_and_the_command_wrapper(capsys):
    @cli.command
    def bad(argv):
        raise DataError("table.csv: column 'x' is bad")

    @cli.command
    def interrupted(argv):
        raise KeyboardInterrupt

    assert (cli.CONVERGED, cli.NOT_CONVERGED, cli.BAD_INPUT, cli.INTERRUPTED) == (0, 1, 2, 130)
    assert bad([]) == 2 and "error: table.csv: column 'x' is bad" in capsys.readouterr().err
    handler = signal.getsignal(signal.SIGINT)
    try:
        assert interrupted([]) == 130
    finally:
        signal.signal(signal.SIGINT, handler)        # later tests' child processes inherit it
    assert cli.exit_status({"success": False, "status": "Maximum_Iterations_Exceeded",
                            "message": "limit"}, "DIR") == 1
    assert "NOT CONVERGED (Maximum_Iterations_Exceeded)" in capsys.readouterr().err


def test_an_interrupted_solve_exits_130_and_later_ctrl_c_is_ignored(capsys):
    import argparse
    from collocation import ConsoleProgress, SolveInterrupted

    @cli.command
    def solving(argv):
        raise SolveInterrupted("tracking", 12)

    handler = signal.getsignal(signal.SIGINT)
    try:
        assert solving([]) == 130
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN          # the exit is not interrupted
    finally:
        signal.signal(signal.SIGINT, handler)
    assert capsys.readouterr().err == ("interrupted: tracking: interrupted after 12 Ipopt iterations; "
                                       "nothing of it was written\n")
    parser = argparse.ArgumentParser()
    cli.add_quiet(parser)
    parser.add_argument("--verbose", action="store_true")
    assert isinstance(cli.progress(parser.parse_args([])), ConsoleProgress)
    assert cli.progress(parser.parse_args(["--quiet"])) is None
    assert cli.progress(parser.parse_args(["--verbose"])) is None        # Ipopt's own table instead


def test_machine_record_names_the_cores_and_the_load():
    record = cli.machine()
    assert record["cpus"] >= 1 and len(record["load_average_1_5_15_min"]) == 3
