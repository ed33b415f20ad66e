"""Hostile input, faults and outputs that must not be written (issue 10): every defect found there is a
one-line exit 2 that names the file or the flag, without a traceback, and leaves every output untouched.

Device nodes, FIFOs, symlinks, read-only and full file systems are made in temporary folders only.
"""

import contextlib
import json
import os
import pathlib
import shutil
import stat
import subprocess
import sys

import pytest

from tasks.cli import MAX_LINE, main
from tests.ttm.structure_cases import BIMACS
from ttm.demonstration import load_demonstrations
from ttm.files import SHOWN
from ttm.model import TemporalTaskModel

DEMOS = "tasks/cleanup/demonstrations"
DEMO = f"{DEMOS}/synthetic_1.json"
SCENE = "tasks/cleanup/scene.json"

SEGMENT = {"action": "lift", "object": "cup", "start": 0, "end": 1}
TAKE = {"format": "ttm-demonstration/1", "name": "t", "tracks": {"left": [SEGMENT]}}
LOG_RECORD = {"tick": 0, "root": "1", "tip": None, "visited_path": ["1"],
              "behaviours": {"1": {"id": "1", "name": "root", "status": "SUCCESS"}}}


def snapshot(folder: pathlib.Path) -> dict:
    """Every entry under ``folder``: kind and content, so that any change (a new temporary file too) shows."""
    out = {}
    for p in sorted(folder.rglob("*")):
        st = os.lstat(p)
        if stat.S_ISLNK(st.st_mode):
            out[str(p)] = ("link", os.readlink(p))
        elif stat.S_ISREG(st.st_mode):
            out[str(p)] = ("file", p.read_bytes())
        else:
            out[str(p)] = (stat.S_IFMT(st.st_mode),)
    return out


def refused(capsys, argv, *named, folder=None):
    """Run ``ttm argv``: exit 2, one stderr line naming every one of ``named``, ``folder`` unchanged."""
    before = snapshot(folder) if folder else None
    capsys.readouterr()
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:  # argparse
        code = e.code
    out, err = capsys.readouterr()
    assert code == 2, err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err and len(err) <= MAX_LINE + 1
    for text in named:
        assert str(text) in err, (text, err)
    if folder:
        assert snapshot(folder) == before
    return err


def write(path: pathlib.Path, doc) -> pathlib.Path:
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


@contextlib.contextmanager
def tmpfs(folder: pathlib.Path, options: str):
    """A small tmpfs mounted on ``folder`` (made here) for the test; skips where mounting is impossible."""
    folder.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True).returncode:
        pytest.skip(f"cannot mount a tmpfs ({options}) here")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture
def files(tmp_path):
    """A model, a tick log and an output folder with an old output in it."""
    model = tmp_path / "model.json"
    assert main(["learn", DEMOS, "-o", str(model)]) == 0
    log = write(tmp_path / "run.jsonl", json.dumps(LOG_RECORD) + "\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.json").write_text("old")
    return {"model": model, "log": log, "out": out, "tmp": tmp_path}


# ------------------------------------------------------------------------------------------------ outputs

def _fifo(p):
    os.mkfifo(p)


