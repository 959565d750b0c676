"""Byte fuzzing of the tools' file arguments: every broken file is exit status 2 and one line.

Each tool that reads a file (``youbot play LOG``, ``youbot plot LOG``, ``youbot identify LOG``,
``youbot validate --urdf FILE``) is given files that are certainly not valid, of four kinds:

* random bytes (0 to 4 kB);
* a valid file truncated: a ``.npz`` archive cut anywhere (its zip directory is at the end), a
  CSV cut inside a row before the row's last value (a row with too few values), a URDF cut
  before its closing tag;
* a file of the wrong kind: a ``.npy`` array named ``.npz``, a ``.npz`` archive or an ELF binary
  named ``.csv`` or ``.urdf``, a CSV named ``.npz``;
* encodings: a valid CSV in UTF-16 or UTF-32 (with their byte-order marks), a UTF-8 byte-order
  mark before truncated or random content, a byte that is not UTF-8 inside a URDF tag.

The tools run in this process (``control.apps.cli.main``; a subprocess per case would be far too
slow) and each case must end with exit status 2, exactly one line on stderr that names the tool,
and no traceback.  ``YOUBOT_FUZZ_CASES`` sets the number of cases per tool (default 300).
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import youbot_model as ym
from control.apps.cli import main

CASES = int(os.environ.get("YOUBOT_FUZZ_CASES", "300"))
ELF = b"\x7fELF\x02\x01\x01\x00" + bytes(8) + b"\x02\x00\x3e\x00"


def _recording() -> dict[str, np.ndarray]:
    """A valid (t, q, dq, tau) recording of the 5-joint arm inside its limits, 0.2 s at 1 kHz."""
    m = ym.load("fixed").model
    t = np.arange(200) / 1000.0
    mid = (m.lowerPositionLimit + m.upperPositionLimit) / 2
    q = mid + 0.2 * np.sin(2 * np.pi * t[:, None] + np.arange(5))
    return {"t": t, "q": q, "dq": np.cos(t[:, None] + np.arange(5)), "tau": np.sin(t[:, None] - np.arange(5))}


def _npz(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


def _csv(arrays: dict[str, np.ndarray]) -> str:
    n = arrays["q"].shape[1]
    header = ["t", *(f"{k}{i}" for k in ("q", "dq", "tau") for i in range(1, n + 1))]
    data = np.hstack([arrays["t"][:, None], arrays["q"], arrays["dq"], arrays["tau"]])
    return "\n".join([",".join(header), *(",".join(repr(float(x)) for x in row) for row in data)]) + "\n"


def _table() -> str:
    """A valid sweep table: the header and one row (a run of the default design)."""
    from control.experiments.sweep.design import COLUMNS, RunSpec
    from control.experiments.sweep.table import table_line

    row = {**{c: "" for c in COLUMNS}, **RunSpec().params(), "lambda_1_s": 1.0, "kv_1_s": 2.0,
           "stable": True, "completed": True, "simulated_s": 2.0, "final_joint_error_rad": 1e-3,
           "max_joint_error_rad": 1e-2, "max_torque_ratio": 0.5, "torque_chatter": 0.01,
           "wall_time_s": 1.0, "error": ""}  # fmt: skip
    return table_line(dict(zip(COLUMNS, COLUMNS, strict=True))) + table_line(row)


REC = _recording()
NPZ, NPY, CSV = _npz(REC), _npy(REC["q"]), _csv(REC)
URDF = (ym.example_robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf").read_bytes()
TABLE = _table()
FAULTS_JSON = (Path(__file__).resolve().parents[1] / "docs" / "results" / "faults.json").read_bytes()
#: The file name's suffix of each kind of file argument (the kind picks the broken contents).
SUFFIX = {"table": ".csv", "faults": ".json"}
#: The fields every matrix of a faults.json must have, with a value of another JSON kind for each.
_MATRIX_FIELDS = {"name": 1, "title": 1, "reference": [], "checked": "true", "bandwidth_chosen": 0,
                  "duration_s": "7", "criterion": [], "runs": {}}  # fmt: skip


def _wrong_shape(rng: np.random.Generator) -> bytes:
    """The committed faults.json with one matrix field removed or of another JSON kind, or a JSON
    document that is not an object."""
    import json

    doc = json.loads(FAULTS_JSON)
    k = int(rng.integers(0, 4))
    if k == 0:
        return json.dumps([[doc], 1, "x", None, True][int(rng.integers(0, 5))]).encode()  # not an object
    m = doc["matrices"][int(rng.integers(0, len(doc["matrices"])))]
    key = list(_MATRIX_FIELDS)[int(rng.integers(0, len(_MATRIX_FIELDS)))]
    if k == 1:
        del m[key]
    else:
        m[key] = _MATRIX_FIELDS[key]
    return json.dumps(doc).encode()


def _cut_csv(rng: np.random.Generator, text: str) -> bytes:
    """``text`` cut inside a data row, before the row's last comma (that row has too few values)."""
    lines = text.splitlines(keepends=True)
    k = int(rng.integers(1, len(lines)))
    row = lines[k]
    cut = int(rng.integers(1, row.rindex(",")))  # within the row's first values (never at its start)
    return "".join(lines[:k]).encode() + row[:cut].encode()


