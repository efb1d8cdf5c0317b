"""Loading and validating robot definitions: every error kind names its key path and says what."""

import copy
import dataclasses
import random
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from pkm_dynamics.definition.robot import RobotDefinition
from pkm_dynamics.definition.load import definition_from_dict, load_definition, load_definition_text, resolve_robot, robots_dirs
from pkm_dynamics.core.errors import DefinitionError

BASE = """\
name: T3RRR
description: planar 3-RRR used by the tests
platform_dof: [x, y, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants: {l1: 0.40, l2: 0.35, rb: 0.60, rp: 0.15}
chain:
  - {type: R}
  - {type: R, d: l1}
  - {type: R, d: l2}
coupling_joint: 3
links:
  - {mass: 1.2, com: [0.20, 0, 0], inertia: [0.0005, 0.016, 0.016, 0, 0, 0]}
  - {mass: 0.9, com: [0.175, 0, 0], inertia: [0.0004, 0.0092, 0.0092, 0, 0, 0]}
platform: {mass: 2.5, com: [0, 0, 0], inertia: [0.02, 0.02, 0.04, 0, 0, 0]}
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: [0, 0, "2*pi/3"]}
    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: [0, 0, "4*pi/3"]}
    coupling: ["rp*cos(4*pi/3)", "rp*sin(4*pi/3)", 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
home: {position: [0, 0, 0], euler: [0, 0, 0]}
"""
SOURCE = "robots/T3RRR.yaml"


_BASE_DATA = yaml.safe_load(BASE)


def base():
    return copy.deepcopy(_BASE_DATA)


def load(data):
    return load_definition_text(yaml.safe_dump(data, sort_keys=False), SOURCE)


def problems_of(data=None, text=None):
    with pytest.raises(DefinitionError) as info:
        load_definition_text(text, SOURCE) if text is not None else load(data)
    err = info.value
    assert str(err).startswith(SOURCE + ": ")
    assert "Traceback" not in str(err) and "\n" not in str(err)
    return err.problems


def mutate(fn):
    d = base()
    fn(d)
    return d


def setitem(path, value):
    """A mutation that sets data[path...] = value (path like 'legs.1.base.euler.2')."""
    def fn(d):
        *head, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        for p in head:
            d = d[p]
        d[last] = value
    return fn


def delitem(path):
    def fn(d):
        *head, last = [int(p) if p.isdigit() else p for p in path.split(".")]
        for p in head:
            d = d[p]
        del d[last]
    return fn


def test_base_definition_loads():
    d = load(base())
    assert isinstance(d, RobotDefinition)
    assert d.dof == 3 and d.n_leg_joints == 2 and d.n_translational == 2
    assert d.actuator_names == ["leg1_q1", "leg2_q1", "leg3_q1"]
    v = d.values()
    assert v.legs[1].base_position == pytest.approx([0.6 * np.cos(2 * np.pi / 3), 0.6 * np.sin(2 * np.pi / 3), 0])
    assert v.chain[1]["d"] == 0.4 and v.platform.mass == 2.5


def shipped_robots():
    return sorted(Path(__file__).resolve().parent.parent.joinpath("config", "robots").glob("*.yaml"))


@pytest.mark.parametrize("path", shipped_robots(), ids=lambda p: p.stem)
def test_shipped_robot_definitions_are_valid(path):
    d = load_definition(path)
    assert d.name == path.stem
    assert len(d.legs) == d.dof and d.n_leg_joints == d.n_translational
    assert resolve_robot(path.stem) == path


