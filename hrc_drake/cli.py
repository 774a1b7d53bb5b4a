"""The ``hrc-drake`` command: one subcommand per job.

Each subcommand lives in its own module, which provides
``add_arguments(parser)`` and ``main(args) -> int``. Modules are imported only
when their subcommand runs, so ``hrc-drake --help`` is instant.
"""

import argparse
import importlib
import sys

SUBCOMMANDS = {
    "simulate": (
        "hrc_drake.simulation",
        "Run a case-study scenario; write the log, the Fig. 9 plots and an HTML replay.",
    ),
    "compare": (
        "hrc_drake.compare",
        "Every scenario under every speed law (occupancy, ssm, zone, none): table and plots.",
    ),
    "campaign": (
        "hrc_drake.campaign.command",
        "Thousands of randomized workers per cell under each law, on Dask: report, worst draws.",
    ),
    "demo": (
        "hrc_drake.demo",
        "Play the pick-and-place path in Meshcat under a constant or scripted speed scaling.",
    ),
    "run": (
        "hrc_drake.runner",
        "The real-time runner: live skeletons in, speed override out to an IRC5.",
    ),
    "loopback": (
        "hrc_drake.loopback",
        "A whole cell on this machine: simulated IRC5, runner and a recorded worker over UDP.",
    ),
    "rates": (
        "hrc_drake.tracking.motion_rates",
        "How fast recorded people moved (keypoint clips), against the human model's limits.",
    ),
    "irc5-sim": (
        "hrc_drake.irc5.simulated",
        "Serve a simulated IRC5 controller on a TCP port (for loopback tests and demos).",
    ),
}

REALTIME = ("run", "loopback")
"""The subcommands that run against the wall clock: one BLAS/OpenMP thread
(``hrc_drake.realtime.pin_threads``)."""


def _overview() -> str:
    lines = ["usage: hrc-drake <command> [options]", "", "commands:"]
    for name, (_, summary) in SUBCOMMANDS.items():
        lines.append(f"  {name:<10} {summary}")
    lines += ["", "Run 'hrc-drake <command> --help' for a command's options."]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_overview())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in SUBCOMMANDS:
        print(f"hrc-drake: unknown command {name!r}\n\n{_overview()}", file=sys.stderr)
        return 2
    module_name, summary = SUBCOMMANDS[name]
    if name in REALTIME:
        from hrc_drake.realtime import pin_threads

        pin_threads()  # before numpy loads: the BLAS reads its thread count once
    module = importlib.import_module(module_name)
    parser = argparse.ArgumentParser(prog=f"hrc-drake {name}", description=summary)
    module.add_arguments(parser)
    return int(module.main(parser.parse_args(rest)) or 0)


if __name__ == "__main__":
    sys.exit(main())
