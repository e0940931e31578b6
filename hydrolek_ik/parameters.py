"""Tuned-parameter files: a solver's parameters plus what they were tuned for.

Format (JSON, ``format = "hydrolek-ik/parameters@1"``)::

    {
      "format": "hydrolek-ik/parameters@1",
      "solver": "state-space",
      "chain": {"robot": "brokk_hydrolek", "base": "right_base", "tip": "right_tool0",
                "joint_names": [...], "model_hash": "<sha256 of the URDF text>"},
      "params": {...solver parameters, arrays as nested lists...},
      "tuning": {...optimiser, budget, seeds, held-out scores...}
    }

A file is refused for another solver or for a chain with other joints; a model-hash
mismatch (same joints, edited URDF) is allowed but recorded in ``ParameterFile.warnings``.
"""

from __future__ import annotations

import json
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydrolek_ik import files
from hydrolek_ik.exceptions import ParameterFileError
from hydrolek_ik.model import Chain

FORMAT = "hydrolek-ik/parameters@1"

#: Folder of the parameter files shipped with the package (tuned presets).
BUNDLED_PRESETS_DIR = Path(__file__).resolve().parent / "presets"


@dataclass
class ParameterFile:
    """Contents of a tuned-parameter file.

    Attributes:
        solver: Registered solver name.
        chain: Chain description (robot, base, tip, joint_names, model_hash).
        params: Solver parameters (JSON values; arrays as nested lists).
        tuning: Provenance and scores of the tuning run.
        warnings: Non-fatal mismatches found when loading.
    """

    solver: str
    chain: dict[str, Any]
    params: dict[str, Any]
    tuning: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    preset: str | None = None

    def to_json(self) -> dict[str, Any]:
        """The JSON document."""
        return {
            "format": FORMAT,
            "preset": self.preset,
            "solver": self.solver,
            "chain": self.chain,
            "params": self.params,
            "tuning": self.tuning,
        }


def chain_signature(chain: Chain) -> dict[str, Any]:
    """What a parameter file records about the chain it was tuned for."""
    return {
        "robot": chain.robot.name,
        "base": chain.base_frame,
        "tip": chain.tip_frame,
        "joint_names": list(chain.joint_names),
        "model_hash": chain.robot.model_hash,
        "geometry_hash": chain.geometry_hash,
    }


def save_parameter_file(path: str | os.PathLike[str], pfile: ParameterFile) -> Path:
    """Write ``pfile`` as JSON (atomic replace); returns the path."""
    return files.atomic_write_text(path, _compact_json(pfile.to_json()) + "\n")


class ParameterMismatchWarning(UserWarning):
    """A parameter file is used on a chain whose kinematics differ from its tuning chain."""


_NUMBER_LIST = re.compile(r"\[\s*([-+0-9.eE]+(?:,\s*[-+0-9.eE]+)*)\s*\]")


def _compact_json(doc: dict[str, Any]) -> str:
    """Indented JSON with every innermost list of numbers on one line (matrix rows)."""
    text = files.dumps(doc)
    return _NUMBER_LIST.sub(
        lambda m: "[" + ", ".join(v.strip() for v in m.group(1).split(",")) + "]", text
    )


def load_parameter_file(
    path: str | os.PathLike[str], solver: str | None = None, chain: Chain | None = None
) -> ParameterFile:
    """Read and check a parameter file.

    Args:
        path: JSON file written by :func:`save_parameter_file` or ``hydrolek-ik tune``.
        solver: When given, the file must be for this solver.
        chain: When given, the file must be for a chain with the same joints.

    Raises:
        ParameterFileError: Missing, unreadable, wrong format, or for another solver/chain.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterFileError(f"parameter file not found: {p}")
    try:
        doc = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ParameterFileError(f"{p}: not a JSON parameter file: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ParameterFileError(f"{p}: 'format' must be {FORMAT!r}")
    for key, kind in (("solver", str), ("chain", dict), ("params", dict)):
        if not isinstance(doc.get(key), kind):
            raise ParameterFileError(f"{p}: missing or invalid {key!r}")
    tuning = doc.get("tuning", {})
    preset = doc.get("preset")
    pfile = ParameterFile(
        doc["solver"],
        doc["chain"],
        doc["params"],
        tuning if isinstance(tuning, dict) else {},
        preset=preset if isinstance(preset, str) else None,
    )
    if solver is not None and pfile.solver != solver:
        raise ParameterFileError(f"{p}: parameters are for solver {pfile.solver!r}, not {solver!r}")
    if chain is not None:
        want = chain_signature(chain)
        same_geometry = pfile.chain.get("geometry_hash") == want["geometry_hash"]
        same_joints = list(pfile.chain.get("joint_names", [])) == want["joint_names"]
        if not same_joints and not same_geometry:
            raise ParameterFileError(
                f"{p}: tuned for joints {pfile.chain.get('joint_names')} of "
                f"{pfile.chain.get('robot')!r}, but the chain has {want['joint_names']} "
                f"and different kinematics"
            )
        if not same_geometry:
            message = (
                f"{p}: the chain's kinematics differ from those the parameters were tuned "
                f"for (geometry hash mismatch): re-tune with `hydrolek-ik tune`"
            )
            pfile.warnings.append(message)
            warnings.warn(message, ParameterMismatchWarning, stacklevel=2)
    return pfile


_bundled_cache: dict[Path, ParameterFile] = {}


def bundled_presets(solver: str, chain: Chain) -> dict[str, dict[str, Any]]:
    """Presets shipped as parameter files for ``solver`` on a chain with these kinematics.

    A file under :data:`BUNDLED_PRESETS_DIR` applies when its solver matches and its
    recorded geometry hash equals the chain's (:attr:`Chain.geometry_hash`): the same
    file serves both HydroLek arms, and never an edited arm. Its ``preset`` field names
    it (e.g. ``tuned``).
    """
    out: dict[str, dict[str, Any]] = {}
    if not BUNDLED_PRESETS_DIR.is_dir():
        return out
    for path in sorted(BUNDLED_PRESETS_DIR.glob("*.json")):
        if path not in _bundled_cache:
            _bundled_cache[path] = load_parameter_file(path)
        pfile = _bundled_cache[path]
        if pfile.solver != solver or not pfile.preset:
            continue
        if pfile.chain.get("geometry_hash") == chain.geometry_hash:
            out[pfile.preset] = dict(pfile.params)
    return out
