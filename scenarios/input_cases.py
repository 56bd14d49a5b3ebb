"""The hostile inputs of issue 21, as cases ``scenarios.input_audit`` runs: each builds its input files in a
scratch directory and names the command line to run there, the exit code it must give (2: refused, on one
line) and, where user data is at stake, how to see that it is intact."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from sim.world.biome import resolve_biome_path

CLI = [sys.executable, "-m", "scenarios.cli"]
TINY = {"name": "tiny", "route": [{"biome": "hill", "length_m": 300}], "duration_s": 3,
        "camera": {"width": 64, "height": 64, "hz": 1.0}, "evaluation": [{"start_s": 0, "end_s": 3}],
        "methods": ["lidar_only", "ssl_labels"]}


@dataclass(frozen=True)
class Case:
    name: str
    argv: Callable[[Path], list[str]]
    expect: int = 2
    kept: Callable[[Path], bool] = field(default=lambda work: True)


def _scenario(work: Path, name: str = "s.yaml", **changes) -> str:
    doc = json.loads(json.dumps(TINY))
    for dotted, value in changes.items():
        *parents, key = dotted.split("__")
        node = doc
        for p in parents:
            node = node[int(p)] if isinstance(node, list) else node[p]
        node[int(key) if isinstance(node, list) else key] = value
    (work / name).write_text(yaml.safe_dump(doc))
    return name


def _text(work: Path, name: str, text: str | bytes) -> str:
    (work / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    return name


def _biome(work: Path, edit: Callable[[dict], None], name: str = "b.yaml") -> str:
    doc = yaml.safe_load(resolve_biome_path("forest").read_text())
    edit(doc)
    (work / name).write_text(yaml.safe_dump(doc))
    return name


def _user_dir(work: Path) -> str:
    (work / "mine").mkdir()
    (work / "mine" / "thesis.txt").write_text("years of work")
    return "mine"


def _user_dir_kept(work: Path) -> bool:
    return sorted(p.name for p in (work / "mine").iterdir()) == ["thesis.txt"]


def _marked_with_notes(work: Path, listed: bool = False) -> str:
    """A directory alter-sim wrote (its marker) to which the user added ``notes.md`` (``listed``: the marker
    lists it, as if alter-sim had written it)."""
    from sim.output_dir import mark

    (work / "marked").mkdir()
    (work / "marked" / "report.md").write_text("old report")
    if listed:
        (work / "marked" / "notes.md").write_text("mine")
    mark(work / "marked")
    (work / "marked" / "notes.md").write_text("mine")
    return "marked"


def _fifo_image(d: Path) -> None:
    import os

    (d / "images" / "000000.png").unlink()
    os.mkfifo(d / "images" / "000000.png")


def _zero_poses(n: int) -> Callable[[Path], None]:
    """An odometry index of ``n`` all-zero poses (deflated to a few MB), counted as such in log.json."""
    def apply(d: Path) -> None:
        np.savez_compressed(d / "odometry.npz", t=np.zeros(n), T_world_base=np.zeros((n, 4, 4)),
                            velocity_world=np.zeros((n, 3)))
        _meta(lambda m: m["counts"].update(odometry=n))(d)
    return apply


def _link(work: Path, target: str, name: str = "link") -> str:
    (work / name).symlink_to(target)
    return name


def _log(work: Path, broken: Callable[[Path], None] | None = None) -> str:
    """A small well-formed sensor log (two poses, frames and sweeps of synthetic data), then ``broken``."""
    d = work / "log"
    (d / "images").mkdir(parents=True)
    (d / "sweeps").mkdir()
    eye = np.tile(np.eye(4), (2, 1, 1))
    k = np.tile(np.array([[100.0, 0, 32], [0, 100, 24], [0, 0, 1]]), (2, 1, 1))
    np.savez(d / "odometry.npz", t=np.array([0.0, 0.1]), T_world_base=eye, velocity_world=np.zeros((2, 3)))
    np.savez(d / "camera.npz", t=np.array([0.0, 0.1]), K=k, T_world_camera=eye)
    np.savez(d / "lidar.npz", t_start=np.array([0.0, 0.1]), t_end=np.array([0.1, 0.2]), t_arrival=np.array([0.1, 0.2]))
    import cv2

    for i in range(2):
        cv2.imwrite(str(d / "images" / f"{i:06d}.png"), np.zeros((48, 64, 3), np.uint8))
        np.savez(d / "sweeps" / f"{i:06d}.npz", points_lidar=np.ones((5, 3), np.float32),
                 time_offset_s=np.zeros(5, np.float32), ring=np.zeros(5, np.uint8))
    meta = {"format": "alter-sensor-log", "version": 1, "T_base_lidar": np.eye(4).tolist(),
            "counts": {"odometry": 2, "camera": 2, "lidar": 2}, "source": {}, "truth": False}
    (d / "log.json").write_text(json.dumps(meta))
    if broken is not None:
        broken(d)
    return "log"


def _meta(edit: Callable[[dict], object]) -> Callable[[Path], None]:
    def apply(d: Path) -> None:
        meta = json.loads((d / "log.json").read_text())
        out = edit(meta)
        (d / "log.json").write_text(json.dumps(meta if out is None else out))
    return apply


def _truncate(name: str) -> Callable[[Path], None]:
    def apply(d: Path) -> None:
        data = (d / name).read_bytes()
        (d / name).write_bytes(data[: len(data) // 2])
    return apply


def _array(stream: str, key: str, value: object) -> Callable[[Path], None]:
    def apply(d: Path) -> None:
        with np.load(d / f"{stream}.npz") as z:
            arrays = {k: z[k] for k in z.files}
        arrays[key] = value
        np.savez(d / f"{stream}.npz", **arrays)
    return apply


def _env(code: str) -> list[str]:
    """A Python snippet against the environment; a refused input prints its one line and exits 2."""
    prelude = ("import sys, numpy as np, gymnasium as gym, sim\n"
               "env = gym.make('AlterSim/OffroadDrive-v0', width=32, height=24, route_m=150.0)\n"
               "env.reset(seed=0, options={'biome': 'hill'})\n"
               "def refused(call):\n"
               "    try:\n"
               "        call()\n"
               "    except (ValueError, TypeError) as exc:\n"
               "        print(f'{type(exc).__name__}: {exc}', file=sys.stderr); sys.exit(2)\n"
               "    sys.exit(0)\n")
    return [sys.executable, "-c", prelude + code]


def _nest(work: Path) -> str:
    return _text(work, "deep.yaml", "[" * 50_000)


CASES: list[Case] = [
    # 1. data loss
    Case("run --out an existing user directory", lambda w: CLI + ["run", _scenario(w), "--out", _user_dir(w)],
         kept=_user_dir_kept),
    Case("run --out an existing user directory --overwrite",
         lambda w: CLI + ["run", _scenario(w), "--out", _user_dir(w), "--overwrite"], kept=_user_dir_kept),
    Case("run --out ..", lambda w: CLI + ["run", _scenario(w), "--out", ".."]),
    Case("record --out an existing user directory",
         lambda w: CLI + ["record", "--biome", "hill", "--out", _user_dir(w)], kept=_user_dir_kept),
    Case("preview --out an existing user directory",
         lambda w: CLI + ["preview", "--biome", "hill", "--out", _user_dir(w)], kept=_user_dir_kept),
    Case("tables --out an existing user directory --resume",
         lambda w: CLI + ["tables", "--out", _user_dir(w), "--resume"], kept=_user_dir_kept),
    Case("gate --out an existing user directory --overwrite",
         lambda w: CLI + ["gate", "--out", _user_dir(w), "--overwrite"], kept=_user_dir_kept),
    Case("run --out a marked directory holding the user's notes --overwrite",
         lambda w: CLI + ["run", _scenario(w), "--out", _marked_with_notes(w), "--overwrite"],
         kept=lambda w: (w / "marked" / "notes.md").read_text() == "mine"),
    Case("run marked/s.yaml --out marked --overwrite (the input inside the output)",
         lambda w: CLI + ["run", _scenario(w, name=_marked_with_notes(w) + "/s.yaml"), "--out", "marked",
                          "--overwrite"], kept=lambda w: (w / "marked" / "s.yaml").is_file()),
    Case("distances --json a user's JSON file --overwrite",
         lambda w: CLI + ["distances", _log(w), "--json", _text(w, "mine.json", '{"a": 1}'), "--overwrite"],
         kept=lambda w: (w / "mine.json").read_text() == '{"a": 1}'),
    Case("gate --inject nonsense --overwrite on its own output",
         lambda w: CLI + ["gate", "--inject", "nonsense", "--overwrite", "--out", _marked_with_notes(w, listed=True)],
         kept=lambda w: (w / "marked" / "notes.md").is_file()),
    # 2. outputs checked first
    Case("run --out an existing file", lambda w: CLI + ["run", _scenario(w), "--out", _text(w, "f.txt", "x")],
         kept=lambda w: (w / "f.txt").read_text() == "x"),
    Case("run --out /proc/x", lambda w: CLI + ["run", _scenario(w), "--out", "/proc/x"]),
    Case("run --out a dangling symbolic link", lambda w: CLI + ["run", _scenario(w), "--out", _link(w, "nowhere")]),
    Case("run --out a link to a user directory --overwrite",
         lambda w: CLI + ["run", _scenario(w), "--out", _link(w, _user_dir(w)), "--overwrite"], kept=_user_dir_kept),
    Case("distances --json under a self-looping link", lambda w: CLI + ["distances", _log(w), "--json",
                                                                          _link(w, "link") + "/x.json"]),
    # 3. the shortest valid run
    Case("a valid 3-frame scenario (runs; report written)", lambda w: CLI + ["run", _scenario(w), "--out", "r",
                                                                              "--quiet"], expect=0,
         kept=lambda w: (w / "r" / "report.md").is_file()),
    # 4. methods: []
    Case("methods: []", lambda w: CLI + ["run", _scenario(w, methods=[])]),
    # 5. sizes
    Case("route length_m: 1e9", lambda w: CLI + ["run", _scenario(w, route__0__length_m=1e9)]),
    Case("route of 2 x 6 km", lambda w: CLI + ["run", _scenario(w, route=[{"biome": "hill", "length_m": 6000}] * 2)]),
    Case("biome density_per_ha: 1.0e6", lambda w: CLI + ["preview", "--biome", _biome(
        w, lambda d: d["trees"].update(density_per_ha=1.0e6))]),
    Case("biome density_per_ha: 1e9 (YAML text)", lambda w: CLI + ["preview", "--biome", _text(
        w, "b.yaml", resolve_biome_path("forest").read_text().replace("density_per_ha: 140.0",
                                                                      "density_per_ha: 1e9"))]),
    Case("route of 3 km (more tiles than MuJoCo's renderer takes)",
         lambda w: CLI + ["run", _scenario(w, route__0__length_m=3000.0)]),
    Case("record --seconds 300 (its world too big to render)",
         lambda w: CLI + ["record", "--biome", "hill", "--seconds", "300", "--out", "x"]),
    Case("dense biome (900/ha) over 1.5 km", lambda w: CLI + ["run", _scenario(w, route__0__biome=_biome(
        w, lambda d: (d["trees"].update(density_per_ha=900.0), d["bushes"].update(density_per_ha=900.0))),
        route__0__length_m=1500.0)]),
    Case("preview --seconds 1e9", lambda w: CLI + ["preview", "--biome", "hill", "--seconds", "1e9"]),
    Case("record --seconds 1000 (route over the limit)", lambda w: CLI + ["record", "--biome", "hill", "--seconds",
                                                                          "1000", "--out", "x"]),
    Case("env reset route length_m 1e8", lambda w: _env(
        "refused(lambda: env.reset(options={'route': [{'biome': 'hill', 'length_m': 1e8}]}))")),
    # 6. broken logs
    Case("distances: log.json a list", lambda w: CLI + ["distances", _log(w, _meta(lambda m: [m]))]),
    Case("distances: no T_base_lidar", lambda w: CLI + ["distances", _log(w, _meta(lambda m: m.pop("T_base_lidar")
                                                                                   and None))]),
    Case("distances: truncated camera.npz", lambda w: CLI + ["distances", _log(w, _truncate("camera.npz"))]),
    Case("distances: a scalar array", lambda w: CLI + ["distances", _log(w, _array("odometry", "t", np.float64(3)))]),
    Case("distances: a wrong-shaped matrix", lambda w: CLI + ["distances", _log(w, _array("camera", "K",
                                                                                          np.zeros((2, 3))))]),
    Case("distances: an object array", lambda w: CLI + ["distances", _log(w, _array(
        "lidar", "t_end", np.array([None, None], dtype=object)))]),
    Case("distances: an image that is a FIFO (would block)", lambda w: CLI + ["distances", _log(w, _fifo_image)]),
    Case("distances: a compressed odometry index of 500 k zero poses (the most)", lambda w: CLI + ["distances", _log(
        w, _zero_poses(500_000))]),
    # 7. one line
    Case("binary biome file", lambda w: CLI + ["preview", "--biome", _text(w, "b.yaml", bytes(range(256)) * 4)]),
    Case("biome YAML syntax error",
         lambda w: CLI + ["preview", "--biome", _text(w, "b.yaml", "name: x\nterrain: [\n")]),
    Case("50,000 nested brackets", lambda w: CLI + ["run", _nest(w)]),
    Case("--seed -1", lambda w: CLI + ["run", _scenario(w), "--seed", "-1"]),
    Case("--seed 1e30", lambda w: CLI + ["run", _scenario(w), "--seed", "1e30"]),
    Case("--seed 10**30", lambda w: CLI + ["run", _scenario(w), "--seed", str(10**30)]),
    Case("length_m: .inf", lambda w: CLI + ["run", _scenario(w, route__0__length_m=float("inf"))]),
    Case("record --seconds nan", lambda w: CLI + ["record", "--biome", "hill", "--seconds", "nan", "--out", "x"]),
    Case("preview --seconds nan", lambda w: CLI + ["preview", "--biome", "hill", "--seconds", "nan"]),
    Case("speed_mps: NaN", lambda w: CLI + ["run", _scenario(w, speed_mps=float("nan"))]),
    Case("scenario YAML syntax error", lambda w: CLI + ["run", _text(w, "s.yaml", "name: t\nroute: [{biome: x\n")]),
    # 8. nonsense
    Case("biome colour [2.5, -1, 0.5]", lambda w: CLI + ["preview", "--biome", _biome(
        w, lambda d: d["sky"].update(zenith=[2.5, -1, 0.5]))]),
    Case("biome colour NaN", lambda w: CLI + ["preview", "--biome", _biome(
        w, lambda d: d["sky"].update(zenith=[float("nan"), 0.5, 0.5]))]),
    Case("biome height_m [16, -6]", lambda w: CLI + ["preview", "--biome", _biome(
        w, lambda d: d["trees"].update(height_m=[16, -6]))]),
    Case("biome height_m [16, 6] (reversed)", lambda w: CLI + ["preview", "--biome", _biome(
        w, lambda d: d["trees"].update(height_m=[16, 6]))]),
    Case("scenario naming a broken biome", lambda w: CLI + ["run", _scenario(
        w, route__0__biome=_biome(w, lambda d: d["trees"].update(density_per_ha="lots")))]),
    Case("train_seconds: .inf", lambda w: CLI + ["run", _scenario(w, training={"train_seconds": float("inf")})]),
    Case("merge keys (<<) parse; the error is the file's own", lambda w: CLI + ["run", _text(
        w, "s.yaml", "base: &b {start_s: 0, end_s: 3}\n" + yaml.safe_dump({**TINY, "methods": []}).replace(
            "evaluation:\n- end_s: 3\n  start_s: 0\n", "evaluation:\n- <<: *b\n"))]),
    Case("duplicate YAML keys",
         lambda w: CLI + ["run", _text(w, "s.yaml", yaml.safe_dump(TINY) + "seed: 3\nseed: 4\n")]),
    Case("biome number as a string '8'", lambda w: CLI + ["preview", "--biome", _biome(
        w, lambda d: d["trees"].update(density_per_ha="8"))]),
    Case("pretrained names the scenario itself", lambda w: CLI + ["run", _scenario(w, pretrained=["s.yaml"])]),
    # 9. late checks
    Case("distances --window 0", lambda w: CLI + ["distances", _log(w), "--window", "0"]),
    Case("distances --json /proc/x", lambda w: CLI + ["distances", _log(w), "--json", "/proc/x"]),
    Case("preview --seconds -1", lambda w: CLI + ["preview", "--biome", "hill", "--seconds", "-1"]),
    # 10. the environment
    Case("env action NaN", lambda w: _env("refused(lambda: env.step(np.array([np.nan, 0.0])))")),
    Case("env action inf", lambda w: _env("refused(lambda: env.step(np.array([np.inf, 0.0])))")),
    Case("env action None", lambda w: _env("refused(lambda: env.step(None))")),
    Case("env unknown fault field", lambda w: _env(
        "refused(lambda: env.reset(options={'faults': [{'type': 'mud', 'start_s': 1, 'end_s': 2, 'colour': 3}]}))")),
    Case("env fault without end_s", lambda w: _env(
        "refused(lambda: env.reset(options={'faults': [{'type': 'mud', 'start_s': 1}]}))")),
    Case("env options a list", lambda w: _env("refused(lambda: env.reset(options=[('biome', 'hill')]))")),
    Case("env step after a failed reset", lambda w: _env(
        "try:\n    env.reset(options={'faults': [{'type': 'mud'}]})\nexcept ValueError:\n    pass\n"
        "env.step(np.zeros(2)); sys.exit(0)"), expect=0),
    Case("env never closed", lambda w: _env("env.step(np.zeros(2))\nsys.exit(0)"), expect=0),
]
