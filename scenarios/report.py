"""A run directory: ``metrics.json``, ``report.md`` (the paper's table layout), ``miou_over_time.png``,
``source_over_time.png`` (ALTER's source with the fault windows shaded, as the paper's Fig. 6) and
``samples.png`` (image | truth | ALTER | LiDAR-only | labels)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from scenarios.methods import COLOURS, LABELS, METHODS, online  # noqa: E402
from scenarios.metrics import classes  # noqa: E402
from scenarios.palette import classes_rgb  # noqa: E402
from scenarios.schema import Scenario  # noqa: E402
from sim.world.classes import Traversability  # noqa: E402

FAULT_COLOURS = {"camera_dropout": "k", "mud": "saddlebrown", "frozen_frame": "slategrey", "glare": "gold",
                 "lidar_dropout": "purple", "dead_rings": "purple", "dust": "tan", "odometry_drift": "teal",
                 "odometry_jump": "teal"}


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.3f}"


def table_md(sc: Scenario, metrics: dict) -> str:
    rows = ["| Method | mIoU-10 | mIoU-H | mIoU-10 F15 | mIoU-H F15 | mIoU-H after F15 | LiDAR fallback "
            "| first head (s) |", "|---|---|---|---|---|---|---|---|"]
    for m in sc.methods:
        r = metrics["methods"][m]
        rows.append(f"| {LABELS[m]} | {_fmt(r['miou_10'])} | {_fmt(r['miou_h'])} | {_fmt(r['miou_10_f15'])} | "
                    f"{_fmt(r['miou_h_f15'])} | {_fmt(r.get('miou_h_after_f15'))} | "
                    f"{_fmt(r['lidar_fallback_fraction'])} | {_fmt(r.get('time_to_first_usable_head_s'))} |")
    return "\n".join(rows) + start_lines(sc, metrics)


def start_lines(sc: Scenario, metrics: dict) -> str:
    """For a method run from each pretrained head: that its row is their mean, and each run's figures."""
    lines = []
    for m in sc.methods:
        runs = metrics["methods"][m].get("starts")
        if runs:
            each = "; ".join(f"from head {k}: mIoU-H {_fmt(r['miou_h'])}, F15 {_fmt(r['miou_h_f15'])}"
                             for k, r in enumerate(runs))
            lines.append(f"- {LABELS[m]}: the mean of its runs from each pretrained head ({each}); the plots, "
                         f"its heads, cycles and returns are those of its run from head 0.")
    return "\n\n" + "\n".join(lines) if lines else ""


def fault_table(sc: Scenario, metrics: dict) -> str:
    """mIoU-H and LiDAR share per fault window: during, the 15 s after, and the evaluated rest."""
    if "faults" not in metrics:
        return ""
    methods = online(sc.methods)
    cols = []
    for w in metrics["faults"]["windows"]:
        for phase in ("during", "after_15s"):
            cols.append((f"{w['type']} {w['start_s']:g}-{w['end_s']:g} s {phase.replace('_', ' ')}", w[phase]))
    cols.append(("rest (evaluated)", metrics["faults"]["rest"]))
    head = "| Method | " + " | ".join(c for c, _ in cols) + " |"
    rows = [head, "|---|" + "---|" * len(cols)]
    for m in methods:
        cells = [f"{_fmt(d[m]['miou_h'])} ({_fmt(d[m]['lidar_fallback_fraction'])})" for _, d in cols]
        rows.append(f"| {LABELS[m]} | " + " | ".join(cells) + " |")
    return ("Per fault window: mIoU-H (share of frames served by LiDAR):\n\n" + "\n".join(rows)
            + switch_lines(metrics["faults"]["windows"]))


def switch_lines(windows: list[dict]) -> str:
    """When ALTER-family methods fell back to LiDAR in each fault, and when a visual head served again."""
    lines = []
    for w in windows:
        for m, s in w.get("switches", {}).items():
            first = f"from frame {s['lidar_from_frame']}" if s["lidar_from_frame"] else "never during it"
            back = (f"{s['visual_head_after_s']:g} s after it ends" if s["visual_head_after_s"] is not None
                    else "not again before the drive ended")
            lines.append(f"- {w['type']} {w['start_s']:g}-{w['end_s']:g} s, {LABELS[m]}: LiDAR {first}; "
                         f"a visual head {back}")
    return "\n\nSwitches:\n\n" + "\n".join(lines) if lines else ""


