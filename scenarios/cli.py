"""The ``alter-sim`` command line."""

from __future__ import annotations

import argparse
import math
import os
import sys
from functools import partial
from pathlib import Path
from typing import NoReturn

from sim.output_dir import check_output_dir, check_output_file

os.environ.setdefault("MUJOCO_GL", "osmesa")


def _distinct_names(biomes: list[str]) -> None:
    """Two ``--biome`` files of one name would write one output file."""
    stems = [Path(b).stem for b in biomes]
    twice = sorted({n for n in stems if stems.count(n) > 1})
    if twice:
        raise ValueError(f"--biome: more than one biome named {', '.join(twice)} (each writes <name>.png): rename one")


def _preview(args: argparse.Namespace) -> int:
    _distinct_names(args.biome)
    for b in args.biome:
        _drive_world(b, args.seconds, args.seed, f"--biome {b} for --seconds {args.seconds:g}")
    check_output_dir(Path(args.out), args.overwrite)
    from scenarios.preview import run_preview

    def write(tmp: Path) -> None:
        for biome in args.biome:
            print(f"preview: building and driving '{biome}' for {args.seconds:g} s ...", flush=True)
            out = run_preview(biome, args.seconds, tmp, seed=args.seed)
            print(f"preview: made {Path(args.out) / out.name}", flush=True)

    _publish_dir(Path(args.out), write)
    print(f"preview: wrote {args.out}", flush=True)
    return 0


def _labels(args: argparse.Namespace) -> int:
    _distinct_names(args.biome)
    for b in args.biome:  # the route of scenarios.label_figure.labels_route (not imported here: it loads torch)
        _drive_world(b, args.seconds, args.seed, f"--biome {b} for --seconds {args.seconds:g}", speed_mps=16.0,
                     margin=1.0)
    check_output_dir(Path(args.out), args.overwrite)
    from scenarios.label_figure import run_labels

    def write(tmp: Path) -> None:
        for biome in args.biome:
            print(f"labels: driving '{biome}' for {args.seconds:g} s and labelling its frames ...", flush=True)
            out = run_labels(biome, tmp, seconds=args.seconds, seed=args.seed)
            print(f"labels: made {Path(args.out) / out.name} and its scores beside it", flush=True)

    _publish_dir(Path(args.out), write)
    print(f"labels: wrote {args.out}", flush=True)
    return 0


def _publish_dir(out: Path, write) -> None:
    """``write`` into a hidden sibling of ``out``; rename it into place only when every piece was written."""
    import shutil

    from sim.output_dir import publish, staging_dir

    tmp = staging_dir(out)
    try:
        write(tmp)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    publish(tmp, out)


def _run(args: argparse.Namespace) -> int:
    from scenarios.schema import load_scenario, resolve_scenario_path

    sc = load_scenario(args.scenario, seed=args.seed)  # before torch and the runner load: a bad file fails fast
    out = Path(args.out) if args.out else Path("out/runs") / f"{sc.name}-seed{sc.seed}"
    check_output_dir(out, args.overwrite)
    from scenarios.runner import run_scenario

    print(f"run: '{sc.name}' (seed {sc.seed}), {sc.seconds:.0f} s simulated, methods {', '.join(sc.methods)}",
          flush=True)
    metrics = run_scenario(sc, out, str(resolve_scenario_path(args.scenario)), progress=not args.quiet,
                           label_process=args.label_process)
    from scenarios.report import table_md

    print(table_md(sc, metrics))
    print(f"run: real-time factor {metrics['realtime_factor']:.2f}; report at {out / 'report.md'}", flush=True)
    return 0


def _distances(args: argparse.Namespace) -> int:
    from alter.log import LogError, SensorLog
    from sim.output_dir import json_output

    if args.json:
        check_output_file(Path(args.json), args.overwrite)
    try:
        logs = [SensorLog(p) for p in args.log]  # every log checked before the encoder loads
        for log in logs:
            log.check_files(("images",))
    except LogError as e:
        raise ValueError(str(e)) from None
    from tqdm import tqdm

    from alter.domain_distance import distance_table, log_embeddings, short_names, table_md
    from alter.model.encoder import FrozenEncoder
    from alter.model.ensemble import EnsembleConfig
    from alter.model.frame_cache import FrameCache, ModelInput

    cache = FrameCache(FrozenEncoder(), ModelInput(args.width, args.height))
    embeddings = {}
    for name, log in zip(short_names(args.log), logs, strict=True):
        with tqdm(unit="frame", desc=f"encode {name}", disable=args.quiet) as bar:
            embeddings[name] = log_embeddings(log, cache, args.every, partial(_tick, bar))
    table = distance_table(embeddings, args.window, args.step)
    cfg = EnsembleConfig()
    print(table_md(table, args.window, cfg.cd_new, cfg.cd_lidar))
    if args.json:
        out = {"window_frames": args.window, "cd_new": cfg.cd_new, "cd_lidar": cfg.cd_lidar,
               "frames": {n: len(e) for n, e in embeddings.items()},
               "distances": {q: {b: s.as_dict() for b, s in row.items()} for q, row in table.items()}}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json_output(out))
        print(f"distances: wrote {args.json}")
    return 0