def _variants(suffix: str) -> list[Callable[[np.random.Generator], bytes]]:
    """The generators of broken file contents for a file argument ending in ``suffix``."""

    def random_bytes(rng: np.random.Generator) -> bytes:
        return rng.bytes(int(rng.integers(0, 4096)))

    def bom(rng: np.random.Generator) -> bytes:
        return b"\xef\xbb\xbf" + random_bytes(rng)

    common = [random_bytes, bom, lambda rng: ELF + rng.bytes(int(rng.integers(0, 512)))]
    if suffix == ".npz":
        return [*common,
                lambda rng: NPZ[: int(rng.integers(0, len(NPZ)))],  # truncated archive
                lambda rng: NPY[: int(rng.integers(0, len(NPY) + 1))],  # a .npy array named .npz
                lambda rng: CSV.encode()[: int(rng.integers(0, len(CSV) + 1))]]  # a CSV named .npz
    if suffix == ".csv":
        return [*common,
                lambda rng: _cut_csv(rng, CSV),  # truncated inside a row
                lambda rng: b"\xef\xbb\xbf" + _cut_csv(rng, CSV),  # BOM, then truncated
                lambda rng: CSV.encode(("utf-16", "utf-32")[int(rng.integers(2))]),  # other encodings
                lambda rng: NPZ[: int(rng.integers(1, len(NPZ) + 1))],  # an archive named .csv
                lambda rng: CSV.replace("\n", "\n\x00", 1).encode()]  # a NUL byte
    if suffix == ".urdf":
        end = URDF.rindex(b"</robot>")

        def bad_byte(rng: np.random.Generator) -> bytes:
            k = URDF.index(b"<joint", int(rng.integers(0, URDF.rindex(b"<joint"))))
            return URDF[: k + 2] + b"\xff" + URDF[k + 2 :]

        return [*common,
                lambda rng: URDF[: int(rng.integers(0, end))],  # truncated before </robot>
                lambda rng: b"\xef\xbb\xbf" + URDF[: int(rng.integers(0, end))],
                bad_byte,
                lambda rng: NPZ[: int(rng.integers(1, len(NPZ) + 1))]]  # an archive named .urdf
    if suffix == "table":  # youbot sweep --table FILE
        head = TABLE.index("\n")

        Gen = Callable[[np.random.Generator], bytes]

        def not_a_table(gen: Gen) -> Gen:
            # an empty file, or the start of a header alone, is a table (a new one, or one whose
            # header was being written when the sweep stopped): those are not broken files
            def broken(rng: np.random.Generator) -> bytes:
                data = gen(rng)
                return b"\xff" + data if TABLE.encode().startswith(data) else data

            return broken

        common = [not_a_table(g) for g in common]

        def table_bad_byte(rng: np.random.Generator) -> bytes:
            k = int(rng.integers(0, len(TABLE)))
            return TABLE[:k].encode() + b"\xff" + TABLE[k:].encode()

        return [*common,
                lambda rng: TABLE[: int(rng.integers(1, head))].encode() + b"\n",  # a header cut short
                lambda rng: b"\xef\xbb\xbf" + TABLE.encode(),  # a byte-order mark before the header
                lambda rng: TABLE.encode(("utf-16", "utf-32")[int(rng.integers(2))]),  # other encodings
                table_bad_byte,  # a byte that is not UTF-8
                lambda rng: NPZ[: int(rng.integers(1, len(NPZ) + 1))],  # an archive named .csv
                lambda rng: CSV.encode(),  # a recording, not a table
                lambda rng: FAULTS_JSON]  # a faults.json named .csv
    if suffix == "faults":  # youbot faults --from-json FILE
        end = FAULTS_JSON.rindex(b"}")

        def json_bad_byte(rng: np.random.Generator) -> bytes:
            k = int(rng.integers(0, len(FAULTS_JSON)))
            return FAULTS_JSON[:k] + b"\xff" + FAULTS_JSON[k:]

        return [*common,
                lambda rng: FAULTS_JSON[: int(rng.integers(0, end))],  # truncated before its last brace
                lambda rng: b"\xef\xbb\xbf" + FAULTS_JSON[: int(rng.integers(0, end))],  # BOM, truncated
                lambda rng: FAULTS_JSON.decode().encode(("utf-16", "utf-32")[int(rng.integers(2))]),
                json_bad_byte,  # a byte that is not UTF-8
                _wrong_shape,  # JSON of the wrong shape
                lambda rng: NPZ[: int(rng.integers(1, len(NPZ) + 1))],  # an archive named .json
                lambda rng: TABLE.encode()]  # a sweep table named .json
    raise ValueError(suffix)


