"""The report's singularity and other-robot sections, read from the run's dictionaries.

:func:`planar_case` (section 6.4: the planar arm's singular start),
:func:`singularity_study` (the paper asks for more study of singularities) and
:func:`other_robots` (it lists other robots as future work); the
numbers of the last two are all **ours** (this project's runs), the claims they test the
paper's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hydrolek_ik.reproduce.markdown import section, table, xyz
from hydrolek_ik.studies.robots_report import robots_table
from hydrolek_ik.studies.singularity_markdown import facts_lines, verdict_table


def _matrix(m: Any) -> str:
    return "[" + ", ".join("[" + ", ".join(f"{v + 0.0:g}" for v in row) + "]" for row in m) + "]"


def _planar_matrices(sing: Mapping[str, Any]) -> list[str]:
    """Where the planar state-space matrices come from (not the paper)."""
    m = sing.get("matrices")
    if not m:
        return []
    return [
        "",
        f"`state-space:paper-planar`: A = {_matrix(m['A'])}, B = {_matrix(m['B'])}, "
        f"C = {_matrix(m['C'])} on the error rows {m['error_rows']} (x, y), metres and radians. "
        "**Not printed in the paper**: section 6.4 says only that the state-space solver was "
        "tuned for this arm. They were **chosen in this project, by trial**, after the paper's "
        "HydroLek A = -0.5 I and C = -0.05 I [paper: sec. 6.2], as recorded in the shared paper "
        "notes ('Section 6.4') [ours].",
    ]


def planar_case(sing: Mapping[str, Any]) -> list[str]:
    """Section 6.4: the planar arm's singular start (the paper's case, redone)."""
    lines = section("Section 6.4: singularity of the planar arm")
    if "pending" in sing:
        return [*lines, f"pending: {sing['pending']}"]
    rows = []
    for r in sing["runs"]:
        if "pending" in r:
            rows.append([f"`{r['solver']}`", "", f"pending: {r['pending']}", "", "", ""])
            continue
        q = ", ".join(f"{v:.1f}" for v in r["q_deg"])
        rows.append([f"`{r['solver']}`", f"{r['tolerance_m']:g}", r["status"], r["iterations"],
                     f"({q})", f"({xyz(r['tip_m'][:2])})"])  # fmt: skip
    exact = ", ".join(f"{v:.2f}" for v in sing["exact_branch_deg"])
    lines += [
        "Bundled `planar_3dof` (`base_link` -> `tool0`, three 2 m links, +-60 deg [paper: "
        "Table III]), start q = 0 (tip (6, 0, 0) m), goal (5, 0, 0) m [paper: sec. 6.4]. "
        f"Jacobian at the start (x, y rows): {sing['jacobian_at_start']} [paper: sec. 6.4; "
        "recomputed here]; the error (-1, 0) is orthogonal to its column space, so J^T e = 0 and "
        "eq. (12) is 0/0 [ours; the paper prints alpha = 0] (the pseudo-inverse and DLS steps "
        "are zero too).",
        *_planar_matrices(sing),
        "",
        *table(
            ["solver [ours]", "tolerance (m)", "status", "iterations", "q (deg)", "tip (m)"], rows
        ),
        "",
        f"Paper: state-space answer (47.6, -60.0, -18.8) deg [paper: sec. 6.4], whose tip is "
        f"({xyz(sing['paper_answer_tip_m'][:2])}) m [ours: FK]: a loose stop (about 0.02 m) "
        f"[inference: from that FK; the paper states no tolerance] on the branch of the exact "
        f"solution ({exact}) deg [ours].",
    ]
    if sing.get("figure"):
        lines += ["", *table(["paper", "ours"], [[
            "Fig. 7: the arm reaching (5, 0) [paper: Fig. 7]",
            f"![singularity]({sing['figure']}) (error against iteration) [ours]",
        ]])]  # fmt: skip
    return lines


def singularity_study(study: Mapping[str, Any]) -> list[str]:
    """The singularity study in brief: facts, the verdict on the paper's claim."""
    lines = section("Singularity study (the paper's open question; all numbers ours)")
    if "pending" in study:
        return [*lines, f"pending: {study['pending']}"]
    st = study["settings"]
    folder = study.get("folder", ".")
    lines += [
        "The paper concludes that the state-space solver copes better with singularities "
        "[paper: section 7], from one planar case [paper: section 6.4], and asks for more "
        "study. Ours: `hydrolek-ik singularity` "
        f"({st['n']} cases per family{', quick sizes' if st.get('quick') else ''}); full "
        f"page: `{folder}/singularity.md`, rows: `{folder}/cases.csv`.",
        "",
        *facts_lines(study["facts"]),
        "",
        "Verdict (rule: the claim holds on a family with a real singular set when the "
        "solver solves more cases from starts exactly on the set than each of pinv, "
        "transpose and dls):",
        "",
        *verdict_table(study["families"]),
        "",
        *(f"- `{label}`: {text}" for label, text in study["claim"].items()),
    ]
    return lines


def other_robots(study: Mapping[str, Any]) -> list[str]:
    """The cross-robot table (robot and mode x solver)."""
    lines = section("Other robots (the paper's future work; all numbers ours)")
    if "pending" in study:
        return [*lines, f"pending: {study['pending']}"]
    st = study["settings"]
    folder = study.get("folder", ".")
    tuned = (
        f"tuned rows: one `hydrolek-ik tune` per robot and solver, CMA-ES, budget "
        f"{st['tune_budget']} evaluations of {st['tune_train']} training targets"
        if st["tune"]
        else "no tuned rows in this run"
    )
    return [
        *lines,
        f"`hydrolek-ik study-robots`: {st['n']} targets per robot and mode, one attempt from "
        f"mid-range, {st['tolerance_m'] * 1e3:g} mm (pose: {st['orientation_tolerance_rad']:g} "
        f"rad); the paper's solvers with their non-HydroLek defaults (`ik-pid:scaled`, "
        f"`state-space:jacobian`) and {tuned}. Full page: `{folder}/robots.md`.",
        "",
        "Cells: solved / median iterations (solved) / median ms per solve.",
        "",
        *robots_table(study),
    ]
