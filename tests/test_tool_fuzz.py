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


REC = _recording()
NPZ, NPY, CSV = _npz(REC), _npy(REC["q"]), _csv(REC)
URDF = (ym.example_robots_dir() / "ur_description" / "urdf" / "ur5_robot.urdf").read_bytes()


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
    raise ValueError(suffix)


#: tool -> (file suffixes fuzzed, argv of a file and the output folder)
TOOLS: dict[str, tuple[tuple[str, ...], Callable[[Path, Path], list[str]]]] = {
    "play": ((".npz", ".csv"), lambda f, out: ["play", str(f), "--html", str(out / "p.html")]),
    "plot": ((".npz", ".csv"), lambda f, out: ["plot", str(f), "--out", str(out / "figures")]),
    "identify": ((".npz", ".csv"), lambda f, out: ["identify", str(f), "--out", str(out / "p.yaml")]),
    "validate": ((".urdf",), lambda f, out: ["validate", "--urdf", str(f), "--states", "2"]),
}


def fuzz(tool: str, cases: int, workdir: Path, capture: Callable[[], tuple[str, str]],
         seed: int = 0) -> list[str]:  # fmt: skip
    """Run ``cases`` broken files through ``youbot TOOL``; the failures, described (empty: all
    exit 2 with one line on stderr and no traceback)."""
    suffixes, argv = TOOLS[tool]
    rng = np.random.default_rng(seed)
    gens = [(s, g) for s in suffixes for g in _variants(s)]
    failures: list[str] = []
    out = workdir / "out"
    out.mkdir(exist_ok=True)
    for case in range(cases):
        suffix, gen = gens[case % len(gens)]
        data = gen(rng)
        path = workdir / f"case{suffix}"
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
