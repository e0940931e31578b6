"""The paper's numbers and set-up, quoted in the report beside ours (constants only)."""

from __future__ import annotations

#: The single goal of sections 6.1-6.2, as printed (units not stated; read as mm or cm).
PAPER_GOAL = (-10.0, 50.0, -20.0)
#: Table II: ms per solve at 5, 2, 1, 0.1 mm (None = N/A in the paper).
PAPER_TABLE2: dict[str, tuple[float | None, ...]] = {
    "pinv": (0.823, 1.115, 1.368, 1.727),
    "transpose": (0.951, 1.327, 1.602, 2.391),
    "dls": (1.091, 1.524, 1.780, 2.538),
    "ik-pid": (16.258, 16.231, 16.147, None),
    "state-space": (0.604, 0.763, 0.875, 1.310),
}
PAPER_TOLERANCES = (5e-3, 2e-3, 1e-3, 1e-4)
#: Success counts of 1000 at 1 mm (sections 6.1, 6.2).
PAPER_COUNTS = {
    "ik-pid:paper-p": 960,
    "ik-pid:paper": 994,
    "state-space:paper": 665,
    "state-space:tuned": 993,
}
#: Section 6.4: the paper's planar answer [deg].
PAPER_PLANAR_ANSWER_DEG = (47.6, -60.0, -18.8)
PLANAR_TARGET = (5.0, 0.0, 0.0)
#: Fig. 4 gains (Ki = Kd = 0): dashed, thin, thick.
FIG4_GAINS = (0.0848, 0.0847, 0.02)
#: Where the substitute goal sits between the boundary point nearest the paper's goal
#: (fraction 0) and mid-range of the limits (fraction 1), in joint space.
SUBSTITUTE_FRACTION = 0.25