def _device(p):
    os.mknod(p, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # a null device, made here: never /dev itself


def _folder(p):
    p.mkdir()


BAD_TARGETS = {"a folder": _folder, "a FIFO": _fifo, "a device": _device}

COMMANDS = {
    "learn": lambda f, o: ["learn", DEMO, "-o", o],
    "infer": lambda f, o: ["infer", f["model"], "-o", o],
    "tree render": lambda f, o: ["tree", "render", f["log"], "-o", o],
    "eval --json": lambda f, o: ["eval", "muesli", "--scenarios", "1", "--json", o],
    "eval --plot": lambda f, o: ["eval", "muesli", "--scenarios", "1", "--plot", o],
    "mission --tree-log": lambda f, o: ["mission", "cleanup", "--tree-log", o],
}


@pytest.mark.parametrize("kind", BAD_TARGETS)
@pytest.mark.parametrize("command", COMMANDS)
def test_outputs_onto_folders_fifos_and_devices_are_refused_before_work(capsys, files, command, kind):
    if kind == "a device" and os.geteuid() != 0:
        pytest.skip("making a device node needs root")
    target = files["out"] / ("t.png" if "plot" in command else "t.dot" if "tree" in command else "t.json")
    BAD_TARGETS[kind](target)
    argv = COMMANDS[command](files, target)
    flag = argv[argv.index(target) - 1]
    refused(capsys, argv, f"{flag} {target}: is {kind}", folder=files["out"])


@pytest.mark.parametrize("command", ["learn", "infer", "tree render", "eval --json", "mission --tree-log"])
def test_outputs_in_a_read_only_folder_are_refused_before_work(capsys, files, command):
    with tmpfs(files["tmp"] / "ro", "ro,size=16k") as ro:
        target = ro / ("t.dot" if "tree" in command else "t.json")
        refused(capsys, COMMANDS[command](files, target), str(target), "Read-only file system", folder=ro)


@pytest.mark.parametrize("argv, named", [
    (lambda f: ["learn", DEMO, "-o", DEMO], f"-o {DEMO}: is also an input"),
    (lambda f: ["learn", f["out"], "-o", f["out"] / "model.json"], "inside the input folder"),
    (lambda f: ["infer", f["model"], "-o", f["model"]], "is also an input"),
    (lambda f: ["mission", "cleanup", "--tree-log", SCENE], f"--tree-log {SCENE}: is also an input"),
    (lambda f: ["eval", "muesli", "--json", f["out"] / "x.png", "--plot", f["out"] / "x.png"], "is also the --plot file"),
    (lambda f: ["learn", DEMO, DEMO, "-o", f["out"] / "m.json"], f"{DEMO}: given twice"),
    (lambda f: ["learn", DEMOS, DEMO, "-o", f["out"] / "m.json"], f"{DEMO}: given twice (through {DEMOS} and {DEMO})"),
    (lambda f: ["learn", DEMO, "-o", f["out"] / "no" / "m.json"], "does not exist"),
    (lambda f: ["mission", "cleanup", "--demos", DEMOS, DEMO], f"{DEMO}: given twice (through {DEMOS} and {DEMO})"),
])
def test_an_output_that_is_an_input_is_refused(capsys, files, argv, named):
    refused(capsys, argv(files), named, folder=files["out"])


def test_learn_folder_into_itself_is_refused_already_the_first_time(capsys, tmp_path):
    shutil.copytree(DEMOS, tmp_path / "demos")
    refused(capsys, ["learn", tmp_path / "demos", "-o", tmp_path / "demos" / "model.json"],
            "inside the input folder", folder=tmp_path)
    assert main(["learn", str(tmp_path / "demos"), "-o", str(tmp_path / "demos" / "model.txt")]) == 0  # not read back


def test_a_symlinked_output_replaces_its_target_atomically(tmp_path, capsys):
    target = write(tmp_path / "real.json", "old")
    (tmp_path / "link.json").symlink_to("real.json")
    assert main(["learn", DEMO, "-o", str(tmp_path / "link.json")]) == 0
    assert os.readlink(tmp_path / "link.json") == "real.json"  # still a link ...
    assert TemporalTaskModel.load(target).n_demonstrations == 1  # ... and its target holds the model
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]


def test_dash_writes_to_stdout(capsys):
    assert main(["learn", DEMO, "-o", "-"]) == 0
    model = TemporalTaskModel.from_dict(json.loads(capsys.readouterr().out))
    assert model.n_demonstrations == 1
    assert main(["infer", "-o", "-", "--format", "json", "--", "-"]) == 2  # a model is read from a file
    capsys.readouterr()