def _tick(bar, done: int, total: int) -> None:
    """Advance a progress bar whose total is known only once the work starts."""
    bar.total = total
    bar.update(done - bar.n)


def _list(args: argparse.Namespace) -> int:
    from scenarios.schema import CATALOG, load_scenario

    for path in sorted(CATALOG.glob("*.yaml")):
        sc = load_scenario(path)
        route = " -> ".join(f"{s.biome}{s.sequence}" for s in sc.route)
        faults = f", {len(sc.faults)} fault(s)" if sc.faults else ""
        print(f"{sc.name:25s} {sc.seconds:4.0f} s  {route:18s} pretrained on {', '.join(sc.pretrained) or '-'}"
              f"{faults}")
    return 0


def _tables(args: argparse.Namespace) -> int:
    from sim.output_dir import fresh_dir, mark

    cpus = os.cpu_count() or 1
    if args.workers > cpus:
        raise ValueError(f"--workers {args.workers}: more processes than this machine's {cpus} CPU(s) (each run "
                         f"holds ~1-1.5 GB)")
    out = Path(args.out)
    check_output_dir(out, args.overwrite, resume=args.resume)
    from scenarios.tables import run_tables

    if args.overwrite or not out.exists() or not any(out.iterdir()):
        fresh_dir(out)
    try:
        path = run_tables(args.seeds, args.workers, out)
    finally:
        mark(out)  # the marker lists every run so far: --resume and --overwrite may use the directory again
    print(path.read_text())
    print(f"tables: wrote {path}")
    return 0


def _record(args: argparse.Namespace) -> int:
    route = _drive_world(args.biome, args.seconds, args.seed,
                         f"--seconds {args.seconds:g} at --speed {args.speed:g} m/s", speed_mps=args.speed)
    check_output_dir(Path(args.out), args.overwrite)
    from tqdm import tqdm

    from sim.drive import DriveSpec
    from sim.recording import record_drive
    from sim.sensors.camera import CameraSpec
    from sim.vehicle.driver import DriverSpec
    from sim.world.world import World, WorldSpec

    world = World(WorldSpec(route=route, seed=args.seed))
    camera = CameraSpec.for_output(args.width, args.height)
    spec = DriveSpec(camera_hz=args.hz, camera=camera, driver=DriverSpec(target_speed_mps=args.speed),
                     truth=not args.no_truth, seed=args.seed)
    source = {"simulator": "alter-sim", "biome": args.biome, "width": args.width, "height": args.height,
              "camera_hz": args.hz, "speed_mps": args.speed}
    with tqdm(total=round(args.seconds, 1), unit="sim s", desc=f"record {args.biome}", disable=args.quiet) as bar:
        out = record_drive(world, spec, args.seconds, Path(args.out), source,
                           progress=lambda t: bar.update(round(t, 1) - bar.n))
    from alter.log import SensorLog

    log = SensorLog(out)
    size_mb = sum(f.stat().st_size for f in out.rglob("*") if f.is_file()) / 1e6
    print(f"record: wrote {out}: {log.duration_s:.1f} s, {len(log.camera['t'])} images, {len(log.lidar['t_end'])} "
          f"sweeps, {len(log.odometry['t'])} poses, {size_mb:.0f} MB (format: docs/log-format.md)")
    return 0


def _drive_world(biome: str, seconds: float, seed: int, flags: str, **route_args):
    """The route a command drives (``drive_route`` of ``biome`` for ``seconds``), after checking that its
    world fits the limits of a world a camera draws; the error names the ``flags`` that sized it."""
    from sim.world.biome import load_biome
    from sim.world.limits import WorldSizeError
    from sim.world.route import drive_route
    from sim.world.terrain_spec import TerrainSpec
    from sim.world.world_size import check_world_size

    try:
        route = drive_route(biome, seconds, **route_args)
        check_world_size(route, TerrainSpec(), seed, {biome: load_biome(biome)})
    except WorldSizeError as exc:
        raise ValueError(f"{flags}: {exc}") from None
    return route