def return_lines(sc: Scenario, metrics: dict) -> str:
    """On each return to a biome driven before, when each ALTER-family method served that biome's head again."""
    lines = []
    for m in sc.methods:
        for r in metrics["methods"][m].get("returns", []):
            when = (f"again from frame {r['served_at_frame']} ({r['served_after_s']:g} s after entering)"
                    if r["served_at_frame"] is not None else "not again in the segment")
            lines.append(f"- back in {r['biome']} at {r['entered_s']:g} s, {LABELS[m]}: {r['head'] or 'LiDAR'} "
                         f"(what served there before) {when}")
    return "Returns:\n\n" + "\n".join(lines) if lines else ""


def write_report(out: Path, sc: Scenario, metrics: dict, scoring) -> None:
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    _plot_miou(out / "miou_over_time.png", sc, scoring.timeline)
    _plot_sources(out / "source_over_time.png", sc, scoring.timeline)
    _plot_samples(out / "samples.png", sc, scoring.samples)
    by_range = {m: metrics["methods"][m]["miou_by_range"].values() for m in sc.methods}
    ranges = "\n".join(f"| {LABELS[m]} | " + " | ".join(_fmt(v) for v in by_range[m]) + " |" for m in sc.methods)
    bins = " | ".join(next(iter(metrics["methods"].values()))["miou_by_range"])
    windows = ", ".join(f"{w.start_s:g}-{w.end_s:g} s" for w in sc.evaluation)
    faults = ", ".join(f"{f.type} {f.start_s:g}-{f.end_s:g} s" for f in sc.faults) or "none"
    text = f"""# {sc.name}

{sc.description}

Seed {sc.seed}; route {' -> '.join(f"{s.biome} seq {s.sequence} ({s.length_m:g} m)" for s in sc.route)} at
{sc.speed_mps:g} m/s; camera {sc.camera.width}x{sc.camera.height} at {sc.camera.hz:g} Hz; evaluated {windows};
faults: {faults}; pretrained on: {', '.join(sc.pretrained) or 'nothing (a fresh head)'}; training budget
{sc.training.steps_per_cycle} steps per cycle; model selection CD_new {sc.selection.cd_new:g}, CD_LiDAR
{sc.selection.cd_lidar:g}.

Simulated {metrics['sim_s']:.1f} s in {metrics['wall_s']:.0f} s of wall time (real-time factor of the loop
{metrics['realtime_factor']:.2f}).

{table_md(sc, metrics)}

\\* the near-to-far labels themselves (they use future data), scored on their own labelled pixels.
F15: the first 15 s after entering each route segment; after F15: the rest of each segment, once a method
had time to adapt. mIoU-10: beyond 10 m where every method predicts.

mIoU by range (each method's own predicted pixels):

| Method | {bins} |
|---|{'---|' * len(next(iter(metrics['methods'].values()))['miou_by_range'])}
{ranges}

{fault_table(sc, metrics)}

{return_lines(sc, metrics)}

![mIoU over time](miou_over_time.png)

![ALTER's source over time](source_over_time.png)

![samples](samples.png)
"""
    (out / "report.md").write_text(text)


def _shade(ax, sc: Scenario) -> None:
    seen = set()
    for f in sc.faults:
        ax.axvspan(f.start_s, f.end_s, color=FAULT_COLOURS.get(f.type, "k"), alpha=0.15,
                   label=None if f.type in seen else f.type.replace("_", " "))
        seen.add(f.type)
    for i, w in enumerate(sc.evaluation):
        ax.axvspan(w.start_s, w.end_s, color="C2", alpha=0.06, label="evaluated" if i == 0 else None)