def test_a_folder_as_output_names_the_output_not_a_temporary_file(capsys, files):
    for argv in (["learn", DEMO, "-o", files["out"]], ["infer", files["model"], "-o", files["out"]],
                 ["tree", "render", files["log"], "-o", files["out"] / "x.dot"]):
        if argv[0] == "tree":
            (files["out"] / "x.dot").mkdir()
        err = refused(capsys, argv, "is a folder", folder=files["out"])
        assert ".tmp" not in err


# ------------------------------------------------------------------------------------------------ readers

def _deep(n=100_000):
    return "[" * n + "]" * n


def _dataset(tmp_path, truth=None, spec=None):
    """A dataset folder: the muesli demonstrations with a ground truth and a spec that may be replaced."""
    ds = tmp_path / "ds"
    shutil.copytree("tasks/muesli/demonstrations", ds / "demonstrations")
    write(ds / "ground_truth.json", truth if truth is not None else pathlib.Path("tasks/muesli/ground_truth.json").read_text())
    write(ds / "spec.json", spec if spec is not None else pathlib.Path("tasks/muesli/spec.json").read_text())
    return ds


READERS = {  # reader -> (file name, argv for a file at path)
    "demonstrations": ("d.json", lambda p, t: ["learn", p, "-o", t / "m.json"]),
    "bimacs": ("b.json", lambda p, t: ["learn", "--bimacs", p, "-o", t / "m.json"]),
    "model": ("m.json", lambda p, t: ["infer", p]),
    "extended model": ("m.json", lambda p, t: ["learn", DEMO, "--model", p, "-o", p]),
    "scene": ("s.json", lambda p, t: ["mission", "cleanup", "--scene", p]),
    "tick log": ("l.jsonl", lambda p, t: ["tree", "show", p]),
    "ground truth": ("ds/ground_truth.json", lambda p, t: ["eval", t / "ds", "--scenarios", "1"]),
    "task spec": ("ds/spec.json", lambda p, t: ["eval", t / "ds", "--scenarios", "1"]),
}

HOSTILE = {
    "deep nesting": lambda reader: _deep() if reader != "tick log" else _deep() + "\n",
    "nesting deeper than the limit": lambda reader: _deep(40),
    "an integer beyond float range": lambda reader: '{"a": ' + "9" * 400 + "}",
    "a duplicate key": lambda reader: '{"format": 1, "format": 2}',
    "a huge string": lambda reader: json.dumps({"format": "x" * 5_000_000}),
    "not UTF-8": lambda reader: "\udcff",
}
HOSTILE_NAMES = {"deep nesting": "nested more than 32 levels", "nesting deeper than the limit": "nested more than 32 levels",
                 "an integer beyond float range": "beyond the range of a number", "a duplicate key": "duplicate key 'format'",
                 "a huge string": "", "not UTF-8": "not UTF-8"}


@pytest.mark.parametrize("hostile", HOSTILE)
@pytest.mark.parametrize("reader", READERS)
def test_every_reader_refuses_hostile_json_in_one_line(capsys, tmp_path, reader, hostile):
    name, argv = READERS[reader]
    if name.startswith("ds/"):
        _dataset(tmp_path)
    path = tmp_path / name
    text = HOSTILE[hostile](reader)
    if hostile == "not UTF-8":
        path.write_bytes(b'{"a": "\xff"}')
    else:
        path.write_text(text)
    if reader == "tick log" and hostile not in ("deep nesting", "not UTF-8"):
        path.write_text(text.replace("\n", "") + "\n")
    refused(capsys, argv(path, tmp_path), path, HOSTILE_NAMES[hostile], folder=tmp_path)


@pytest.mark.parametrize("reader", ["demonstrations", "model", "scene", "tick log", "bimacs"])
def test_fifos_and_folders_are_not_read(capsys, tmp_path, reader):
    name, argv = READERS[reader]
    os.mkfifo(tmp_path / name)  # opening it would wait for a writer for ever
    refused(capsys, argv(tmp_path / name, tmp_path), tmp_path / name, "not a regular file", folder=tmp_path)


def _take(**segment):
    return {**TAKE, "tracks": {"left": [{**SEGMENT, **segment}]}}


