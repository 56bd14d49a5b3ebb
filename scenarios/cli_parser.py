"""The ``alter-sim`` command line's flags: every number parsed finite and within its range, usage errors on
one line. The commands themselves are ``scenarios/cli.py``'s."""

from __future__ import annotations

import argparse
import math
from typing import NoReturn

from scenarios.training_recipe import bundled_recipes
from sim.sensors.camera_profile import DEFAULT_PROFILE
from sim.world.biome import bundled_biomes

BIOMES = ", ".join(bundled_biomes())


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


def _methods(text: str) -> tuple[str, ...] | None:
    """An argparse type: ``all`` (None: the scenario's own methods) or a comma list of known method names."""
    from scenarios.methods import METHODS

    if text == "all":
        return None
    names = tuple(n.strip() for n in text.split(","))
    unknown = [n for n in names if n not in METHODS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"unknown method {unknown[0]!r} (known: all, {', '.join(METHODS)})")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"{text!r} names a method twice")
    return names


_methods.__name__ = "methods"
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


def _add_preview(sub) -> None:
    p = sub.add_parser("preview", help="drive a biome and write a contact sheet PNG")
    p.add_argument("--biome", action="append", required=True,
                   help=f"bundled biome name ({BIOMES}) or a biome YAML path; repeat for several")
    p.add_argument("--seconds", type=PREVIEW_SECONDS, default=20.0,
                   help="simulated seconds to drive (at most 600; the world must fit its limits)")
    _outputs(p, "out/preview", "output directory")
    p.add_argument("--seed", type=SEED, default=0)
    _camera(p)
    p.set_defaults(handler="preview")


def _add_labels(sub) -> None:
    lab = sub.add_parser("labels", help="run ALTER's near-to-far labelling on a drive; write Fig. 3 and scores")
    lab.add_argument("--biome", action="append", required=True, help="bundled biome name or YAML path")
    lab.add_argument("--seconds", type=_number(float, 6, 600), default=30.0,
                     help="simulated seconds to drive (6-600: labels come 5 s after an image; the world must fit "
                          "its limits)")
    _outputs(lab, "out/labels", "output directory")
    lab.add_argument("--seed", type=SEED, default=0)
    lab.set_defaults(handler="labels")


def _recipe_flag(p: argparse.ArgumentParser, default: str | None) -> None:
    p.add_argument("--recipe", default=default, metavar="NAME_OR_PATH",
                   help=f"the training recipe (scenarios/recipes: {', '.join(bundled_recipes())}, or a YAML path; "
                        f"default: {default or 'the scenario' + chr(39) + 's own'})")


def _add_run(sub) -> None:
    r = sub.add_parser("run", help="run a scenario (catalog name or YAML path) and write its report")
    r.add_argument("scenario")
    r.add_argument("--seed", type=SEED, default=None, help="override the scenario's seed")
    _outputs(r, None, "run directory (default out/runs/NAME-seedN)")
    _recipe_flag(r, None)
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--label-process", action="store_true",
                   help="label in a process beside the loop (same metrics; faster with 2 cores or more; not "
                        "with --rerun, which logs the voxel map from this process)")
    r.add_argument("--rerun", default=None, metavar="FILE.rrd",
                   help="also write the run as a Rerun recording (docs/rerun.md)")
    r.set_defaults(handler="run")


def _add_list(sub) -> None:
    ls = sub.add_parser("list", help="the scenario catalog, one line each")
    ls.set_defaults(handler="list")


def _seeds_of(text: str) -> tuple[str, int]:
    name, sep, count = text.partition("=")
    if not sep or not name or not count.isdigit() or not 1 <= int(count) <= 100:
        raise argparse.ArgumentTypeError(f"'{text}': expected SCENARIO=N with N from 1 to 100")
    return name, int(count)


