#!/usr/bin/env python
"""Benchmark the collocation engine (and, with --suite model|all, the gait model).

Runs every problem of problems.benchmarks over the schemes and meshes and prints one line per
row; with --json PATH also writes the rows as one JSON list (keys: problem, scheme, intervals,
objective, reference, rel_error, success, iterations, wall_s, build_s, t_per_iter_s,
validation; a checked row adds target_rel_error and meets_target; report rows add `report` and
their target).  Timings are medians of several runs.  --quick: every problem with
hermite_simpson and radau3 on one mesh.  Exits with status 1 if any solve did not converge or
any documented target (a reference on a problem's finest mesh, a speed or build-scaling
target) was missed, naming the rows.
"""
import argparse
import json
import math
import sys

from collocation.files import write_atomic
from problems.benchmarks.suite import run_suites
from problems.gait import cli


def _finite_or_none(value):
    return None if isinstance(value, float) and not math.isfinite(value) else value


EXTRA_KEYS = ("report", "jit", "compile_s", "build_ratio_vs_100", "speedup_vs_no_jit", "target_rel_error",
              "meets_target", "passes", "mesh_error")


def _field(row, key, spec=""):
    value = row.get(key)
    return format(value, spec) if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


def _line(row):
    if row.get("report") == "model":
        target = "" if "meets_target" not in row else \
            f" (target <= {row['target_function_build_s']:g} s: {'met' if row['meets_target'] else 'MISSED'})"
        return (f"model {row['variant']:10s} nq={row['nq']} nm={row['nm']} {row['nodes']} nodes: residual "
                f"{row['residual_instructions']} instructions, {row['residual_per_node_us']:.1f} us/node; "
                f"Jacobian {row['jacobian_instructions']} instructions ({row['jacobian_nnz']} nnz), "
                f"{row['jacobian_per_node_us']:.1f} us/node; Lagrangian Hessian "
                f"{row['hessian_instructions']} instructions ({row['hessian_nnz']} nnz), "
                f"{row['hessian_per_node_us']:.1f} us/node; functions built in "
                f"{row['function_build_s']:.2f} s{target}"
                + (f", C compiled in {row['prepare_s']:.0f} s" if row["variant"].endswith("jit") else ""))
    text = (f"{_field(row, 'problem'):28s} {_field(row, 'scheme'):16s} {_field(row, 'intervals'):>5s} "
            f"J={_field(row, 'objective', '.7g'):12s} rel_err={_field(row, 'rel_error', '.2e'):9s} "
            f"{'ok  ' if row.get('success') else 'FAIL'} it={_field(row, 'iterations'):>4s} "
            f"wall={_field(row, 'wall_s', '.4f')}s build={_field(row, 'build_s', '.4f')}s")
    extras = {k: row[k] for k in EXTRA_KEYS if k in row}
    kind = "  (regression reference, not validation)" if row.get("validation") is False else ""
    return text + (f"  {extras}" if extras else "") + kind


@cli.command
def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="hermite_simpson and radau3, one mesh each")
    parser.add_argument("--json", metavar="PATH", help="write the rows as a JSON list to PATH")
    parser.add_argument("--suite", choices=("engine", "model", "all"), default="engine")
    args = parser.parse_args(argv)
    rows = run_suites(args.suite, args.quick)
    for row in rows:
        print(_line(row))
    if args.json:
        clean = [{k: _finite_or_none(v) for k, v in row.items()} for row in rows]
        write_atomic(args.json, json.dumps(clean, indent=1))
    failed = [r for r in rows if not r.get("success", True)]
    missed = [r for r in rows if r.get("meets_target") is False]
    if failed:
        print(f"{len(failed)} of {len(rows)} solves did not converge", file=sys.stderr)
    for row in missed:
        print(f"target missed: {_line(row)}", file=sys.stderr)
    return 1 if failed or missed else 0


if __name__ == "__main__":
    sys.exit(main())
