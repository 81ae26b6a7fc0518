"""The `screwdoe` command line.

Each subcommand lives in its own module under `studies.commands` and exposes `NAME`, `HELP`,
`add_arguments(parser)` and `run(args) -> int`. Bad input of any kind (a refused value, a file
that cannot be read or written) ends with exit status 2 and one line on stderr; results go to
stdout, diagnostics through `logging` (`-v` / `-q`).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import signal
import sys

COMMAND_MODULES = (
    "geometry",
    "simulate",
    "design",
    "fit",
    "optimize",
    "run",
    "convergence",
    "calibrate",
    "report",
    "export",
    "status",
    "export_results",
)

log = logging.getLogger("screwdoe")


class UsageError(Exception):
    """Bad command-line input: printed as one line, exit status 2."""


class _OneLineParser(argparse.ArgumentParser):
    """argparse that reports a usage error as a single line and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise UsageError(f"{self.prog}: {message}")


def _available_commands():
    commands = []
    for module_name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"screwdoe.studies.commands.{module_name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"screwdoe.studies.commands.{module_name}":
                continue  # not built yet
            raise
        commands.append(module)
    return commands


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with one subparser per available command."""
    parser = _OneLineParser(
        prog="screwdoe",
        description="Design of experiments and surrogate optimisation for screw conveyors.",
    )
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-v", "--verbose", action="count", default=0, help="more diagnostics")
    verbosity.add_argument("-q", "--quiet", action="store_true", help="errors only")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)
    for module in _available_commands():
        command = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(command)
        command.set_defaults(_run=module.run)
    return parser


def _configure_logging(verbose: int, quiet: bool) -> None:
    level = (
        logging.ERROR
        if quiet
        else (logging.DEBUG if verbose > 1 else logging.INFO if verbose == 1 else logging.WARNING)
    )
    logging.basicConfig(
        level=level, format="screwdoe: %(levelname)s: %(message)s", stream=sys.stderr, force=True
    )


class Terminated(KeyboardInterrupt):
    """SIGTERM (a scheduler's or `kill`'s stop) taken as an interrupt, so that a run stops its
    workers and keeps its finished points exactly as after Ctrl-C."""


def _raise_terminated(signum, frame):
    raise Terminated(f"signal {signum}")


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """While the command runs, SIGTERM raises `Terminated` in the main thread (elsewhere, or
    where signals cannot be set, nothing changes); the previous handler is restored after."""
    try:
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `screwdoe` console script; returns the exit status (2 for refused
    input, 1 for a simulation that failed, 130 after an interrupt, 143 after SIGTERM)."""
    with _sigterm_as_interrupt():
        return _main(argv)


def _main(argv: list[str] | None) -> int:
    try:
        from screwdoe.studies._installation import broken_packages

        problems = broken_packages()
        if problems:
            raise UsageError(problems[0])
        parser = build_parser()
        args = parser.parse_args(argv)
        _configure_logging(args.verbose, args.quiet)
        if args.command is None:
            parser.print_help()
            return 2
        return int(args._run(args) or 0)
    except (UsageError, ValueError, OSError) as exc:
        print(f"screwdoe: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print("screwdoe: interrupted; finished work is kept", file=sys.stderr)
        return 143 if isinstance(exc, Terminated) else 130
    except Exception as exc:
        if not _is_simulation_failure(exc):
            raise
        print(f"screwdoe: simulation failed: {_one_line(exc)}", file=sys.stderr)
        return 1


def _is_simulation_failure(exc: BaseException) -> bool:
    """Whether `exc` is the engine's SimulationError (a run that cannot go on: a jam, an
    overlap past its limit). Looked up only if the engine was imported: the CLI's other
    commands do not load it."""
    module = sys.modules.get("screwdoe.solver._simulation")
    error = getattr(module, "SimulationError", None)
    return error is not None and isinstance(exc, error)


def _one_line(exc: BaseException) -> str:
    """The message of a refused input or a file that cannot be read or written, on one line."""
    if isinstance(exc, FileNotFoundError) and exc.filename:
        return f"file not found: {exc.filename}"
    if isinstance(exc, OSError) and not isinstance(exc, FileNotFoundError) and exc.filename:
        return f"{exc.strerror or type(exc).__name__}: {exc.filename}"
    text = str(exc)
    return text.splitlines()[0] if text else type(exc).__name__


if __name__ == "__main__":
    sys.exit(main())