def _add_tables(sub) -> None:
    tb = sub.add_parser("tables", help="run the catalog over seeds and write the paper's Tables I-III")
    tb.add_argument("--seeds", type=_number(int, 1, 100), default=None,
                    help="seeds per scenario (default 3, or the resumed sweep's)")
    tb.add_argument("--workers", type=_number(int, 1, 64), default=1, help="local processes")
    _outputs(tb, "out/tables", "output directory (its runs/ are kept: see --resume)")
    tb.add_argument("--resume", action="store_true", help="finish the runs missing from an earlier --out")
    tb.add_argument("--compare", default=None, metavar="TABLES_JSON",
                    help="also compare every cell with an earlier sweep's tables.json (compare.md in --out)")
    tb.add_argument("--profile", default=None, metavar="NAME_OR_PATH",
                    help="the selection profile of every run (scenarios/selection: paper, lite0-sim; default: "
                         "each scenario's own)")
    _recipe_flag(tb, None)
    tb.add_argument("--seeds-of", action="append", default=[], type=_seeds_of, metavar="SCENARIO=N",
                    help="another seed count for one scenario, e.g. forest2_to_hill2=5 (repeatable)")
    tb.add_argument("--tables-only", action="store_true",
                    help="run nothing: write the tables of the runs in --out so far (a sweep under way)")
    tb.add_argument("--ensemble", action="store_true",
                    help="add the model-selection scenarios' table (out and back, a new biome, fog)")
    tb.add_argument("--sequences", action="store_true",
                    help="add the table of a biome's sequence 2 from a head pretrained on its sequence 1")
    _backend_flags(tb)
    tb.set_defaults(handler="tables")


def _backend_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=["local", "ray"], default="local",
                   help="local: processes on this machine (default); ray: tasks on a Ray cluster (pip install "
                        "'alter-sim[ray]'; docs/scale-out.md)")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="ray: the cluster to join (e.g. 10.0.0.5:6379, or 'auto'); default: start Ray here")


def _add_sweep(sub) -> None:
    sw = sub.add_parser("sweep", help="run a sweep file (scenarios x seeds x parameter values) and tabulate it")
    sw.add_argument("spec", help="a sweep YAML file, or the name of one in scenarios/sweeps/ (e.g. robustness)")
    _outputs(sw, None, "output directory (default out/sweeps/NAME; its runs/ are kept: see --resume)")
    sw.add_argument("--resume", action="store_true", help="finish the runs missing from an earlier --out")
    sw.add_argument("--report-only", action="store_true",
                    help="run nothing: write sweep.md of the runs in --out so far (a sweep under way)")
    sw.add_argument("--workers", type=_number(int, 1, 256), default=None,
                    help="local: runs at once (default: this machine's CPUs over the sweep's cpus_per_run)")
    _backend_flags(sw)
    sw.add_argument("--quiet", action="store_true", help="no progress bar, no tables printed")
    sw.set_defaults(handler="sweep")


def _add_record(sub) -> None:
    rec = sub.add_parser("record", help="record a drive (images, scans, poses, truth) as a sensor log")
    rec.add_argument("--biome", required=True, help=f"bundled biome name ({BIOMES}) or a biome YAML path")
    rec.add_argument("--seconds", type=_number(float, 0.5, 3600), default=30.0,
                     help="simulated seconds to drive")
    _outputs(rec, None, "log directory (docs/log-format.md); any of --out, --bag, --rerun")
    rec.add_argument("--rerun", default=None, metavar="FILE.rrd", help="also write the drive as a Rerun recording")
    rec.add_argument("--bag", default=None, help="also (or only) write the drive as a ROS 2 bag directory (MCAP; "
                                                  "docs/ros-bags.md)")
    rec.add_argument("--seed", type=SEED, default=0, help="world and sensor seed")
    rec.add_argument("--width", type=_number(int, 16, 2048), default=512, help="image width (pixels)")
    rec.add_argument("--height", type=_number(int, 16, 2048), default=384, help="image height (pixels)")
    rec.add_argument("--hz", type=_number(float, 0.1, 30), default=2.0, help="camera frames per second")
    rec.add_argument("--speed", type=_number(float, 1, 20), default=12.0, help="autopilot cruise speed (m/s)")
    rec.add_argument("--no-truth", action="store_true", help="leave out the per-pixel truth")
    rec.add_argument("--light", default=None,
                     help="drive under a light preset (dusk, golden_hour, overcast, fog) or a preset YAML path")
    _camera(rec)
    rec.add_argument("--quiet", action="store_true", help="no progress bar")
    rec.set_defaults(handler="record")


