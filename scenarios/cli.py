"""The ``alter-sim`` command line."""

from __future__ import annotations

import argparse
import os
import sys
from functools import partial
from pathlib import Path

from scenarios.cli_gate import gate_command
from scenarios.cli_parser import build_parser
from scenarios.cli_sweep import sweep_command
from sim.output_dir import check_output_dir, check_output_file, write_atomically, write_file_atomically

os.environ.setdefault("MUJOCO_GL", "osmesa")


def _distinct_names(biomes: list[str]) -> None:
    """Two ``--biome`` files of one name would write one output file."""
    stems = [Path(b).stem for b in biomes]
    twice = sorted({n for n in stems if stems.count(n) > 1})
    if twice:
        raise ValueError(f"--biome: more than one biome named {', '.join(twice)} (each writes <name>.png): rename one")


def _preview(args: argparse.Namespace) -> int:
    _distinct_names(args.biome)
    _camera_flag(args.camera)
    for b in args.biome:
        _drive_world(b, args.seconds, args.seed, f"--biome {b} for --seconds {args.seconds:g}")
    check_output_dir(Path(args.out), args.overwrite)
    from scenarios.preview import run_preview

    def write(tmp: Path) -> None:
        for biome in args.biome:
            print(f"preview: building and driving '{biome}' for {args.seconds:g} s ...", flush=True)
            out = run_preview(biome, args.seconds, tmp, seed=args.seed, camera=args.camera)
            print(f"preview: made {Path(args.out) / out.name}", flush=True)

    write_atomically(Path(args.out), write)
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

    write_atomically(Path(args.out), write)
    print(f"labels: wrote {args.out}", flush=True)
    return 0


def _run(args: argparse.Namespace) -> int:
    from scenarios.schema import load_scenario, resolve_scenario_path

    _recipe_flag(args.recipe)
    over = None if args.recipe is None else {"training": {"recipe": args.recipe}}
    sc = load_scenario(args.scenario, seed=args.seed, overrides=over)  # before the runner loads: fails fast
    recipe = "" if args.recipe is None else f"-{Path(args.recipe).stem}"
    out = Path(args.out) if args.out else Path("out/runs") / f"{sc.name}{recipe}-seed{sc.seed}"
    check_output_dir(out, args.overwrite)
    from scenarios.methods import online

    rerun_path, rerun = _rerun_path(args), None
    from scenarios.runner import run_scenario

    print(f"run: '{sc.name}' (seed {sc.seed}), {sc.seconds:.0f} s simulated, methods {', '.join(sc.methods)}",
          flush=True)
    try:
        rerun = _open_rerun(rerun_path, f"{sc.name}-seed{sc.seed}", tuple(online(sc.methods)))
        metrics = run_scenario(sc, out, str(resolve_scenario_path(args.scenario)), progress=not args.quiet,
                               label_process=args.label_process and rerun is None, rerun=rerun)
    except BaseException:
        if rerun is not None:
            rerun.abort()
        raise
    from scenarios.report import table_md

    print(table_md(sc, metrics))
    if rerun is not None:
        rerun.close()
        print(rerun.cost_line(metrics["sim_s"]))
    print(f"run: real-time factor {metrics['realtime_factor']:.2f}; report at {out / 'report.md'}", flush=True)
    return 0


def _rerun_path(args: argparse.Namespace) -> Path | None:
    """``--rerun FILE.rrd``, checked before any work; None without the flag."""
    if args.rerun is None:
        return None
    path = Path(args.rerun)
    if path.suffix != ".rrd":
        raise ValueError(f"--rerun {path}: a Rerun recording must be named *.rrd")
    check_output_file(path, args.overwrite, "--rerun")
    return path


def _open_rerun(path: Path | None, name: str, methods: tuple[str, ...] = ()):
    """The recording at ``path`` (written beside it until closed), or None."""
    if path is None:
        return None
    from scenarios.rerun_log import RerunLog

    return RerunLog(path, name, methods)


