"""SRDF reading, writing and generation: adjacency rule, determinism, the shipped file."""

from __future__ import annotations

import os
import re
import shlex
import stat
from pathlib import Path

import pinocchio as pin
import pytest
from click.testing import CliRunner

from hydrolek_ik.cli import main
from hydrolek_ik.collision import (
    HYDROLEK_HOME,
    SRDF,
    CollisionChecker,
    CollisionModel,
    DisabledPair,
    Group,
    GroupState,
    bundled_srdf,
    generate_srdf,
    parse_srdf,
    read_srdf,
    sample_collisions,
    write_srdf,
)
from hydrolek_ik.collision.geometry import build_geometry
from hydrolek_ik.collision.topology import adjacent_links, link_edges
from hydrolek_ik.exceptions import ModelFileNotFound, SRDFError
from hydrolek_ik.model import RobotModel

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "urdf" / "brokk_hydrolek.srdf"


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel.load()


@pytest.fixture(scope="module")
def small(robot: RobotModel) -> SRDF:
    return generate_srdf(robot, samples=300, seed=5)[0]


def test_adjacency_rule(robot: RobotModel) -> None:
    links = set(build_geometry(robot).robot_links)
    adjacent = adjacent_links(link_edges(robot.urdf_xml), links)
    for side in ("left", "right"):
        assert frozenset(("base_link", f"{side}_base")) in adjacent  # fixed mount joint
        assert frozenset((f"{side}_base", f"{side}_link_1")) in adjacent
        # through the geometry-less flange (a fixed joint to a link without shapes)
        assert frozenset((f"{side}_link_6", f"{side}_gripper_body")) in adjacent
        assert frozenset((f"{side}_gripper_body", f"{side}_finger_1")) in adjacent
        assert frozenset((f"{side}_finger_1", f"{side}_finger_2")) not in adjacent  # siblings
        assert frozenset((f"{side}_base", f"{side}_link_2")) not in adjacent
    assert all(pair <= links for pair in adjacent)  # geometry-less links never appear
    assert len(adjacent) == 20


def test_adjacency_rule_on_a_made_up_tree() -> None:
    edges = [("a", "x"), ("x", "b"), ("x", "c"), ("c", "d"), ("d", "e")]
    got = adjacent_links(edges, {"a", "b", "c", "e"})
    # x has no geometry: a, b, c become mutual neighbours; d has none: c-e adjacent.
    expected = {frozenset(p) for p in [("a", "b"), ("a", "c"), ("b", "c"), ("c", "e")]}
    assert got == expected


def test_generated_classification(robot: RobotModel, small: SRDF) -> None:
    reasons = {p.links: p.reason for p in small.disabled}
    for side in ("left", "right"):
        assert reasons[frozenset((f"{side}_base", f"{side}_link_2"))] == "Always"
        assert reasons[frozenset((f"{side}_link_6", f"{side}_gripper_body"))] == "Adjacent"
    assert frozenset(("left_link_3", "right_link_4")) not in reasons  # arms do meet
    assert set(small.reasons()) == {"Adjacent", "Always", "Never"}
    assert [g.name for g in small.groups] == ["left_arm", "right_arm"]
    assert small.groups[1].chain == ("right_base", "right_tool0")
    home = small.group_state("home", "right_arm")
    assert home is not None
    assert home.values() == {f"right_joint_{k + 1}": v for k, v in enumerate(HYDROLEK_HOME)}


def test_statistics_are_consistent(robot: RobotModel) -> None:
    stats = sample_collisions(robot, 200, 1)
    assert stats.samples == 200 and stats.seed == 1
    assert all(0 <= c <= 200 for c in stats.counts.values())
    assert not set(stats.counts) & stats.adjacent
    assert len(stats.counts) + len(stats.adjacent) == 21 * 20 // 2  # 21 links with geometry


def test_same_seed_same_bytes_other_seed_other_comment(robot: RobotModel, small: SRDF) -> None:
    again = generate_srdf(robot, samples=300, seed=5)[0]
    assert again.to_xml() == small.to_xml()
    other = generate_srdf(robot, samples=300, seed=6)[0]
    assert "seed 6" in other.to_xml() and "seed 5" in small.to_xml()


def test_round_trip(tmp_path: Path, small: SRDF) -> None:
    path = tmp_path / "r.srdf"
    write_srdf(small, path)
    text = path.read_text(encoding="utf-8")
    back = read_srdf(path)
    assert back == small
    assert back.comment == small.comment
    assert back.to_xml() == text  # reading what we write loses nothing
    assert stat.S_IMODE(os.stat(path).st_mode) & 0o444 == 0o444  # readable by all
    assert not list(tmp_path.glob(".*.tmp"))