@pytest.mark.parametrize("doc, named", [
    (_take(start=10**400), "beyond the range of a number"),
    (_take(end=1e300), "'end' must be a number >= -1e+09 and <= 1e+09, got 1e+300"),
    ({**TAKE, "weight": 1e13}, "'weight' must be a number >= 0 and <= 1e+06, got 10000000000000.0"),
    ({**TAKE, "weigth": 9}, "unknown key 'weigth' (known: format, name, weight, tracks)"),
    (_take(action="lift\nforged line"), "'action' contains a control character: 'lift\\nforged line'"),
    (_take(object="cup\x1b[2J"), "'object' contains a control character"),
    ({**TAKE, "tracks": {"left\n": [SEGMENT]}}, "a track name contains a control character"),
    ({**TAKE, "name": ["x" * 10_000]}, "'name' must be a non-empty name, got ['" + "x" * (SHOWN - 10)),
    (_take(colour="red"), "unknown key 'colour' (known: action, start, end, object)"),
])
def test_bad_demonstrations_name_file_item_and_value(capsys, tmp_path, doc, named):
    path = write(tmp_path / "d.json", doc)
    err = refused(capsys, ["learn", path, "-o", tmp_path / "m.json"], path, named, folder=tmp_path)
    assert "\\n" not in named or "forged" in err  # the control character is shown escaped, in one line


def test_duplicate_keys_are_refused_naming_the_key(capsys, tmp_path):
    path = write(tmp_path / "d.json", json.dumps(TAKE)[:-1] + ', "weight": 1, "weight": 9}')
    refused(capsys, ["learn", path, "-o", tmp_path / "m.json"], path, "duplicate key 'weight'", folder=tmp_path)


@pytest.mark.parametrize("take, named", [
    ({"right_hand": [0, 3, 30], "objects": {"right_hand": "bowl"}}, "objects: 'right_hand' must be an array of 1 labels, got 'bowl'"),
    ({"right_hand": [0, 3, 30], "objects": ["bowl"]}, "objects: expected an object of hand -> one object label per segment"),
    ({"right_hand": [0, 3, 30], "objects": {"right_hand": ["bowl", "cup"]}}, "has 2 labels for 1 segments"),
    ({"right_hand": [0, 3, 30], "objects": {"left_hand": ["bowl"]}}, "labels for 'left_hand', which the take does not have"),
    ({"right_hand": [0, 3, 30], "objects": {"rigth_hand": ["bowl"]}}, "unknown key 'rigth_hand' (known: right_hand)"),
    ({"right_hand": [0, 3, 30], "objects": {"right_hand": [99]}}, "unknown object label 99"),
    ({"right_hand": [0, 3, 30], "labels": {}}, "unknown key 'labels' (known: left_hand, right_hand, objects)"),
    ({"right_hand": [0, 3, 10**400]}, "beyond the range of a number"),
    ({"right_hand": [0, 3, 1e300]}, "a frame must be a number >= 0 and <= 1e+09"),
])
def test_bimacs_objects_are_validated(capsys, tmp_path, take, named):
    path = write(tmp_path / "b.json", take)
    refused(capsys, ["learn", "--bimacs", path, "-o", tmp_path / "m.json"], path, named, folder=tmp_path)


def test_bimacs_labels_name_the_objects_of_their_segments(tmp_path, capsys):
    path = write(tmp_path / "b.json", {"right_hand": [0, 3, 30, 4, 60], "objects": {"right_hand": ["bowl", 7]}})
    assert main(["learn", "--bimacs", str(path), "-o", str(tmp_path / "m.json")]) == 0
    assert set(TemporalTaskModel.load(tmp_path / "m.json").actions) == {"lift bowl", "place cup"}


# ------------------------------------------------------------------------------------------------ models

def _model_doc():
    m = TemporalTaskModel()
    m.update(__import__("ttm.demonstration", fromlist=["x"]).load_demonstrations(DEMOS))
    m.forbid("lift rusk", "before", "lift soy_milk")
    return m.to_dict()


