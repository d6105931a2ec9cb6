"""``imupipe``: argparse, one pipeline call per subcommand, no science.

Heavy libraries are imported inside the commands, so ``imupipe --help`` answers at once. Exit codes: 0 success,
2 bad input or impossible request (:class:`imupipe.errors.ImupipeError`: one line on stderr, no traceback),
1 an internal error (a bug: traceback on stderr), 130 interrupted (Ctrl-C or SIGTERM: one line).
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

STAGES = "ingest, fusion, angles, motion, vhc, model, control, simulation, interaction, report"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="imupipe",
        description="From raw Xsens IMU recordings of sit-to-stand to a simulated, exportable exoskeleton controller.",
        epilog=(
            f"Pipeline stages, in order: {STAGES}. "
            "Exit codes: 0 ok, 2 bad input, 1 internal error, 130 interrupted (Ctrl-C, SIGTERM)."
        ),
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    d = sub.add_parser("demo", help="run the whole pipeline on the bundled dataset with configs/demo.toml")
    d.add_argument("-o", "--out", default="results/demo", help="result folder (default results/demo)")
    d.add_argument("--force", action="store_true", help="ignore the stage cache")

    r = sub.add_parser("run", help="run the pipeline from a TOML config")
    r.add_argument("config", help="config file (TOML); see `imupipe config init`")
    r.add_argument("-o", "--out", help="result folder (default results/<config name>)")
    _add_set(r)
    r.add_argument("--stop-after", metavar="STAGE", help=f"stop after this stage ({STAGES})")
    r.add_argument("--force", action="store_true", help="rerun every stage, ignoring the cache")

    b = sub.add_parser("batch", help="run many configs: one result folder each plus batch_summary.json")
    b.add_argument("configs", nargs="+", metavar="CONFIG")
    b.add_argument("-o", "--out", required=True, help="folder for the per-run result folders")
    b.add_argument("-j", "--jobs", type=int, default=1, help="local worker processes (default 1)")
    b.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://host:8786) or 'local'"
    )
    b.add_argument("--continue-on-error", action="store_true", help="record failures and go on")
    _add_set(b)
    b.add_argument("--stop-after", metavar="STAGE", help="stop every run after this stage")
    b.add_argument("--force", action="store_true", help="ignore the stage caches")

    i = sub.add_parser(
        "ingest",
        help="read an export, a trial folder, an .mvnx or a Motion-BIDS recording and say what was found",
    )
    i.add_argument("path")
    i.add_argument("--rate", type=float, metavar="HZ", help="sample rate when the files do not state it")
    i.add_argument("--json", action="store_true", help="print the summary as JSON")
    i.add_argument("-o", "--out", help="write the synchronised streams into this folder")

    s = sub.add_parser("synth", help="write a synthetic trial (MT Manager exports + ground truth)")
    s.add_argument("-o", "--out", help="folder to write (required unless --list-presets)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--preset", metavar="NAME", help="a named scenario (see --list-presets); flags add to it")
    s.add_argument("--list-presets", action="store_true", help="print the preset names and exit")
    s.add_argument(
        "--protocol", metavar="NAME", help="standard, continuous, 5xSTS or 30s_chair_stand (with its timing)"
    )
    s.add_argument(
        "--strategy",
        metavar="NAMES",
        help="comma-separated: one arm strategy (arms_along_trunk, arms_crossed, arms_forward, hands_on_thighs, "
        "armrests) and/or one rise strategy (standard, momentum, quasi_static)",
    )
    s.add_argument(
        "--start",
        choices=("standing", "seated"),
        help="posture at the start of the trial (default standing; seated for 5xSTS and 30s_chair_stand)",
    )
    s.add_argument("--side", choices=("right", "left"), help="body side of the sensors (default right)")
    s.add_argument(
        "--sensors", metavar="SEGMENTS", help="comma-separated segments with a sensor (default all)"
    )
    s.add_argument(
        "--mount",
        metavar="SPEC",
        help="segment=face[:upside_down],... e.g. trunk=sternum,thigh=anterior:upside_down "
        "(faces: anterior, posterior, lateral, medial; trunk: sternum, lower_back)",
    )
    s.add_argument(
        "--mode", choices=("9axis", "6axis"), help="6axis: no magnetometer columns (default 9axis)"
    )
    s.add_argument("--rate", type=float, metavar="HZ", help="sample rate (default 100)")
    s.add_argument(
        "--overshoot", type=float, metavar="SCALE", help="landing overshoot of every sit-down (1 = 2 cm)"
    )
    s.add_argument("--height", type=float, metavar="M", help="body height [m] (default 1.75)")
    s.add_argument(
        "--speed", type=float, metavar="FACTOR", help="pace factor on every transition (default 1)"
    )

    c = sub.add_parser("control", help="the control chain alone: model + VHC + orbit + LQR weights")
    c.add_argument("spec", metavar="SPEC.toml")
    c.add_argument("-o", "--out", default="results/control", help="result folder (default results/control)")

    v = sub.add_parser("view", help="open a run's recording in the rerun viewer")
    v.add_argument("target", metavar="DIR_OR_RRD")
    v.add_argument("--save-only", action="store_true", help="only check the recording (headless)")

    cfg = sub.add_parser("config", help="config template, resolved view, validation")
    csub = cfg.add_subparsers(dest="config_command", required=True, metavar="ACTION")
    ci = csub.add_parser("init", help="print (or write with -o) the documented template")
    ci.add_argument("-o", "--out", help="write the template to this file (must not exist)")
    for name, text in (("show", "print the resolved config"), ("validate", "check a config")):
        cp = csub.add_parser(name, help=text)
        cp.add_argument("config")
        _add_set(cp)
    return p


def _add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key (TOML literal)"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; return the exit code."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    try:
        args = _parser().parse_args(args_list)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    from imupipe.errors import ImupipeError
    from imupipe.interrupts import Terminated, terminate_as_interrupt

    try:
        with terminate_as_interrupt():  # SIGTERM takes the Ctrl-C path: temporary files removed, exit 130
            from imupipe_cli import commands

            return int(getattr(commands, f"cmd_{args.command}")(args, ["imupipe", *args_list]))
    except ImupipeError as err:
        print(f"imupipe: error: {err}", file=sys.stderr)
        return err.exit_code
    except Terminated:
        print("imupipe: terminated (SIGTERM)", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("imupipe: interrupted", file=sys.stderr)
        return 130
    except OSError as err:  # an OS error no library call turned into an OutputError: said the same way
        from imupipe.pipeline.tools import os_error_line

        line = os_error_line(err)
        if line is None:
            return _internal_error()
        print(f"imupipe: error: {line}", file=sys.stderr)
        return 2
    except Exception:
        return _internal_error()


def _internal_error() -> int:
    traceback.print_exc()
    print("imupipe: internal error (a bug: please report it with the traceback above)", file=sys.stderr)
    return 1


def entry() -> None:
    """Console-script entry point."""
    sys.exit(main())
