"""The singularity study's numbers: bins of the distance to the singular set, the verdict.

:func:`summarise` turns the runs into one JSON-ready document (per family: the bins of
the distance to the singular set, each solver's success rate, iterations and final error
per bin, and the verdict on the paper's claim); ``singularity.md`` and the reproduce
report's section are rendered from that document alone.

**Verdict rule.** The paper concludes that the state-space solver copes better with
singularities than the Jacobian methods (section 7). On a family whose set is truly
singular, a configuration's *near* rate is its success rate from starts exactly on the
set (offset 0), its *away* rate that from the largest offset. The claim **holds** for a
configuration on that family when its near rate is above the near rate of each of
``pinv``, ``transpose`` and ``dls``, **holds in part** when it is above some of them
(they are named), and **does not hold** when it is above none. A configuration is called
*robust* when its near rate is within 5 percentage points of its away rate. On families
without a singular set inside the limits the claim is **moot** (nothing to be robust
against) and only the trend with conditioning is reported.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from hydrolek_ik.model import FloatArray
from hydrolek_ik.studies.cases import JACOBIAN_METHODS, PAPER_SOLVERS
from hydrolek_ik.studies.singularity import (
    SINGULARITY_FORMAT,
    FamilyRun,
    SingularityConfig,
    groups_in_order,
)

#: Largest drop [percentage points] from the away rate that still counts as robust.
ROBUST_DROP = 5.0

#: Quantile bins of the uniform families (by sigma at the target's source).
UNIFORM_BINS = 4


def _median(values: FloatArray) -> float | None:
    v = values[np.isfinite(values)]
    return float(np.median(v)) if v.size else None


def _bins(run: FamilyRun) -> tuple[list[str], np.ndarray]:
    """Bin labels and each case's bin index: start offsets, or sigma-at-source quartiles."""
    fam = run.family
    if np.all(np.isnan(fam.offset)):
        sig = run.sigma_source
        edges = np.quantile(sig, np.linspace(0, 1, UNIFORM_BINS + 1))
        index = np.clip(np.searchsorted(edges, sig, "right") - 1, 0, UNIFORM_BINS - 1)
        labels = [f"sigma_src {edges[k]:.3g}-{edges[k + 1]:.3g}" for k in range(UNIFORM_BINS)]
        return labels, index
    labels = groups_in_order(list(fam.cases.groups))
    lookup = {g: i for i, g in enumerate(labels)}
    return labels, np.array([lookup[g] for g in fam.cases.groups])


def _bin_stats(run: FamilyRun, k: int, index: np.ndarray) -> list[dict[str, Any]]:
    """Per solver, the statistics of bin ``k``."""
    sel = index == k
    out = []
    for o in run.outcomes:
        ok = o.success[sel]
        out.append(
            {
                "solver": o.label,
                "n": int(sel.sum()),
                "successes": int(ok.sum()),
                "rate": float(100.0 * ok.mean()) if ok.size else None,
                "median_iterations_solved": _median(o.iterations[sel][ok]),
                "median_position_error_m": _median(o.position_error[sel]),
                "median_sigma_answer": _median(run.sigma_answer[o.label][sel]),
            }
        )
    return out


def _claim(
    singular: bool, r_near: float | None, jac_near: dict[str, float]
) -> tuple[str, list[str]]:
    """The verdict on one family and the Jacobian methods beaten from singular starts."""
    if not singular:
        return "moot", []
    if r_near is None or not jac_near:
        return "untested", []
    beaten = [m for m, r in jac_near.items() if r is not None and r_near > r]
    if len(beaten) == len(jac_near):
        return "holds", beaten
    return ("holds in part" if beaten else "does not hold"), beaten