TAMPERED = {
    "a forbidden rule from an action to itself":
        (lambda d: d["forbidden"][0].update(to=d["forbidden"][0]["from"]), "forbidden rule 0: a rule relates two different actions"),
    "a support above the total weight":
        (lambda d: d["actions"][0].update(support=d["total_weight"] + 1), "action 0 ('drop cereal_bars'): 'support' must be a number >= 0 and <= 18"),
    "first_before above the demonstrations":
        (lambda d: d["edges"][0].update(first_before=[10, 1]), "'first_before' counts [10, 1] exceed the 10 demonstrations"),
    "frequencies summing to less than together":
        (lambda d: d["edges"][0].update(frequencies={"before": d["edges"][0]["together"] / 2}),
         "edge 0 ('drop cereal_bars' -> 'drop rusk'): its frequencies sum to 9, less than 'together' (18)"),
    "together above a support":
        (lambda d: next(a for a in d["actions"] if a["name"] == d["edges"][0]["from"]).update(support=0.5),
         "exceeds the support of"),
    "a support beyond int64": (lambda d: d["actions"][0].update(support=1e30), "'support' must be a number >= 0 and <= 18"),
    "a frequency beyond int64":
        (lambda d: d["edges"][0]["frequencies"].update(before=1e20), "frequency 'before' must be a number >= 0 and <= 4.61169e+12"),
    "first_before beyond int64": (lambda d: d["edges"][0].update(first_before=[10**19, 0]), "a 'first_before' count must be an integer >= 0 and <= 10"),
    "a margin of 1e7 s": (lambda d: d.update(margin=1e7), "'margin' must be a number >= 0 and <= 60"),
    "a total weight beyond the limit": (lambda d: d.update(total_weight=1e13), "'total_weight' must be a number >= 0 and <= 1e+07"),
    "an unknown relation": (lambda d: d["edges"][0]["frequencies"].update(near=1), "unknown key 'near' (known: before, meets"),
    "an unknown key": (lambda d: d.update(margn=1), "unknown key 'margn' (known: format, margin, actions, edges"),
    "a name with a newline": (lambda d: d["actions"][0].update(name="a\nb"), "'name' contains a control character"),
}


@pytest.mark.parametrize("case", TAMPERED)
def test_tampered_models_are_refused(capsys, tmp_path, case):
    change, named = TAMPERED[case]
    doc = _model_doc()
    change(doc)
    path = write(tmp_path / "m.json", doc)
    refused(capsys, ["infer", path], path, named, folder=tmp_path)


def test_frequencies_above_together_load_when_an_action_recurs(tmp_path):
    # The KIT takes repeat actions (hold bowl, lift cereals): each occurrence is related, so frequencies
    # legitimately exceed together; and a rule that zeroes a frequency may leave less than together.
    model = TemporalTaskModel()
    model.update(load_demonstrations(BIMACS))
    doc = model.to_dict()
    assert any(max(e["frequencies"].values()) > e["together"] for e in doc["edges"])
    edge = next(e for e in doc["edges"] if list(e["frequencies"]) == ["before"])
    model.forbid(edge["from"], "before", edge["to"])
    model.save(tmp_path / "m.json")
    assert TemporalTaskModel.load(tmp_path / "m.json") == model
    assert main(["infer", str(tmp_path / "m.json")]) == 0


@pytest.mark.parametrize("flags, named", [
    (["--weight", "1e300"], "--weight must be a finite number >= 0 and <= 1e+06, got 1e+300"),
    (["--margin", "1e308"], "--margin must be a number of seconds >= 0 and <= 60, got 1e+308"),
    (["--margin", "1e7"], "--margin must be a number of seconds >= 0 and <= 60"),
    (["--bimacs", "--fps", "1e308"], "--fps must be a positive number"),
])
def test_numeric_flags_have_upper_bounds(capsys, tmp_path, flags, named):
    refused(capsys, ["learn", DEMO, "-o", tmp_path / "m.json", *flags], named, folder=tmp_path)


