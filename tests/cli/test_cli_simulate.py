"""The simulate and spacetime sub-commands through ``main([...])``."""

from __future__ import annotations

import json

import pytest

from nasch.cli import main

GOOD = ["simulate", "--vmax", "2", "--p", "0.5", "--density", "0.2", "--length", "400",
        "--steps", "500", "--warmup", "200", "--replicas", "2", "--seed", "1"]  # fmt: skip
KEYS = {
    "flow", "mean_velocity", "g", "velocity_distribution", "headway_distribution",
    "cluster3_occupation", "jam_sizes", "cars", "density", "seed", "vmax", "p", "length",
    "steps", "warmup", "replicas", "init", "ordering",
}  # fmt: skip


def test_json_has_the_keys(capsys):
    assert main([*GOOD, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert KEYS <= set(data)
    assert data["cars"] == 80 and data["density"] == 0.2 and data["seed"] == 1
    assert set(data["flow"]) == {"value", "stderr"}
    assert len(data["g"]) == 3 and set(data["g"][0]) == {"value", "stderr"}
    assert sorted(data["cluster3_occupation"]) == [f"{k:03b}" for k in range(8)]


def test_table(capsys):
    assert main(GOOD) == 0
    out = capsys.readouterr().out
    assert "flow" in out and "±" in out and "cars=80" in out


def test_configuration_init_fixes_length_and_cars(capsys):
    args = ["simulate", "--vmax", "2", "--p", "1", "--init", "..1..1..1", "--steps", "20",
            "--warmup", "0", "--replicas", "2", "--json"]  # fmt: skip
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["length"] == 9 and data["cars"] == 3 and data["flow"]["value"] == 1 / 3


@pytest.mark.parametrize(
    ("change", "name"),
    [
        (["--p", "1.5"], "p"),
        (["--p", "nan"], "p"),
        (["--density", "2"], "density"),
        (["--ordering", "R9"], "ordering"),
        (["--observables", "flow,speed"], "observables"),
        (["--init", "..1.x"], "configuration"),
        (["--cluster-size", "9"], "cluster_size"),
    ],
)
def test_bad_input_exit_2_names_the_parameter(change, name, capsys):
    args = list(GOOD)
    for flag, value in zip(change[::2], change[1::2], strict=True):
        if flag in args:
            args[args.index(flag) + 1] = value
        else:
            args += [flag, value]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert name in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_cars_above_length(capsys):
    args = ["simulate", "--vmax", "1", "--p", "0.5", "--length", "10", "--cars", "11"]
    assert main(args) == 2
    assert "cars" in capsys.readouterr().err


def test_argparse_type_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--vmax", "two", "--p", "0.5", "--length", "10", "--cars", "1"])
    assert exc.value.code == 2 and "--vmax" in capsys.readouterr().err


def test_spacetime_text(capsys):
    args = ["spacetime", "--vmax", "2", "--p", "1", "--init", "..1..1..1", "--steps", "3"]
    assert main(args) == 0
    assert capsys.readouterr().out.split() == ["..1..1..1", "1..1..1..", ".1..1..1."]


def test_spacetime_image_is_written_through_the_figures_layer(capsys, tmp_path):
    from matplotlib.image import imread

    args = ["spacetime", "--vmax", "2", "--p", "0.5", "--length", "40", "--density", "0.3",
            "--steps", "30", "--seed", "3"]  # fmt: skip
    out = tmp_path / "st.png"
    assert main([*args, "--out", str(out)]) == 0
    assert capsys.readouterr().out == ""
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = imread(out)
    # A real drawing: white empty cells and dark cars, wider than tall for 40 cells x 30 steps.
    assert pixels.shape[1] > pixels.shape[0] > 100
    grey = pixels[..., :3].mean(axis=2)
    assert grey.max() == 1.0 and grey.min() < 0.2
    assert (out.stat().st_mode & 0o777) != 0o600  # the umask's mode, not a private temp file
    svg = tmp_path / "st.svg"
    assert main([*args, "--out", str(svg)]) == 0
    assert b"<svg" in svg.read_bytes()[:400]


def test_spacetime_unknown_image_format_is_one_line(capsys, tmp_path):
    args = ["spacetime", "--vmax", "1", "--p", "0.5", "--length", "10", "--cars", "3",
            "--steps", "2", "--out", str(tmp_path / "st.docx")]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "--out must end in one of" in err and ".png" in err and err.count("\n") == 1
    assert not (tmp_path / "st.docx").exists()


def test_spacetime_draws_no_pyplot_figure():
    import subprocess
    import sys

    code = (
        "import sys, tempfile, os\n"
        "from nasch.cli import main\n"
        "d = tempfile.mkdtemp()\n"
        "main(['spacetime', '--vmax', '1', '--p', '0.5', '--length', '8', '--cars', '2',\n"
        "      '--steps', '2', '--out', os.path.join(d, 'a.png')])\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_time_headway_and_jam_spacing_only_when_asked(capsys):
    assert main([*GOOD, "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert "mean_time_headway" not in plain and "jam_spacing" not in plain
    assert main([*GOOD, "--observables", "flow,time_headway,jam_spacing", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["mean_time_headway"]) == {"value", "stderr"}
    assert data["mean_time_headway"]["value"] >= 1.0
    assert data["jam_spacing"] and "jams" in data["observables"]
    assert main([*GOOD, "--observables", "time_headway,jam_spacing"]) == 0
    out = capsys.readouterr().out
    assert "mean time headway" in out and "jam spacing d=2..:" in out
