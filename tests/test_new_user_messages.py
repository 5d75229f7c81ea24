"""Issue 30, findings 11-21: messages and conventions a new user trips over.

11. unknown part names: every group listed, a pointer to --map, inspect sketches the map;
12. a mistyped --animation is a usage error; 13. joint names checked against the edition, with
"did you mean"; 14. one-line usage errors; 15. Ctrl-C exits 130; 16. batch of nothing fails, -r;
17. a schema of another X3D version is named as such; 18. a joint outside the figure is a warning;
19. "no X3D schema" says how to get one; 20. plurals, rounded report numbers, file names;
21. X3D 4.0 DEFs carry the humanoid's name.
"""

from __future__ import annotations

import csv
import json
import re
import shutil
import signal
import subprocess
import time
import tomllib

import pytest
from lxml import etree

from cli_run import COMMAND, clean_env, invoke
from conftest import SAMPLES

# simple.obj's parts as Mixamo names its bones
MIXAMO = {"hip": "Hips", "waist": "Spine", "abdomen": "Spine1", "chest": "Spine2", "neck": "Neck", "head": "Head",
          "lShldr": "LeftArm", "lForeArm": "LeftForeArm", "lHand": "LeftHand", "rShldr": "RightArm",
          "rForeArm": "RightForeArm", "rHand": "RightHand", "lThigh": "LeftUpLeg", "lShin": "LeftLeg",
          "lFoot": "LeftFoot", "lToe": "LeftToeBase", "rThigh": "RightUpLeg", "rShin": "RightLeg",
          "rFoot": "RightFoot", "rToe": "RightToeBase"}
TRY = re.compile(r"^Try 'poser2hanim( [a-z]+)* --help' for help\.$")


def regrouped(target, names: dict[str, str]):
    text = (SAMPLES / "simple.obj").read_text()
    target.write_text(re.sub(r"^g (\S+)$", lambda m: f"g {names.get(m.group(1), m.group(1))}", text, flags=re.M))
    return target


@pytest.fixture
def mixamo(tmp_path):
    return regrouped(tmp_path / "mixamo.obj", MIXAMO)


# 11. unknown part names


def test_unknown_part_names_list_every_group_and_point_to_map(tmp_path, mixamo):
    done = invoke(mixamo, tmp_path / "out.x3d")
    assert done.returncode == 1 and len(done.stderr.splitlines()) == 1, done.stderr
    line = done.stderr.strip()
    assert line.startswith(f"poser2hanim: error: {mixamo}: no known body part among the 20 groups: ")
    for name in MIXAMO.values():
        assert re.search(rf"\b{name}\b", line), name
    assert "--map" in line and "poser2hanim inspect" in line


def test_a_long_list_of_groups_says_how_many_more(tmp_path):
    names = {part: f"Bone{i:02d}" for i, part in enumerate(MIXAMO)}
    text = regrouped(tmp_path / "many.obj", names).read_text()
    extra = "".join(f"g Extra{i}\nf 1 2 3\n" for i in range(40))
    (tmp_path / "many.obj").write_text(text + extra)
    done = invoke(tmp_path / "many.obj", tmp_path / "out.x3d")
    assert done.returncode == 1 and "among the 60 groups" in done.stderr and re.search(r"and \d+ more", done.stderr)


def test_a_mesh_without_groups_is_told_it_needs_one_per_part(tmp_path):
    source = tmp_path / "single.obj"
    source.write_text("\n".join(line for line in (SAMPLES / "simple.obj").read_text().splitlines()
                                if not line.startswith("g ")) + "\n")
    done = invoke(source, tmp_path / "out.x3d")
    assert done.returncode == 1 and "one group per body part" in done.stderr and "no g or o" in done.stderr
    done = invoke("inspect", source)
    assert done.returncode == 0 and "one group per body part" in done.stdout


