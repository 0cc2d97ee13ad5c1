"""flexexu.plotting (figures without pyplot, fixed margins) and the figure files the solar-panel
array writes with it: valid PNGs of the size asked for, and figures that still state the run's
facts (lock times, ρ∞ and the integrator's energy share, stage windows, units)."""

import re

import numpy as np
import pytest
from PIL import Image

from flexexu.errors import InputError
from flexexu.mechanisms.solar_panel import outputs, study
from flexexu.plotting import DPI, new_figure, plain_log_labels, plot_modal_result, save_png
from flexexu.results import ModalResult

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _check_png(path, size_in, dpi=DPI):
    """``path`` is a complete PNG of ``size_in`` [inch] at ``dpi``, not blank."""
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    with Image.open(path) as im:
        im.verify()  # CRCs and structure of the whole file
    with Image.open(path) as im:
        assert im.size == (round(size_in[0] * dpi), round(size_in[1] * dpi))
        pixels = np.asarray(im.convert("L"), dtype=float)
    assert pixels.std() > 5.0  # something was drawn on the white page


def test_new_figure_places_axes_at_the_margins_in_inches(tmp_path):
    fig, axes = new_figure(8.0, 6.0, 2, 1, left=1.0, right=0.5, bottom=0.5, top=1.0,
                           hspace=0.5, sharex=True)
    assert axes.shape == (2,)
    top, bottom = (ax.get_position().bounds for ax in axes)
    # x0, y0, width, height as figure fractions; axes height = (6 - 0.5 - 1 - 0.5) / 2 = 2 in
    assert top == pytest.approx((1.0 / 8, 3.0 / 6, 6.5 / 8, 2.0 / 6), abs=1e-12)
    assert bottom == pytest.approx((1.0 / 8, 0.5 / 6, 6.5 / 8, 2.0 / 6), abs=1e-12)
    axes[1].plot([0.0, 1.0], [0.0, 1.0])
    path = save_png(fig, tmp_path / "sub" / "line.png")
    _check_png(path, (8.0, 6.0))


def test_new_figure_squeezes_the_grid_like_pyplot():
    assert new_figure(4.0, 3.0)[1].__class__.__name__ == "Axes"
    assert new_figure(6.0, 3.0, 1, 3)[1].shape == (3,)
    assert new_figure(6.0, 5.0, 2, 2)[1].shape == (2, 2)
    assert new_figure(4.0, 3.0, squeeze=False)[1].shape == (1, 1)


def test_new_figure_refuses_margins_wider_than_the_figure():
    with pytest.raises(InputError, match="no room"):
        new_figure(2.0, 2.0, left=1.5, right=0.6)


def test_figures_are_not_registered_with_pyplot(tmp_path):
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    fig, ax = new_figure(4.0, 3.0)
    ax.plot([0.0, 1.0], [1.0, 0.0])
    save_png(fig, tmp_path / "a.png")
    assert plt.get_fignums() == before  # nothing left open to leak


def test_modal_plot_is_a_valid_png(tmp_path):
    beta = np.array([1.875104069, 4.694091133, 7.854757438])  # clamped-free roots
    omega = beta**2 * np.sqrt(1165.5 / 0.331)  # ω = β² √(EI/ρA) for a 1 m link [rad/s]
    s = np.linspace(0.0, 1.0, 50)
    shapes = np.column_stack([np.sin(0.5 * np.pi * (2 * k + 1) * s) for k in range(3)])
    res = ModalResult("amm", omega, beta=beta, mode_shapes=shapes, shape_positions=s)
    _check_png(plot_modal_result(res, tmp_path / "modes.png"), (11.0, 4.2), dpi=120)


def test_solar_panel_figures_state_the_run_and_are_valid_pngs(tmp_path, monkeypatch):
    result = study.run("both", 2, 3.2, convergence=(1, 2))
    figures = {}

    def keep(fig, path, dpi=DPI):
        figures[path.name] = fig
        return save_png(fig, path, dpi)

    monkeypatch.setattr(outputs, "save_png", keep)
    files = outputs.write_outputs(result, tmp_path)
    sizes = {"joint_rotations.png": (8, 6.5), "strains.png": (8, 6.5),
             "deployment.png": (4.6 * 2 + 0.6, 6.0), "energy.png": (8, 6.4),
             "convergence.png": (13, 4)}
    assert {p.name for p in files if p.suffix == ".png"} == set(sizes)
    for name, size in sizes.items():
        _check_png(tmp_path / name, size)

    def texts(fig):
        out = [fig.get_suptitle()]
        for ax in fig.axes:
            out += [ax.get_xlabel(), ax.get_ylabel(), ax.get_title()]
            out += [t.get_text() for t in ax.texts]
            if ax.get_legend() is not None:
                out += [t.get_text() for t in ax.get_legend().get_texts()]
        return " | ".join(out)

    flex, rigid = result.runs["flexible"], result.runs["rigid"]
    energy = texts(figures["energy.png"])
    for pr in (flex, rigid):
        drift = float(pr.run.energy_balance[-1])
        rho = pr.run.settings["spectral_radius"]
        assert f"{pr.variant}: total (ρ∞ = {rho:g}; {drift:+.3g} J numerical by the end)" in energy
    assert "numerical damping" in energy
    deployment = texts(figures["deployment.png"])
    assert f"j2 {flex.t_lock_joint2:.3f} s" in deployment
    assert f"j2 {rigid.t_lock_joint2:.3f} s" in deployment
    # one shaded span per stage window on each strain axes, at the run's stage bounds
    for ax in figures["strains.png"].axes:
        spans = [p for p in ax.patches if type(p).__name__ == "Rectangle"]
        assert len(spans) == len(flex.stage_windows)
        for p, (a, b) in zip(spans, flex.stage_windows.values()):
            assert (p.get_x(), p.get_x() + p.get_width()) == pytest.approx((a, b), abs=1e-12)
    rotations = figures["joint_rotations.png"]
    y = np.concatenate([ln.get_ydata() for ln in rotations.axes[1].lines
                        if len(ln.get_ydata()) == flex.run.t.size])
    assert np.nanmax(y) == pytest.approx(180.0, abs=1.0)  # joint 2 starts folded: degrees
    for name, fig in figures.items():
        if name == "convergence.png":  # element counts and relative changes have no unit
            continue
        for ax in fig.axes:
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert not label or re.search(r"\[[^\]]+\]", label), (name, label)


def test_plain_log_labels_write_the_numbers_without_mathtext():
    fig, ax = new_figure(4.0, 3.0)
    ax.semilogy([1.0, 2.0], [5.0, 5000.0])
    plain_log_labels(ax.yaxis)
    fig.canvas.draw()
    labels = {t.get_text() for t in ax.get_yticklabels() if t.get_text()}
    assert {"10", "100", "1000"} <= labels
    assert not any("$" in s for s in labels)
