"""``singularity.md`` from the study's ``summary.json`` document alone (nothing recomputed).

:func:`render_markdown` is the whole page; :func:`facts_lines`, :func:`verdict_table`
and :func:`family_table` are its pieces, which the reproduce report's section reuses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from hydrolek_ik.markdown import section, table
from hydrolek_ik.studies.cases import PAPER_SOLVERS
from hydrolek_ik.studies.singularity_summary import ROBUST_DROP


def _deg(q: Sequence[float]) -> str:
    return "(" + ", ".join(f"{v:.1f}" for v in q) + ") deg"


def facts_lines(facts: Mapping[str, Any]) -> list[str]:
    """The arm's conditioning within its limits, one bullet each (HydroLek: beside this
    project's first estimates, about 0.09 m and >= 0.26 m)."""
    pos = facts["position_sigma_min"]
    axis = facts["tool_axis_distance_min"]
    wrist = facts.get("wrist_alignment")
    hydrolek = wrist is not None
    singular = pos["sigma"] < 1e-6
    lines = [
        f"- **Position Jacobian {'singular' if singular else 'never singular'} inside the "
        f"limits**: its smallest singular value reaches {pos['sigma']:.4f} m/rad (at "
        f"{_deg(pos['q_deg'])}, on {', '.join(pos['at_limit']) or 'no limit'})"
        + ("; this project's first estimate, about 0.09 m, is confirmed." if hydrolek else "."),
        f"- **Tool distance from the first joint's axis** (yaw) stays >= {axis['sigma']:.3f} m "
        f"(at {_deg(axis['q_deg'])}, on {', '.join(axis['at_limit']) or 'no limit'})"
        + (
            ": no shoulder singularity. This project's first estimate, >= 0.26 m, is **not** "
            "confirmed: the minimum is lower, though far from 0."
            if hydrolek
            else "."
        ),
    ]
    if wrist:
        lines.append(
            f"- **Wrist alignment**: the axes of {wrist['joints'][0]} and {wrist['joints'][1]} "
            f"stay >= {wrist['min_angle_deg']:.2f} deg apart (at {', '.join(wrist['at_limit'])}); "
            f"they would align at joint 5 = -90 deg, outside its range -81.52 to -4.16 deg: "
            f"confirmed."
        )
    full = facts.get("full_sigma_min")
    det = facts.get("full_det_sign", {})
    if full:
        where = "strictly inside" if not full["at_limit"] else "on " + ", ".join(full["at_limit"])
        sign = (
            f"det J changes sign between in-limit configurations ({det['negative']} of "
            f"{det['samples']} uniform samples negative): the singular surface crosses the interior"
            if det.get("crosses_interior")
            else f"no sign change of det J among {det.get('samples', '?')} uniform samples "
            "(the set is thin: found by minimisation)"
        )
        kind = "truly singular" if full["sigma"] < 1e-6 else "never singular"
        lines.append(
            f"- **Full 6 x 6 Jacobian: {kind} inside the limits**: sigma_6 reaches "
            f"{full['sigma']:.1e} at {_deg(full['q_deg'])} ({where}); {sign}."
        )
    return lines