def _add_distances(sub) -> None:
    dist = sub.add_parser("distances", help="how far apart sensor logs are in model selection's embedding space")
    dist.add_argument("log", nargs="+", help="sensor log directories (docs/log-format.md)")
    dist.add_argument("--window", type=COUNT, default=8, help="query frames (training selection: 8, inference: 10)")
    dist.add_argument("--step", type=COUNT, default=4, help="frames between query windows")
    dist.add_argument("--every", type=COUNT, default=1, help="encode every N-th image only")
    dist.add_argument("--width", type=PIXELS, default=512, help="model input width (pixels)")
    dist.add_argument("--height", type=PIXELS, default=384, help="model input height before the top-half crop")
    dist.add_argument("--json", help="also write the table to this file")
    dist.add_argument("--plot", help="also draw the matrix of median distances to this PNG")
    dist.add_argument("--overwrite", action="store_true", help="replace the --json and --plot files if they exist")
    dist.add_argument("--quiet", action="store_true", help="no progress bars")
    dist.set_defaults(handler="distances")


def _camera(parser) -> None:
    parser.add_argument("--camera", default=DEFAULT_PROFILE, help="camera profile: a bundled name (sim/cameras: "
                                                                  "ideal, atv) or a YAML path")


def _add_realism(sub) -> None:
    r = sub.add_parser("realism", help="how hard the world is for a camera: the colour-only ceiling, shade, "
                                       "sequence distances and render time per biome and light")
    r.add_argument("--biome", action="append", required=True,
                   help=f"bundled biome name ({BIOMES}) or a biome YAML path; repeat for several")
    r.add_argument("--light", action="append", default=None,
                   help="a light preset (name or YAML path) to drive under instead of the biome's own sky; repeat "
                        "for several ('base' is the biome's own sky)")
    r.add_argument("--seconds", type=_number(float, 2, 120), default=12.0,
                   help="simulated seconds each sequence is driven (2-120)")
    r.add_argument("--hz", type=_number(float, 0.5, 10), default=2.0, help="camera frames per simulated second")
    _camera(r)
    r.add_argument("--width", type=PIXELS, default=512, help="image width (a multiple of 32)")
    r.add_argument("--height", type=PIXELS, default=384, help="image height (its top half a multiple of 32)")
    _outputs(r, "out/realism", "output directory (realism.json, realism.md, samples_<biome>.jpg)")
    r.add_argument("--seed", type=SEED, default=0)
    r.set_defaults(handler="realism")


def _add_calibrate(sub) -> None:
    cal = sub.add_parser("calibrate", help="choose model selection's thresholds for this encoder from sensor logs")
    cal.add_argument("log", nargs="+", help="sensor log directories, each [ENVIRONMENT=]PATH (by default a log "
                                            "recorded here is grouped by its biome and light); two environments "
                                            "at least")
    _outputs(cal, None, "the selection profile to write (YAML; scenarios name it as selection: {profile: PATH})",
             required=True)
    cal.add_argument("--name", default=None, help="the profile's name (default: the --out file's stem)")
    cal.add_argument("--every", type=COUNT, default=1, help="encode every N-th image only")
    cal.add_argument("--width", type=PIXELS, default=512, help="model input width (pixels)")
    cal.add_argument("--height", type=PIXELS, default=384, help="model input height before the top-half crop")
    cal.add_argument("--seed", type=SEED, default=0, help="seed of the degenerate views' random draws")
    cal.add_argument("--quiet", action="store_true", help="no progress bar")
    cal.set_defaults(handler="calibrate")