@pytest.mark.parametrize("argv, named", [
    (["--margin", "1e7"], "--margin must be a number of seconds >= 0 and <= 60, got 10000000.0"),
    (["--noise", "jitter=1e308"], "noise jitter must be at most 10"),
    (["--noise", "spurious=1e9"], "noise spurious must be at most 10"),
    (["--noise", "drop=2"], "noise drop must be at most 1"),
])
def test_eval_parameters_have_upper_bounds(capsys, tmp_path, argv, named):
    refused(capsys, ["eval", "muesli", "--scenarios", "1", "--json", tmp_path / "e.json", *argv], named, folder=tmp_path)


# ------------------------------------------------------------------------------------------------ specs and truth

@pytest.mark.parametrize("which, change, named", [
    ("truth", lambda d: d["subtasks"][0].update(actions="pour milk"), "ground_truth.json: not a valid ttm-structure/1 ground truth: subtask 0: 'actions' must be an array"),
    ("truth", lambda d: d.update(subtask_relatons=[]), "unknown key 'subtask_relatons' (known: format, subtasks, subtask_relations, left_out)"),
    ("truth", lambda d: d["subtasks"][0].update(kind="two-handed"), "'kind' must be one of unimanual, bimanual, multimanual"),
    ("truth", lambda d: d["subtasks"][1].update(id=d["subtasks"][0]["id"]), "subtask ids repeat"),
    ("spec", lambda d: d.update(precedense=[]), "spec.json: spec: unknown key 'precedense'"),
    ("spec", lambda d: d["subtasks"][0]["actions"][0].update(duration=[1, 1e300]), "a time must be a number >= 0 and <= 1e+09"),
    ("spec", lambda d: d["subtasks"][0]["actions"][0].update(verb="pour\r"), "'verb' contains a control character"),
    ("spec", lambda d: [a.update(duration=[1, 5e8]) for s in d["subtasks"] for a in s["actions"]],
     "spec: a demonstration could last"),
])
def test_task_specs_and_ground_truth_name_the_item(capsys, tmp_path, which, change, named):
    docs = {k: json.loads(pathlib.Path(f"tasks/muesli/{f}").read_text()) for k, f in (("truth", "ground_truth.json"), ("spec", "spec.json"))}
    change(docs[which])
    ds = _dataset(tmp_path, json.dumps(docs["truth"]), json.dumps(docs["spec"]))
    refused(capsys, ["eval", ds, "--scenarios", "1"], named, folder=tmp_path)


# ------------------------------------------------------------------------------------------------ the command line

def test_argparse_errors_are_one_line(capsys):
    for argv in (["learn"], ["nonsense"], ["infer", "m.json", "--format", "svg"], ["learn", "x", "-o", "y", "--weight", "a"], []):
        refused(capsys, argv, "see ttm")


def test_error_lines_are_bounded_even_for_megabyte_inputs(capsys, tmp_path):
    path = write(tmp_path / "d.json", {**TAKE, "tracks": {"x" * 5_000_000: "not a list"}})
    err = refused(capsys, ["learn", path, "-o", tmp_path / "m.json"], path)
    assert len(err) < 2 * SHOWN + len(str(path)) + 100


