"""Shared command-line plumbing: parsers with --version, examples and exit codes; spec
loading with --set; clean errors (exit code 2)."""

import argparse
import contextlib
import os
import sys
import textwrap

from .. import __version__
from ..model.spec import SpecError, load_spec
from .catalog import resolve

EXIT_BAD_INPUT = 2
DISPATCHER = "taichi-dem"
_via_dispatcher = False  # set by taichi_dem.apps.main: the commands then call themselves "taichi-dem <command>"


def prog(module: str, command: str) -> str:
    """How the user called a command: ``taichi-dem run`` or ``python -m taichi_dem.run``."""
    return f"{DISPATCHER} {command}" if _via_dispatcher else f"python -m {module}"


def version_text() -> str:
    return f"taichi_dem {__version__}"


def make_parser(module: str, command: str, description: str, examples: list[tuple[str, str]],
                exit_codes: list[tuple[int, str]]) -> argparse.ArgumentParser:
    """An argparse parser with --version and an epilog listing examples (arguments after the
    command name, and what they do) and the exit codes."""
    name = prog(module, command)
    lines = ["examples:"]
    for args, what in examples:
        lines += [f"  {name} {args}".rstrip(), textwrap.fill(what, 88, initial_indent=" " * 6,
                                                              subsequent_indent=" " * 6)]
    lines += ["", "exit codes:"] + [textwrap.fill(meaning, 88, initial_indent=f"  {code}  ", subsequent_indent=" " * 5)
                                    for code, meaning in exit_codes]
    parser = argparse.ArgumentParser(prog=name, description=description, epilog="\n".join(lines),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=version_text(),
                        help="print the version of taichi_dem and exit")
    return parser


def add_spec_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="run spec: a JSON file, or the name of a registry entry "
                                     "(`taichi-dem registry list`)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a spec field by dotted path, e.g. material.restitution=0.7")


def load_or_exit(args, model=None):
    """Load the spec of ``args`` (a file, or a registry entry's name: catalog.resolve); on a bad
    spec print one message and exit with code 2."""
    try:
        args.spec = str(resolve(args.spec))
        return load_spec(args.spec, args.overrides, **({"model": model} if model else {}))
    except SpecError as err:
        fail(str(err))


def fail(message: str, code: int = EXIT_BAD_INPUT):
    print(f"error: {message}", file=sys.stderr)
    sys.exit(code)


@contextlib.contextmanager
def stdout_to_stderr():
    """Send everything written to file descriptor 1 (Taichi's banners included) to stderr."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
