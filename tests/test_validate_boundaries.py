"""Boundary and exact-verdict tests of the URDF validator (:mod:`hydrolek_ik.validate`).

Each test pins a verdict that a plausible one-token bug in the validator would change; they
were written against the survivors of a cosmic-ray run (``mutation/validate_survivors.md``).
Expected verdicts come from the URDF specification (wiki.ros.org/urdf/XML), from physics
(principal moments of a rod, a plate, scale invariance of the triangle inequality) or from
working the small example by hand, never from re-running the validator's own constants.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from hydrolek_ik.validate import validate_urdf_text

AXIS_LIMIT = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/>'
ROOTS_TAIL = ": a URDF must be a single tree (one root link); connect them with joints"


def robot(*parts: str) -> str:
    return '<robot name="r">' + "".join(parts) + "</robot>"


def link(name: str, body: str = "") -> str:
    return f'<link name="{name}">{body}</link>'


def joint(
    name: str, parent: str, child: str, jtype: str = "revolute", body: str = AXIS_LIMIT
) -> str:
    return (
        f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/>'
        f'<child link="{child}"/>{body}</joint>'
    )


def inertia(ixx=1.0, iyy=1.0, izz=1.0, ixy=0.0, ixz=0.0, iyz=0.0) -> str:
    values = {"ixx": ixx, "ixy": ixy, "ixz": ixz, "iyy": iyy, "iyz": iyz, "izz": izz}
    return "<inertia " + " ".join(f'{k}="{v!r}"' for k, v in values.items()) + "/>"


def inertial(mass: str = "1", moments: str | None = None) -> str:
    return f'<inertial><mass value="{mass}"/>{inertia() if moments is None else moments}</inertial>'


def one_link(body: str) -> list[str]:
    """The problems of a robot made of the single link 'a' with ``body``."""
    return validate_urdf_text(robot(link("a", body)))


def visual(shape: str, kind: str = "visual") -> str:
    return f"<{kind}><geometry>{shape}</geometry></{kind}>"


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis rpy rotation Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotated_inertia(principal: tuple[float, float, float], rpy: tuple[float, float, float]) -> str:
    """The <inertia> of a body with these principal moments, seen in a frame rotated by rpy."""
    r = rotation(*rpy)
    t = r @ np.diag(principal) @ r.T
    entries = (t[0, 0], t[1, 1], t[2, 2], t[0, 1], t[0, 2], t[1, 2])
    return inertia(*(float(e) for e in entries))


ORIENTATIONS = [(0.3, 0.2, 0.1), (1.0, 0.5, 0.25), (0.1, 0.7, 1.3), (2.0, -1.1, 0.4)]


# --------------------------------------------------------------------------- numbers


def test_more_numbers_than_expected_are_refused() -> None:
    extra_xyz = joint("j", "base", "a", body='<origin xyz="0 0 0.1 0"/>' + AXIS_LIMIT)
    assert validate_urdf_text(robot(link("base"), link("a"), extra_xyz)) == [
        "joint 'j': origin xyz '0 0 0.1 0' is not 3 finite numbers"
    ]
    assert one_link('<inertial><mass value="1 2"/>' + inertia() + "</inertial>") == [
        "link 'a': mass value '1 2' is not a finite number"
    ]


def _pinocchio_reads(mass: str = "1", xyz: str = "0 0 1") -> tuple[float, list[float]] | None:
    """The mass and joint origin Pinocchio (urdfdom) loads, or None when it refuses the file."""
    import pinocchio as pin

    origin = f'<origin xyz="{xyz}"/>'
    xml = robot(
        link("base"), link("a", inertial(mass)), joint("j", "base", "a", body=origin + AXIS_LIMIT)
    )
    try:
        model = pin.buildModelFromXML(xml)
    except ValueError:
        return None
    return float(model.inertias[1].mass), [float(v) for v in model.jointPlacements[1].translation]


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1", 1.0),
        ("+2", 2.0),
        (".5", 0.5),
        ("5.", 5.0),
        ("1E+3", 1000.0),
        ("-2.5e-1", -0.25),
        ("007", 7.0),
        (" 3", 3.0),
    ],
)
def test_numbers_urdfdom_reads_are_accepted(text: str, value: float) -> None:
    assert _pinocchio_reads(mass=text) == (value, [0.0, 0.0, 1.0])
    expected = [] if value >= 0 else [f"link 'a': negative mass {value}"]
    assert one_link(inertial(text)) == expected


@pytest.mark.parametrize(
    ("text", "meant"),
    [
        ("1_000", 1000.0),
        ("\uff11", 1.0),
        ("\u0663", 3.0),
        ("2 ", 2.0),
        ("2\u00a0", 2.0),
        ("4&#9;", 4.0),
    ],
)
def test_numbers_urdfdom_misreads_are_refused(text: str, meant: float) -> None:
    """Python's float() reads these (digit separators, full-width and Arabic-Indic digits,
    whitespace after the number); urdfdom does not, and Pinocchio loads a mass of 0."""
    read = _pinocchio_reads(mass=text)
    assert read is None or read[0] != meant
    problems = one_link(inertial(text))
    assert len(problems) == 1
    assert problems[0].startswith("link 'a': mass value ")
    assert problems[0].endswith(" is not a finite number")


@pytest.mark.parametrize("text", ["1e999", "-1e999", "1e", "0x10", "1.2.3", "--1", "."])
def test_non_numbers_and_overflow_are_refused(text: str) -> None:
    assert one_link(inertial(text)) == [f"link 'a': mass value {text!r} is not a finite number"]
    xyz = f"0 {text} 0"
    xml = robot(
        link("base"), link("a"), joint("j", "base", "a", body=f'<origin xyz="{xyz}"/>' + AXIS_LIMIT)
    )
    assert validate_urdf_text(xml) == [f"joint 'j': origin xyz {xyz!r} is not 3 finite numbers"]


def test_vectors_are_split_at_spaces_only() -> None:
    """urdfdom splits a vector at spaces (runs of them are fine) and refuses other separators."""
    assert _pinocchio_reads(xyz="  0  0   1 ") == (1.0, [0.0, 0.0, 1.0])
    xml = robot(
        link("base"),
        link("a"),
        joint("j", "base", "a", body='<origin xyz="  0  0   1 "/>' + AXIS_LIMIT),
    )
    assert validate_urdf_text(xml) == []
    # (the messages show the attribute as Python's repr does: "\\xa0", "\\t")
    for xyz, shown in [("0\u00a00\u00a01", r"0\xa00\xa01"), ("0&#9;0&#9;1", r"0\t0\t1")]:
        assert _pinocchio_reads(xyz=xyz) is None
        body = f'<origin xyz="{xyz}"/>' + AXIS_LIMIT
        assert validate_urdf_text(
            robot(link("base"), link("a"), joint("j", "base", "a", body=body))
        ) == [f"joint 'j': origin xyz '{shown}' is not 3 finite numbers"]


# --------------------------------------------------------------------------- inertials


def test_zero_mass_and_zero_inertia_are_valid() -> None:
    """The spec's default for a link without <inertial> is zero mass and zero inertia."""
    zero = inertia(0.0, 0.0, 0.0)
    assert one_link(inertial("0", zero)) == []
    assert one_link(inertial("0.0", zero)) == []