_KILL = """
import os, signal, sys
sys.argv[0] = "ttm"
# As from a shell: a parent that ignores SIGINT (a pytest worker after Ray started in it) passes that on.
signal.signal(signal.SIGINT, signal.default_int_handler)
real = os.fsync
def fsync(fd):  # the signal arrives while the temporary file exists, deterministically
    os.kill(os.getpid(), signal.{sig})
    real(fd)
os.fsync = fsync
from tasks.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("sig, code", [("SIGTERM", 143), ("SIGINT", 130)])
def test_a_signal_mid_write_leaves_no_temporary_file_and_the_old_output(tmp_path, sig, code):
    target = write(tmp_path / "m.json", "old")
    r = subprocess.run([sys.executable, "-c", _KILL.format(sig=sig), "learn", DEMO, "-o", str(target)],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": os.getcwd()})
    assert r.returncode == code and "Traceback" not in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"] and target.read_text() == "old"


def test_a_full_disk_is_one_line_and_keeps_the_old_model(capsys, tmp_path):
    with tmpfs(tmp_path / "disk", "size=64k") as disk:
        assert main(["learn", DEMO, "-o", str(disk / "m.json")]) == 0
        old = (disk / "m.json").read_bytes()
        with open(disk / "filler", "wb", buffering=0) as f:  # leave less room than the new model needs
            try:
                while True:
                    f.write(b"\0" * 1024)
            except OSError:
                pass
        capsys.readouterr()
        refused(capsys, ["learn", DEMOS, "--model", disk / "m.json", "-o", disk / "m.json"],
                f"{disk / 'm.json'}: No space left on device")
        assert (disk / "m.json").read_bytes() == old
        assert sorted(p.name for p in disk.iterdir()) == ["filler", "m.json"]


# ------------------------------------------------------------------------------------------------ scenes

def _obj(d, i=2, **changes):
    d["objects"][i].update(changes)


@pytest.mark.parametrize("change, named", [
    (lambda d: _obj(d, pose=[0.0, 0.0]), "object 'cereal_bars': at (0.000, 0.000) it is inside the robot's body"),
    (lambda d: d["robot"].update(base=[0.5, 0.0]), "robot: its base [0.5, 0.0] puts its body inside the table"),
    (lambda d: _obj(d, size=[0.05, 3.0, 0.03]), "object 'cereal_bars': pose (0.560, 0.000) is off the table (its whole footprint, 0.050 x 3.000 m"),
    (lambda d: _obj(d, pose=[0.9, 0.25, 0], size=[0.2, 0.05, 0.03]), "is off the table"),
    (lambda d: d["robot"].update(right=[1e308] * 7), "robot: 'right': every value must be a number >= -1000 and <= 1000"),
    (lambda d: d["robot"].update(left=[0, 0, 0, 3.0, 0, 0, 0]), "robot: 'left' joint 4 is 3 rad, outside its range [-2.6, 0.1]"),
    (lambda d: _obj(d, mass=1e-12), "'mass' must be a number >= 0.001 and <= 100, got 1e-12 kg"),
    (lambda d: _obj(d, mass=1e6), "'mass' must be a number >= 0.001 and <= 100"),
    (lambda d: _obj(d, size=[0.1, 0.1, 1e-9]), "every extent must be at least 0.005 m"),
    (lambda d: _obj(d, name="rusk\n"), "'name' must be a word of letters"),
])
def test_impossible_scenes_are_refused_before_the_run(capsys, tmp_path, change, named):
    doc = json.loads(pathlib.Path(SCENE).read_text())
    change(doc)
    path = write(tmp_path / "scene.json", doc)
    refused(capsys, ["mission", "cleanup", "--scene", path], path, named, folder=tmp_path)


def test_a_full_disk_under_the_tick_log_is_one_line(capsys, tmp_path):
    with tmpfs(tmp_path / "disk", "size=16k") as disk:
        refused(capsys, ["mission", "cleanup", "--json", "--tree-log", disk / "run.jsonl"],
                f"{disk / 'run.jsonl'}: No space left on device")


@pytest.mark.parametrize("change", [
    lambda d: d.update(weight=0),  # every demonstration weighs nothing: no subtask is inferred
    lambda d: d.update(tracks={track: [] for track in d["tracks"]}),  # demonstrations without segments
])
def test_a_mission_with_nothing_to_do_is_refused(capsys, tmp_path, change):
    for f in sorted(pathlib.Path(DEMOS).glob("*.json")):
        doc = json.loads(f.read_text())
        change(doc)
        write(tmp_path / f.name, doc)
    refused(capsys, ["mission", "cleanup", "--demos", tmp_path], tmp_path,
            "the demonstrations give nothing to do in this scene", folder=tmp_path)
