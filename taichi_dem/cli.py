"""Shared command-line plumbing: spec loading with --set, clean errors (exit code 2)."""

import argparse
import contextlib
import os
import sys

from .spec import SpecError, load_spec

EXIT_BAD_INPUT = 2


def add_spec_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="run spec (JSON, see registry/)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a spec field by dotted path, e.g. material.restitution=0.7")


def load_or_exit(args, model=None):
    """Load the spec of ``args``; on a bad spec print one message and exit with code 2."""
    try:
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
