"""One function per subcommand: parse nothing, decide nothing scientific, call the pipeline layer, print.

Only :mod:`imupipe.pipeline`, :mod:`imupipe.config` and the base modules are imported (``tests/test_layers.py``),
inside the commands: ``imupipe --help`` loads none of them."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from imupipe.errors import ConfigError, ImupipeError


class StageFailed(ImupipeError):
    """A stage of `run` stopped on bad input or an impossible request (the other stages' results are kept)."""


def _echo(msg: str) -> None:
    print(msg, flush=True)


def repo_root() -> Path:
    """The source tree this CLI runs from (``configs/`` and ``datasets/`` are in it)."""
    return Path(__file__).resolve().parents[2]


def demo_config() -> Path:
    """``configs/demo.toml`` of the source tree (the working directory's first, if it has one)."""
    for base in (Path.cwd(), repo_root()):
        cand = base / "configs" / "demo.toml"
        if cand.is_file():
            return cand
    raise ConfigError("configs/demo.toml: not found (run `imupipe demo` from the imupipe source tree)")


def _run(
    config: Path, out: Path, overrides: list[str], stop_after: str | None, force: bool, argv: list[str]
) -> int:
    from imupipe.config import load_config
    from imupipe.pipeline.runner import run_pipeline
    from imupipe.pipeline.tools import run_table

    cfg = load_config(config, overrides)
    _echo(f"imupipe: {config} -> {out}")
    outcome = run_pipeline(cfg, out, stop_after=stop_after, force=force, argv=argv, echo=_echo)
    _echo("")
    _echo(run_table(outcome.summary))
    if outcome.failed:
        first = outcome.failed[0]
        raise StageFailed(f"stage {first.name} failed: {first.reason} (results so far in {out})")
    return 0


def cmd_demo(args: argparse.Namespace, argv: list[str]) -> int:
    return _run(demo_config(), Path(args.out), [], None, args.force, argv)


def cmd_run(args: argparse.Namespace, argv: list[str]) -> int:
    out = Path(args.out) if args.out else Path("results") / Path(args.config).stem
    return _run(Path(args.config), out, args.set, args.stop_after, args.force, argv)


def cmd_batch(args: argparse.Namespace, argv: list[str]) -> int:
    from imupipe.pipeline.batch import run_batch

    summary = run_batch(
        [Path(c) for c in args.configs],
        Path(args.out),
        jobs=args.jobs,
        scheduler=args.scheduler,
        continue_on_error=args.continue_on_error,
        overrides=args.set,
        force=args.force,
        stop_after=args.stop_after,
        argv=argv,
    )
    ok = sum(1 for r in summary["runs"] if r["status"] == "ok")
    _echo(f"batch: {ok}/{len(summary['runs'])} runs ok -> {Path(args.out) / 'batch_summary.json'}")
    for r in summary["runs"]:
        if r["status"] != "ok":
            print(f"  {r['name']}: {r['error']}", file=sys.stderr)
    return 0 if ok == len(summary["runs"]) else 2


def cmd_ingest(args: argparse.Namespace, argv: list[str]) -> int:
    from imupipe.pipeline.tools import inspect_recording

    for line in inspect_recording(Path(args.path), rate_hz=args.rate, as_json=args.json, out_dir=args.out):
        _echo(line)
    return 0


def cmd_synth(args: argparse.Namespace, argv: list[str]) -> int:
    from imupipe.pipeline.tools import synthetic_presets, write_synthetic

    if args.list_presets:
        _echo("\n".join(synthetic_presets()))
        return 0
    if not args.out:
        raise ConfigError("imupipe synth: -o/--out DIR is required")
    line = write_synthetic(
        Path(args.out),
        seed=args.seed,
        preset=args.preset,
        mounts=args.mount,
        protocol=args.protocol,
        strategies=[x for x in (args.strategy or "").split(",") if x],
        start=args.start,
        side=args.side,
        sensors=[x for x in args.sensors.split(",") if x] if args.sensors else None,
        mode=args.mode,
        rate_hz=args.rate,
        overshoot=args.overshoot,
        height_m=args.height,
        speed=args.speed,
    )
    _echo(line)
    return 0


def cmd_control(args: argparse.Namespace, argv: list[str]) -> int:
    from imupipe.pipeline.control_spec import run_control_spec
    from imupipe.pipeline.tools import control_lines

    spec = Path(args.spec)
    if not spec.is_file():
        raise ConfigError(f"{spec}: no such spec file")
    control, simulation = run_control_spec(spec, Path(args.out))
    for line in control_lines(control, simulation, args.out):
        _echo(line)
    return 0


def cmd_view(args: argparse.Namespace, argv: list[str]) -> int:
    from imupipe.pipeline.tools import view_recording

    line = view_recording(args.target, save_only=args.save_only)
    if line is not None:
        _echo(line)
    return 0


def cmd_config(args: argparse.Namespace, argv: list[str]) -> int:
    from imupipe.config import config_template, load_config, to_toml

    if args.config_command == "init":
        text = config_template()
        if args.out:
            from imupipe.pipeline.tools import write_config_template

            write_config_template(Path(args.out), text)
            _echo(f"template written to {args.out}")
        else:
            sys.stdout.write(text)
        return 0
    cfg = load_config(Path(args.config), args.set)
    if args.config_command == "show":
        sys.stdout.write(to_toml(cfg))
    else:
        _echo(f"{args.config}: valid")
    return 0
