"""Files of a solar-panel study: ``summary.json``, CSV time series and PNG plots.

:func:`write_outputs` writes, for a :class:`~flexexu.mechanisms.solar_panel.study.SolarPanelResult`,
``timeseries_<variant>.csv``, ``convergence.csv`` (with a convergence study), the plots
``joint_rotations.png``, ``strains.png`` (flexible), ``deployment.png``, ``energy.png``,
``convergence.png`` and ``summary.json``. Plots read the result only; they never re-run physics
(the deployment snapshots rebuild the Exudyn model from the run's chain to interpolate the
cable shapes).
"""

from __future__ import annotations

import csv
import io
import textwrap
from pathlib import Path

import numpy as np

from flexexu.mechanisms.solar_panel.model import link_shapes
from flexexu.mechanisms.solar_panel.parameters import PUBLISHED
from flexexu.mechanisms.solar_panel.study import SolarPanelResult
from flexexu.plotting import new_figure, save_png
from flexexu.results import json_text

__all__ = ["write_outputs"]

_STYLES = {"rigid": {"color": "tab:gray", "lw": 1.6, "ls": "--"},
           "flexible": {"color": "tab:blue", "lw": 1.0, "ls": "-"}}


def _write_csv(path: Path, columns: dict, events: list[str] | None = None) -> None:
    """CSV of ``columns`` (numbers, 10 digits), leaving out columns without a finite value (the
    strains of the rigid model); ``events``: a last text column ``event`` (e.g. "lock joint 2:
    before" / "...: after" on the two rows that share a lock time)."""
    names = [n for n in columns if np.any(np.isfinite(np.asarray(columns[n], dtype=float)))]
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    # one %-format per row instead of a csv.writer call per row (3x faster, the same bytes:
    # '%.10g' and f'{x:.10g}' format alike, rows end in the csv module's "\r\n")
    fmt = ",".join(["%.10g"] * len(names))
    lines = [fmt % tuple(row) for row in data.tolist()]
    if events is not None:
        lines = [line + "," + _csv_cell(e) for line, e in zip(lines, events)]
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerow(names + (["event"] if events is not None else []))
        fh.write("".join(line + "\r\n" for line in lines))


def _csv_cell(text: str) -> str:
    """``text`` as the csv module writes it as the last of several fields (quoted if needed)."""
    if not text:
        return ""
    buf = io.StringIO(newline="")
    csv.writer(buf).writerow(["", text])
    return buf.getvalue()[1:-2]


def _save(fig, path: Path, files: list) -> None:
    files.append(save_png(fig, path))


def _title_top(text: str, fontsize: float) -> float:
    """Top margin [inch] that holds the suptitle ``text`` (its lines at ``fontsize`` pt)."""
    return 0.25 + (text.count("\n") + 1) * 1.25 * fontsize / 72.0


def _plot_rotations(result: SolarPanelResult, out: Path, files: list) -> None:
    title = "Two-panel array: joint rotations (dotted: our lock times)"
    fig, axes = new_figure(8, 6.5, 2, 1, sharex=True, left=0.8, top=_title_top(title, 12),
                           hspace=0.2)
    for v, pr in result.runs.items():
        r = pr.run
        label = v + (f" ({pr.elements} el./link)" if v == "flexible" else "")
        for k, ax in enumerate(axes):
            ax.plot(r.t, np.degrees(r.joint_angles[:, k]), label=label, **_STYLES[v])
    for k, (ax, key) in enumerate(zip(axes, ("t_lock_joint1", "t_lock_joint2"))):
        for v, pr in result.runs.items():
            tl = getattr(pr, key)
            if tl is not None:
                ax.axvline(tl, color=_STYLES[v]["color"], lw=0.8, ls=":")
        pub = PUBLISHED[key]
        for tag, mk in (("rigid", "v"), ("flexible", "^"), ("experiment", "o")):
            y = 90.0 if k == 0 else 0.0
            ax.plot([pub[tag]], [y], mk, color="k", ms=6, mfc="none",
                    label=f"published {tag} lock {pub[tag]:g} s")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_ylabel("joint 1 rotation θ1 [deg]")
    axes[1].set_ylabel("joint 2 rotation θ2 [deg]")
    axes[1].set_xlabel("time [s]")
    fig.suptitle(title)
    _save(fig, out / "joint_rotations.png", files)


_STAGE_SHADE = {"stage1": "#ffffff", "stage2": "#dbe9ff", "stage3": "#fff0dd",
                "joint1_first": "#efe3ff"}
_STAGE_NAMES = {"stage1": "stage 1 (both joints free)", "stage2": "stage 2 (joint 2 locked)",
                "stage3": "stage 3 (both locked)", "joint1_first": "joint 1 locked first"}