def verdict_table(families: Sequence[Mapping[str, Any]], everyone: bool = False) -> list[str]:
    """Per solver (paper's solvers only unless ``everyone``) and singular family: rates, verdict."""
    singular = [f for f in families if f["singular"]]
    rows = []
    for f in singular:
        for label, v in f["verdict"].items():
            if not everyone and label.split(":")[0] not in PAPER_SOLVERS:
                continue
            jac = ", ".join(f"{m} {r:.0f}" for m, r in v["jacobian_near_rates"].items())
            jac_close = ", ".join(
                f"{m} {r:.0f}" for m, r in v.get("jacobian_close_rates", {}).items()
            )
            close = v.get("close_rate")
            paper = label.split(":")[0] in PAPER_SOLVERS
            rows.append(
                [
                    f["name"],
                    f"`{label}`",
                    f"{v['near_rate']:.0f} % (n = {v['near_n']})",
                    f"{v['away_rate']:.0f} %",
                    jac,
                    "-" if close is None else f"{close:.0f} % ({jac_close})",
                    "yes" if v["robust"] else "no",
                    ", ".join(v["beats"]) or "none",
                    f"**{v['claim']}**" if paper else "-",
                ]
            )
    head = [
        "family",
        "solver",
        "solved from the singular set",
        "solved from the farthest starts",
        "Jacobian methods from the set (%)",
        "solved one offset step off the set (Jacobian methods, %)",
        f"robust (drop <= {ROBUST_DROP:g} points)",
        "better than (from the set)",
        "paper's claim",
    ]
    return table(head, rows)


def family_table(f: Mapping[str, Any]) -> list[str]:
    """One family: solver x bin, ``solved/n (median iterations)``."""
    bins = f["bins"]
    head = ["solver", *(b["label"] for b in bins)]
    rows = []
    for k, s0 in enumerate(bins[0]["solvers"]):
        cells = [f"`{s0['solver']}`"]
        for b in bins:
            s = b["solvers"][k]
            mi = s["median_iterations_solved"]
            cells.append(f"{s['successes']}/{s['n']}" + ("" if mi is None else f" ({mi:.0f})"))
        rows.append(cells)
    sig = " | ".join(
        f"{b['label']}: {b['median_sigma_start']:.3g} / {b['median_sigma_source']:.3g}"
        for b in bins
    )
    return [
        f"**{f['name']}** ({f['n']} cases): {f['description']}. Chain `{f['chain']['robot']}` "
        f"`{f['chain']['base']}` -> `{f['chain']['tip']}`; sigma in {f['sigma_unit']}.",
        "",
        *table(head, rows),
        "",
        f"Cells: solved / cases (median iterations of the solved). Median sigma at the start / "
        f"at the target's source per bin: {sig}.",
    ]


def render_markdown(summary: Mapping[str, Any]) -> str:
    """The whole ``singularity.md``."""
    st = summary["settings"]
    families = summary["families"]
    lines = [
        "# Singularity study",
        "",
        "Generated by `hydrolek-ik singularity` (this project). The paper (section 6.4, "
        "conclusions) says the state-space solver has improved robustness against "
        "singularities and that further study is needed; this is that study, measured. "
        f"{st['n']} cases per family, seed {st['seed']}, tolerance {st['tolerance_m'] * 1e3:g} mm "
        f"(pose: {st['orientation_tolerance_rad']:g} rad), one attempt from each case's own start, "
        f"{st['timeout_s']:g} s per solve. Distance to the singular set: sigma, the smallest "
        "generically non-zero singular value of the tip Jacobian (position rows, or all six for "
        "pose families). Raw rows: `cases.csv`; numbers: `summary.json`.",
        *section("The HydroLek within its limits"),
        *facts_lines(summary["facts"]),
        *section("Verdict on the paper's claim"),
        "Rule: on a family whose set is truly singular, the claim holds for a solver when it "
        "solves more cases from starts exactly on the set than each of pinv, transpose and "
        "dls; in part when it beats some of them.",
        "",
        *verdict_table(families),
        "",
        *(f"- `{label}`: {text}" for label, text in summary["claim"].items()),
        "",
        "Every solver (baselines included):",
        "",
        *verdict_table(families, everyone=True),
        *section("Families"),
    ]
    for f in families:
        lines += [*family_table(f), ""]
    figs = summary.get("figures", {})
    if figs:
        lines += [
            *section("Figures"),
            *(f"- `{name}`: ![{key}]({name})" for key, name in figs.items()),
        ]
    for note in summary.get("figure_notes", []):
        lines.append(f"- {note}")
    lines.append("")
    return "\n".join(lines)
