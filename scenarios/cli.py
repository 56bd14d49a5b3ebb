"""The ``alter-sim`` command line."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")


def _preview(args: argparse.Namespace) -> int:
    from scenarios.preview import run_preview

    for biome in args.biome:
        print(f"preview: building and driving '{biome}' for {args.seconds:.0f} s ...", flush=True)
        out = run_preview(biome, args.seconds, Path(args.out), seed=args.seed)
        print(f"preview: wrote {out}", flush=True)
    return 0


def _labels(args: argparse.Namespace) -> int:
    from scenarios.label_figure import run_labels

    for biome in args.biome:
        print(f"labels: driving '{biome}' for {args.seconds:.0f} s and labelling its frames ...", flush=True)
        out = run_labels(biome, Path(args.out), seconds=args.seconds, seed=args.seed)
        print(f"labels: wrote {out} and its scores beside it", flush=True)
    return 0


def _bench(args: argparse.Namespace) -> int:
    from scenarios.bench import run_bench

    return run_bench(args.what, Path(args.json) if args.json else None, quick=args.quick)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="alter-sim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("preview", help="drive a biome and write a contact sheet PNG")
    p.add_argument("--biome", action="append", required=True,
                   help="bundled biome name (forest, hill) or a biome YAML path; repeat for several")
    p.add_argument("--seconds", type=float, default=20.0, help="simulated seconds to drive")
    p.add_argument("--out", default="out/preview", help="output directory")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_preview)
    lab = sub.add_parser("labels", help="run ALTER's near-to-far labelling on a drive; write Fig. 3 and scores")
    lab.add_argument("--biome", action="append", required=True, help="bundled biome name or YAML path")
    lab.add_argument("--seconds", type=float, default=30.0, help="simulated seconds to drive")
    lab.add_argument("--out", default="out/labels", help="output directory")
    lab.add_argument("--seed", type=int, default=0)
    lab.set_defaults(func=_labels)
    b = sub.add_parser("bench", help="measure speeds and print JSON")
    b.add_argument("what", choices=["sim", "labels", "learn"])
    b.add_argument("--json", help="also write the figures to this file")
    b.add_argument("--quick", action="store_true", help="a smaller world and fewer repeats (for tests)")
    b.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:
        print(f"alter-sim {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
