"""``python -m dostudy design CONFIG.toml [--out DIR] [--quiet]``: design a DO for your own plant.

Only the argument parsing lives here; the run is :func:`dostudy.app.run.run_design` (exit codes
0 success, 1 design failure, 2 configuration error; see the README section "Design your own plant").
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    """Parse the command line and run the sub-command; returns the exit code."""
    parser = argparse.ArgumentParser(prog="python -m dostudy", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("design", help="design Q, the compensator, the DO and check the loop from a TOML file")
    d.add_argument("config", help="the design configuration (TOML), e.g. data/design_hdd_paper.toml")
    d.add_argument("--out", default=None, help="output folder (default: [output].directory of the config)")
    d.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    args = parser.parse_args(argv)
    from .app.run import run_design  # after parsing: --help stays fast

    return run_design(args.config, args.out, quiet=args.quiet)


if __name__ == "__main__":
    sys.exit(main())