def test_inspect_lists_every_group_and_sketches_a_map(tmp_path, mixamo):
    done = invoke("inspect", mixamo)
    assert done.returncode == 0, done.stderr
    text = done.stdout
    for name in MIXAMO.values():
        assert re.search(rf"^  '{name}' \(line \d+, \d+ faces\)", text, re.M), name
    sketch = text.split("--map sketch (TOML):\n", 1)[1]
    table = tomllib.loads(sketch)
    assert set(table["aliases"]) == set(MIXAMO.values())
    assert table["aliases"]["Hips"] == "hip" and table["aliases"]["Head"] == "head"
    assert (table["aliases"]["LeftHand"], table["aliases"]["RightHand"]) == ("lHand", "rHand"), "sides as l and r"
    assert table["aliases"]["LeftArm"] == "?", "no guess from a name like none (lEar)"
    facts = json.loads(invoke("inspect", mixamo, "--json").stdout)
    assert len(facts["groups"]) == 20 and all(g["part"] is None for g in facts["groups"])
    assert sum(g["faces"] for g in facts["groups"]) == 3684
    assert tomllib.loads(facts["map_sketch"]) == table


def test_the_sketch_once_filled_in_converts(tmp_path, mixamo):
    table = {"aliases": {name: part for part, name in MIXAMO.items()}}
    path = tmp_path / "mixamo.json"
    path.write_text(json.dumps(table))
    done = invoke(mixamo, tmp_path / "out.x3d", "--map", path, "--animation", "none")
    assert done.returncode == 0 and done.stderr == "", done.stderr


def test_inspect_of_a_known_figure_sketches_only_its_unknown_groups(tmp_path):
    source = regrouped(tmp_path / "ring.obj", {"lToe": "lToeRing"})
    facts = json.loads(invoke("inspect", source, "--json").stdout)
    assert set(tomllib.loads(facts["map_sketch"])["aliases"]) == {"lToeRing"}
    assert {g["group"]: g["part"] for g in facts["groups"]}["lFoot"] == "lFoot"


# 12. a mistyped --animation


@pytest.mark.parametrize("command", [(), ("batch",)])
def test_a_mistyped_animation_is_a_usage_error(tmp_path, command):
    args = ("batch", SAMPLES / "simple.obj", "-o", tmp_path) if command else (SAMPLES / "simple.obj", tmp_path / "o.x3d")
    done = invoke(*args, "--animation", "salut")
    assert done.returncode == 2 and "salute|none|FILE.json" in done.stderr and "salut" in done.stderr
    assert not list(tmp_path.glob("*.x3d"))
    done = invoke(*args, "--animation", tmp_path / "missing.json")
    assert done.returncode == 2


# 13. joint names against the edition's table


def keyframes(tmp_path, joint: str):
    path = tmp_path / "keys.json"
    path.write_text(json.dumps({"joints": {joint: [[0, [0, 0, 0]], [1, [0, 0, 30]]]}}))
    return path


def test_a_joint_of_the_other_edition_is_named_in_this_one(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "o.x3d", "--animation", keyframes(tmp_path, "r_wrist"),
                  "--x3d-version", "4.0")
    assert done.returncode == 1 and "r_radiocarpal" in done.stderr and "4.0" in done.stderr
    done = invoke(SAMPLES / "simple.obj", tmp_path / "o.x3d", "--animation", keyframes(tmp_path, "r_radiocarpal"))
    assert done.returncode == 1 and "r_wrist" in done.stderr


def test_a_misspelt_joint_gets_a_did_you_mean(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "o.x3d", "--animation", keyframes(tmp_path, "r_elbw"))
    assert done.returncode == 1 and "did you mean r_elbow?" in done.stderr
    angles = tmp_path / "a.json"
    angles.write_text(json.dumps({"r_elbw": [0, 0, 10]}))
    done = invoke("pose", SAMPLES / "simple.obj", tmp_path / "p.obj", "--angles", angles)
    assert done.returncode == 1 and "did you mean r_elbow?" in done.stderr
    angles.write_text(json.dumps({"lForeArmm": [0, 0, 10]}))
    done = invoke("pose", SAMPLES / "simple.obj", tmp_path / "p.obj", "--angles", angles)
    assert done.returncode == 1 and "did you mean lForeArm?" in done.stderr


