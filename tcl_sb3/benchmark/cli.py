"""``tcl bench``: the one-command benchmark (a subcommand of :mod:`tcl_sb3.cli`).

Examples::

    tcl bench                                   # the small default, every method
    tcl bench --methods tcl,expert --envs WallFollow --seeds 0,1
    tcl bench --full --envs TrayCarry --scenarios T-demo,L-demo --seeds 0
    tcl bench --full --backend ray --out runs/bench/full   # the Ray running here, else a new one
    tcl bench --full --backend ray --ray-address ray://head:10001
    tcl bench --report-only --out runs/bench/small
    tcl bench --pack --out runs/bench/full     # results/*.json -> results.jsonl.gz
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tcl_sb3.baselines.registry import METHODS

if TYPE_CHECKING:
    from tcl_sb3.benchmark.protocol import Protocol

logger = logging.getLogger(__name__)


def add_bench_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``bench`` subcommand to ``tcl``'s subparsers.

    Args:
        subparsers: The object returned by ``ArgumentParser.add_subparsers``.

    Returns:
        The ``bench`` parser.
    """
    p = subparsers.add_parser(
        "bench",
        help="benchmark every constraint-learning method (learn, transfer, evaluate, report)",
        description=(
            "Learn the constraint with each method in each env over several seeds, transfer "
            "it with the same SACLag to the test scenarios, evaluate with the paper's metrics "
            "and write the paper's tables and figures. Finished runs are kept in OUT/results "
            "and not rerun."
        ),
    )
    p.add_argument("--full", action="store_true", help="the paper's protocol (default: small)")
    p.add_argument(
        "--methods",
        help=f"comma-separated method names (default: every method, {','.join(METHODS)}; "
        "with --registry, its methods, then the references "
        f"{','.join(n for n, spec in METHODS.items() if spec.is_reference)})",
    )
    p.add_argument(
        "--envs", help="comma-separated envs: ids or short names, e.g. TrayCarry,WallFollow"
    )
    p.add_argument(
        "--scenarios",
        help="comma-separated test scenarios kept in each env (default: the protocol's), "
        "e.g. T-demo,L-demo for TrayCarry",
    )
    p.add_argument("--seeds", help="comma-separated seeds (default: the protocol's)")
    p.add_argument(
        "--mirror-demonstrations",
        action="store_true",
        help="add the demonstrations' mirror images (TrayCarry: left-right) to every "
        "method's and every transfer's data",
    )
    p.add_argument(
        "--backend",
        default="local",
        help="local (process pool) or ray (joins the Ray instance running here, the one "
        "ray.init() finds, else starts a local one)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="parallel jobs (local) or CPUs of the local Ray started for the run (default: "
        "the usable cores)",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="address of a Ray cluster, e.g. ray://head:10001 or auto; 'local' starts a "
        "separate local Ray (default: the running instance, else a local one)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="output folder (default: runs/bench/small or runs/bench/full); one run at a time "
        "uses it (a lock file)",
    )
    p.add_argument("--retry-failed", action="store_true", help="rerun jobs that failed before")
    p.add_argument(
        "--report-only", action="store_true", help="only rewrite the report from OUT/results"
    )
    p.add_argument(
        "--pack",
        action="store_true",
        help="pack OUT/results/*.json into OUT/results.jsonl.gz (one result per line) and "
        "remove the packed files; runs, resumes and reports read a packed folder alike",
    )
    p.add_argument(
        "--registry",
        default=None,
        help="'module:attribute' of a dict of method name -> entry point (default: the "
        "constraint learners of tcl_sb3.baselines.registry.METHODS)",
    )
    p.add_argument("--learn-timesteps", type=int, default=None, help="override the protocol's")
    p.add_argument("--transfer-timesteps", type=int, default=None, help="override the protocol's")
    p.add_argument(
        "--episodes", type=int, default=None, help="override the evaluation episodes per scenario"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=bench)
    return p


def _split(text: str | None) -> list[str] | None:
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    return items


def _env_ids(names: list[str], protocol: Protocol) -> list[str]:
    known = [e.env_id for e in protocol.envs]
    out = []
    for name in names:
        matches = [
            e for e in known if name in (e, e.split("/")[-1], e.split("/")[-1].split("-v")[0])
        ]
        if not matches:
            short = [e.split("/")[-1].split("-v")[0] for e in known]
            raise ValueError(f"unknown env {name!r} in --envs; choose from {short} (or {known}).")
        out.append(matches[0])
    return out


def _with_scenarios(protocol: Protocol, names: list[str], env_ids: list[str] | None) -> Protocol:
    """The protocol with each selected env's test scenarios narrowed to ``names``.

    Every selected env must keep at least one scenario, and every name must be a test
    scenario of some selected env, so that a typo cannot silently run nothing.
    """
    if not names:
        raise ValueError("--scenarios is empty.")
    selected = [e for e in protocol.envs if env_ids is None or e.env_id in env_ids]
    offered = {s for e in selected for s in e.scenarios}
    unknown = [n for n in names if n not in offered]
    if unknown:
        raise ValueError(
            f"unknown scenario(s) {unknown} in --scenarios; the selected envs test "
            f"{sorted(offered)} (narrow --envs to the env whose scenarios you name)."
        )
    envs = []
    for env in protocol.envs:
        if env in selected:
            kept = tuple(s for s in env.scenarios if s in names)
            if not kept:
                raise ValueError(
                    f"--scenarios keeps none of {env.env_id}'s test scenarios "
                    f"{list(env.scenarios)}; add one of them or leave the env out with --envs."
                )
            env = dataclasses.replace(env, scenarios=kept)
        envs.append(env)
    return dataclasses.replace(protocol, envs=tuple(envs))


def _seeds(text: str | None) -> list[int] | None:
    items = _split(text)
    if items is None:
        return None
    try:
        seeds = [int(s) for s in items]
    except ValueError:
        raise ValueError(f"--seeds must be comma-separated integers, got {text!r}.") from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds must list distinct integers, got {text!r}.")
    from tcl_sb3.common.checks import check_seed

    return [check_seed("--seeds", s) for s in seeds]


def _protocol(args: argparse.Namespace) -> Protocol:
    from tcl_sb3.benchmark.protocol import FULL, SMALL

    protocol = FULL if args.full else SMALL
    changes: dict[str, Any] = {}
    for option in ("learn_timesteps", "transfer_timesteps"):
        value = getattr(args, option)
        if value is not None:
            if value < 1:
                raise ValueError(f"--{option.replace('_', '-')} must be >= 1.")
            changes[option] = value
    if args.episodes is not None:
        if args.episodes < 1:
            raise ValueError("--episodes must be >= 1.")
        envs = tuple(dataclasses.replace(e, episodes=args.episodes) for e in protocol.envs)
        changes["envs"] = envs
    if args.mirror_demonstrations:
        changes["mirror_demonstrations"] = True
    return dataclasses.replace(protocol, **changes) if changes else protocol


def bench(args: argparse.Namespace, registry: Any = None) -> int:
    """Run ``tcl bench`` (see :func:`add_bench_parser`).

    Args:
        args: The parsed arguments.
        registry: A registry replacing the default (for tests and embedding).

    Returns:
        0 when every job succeeded, 1 when some failed, 130 when interrupted (Ctrl-C or
        SIGTERM; finished jobs are kept).

    Raises:
        UsageError: On a user error (a bad option, an output folder that cannot be written or
            that another run is using, a Ray cluster that does not answer), before any job
            runs.
    """
    from tcl_sb3.common.cli import UsageError, check_output_folder

    _configure_logging()
    protocol_name = "full" if args.full else "small"
    out = check_output_folder(args.out or Path("runs") / "bench" / protocol_name)
    try:
        if args.pack:
            return _pack(out, report=args.report_only)
        if args.report_only:
            from tcl_sb3.benchmark.report import write_report

            paths = write_report(out)
            _echo(f"wrote {paths['report']} and {len(paths) - 1} more files in {out}")
            return 0
        from tcl_sb3.benchmark.backends import make_backend
        from tcl_sb3.benchmark.methods import default_registry, load_registry

        if args.workers is not None and args.workers < 1:
            raise ValueError("--workers must be >= 1.")
        protocol = _protocol(args)
        if registry is None:
            registry = load_registry(args.registry) if args.registry else default_registry()
        backend = make_backend(args.backend, workers=args.workers, ray_address=args.ray_address)
        env_ids = _env_ids(_split(args.envs) or [], protocol) if args.envs else None
        if args.scenarios is not None:
            protocol = _with_scenarios(protocol, _split(args.scenarios) or [], env_ids)
        methods = _split(args.methods)
        if methods is not None and not methods:
            raise ValueError("--methods is empty.")
        seeds = _seeds(args.seeds)
        if backend.name == "ray":
            from tcl_sb3.benchmark.backends import import_ray

            import_ray()  # fail before planning, with the install command
        from tcl_sb3.benchmark.jobs import plan_jobs
        from tcl_sb3.benchmark.runner import default_methods

        # unknown methods, scenarios and seeds fail here, before anything is written
        plan_jobs(
            protocol,
            default_methods(registry) if methods is None else methods,
            registry,
            env_ids=env_ids,
            seeds=seeds,
        )
    except FileNotFoundError as exc:
        raise UsageError(f"{exc} Run the benchmark first (without --report-only).") from exc
    except (ValueError, ImportError) as exc:
        raise UsageError(str(exc)) from exc

    from tcl_sb3.benchmark.backends import RayUnavailable
    from tcl_sb3.benchmark.runner import run_benchmark
    from tcl_sb3.benchmark.store import FolderInUse

    # SIGTERM (kill, a batch scheduler) stops like Ctrl-C: workers stopped, results kept
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        run = run_benchmark(
            protocol,
            out,
            methods=methods,
            registry=registry,
            env_ids=env_ids,
            seeds=seeds,
            backend=backend,
            retry_failed=args.retry_failed,
            progress=not args.no_progress,
        )
    except FolderInUse as exc:
        raise UsageError(f"--out: {exc}") from exc
    except RayUnavailable as exc:  # the cluster named by --ray-address or RAY_ADDRESS
        raise UsageError(str(exc)) from exc
    except KeyboardInterrupt:
        done = len(list((out / "results").glob("*.json")))
        _echo(
            f"interrupted; {done} finished jobs are kept in {out / 'results'}: run the same "
            "command again to resume"
        )
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    _echo(
        f"{protocol.name} benchmark: {len(run.jobs)} jobs, {len(run.skipped)} already done, "
        f"{len(run.succeeded)} ran ok, {len(run.failed)} failed, in {run.wall_clock_s:.1f} s"
    )
    if run.report:
        _echo(f"report: {run.report['report']}")
    if run.failed or run.previously_failed:
        names = [*run.failed, *run.previously_failed]
        _echo(
            f"failed: {', '.join(names)} (tracebacks in {out / 'results'}; --retry-failed reruns)"
        )
        return 1
    return 0


def _pack(out: Path, *, report: bool) -> int:
    """``--pack`` (then ``--report-only``), under the folder's lock."""
    from tcl_sb3.benchmark.store import FolderInUse, ResultStore, write_pack

    if not out.is_dir():
        raise FileNotFoundError(f"No benchmark results in {out}.")
    try:
        with ResultStore(out).lock():
            path = write_pack(out)
            _echo(f"wrote {path}")
            if report:
                from tcl_sb3.benchmark.report import write_report

                paths = write_report(out)
                _echo(f"wrote {paths['report']} and {len(paths) - 1} more files in {out}")
    except FolderInUse as exc:
        raise ValueError(f"--out: {exc}") from exc
    return 0


def main(argv: Sequence[str] | None = None, registry: Any = None) -> int:
    """``tcl bench`` alone, e.g. from tests: ``main(["--methods", "tcl"], registry=...)``.

    Args:
        argv: The arguments after ``bench``.
        registry: A registry replacing the default.

    Returns:
        The exit status (2 on a user error, printed as ``error: ...``).
    """
    from tcl_sb3.common.cli import Parser, UsageError, usage_error_exit

    parser = Parser(prog="tcl")
    add_bench_parser(parser.add_subparsers(dest="command", required=True))
    try:
        args = parser.parse_args(["bench", *(argv or [])])
    except SystemExit as exc:  # --help (0), or an option argparse rejects (2, printed)
        return exc.code if isinstance(exc.code, int) else 0
    try:
        return bench(args, registry=registry)
    except UsageError as exc:
        return usage_error_exit(exc)


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def _configure_logging() -> None:
    root = logging.getLogger("tcl_sb3.benchmark")
    if not root.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s", "%H:%M:%S"))
        root.addHandler(handler)
        root.setLevel(logging.INFO)
        root.propagate = False


def _echo(text: str) -> None:
    sys.stdout.write(text + "\n")


__all__ = ["add_bench_parser", "bench", "main"]