#: tool -> (file suffixes fuzzed, argv of a file and the output folder)
TOOLS: dict[str, tuple[tuple[str, ...], Callable[[Path, Path], list[str]]]] = {
    "play": ((".npz", ".csv"), lambda f, out: ["play", str(f), "--html", str(out / "p.html")]),
    "plot": ((".npz", ".csv"), lambda f, out: ["plot", str(f), "--out", str(out / "figures")]),
    "identify": ((".npz", ".csv"), lambda f, out: ["identify", str(f), "--out", str(out / "p.yaml")]),
    "validate": ((".urdf",), lambda f, out: ["validate", "--urdf", str(f), "--states", "2"]),
    "sweep": (("table",), lambda f, out: ["sweep", "--table", str(f), "--out", str(out / "sweep"), "--limit",
                                          "0", "--no-maps", "--workers", "1", "--no-progress", "--gains",
                                          "inertia", "--bandwidth", "100", "--period", "0.001"]),
    "faults": (("faults",), lambda f, out: ["faults", "--from-json", str(f), "--out", str(out / "faults")]),
}


def fuzz(tool: str, cases: int, workdir: Path, capture: Callable[[], tuple[str, str]],
         seed: int = 0, counts: dict[str, int] | None = None) -> list[str]:  # fmt: skip
    """Run ``cases`` broken files through ``youbot TOOL``; the failures, described (empty: all
    exit 2 with one line on stderr and no traceback).  ``counts`` (if given) is incremented:
    ``cases``, ``exit_2_one_line``, ``other`` (another exit or stderr), ``traceback``."""
    tally = {"cases": 0, "exit_2_one_line": 0, "other": 0, "traceback": 0} if counts is None else counts
    suffixes, argv = TOOLS[tool]
    rng = np.random.default_rng(seed)
    gens = [(s, g) for s in suffixes for g in _variants(s)]
    failures: list[str] = []
    out = workdir / "out"
    out.mkdir(exist_ok=True)
    for case in range(cases):
        suffix, gen = gens[case % len(gens)]
        data = gen(rng)
        path = workdir / f"case{SUFFIX.get(suffix, suffix)}"
        path.write_bytes(data)
        try:
            code = main(argv(path, out))
        except SystemExit as exc:
            code = exc.code
        except Exception as exc:  # every escape is a finding
            code = f"{type(exc).__name__}: {exc}"
        _, stderr = capture()
        lines = stderr.strip().splitlines()
        ok = code == 2 and len(lines) == 1 and lines[0].startswith(f"youbot {tool}: error: ")
        tally["cases"] += 1
        tally["traceback"] += "Traceback" in stderr or not isinstance(code, int)
        tally["exit_2_one_line" if ok and "Traceback" not in stderr else "other"] += 1
        if not ok or "Traceback" in stderr:
            which = gens.index((suffix, gen))
            failures.append(f"case {case} ({suffix}, generator {which}, {len(data)} bytes, head "
                            f"{data[:16]!r}): exit {code!r}, stderr {lines[:3]}")  # fmt: skip
    return failures