def test_a_joint_of_the_standard_missing_from_the_figure_says_so(tmp_path):
    done = invoke(SAMPLES / "simple.obj", tmp_path / "o.x3d", "--animation", keyframes(tmp_path, "l_index1"))
    assert done.returncode == 1 and "l_index1" in done.stderr and "this figure has no" in done.stderr


# --map files' did-you-means: tests/test_map_parts.py, test_bad_map_files


# 14. one-line usage errors


@pytest.mark.parametrize("args", [
    ("IN", "OUT.x3d", "--skin", "foo"), ("IN",), ("convert", "IN", "OUT.x3d", "--nope"),
    ("batch", "IN", "-o"), ("inspect",), ("validate",), ("pose", "IN", "OUT.obj"),
    ("schema", "fetch", "--bogus"), ("schema", "nothing"), ("completion", "tcsh"), ("--nope",), ("IN", "OUT.xyz"),
])
def test_usage_errors_are_one_line_and_a_hint(args):
    args = [str(SAMPLES / "simple.obj") if a == "IN" else a for a in args]
    done = invoke(*args)
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 2 and lines[0].startswith("poser2hanim: error: ") and TRY.match(lines[1]), done.stderr
    assert "Usage:" not in done.stderr and done.stdout == ""


def test_no_arguments_still_shows_the_help():
    done = invoke()
    assert "Commands:" in done.stdout + done.stderr


# 15. Ctrl-C


