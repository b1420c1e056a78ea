"""The ``qpcoord`` command line: ``validate``, ``schema``, ``solve``, ``batch``, ``generate``
and ``view``.

Exit codes: 0 ran, 2 invalid input (one line naming file, field and reason), 1 internal failure.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Sequence
from typing import Any

from qpcoord.errors import ScenarioError, UnsupportedError
from qpcoord.robots.catalog import CATALOG
from qpcoord.scenario.generate import FAMILIES
from qpcoord.updates.registry import UPDATES

EXIT_OK, EXIT_FAILURE, EXIT_INVALID = 0, 1, 2


def _updates(text: str) -> list[str]:
    names = [u.strip() for u in text.split(",") if u.strip()]
    bad = [u for u in names if u not in UPDATES]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown update {','.join(bad) or text!r} (known: {', '.join(UPDATES)})"
        )
    return names


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="qpcoord", description=__doc__.splitlines()[0] if __doc__ else None
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("validate", help="check scenario files; exit 0 valid, 2 invalid")
    p.add_argument("files", nargs="+")

    sub.add_parser("schema", help="print the JSON Schema of scenario files")

    p = sub.add_parser("solve", help="solve scenario files and write their results")
    p.add_argument("files", nargs="+")
    p.add_argument("--update", choices=UPDATES, help="chord update (default: each scenario's)")
    p.add_argument("--out", default="out", help="output folder (default: out)")
    p.add_argument("--plot", action="store_true", help="write paths.png")
    p.add_argument("--animate", action="store_true", help="write motion.gif")
    p.add_argument("--html", action="store_true", help="write view.html, the run's page")

    p = sub.add_parser("generate", help="write generated scenario files of a family")
    p.add_argument("family", choices=FAMILIES)
    p.add_argument("--robots", type=_positive_int, required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--model", choices=sorted(CATALOG), help="one model for all (default: mixed)")
    ranks = p.add_mutually_exclusive_group()
    ranks.add_argument("--same-priority", action="store_true", help="all priority 1")
    ranks.add_argument(
        "--auto-priority", action="store_true", help="all priority auto (longest path first)"
    )
    p.add_argument(
        "--posts", type=_non_negative_int, default=0, help="round posts to add (default: 0)"
    )
    p.add_argument("--racks", metavar="CxR", help="warehouse: rack columns x rows (default: 3x4)")
    p.add_argument(
        "--aisle", type=_positive_float, metavar="M", help="warehouse: aisle width (default: 1.6)"
    )

    p = sub.add_parser("batch", help="solve every scenario under PATHS and write the tables")
    p.add_argument("paths", nargs="+")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--update", type=_updates, help="comma-separated updates, e.g. force,qp")
    p.add_argument("--animate", action="store_true", help="also write motion.gif per run")
    p.add_argument("--html", action="store_true", help="also write view.html per run")
    p.add_argument("--workers", type=_positive_int, help="local worker processes (default: cores)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="submit to this Dask scheduler")
    where.add_argument(
        "--dask-local", type=_positive_int, metavar="N", help="start a Dask LocalCluster"
    )
    p.add_argument(
        "--timeout", type=_positive_float, metavar="S", help="wall-clock limit per run (s)"
    )
    p.add_argument("--resume", action="store_true", help="skip runs OUT already holds complete")

    p = sub.add_parser("view", help="write a run folder's page: one self-contained HTML file")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder, OUT/<scenario>/<update>")
    p.add_argument("--out", metavar="FILE.html", help="where (default: RUN_DIR/view.html)")
    return parser


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {value}")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _warehouse_options(args: argparse.Namespace) -> dict[str, Any]:
    """The warehouse options given on the command line (none: the family's defaults)."""
    given = {"racks": args.racks, "aisle": args.aisle}
    return {k: v for k, v in given.items() if v is not None}


def _validate(files: Sequence[str]) -> int:
    from qpcoord.scenario import load_scenario

    code = EXIT_OK
    for f in files:
        try:
            load_scenario(f)
            print(f"ok: {f}")
        except ScenarioError as err:
            print(f"error: {err}", file=sys.stderr)
            code = EXIT_INVALID
    return code


def _run(args: argparse.Namespace) -> int:
    from qpcoord.batch.batch import collect_files, run_batch

    updates = [args.update] if args.update else None
    outcome = run_batch(collect_files(args.files), args.out, updates, plot=args.plot,
                        animate=args.animate, html=args.html, each_run=True)  # fmt: skip
    return outcome.exit_code


def _batch(args: argparse.Namespace) -> int:
    from qpcoord.batch.batch import collect_files, make_executor, run_batch

    files = collect_files(args.paths)
    executor = make_executor(args.workers, args.scheduler, args.dask_local)
    try:
        outcome = run_batch(
            files, args.out, args.update, animate=args.animate, html=args.html, executor=executor,
            timeout_s=args.timeout, resume=args.resume,
        )  # fmt: skip
    finally:
        executor.close()
    return outcome.exit_code


def _interrupt(signum: int, frame: object) -> None:
    """SIGTERM stops a command as Ctrl-C does: workers ended, complete folders kept."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        return _main(args)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(args: argparse.Namespace) -> int:
    try:
        if args.command == "validate":
            return _validate(args.files)
        if args.command == "schema":
            from qpcoord.scenario import Scenario

            print(json.dumps(Scenario.model_json_schema(), indent=2))
            return EXIT_OK
        if args.command == "solve":
            return _run(args)
        if args.command == "view":
            from qpcoord.output.files import write_view

            print(write_view(args.run_dir, args.out))
            return EXIT_OK
        if args.command == "batch":
            return _batch(args)
        if args.command == "generate":
            from qpcoord.scenario.generate import write

            try:
                path = write(
                    args.family,
                    args.robots,
                    args.seed,
                    args.out,
                    model=args.model,
                    same_priority=args.same_priority,
                    auto_priority=args.auto_priority,
                    posts=args.posts,
                    **_warehouse_options(args),
                )
            except ValueError as err:  # a family that has no room for what was asked
                print(f"error: {args.family} --robots {args.robots}: {err}", file=sys.stderr)
                return EXIT_INVALID
            print(path)
            return EXIT_OK
    except (ScenarioError, UnsupportedError) as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_INVALID
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        print(f"internal error: {type(err).__name__}: {err}", file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
