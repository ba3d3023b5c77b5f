"""Thin command-line interface: ``kiriskin SUBCOMMAND ...``.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds a parser whose ``func(args) -> int`` runs it.
Modules are discovered, so a new subcommand is a new file.

Nothing but one line reaches the user when a run fails (``--debug`` re-raises instead,
with the full traceback). Exit codes:

* 0: success;
* 2: bad input or environment: an error of the package
  (:class:`kiriskin.errors.KiriskinError`), a file that cannot be read or written,
  a wrong command line (argparse);
* 1: an unexpected internal error (a bug: the message says so and how to get the
  traceback);
* 130: interrupted (Ctrl-C).

``kiriskin`` alone prints the help on stdout and exits 0. ``-v``/``--verbose``,
``-q``/``--quiet`` (no progress bars) and ``--wait`` (queue behind another run writing the
same output instead of refusing, :func:`kiriskin.fileio.target_lock`) work before and after
the subcommand.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
from typing import Sequence

from kiriskin import __version__
from kiriskin.errors import KiriskinError


def _subcommand_modules():
    pkg = sys.modules[__name__]
    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
        if info.name.startswith("_"):
            continue
        yield importlib.import_module(f"{__name__}.{info.name}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="kiriskin",
        description="Kirigami metamaterial skins with pop-up folding hinges.",
        allow_abbrev=False,  # "--m" of a subcommand must not be read as an abbreviated --max-*
    )
    parser.add_argument("--version", action="version", version=f"kiriskin {__version__}")
    _global_flags(parser, False)
    parser.add_argument("--debug", action="store_true",
                        help="let errors propagate with their Python traceback (for bug reports)")
    from kiriskin import limits

    for name in limits.NAMES:
        parser.add_argument(f"--max-{name}", type=_positive_int, default=None, metavar="N",
                            help=f"size limit of this run: {name} (default {getattr(limits.Limits(), name):.0e}; "
                                 f"env KIRISKIN_MAX_{name.upper()})")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _subcommand_modules():
        module.register(sub)
    from kiriskin.cli._checks import add_force_flags

    add_force_flags(sub)
    _after_subcommands(sub)
    return parser


def _after_subcommands(sub) -> None:
    """The global flags after every (nested) subcommand too; they must not reset the global ones."""
    for p in sub.choices.values():
        _global_flags(p, argparse.SUPPRESS)
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                _after_subcommands(action)


def _global_flags(p: argparse.ArgumentParser, default) -> None:
    have = {o for a in p._actions for o in a.option_strings}
    if "-v" not in have and "--verbose" not in have:
        p.add_argument("-v", "--verbose", action="store_true", default=default, help="log progress to stderr")
    if "-q" not in have and "--quiet" not in have:
        p.add_argument("-q", "--quiet", action="store_true", default=default,
                       help="no progress bars (they are shown only on a terminal anyway)")
    if "--wait" not in have:
        p.add_argument("--wait", action="store_true", default=default,
                       help="if another kiriskin run is writing one of this run's outputs, wait for it "
                            "(default: refuse at once)")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()  # asking for nothing is asking for help: stdout, success
        return 0
    if args.debug:
        return _run(args, parser)
    try:
        return _run(args, parser)
    except KiriskinError as exc:
        _error(args.command, exc)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: files being written stay under their temporary/.partial names
        print(f"kiriskin {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into head & co.: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:
        _error(args.command, _os_message(exc))
        return 2
    except MemoryError:
        _error(args.command, "out of memory; use a smaller size (fewer points, cells or rows)")
        return 2
    except UnicodeError as exc:
        _error(args.command, f"cannot decode the input ({exc})")
        return 2
    except Exception as exc:  # noqa: BLE001 - the catch-all: one line, never a traceback
        _error(args.command, f"internal error {type(exc).__name__}: {exc} "
                             "(a bug in kiriskin; run with --debug for the traceback)")
        return 1


def _run(args, parser) -> int:
    """Check the arguments and sizes (nothing computed or written yet), then run the subcommand."""
    from kiriskin import limits
    from kiriskin.cli._checks import check_args, check_plausible, check_sizes

    check_args(args.command, args, parser)
    from kiriskin.fileio import waiting_for_locks

    with limits.override(**{n: getattr(args, f"max_{n}") for n in limits.NAMES}), \
            waiting_for_locks(bool(getattr(args, "wait", False))):
        check_sizes(args.command, args)
        check_plausible(args.command, args)
        return int(args.func(args) or 0)


def _positive_int(text: str) -> int:
    try:
        v = int(float(text))
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"must satisfy an integer >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must satisfy an integer >= 1, got {text!r}")
    return v


def _one_line(text) -> str:
    """Collapse a message to one line (library messages may span several)."""
    return " ".join(str(text).split()) or "(no message)"


def _error(command: str, message) -> None:
    print(f"kiriskin {command}: error: {_one_line(message)}", file=sys.stderr)


def _os_message(exc: OSError) -> str:
    """``strerror: filename`` of an OS error (the target named, not a temp file)."""
    what = exc.strerror or str(exc)
    names = [n for n in (exc.filename, exc.filename2) if n]
    return f"{what}: {' -> '.join(str(n) for n in names)}" if names else what


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