# One case per error kind: (mutation, key path, gist of the message).
CASES = {
    "unknown top key": (setitem("colour", "red"), "colour", "unknown key"),
    "unknown nested key": (setitem("legs.1.base.scale", 2), "legs[1].base.scale", "unknown key"),
    "unknown chain key": (setitem("chain.1.a", 0.3), "chain[1].a", "unknown key (allowed: type, gamma"),
    "missing top key": (delitem("home"), "home", "missing required key"),
    "missing body key": (delitem("platform.mass"), "platform.mass", "missing required key"),
    "missing leg key": (delitem("legs.2.ik_seed"), "legs[2].ik_seed", "missing required key"),
    "missing joint type": (delitem("chain.2.type"), "chain[2].type", "missing required key"),
    "bad name": (setitem("name", "3-RRR!"), "name", "expected [A-Za-z0-9_]+"),
    "coupling_joint type": (setitem("coupling_joint", "3"), "coupling_joint", "expected an integer, got a string (1 character)"),
    "links type": (setitem("links", {"mass": 1}), "links", "expected a list of bodies"),
    "legs type": (setitem("legs", "three"), "legs", "expected a list of legs"),
    "chain type": (setitem("chain", []), "chain", "expected a non-empty list"),
    "joint type": (setitem("chain.1.type", "U"), "chain[1].type", "expected 'R' or 'P', got a string (1 character)"),
    "platform_dof": (setitem("platform_dof", ["x", "y"]), "platform_dof", "expected one of"),
    "euler": (setitem("euler", "xyx2"), "euler", "expected one of xyz"),
    "vector length": (setitem("links.0.com", [0.2, 0]), "links[0].com", "expected a list of 3"),
    "inertia length": (setitem("platform.inertia", [1, 1, 1]), "platform.inertia", "expected a list of 6"),
    "body not a mapping": (setitem("links.1", [1, 2, 3]), "links[1]", "expected a mapping, got a list of 3 items"),
    "bool as number": (setitem("platform.mass", True), "platform.mass", "got true"),
    "null as number": (setitem("chain.1.d", None), "chain[1].d", "got null"),
    "constant is an expression": (setitem("constants.rp", "l1/2"), "constants.rp", "constants are named numbers"),
    "constant not a number": (setitem("constants.rp", [1]), "constants.rp", "expected a finite number"),
    "constant name": (setitem("constants.pi", 3), "constants.pi", "not a valid constant name"),
    "constant keyword name": (setitem("constants.lambda", 3), "constants.lambda", "not a valid constant name"),
    "injection": (setitem("legs.0.base.position.0", "__import__('os').system('id')"),
                  "legs[0].base.position[0]", "a call of a function that is not allowed at column 1"),
    "attribute access": (setitem("chain.1.d", "l1.real"), "chain[1].d", "attribute access"),
    "lambda": (setitem("chain.1.d", "(lambda: l1)()"), "chain[1].d", "not allowed"),
    "comprehension": (setitem("chain.1.d", "[l1 for _ in (1,)]"), "chain[1].d", "comprehension"),
    "subscript": (setitem("chain.1.d", "l1[0]"), "chain[1].d", "subscript"),
    "unknown name": (setitem("legs.2.base.euler.2", "foo"), "legs[2].base.euler[2]", "unknown name at column 1 (not pi or a constant; constants: l1, l2, rb, rp)"),
    "wrong arity": (setitem("legs.1.coupling.0", "rp*cos(1, 2)"), "legs[1].coupling[0]", "takes 1 argument"),
    "huge exponent": (setitem("chain.2.d", "10**10**10"), "chain[2].d", "exponent 1e+10 is too large"),
    "domain error": (setitem("chain.2.theta", "acos(rb/l1)"), "chain[2].theta", "math domain error"),
    "division by zero": (setitem("chain.1.alpha", "1/(l1-l1)"), "chain[1].alpha", "division by zero"),
    "coupling joint too large": (setitem("coupling_joint", 4), "coupling_joint",
                                 "must be between 2 and the number of chain rows (3), got 4"),
    "coupling joint too small": (setitem("coupling_joint", 1), "coupling_joint", "must be between 2"),
    "coupling joint prismatic": (setitem("chain.2.type", "P"), "chain[2].type", "must be revolute"),
    "active joint is the coupling joint": (setitem("legs.1.active_joint", 3), "legs[1].active_joint",
                                           "must be a leg joint before the coupling joint 3 (1 .. 2), got 3"),
    "active joint zero": (setitem("legs.0.active_joint", 0), "legs[0].active_joint", "got 0"),
    "active joint type": (setitem("legs.0.active_joint", 1.5), "legs[0].active_joint", "expected an integer"),
    "links count": (lambda d: d["links"].pop(), "links", "expected coupling_joint-1 = 2 bodies"),
    "zero mass": (setitem("links.1.mass", 0), "links[1].mass", "must be > 0, got 0"),
    "negative mass": (setitem("platform.mass", "-rp"), "platform.mass", "must be > 0, got -0.15"),
    "inertia not positive definite": (setitem("links.0.inertia", [0.01, 0.01, -0.001, 0, 0, 0]),
                                      "links[0].inertia", "not positive definite"),
    "inertia singular": (setitem("links.0.inertia", [0, 0.016, 0.016, 0, 0, 0]),
                         "links[0].inertia", "not positive definite"),
    "inertia triangle inequality": (setitem("platform.inertia", [0.01, 0.01, 0.05, 0, 0, 0]),
                                    "platform.inertia", "violates the triangle inequality"),
    "inertia triangle with products": (setitem("platform.inertia", [0.02, 0.02, 0.05, 0.01, 0, 0]),
                                       "platform.inertia", "triangle inequality"),
    "leg count": (lambda d: d["legs"].pop(), "legs", "has 3 DOF (x, y, rz), so it needs 3 actuated legs, got 2"),
    "method restriction": (setitem("platform_dof", ["x", "y", "z"]), "coupling_joint",
                           "method restriction (Job 2018, §5.5.1): the leg has 2 joint(s) before the coupling joint "
                           "but the platform has 3 translational DOF"),
    "ik_seed length": (setitem("legs.2.ik_seed", [2.3]), "legs[2].ik_seed", "expected coupling_joint-1 = 2 numbers"),
    "ik_seed type": (setitem("legs.2.ik_seed", [2.3, "up"]), "legs[2].ik_seed", "expected a list of numbers"),
    "duplicate actuator names": (lambda d: [leg.update(actuator_name="q1") for leg in d["legs"][:2]],
                                 "legs[1].actuator_name", "duplicate actuator name (already used by legs[0])"),
    "default actuator name clash": (setitem("legs.1.actuator_name", "leg1_q1"), "legs[1].actuator_name",
                                    "duplicate actuator name (already used by legs[0])"),
    "bad actuator name": (setitem("legs.1.actuator_name", "leg 2"), "legs[1].actuator_name", "expected a name"),
    "home tilted for 2T1R": (setitem("home.euler", [0.1, 0, 0]), "home.euler", "can only rotate about z, but home"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_each_error_kind_names_key_path_and_says_what(case):
    fn, path, gist = CASES[case]
    problems = problems_of(mutate(fn))
    hits = [p for p in problems if p.startswith(path + ": ") and gist in p]
    assert hits, f"no problem at {path!r} containing {gist!r} in {problems}"


def test_huge_exponent_does_not_hang():
    t0 = time.perf_counter()
    problems_of(mutate(setitem("chain.2.d", "l2*(10**10)**(10**10)")))
    problems_of(mutate(setitem("links.0.com.0", "9**9**9**9")))
    assert time.perf_counter() - t0 < 1.0


@pytest.mark.parametrize("text, gist", [
    ("", "<top>: the file is empty"),
    ("# only a comment\n", "<top>: the file is empty"),
    ("- 1\n- 2\n", "<top>: expected a mapping, got a list of 2 items"),
    ("just a string\n", "<top>: expected a mapping, got a string (13 characters)"),
    ("42\n", "<top>: expected a mapping, got a number (int)"),
])
def test_file_is_not_a_mapping(text, gist):
    problems = problems_of(text=text)
    assert len(problems) == 1 and problems[0].startswith(gist)


def test_bad_yaml_syntax_reports_line_and_column():
    text = BASE.replace("coupling_joint: 3", "coupling_joint: [3")
    problems = problems_of(text=text)
    line = BASE.splitlines().index("coupling_joint: 3") + 1
    assert len(problems) == 1
    assert problems[0].startswith(f"not valid YAML at line {line + 1}, column ")


def test_tab_indentation_is_a_yaml_error_with_position():
    problems = problems_of(text=BASE.replace("  - {type: R, d: l1}", "\t- {type: R, d: l1}"))
    assert problems[0].startswith("not valid YAML at line 9, column 1")


def test_yaml_python_tags_are_rejected_not_executed(tmp_path):
    marker = tmp_path / "pwned"
    text = BASE.replace("name: T3RRR", f"name: !!python/object/apply:os.system ['touch {marker}']")
    problems = problems_of(text=text)
    assert problems[0].startswith("name: YAML tag not supported at line 1, column 7")
    assert not marker.exists()


def test_duplicate_yaml_keys_are_reported_with_path_and_lines():
    text = BASE.replace("coupling_joint: 3", "coupling_joint: 3\ncoupling_joint: 3")
    text = text.replace("home: {position: [0, 0, 0], euler: [0, 0, 0]}",
                        "home: {position: [0, 0, 0], euler: [0, 0, 0], euler: [0, 0, 1]}")
    problems = problems_of(text=text)
    assert len(problems) == 2
    assert problems[0].startswith("coupling_joint: duplicate key at line 12, column 1 (first at line 11")
    assert problems[1].startswith("home.euler: duplicate key at line ")


def test_yaml_anchors_and_merge_keys_are_allowed():
    text = BASE.replace("  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}", "  - &leg1\n    base: {position: [rb, 0, 0], euler: [0, 0, 0]}")
    second = text.index('  - base: {position: ["rb*cos(2*pi/3)"')
    end = text.index("  - base:", second + 5)
    text = text[:second] + ('  - <<: *leg1\n    base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], '
                            'euler: [0, 0, "2*pi/3"]}\n    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]\n') + text[end:]
    d = load_definition_text(text, SOURCE)
    assert d.legs[1].ik_seed == (2.3, 1.86) and d.legs[1].active_joint == 1
    assert d.values().legs[1].base_position[0] == pytest.approx(-0.3)


def test_alias_bomb_is_fast_and_reported_briefly():
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 12)]
    text = "bomb:\n" + "".join(f"  {line}\n" for line in lines) + BASE
    text = text.replace("ik_seed: [2.3, 1.86]", "ik_seed: *a11", 1)
    t0 = time.perf_counter()
    problems = problems_of(text=text)
    assert time.perf_counter() - t0 < 1.0
    assert problems[0].startswith("bomb: unknown key") and problems[1].startswith("legs[0].ik_seed: expected a list")
    assert max(len(p) for p in problems) < 300