def test_missing_mass_value_and_moment_are_reported() -> None:
    assert one_link("<inertial><mass/>" + inertia() + "</inertial>") == [
        "link 'a': missing mass value"
    ]
    no_izz = '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0"/>'
    assert one_link(inertial("1", no_izz)) == ["link 'a': missing inertia izz"]


def test_every_inertial_is_checked_when_there_are_two() -> None:
    first_without_inertia = '<inertial><mass value="1"/></inertial>'
    assert one_link(first_without_inertia + inertial("-2")) == [
        "link 'a': 2 <inertial> elements (at most one allowed)",
        "link 'a': <inertial> without <inertia>",
        "link 'a': negative mass -2.0",
    ]
    first_with_nan = inertial("1", '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="nan"/>')
    assert one_link(first_with_nan + inertial("1", inertia(1.0, 1.0, 3.0))) == [
        "link 'a': 2 <inertial> elements (at most one allowed)",
        "link 'a': inertia izz 'nan' is not a finite number",
        "link 'a': inertia violates the triangle inequality (principal moments 1, 1, 3)",
    ]


def test_indefinite_inertia_is_not_positive_semi_definite() -> None:
    # [[1, 2, 0], [2, 1, 0], [0, 0, 1]] has eigenvalues -1, 1 and 3 (1 -+ 2, and 1).
    assert one_link(inertial("1", inertia(1.0, 1.0, 1.0, ixy=2.0))) == [
        "link 'a': inertia tensor is not positive semi-definite"
    ]
    # A negative moment (it breaks the triangle inequality too: p0 + p1 < p1 <= p2, but
    # definiteness is the defect to name).
    assert one_link(inertial("1", inertia(-0.1, 2.0, 2.0))) == [
        "link 'a': inertia tensor is not positive semi-definite"
    ]