def _verdicts(run: FamilyRun, stats: list[list[dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Per solver: near and away rates, the Jacobian methods' near rates, the verdict."""
    near, away = stats[0], stats[-1]
    close = stats[1] if len(stats) > 2 else away  # the smallest non-zero offset
    jac_near = {s["solver"]: s["rate"] for s in near if s["solver"] in JACOBIAN_METHODS}
    jac_close = {s["solver"]: s["rate"] for s in close if s["solver"] in JACOBIAN_METHODS}
    out = {}
    for s_near, s_close, s_away in zip(near, close, away, strict=True):
        label = s_near["solver"]
        r_near, r_away = s_near["rate"], s_away["rate"]
        robust = r_near is not None and r_away is not None and r_near >= r_away - ROBUST_DROP
        claim, beaten = _claim(run.family.singular, r_near, jac_near)
        out[label] = {
            "near_rate": r_near,
            "close_rate": s_close["rate"],
            "away_rate": r_away,
            "near_n": s_near["n"],
            "jacobian_near_rates": jac_near,
            "jacobian_close_rates": jac_close,
            "beats": beaten,
            "robust": bool(robust),
            "claim": claim,
        }
    return out


def family_summary(run: FamilyRun) -> dict[str, Any]:
    """The document of one family (see the module docstring)."""
    fam = run.family
    labels, index = _bins(run)
    stats = [_bin_stats(run, k, index) for k in range(len(labels))]
    return {
        "name": fam.name,
        "description": fam.description,
        "chain": {
            "robot": fam.chain.robot.name,
            "base": fam.chain.base_frame,
            "tip": fam.chain.tip_frame,
        },
        "rows": fam.rows,
        "singular": fam.singular,
        "n": len(fam.cases),
        "sigma_unit": "m/rad" if fam.rows == 3 else "mixed (m/rad rows 1-3, rad/rad rows 4-6)",
        "sigma_start_range": [float(run.sigma_start.min()), float(run.sigma_start.max())],
        "sigma_source_range": [float(run.sigma_source.min()), float(run.sigma_source.max())],
        "bins": [
            {
                "label": lab,
                "median_sigma_start": _median(run.sigma_start[index == k]),
                "median_sigma_source": _median(run.sigma_source[index == k]),
                "solvers": stats[k],
            }
            for k, lab in enumerate(labels)
        ],
        "verdict": _verdicts(run, stats),
    }


def _rates(rates: dict[str, float]) -> str:
    return ", ".join(f"{m} {r:.0f} %" for m, r in rates.items())


def claim_statement(families: Sequence[dict[str, Any]]) -> dict[str, str]:
    """One sentence per paper-solver configuration: does the claim hold, with the numbers."""
    out: dict[str, str] = {}
    singular = [f for f in families if f["singular"]]
    labels = [lab for f in singular for lab in f["verdict"] if lab.split(":")[0] in PAPER_SOLVERS]
    for label in dict.fromkeys(labels):
        parts, verdicts = [], []
        for f in singular:
            v = f["verdict"].get(label)
            if v is None or v["near_rate"] is None:
                continue
            verdicts.append(v["claim"])
            close = v.get("close_rate")
            parts.append(
                f"{f['name']}: {v['claim']} (solved {v['near_rate']:.0f} % from starts on the "
                f"singular set, {v['away_rate']:.0f} % from the farthest starts; Jacobian "
                f"methods from the set: {_rates(v['jacobian_near_rates'])}"
                + (
                    f"; from starts one offset step off the set: {close:.0f} % against "
                    f"{_rates(v['jacobian_close_rates'])}"
                    if close is not None and v.get("jacobian_close_rates")
                    else ""
                )
                + ")"
            )
        if verdicts and all(v == "holds" for v in verdicts):
            overall = "holds"
        elif verdicts and all(v == "does not hold" for v in verdicts):
            overall = "does not hold"
        else:
            overall = "holds in part"
        out[label] = f"{overall}: " + "; ".join(parts)
    return out


def summarise(
    runs: Sequence[FamilyRun], facts: dict[str, Any], config: SingularityConfig
) -> dict[str, Any]:
    """The ``summary.json`` document."""
    families = [family_summary(r) for r in runs]
    return {
        "format": SINGULARITY_FORMAT,
        "settings": {
            "n": config.n,
            "seed": config.seed,
            "tolerance_m": config.tolerance,
            "orientation_tolerance_rad": config.orientation_tolerance,
            "timeout_s": config.timeout,
            "quick": config.quick,
            "figures": config.figures,
            "start": "each case's own start (see the family descriptions)",
            "attempts": 1,
        },
        "facts": facts,
        "families": families,
        "claim": claim_statement(families),
    }