def test_reads_a_moveit_style_file() -> None:
    text = """<?xml version="1.0"?>
<robot name="r">
  <virtual_joint name="v" type="fixed" parent_frame="world" child_link="a"/>
  <group name="arm"><chain base_link="a" tip_link="c"/></group>
  <group name="hand"><link name="h"/></group>
  <group_state name="ready" group="arm"><joint name="j1" value="0.5"/></group_state>
  <disable_collisions link1="b" link2="a" reason="Adjacent"/>
  <disable_collisions link1="a" link2="b" reason="Never"/>
  <disable_collisions link1="c" link2="a"/>
</robot>"""
    srdf = parse_srdf(text, "x.srdf")
    assert srdf.robot == "r"
    assert srdf.groups == (Group("arm", ("a", "c")), Group("hand", None))
    assert srdf.group_states == (GroupState("ready", "arm", (("j1", 0.5),)),)
    # pairs are normalised (link1 < link2) and deduplicated, first reason kept
    assert srdf.disabled == (DisabledPair("a", "b", "Adjacent"), DisabledPair("a", "c", ""))
    assert srdf.is_disabled("b", "a") and not srdf.is_disabled("b", "c")


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("<robot", "not well-formed XML"),
        ("<urdf/>", "root element is <urdf>"),
        ('<robot><disable_collisions link1="a"/></robot>', "without a 'link2' attribute"),
        (
            '<robot><group_state name="h" group="g"><joint name="j" value="x"/></group_state></robot>',
            "value 'x' is not a number",
        ),
        ('<robot><disable_collisions link1="a" link2="a"/></robot>', "with itself"),
    ],
)
def test_malformed_srdf(text: str, fragment: str) -> None:
    with pytest.raises(SRDFError, match=re.escape(fragment)):
        parse_srdf(text, "bad.srdf")


def test_srdf_mismatching_the_robot(robot: RobotModel, tmp_path: Path) -> None:
    with pytest.raises(ModelFileNotFound):
        CollisionModel(robot, srdf=tmp_path / "missing.srdf")
    other = SRDF("r", (DisabledPair("base_link", "panda_link0", "Never"),))
    with pytest.raises(SRDFError, match="panda_link0"):
        CollisionModel(robot, srdf=other)
    bad_home = SRDF("r", group_states=(GroupState("home", "arm", (("right_joint_2", 3.0),)),))
    with pytest.raises(SRDFError, match=r"right_joint_2.*outside its limits"):
        CollisionModel(robot, srdf=bad_home)
    mimic = SRDF(
        "r", group_states=(GroupState("home", "arm", (("right_gripper_mimic_joint", 0.0),)),)
    )
    with pytest.raises(SRDFError, match="not a single-DOF joint"):
        CollisionModel(robot, srdf=mimic)


def test_agrees_with_pinocchio_remove_collision_pairs(robot: RobotModel) -> None:
    srdf = read_srdf(SHIPPED)
    model = CollisionModel(robot, srdf=srdf)
    geom = build_geometry(robot).model
    geom.addAllCollisionPairs()  # Pinocchio skips pairs on the same joint
    pin.removeCollisionPairsFromXML(robot.pin_model, geom, SHIPPED.read_text(encoding="utf-8"))
    theirs = {frozenset((p.first, p.second)) for p in geom.collisionPairs}
    objects = geom.geometryObjects
    ours = {
        frozenset((i, j))
        for i, j in model.pair_geometries  # no scene: every pair is robot-robot
        if objects[i].parentJoint != objects[j].parentJoint
    }
    assert ours == theirs


# --------------------------------------------------------------------- the shipped file
def recorded_command(text: str) -> list[str]:
    match = re.search(r"Regenerate with:\s*\n\s*(hydrolek-ik [^\n]+)\n", text)
    assert match, "the SRDF comment must record the command"
    return shlex.split(match.group(1).replace("- -", "--"))[1:]