def test_triangle_violation_names_the_sorted_principal_moments() -> None:
    # Principal moments 1, 2, 4 given out of order: 1 + 2 < 4.
    assert one_link(inertial("1", inertia(4.0, 1.0, 2.0))) == [
        "link 'a': inertia violates the triangle inequality (principal moments 1, 2, 4)"
    ]
    # 0.5 + 2 < 2.6 although twice the middle moment is not.
    assert one_link(inertial("1", inertia(2.6, 0.5, 2.0))) == [
        "link 'a': inertia violates the triangle inequality (principal moments 0.5, 2, 2.6)"
    ]


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), *ORIENTATIONS])
def test_thin_rod_and_flat_plate_are_valid_in_any_frame(rpy) -> None:
    """A thin rod (moments 0, I, I) and a flat plate (Iz = Ix + Iy, the perpendicular-axis
    theorem) sit exactly on the boundary of physical inertias: valid, whatever the frame
    their tensor is written in (rounding of the rotated entries must not matter)."""
    assert one_link(inertial("1", rotated_inertia((0.0, 1.0, 1.0), rpy))) == []
    assert one_link(inertial("1", rotated_inertia((1.0, 1.0, 2.0), rpy))) == []
    assert one_link(inertial("1", rotated_inertia((0.25, 0.25, 0.5), rpy))) == []


@pytest.mark.parametrize(
    ("scale", "moments"),
    [
        (1e-12, "1e-12, 2e-12, 4e-12"),
        (1e-10, "1e-10, 2e-10, 4e-10"),
        (1e-6, "1e-06, 2e-06, 4e-06"),
        (1.0, "1, 2, 4"),
        (1e4, "10000, 20000, 40000"),
    ],
)
def test_inertia_verdicts_do_not_depend_on_units(scale: float, moments: str) -> None:
    """Both physical conditions are homogeneous in the moments, so scaling a tensor (a
    milligram part, a ten-tonne machine) cannot change the verdict."""
    bad = inertia(4.0 * scale, 1.0 * scale, 2.0 * scale)
    assert one_link(inertial("1", bad)) == [
        f"link 'a': inertia violates the triangle inequality (principal moments {moments})"
    ]
    for rpy in ORIENTATIONS:
        plate = rotated_inertia((1.0 * scale, 1.0 * scale, 2.0 * scale), rpy)
        assert one_link(inertial("1", plate)) == []


# --------------------------------------------------------------------------- geometry


def test_zero_sizes_are_valid() -> None:
    """The spec asks for side lengths and radii, not positive ones; real files use zero-size
    placeholders (sdformat's own URDF fixtures have <sphere radius="0"/> collisions)."""
    assert one_link(visual('<box size="1 0 1"/>')) == []
    assert one_link(visual('<box size="0 0 0"/>')) == []
    assert one_link(visual('<cylinder radius="0" length="1"/>', "collision")) == []
    assert one_link(visual('<cylinder radius="0.1" length="0"/>', "collision")) == []
    assert one_link(visual('<sphere radius="0"/>', "collision")) == []


def test_negative_sizes_are_reported_with_their_value() -> None:
    assert one_link(visual('<cylinder radius="0.1" length="-0.5"/>', "collision")) == [
        "link 'a' collision #1: negative cylinder length -0.5"
    ]
    assert one_link(visual('<cylinder radius="-0.5" length="1"/>')) == [
        "link 'a' visual #1: negative cylinder radius -0.5"
    ]
    assert one_link(visual('<sphere radius="-0.5"/>')) == [
        "link 'a' visual #1: negative sphere radius -0.5"
    ]
    assert one_link(visual('<box size="1 -0.5 1"/>')) == [
        "link 'a' visual #1: box size '1 -0.5 1' is not 3 non-negative numbers"
    ]


def test_sphere() -> None:
    assert (
        one_link(visual('<sphere radius="0.1"/>') + visual('<sphere radius="2"/>', "collision"))
        == []
    )
    assert one_link(visual("<sphere/>")) == ["link 'a' visual #1: missing sphere radius"]