def _realism(args: argparse.Namespace) -> int:
    _distinct_names(args.biome)
    if args.width % 32 or (args.height // 2) % 32 or args.height % 2:
        raise ValueError(f"--width {args.width} --height {args.height}: the width and the top half's height must be "
                         f"multiples of 32 (as the model takes them)")
    _camera_flag(args.camera)
    lights = tuple(dict.fromkeys(args.light)) if args.light else (None,)
    for light in lights:
        if light is not None:
            _light_flag(light)
    from sim.world.world_size import route_world_seed

    for b in args.biome:
        for seq in (1, 2):
            _drive_world(b, args.seconds, route_world_seed(args.seed, [(b, seq)]),
                         f"--biome {b} for --seconds {args.seconds:g}")
    check_output_dir(Path(args.out), args.overwrite)
    from scenarios.realism import RealismSpec, write_realism

    spec = RealismSpec(tuple(args.biome), tuple(None if x == "base" else x for x in lights), args.seconds, args.hz,
                       args.seed, args.width, args.height, args.camera)
    write_atomically(Path(args.out), lambda tmp: write_realism(tmp, spec, lambda line: print(line, flush=True)))
    print(f"realism: wrote {args.out} (realism.md, realism.json, samples_<biome>.jpg)", flush=True)
    return 0


def _distances(args: argparse.Namespace) -> int:
    from alter.log import LogError, SensorLog
    from sim.output_dir import json_output

    for flag, path in (("--json", args.json), ("--plot", args.plot)):  # an empty one is refused, not ignored
        if path is not None:
            check_output_file(Path(path), args.overwrite, flag)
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
    if args.plot:
        from scenarios.distance_figure import distance_matrix_png

        distance_matrix_png(table, args.window, cfg.cd_new, cfg.cd_lidar, Path(args.plot))
        print(f"distances: wrote {args.plot}")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    out = Path(args.out)
    check_output_file(out, args.overwrite, "--out")
    from alter.log import LogError
    from scenarios.calibrate import environment_of

    groups = [environment_of(spec) for spec in args.log]  # every log found before the encoder loads
    for name, path in groups:
        if not path.is_dir():
            raise ValueError(f"{path}: no such log directory (environment {name})")
    from tqdm import tqdm

    from alter.model.encoder import FrozenEncoder
    from alter.model.frame_cache import FrameCache, ModelInput
    from alter.selection_calibration import CalibrationError
    from scenarios.calibrate import profile_text, run_calibration, summary

    cache = FrameCache(FrozenEncoder(), ModelInput(args.width, args.height))
    with tqdm(unit="frame", desc="encode", disable=args.quiet) as bar:
        try:
            cal, logs = run_calibration(args.log, cache, args.every, args.seed,
                                        lambda name, done, total: _tick(bar, done, total))
        except (LogError, CalibrationError) as exc:
            raise ValueError(str(exc)) from None
    encoder = f"EfficientNet-Lite0 (ImageNet, frozen), {args.width}x{args.height} input, top half"
    write_file_atomically(out, profile_text(args.name or out.stem, cal, logs, encoder, (args.width, args.height)))
    print(summary(cal))
    print(f"calibrate: wrote {out} (a scenario names it as selection: {{profile: {out}}})")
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
    if args.tables_only and not (out / "runs").is_dir():
        raise ValueError(f"--tables-only: {out} holds no runs of a sweep")
    check_output_dir(out, args.overwrite, resume=args.resume or args.tables_only, resumable=True)
    earlier = Path(args.compare) if args.compare is not None else None
    if earlier is not None and not earlier.is_file():
        raise ValueError(f"--compare {earlier}: no such tables.json")
    from scenarios.tables import Sweep, chosen_tables, resume_sweep, run_tables, table_scenarios

    if args.profile is not None:
        from scenarios.selection_profile import load_profile

        load_profile(args.profile)  # a bad name fails before anything runs
    _recipe_flag(args.recipe)
    tables = chosen_tables(args.ensemble, args.sequences)
    unknown = sorted(set(dict(args.seeds_of)) - {Path(n).stem for n in table_scenarios(tables)})
    if unknown:
        raise ValueError(f"--seeds-of {', '.join(unknown)}: not a scenario of these tables")
    continued = (args.resume or args.tables_only) and not args.overwrite and out.is_dir()
    sweep = (resume_sweep(out, args.seeds, dict(args.seeds_of), args.profile, args.recipe) if continued
             else Sweep(args.seeds or 3, dict(args.seeds_of), args.profile, args.recipe))
    sweep.validate(table_scenarios(tables))  # before anything is written
    if not args.tables_only and (args.overwrite or not out.exists() or not any(out.iterdir())):
        fresh_dir(out)
    from scenarios.sweep_backends import make_backend

    if args.address is not None and args.backend != "ray":
        raise ValueError("--address: only with --backend ray")
    backend = make_backend(args.backend, args.workers, args.address) if not args.tables_only else None
    try:
        path = run_tables(sweep, args.workers, out, tables=tables, run=not args.tables_only, backend=backend)
        if earlier is not None:
            from scenarios.table_compare import compare_md

            (out / "compare.md").write_text(compare_md(earlier, out / "tables.json"))
    finally:
        mark(out)  # the marker lists every run so far: --resume and --overwrite may use the directory again
        if backend is not None:
            backend.close()
    print(path.read_text())
    if earlier is not None:
        print((out / "compare.md").read_text().splitlines()[0])
    print(f"tables: wrote {path}" + (f" and {out / 'compare.md'}" if earlier is not None else ""))
    return 0


def _record(args: argparse.Namespace) -> int:
    if args.out is None and args.bag is None and args.rerun is None:
        raise ValueError("record: name an output: --out DIR (a sensor log), --bag DIR (a ROS 2 bag), --rerun "
                         "FILE.rrd, or several")
    if args.out is not None and args.bag is not None and Path(args.out).resolve() == Path(args.bag).resolve():
        raise ValueError(f"record: --out and --bag name the same directory ({args.out}); name two")
    route = _drive_world(args.biome, args.seconds, args.seed,
                         f"--seconds {args.seconds:g} at --speed {args.speed:g} m/s", speed_mps=args.speed)
    light = _light_flag(args.light)
    _camera_flag(args.camera)
    for flag, path in (("--out", args.out), ("--bag", args.bag)):
        if path is not None:
            check_output_dir(Path(path), args.overwrite, flag)
    rerun_path, rerun = _rerun_path(args), None
    from tqdm import tqdm

    from sim.drive import DriveSpec
    from sim.recording import record_drive
    from sim.sensors.camera import CameraSpec
    from sim.vehicle.driver import DriverSpec
    from sim.world.world import World, WorldSpec

    world = World(WorldSpec(route=route, seed=args.seed))
    camera = CameraSpec.for_output(args.width, args.height, args.camera)
    spec = DriveSpec(camera_hz=args.hz, camera=camera, driver=DriverSpec(target_speed_mps=args.speed),
                     truth=not args.no_truth and (args.out is not None or args.rerun is not None), seed=args.seed,
                     light=light)
    source = {"simulator": "alter-sim", "biome": args.biome, "width": args.width, "height": args.height,
              "camera_hz": args.hz, "speed_mps": args.speed, "light": args.light, "camera": args.camera}
    try:
        rerun = _open_rerun(rerun_path, f"record-{Path(args.biome).stem}-seed{args.seed}")
        with tqdm(total=round(args.seconds, 1), unit="sim s", desc=f"record {args.biome}", disable=args.quiet) as bar:
            written = record_drive(world, spec, args.seconds, None if args.out is None else Path(args.out), source,
                                   progress=lambda t: bar.update(round(t, 1) - bar.n),
                                   bag=None if args.bag is None else Path(args.bag), tap=rerun)
    except BaseException:
        if rerun is not None:
            rerun.abort()
        raise
    for path in written:
        size_mb = sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) / 1e6
        print(f"record: wrote {path}: {_recorded(path)}, {size_mb:.0f} MB")
    if rerun is not None:
        rerun.close()
        print(rerun.cost_line(rerun.now))
    return 0