def _plot_strains(flex, out: Path, files: list) -> None:
    r = flex.run
    g = flex.params.gauges
    title = (f"Strain near the link bases (gauges at {g.position1:g} m / {g.position2:g} m)"
             "\nshaded: stages; dashed: the source's flexible-model maxima per stage")
    # the per-stage maxima are written just above each axes (up to ~0.3 in)
    fig, axes = new_figure(8, 6.5, 2, 1, sharex=True, left=0.8,
                           top=_title_top(title, 10) + 0.3, hspace=0.45)
    for ax, name in zip(axes, ("link1", "link2")):
        ax.plot(r.t, 1e6 * r.gauge(name), lw=0.8, color="tab:blue")
        for stage, (a, b) in flex.stage_windows.items():
            label = _STAGE_NAMES[stage] + (f", {1e3 * (b - a):.0f} ms" if b - a < 0.5 else "")
            ax.axvspan(a, b, color=_STAGE_SHADE[stage], zorder=0, label=label)
            if a > 0.0:
                ax.axvline(a, color="k", lw=0.6, ls=":")
            if stage in PUBLISHED["strain"]:
                level = PUBLISHED["strain"][stage][name][0]
                ax.hlines([level, -level], a, b, colors="k", lw=0.8, ls="--")
            ours = flex.max_strain_microstrain.get(stage, {}).get(name)
            if ours is not None:
                # a short stage's label is lifted and ends at its window (leader line), so it
                # stays clear of the next stage's label
                wide = b - a > 0.05 * r.t[-1]
                ax.annotate(f"{stage[-1] if stage != 'joint1_first' else '1*'}: max {ours:.0f}",
                            (0.5 * (a + b), 1.0), xycoords=("data", "axes fraction"),
                            xytext=(0, 2) if wide else (2, 12), textcoords="offset points",
                            ha="center" if wide else "right", va="bottom", fontsize=7,
                            arrowprops=None if wide else {"arrowstyle": "-", "lw": 0.5})
        ax.set_ylabel(f"strain at gauge, {name} [µε]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower right")
    axes[1].set_xlabel("time [s] (dotted: lock instants)")
    fig.suptitle(title, fontsize=10)
    _save(fig, out / "strains.png", files)


def _plot_deployment(result: SolarPanelResult, out: Path, files: list) -> None:
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    n = len(result.runs)
    width = 4.6 * n + 0.6
    title = "\n".join(textwrap.wrap(
        "Deployment of the two-panel array: link shapes at 14 equal time steps from the folded "
        "start to 1 s after the joint-1 lock, and at both lock instants (base ■ at joint 1, "
        "dots: joint 2)", int(width / 0.075)))
    fig, axes = new_figure(width, 6.0, 1, n, squeeze=False, left=0.75, right=0.15,
                           top=_title_top(title, 9) + 0.45, wspace=0.7)
    cmap = colormaps["viridis"]
    for ax, (v, pr) in zip(axes[0], result.runs.items()):
        t = pr.run.t
        last = pr.t_lock_joint1 if pr.t_lock_joint1 is not None else t[-1]
        t_show = min(t[-1], last + 1.0)
        times = list(np.linspace(0.0, t_show, 14))
        times += [x for x in (pr.t_lock_joint2, pr.t_lock_joint1) if x is not None]
        norm = Normalize(0.0, t_show)
        samples = [int(min(np.searchsorted(t, tk), t.size - 1)) for tk in sorted(times)]
        # one collection of all snapshot shapes and one of the joint-2 dots (2 artists, not
        # 3 per snapshot), each coloured by its time
        segments, seg_times = [], []
        for i, shapes in zip(samples, link_shapes(pr, samples)):
            segments += [shape[:, :2] for shape in shapes]
            seg_times += [t[i]] * len(shapes)
        ax.add_collection(LineCollection(segments, colors=cmap(norm(np.array(seg_times))),
                                         linewidths=1.2))
        ax.scatter(*pr.run.tip_positions[samples, 0].T, s=9, c=cmap(norm(t[samples])),
                   zorder=3)
        ax.plot([0], [0], "ks", ms=6)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        locks = ", ".join(f"j{k} {tl:.3f} s" for k, tl in ((2, pr.t_lock_joint2),
                                                          (1, pr.t_lock_joint1)) if tl is not None)
        ax.set_title(f"{v} model: 0–{t_show:.3g} s\nlocks: {locks or 'none'}", fontsize=9)
        fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="time [s]", shrink=0.7)
    fig.suptitle(title, fontsize=9)
    _save(fig, out / "deployment.png", files)