def test_mesh() -> None:
    assert one_link(visual('<mesh filename="package://r/meshes/a.stl"/>')) == []
    scaled = '<mesh filename="meshes/a.dae" scale="0.001 0.001 0.001"/>'
    mirrored = '<mesh filename="meshes/a.dae" scale="-1 1 1"/>'
    assert one_link(visual(scaled) + visual(mirrored, "collision")) == []
    assert one_link(visual("<mesh/>")) == ["link 'a' visual #1: mesh without a filename"]
    assert one_link(visual('<mesh filename=""/>')) == [
        "link 'a' visual #1: mesh without a filename"
    ]
    assert one_link(visual('<mesh filename="a.stl" scale="1 1"/>')) == [
        "link 'a' visual #1: mesh scale '1 1' is not 3 finite numbers"
    ]


@pytest.mark.parametrize("tag", ["Box", "cone", "plane", "Sphere"])
def test_unknown_shapes(tag: str) -> None:
    """Tags are case-sensitive; the URDF shapes are box, cylinder, sphere and mesh."""
    assert one_link(visual(f'<{tag} radius="1" size="1 1 1" filename="a.stl"/>')) == [
        f"link 'a' visual #1: unknown geometry <{tag}>"
    ]


def test_each_visual_and_collision_is_numbered_and_checked() -> None:
    good = visual('<box size="1 1 1"/>')
    assert one_link(good + visual('<sphere radius="-0.5"/>')) == [
        "link 'a' visual #2: negative sphere radius -0.5"
    ]
    assert one_link("<visual/>" + visual('<box size="1 1"/>')) == [
        "link 'a' visual #1: missing <geometry>",
        "link 'a' visual #2: box size '1 1' is not 3 non-negative numbers",
    ]
    assert one_link(visual("") + visual('<box size="1 1"/>')) == [
        "link 'a' visual #1: <geometry> must hold exactly one shape, found 0",
        "link 'a' visual #2: box size '1 1' is not 3 non-negative numbers",
    ]
    two_shapes = visual('<box size="1 1 1"/><sphere radius="1"/>', "collision")
    assert one_link(two_shapes) == [
        "link 'a' collision #1: <geometry> must hold exactly one shape, found 2"
    ]


# --------------------------------------------------------------------------- parsing safety


def test_external_entities_are_never_loaded(tmp_path: Path) -> None:
    """An entity naming a local file must not pull its content into the document (XXE)."""
    smuggled = tmp_path / "extra.xml"
    smuggled.write_text('<link name="smuggled"/>', encoding="utf-8")
    xml = (
        f'<!DOCTYPE robot [<!ENTITY extra SYSTEM "{smuggled.as_uri()}">]>'
        '<robot name="r"><link name="a"/>&extra;</robot>'
    )
    assert validate_urdf_text(xml) == []
    # Nested entities (the "billion laughs") are refused, quickly, as one problem.
    levels = ['<!ENTITY e0 "ha">'] + [
        f'<!ENTITY e{i} "{f"&e{i - 1};" * 10}">' for i in range(1, 10)
    ]
    bomb = f'<!DOCTYPE robot [{"".join(levels)}]><robot name="&e9;"><link name="a"/></robot>'
    start = time.monotonic()
    problems = validate_urdf_text(bomb)
    assert time.monotonic() - start < 5.0
    assert len(problems) == 1
    assert problems[0].startswith("not well-formed XML: ")


def test_absurdly_deep_documents_are_refused() -> None:
    """A URDF is a few levels deep; a 1000-level document is refused, not parsed."""
    deep = "<x>" * 1000 + "</x>" * 1000
    problems = validate_urdf_text(robot(link("a"), deep))
    assert len(problems) == 1
    assert problems[0].startswith("not well-formed XML: ")


@pytest.mark.parametrize("tag", ["Robot", "model", "sdf"])
def test_root_must_be_exactly_robot(tag: str) -> None:
    assert validate_urdf_text(f'<{tag} name="r"><link name="a"/></{tag}>') == [
        f"root element is <{tag}>, expected <robot>"
    ]


# --------------------------------------------------------------------------- links and joints


def test_elements_after_a_bad_link_are_still_read() -> None:
    assert validate_urdf_text(robot("<link/>", link("a"))) == ["link #1 has no name attribute"]
    xml = robot(link("a"), link("a"), link("b"), joint("j", "a", "b"))
    assert validate_urdf_text(xml) == ["duplicate link name 'a'"]


def test_elements_after_a_bad_joint_are_still_read() -> None:
    unnamed = '<joint type="fixed"><parent link="base"/><child link="a"/></joint>'
    xml = robot(link("base"), link("a"), unnamed, joint("j", "base", "a"))
    assert validate_urdf_text(xml) == ["joint #1 has no name attribute"]
    xml = robot(
        link("base"),
        link("a"),
        link("b"),
        joint("j", "base", "a"),
        joint("j", "base", "a"),
        joint("k", "a", "b"),
    )
    assert validate_urdf_text(xml) == ["duplicate joint name 'j'"]


