"""The ``companion`` command and its subcommands.

Each subcommand lives in its own module, imported only when used, which
exposes ``add_arguments(parser)`` and ``main(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

from companion.config import ConfigError, activate, find_user_config

#: subcommand -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "sitl": ("sitl.cli", "run the bundled SITL boat (speaks MAVLink like ArduPilot Rover)"),
    "run": ("companion.run_cli", "run the companion against an autopilot"),
    "identify": ("companion.identification.cli", "identify the 2DOF vessel model from step experiments"),
    "control-test": ("companion.control_test", "run the Paper B/E controller comparison on the SITL boat"),
    "scenario": ("companion.scenario.cli", "run encounter scenarios in lock-step"),
    "campaign": ("companion.campaign.cli", "verification campaigns: sweeps x seeds x configurations on a process "
                                           "pool or Dask, a resumable store, reports"),
    "bench": ("companion.bench.cli", "run the speed benchmarks and write reports"),
    "demo": ("companion.demo", "SITL + companion on the default scenario, with a report"),
    "replay": ("companion.replay", "re-run the autonomy on a recorded tlog + decision log and show where its "
                                   "decisions differ"),
    "check-config": ("companion.check_config", "validate the effective configuration and show where each value "
                                               "came from"),
    "install-service": ("companion.install_service", "install the hardened systemd unit(s) for this installation"),
}

#: commands that take the user config from their own --config (the others: $COMPANION_CONFIG, /etc/companion/)
_OWN_USER_CONFIG = ("run", "check-config")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported (start-up stays fast)."""
    parser = argparse.ArgumentParser(prog="companion", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module_name, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name != command:
            continue
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as exc:
            if exc.name and module_name.startswith(exc.name):
                p.set_defaults(_unavailable=f"'{name}' is not built yet ({module_name})")
                continue
            raise
        module.add_arguments(p)
        p.set_defaults(_main=module.main)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command)
    args = parser.parse_args(argv)
    from companion.logs import configure

    configure(logging.DEBUG if args.verbose > 1 else logging.INFO if args.verbose else logging.WARNING)
    if args.command is None:
        parser.print_help()
        return 2
    if getattr(args, "_unavailable", None):
        print(f"companion: {args._unavailable}", file=sys.stderr)
        return 2
    try:
        if args.command not in _OWN_USER_CONFIG:
            activate(find_user_config())
        return int(args._main(args) or 0)
    except ConfigError as exc:
        print(f"companion: config error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