def test_ctrl_c_exits_130_and_leaves_no_partial_file(tmp_path):
    out = tmp_path / "out"
    sources = []
    for n in range(12):
        sources.append(tmp_path / f"f{n:02d}.obj")
        shutil.copy(SAMPLES / "welded.obj", sources[-1])
    process = subprocess.Popen([*COMMAND, "batch", *map(str, sources), "-o", str(out), "-j", "1"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=clean_env())
    deadline = time.monotonic() + 120
    while not list(out.glob("*.x3d")) and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    time.sleep(0.3)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    written = sorted(out.iterdir())
    assert 0 < len(written) < len(sources), "interrupted mid-batch"
    assert all(p.suffix == ".x3d" for p in written), "no temporary file is left"
    for path in written:
        etree.parse(str(path))


def test_ctrl_c_while_reading_standard_input(tmp_path):
    out = tmp_path / "out.x3d"
    process = subprocess.Popen([*COMMAND, "-", str(out)], stdin=subprocess.PIPE, stderr=subprocess.PIPE, env=clean_env())
    data = (SAMPLES / "simple.obj").read_bytes()
    process.stdin.write(data[: len(data) // 2])
    process.stdin.flush()
    time.sleep(1.5)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and b"Traceback" not in stderr, stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


# 16. batch of nothing


def test_batch_of_an_empty_folder_fails(tmp_path):
    (tmp_path / "empty").mkdir()
    done = invoke("batch", tmp_path / "empty", "-o", tmp_path / "out")
    assert done.returncode == 1 and "no OBJ file" in done.stderr and "-r" in done.stderr
    assert "0 converted" not in done.stderr


def test_batch_of_a_glob_that_matches_nothing_fails(tmp_path):
    done = invoke("batch", str(tmp_path / "nothing*.obj"), "-o", tmp_path / "out")
    assert done.returncode == 1 and "matches no file" in done.stderr


def test_batch_expands_a_glob_the_shell_left(tmp_path):
    for name in ("a", "b"):
        shutil.copy(SAMPLES / "simple.obj", tmp_path / f"{name}.obj")
    done = invoke("batch", str(tmp_path / "*.obj"), "-o", tmp_path / "out", "--animation", "none", "-j", "1")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a.x3d", "b.x3d"]


def test_batch_recursive_keeps_the_folders(tmp_path):
    library = tmp_path / "library"
    for folder in ("a", "b/c"):
        (library / folder).mkdir(parents=True)
        shutil.copy(SAMPLES / "simple.obj", library / folder / "body.obj")
    shutil.copy(SAMPLES / "simple.obj", library / "top.obj")
    done = invoke("batch", library, "-o", tmp_path / "flat", "--animation", "none", "-j", "1")
    assert done.returncode == 0 and sorted(p.name for p in (tmp_path / "flat").iterdir()) == ["top.x3d"]
    done = invoke("batch", library, "-r", "-o", tmp_path / "out", "--animation", "none", "-j", "1")
    assert done.returncode == 0, done.stderr
    found = sorted(str(p.relative_to(tmp_path / "out")) for p in (tmp_path / "out").rglob("*.x3d"))
    assert found == ["a/body.x3d", "b/c/body.x3d", "top.x3d"]


# 17. a schema of another version


def test_a_schema_of_another_version_is_named_as_such(tmp_path, schema_dir):
    four = schema_dir / "x3d-4.0.xsd"
    done = invoke(SAMPLES / "simple.obj", tmp_path / "o.x3d", "--schema", four)
    assert done.returncode == 1 and "x3d-4.0.xsd" in done.stderr and "X3D 3.3" in done.stderr
    assert "version" in done.stderr and "facet" not in done.stderr
    assert invoke(SAMPLES / "simple.obj", tmp_path / "o.x3d", "--animation", "none").returncode == 0
    done = invoke("validate", tmp_path / "o.x3d", "--schema", four)
    assert done.returncode == 1 and "X3D 4.0" in done.stderr and "X3D 3.3" in done.stderr
    assert "facet" not in done.stderr


# 18. a joint outside the figure


def test_a_joint_outside_the_figure_is_a_warning(tmp_path, schema_dir):
    out = tmp_path / "o.x3d"
    assert invoke(SAMPLES / "simple.obj", out, "--animation", "none").returncode == 0
    tree = etree.parse(str(out))
    knee = tree.getroot().find(".//HAnimJoint[@name='l_knee']")
    knee.set("center", "0 50 0")
    tree.write(str(out))
    done = invoke("validate", out, "--schema", schema_dir)
    assert done.returncode == 0, done.stderr
    assert re.search(rf"^{re.escape(str(out))}:\d+: warning: joint l_knee lies outside the figure", done.stderr, re.M)
    assert done.stdout.startswith(f"{out}: valid, 1 warning (H-Anim rules")


# 19. no schema


def test_no_schema_says_how_to_get_one(tmp_path):
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache")}
    out = tmp_path / "o.x3d"
    done = invoke(SAMPLES / "simple.obj", out, "-v", "--animation", "none", env=env)
    line = next(line for line in done.stderr.splitlines() if "checked:" in line)
    assert "no X3D schema found" in line and "poser2hanim schema fetch" in line and "--schema DIR" in line
    done = invoke("validate", out, env=env)
    assert "poser2hanim schema fetch" in done.stdout


# 20. plurals, numbers and names


def test_one_is_singular(tmp_path):
    out = tmp_path / "out"
    done = invoke("batch", SAMPLES / "simple.obj", "-o", out, "-v", "--animation", "none", "-j", "1",
                  env={"POSER2HANIM_THREADS": "1"})
    assert done.returncode == 0 and "1 thread)" in done.stderr and "1 threads" not in done.stderr
    x3d = out / "simple.x3d"
    x3d.write_text(x3d.read_text().replace('name="skull_tip"', 'name="skull_tp"'))
    done = invoke("validate", x3d)
    assert ": 1 problem (" in done.stdout and "problems" not in done.stdout


def test_report_numbers_are_rounded_and_names_are_the_files(tmp_path):
    out, report = tmp_path / "o.x3d", tmp_path / "r.csv"
    assert invoke(SAMPLES / "simple.obj", out, "--report", report, "--animation", "none").returncode == 0
    rows = list(csv.DictReader(report.open()))
    for row in rows:
        for column in ("x", "y", "z", "r", "confidence"):
            assert re.fullmatch(r"-?\d+(\.\d{1,6})?", row[column]), (column, row[column])
    as_json = tmp_path / "r.json"
    assert invoke(SAMPLES / "simple.obj", out, "--report", as_json, "--animation", "none").returncode == 0
    document = json.loads(as_json.read_text())
    assert document["source"] == "simple.obj" and document["output"] == "o.x3d"
    meta = etree.parse(str(out)).getroot().find("head/meta[@name='source']")
    assert meta.get("content") == document["source"]
    assert all(round(row["x"], 6) == row["x"] for row in document["joints"])


# 21. X3D 4.0 DEFs


def hanim_defs(tree) -> list[tuple[str, str, str]]:
    """(humanoid name, node name, DEF) of every HAnim joint, segment and site defined in the tree."""
    out = []
    for humanoid in tree.getroot().iter("HAnimHumanoid"):
        for node in humanoid.iter("HAnimJoint", "HAnimSegment", "HAnimSite"):
            if node.get("DEF"):
                out.append((humanoid.get("name"), node.get("name"), node.get("DEF")))
    return out


@pytest.mark.parametrize("skin", ["segments", "skinned"])
def test_x3d_4_defs_are_the_humanoids_name_and_the_joints(tmp_path, skin, schema_dir):
    out = tmp_path / "welded.x3d"
    done = invoke(SAMPLES / "welded.obj", out, "--x3d-version", "4.0", "--skin", skin, "--schema", schema_dir)
    assert done.returncode == 0, done.stderr
    tree = etree.parse(str(out))
    defs = hanim_defs(tree)
    assert len(defs) > 100 and all(d == f"{h}_{n}" for h, n, d in defs), defs[:3]
    assert ("welded", "humanoid_root", "welded_humanoid_root") in defs
    every = {e.get("DEF") for e in tree.iter() if isinstance(e.tag, str) and e.get("DEF")}
    routes = [r for r in tree.iter("ROUTE")]
    assert routes and all(r.get("toNode") in every and r.get("fromNode") in every for r in routes)
    assert any(r.get("toNode") == "welded_r_radiocarpal" for r in routes)


def test_x3d_3_3_keeps_its_hanim_prefix(tmp_path):
    out = tmp_path / "welded.x3d"
    assert invoke(SAMPLES / "welded.obj", out, "--animation", "none").returncode == 0
    assert all(d == f"hanim_{n}" for _, n, d in hanim_defs(etree.parse(str(out))))


def test_a_name_that_is_no_def_is_made_one(tmp_path, schema_dir):
    from converter.formats import scene_reader_for
    from converter.scene import def_prefix

    assert def_prefix("3 figures.v2 (final)") == "_3_figures_v2_final" and def_prefix("...") == "humanoid"
    assert def_prefix("Körper") == "Körper"
    for suffix in (".x3d", ".x3dv", ".x3dj"):
        out = tmp_path / f"odd{suffix}"
        done = invoke(SAMPLES / "simple.obj", out, "--x3d-version", "4.0", "--name", "3 figures.v2 (final)",
                      "--schema", schema_dir)
        assert done.returncode == 0, done.stderr
        tree = scene_reader_for(out)(out)
        defs = hanim_defs(tree)
        assert len({d for *_, d in defs}) == len(defs)
        assert all(re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", d) for *_, d in defs), defs[:3]
        assert all(d == f"{h}_{n}" for h, n, d in defs) and defs[0][0] == "h_3_figures", defs[:3]


def test_inspect_of_a_mostly_unknown_figure_sketches_only_its_unknown_groups(tmp_path):
    """Most faces unknown (the conversion fails), a few groups known: the sketch names only the others."""
    names = {part: name for part, name in MIXAMO.items() if part not in ("hip", "head")}
    facts = json.loads(invoke("inspect", regrouped(tmp_path / "half.obj", names), "--json").stdout)
    assert "error" in facts
    assert set(tomllib.loads(facts["map_sketch"])["aliases"]) == set(names.values())