def _gate(args: argparse.Namespace) -> int:
    """Every flag checked before the output directory is (re)made; its marker lists what the gate wrote."""
    from sim.output_dir import fresh_dir, mark

    out = Path(args.out)
    check_output_dir(out, args.overwrite)
    from scenarios import gate_inject, gate_noise

    condition = gate_noise.Condition("as asked", args.sensor_seed, args.threads, args.precision, args.cpu)
    if args.update and condition != gate_noise.Condition("as asked"):
        raise ValueError("--update records the nominal run (and measures the nuisances itself): drop --sensor-seed, "
                         "--threads, --precision and --cpu")
    names = gate_inject.resolve(args.inject) if args.inject else []
    fresh_dir(out)
    try:
        return _gate_inject(args, names) if names else _gate_check(args, condition)
    finally:
        mark(out)


def _gate_check(args: argparse.Namespace, condition) -> int:
    from scenarios import gate, gate_noise

    nominal = condition == gate_noise.Condition("as asked")
    out = Path(args.out)
    runs = (gate.run_gate(out, progress=not args.quiet) if nominal
            else gate_noise.measure(condition, out, progress=not args.quiet)["runs"])
    if args.update:
        return _gate_update(runs, out, args.quiet)
    baseline = gate.load_baseline()
    checks = gate.orderings(runs, baseline)
    for what, (ok, numbers) in checks.items():
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {numbers}")
    current = {n: gate.figures(m) for n, m in runs.items()}
    problems = gate.compare(baseline, current)
    broken = gate.broken(baseline, checks)
    ratio, which = gate.closest(baseline, current)
    print(f"gate: closest to its tolerance: {which} ({ratio:.2f} of it)")
    for p in problems:
        print(f"  REGRESSION {p}")
    for b in broken:
        print(f"  REGRESSION (held in the baseline) {b}")
    print(f"gate: {len(problems)} figure(s) out of tolerance, {len(broken)} ordering(s) broken"
          if problems or broken else "gate: every figure within tolerance, every ordering holds")
    return 1 if problems or broken else 0


def _gate_update(runs: dict, out: Path, quiet: bool) -> int:
    from scenarios import gate, gate_noise

    old = _recorded_figures(gate.BASELINE)
    baseline = gate_noise.record(runs, out, progress=not quiet)
    gate.write_baseline(baseline)
    for what, (ok, numbers) in gate.orderings(runs, baseline).items():
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {numbers}")
    widest = sorted(((s, n, k) for n, f in baseline.spread.items() for k, s in f.items() if s), reverse=True)[:5]
    print("gate: widest spreads: " + "; ".join(f"{n}: {k} {s:.3f}" for s, n, k in widest))
    changes = gate.diff_lines(old, baseline.figures)
    print("\n".join(changes) if changes else "gate: the figures are unchanged")
    print(f"gate: wrote {gate.BASELINE} ({len(changes)} figure(s) changed, spreads from "
          f"{len(baseline.nuisances)} nuisance run(s)); commit it with the change")
    return 0


def _recorded_figures(path: Path) -> dict:
    """The figures of a baseline file of any version (none if there is no file)."""
    import json

    return json.loads(path.read_text()).get("figures", {}) if path.is_file() else {}


def _gate_inject(args: argparse.Namespace, names: list[str]) -> int:
    from scenarios import gate, gate_inject

    baseline = gate.load_baseline()
    out = Path(args.out) / "inject"
    results = []
    for i, name in enumerate(names, 1):
        print(f"gate: injected regression {i}/{len(names)}: {name} ({gate_inject.INJECTIONS[name][0]}) ...",
              flush=True)
        r = gate_inject.inject(name, baseline, out, progress=not args.quiet)
        print(f"  {name}: {'caught' if gate_inject.caught(r) else 'NOT CAUGHT'} ({len(r['figures'])} figure(s), "
              f"{len(r['orderings'])} ordering(s){', ' + r['error'] if r['error'] else ''})", flush=True)
        for line in (r["figures"][:5] + r["orderings"]):
            print(f"    {line}")
        results.append(r)
        gate_inject.write_summary(results, out)  # after each: a killed run keeps what finished
    print(gate_inject.summary_md(results))
    missed = [r["name"] for r in results if not gate_inject.caught(r)]
    print(f"gate: {len(results) - len(missed)} of {len(results)} injected regressions fail the gate"
          + (f"; NOT caught: {', '.join(missed)}" if missed else "") + f" (summary: {out / 'summary.md'})")
    return 1 if missed else 0


