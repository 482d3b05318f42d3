"""``nasch spacetime``: the space-time diagram of one ring, as text or as an image."""

from __future__ import annotations

import argparse

import numpy as np

from ._common import nonnegative_int, positive_int
from .simulate import add_ring_arguments, check_ring_arguments


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "spacetime",
        help="space-time diagram (text, or an image with --out)",
        description=(
            "Run one ring and show its cells over time: each row one time step, '.' an empty "
            "cell, a digit a car's velocity; --out FILE.png draws it (cars dark, time down)."
        ),
    )
    add_ring_arguments(parser)
    parser.add_argument("--steps", type=positive_int, default=200, help="rows (time steps)")
    parser.add_argument("--warmup", type=nonnegative_int, default=0, help="steps before row 0")
    parser.add_argument("--out", help="image file (png, pdf, svg) instead of text")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..simulate import spacetime

    check_ring_arguments(args)
    diagram = spacetime(
        args.vmax,
        args.p,
        length=args.length,
        density=args.density,
        cars=args.cars,
        steps=args.steps,
        warmup=args.warmup,
        seed=args.seed,
        init=args.init,
    )
    if args.out:
        figure = plot_spacetime(diagram, vmax=args.vmax)
        figure.savefig(args.out, dpi=150, bbox_inches="tight")
        return 0
    for row in diagram:
        print("".join("." if v < 0 else (str(v) if v <= 9 else "*") for v in row.tolist()))
    return 0


def plot_spacetime(diagram: np.ndarray, *, vmax: int):
    """A matplotlib Figure of a space-time diagram (``-1`` empty, else the velocity).

    Cars are drawn dark (stopped cars darkest), empty cells white; time runs downwards.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps, length = diagram.shape
    shade = np.where(diagram < 0, 0.0, 1.0 - 0.6 * diagram / max(vmax, 1))
    fig, ax = plt.subplots(figsize=(min(12, 2 + length / 80), min(10, 2 + steps / 80)))
    ax.imshow(shade, cmap="Greys", vmin=0, vmax=1, aspect="auto", interpolation="nearest")
    ax.set_xlabel("cell")
    ax.set_ylabel("time step")
    return fig
