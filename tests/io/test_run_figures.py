"""Run figures and the runout analysis."""

from __future__ import annotations

import numpy as np

from slidesim.analysis.runout import ground_height, runout, thickness_profile


FIGURES = ("boundary_forces", "snapshots", "deposit_profile", "energy")


def test_figures_written(tiny_result):
    """Every figure as a 200 dpi PNG and a PDF."""
    import matplotlib.image

    names = {p.name for p in tiny_result.figures}
    assert names == {f"{n}.{ext}" for n in FIGURES for ext in ("png", "pdf")}
    for p in tiny_result.figures:
        head = p.read_bytes()[:8]
        assert head.startswith(b"%PDF") if p.suffix == ".pdf" else head == b"\x89PNG\r\n\x1a\n"
    # 200 dpi: boundary_forces is 11 × 10 inches
    image = matplotlib.image.imread(tiny_result.out_dir / "figures" / "boundary_forces.png")
    assert image.shape[:2] == (2000, 2200)


def _texts_and_axes(monkeypatch, draw):
    """Draw a figure, keeping it open: its axes and every text on it."""
    import matplotlib.pyplot as plt

    from slidesim.io import run_figures

    kept = {}
    monkeypatch.setattr(run_figures, "save_figure", lambda fig, path, formats=(): kept.setdefault(
        "fig", fig) and [])
    import slidesim.io.snapshot_figure as snap

    monkeypatch.setattr(snap, "save_figure", run_figures.save_figure)
    draw()
    fig = kept["fig"]
    texts = [t.get_text() for t in fig.findobj(plt.Text)]
    plt.close(fig)
    return fig.axes, texts


def test_boundary_forces_gives_the_static_phase_its_own_scale(tiny_result, monkeypatch):
    """The static panels span only the static phase, and the whole-run panel's y range is
    set by the 0.5–99.5 % quantiles, not by the largest peak; every axis has units."""
    from slidesim.io import run_figures
    from slidesim.io.hdf5 import read_result

    import json

    res = read_result(tiny_result.result_path)
    # the tiny slab fails at once: give it a static phase of 0.15 s to draw
    summary = {**res.summary, "phases": {"static": 0.0, "destabilisation": 0.15,
                                         "triggering": 0.2, "propagation": 0.25}}
    res.attrs["summary_json"] = json.dumps(summary)
    axes, texts = _texts_and_axes(
        monkeypatch, lambda: run_figures.boundary_forces(res, tiny_result.out_dir / "x.png"))
    static, changes, whole, water = axes[:4]
    t0, t1 = run_figures.static_window(res)
    assert (t0, t1) == (0.0, 0.15)
    for ax in (static, changes):
        xs = np.concatenate([line.get_xdata() for line in ax.get_lines()])
        assert xs.min() >= t0 and xs.max() <= t1
    assert "(MN/m)" in static.get_ylabel() and "(MN/m)" in whole.get_ylabel()
    assert water.get_ylabel() == "water level (m)" and "(s)" in water.get_xlabel()
    labels = [line.get_label() for line in changes.get_lines()]
    assert any("(5.10)" in label for label in labels) and any("(5.11)" in label for label in labels)
    lo, hi, peak = run_figures._robust_limits([np.r_[np.zeros(999), 5500.0]])
    assert hi < 1 and peak == 5500.0  # one spike of 5 500 MN does not set the scale


def test_snapshots_keep_layer_colours_and_draw_the_water(tiny_result, monkeypatch):
    """Disks keep their layer colour whether weakened or not (the weakened mark is a separate,
    smaller overlay), the water table is drawn and both axes have units."""
    import matplotlib.collections as mcoll

    from slidesim.io.hdf5 import read_result
    from slidesim.io.snapshot_figure import WATER_COLOUR, snapshots

    res = read_result(tiny_result.result_path)
    axes, texts = _texts_and_axes(
        monkeypatch, lambda: snapshots(res, tiny_result.out_dir / "x.png"))
    first = axes[0]
    disks = [c for c in first.collections if isinstance(c, mcoll.EllipseCollection)][0]
    import matplotlib.pyplot as plt

    tab10 = plt.get_cmap("tab10")
    expected = np.array([tab10(int(d)) for d in res["disks/domain"]])
    np.testing.assert_allclose(disks.get_facecolor(), expected)
    assert all(ax.get_ylabel() == "y (m)" for ax in axes)
    assert "x (m" in axes[-1].get_xlabel()
    water_lines = [ln for ax in axes for ln in ax.get_lines()
                   if ln.get_color() == WATER_COLOUR]
    assert water_lines  # the table rises to 0.6 m above SR in the tiny run
    assert any("weakened" in t for t in texts)


def test_plot_command_redraws_from_the_result(tiny_result, tmp_path):
    import json

    from click.testing import CliRunner

    from slidesim.cli_plot import FIGURE_NAMES
    from slidesim.io.run_figures import FIGURES as REGISTERED
    from slidesim.cli import main

    assert FIGURE_NAMES == tuple(REGISTERED)
    out = CliRunner().invoke(main, ["plot", str(tiny_result.result_path), "--only", "energy",
                                    "--format", "png,svg", "--out", str(tmp_path), "--json"])
    assert out.exit_code == 0, out.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["energy.png", "energy.svg"]
    assert json.loads(out.stdout)["figures"][0].endswith("energy.png")
    bad = CliRunner().invoke(main, ["plot", str(tmp_path / "energy.png"), "--json"])
    assert bad.exit_code == 2 and "not a readable result file" in json.loads(bad.stdout)["error"]
    missing = CliRunner().invoke(main, ["plot", str(tmp_path / "none.h5")])
    assert missing.exit_code == 2 and "Traceback" not in missing.output
    unknown = CliRunner().invoke(main, ["plot", str(tiny_result.result_path), "--only", "pie"])
    assert unknown.exit_code == 2 and "boundary_forces" in unknown.output


def test_runout_of_a_translated_block():
    x0 = np.column_stack([np.arange(10.0), np.zeros(10)])
    r = np.full(10, 0.5)
    ro = runout(x0, x0 + [100.0, -20.0], r, np.ones(10))
    assert ro.front_travel_m == np.float64(100.0) or abs(ro.front_travel_m - 100.0) < 1e-9
    assert abs(ro.com_travel_x_m - 100.0) < 1e-9
    assert abs(ro.com_travel_m - np.hypot(100, 20)) < 1e-9


def test_removed_disks_are_ignored():
    x0 = np.zeros((3, 2))
    x1 = np.array([[1.0, 0.0], [np.nan, np.nan], [1.0, 0.0]])
    ro = runout(x0, x1, np.ones(3), np.ones(3))
    assert abs(ro.com_travel_x_m - 1.0) < 1e-12


def test_thickness_profile_of_a_layer_on_flat_ground():
    xs = np.arange(0.5, 20, 1.0)
    x = np.column_stack([np.tile(xs, 3), np.repeat([0.5, 1.5, 2.5], len(xs))])
    r = np.full(len(x), 0.5)
    prof = thickness_profile(x, r, [np.array([[-5.0, 0.0], [30.0, 0.0]])], bin_width=2.0,
                             x_range=(0.0, 20.0))
    assert np.allclose(prof.thickness_m, 3.0)
    assert np.allclose(prof.equivalent_thickness_m, 3 * np.pi * 0.25)  # 3 disks per m
    assert np.allclose(ground_height([np.array([[0.0, 0.0], [10.0, -10.0]])], [5.0]), -5.0)
