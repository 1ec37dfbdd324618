"""Image tests: every figure written as PNG and SVG, non-empty, with the expected number of axes,
labels with units and legends; the HTML report bundles them."""
import re
import xml.etree.ElementTree as ET

import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np
import pytest

from tools.flightplot.figures import FIGURES, wrapped_deg
from tools.flightplot.glyph import dcm_nb, glyph_lines_enu

STEMS = [f[0] for f in FIGURES]


def test_figure_list():
    assert STEMS == ["path_3d", "path_top", "axis_roll", "axis_pitch", "axis_yaw", "axis_heave", "velocity", "guidance", "hover_scatter"]


@pytest.mark.parametrize("stem", STEMS)
def test_png_non_empty(rendered, stem):
    img = mpimg.imread(rendered / f"{stem}.png")
    h, w = img.shape[:2]
    assert w >= 700 and h >= 500
    ink = (img[..., :3].mean(axis=2) < 0.9).mean()     # fraction of non-white pixels
    assert 0.02 < ink < 0.6, ink
    # Coloured curves are drawn (not only black axes): some pixels far from grey.
    rgb = img[..., :3]
    assert (rgb.max(axis=2) - rgb.min(axis=2) > 0.3).mean() > 1e-3


@pytest.mark.parametrize("stem, expected", [(f[0], f[3](True)) for f in FIGURES])
def test_svg_axes_count(rendered, stem, expected):
    root = ET.parse(rendered / f"{stem}.svg").getroot()
    ids = {el.get("id") for el in root.iter() if el.get("id")}
    axes = sorted(i for i in ids if re.fullmatch(r"axes_\d+", i))
    assert len(axes) == expected, axes
    assert any(i.startswith("legend_") for i in ids)


@pytest.mark.parametrize("stem, title, build, n_axes", FIGURES)
def test_axes_labels_and_data(flight, stem, title, build, n_axes):
    fig = build(flight)
    try:
        assert len(fig.axes) == n_axes(True)
        assert fig.axes[-1].get_xlabel(), stem       # time axes share x: the label sits on the last
        for ax in fig.axes:
            assert ax.get_ylabel(), stem
            if not stem.startswith("path") and stem != "hover_scatter":
                assert re.search(r"\[[^\]]+\]", ax.get_ylabel()), f"{stem}: no unit in {ax.get_ylabel()!r}"
            assert ax.get_legend() is not None and ax.get_legend().get_texts(), stem
            assert sum(len(l.get_xdata()) for l in ax.get_lines()) > 50, stem
        if stem.startswith("path"):
            labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
            assert any("estimate" in t for t in labels) and any("truth" in t for t in labels)
            assert any("helicopter" in t for t in labels)
    finally:
        plt.close(fig)


def test_figures_without_truth(flight):
    """A real (non-sim) log has no SIM_STATE: guidance loses the navigation-error axes, the rest renders."""
    from tools.flightplot.tlog import Flight
    real = Flight(flight.path, flight.n_frames, {k: v for k, v in flight.series.items() if k != "SIM_STATE"},
                  flight.reached, flight.texts, flight.modes, flight.home_lat_lon_alt)
    for stem, _title, build, n_axes in FIGURES:
        fig = build(real)
        try:
            assert len(fig.axes) == n_axes(False), stem
        finally:
            plt.close(fig)


def test_report_bundles_figures(rendered):
    page = (rendered / "report.html").read_text(encoding="utf-8")
    for stem in STEMS:
        assert f'id="{stem}"' in page and f'href="{stem}.svg"' in page
    assert page.count("data:image/png;base64,") == len(STEMS)
    assert "not in the standard telemetry" in page          # says what is missing
    assert "mission items reached" in page and "#5 at" in page
    assert re.search(r"navigation error \(estimate − truth\), RMS / max</th><td>\d+\.\d\d m", page)


def test_wrapped_deg():
    w = wrapped_deg(np.radians([170.0, 179.0, 181.0, 190.0, 200.0, -200.0 + 360.0 * 0]))
    assert w[0] == pytest.approx(170.0) and w[1] == pytest.approx(179.0)
    assert np.isnan(w[2])                    # the wrap from 179 to -179 is not drawn
    assert w[3] == pytest.approx(-170.0) and w[4] == pytest.approx(-160.0)
    assert np.isnan(w[5])                    # -200° = 160°: back across the wrap
    np.testing.assert_allclose(wrapped_deg(np.radians([-30.0, 0.0, 45.0])), [-30.0, 0.0, 45.0])


def test_dcm_and_glyph_pose():
    c = dcm_nb(0.3, -0.7, 2.0)
    np.testing.assert_allclose(c @ c.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(c) == pytest.approx(1.0)
    # Yaw 90°: body x (nose) points East; roll 90°: body y (right) points Down.
    np.testing.assert_allclose(dcm_nb(0, 0, np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(dcm_nb(np.pi / 2, 0, 0) @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    # Glyph at 10 m altitude, level, heading North: the fuselage nose is north of the centre, rotor above.
    lines = dict(glyph_lines_enu(np.array([0.0, 0.0, -10.0]), 0.0, 0.0, 0.0, 2.0))
    assert lines["fuselage"][0, 1] > 0 and lines["fuselage"][0, 0] == pytest.approx(0.0)
    assert lines["rotor"][:, 2].min() > 10.0
    # Inverted (roll 180°): the rotor is below the fuselage.
    inv = dict(glyph_lines_enu(np.array([0.0, 0.0, -10.0]), np.pi, 0.0, 0.0, 2.0))
    assert inv["rotor"][:, 2].max() < 10.0


def test_hover_scatter_circles_match_the_scatter(flight):
    """The 1σ circle's radius is the per-axis σ of the plotted scatter; the hover found is the
    final hover of the show log (truth), ≥ 10 s."""
    from tools.flightplot.figures import fig_hover_scatter, hover_window

    t, p, name = hover_window(flight)
    assert name.startswith("truth") and t[-1] - t[0] >= 10.0
    fig = fig_hover_scatter(flight)
    try:
        lines = fig.axes[0].get_lines()
        pts, c1 = lines[0], lines[1]
        x, y = np.asarray(pts.get_xdata()), np.asarray(pts.get_ydata())
        sigma = np.sqrt((x.var() + y.var()) / 2)
        r1 = np.hypot(c1.get_xdata(), c1.get_ydata())
        np.testing.assert_allclose(r1, sigma, rtol=1e-9)
        np.testing.assert_allclose(np.hypot(lines[2].get_xdata(), lines[2].get_ydata()), 2 * sigma, rtol=1e-9)
        assert abs(x.mean()) < 1e-9 and abs(y.mean()) < 1e-9
    finally:
        plt.close(fig)
