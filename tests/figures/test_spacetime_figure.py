"""The single space-time diagram figure (``nasch spacetime --out``)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from nasch import ParameterError
from nasch.figures import spacetime_figure
from nasch.figures.spacetime import spacetime_colormap


def test_one_panel_with_labels_and_the_cells_as_pixels():
    grid = np.full((5, 7), -1)
    grid[:, 3] = 0
    grid[2, 5] = 2
    fig = spacetime_figure(grid, vmax=2)
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    assert ax.get_xlabel() == "cell" and ax.get_ylabel() == "time step"
    image = ax.get_images()[0].get_array()
    # Shifted by one so that empty cells (-1) take the colormap's first colour, white.
    assert image.shape == (5, 7) and image[0, 0] == 0 and image[0, 3] == 1 and image[2, 5] == 3
    # Time runs downwards: row 0 at the top.
    assert ax.get_ylim()[0] > ax.get_ylim()[1]


def test_colours_white_then_dark_to_light():
    colours = spacetime_colormap(3).colors
    assert colours[0] == "white" and len(colours) == 5
    greys = [c[0] for c in colours[1:]]
    assert greys == sorted(greys) and greys[0] < 0.2


def test_velocities_above_vmax_are_drawn_as_vmax():
    fig = spacetime_figure(np.array([[-1, 12, 1]]), vmax=2)
    assert fig.axes[0].get_images()[0].get_array().tolist() == [[0, 3, 2]]


def test_size_follows_the_diagram_within_bounds():
    small = spacetime_figure(np.full((3, 4), -1), vmax=1).get_size_inches()
    wide = spacetime_figure(np.full((10, 800), -1), vmax=1).get_size_inches()
    huge = spacetime_figure(np.full((5000, 5000), -1), vmax=1).get_size_inches()
    assert small[0] >= 4 and wide[0] > small[0] and tuple(huge) == (12.0, 10.0)


@pytest.mark.parametrize(
    ("diagram", "vmax", "name"),
    [
        (np.zeros(5), 1, "diagram"),
        (np.zeros((0, 5)), 1, "diagram"),
        (np.zeros((2, 2)), 0, "vmax"),
        (np.zeros((2, 2)), 1.5, "vmax"),
    ],
)
def test_bad_input(diagram, vmax, name):
    with pytest.raises(ParameterError, match=rf"^{name} must"):
        spacetime_figure(diagram, vmax=vmax)