@pytest.mark.parametrize("tool", list(TOOLS))
def test_broken_files_exit_2_with_one_line(tool, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("YOUBOT_CACHE", str(tmp_path / "cache"))

    def capture() -> tuple[str, str]:
        c = capsys.readouterr()
        return c.out, c.err

    failures = fuzz(tool, CASES, tmp_path, capture, seed=sum(map(ord, tool)))
    assert not failures, f"{len(failures)} of {CASES} cases:\n" + "\n".join(failures[:10])


def test_the_valid_files_the_cases_are_cut_from_are_accepted(tmp_path, capsys):
    """The generators break files that are otherwise valid: the whole CSV (with or without a UTF-8
    byte-order mark) and the whole archive play; so every refusal above is the broken bytes'."""
    for name, data in (("r.npz", NPZ), ("r.csv", CSV.encode()), ("b.csv", b"\xef\xbb\xbf" + CSV.encode())):
        (tmp_path / name).write_bytes(data)
        assert main(["play", str(tmp_path / name), "--html", str(tmp_path / "p.html")]) == 0, name
    capsys.readouterr()


def _main(argv: list[str] | None = None) -> int:
    """``python tests/test_tool_fuzz.py [TOOL ...] [--cases N]``: the fuzz outside pytest, with
    its counts per tool (the acceptance-size run: ``--cases 10000``)."""
    import argparse
    import contextlib
    import tempfile

    p = argparse.ArgumentParser(description=_main.__doc__)
    p.add_argument("tools", nargs="*", metavar="TOOL", help=f"of {', '.join(TOOLS)} (default all)")
    p.add_argument("--cases", type=int, default=CASES)
    args = p.parse_args(argv)
    bad = 0
    unknown = set(args.tools) - set(TOOLS)
    if unknown:
        p.error(f"unknown tools {sorted(unknown)}")
    for tool in args.tools or list(TOOLS):
        counts: dict[str, int] = {"cases": 0, "exit_2_one_line": 0, "other": 0, "traceback": 0}
        err, out = io.StringIO(), io.StringIO()

        def capture(out: io.StringIO = out, err: io.StringIO = err) -> tuple[str, str]:
            o, e = out.getvalue(), err.getvalue()
            for buf in (out, err):
                buf.seek(0)
                buf.truncate()
            return o, e

        redirect = contextlib.redirect_stderr(err), contextlib.redirect_stdout(out)
        with tempfile.TemporaryDirectory() as tmp, redirect[0], redirect[1]:
            os.environ["YOUBOT_CACHE"] = str(Path(tmp) / "cache")
            failures = fuzz(tool, args.cases, Path(tmp), capture, seed=sum(map(ord, tool)), counts=counts)
        print(f"{tool}: {counts['cases']} cases, {counts['exit_2_one_line']} exit 2 with one line, "
              f"{counts['other']} other, {counts['traceback']} tracebacks")
        for f in failures[:5]:
            print("  " + f)
        bad += bool(failures)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(_main())
