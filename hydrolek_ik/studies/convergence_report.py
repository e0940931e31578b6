"""The convergence analysis's folder: ``analysis.md``, ``analysis.json``, ``sweeps.csv``, figures.

:func:`run_analysis` runs :func:`~hydrolek_ik.studies.convergence.analyze` and writes
everything; the markdown reads only the JSON-ready summary.
"""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hydrolek_ik import files
from hydrolek_ik.environment import environment_info
from hydrolek_ik.markdown import section, table
from hydrolek_ik.model import Chain
from hydrolek_ik.studies.convergence import (
    ANALYSIS_FORMAT,
    AnalyzeConfig,
    OrderAnalysis,
    analyze,
)
from hydrolek_ik.studies.singularity_figures import guarded
from hydrolek_ik.study_plots import (
    HeatPanel,
    HistPanel,
    MapPanel,
    plot_heatmaps,
    plot_histograms,
    plot_maps,
)


@dataclass(frozen=True)
class AnalysisStudy:
    """What :func:`run_analysis` returns."""

    summary: dict[str, Any]
    files: dict[str, Path]
    elapsed_s: float


def _label(a: OrderAnalysis) -> str:
    return f"{a.preset}, {a.order}" + (" (own)" if a.own else "")


def _rate_panels(runs: Sequence[OrderAnalysis]) -> list[HistPanel]:
    """One histogram of the spectral radius per preset, a series per order."""
    hi = max(1.6, *(float(np.quantile(a.rho_samples, 0.99)) for a in runs))
    bins = np.linspace(0.0, hi, 65)
    return [
        HistPanel(
            f"preset {p}: spectral radius at {runs[0].rho_samples.size} uniform q*",
            [(_label(a), a.rho_samples) for a in runs if a.preset == p],
            "spectral radius rho of the linearised iteration (1 / iteration)",
            bins,
            vline=(1.0, "rho = 1 (certified to the left)"),
        )
        for p in dict.fromkeys(a.preset for a in runs)
    ]


def _map_panels(
    runs: Sequence[OrderAnalysis], chain: Chain, config: AnalyzeConfig
) -> list[MapPanel]:
    """The spectral radius over the two map joints, one panel per preset and order."""
    i, j = config.map_joints
    vi = np.degrees(np.linspace(chain.lower[i], chain.upper[i], config.grid))
    vj = np.degrees(np.linspace(chain.lower[j], chain.upper[j], config.grid))
    return [
        MapPanel(
            _label(a), vi, vj, a.map_rho, f"{chain.joint_names[i]} (deg)",
            f"{chain.joint_names[j]} (deg)", "spectral radius rho (blue < 1 < red)",
            levels=(0.5, 0.9, 1.0), cmap="coolwarm", center=1.0,
        )
        for a in runs
    ]  # fmt: skip


def _confusion_panel(runs: Sequence[OrderAnalysis], config: AnalyzeConfig) -> HeatPanel:
    """Certified/solved counts per preset and order (colour: share of the targets)."""
    keys = ["certified_solved", "certified_failed", "uncertified_solved", "uncertified_failed"]
    conf = [a.summary()["confusion"] for a in runs]
    vals = np.array([[100.0 * c[k] / max(c["n"], 1) for k in keys] for c in conf])
    text = [[str(c[k]) for k in keys] for c in conf]
    seeds = ", ".join(map(str, config.seeds))
    return HeatPanel(
        f"targets of the standard sweeps (seeds {seeds})", vals, text,
        "share of the targets (%)", "Blues", 0, 100,
    )  # fmt: skip


def _figures(
    out: Path, runs: Sequence[OrderAnalysis], chain: Chain, config: AnalyzeConfig
) -> tuple[dict[str, Path], list[str]]:
    """``rates.png``, ``map.png``, ``confusion.png`` (each skipped with a note if it fails)."""
    written: dict[str, Path] = {}
    notes: list[str] = []
    rates = partial(plot_histograms, _rate_panels(runs), out / "rates.png",
                    "Local convergence rate of the state-space solver")  # fmt: skip
    guarded(written, notes, "rates", rates)
    maps = partial(
        plot_maps, _map_panels(runs, chain, config), out / "map.png",
        "Spectral radius over two joints (others mid-range); contour 1 = certificate edge",
        columns=2,
    )  # fmt: skip
    guarded(written, notes, "map", maps)
    cols = ["certified, solved", "certified, failed", "uncertified, solved", "uncertified, failed"]
    conf = partial(
        plot_heatmaps, [_label(a) for a in runs], cols, [_confusion_panel(runs, config)],
        out / "confusion.png", "Certificate at the target's source vs. solved from mid-range",
    )  # fmt: skip
    guarded(written, notes, "confusion", conf)
    return written, notes


def _csv(runs: Sequence[OrderAnalysis]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["preset", "order", "seed", "target", "rho", "certified", "solved", "limit_margin"])
    for a in runs:
        for seed, s in a.sweeps.items():
            for k in range(s["rho"].size):
                w.writerow(
                    [
                        a.preset,
                        a.order,
                        seed,
                        k,
                        f"{s['rho'][k]:.6g}",
                        int(s["rho"][k] <= 1 - 1e-9),
                        int(s["solved"][k]),
                        f"{s['margin'][k]:.4f}",
                    ]
                )
    return buf.getvalue()


def _num(v: float | None) -> str:
    """A number with one decimal; ``-`` for None (infinite in the run: none certified)."""
    return "-" if v is None or not np.isfinite(v) else f"{v:.1f}"


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.1f} %"