def _recorded(path: Path) -> str:
    """What a written log or bag holds, in a few words."""
    if (path / "log.json").is_file():
        from alter.log import SensorLog

        log = SensorLog(path)
        return (f"{log.duration_s:.1f} s, {len(log.camera['t'])} images, {len(log.lidar['t_end'])} sweeps, "
                f"{len(log.odometry['t'])} poses (format: docs/log-format.md)")
    from alter.ros_bag import bag_topics

    return ", ".join(f"{topic} {count}" for topic, count in bag_topics(path).items()) + " (ROS 2 bag, MCAP)"


def _recipe_flag(recipe: str | None) -> None:
    """``--recipe``: refused unless it names a training recipe that loads (None: the scenario's own)."""
    if recipe is None:
        return
    from pydantic import ValidationError

    from scenarios.schema import Training
    from sim.yaml_file import first_problem

    try:
        Training.model_validate({"recipe": recipe})
    except ValidationError as exc:
        raise ValueError(f"--recipe: {first_problem(exc)}") from None


def _camera_flag(profile: str) -> None:
    """``--camera``: refused unless it names a camera profile that loads."""
    from sim.sensors.camera_profile import load_profile

    try:
        load_profile(profile)
    except ValueError as exc:
        raise ValueError(f"--camera: {exc}") from None