def _plot_energy(result: SolarPanelResult, out: Path, files: list) -> None:
    rhos = sorted({pr.run.settings["spectral_radius"] for pr in result.runs.values()})
    note = ("no physical damping in the model: away from the locks the total energy changes "
            "only by the integrator's numerical damping" if min(rhos) < 1.0 else
            "ρ∞ = 1: generalized-α without numerical damping")
    text = (f"{note} (generalized-α ρ∞ = {', '.join(f'{x:g}' for x in rhos)}; a ρ∞ nearer 1 "
            "damps less: --spectral-radius)")
    title = ("Energy (drops at the plastic locks) and angular momentum\n"
             + "\n".join(textwrap.wrap(text, 110)))
    fig, axes = new_figure(8, 6.4, 2, 1, sharex=True, left=0.9, top=_title_top(title, 9),
                           hspace=0.2)
    for v, pr in result.runs.items():
        r = pr.run
        st = _STYLES[v]
        rho = r.settings["spectral_radius"]
        # what the locks (and joint dampers) do not explain: the integrator's share
        drift = float(r.energy_balance[-1])
        axes[0].plot(r.t, r.total_energy, color=st["color"], ls=st["ls"],
                     label=f"{v}: total (ρ∞ = {rho:g}; {drift:+.3g} J numerical by the end)")
        axes[0].plot(r.t, r.kinetic_energy, label=f"{v}: kinetic", color=st["color"], lw=0.6,
                     ls="-." if v == "flexible" else ":")
        axes[1].plot(r.t, r.angular_momentum, label=v, **st)
    axes[0].set_ylabel("energy [J]")
    axes[1].set_ylabel("angular momentum\nabout joint 1 [kg m²/s]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    _save(fig, out / "energy.png", files)


def _plot_convergence(rows, out: Path, files: list) -> None:
    n = np.array([r.elements for r in rows])
    title = "Convergence with elements per link (flexible variant)"
    fig, axes = new_figure(13, 4, 1, 3, left=0.8, top=_title_top(title, 12), wspace=0.95)
    axes[0].plot(n, [r.t_lock_joint2 or np.nan for r in rows], "o-", label="joint 2")
    axes[0].plot(n, [r.t_lock_joint1 or np.nan for r in rows], "s-", label="joint 1")
    axes[0].set_ylabel("lock time [s]")
    f = np.array([list(r.frequencies_after_joint1_lock_hz) + [np.nan] * 2 for r in rows])
    axes[1].plot(n, f[:, 0] / f[-1, 0] - 1, "o-", label="f1 after joint-1 lock")
    axes[1].plot(n, f[:, 1] / f[-1, 1] - 1, "s-", label="f2 after joint-1 lock")
    f2 = np.array([r.first_elastic_after_joint2_lock_hz or np.nan for r in rows])
    axes[1].plot(n, f2 / f2[-1] - 1, "^-", label="first elastic after joint-2 lock")
    axes[1].set_ylabel(f"relative to {n[-1]} elements")
    for stage, mk in (("stage2", "o-"), ("stage3", "s-")):
        for link in ("link1", "link2"):
            axes[2].plot(n, [(r.max_strain_microstrain.get(stage) or {}).get(link) or np.nan
                             for r in rows], mk, label=f"{stage} {link}")
    axes[2].set_ylabel("peak strain [µε]")
    for ax in axes:
        ax.set_xscale("log", base=2)
        # the element counts themselves as plain tick labels (no mathtext powers of 2)
        ax.set_xticks(n, [str(x) for x in n])
        ax.minorticks_off()
        ax.set_xlabel("elements per link")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    _save(fig, out / "convergence.png", files)


def _plots(result: SolarPanelResult, out: Path) -> list[Path]:
    files: list[Path] = []
    _plot_rotations(result, out, files)
    flex = result.runs.get("flexible")
    if flex is not None:
        _plot_strains(flex, out, files)
    _plot_deployment(result, out, files)
    _plot_energy(result, out, files)
    if result.convergence:
        _plot_convergence(result.convergence, out, files)
    return files


def _convergence_columns(rows) -> dict:
    cols = {"elements": [r.elements for r in rows],
            "t_lock_joint2_s": [r.t_lock_joint2 or np.nan for r in rows],
            "t_lock_joint1_s": [r.t_lock_joint1 or np.nan for r in rows],
            "f_after_joint2_hz": [r.first_elastic_after_joint2_lock_hz or np.nan for r in rows]}
    for k in range(2):
        cols[f"f{k + 1}_after_joint1_hz"] = [
            (list(r.frequencies_after_joint1_lock_hz) + [np.nan] * 2)[k] for r in rows]
    for stage in ("stage1", "stage2", "stage3"):
        for link in ("link1", "link2"):
            cols[f"max_strain_{stage}_{link}_microstrain"] = [
                (r.max_strain_microstrain.get(stage) or {}).get(link) or np.nan for r in rows]
    cols["wall_time_s"] = [r.wall_time for r in rows]
    return cols


def write_outputs(result: SolarPanelResult, out: str | Path, plots: bool = True) -> list[Path]:
    """Write summary.json, the CSV time series and (optionally) the PNG plots to ``out``;
    returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for v, pr in result.runs.items():
        path = out / f"timeseries_{v}.csv"
        _write_csv(path, pr.time_series(), pr.run.event_labels())
        files.append(path)
    if result.convergence:
        path = out / "convergence.csv"
        _write_csv(path, _convergence_columns(result.convergence))
        files.append(path)
    if plots:
        files += _plots(result, out)
    summary = result.summary()
    summary["outputs"] = [p.name for p in files] + ["summary.json"]
    (out / "summary.json").write_text(json_text(summary))
    files.append(out / "summary.json")
    return files