def test_yaml_12_floats_are_numbers():
    d = load_definition_text(BASE.replace("rp: 0.15", "rp: 15e-2").replace("mass: 2.5", "mass: 25E-1"), SOURCE)
    v = d.values()
    assert v.constants["rp"] == 0.15 and v.platform.mass == 2.5


def test_all_problems_are_reported_at_once():
    d = base()
    d["colour"] = "red"                                   # 1 unknown key
    d["legs"][0]["ik_seed"] = [2.3]                        # 2 ik_seed length
    d["platform"]["mass"] = -2.5                           # 3 mass <= 0 (a value check)
    problems = problems_of(d)
    assert len(problems) == 3, problems
    assert [p.split(":")[0] for p in problems] == ["colour", "legs[0].ik_seed", "platform.mass"]


def test_many_problems_in_one_report():
    d = base()
    d["chain"][1]["d"] = "foo"
    d["links"][0]["inertia"] = [0.01, 0.01, 0.05, 0, 0, 0]
    d["links"][1]["mass"] = 0
    d["legs"][2]["active_joint"] = 3
    d["legs"][1]["base"]["euler"][2] = "__import__('os')"
    problems = problems_of(d)
    assert sorted(p.split(":")[0] for p in problems) == sorted(
        ["chain[1].d", "links[0].inertia", "links[1].mass", "legs[2].active_joint", "legs[1].base.euler[2]"])