def _light_flag(preset: str | None) -> tuple:
    """``--light``: the drive's light events (the preset from the start; none without the flag)."""
    if preset is None:
        return ()
    from sim.world.lighting import validate_light_spec

    try:
        return (validate_light_spec({"at_s": 0.0, "preset": preset}, "--light"),)
    except ValueError as exc:
        raise ValueError(str(exc).replace("--light.preset", "--light", 1)) from None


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


def _bench(args: argparse.Namespace) -> int:
    if args.json is not None:  # an empty --json is refused, not ignored
        check_output_file(Path(args.json), args.overwrite)
        if args.what == "loop":  # its memory trace so far is kept beside the figures
            json_path = Path(args.json)
            check_output_file(json_path.with_name(json_path.stem + ".partial.json"), args.overwrite)
    _recipe_flag(args.recipe)
    from scenarios.bench import run_bench

    return run_bench(args.what, Path(args.json) if args.json else None, quick=args.quick,
                     scenario=args.scenario, seconds=args.seconds, speed_mps=args.speed,
                     label_process=not args.in_process, methods=args.methods, recipe=args.recipe)


def _replay(args: argparse.Namespace) -> int:
    from scenarios.replay import ReplaySettings, is_bag

    source_path = Path(args.source)
    out, src = Path(args.out).resolve(), source_path.resolve()
    if out == src or src in out.parents or out in src.parents:
        raise ValueError(f"--out {args.out}: is, holds or lies inside the replayed {args.source}; name another")
    check_output_dir(Path(args.out), args.overwrite)
    settings = ReplaySettings(profile=args.profile, recipe=args.recipe, steps_per_cycle=args.steps, seed=args.seed,
                              image_size=args.image_size)
    from scenarios.replay import replay_training
    from scenarios.selection_profile import load_profile

    load_profile(settings.profile)  # a bad profile or recipe is refused before any work
    replay_training(settings)
    if is_bag(source_path):
        from alter.ros_bag import BagLog, BagOptions, BagTopics

        source = BagLog(source_path, BagTopics(args.lidar, args.camera, args.odom, args.camera_info),
                        BagOptions(cloud_stamp=args.cloud_stamp, sweep_period_s=args.sweep_period,
                                   rectified=args.rectified,
                                   extrinsics=None if args.extrinsics is None else Path(args.extrinsics)))
    else:
        from alter.log import SensorLog

        source = SensorLog(source_path)
        source.check_files()
    from tqdm import tqdm

    from scenarios.replay import replay
    from scenarios.replay_report import write_replay_report

    with tqdm(total=round(source.duration_s, 1), unit="s", desc="replay", disable=args.quiet) as bar:
        def write(tmp: Path) -> None:
            write_replay_report(tmp, replay(source, tmp, settings, progress=lambda t: bar.update(
                round(min(t, bar.total), 1) - bar.n)))
        write_atomically(Path(args.out), write)
    print(f"replay: wrote {args.out} (report.md, labels/, predictions/, replay.json)")
    return 0


HANDLERS = {"preview": _preview, "labels": _labels, "run": _run, "list": _list, "tables": _tables, "record": _record,
            "distances": _distances, "realism": _realism, "calibrate": _calibrate, "gate": gate_command,
            "bench": _bench,
            "replay": _replay, "sweep": sweep_command}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from scenarios.blas_threads import single_threaded_blas

    single_threaded_blas()
    try:
        return HANDLERS[args.handler](args)
    except BrokenPipeError:  # the reader of stdout went away (``| head``): nothing left to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ValueError, OSError, RuntimeError, MemoryError) as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        print(f"alter-sim {args.command}: error: {text}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"alter-sim {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