def test_shipped_srdf_records_its_settings_and_matches_the_urdf(robot: RobotModel) -> None:
    text = SHIPPED.read_text(encoding="utf-8")
    args = recorded_command(text)
    assert args[:3] == ["srdf", "-o", "urdf/brokk_hydrolek.srdf"]
    samples = int(args[args.index("-n") + 1])
    seed = int(args[args.index("--seed") + 1]) if "--seed" in args else 0
    assert f"from {samples} configurations" in text and f"seed {seed})" in text
    assert robot.model_hash in text, "URDF changed since the SRDF was generated: regenerate it"
    assert bundled_srdf() == SHIPPED or bundled_srdf().read_bytes() == SHIPPED.read_bytes()
    srdf = read_srdf(SHIPPED)
    assert srdf.robot == robot.name
    assert srdf.reasons()["Adjacent"] == 20 and srdf.reasons()["Always"] == 2


def test_home_is_collision_free_with_the_shipped_srdf(robot: RobotModel) -> None:
    model = CollisionModel(robot, srdf=SHIPPED)
    arms = [robot.chain("left_base", "left_tool0"), robot.chain("right_base", "right_tool0")]
    checker = CollisionChecker(model, arms)
    clearance = checker.check(checker.home)
    assert not clearance.in_collision
    assert clearance.self_clearance_m > 0.3
    # and physically clear of everything but the by-construction overlaps (no SRDF at all)
    bare = CollisionModel(robot)
    distances = bare.all_distances(model.home)
    always = {frozenset((f"{s}_base", f"{s}_link_2")) for s in ("left", "right")}
    touching = {frozenset((f"{s}_link_1", "base_link")) for s in ("left", "right")}
    for names, d in zip(bare.pair_names, distances, strict=True):
        if frozenset(names) not in always | touching:
            assert d > 0.02, (names, d)


def run_srdf_command(cwd: Path, args: list[str]) -> tuple[int, str]:
    runner = CliRunner()
    old = Path.cwd()
    os.chdir(cwd)
    try:
        result = runner.invoke(main, args)
    finally:
        os.chdir(old)
    return result.exit_code, result.output


def test_srdf_command_is_deterministic(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    args = ["srdf", "-o", "out.srdf", "-n", "200", "--seed", "3"]
    for folder in ("a", "b"):
        code, output = run_srdf_command(tmp_path / folder, args)
        assert code == 0, output
        assert "wrote out.srdf: disabled 20 Adjacent, 2 Always" in output
    first = (tmp_path / "a" / "out.srdf").read_bytes()
    assert first == (tmp_path / "b" / "out.srdf").read_bytes()
    assert recorded_command(first.decode()) == args
    assert read_srdf(tmp_path / "a" / "out.srdf").reasons()["Adjacent"] == 20
    assert "- -seed 3" in first.decode()  # escaped: two dashes cannot be in an XML comment


def test_srdf_command_refuses_an_unwritable_destination_before_sampling(tmp_path: Path) -> None:
    (tmp_path / "afile").write_text("")
    code, output = run_srdf_command(tmp_path, ["srdf", "-o", "afile/x.srdf", "-n", "10000000"])
    assert code == 2  # at once: 10 million samples would take half an hour
    assert "cannot write afile/x.srdf" in output and "is a file, not a directory" in output
    code, output = run_srdf_command(tmp_path, ["srdf", "-o", ".", "-n", "5"])
    assert code == 2
    assert "is a directory" in output


def test_srdf_command_creates_folders_and_leaves_no_temporary_file(tmp_path: Path) -> None:
    code, output = run_srdf_command(tmp_path, ["srdf", "-o", "new/dir/x.srdf", "-n", "5"])
    assert code == 0, output
    assert read_srdf(tmp_path / "new" / "dir" / "x.srdf").robot == "brokk_hydrolek"
    assert not list((tmp_path / "new" / "dir").glob(".*"))


def test_srdf_command_leaves_the_old_file_when_it_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "x.srdf"
    target.write_text("old")

    def boom(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("hydrolek_ik.cli.collision_cmds.generate_srdf", boom)
    code, _ = run_srdf_command(tmp_path, ["srdf", "-o", "x.srdf", "-n", "5"])
    assert code != 0
    assert target.read_text() == "old"
    assert not list(tmp_path.glob(".*"))


@pytest.mark.slow
def test_regenerating_the_shipped_srdf_gives_the_same_bytes(tmp_path: Path) -> None:
    args = recorded_command(SHIPPED.read_text(encoding="utf-8"))
    (tmp_path / "urdf").mkdir()
    code, output = run_srdf_command(tmp_path, args)
    assert code == 0, output
    assert (tmp_path / "urdf" / "brokk_hydrolek.srdf").read_bytes() == SHIPPED.read_bytes()