def test_a_bad_constant_does_not_cascade():
    problems = problems_of(mutate(setitem("constants.rp", "l1/2")))
    assert problems == [p for p in problems if p.startswith("constants.rp")] and len(problems) == 1


def test_structural_error_does_not_hide_or_duplicate_value_errors():
    d = base()
    d["links"][0]["mass"] = "sqrt(-1)"      # expression error at the mass: no extra 'mass must be > 0'
    d["links"][1]["inertia"][2] = "foo"     # no extra 'not positive definite' for the placeholder
    problems = problems_of(d)
    assert len(problems) == 2, problems


def test_error_messages_from_files_name_the_file(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text(BASE.replace("mass: 2.5", "mass: 0"))
    with pytest.raises(DefinitionError) as info:
        load_definition(f)
    assert str(info.value).startswith(f"{f}: platform.mass: must be > 0, got 0.0 (line ")
    f.write_bytes(b"name: \xff\xfe\n")
    with pytest.raises(DefinitionError, match="not UTF-8"):
        load_definition(f)
    with pytest.raises(DefinitionError, match="cannot read"):
        load_definition(tmp_path / "missing.yaml")
    with pytest.raises(DefinitionError, match="unknown robot"):
        resolve_robot("NoSuchRobot")
    assert all(isinstance(p, Path) for p in robots_dirs())


def test_random_garbage_only_ever_raises_definition_errors():
    """Fuzz: replace random nodes by random junk; nothing but DefinitionError may escape."""
    rng = random.Random(7)
    junk = [None, True, -1, 0, 1.5, "x", "l1**", "__import__('os')", [], {}, [1, 2], {"a": 1}, "1e999",
            [[[]]], "sqrt(-1)", float("nan"), 10 ** 400, "pi", 3, [0, 0, 0], [1, 1, 1, 0, 0, 0]]

    def nodes(obj, path=()):
        yield path
        items = obj.items() if isinstance(obj, dict) else enumerate(obj) if isinstance(obj, list) else ()
        for k, v in items:
            yield from nodes(v, path + (k,))

    all_paths = list(nodes(base()))[1:]
    for _ in range(300):
        d = base()
        for path in rng.sample(all_paths, rng.randint(1, 4)):
            target = d
            try:
                for p in path[:-1]:
                    target = target[p]
                target[path[-1]] = copy.deepcopy(rng.choice(junk))
            except (KeyError, IndexError, TypeError):
                continue
        try:
            definition_from_dict(d, SOURCE)
        except DefinitionError as exc:
            assert exc.problems and all(isinstance(p, str) and "Traceback" not in p for p in exc.problems)


# ---- structure and values ------------------------------------------------------------------


def hashes(data):
    d = load(data)
    return d.structure_sha256(), d.values().sha256()


@pytest.mark.parametrize("fn", [
    setitem("constants.l1", 0.45),
    setitem("constants.rb", 0.7),
    setitem("platform.mass", 3.0),
    setitem("links.0.mass", 1.3),
    setitem("links.1.com", [0.18, 0.01, 0]),
    setitem("links.1.inertia", [0.0004, 0.0093, 0.0093, 0, 0, 0]),
    setitem("platform.inertia", [0.02, 0.02, 0.04, 0.001, 0, 0]),
    setitem("legs.0.base.position", [0.61, 0.0, 0]),
    setitem("legs.1.base.euler", [0, 0, "2*pi/3 + 0.01"]),
    setitem("legs.2.coupling", [0.1, 0.0, 0]),
    setitem("gravity", [0, -9.81, 0]),
    setitem("chain.1.d", "l1 + 0.01"),          # a chain entry that is an expression of constants is a value
    setitem("chain.1.d", "l2"),
], ids=lambda f: "")
def test_values_change_the_values_hash_but_not_the_structure_hash(fn):
    s0, v0 = hashes(base())
    s1, v1 = hashes(mutate(fn))
    assert s1 == s0
    assert v1 != v0


@pytest.mark.parametrize("fn", [
    setitem("chain.0.alpha", "pi/2"),          # literal chain number
    setitem("chain.2.theta", 0.1),
    setitem("chain.1.type", "P"),              # joint type
    setitem("legs.1.active_joint", 2),         # actuation
])
def test_structure_changes_change_the_structure_hash(fn):
    assert hashes(mutate(fn))[0] != hashes(base())[0]


def test_structure_hash_covers_coupling_joint_and_dof():
    d = load(base())
    assert dataclasses.replace(d, coupling_joint=2).structure_sha256() != d.structure_sha256()
    assert dataclasses.replace(d, platform_dof=("x", "y", "z")).structure_sha256() != d.structure_sha256()
    assert dataclasses.replace(d, chain=d.chain[:2]).structure_sha256() != d.structure_sha256()


def test_structure_hash_ignores_spelling_and_metadata():
    d = mutate(setitem("chain.0.alpha", "0.0"))
    d["description"] = "another text"
    d["name"] = "Other"
    d["legs"][0]["actuator_name"] = "m1"
    d["home"]["position"] = [0.01, 0, 0]
    d["legs"][0]["ik_seed"] = [2.2, 1.9]
    assert hashes(d) == hashes(base())


def test_values_overrides():
    d = load(base())
    v = d.values(constants={"l1": 0.5}, platform={"mass": 3.0}, gravity=[0, 0, -1.62],
                 links=[None, {"com": [0.1, 0, 0]}])
    assert v.chain[1]["d"] == 0.5 and v.platform.mass == 3.0 and v.gravity[2] == -1.62
    assert v.links[1].com[0] == 0.1 and v.links[0].mass == 1.2
    assert v.sha256() != d.values().sha256()
    assert d.values(constants={"l1": 0.4}).sha256() == d.values().sha256()
    assert d.values(constants={"rb": 0.8}).legs[0].base_position[0] == 0.8
    v3 = d.values(platform={"inertia": np.diag([0.02, 0.02, 0.04])})
    assert v3.platform.inertia[2, 2] == 0.04


def test_values_override_errors_are_all_reported():
    d = load(base())
    with pytest.raises(DefinitionError) as info:
        d.values(constants={"l9": 1.0, "l1": "big", "rb": float("nan")})
    assert [p.split(":")[0] for p in info.value.problems] == ["constants.l9", "constants.l1", "constants.rb"]
    assert "unknown constant" in info.value.problems[0]
    with pytest.raises(DefinitionError) as info:
        d.values(platform={"mass": -1, "inertia": [0.01, 0.01, 0.05, 0, 0, 0], "colour": 1},
                 links=[{"com": [1, 2]}], gravity=[0, 0])
    paths = sorted(p.split(":")[0] for p in info.value.problems)
    assert paths == ["gravity", "links[0].com", "platform.colour"]
    with pytest.raises(DefinitionError) as info:
        d.values(platform={"mass": -1, "inertia": [0.01, 0.01, 0.05, 0, 0, 0]})
    assert [p.split(":")[0] for p in info.value.problems] == ["platform.mass", "platform.inertia"]
    with pytest.raises(DefinitionError, match=r"chain\[2\]\.theta: cannot evaluate the expression: acos\(1.2\): math domain"):
        load(mutate(setitem("chain.2.theta", "acos(l1/0.5)"))).values(constants={"l1": 0.6})


def spatial_3t0r():
    """A minimal valid 3-DOF translational robot (3 leg joints before the coupling joint)."""
    d = base()
    d.update(name="T3T0R", platform_dof=["x", "y", "z"], coupling_joint=4)
    d["chain"] = [{"type": "R"}, {"type": "R", "alpha": "pi/2", "d": "l1"}, {"type": "R", "d": "l2"},
                  {"type": "R", "d": "l1"}]
    d["links"].append({"mass": 0.5, "com": [0.1, 0, 0], "inertia": [0.0002, 0.002, 0.002, 0, 0, 0]})
    for leg in d["legs"]:
        leg["ik_seed"] = [0.1, 0.5, 1.0]
    d["home"] = {"position": [0, 0, -0.5], "euler": [0, 0, 0]}
    return d


def test_reduced_dof_home_rules_for_a_translational_robot():
    assert load(spatial_3t0r()).n_leg_joints == 3
    d = spatial_3t0r()
    d["home"]["euler"] = [0, 0, 0.1]
    problems = problems_of(d)
    assert len(problems) == 1 and problems[0].startswith("home.euler: the platform (x, y, z) cannot rotate, so home "
                                                         "must be without rotation (deviation 0.0998)")
    d = spatial_3t0r()
    d["platform_dof"] = ["x", "y", "rz"]
    problems = problems_of(d)
    assert any(p.startswith("coupling_joint: method restriction") for p in problems)


@pytest.mark.parametrize("key, value", [("links", {"mass": 1}), ("legs", "three"), ("chain", None)])
def test_a_wrong_container_type_is_one_problem(key, value):
    d = base()
    d[key] = value
    problems = problems_of(d)
    assert len(problems) == 1 and problems[0].startswith(f"{key}: expected a")


# ------------------------------------------------- bounded, text-free, YAML 1.2
def test_definition_error_messages_are_bounded_and_count_the_rest():
    from pkm_dynamics.core.errors import MAX_DEFINITION_MESSAGE, MAX_PROBLEM, StateError
    exc = DefinitionError([f"legs[{i}].base: " + "x" * 300 for i in range(100)], "dir/\x1b[31mrobot\n.yaml")
    msg = str(exc)
    assert len(msg) <= MAX_DEFINITION_MESSAGE and msg.isprintable() and "\x1b" not in msg
    assert msg.startswith("dir/\\x1b[31mrobot .yaml: legs[0].base: xxx")
    import re
    shown, more = msg.count("legs["), int(re.search(r"; and (\d+) more problems$", msg).group(1))
    assert shown >= 1 and shown + more == 100 and all(len(p) <= MAX_PROBLEM for p in exc.problems)
    assert len(str(StateError("y" * 10000 + "\n\x00"))) == 500


def test_values_and_long_keys_are_never_quoted():
    secret = "hunter2_" + "Q" * 30
    d = base()
    d["name"] = secret
    d["legs"][0][secret] = 1
    d["legs"][1]["base"]["euler"][2] = f"{secret} + 1"
    problems = problems_of(d)
    assert problems and not any("hunter2" in p or "QQQQ" in p for p in problems), problems
    assert any(p.startswith("legs[0].<key of 38 characters>: unknown key") for p in problems)
    assert any(p.startswith("legs[1].base.euler[2]: unknown name at column 1") for p in problems)


def test_problems_from_text_give_line_and_column():
    problems = problems_of(text=BASE.replace("mass: 2.5", "mass: -1"))
    assert len(problems) == 1 and problems[0].startswith("platform.mass: must be > 0") and "(line " in problems[0]


@pytest.mark.parametrize("form, value", [("coupling_joint: 3", 3), ("coupling_joint: !!int 3", 3),
                                         ("coupling_joint: !!str 3", None)])
def test_standard_tags_on_their_own_form(form, value):
    text = BASE.replace("coupling_joint: 3", form)
    if value is None:
        assert problems_of(text=text)[0].startswith("coupling_joint: expected an integer, got a string")
    else:
        assert load_definition_text(text, SOURCE).coupling_joint == value


def test_yaml_11_forms_are_not_numbers():
    from pkm_dynamics.definition.reader import parse_yaml
    data, _, _ = parse_yaml("a: 017\nb: 1:30\nc: yes\nd: 0x1F\ne: 2001-12-14\nf: 1_000\ng: 1e3\nh: .5\ni: -0\n", "<t>")
    assert data == {"a": "017", "b": "1:30", "c": "yes", "d": "0x1F", "e": "2001-12-14", "f": "1_000",
                    "g": 1000.0, "h": 0.5, "i": 0}


def test_size_limit_before_parsing_from_file_and_text(tmp_path, monkeypatch):
    import pkm_dynamics.definition.reader as reader
    big = "description: '" + "x" * 1_000_001 + "'\n"

    def never(*a):
        raise AssertionError("parsed a definition over the limit")
    monkeypatch.setattr(reader, "parse_yaml", never)
    for call in (lambda: load_definition_text(big), lambda: load_definition_text(big.encode())):
        with pytest.raises(DefinitionError, match=r"too large: \d+ bytes \(a definition may have at most 1000000"):
            call()
    f = tmp_path / "big.yaml"
    f.write_text(big)
    with pytest.raises(DefinitionError, match="too large"):
        load_definition(f)
    with pytest.raises(DefinitionError, match="not a regular file"):
        load_definition(tmp_path)


def test_shipped_robots_are_far_below_the_node_limit():
    from pkm_dynamics.definition.reader import MAX_YAML_NODES, _Loader
    for path in (Path(__file__).resolve().parent.parent / "config" / "robots").glob("*.yaml"):
        loader = _Loader(path.read_text(), str(path))
        loader.get_single_node()
        assert loader.node_count < MAX_YAML_NODES / 5, (path.name, loader.node_count)
        loader.dispose()
