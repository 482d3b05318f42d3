"""Command lines whose JSON output was recorded before the engine restructuring.

``python tests/golden/cases.py --record`` rewrites ``outputs.json`` from the current code; it
was run once on the code before the restructuring, and the test asserts that every command
still prints exactly the recorded output (bit-identical results for the same seed).
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
from pathlib import Path

HERE = Path(__file__).parent
OUTPUTS = HERE / "outputs.json"

SIM = ["simulate", "--json", "--threads", "2"]
CASES: dict[str, list[str]] = {
    "sim-default": [*SIM, "--vmax", "2", "--p", "0.5", "--length", "300", "--density", "0.2",
                    "--steps", "600", "--warmup", "200", "--seed", "11"],
    "sim-all-r2341": [*SIM, "--vmax", "3", "--p", "0.25", "--length", "257", "--density", "0.3",
                      "--steps", "500", "--warmup", "100", "--seed", "3", "--ordering", "R2341",
                      "--observables", "flow,detector,headway,jams,correlation,clusters",
                      "--correlation-range", "7", "--cluster-size", "3", "--sample-every", "3"],
    "sim-all-r1234": [*SIM, "--vmax", "2", "--p", "0.1", "--length", "101", "--cars", "40",
                      "--steps", "400", "--warmup", "50", "--seed", "5",
                      "--observables", "flow,detector,headway,jams,correlation,clusters",
                      "--cluster-size", "2", "--sample-every", "1", "--replicas", "3"],
    "sim-p0": [*SIM, "--vmax", "5", "--p", "0", "--length", "200", "--density", "0.1",
               "--steps", "300", "--warmup", "100", "--seed", "1", "--init", "megajam"],
    "sim-p1": [*SIM, "--vmax", "4", "--p", "1", "--length", "150", "--density", "0.4",
               "--steps", "300", "--warmup", "100", "--seed", "2", "--init", "homogeneous"],
    "sim-one-replica": [*SIM, "--vmax", "1", "--p", "0.5", "--length", "500", "--density",
                        "0.5", "--steps", "1000", "--warmup", "100", "--seed", "9",
                        "--replicas", "1", "--init", "random-velocities"],
    "sim-string": [*SIM, "--vmax", "2", "--p", "0.3", "--init", "..1..2...0.1....2.",
                   "--steps", "200", "--warmup", "10", "--seed", "4"],
    "sim-long-ring": [*SIM, "--vmax", "5", "--p", "0.25", "--length", "5000", "--density",
                      "0.15", "--steps", "200", "--warmup", "100", "--seed", "8"],
    "theory-mf": ["theory", "mf", "--vmax", "3", "--p", "0.3", "--density", "0.1,0.5",
                  "--json"],
    "theory-pmf": ["theory", "pmf", "--vmax", "2", "--p", "0.5", "--density", "0.2,0.6",
                   "--json"],
    "theory-cluster": ["theory", "cluster", "--vmax", "2", "--p", "0.5", "--n", "3",
                       "--density", "0.1:0.5:0.2", "--json"],
    "theory-comf": ["theory", "comf", "--vmax", "2", "--p", "0.25", "--density", "0.1,0.3",
                    "--json"],
    "theory-exact": ["theory", "exact", "--vmax", "1", "--p", "0.25", "--density", "0.3,0.5",
                     "--json"],
    "exact-ring": ["exact", "--vmax", "2", "--p", "0.5", "--length", "8", "--cars", "3",
                   "--json"],
}  # fmt: skip


def run_case(args: list[str]) -> object:
    """The parsed JSON that ``nasch ARGS`` prints."""
    from nasch.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(args)
    assert code == 0, args
    return json.loads(buf.getvalue())


def spacetime_rows() -> list[list[int]]:
    """A seeded space-time diagram, through the API."""
    from nasch.simulate import spacetime

    return spacetime(3, 0.4, length=60, density=0.3, steps=40, warmup=20, seed=6).tolist()


def record() -> None:
    data = {name: run_case(args) for name, args in CASES.items()}
    data["spacetime"] = spacetime_rows()
    OUTPUTS.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    if "--record" in sys.argv:
        record()