def running_mean(v: np.ndarray, k: int) -> np.ndarray:
    """The mean of the finite values of ``v`` over a centred window of ``k`` (fewer for a short ``v``; NaN
    where the window holds none): same length as ``v``."""
    if len(v) == 0:
        return v.astype(float)
    k = min(k, len(v))
    ones = np.ones(k)
    total = np.convolve(np.nan_to_num(v), ones, "same")
    count = np.convolve(np.isfinite(v).astype(float), ones, "same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / np.maximum(count, 1e-9), np.nan)[: len(v)]


def _plot_miou(path: Path, sc: Scenario, tl) -> None:
    fig, ax = plt.subplots(figsize=(10, 4), dpi=90)
    _shade(ax, sc)
    t = np.array(tl.t)
    for i, (m, vals) in enumerate(tl.miou.items()):
        v = np.array([np.nan if x is None else x for x in vals], float)
        # every other line dashed and each above the next, so a method that scores exactly as the one drawn
        # after it (the unadapted model serving LiDAR) still shows, in dashes over it
        ax.plot(t, running_mean(v, 5), color=COLOURS[m], label=LABELS[m], lw=1.6, ls="--" if i % 2 else "-",
                zorder=10 - i)
    _segment_lines(ax, tl)
    ax.set(xlabel="simulated time (s)", ylabel="frame mIoU-H (5-frame mean)", ylim=(0, 1), xlim=(0, sc.seconds))
    ax.legend(fontsize=7, ncol=3, loc="lower left")
    ax.set_title(f"{sc.name}: mIoU over time")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _segment_lines(ax, tl) -> None:
    seg = np.array(tl.segment)
    for i in np.nonzero(np.diff(seg))[0]:
        ax.axvline(tl.t[i + 1], color="k", ls="--", lw=0.8)
        ax.text(tl.t[i + 1], 0.98, f" segment {seg[i + 1]}", fontsize=7, va="top")


def _plot_sources(path: Path, sc: Scenario, tl) -> None:
    names = [m for m in tl.source]
    fig, axes = plt.subplots(max(len(names), 1), 1, figsize=(10, 1.6 + 1.1 * len(names)), dpi=90, squeeze=False)
    t = np.array(tl.t)
    for ax, m in zip(axes[:, 0], names, strict=False):
        src = tl.source[m]
        levels = sorted({s for s in src}, key=lambda s: (s != "lidar", s))
        y = np.array([levels.index(s) for s in src])
        _shade(ax, sc)
        ax.step(t, y, where="post", color=COLOURS[m])
        ax.scatter(t, y, s=6, color=COLOURS[m])
        ax.set_yticks(range(len(levels)), [s.replace("lidar", "LiDAR") for s in levels], fontsize=7)
        ax.set_ylim(-0.5, len(levels) - 0.5)
        ax.set_xlim(0, sc.seconds)
        ax.set_ylabel(LABELS[m], fontsize=7)
    if axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[0, 0].set_title(f"{sc.name}: which model served each frame")
    axes[-1, 0].set_xlabel("simulated time (s)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


NOT_SCORED_RGB = np.array([150, 150, 150], np.uint8)
"""Sky, the vehicle and whatever the metrics never score: grey in every panel of the sample sheet."""


def class_rgb(cls: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Classes (0 low, 1 medium, 2 high, others none) in the truth's colours, white where there are none and
    grey where the truth is never scored (so the sky is not drawn as low cost)."""
    rgb = classes_rgb(cls)
    rgb[truth[: cls.shape[0]] == Traversability.IGNORE] = NOT_SCORED_RGB
    return rgb


def _panel_title(col: str, sample: dict) -> str:
    """A method's name, the model that served the frame (head N or LiDAR) and the frame's mIoU-H."""
    title = LABELS[col]
    source = sample.get("sources", {}).get(col)
    if source is not None and METHODS[col].alter_family:
        title += f": {source.replace('lidar', 'LiDAR')}"
    miou = sample.get("miou", {}).get(col)
    return title + (f" ({miou:.2f})" if miou is not None else "")


def _plot_samples(path: Path, sc: Scenario, samples: list[dict]) -> None:
    cols = ["image", "truth"] + [m for m in sc.methods if METHODS[m].in_samples]
    n = max(len(samples), 1)
    fig, axes = plt.subplots(n, len(cols), figsize=(3.4 * len(cols), 1.5 * n + 0.6), dpi=90, squeeze=False)
    for r, s in enumerate(samples):
        for c, col in enumerate(cols):
            ax = axes[r, c]
            ax.axis("off")
            if col == "image":
                ax.imshow(s["image"])
                ax.set_title(f"t = {s['t']:.1f} s", fontsize=8)
            elif col == "truth":
                ax.imshow(class_rgb(s["truth"], s["truth"]))
                ax.set_title("truth", fontsize=8)
            elif col in s["costs"]:
                ax.imshow(class_rgb(classes(s["costs"][col]), s["truth"]))  # as the metrics class it
                ax.set_title(_panel_title(col, s), fontsize=8)
    fig.suptitle("image | truth | predictions, as the metrics class them: green low (cost < 2.5), yellow medium, "
                 "red high (>= 7.5), white none, grey never scored (sky, vehicle); (frame mIoU-H)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