def _bench(args: argparse.Namespace) -> int:
    if args.json:
        check_output_file(Path(args.json), args.overwrite)
        if args.what == "loop":  # its memory trace so far is kept beside the figures
            json_path = Path(args.json)
            check_output_file(json_path.with_name(json_path.stem + ".partial.json"), args.overwrite)
    from scenarios.bench import run_bench

    return run_bench(args.what, Path(args.json) if args.json else None, quick=args.quick,
                     scenario=args.scenario, seconds=args.seconds, speed_mps=args.speed,
                     label_process=not args.in_process)


class _Parser(argparse.ArgumentParser):
    """argparse, with its usage errors on one line (the option and the problem) and exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see '{self.prog} --help')\n")


def _number(kind: type, lo: float, hi: float, lo_open: bool = False):
    """An argparse type: a finite ``kind`` (int or float) in [lo, hi] (or (lo, hi] with ``lo_open``)."""

    def parse(text: str):
        try:
            v = kind(text)
        except (ValueError, OverflowError):
            raise argparse.ArgumentTypeError(f"{text!r} is not {'an integer' if kind is int else 'a number'}"
                                             ) from None
        if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo):
            bounds = f"{lo}..{hi}" if kind is int else f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise argparse.ArgumentTypeError(f"{text} is outside {bounds}")
        return v

    parse.__name__ = kind.__name__
    return parse


SEED = _number(int, 0, 2**32 - 1)
PIXELS = _number(int, 64, 2048)
COUNT = _number(int, 1, 10_000)
PREVIEW_SECONDS = _number(float, 1, 600)
"""preview and labels drive at ~12 m/s; the world their route lays is checked against its limits too."""


def _outputs(p: argparse.ArgumentParser, default: str | None, what: str, required: bool = False) -> None:
    """``--out`` and ``--overwrite``: an existing non-empty output is refused unless this tool wrote it and
    the user says ``--overwrite``."""
    p.add_argument("--out", default=default, required=required, help=what)
    p.add_argument("--overwrite", action="store_true",
                   help="replace the output if it exists (only one alter-sim wrote)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="alter-sim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    p = sub.add_parser("preview", help="drive a biome and write a contact sheet PNG")
    p.add_argument("--biome", action="append", required=True,
                   help="bundled biome name (forest, hill) or a biome YAML path; repeat for several")
    p.add_argument("--seconds", type=PREVIEW_SECONDS, default=20.0,
                   help="simulated seconds to drive (at most 600; the world must fit its limits)")
    _outputs(p, "out/preview", "output directory")
    p.add_argument("--seed", type=SEED, default=0)
    p.set_defaults(func=_preview)
    lab = sub.add_parser("labels", help="run ALTER's near-to-far labelling on a drive; write Fig. 3 and scores")
    lab.add_argument("--biome", action="append", required=True, help="bundled biome name or YAML path")
    lab.add_argument("--seconds", type=_number(float, 6, 600), default=30.0,
                     help="simulated seconds to drive (6-600: labels come 5 s after an image; the world must fit "
                          "its limits)")
    _outputs(lab, "out/labels", "output directory")
    lab.add_argument("--seed", type=SEED, default=0)
    lab.set_defaults(func=_labels)
    r = sub.add_parser("run", help="run a scenario (catalog name or YAML path) and write its report")
    r.add_argument("scenario")
    r.add_argument("--seed", type=SEED, default=None, help="override the scenario's seed")
    _outputs(r, None, "run directory (default out/runs/NAME-seedN)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--label-process", action="store_true",
                   help="label in a process beside the loop (same metrics; faster with 2 cores or more)")
    r.set_defaults(func=_run)
    ls = sub.add_parser("list", help="the scenario catalog, one line each")
    ls.set_defaults(func=_list)
    tb = sub.add_parser("tables", help="run the catalog over seeds and write the paper's Tables I-III")
    tb.add_argument("--seeds", type=_number(int, 1, 100), default=3)
    tb.add_argument("--workers", type=_number(int, 1, 64), default=1, help="local processes")
    _outputs(tb, "out/tables", "output directory (its runs/ are kept: see --resume)")
    tb.add_argument("--resume", action="store_true", help="finish the runs missing from an earlier --out")
    tb.set_defaults(func=_tables)
    rec = sub.add_parser("record", help="record a drive (images, scans, poses, truth) as a sensor log")
    rec.add_argument("--biome", required=True, help="bundled biome name (forest, hill) or a biome YAML path")
    rec.add_argument("--seconds", type=_number(float, 0.5, 3600), default=30.0,
                     help="simulated seconds to drive")
    _outputs(rec, None, "log directory (docs/log-format.md)", required=True)
    rec.add_argument("--seed", type=SEED, default=0, help="world and sensor seed")
    rec.add_argument("--width", type=_number(int, 16, 2048), default=512, help="image width (pixels)")
    rec.add_argument("--height", type=_number(int, 16, 2048), default=384, help="image height (pixels)")
    rec.add_argument("--hz", type=_number(float, 0.1, 30), default=2.0, help="camera frames per second")
    rec.add_argument("--speed", type=_number(float, 1, 20), default=12.0, help="autopilot cruise speed (m/s)")
    rec.add_argument("--no-truth", action="store_true", help="leave out the per-pixel truth")
    rec.add_argument("--quiet", action="store_true", help="no progress bar")
    rec.set_defaults(func=_record)
    dist = sub.add_parser("distances", help="how far apart sensor logs are in model selection's embedding space")
    dist.add_argument("log", nargs="+", help="sensor log directories (docs/log-format.md)")
    dist.add_argument("--window", type=COUNT, default=8, help="query frames (training selection: 8, inference: 10)")
    dist.add_argument("--step", type=COUNT, default=4, help="frames between query windows")
    dist.add_argument("--every", type=COUNT, default=1, help="encode every N-th image only")
    dist.add_argument("--width", type=PIXELS, default=512, help="model input width (pixels)")
    dist.add_argument("--height", type=PIXELS, default=384, help="model input height before the top-half crop")
    dist.add_argument("--json", help="also write the table to this file")
    dist.add_argument("--overwrite", action="store_true", help="replace the --json file if it exists")
    dist.add_argument("--quiet", action="store_true", help="no progress bars")
    dist.set_defaults(func=_distances)
    g = sub.add_parser("gate", help="the CI regression gate: run the CI scenarios, compare with the baseline")
    g.add_argument("--update", action="store_true",
                   help="rewrite scenarios/ci_baseline.json: the figures and their spread under the nuisances "
                        "(sensor seeds, threads, precision, CPU kind); about six gate runs")
    g.add_argument("--inject", action="append", metavar="NAME",
                   help="run the gate with a deliberate regression (repeatable; 'all': every one) and report "
                        "what caught it; exits 1 if one was not caught")
    g.add_argument("--sensor-seed", type=SEED, default=None, help="another seed of the sensors' noise")
    g.add_argument("--threads", type=_number(int, 1, 256), default=None, help="torch threads (a fresh process)")
    g.add_argument("--precision", choices=["auto", "fp32", "bf16"], default=None, help="training precision")
    g.add_argument("--cpu", choices=["native", "avx2"], default="native",
                   help="avx2: compute as an AVX2-only CPU (on an AVX-512 machine; scenarios/cpu_kind.py)")
    _outputs(g, "out/gate", "run directories")
    g.add_argument("--quiet", action="store_true", help="no progress bars")
    g.set_defaults(func=_gate)
    b = sub.add_parser("bench", help="measure speeds and print JSON")
    b.add_argument("what", choices=["sim", "labels", "learn", "gym", "loop"])
    b.add_argument("--json", help="also write the figures to this file")
    b.add_argument("--overwrite", action="store_true", help="replace the --json file if it exists")
    b.add_argument("--quick", action="store_true", help="a smaller world and fewer repeats (for tests)")
    b.add_argument("--scenario", default="forest_seq1", help="loop: the scenario (catalog name or YAML path)")
    b.add_argument("--seconds", type=_number(float, 0, 7200, lo_open=True), default=None,
                   help="loop: simulated seconds (longer than the scenario stretches its route)")
    b.add_argument("--in-process", action="store_true",
                   help="loop: label in the loop's own process (default: a label process beside it)")
    b.add_argument("--speed", type=_number(float, 1, 20), default=None,
                   help="loop: cruise speed (m/s; a long drive slower keeps the world under ~2 km of route)")
    b.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from scenarios.blas_threads import single_threaded_blas

    single_threaded_blas()
    try:
        return args.func(args)
    except (ValueError, OSError, RuntimeError, MemoryError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        print(f"alter-sim {args.command}: error: {text}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"alter-sim {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