def _add_gate(sub) -> None:
    g = sub.add_parser("gate", help="the CI regression gate: run the CI scenarios, compare with the baseline")
    g.add_argument("--update", action="store_true",
                   help="rewrite scenarios/ci_baseline.json: the figures and their spread under the nuisances "
                        "(sensor seeds, threads, precision, CPU kind); about six gate runs")
    g.add_argument("--add-machine", metavar="NAME", default=None,
                   help="run the gate here and fold it into scenarios/ci_baseline.json as one more nuisance named "
                        "NAME (another CPU kind, measured): the figures stay, the spreads widen to cover it")
    g.add_argument("--extend", nargs="+", metavar="SCENARIO", default=None,
                   help="record gate scenarios the baseline lacks (nominal run and this machine's nuisances) and add "
                        "them to scenarios/ci_baseline.json; their figures are compared once --add-machine has run "
                        "on the other CPU kind, their orderings at once")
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
    g.set_defaults(handler="gate")


def _add_bench(sub) -> None:
    b = sub.add_parser("bench", help="measure speeds and print JSON")
    b.add_argument("what", choices=["sim", "labels", "learn", "gym", "loop", "sweep"])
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
    b.add_argument("--methods", type=_methods, default=("alter",),
                   help="loop: the methods to run, comma-separated, or 'all' for the scenario's (default: alter)")
    _recipe_flag(b, None)
    b.set_defaults(handler="bench")


def _image_size(text: str) -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    if not sep or not w.isdigit() or not h.isdigit() or not (16 <= int(w) <= 4096 and 16 <= int(h) <= 4096):
        raise argparse.ArgumentTypeError(f"'{text}': expected WIDTHxHEIGHT in pixels, e.g. 512x384 (16..4096)")
    return int(w), int(h)


def _add_replay(sub) -> None:
    rp = sub.add_parser("replay", help="run ALTER (labels, online learning) on a sensor log or a ROS 1/2 bag")
    rp.add_argument("source", help="a ROS 2 bag directory, a ROS 1 .bag file or a sensor log directory")
    _outputs(rp, None, "output directory (labels, predictions, report)", required=True)
    rp.add_argument("--lidar", default="/velodyne_points", help="bag: PointCloud2 topic (default /velodyne_points)")
    rp.add_argument("--camera", default="/camera/image_raw",
                    help="bag: Image or CompressedImage topic (default /camera/image_raw)")
    rp.add_argument("--odom", default="/odom", help="bag: nav_msgs/Odometry topic (default /odom)")
    rp.add_argument("--camera-info", default=None,
                    help="bag: CameraInfo topic (default: the camera topic's sibling camera_info)")
    rp.add_argument("--extrinsics", default=None, metavar="FILE",
                    help="bag: YAML/JSON with T_base_lidar and/or T_base_camera (4x4), instead of /tf_static")
    rp.add_argument("--cloud-stamp", choices=("auto", "start", "end"), default="auto",
                    help="bag: what a cloud's header stamp marks, the sweep's first or last firing (default: told "
                         "from when the clouds arrived)")
    rp.add_argument("--rectified", action="store_true",
                    help="bag: the images are rectified (image_rect): intrinsics from CameraInfo's P, D ignored")
    rp.add_argument("--sweep-period", type=_number(float, 0.01, 1.0), default=None,
                    help="bag: seconds per LiDAR revolution (default: the clouds' median interval)")
    rp.add_argument("--image-size", type=_image_size, default=None, metavar="WxH",
                    help="resize images to this (default: as recorded; width and half the height must be "
                         "multiples of 32)")
    rp.add_argument("--profile", default="paper", help="selection profile (scenarios/selection: paper, lite0-sim)")
    _recipe_flag(rp, "paper")
    rp.add_argument("--steps", type=_number(int, 1, 10_000), default=None,
                    help="training steps per 10 s cycle (default: the recipe's)")
    rp.add_argument("--seed", type=SEED, default=0, help="seed of the new heads")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rp.set_defaults(handler="replay")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="alter-sim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in (_add_preview, _add_labels, _add_run, _add_list, _add_tables, _add_record, _add_distances, _add_realism,
                _add_calibrate, _add_gate, _add_bench, _add_replay, _add_sweep):
        add(sub)
    return parser