def test_two_parent_elements() -> None:
    two = '<joint name="j" type="fixed"><parent link="base"/><parent link="base"/><child link="a"/></joint>'
    assert validate_urdf_text(robot(link("base"), link("a"), two)) == [
        "joint 'j': needs exactly one <parent link=...>",
        "2 root links 'base', 'a'" + ROOTS_TAIL,
    ]


def test_a_joint_without_parent_does_not_count_as_a_second_parent() -> None:
    orphan = '<joint name="j2" type="fixed"><child link="a"/></joint>'
    xml = robot(link("base"), link("a"), joint("j1", "base", "a"), orphan)
    assert validate_urdf_text(xml) == ["joint 'j2': needs exactly one <parent link=...>"]


def test_a_joint_from_a_missing_parent_does_not_attach_its_child() -> None:
    xml = robot(link("base"), link("a"), joint("j1", "ghost", "a"))
    assert validate_urdf_text(xml) == [
        "joint 'j1': parent link 'ghost' does not exist",
        "2 root links 'base', 'a'" + ROOTS_TAIL,
    ]


def test_cycle_message_closes_the_loop() -> None:
    xml = robot(
        link("a"),
        link("b"),
        link("c"),
        joint("ab", "a", "b"),
        joint("bc", "b", "c"),
        joint("ca", "c", "a"),
    )
    # "x <- y" reads "x is the child of y": a's parent is c (joint ca), c's is b (bc), b's is a (ab).
    assert validate_urdf_text(xml) == [
        "kinematic loop (cycle) through links 'a' <- 'c' <- 'b' <- 'a' (joints 'ca', 'bc', 'ab')",
        "no root link: every link is the child of a joint",
    ]


@pytest.mark.parametrize("xyz", ["1 -1 0", "0 0 -1", "0.6 -0.8 0", "-1 -1 -1"])
def test_non_zero_axes_are_valid(xyz: str) -> None:
    body = f'<axis xyz="{xyz}"/><limit lower="-1" upper="1" effort="10" velocity="1"/>'
    assert (
        validate_urdf_text(robot(link("base"), link("a"), joint("j", "base", "a", body=body))) == []
    )


def test_equal_limits_are_valid() -> None:
    body = '<axis xyz="0 0 1"/><limit lower="0.5" upper="0.5" effort="10" velocity="1"/>'
    assert (
        validate_urdf_text(robot(link("base"), link("a"), joint("j", "base", "a", body=body))) == []
    )


def test_limit_of_a_continuous_joint() -> None:
    """lower and upper are optional (the spec says to omit them on continuous joints), but
    when given they must be numbers; effort and velocity are required."""
    body = '<axis xyz="0 0 1"/><limit effort="10" velocity="1"/>'
    assert (
        validate_urdf_text(robot(link("b"), link("a"), joint("c", "b", "a", "continuous", body)))
        == []
    )
    body = '<axis xyz="0 0 1"/><limit lower="nan" effort="10" velocity="1"/>'
    assert validate_urdf_text(
        robot(link("b"), link("a"), joint("c", "b", "a", "continuous", body))
    ) == ["joint 'c': lower limit 'nan' is not a finite number"]
    body = '<axis xyz="0 0 1"/><limit lower="nan" upper="1" effort="10" velocity="1"/>'
    assert validate_urdf_text(
        robot(link("b"), link("a"), joint("r", "b", "a", "revolute", body))
    ) == ["joint 'r': lower limit 'nan' is not a finite number"]


def test_zero_effort_and_velocity_are_valid_negative_ones_are_not() -> None:
    body = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="0" velocity="0"/>'
    assert validate_urdf_text(robot(link("b"), link("a"), joint("j", "b", "a", body=body))) == []
    body = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="-0.5"/>'
    assert validate_urdf_text(robot(link("b"), link("a"), joint("j", "b", "a", body=body))) == [
        "joint 'j': negative limit velocity -0.5"
    ]


def test_mimic_multiplier_and_offset_are_optional() -> None:
    """The spec defaults them to 1 and 0."""
    mimic = AXIS_LIMIT + '<mimic joint="j1"/>'
    xml = robot(
        link("base"),
        link("a"),
        link("b"),
        joint("j1", "base", "a"),
        joint("j2", "a", "b", body=mimic),
    )
    assert validate_urdf_text(xml) == []
