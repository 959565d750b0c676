"""A real robot's recordings: ROS 1 / ROS 2 bags and rostopic CSV of sensor_msgs/JointState read by
name, checked (times, limits, convention), identified (``youbot identify``) and played back
(``youbot play``), and a bare (t, q) log played with its tool path from forward kinematics.

Every bag here is written with rosbags' own writers and typestores; the expected values are the
arrays the test wrote (reordered by joint name), never what the reader returns.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

import youbot_model as ym
from control.apps.cli import main
from control.experiments.scenarios import frantic_reference
from control.sim.logs import load_log
from youbot_model import identify as idf
from youbot_model.exceptions import LogError

MODEL = ym.load("fixed").model
ARM = list(ym.ARM_JOINTS)
EXTRA = ["gripper_finger_joint_l", "gripper_finger_joint_r", "wheel_joint_fl"]  # not in the model
EPOCH_NS = 1_700_000_000_123_456_789  # a wall-clock stamp [ns]
KINDS = ("ros1", "sqlite3", "mcap")


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    """URDFs expanded from written parameter files go to a temporary cache, not ~/.cache."""
    monkeypatch.setenv("YOUBOT_CACHE", str(tmp_path_factory.getbasetemp() / "urdf-cache"))


@pytest.fixture(scope="module")
def run() -> dict[str, np.ndarray]:
    """2 s of the frantic excitation at 500 Hz (inside the joint limits), with torques."""
    log = idf.synthetic_log(MODEL, frantic_reference(MODEL, seed=0), 2.0, rate=500.0)
    return {k: log[k] for k in ("t", "q", "dq", "tau")}


def _stamps(t: np.ndarray) -> np.ndarray:
    return EPOCH_NS + np.round(t * 1e9).astype(np.int64)


def write_bag(path: Path, kind: str, stamps: np.ndarray, q: np.ndarray, dq: np.ndarray | None = None,
              tau: np.ndarray | None = None, names: list[str] | None = None, seed: int = 0,
              topics: tuple[str, ...] = ("/joint_states",),
              received: np.ndarray | None = None) -> Path:  # fmt: skip
    """A bag of JointState messages: joint k of message i is ``names[k]`` with ``q[i, k]`` (and
    ``dq``, ``tau``), shuffled with three extra joints per message; header stamps ``stamps`` [ns],
    receive times ``received`` [ns] (default 0.2 ms after the stamps); the same messages on every
    topic of ``topics``."""
    received = stamps + 200_000 if received is None else received
    names = ARM if names is None else names
    store = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
    JS, Header, Time = (store.types[k] for k in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header",
                                                 "builtin_interfaces/msg/Time"))  # fmt: skip
    plugin = StoragePlugin.SQLITE3 if kind == "sqlite3" else StoragePlugin.MCAP
    writer = Writer1(path) if kind == "ros1" else Writer2(path, version=9, storage_plugin=plugin)
    rng = np.random.default_rng(seed)
    every = [*names, *EXTRA]
    with writer:
        conns = [writer.add_connection(topic, JS.__msgtype__, typestore=store) for topic in topics]
        for i, ns in enumerate(stamps):
            perm = rng.permutation(len(every))

            def values(a: np.ndarray | None, i: int = i, perm: np.ndarray = perm) -> np.ndarray:
                return np.array([]) if a is None else np.r_[a[i], rng.normal(size=len(EXTRA))][perm]

            stamp = Time(sec=int(ns) // 10**9, nanosec=int(ns) % 10**9)
            header = Header(stamp=stamp, frame_id="", **({"seq": i} if kind == "ros1" else {}))
            msg = JS(header=header, name=[every[k] for k in perm], position=values(q), velocity=values(dq),
                     effort=values(tau))  # fmt: skip
            serialize = store.serialize_ros1 if kind == "ros1" else store.serialize_cdr
            raw = serialize(msg, JS.__msgtype__)
            for conn in conns:
                writer.write(conn, int(received[i]), raw)
    return path


def _bag_name(tmp_path: Path, kind: str, stem: str = "run") -> Path:
    return tmp_path / (f"{stem}.bag" if kind == "ros1" else f"{stem}_{kind}")


def _cli(capsys, *argv: str) -> tuple[int, str, list[str]]:
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err.strip().splitlines()


# ----------------------------------------------------------------------------------- bags


@pytest.mark.parametrize("kind", KINDS)
def test_bag_reads_back_what_was_written_and_identifies_and_plays(kind, run, tmp_path, capsys):
    stamps = _stamps(run["t"])
    bag = write_bag(_bag_name(tmp_path, kind), kind, stamps, run["q"], run["dq"], run["tau"])
    rec = idf.load_recording(bag, model=MODEL)
    assert rec.joint_names == tuple(ARM) and rec.notes == ()
    assert np.array_equal(rec.q, run["q"]) and np.array_equal(rec.dq, run["dq"])
    assert np.array_equal(rec.tau, run["tau"])
    assert np.array_equal(rec.t, (stamps - stamps[0]) * 1e-9)  # header stamps, from the first

    code, out, err = _cli(capsys, "identify", str(bag), "--out", str(tmp_path / "arm.yaml"), "--states", "2")
    assert code in (0, 1) and err == [] and (tmp_path / "arm.yaml").is_file()
    assert f"identification log {bag}: {run['t'].size} samples at 500 Hz, 5 joints" in out

    page = tmp_path / "play.html"
    code, out, err = _cli(capsys, "play", str(bag), "--html", str(page))
    assert code == 0 and err == [] and page.stat().st_size > 100_000


def test_ros2_bag_named_by_its_storage_file_or_metadata(run, tmp_path):
    bag = write_bag(tmp_path / "b", "mcap", _stamps(run["t"][:50]), run["q"][:50])
    for path in (bag / "b.mcap", bag / "metadata.yaml"):
        js = idf.read_joint_states(path)
        assert np.array_equal(js.q, run["q"][:50]) and js.dq is None and js.tau is None
    with pytest.raises(LogError, match="missing joint torques"):
        idf.load_recording(bag)


def test_topics_are_chosen_by_name(run, tmp_path, capsys):
    stamps = _stamps(run["t"][:100])
    bag = write_bag(tmp_path / "two.bag", "ros1", stamps, run["q"][:100],
                    topics=("/joint_states", "/arm_1/joint_states"))  # fmt: skip
    with pytest.raises(LogError, match=r"2 sensor_msgs/JointState topics; choose one with --topic; the "
                       r"bag holds /arm_1/joint_states \(sensor_msgs/msg/JointState\), /joint_states"):
        idf.read_joint_states(bag)
    js = idf.read_joint_states(bag, topic="/arm_1/joint_states")
    assert np.array_equal(js.q, run["q"][:100])
    code, _, err = _cli(capsys, "play", str(bag), "--topic", "/tf", "--html", str(tmp_path / "x.html"))
    assert code == 2 and len(err) == 1 and "no topic '/tf'; the bag holds /arm_1/joint_states" in err[0]
    code, _, err = _cli(capsys, "play", str(bag), "--topic", "/joint_states", "--html",
                        str(tmp_path / "x.html"))  # fmt: skip
    assert code == 0 and err == []


def test_receive_time_when_the_stamps_are_zero(run, tmp_path):
    """A publisher that leaves the header stamp unset: the receive times are the clock."""
    stamps = _stamps(run["t"])
    received = stamps + np.random.default_rng(5).integers(100_000, 300_000, stamps.size)  # latency
    for unset in (np.arange(stamps.size), np.arange(0, stamps.size, 7)):  # every stamp, some stamps zero
        header = stamps.copy()
        header[unset] = 0
        bag = write_bag(tmp_path / f"unset{unset.size}.bag", "ros1", header, run["q"], received=received)
        js = idf.read_joint_states(bag)
        assert np.array_equal(js.t, (received - received[0]) * 1e-9) and np.array_equal(js.q, run["q"])


# ------------------------------------------------------------------------- bad recordings


def _bad(run: dict[str, np.ndarray], case: str) -> dict:
    """The arguments of :func:`write_bag` for a broken 1 s recording: the bag's receive times
    are the regular clock (a bag is ordered by them), the header stamps are broken."""
    t, q, names = run["t"][:500], run["q"][:500].copy(), list(ARM)
    dq, tau = run["dq"][:500], run["tau"][:500]
    stamps = _stamps(t)
    received = stamps + 200_000
    if case == "degrees":
        q = np.degrees(q)
    elif case == "thesis":
        q = ym.to_thesis(q)
    elif case == "milliseconds":
        stamps = (10_000 + np.round(t * 1e3).astype(np.int64)) * 1_000_000_000  # a ms count as seconds
    elif case == "backwards":
        stamps[[100, 101]] = stamps[[101, 100]]
    elif case == "duplicated":
        stamps[101] = stamps[100]
    elif case == "gap":
        keep = np.r_[0:200, 300:500]
        stamps, received, q, dq, tau = stamps[keep], received[keep], q[keep], dq[keep], tau[keep]
    elif case == "missing":
        names[3] = "arm_joint_4b"
    return {"stamps": stamps, "received": received, "q": q, "dq": dq, "tau": tau, "names": names}


BAD = {  # case -> the words of the one stderr line
    "degrees": "the values look like degrees",
    "thesis": "the values look like the thesis convention",
    "milliseconds": "times in milliseconds given as seconds?",
    "backwards": "the stamps go backwards",
    "duplicated": "duplicated stamp",
    "gap": "gap of 0.202 s in the recording",
    "missing": "missing joint(s) arm_joint_4;",
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_recordings_exit_2_with_one_line(case, run, tmp_path, capsys):
    bag = write_bag(tmp_path / "bad", "mcap", **_bad(run, case))
    for argv in (["identify", str(bag), "--out", str(tmp_path / "x.yaml")],
                 ["play", str(bag), "--html", str(tmp_path / "x.html")]):  # fmt: skip
        code, _, err = _cli(capsys, *argv)
        assert code == 2 and len(err) == 1, err
        assert err[0].startswith(f"youbot {argv[0]}: error: {bag}") and BAD[case] in err[0], err
    assert not (tmp_path / "x.yaml").exists() and not (tmp_path / "x.html").exists()
    if case == "missing":
        assert "arm_joint_4b" in err[0] and "gripper_finger_joint_l" in err[0]  # the names present
    if case == "degrees":
        assert "joint 'arm_joint_" in err[0] and "outside its limits" in err[0] and "tolerance 0.05" in err[0]


def test_force_warns_and_the_convention_converts(run, tmp_path, capsys):
    bag = write_bag(tmp_path / "thesis.bag", "ros1", **_bad(run, "thesis"))
    code, _, err = _cli(capsys, "play", str(bag), "--force", "--html", str(tmp_path / "x.html"))
    assert code == 0 and len(err) == 1 and err[0].startswith("youbot play: warning: ")
    assert "the values look like the thesis convention" in err[0]

    js = idf.read_joint_states(bag, convention="thesis", model=MODEL)
    assert js.notes == () and np.allclose(js.q, run["q"][:500], rtol=0, atol=1e-12)
    code, _, err = _cli(capsys, "play", str(bag), "--convention", "thesis", "--html",
                        str(tmp_path / "y.html"))  # fmt: skip
    assert code == 0 and err == []

    bad = _bad(run, "backwards")  # forced: sorted by the stamps
    js = idf.read_joint_states(write_bag(tmp_path / "back.bag", "ros1", **bad), force=True)
    order = np.argsort(bad["stamps"], kind="stable")
    assert np.array_equal(js.q, bad["q"][order]) and np.all(np.diff(js.t) > 0) and len(js.notes) == 2
    assert "go backwards" in js.notes[0] and "sorted by time" in js.notes[1]


def test_thesis_convention_converts_velocities_and_torques_by_the_axis_signs(run):
    signs = np.array([-1.0, 1.0, 1.0, 1.0, -1.0])  # URDF joints 1 and 5 turn about -z
    theta = (run["q"] - np.radians([169.0, 65.0, -146.0, 102.5, 167.5])) * signs
    given = {"t": run["t"], "q": theta, "dq": signs * run["dq"], "tau": signs * run["tau"]}
    js = idf.read_joint_states(given, convention="thesis")
    assert np.allclose(js.q, run["q"], atol=1e-12) and np.array_equal(js.dq, run["dq"])
    assert np.array_equal(js.tau, run["tau"])


# ---------------------------------------------------------------------------- rostopic CSV


def _rostopic_csv(path: Path, stamps: np.ndarray, run: dict[str, np.ndarray], n: int, seed: int = 1) -> Path:
    """``rostopic echo -p /joint_states`` output: names shuffled per row, extra joints, ns times."""
    rng = np.random.default_rng(seed)
    every = [*ARM, *EXTRA]
    k = len(every)
    head = ["%time", "field.header.seq", "field.header.stamp", "field.header.frame_id",
            *[f"field.{f}{j}" for f in ("name", "position", "velocity", "effort")
              for j in range(k)]]  # fmt: skip
    lines = [",".join(head)]
    for i in range(n):
        perm = rng.permutation(k)
        cells = [str(stamps[i] + 300_000), str(i), str(stamps[i]), "", *[every[j] for j in perm]]
        for a in ("q", "dq", "tau"):
            cells += [repr(float(x)) for x in np.r_[run[a][i], rng.normal(size=len(EXTRA))][perm]]
        lines.append(",".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_rostopic_csv(run, tmp_path, capsys):
    n = run["t"].size
    stamps = _stamps(run["t"][:n])
    path = _rostopic_csv(tmp_path / "joint_states.csv", stamps, run, n)
    rec = idf.load_recording(path, model=MODEL)
    assert rec.joint_names == tuple(ARM) and np.array_equal(rec.q, run["q"][:n])
    assert np.array_equal(rec.dq, run["dq"][:n]) and np.array_equal(rec.tau, run["tau"][:n])
    assert np.array_equal(rec.t, (stamps - stamps[0]) * 1e-9)

    text = path.read_text().splitlines()
    cells = [line.split(",") for line in text]
    for row in cells[1:]:
        row[2] = "0"  # no header stamps: the receive times (%time) are used
    path.write_text("\n".join(",".join(r) for r in cells) + "\n")
    js = idf.read_joint_states(path)
    received = stamps + 300_000
    assert np.array_equal(js.t, (received - received[0]) * 1e-9) and np.array_equal(js.q, run["q"][:n])

    code, _, err = _cli(capsys, "play", str(path), "--html", str(tmp_path / "p.html"))
    assert code == 0 and err == [] and (tmp_path / "p.html").is_file()
    dup = _rostopic_csv(tmp_path / "dup.csv", np.r_[stamps[:300], stamps[299:-1]], run, n)
    code, _, err = _cli(capsys, "plot", str(dup), "--out", str(tmp_path / "plots"))
    assert code == 2 and len(err) == 1 and "(1 in all)" in err[0]
    assert err[0].startswith(f"youbot plot: error: {dup}: field 't': sample times do not increase at "
                             "sample 300: duplicated stamp 0.598")


# ------------------------------------------------------------------------- bare (t, q) logs


def test_bare_log_plays_with_the_tool_path_by_forward_kinematics(run, tmp_path, capsys):
    path = tmp_path / "bare.npz"
    np.savez(path, t=run["t"], q=run["q"])
    log = load_log(path)
    assert log.kind == "recording" and log.base == "fixed"
    data = MODEL.createData()
    frame = MODEL.getFrameId("gripper_tip")
    for k in (0, 500, run["t"].size - 1):
        pin.framesForwardKinematics(MODEL, data, run["q"][k])
        assert np.allclose(log["tool_pos"][k], data.oMf[frame].translation, atol=1e-12)
        assert np.allclose(log["tool_rot"][k], data.oMf[frame].rotation, atol=1e-12)
    assert "tool_pos_d" not in log and "q_d" not in log

    page = tmp_path / "bare.html"
    code, out, err = _cli(capsys, "play", str(path), "--html", str(page))
    assert code == 0 and err == [] and page.stat().st_size > 100_000
    code, out, err = _cli(capsys, "plot", str(path), "--out", str(tmp_path / "plots"), "--figure",
                          "tool_path_3d")  # fmt: skip
    # a recording has no reference: no tool-path figure, and a run that draws nothing is refused
    assert code == 2 and out == "" and len(err) == 1
    assert "no figure to draw" in err[0] and "tool_path_3d" in err[0]
    assert not (tmp_path / "plots").exists() or not list((tmp_path / "plots").iterdir())

    far = tmp_path / "far.npz"
    np.savez(far, t=run["t"], q=run["q"] + 1.0)  # 1 rad beyond the limits somewhere
    code, _, err = _cli(capsys, "play", str(far), "--html", str(page))
    assert code == 2 and len(err) == 1 and "outside its limits" in err[0]
    assert load_log(far).kind == "recording"  # the library reads it: only the tools check by default


# ------------------------------------------------------------------------- CSV recordings


def _csv(run: dict[str, np.ndarray], n: int = 400) -> tuple[list[str], list[list[str]]]:
    header = ["t", *[f"q{i}" for i in range(1, 6)], *[f"tau{i}" for i in range(1, 6)]]
    rows = [[repr(float(run["t"][k])), *map(repr, run["q"][k].tolist()), *map(repr, run["tau"][k].tolist())]
            for k in range(n)]  # fmt: skip
    return header, rows


def _write_csv(path: Path, header: list[str], rows: list[list[str]], prefix: bytes = b"") -> Path:
    path.write_bytes(prefix + "\n".join(",".join(r) for r in [header, *rows]).encode() + b"\n")
    return path


def test_csv_with_a_duplicate_column_is_refused_naming_it(run, tmp_path, capsys):
    header, rows = _csv(run)
    header[3] = "q2"  # q3 written as a second q2: which one is meant?
    path = _write_csv(tmp_path / "dup.csv", header, rows)
    with pytest.raises(LogError, match=r"line 1: column 'q2' appears twice \(columns 3 and 4\)"):
        idf.load_recording(path)
    code, _, err = _cli(capsys, "identify", str(path), "--out", str(tmp_path / "x.yaml"))
    assert code == 2 and len(err) == 1 and "column 'q2' appears twice" in err[0]


@pytest.mark.parametrize("change", ["extra", "missing"])
def test_csv_with_a_ragged_row_is_refused_naming_the_line(change, run, tmp_path, capsys):
    header, rows = _csv(run)
    rows[7] = [*rows[7], "0.5"] if change == "extra" else rows[7][:-1]
    path = _write_csv(tmp_path / "ragged.csv", header, rows)
    words = f"line 9: expected 11 values (one per header column), got {12 if change == 'extra' else 10}"
    with pytest.raises(LogError, match=re.escape(words)):
        idf.load_recording(path)
    code, _, err = _cli(capsys, "play", str(path), "--html", str(tmp_path / "x.html"))
    assert code == 2 and len(err) == 1 and words in err[0]


def test_csv_with_a_utf8_byte_order_mark_reads_as_without(run, tmp_path):
    header, rows = _csv(run)
    plain = idf.load_recording(_write_csv(tmp_path / "plain.csv", header, rows))
    bom = idf.load_recording(_write_csv(tmp_path / "bom.csv", header, rows, prefix=b"\xef\xbb\xbf"))
    assert np.array_equal(bom.t, run["t"][:400]) and np.array_equal(bom.q, run["q"][:400])
    assert np.array_equal(bom.tau, plain.tau) and bom.joint_names == plain.joint_names
    with pytest.raises(LogError, match="not a readable CSV file: UnicodeDecodeError"):
        idf.load_recording(_write_csv(tmp_path / "latin.csv", ["t", "q\xe9"], [["0", "1"]],
                                      prefix=b"\xff\xfe"))  # UTF-16's mark: not UTF-8


def test_rostopic_csv_with_a_byte_order_mark_is_still_a_rostopic_csv(run, tmp_path):
    names = [f"field.name{i}" for i in range(5)]
    pos = [f"field.position{i}" for i in range(5)]
    header = ["%time", "field.header.stamp", *names, *pos]
    stamps = _stamps(run["t"][:300])
    rows = [[str(s + 1000), str(s), *ARM, *map(repr, run["q"][k].tolist())] for k, s in enumerate(stamps)]
    rec = idf.read_joint_states(_write_csv(tmp_path / "r.csv", header, rows, prefix=b"\xef\xbb\xbf"))
    assert np.allclose(rec.q, run["q"][:300], atol=0, rtol=0) and rec.joint_names == tuple(ARM)


def test_text_positions_in_an_npz_recording_are_refused(run, tmp_path):
    np.savez(tmp_path / "s.npz", t=run["t"], q=run["q"].astype(str), tau=run["tau"])
    with pytest.raises(LogError, match=r"field 'q': expected real numbers .*dtype <U\d+ \(text\)"):
        idf.load_recording(tmp_path / "s.npz")
