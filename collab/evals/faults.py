"""`collab eval faults [--json]`: every kind of fault, each in its own short simulated session.

The cases and what each must show are in collab/evals/fault_cases.py; the kinds are the
catalogue of collab/faults.py (docs/faults.md). The exit code is 1 when any case fails.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collab.evals.fault_cases import CaseResult

NAME = "faults"
HELP = "every kind of fault: detected in time, fault mode, a jerk-limited stop, recovery"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--case",
        action="append",
        metavar="NAME",
        help="run only this case (e.g. depth-nan; repeatable); default: every case",
    )
    parser.add_argument("--json", action="store_true", help="print the results as JSON")


def run(args: argparse.Namespace) -> int:
    from collab.evals.fault_cases import case_name, run_case
    from collab.faults import FAULTS
    from perception.errors import CollabError

    names = [case_name(f) for f in FAULTS]
    unknown = sorted(set(args.case or ()) - set(names))
    if unknown:
        raise CollabError(f"no fault case {', '.join(unknown)}; cases: {', '.join(names)}")
    chosen = [f for f in FAULTS if not args.case or case_name(f) in args.case]
    results = []
    for fault in chosen:
        result = run_case(fault)
        results.append(result)
        if not args.json:
            print(_row(result), flush=True)
        else:
            print(f"{result.name}: {'pass' if result.passed else 'FAIL'}", file=sys.stderr)
    passed = sum(r.passed for r in results)
    failed = len(results) - passed
    if args.json:
        cases = [r.to_json_dict() for r in results]
        print(json.dumps({"cases": cases, "passed": passed, "failed": failed}, indent=2))
    else:
        print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


def _row(result: CaseResult) -> str:
    after = "-" if result.detected_after_ms is None else f"{result.detected_after_ms:.0f} ms"
    verdict = "pass" if result.passed else "FAIL"
    return f"{result.name:<20} {verdict:<5} {after:>7}  {result.detail}"