def summary_table(orders: Sequence[Mapping[str, Any]]) -> list[str]:
    """Preset x order: certified fraction, rho quantiles, rate, sweep, predictive value."""
    rows = []
    for s in orders:
        c = s["confusion"]
        rows.append(
            [
                f"`{s['preset']}`",
                s["order"] + (" (own)" if s["own_order"] else ""),
                f"{100 * s['certified_fraction']:.1f} %",
                f"{s['rho']['median']:.3f} ({s['rho']['p5']:.3f}-{s['rho']['p95']:.3f})",
                _num(s["median_iterations_per_decade_certified"]),
                f"{s['sweep_solved']}/{s['sweep_n']}",
                _pct(c["solved_given_certified"]),
                _pct(c["failed_given_uncertified"]),
                _pct(c["accuracy"]),
            ]
        )
    head = [
        "preset",
        "order",
        "certified (uniform q*)",
        "rho median (p5-p95)",
        "iterations per decade (median, certified)",
        "sweep solved",
        "solved if certified",
        "failed if uncertified",
        "accuracy",
    ]
    return table(head, rows)


def confusion_table(orders: Sequence[Mapping[str, Any]]) -> list[str]:
    """The confusion counts per preset and order, summed over the seeds and per seed."""
    rows = []
    for s in orders:
        c = s["confusion"]
        per = "; ".join(
            f"seed {seed}: {v['certified_solved']}/{v['certified_failed']}/"
            f"{v['uncertified_solved']}/{v['uncertified_failed']}"
            for seed, v in s["confusion_per_seed"].items()
        )
        rows.append(
            [
                f"`{s['preset']}`",
                s["order"],
                c["certified_solved"],
                c["certified_failed"],
                c["uncertified_solved"],
                c["uncertified_failed"],
                per,
            ]
        )
    head = [
        "preset",
        "order",
        "certified, solved",
        "certified, failed",
        "uncertified, solved",
        "uncertified, failed",
        "per seed (same order)",
    ]
    return table(head, rows)


def render_markdown(summary: Mapping[str, Any]) -> str:
    """``analysis.md``."""
    st = summary["settings"]
    orders = summary["orders"]
    margin_rows = []
    for s in orders:
        cells = [f"{b['solved']}/{b['certified']}" for b in s["certified_by_limit_margin"]]
        margin_rows.append([f"`{s['preset']}`", s["order"], *cells])
    bins = orders[0]["certified_by_limit_margin"] if orders else []
    margin_head = [
        "preset",
        "order",
        *(f"{100 * b['margin'][0]:g}-{100 * b['margin'][1]:g} %" for b in bins),
    ]
    lines = [
        "# Convergence analysis of the state-space solver",
        "",
        "Generated by `hydrolek-ik analyze` (this project; the paper omits this analysis). "
        f"Chain `{summary['chain']['robot']}` `{summary['chain']['base']}` -> "
        f"`{summary['chain']['tip']}`. The certificate: spectral radius rho < 1 of the "
        "iteration linearised on (x, e) at a solution q* (derivation and assumptions: "
        "`docs/convergence.md`). Certified fraction over "
        f"{st['samples']} configurations uniform within the limits (each the q* of its own "
        f"target); sweeps: {st['n']} targets per seed, seeds {st['seeds']}, one attempt from "
        f"mid-range, tolerance {st['tolerance_m'] * 1e3:g} mm.",
        *section("Certified fraction, rate, and how well the certificate predicts the sweep"),
        *summary_table(orders),
        "",
        "Solved if certified = certified and solved / certified; failed if uncertified = "
        "uncertified and failed / uncertified; the certificate is local (a neighbourhood of "
        "q*), the sweep starts at mid-range.",
        *section("Confusion tables (certificate at the target's source vs. solved)"),
        *confusion_table(orders),
        *section(
            "Certified targets solved, by distance of q* to its nearest limit (share of the range)"
        ),
        *table(margin_head, margin_rows),
        "",
        "Cells: solved / certified targets in the bin, all seeds.",
    ]
    figs = summary.get("figures", {})
    if figs:
        lines += [*section("Figures"), *(f"- `{n}`: ![{k}]({n})" for k, n in figs.items())]
    lines += [f"- {note}" for note in summary.get("figure_notes", [])]
    lines.append("")
    return "\n".join(lines)


def run_analysis(
    out_dir: str | Path,
    chain: Chain,
    config: AnalyzeConfig,
    log: Callable[[str], None] | None = None,
) -> AnalysisStudy:
    """Run the analysis and write ``out_dir`` (checked writable before any work)."""
    out = files.check_output_dir(out_dir)
    t0 = time.perf_counter()
    runs = analyze(chain, config, log)
    summary: dict[str, Any] = {
        "format": ANALYSIS_FORMAT,
        "chain": {"robot": chain.robot.name, "base": chain.base_frame, "tip": chain.tip_frame},
        "settings": {
            "samples": config.samples,
            "seeds": list(config.seeds),
            "n": config.n,
            "tolerance_m": config.tolerance,
            "map_joints": list(config.map_joints),
            "start": "mid-range of the limits, one attempt",
        },
        "orders": [a.summary() for a in runs],
    }
    written = {"sweeps": files.atomic_write_text(out / "sweeps.csv", _csv(runs))}
    figures, notes = _figures(out, runs, chain, config)
    written.update(figures)
    summary["figures"] = {k: p.name for k, p in figures.items()}
    summary["figure_notes"] = notes
    summary["environment"] = environment_info()
    summary["elapsed_s"] = time.perf_counter() - t0
    written["summary"] = files.atomic_write_json(out / "analysis.json", summary)
    written["report"] = files.atomic_write_text(out / "analysis.md", render_markdown(summary))
    return AnalysisStudy(summary, written, time.perf_counter() - t0)
