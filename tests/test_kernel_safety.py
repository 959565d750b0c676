"""Memory safety of the compiled kernels (control.core.fastpath): no input crashes the interpreter.

The kernels check every size, index, frame id, array layout and scalar they are handed and
raise ValueError / IndexError / TypeError before they touch any memory (``_kernels.cpp``,
section "Argument checks").  Two tests:

1. The fuzz (hypothesis, ``derandomize=True``, no database): random serial chains of 1–12
   revolute / prismatic joints (aligned and unaligned axes, random placements and inertias)
   built with Pinocchio's API, their three kernels, and every entry point (the constructors,
   ``AdaptiveKernel.rows / set_nn / set_damping_gain / step``, ``GuidanceKernel.update / last_pose /
   last_jacobian``, ``PlantKernel.set_truth / set_stribeck / advance``, ``cartesian_step``,
   :func:`~control.core.fastpath.model_spec`) called with one argument made wrong: wrong lengths
   and dimensions, other dtypes and byte orders, non-contiguous, reversed, unaligned, read-only
   and zero-stride arrays, non-arrays, out-of-range parent indices / joint type codes / frame
   parents / substep counts, NaN and infinite scalars, kernels never constructed or of the wrong
   class.  Every call either works or raises one of those three errors; a call whose argument is
   certainly wrong (a shape, a dtype, an index, a non-finite period) must raise, naming the
   argument when the kernel checks it; a refused call leaves every buffer it was given
   unchanged; and each kernel runs twinned with a second one that sees only the calls that
   worked: their results stay equal bit for bit, so a refused call changed no state either.
   The fuzz runs in a subprocess (this file as a script): a crash is a signal there, which fails
   the test with the subprocess's output instead of killing pytest.
2. AddressSanitizer (slow): the extension built with ``-fsanitize=address
   -fno-omit-frame-pointer`` into a temporary directory (``setup.py build_ext`` with those extra
   compile and link arguments), then ``tests/test_fastpath.py`` (every kernel against the Python
   code) and the fuzz run against that build (``LD_PRELOAD`` of libasan and libstdc++,
   ``ASAN_OPTIONS=detect_leaks=0``, the reports written to files): exit status 0 and no
   AddressSanitizer report.  A one-line heap overflow in a sanitized canary library, run the same
   way first, must be reported: the harness itself is checked.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from control.core import fastpath

ROOT = Path(__file__).resolve().parents[1]
#: hypothesis examples of the fuzz (environment YOUBOT_KERNEL_FUZZ_EXAMPLES); each builds a random
#: model and its kernels and makes CALLS_PER_EXAMPLE calls
FUZZ_EXAMPLES = int(os.environ.get("YOUBOT_KERNEL_FUZZ_EXAMPLES", "300"))
CALLS_PER_EXAMPLE = 12
ALLOWED = (ValueError, IndexError, TypeError)

pytestmark = pytest.mark.skipif(not fastpath.available(), reason=fastpath.REASON or "no kernels")

# ------------------------------------------------------------------------- random models


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def random_chain(rng: np.random.Generator, n: int) -> pin.Model:
    """A serial chain of ``n`` joints (RX..PZ, revolute or prismatic unaligned) built with
    Pinocchio's API: random placements, physically valid random bodies, the frame ``"tool"``."""
    kinds = (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ, pin.JointModelPX, pin.JointModelPY,
             pin.JointModelPZ)  # fmt: skip
    m = pin.Model()
    parent = 0
    for i in range(n):
        k = int(rng.integers(8))
        if k < 6:
            jm = kinds[k]()
        elif k == 6:
            jm = pin.JointModelRevoluteUnaligned(_unit(rng.normal(size=3)))
        else:
            jm = pin.JointModelPrismaticUnaligned(_unit(rng.normal(size=3)))
        M = pin.SE3(pin.exp3(rng.normal(0, 1.0, 3)), rng.normal(0, 0.1, 3))
        parent = m.addJoint(parent, jm, M, f"joint_{i + 1}")
        R = pin.exp3(rng.normal(0, 1.0, 3))
        inertia = R @ np.diag(rng.uniform(1e-3, 1e-2, 3)) @ R.T
        m.appendBodyToJoint(
            parent, pin.Inertia(rng.uniform(0.1, 2.0), rng.normal(0, 0.05, 3), inertia), pin.SE3.Identity()
        )
    m.addFrame(
        pin.Frame("tool", parent, pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.05])), pin.FrameType.OP_FRAME)
    )
    m.armature = rng.uniform(0.0, 0.01, n)
    return m


# ------------------------------------------------------------------------- wrong arguments

_DTYPES = (np.float32, np.float16, np.longdouble, np.int64, np.int32, np.complex128, np.bool_, object, ">f8")
_INPUT_ONLY_OK = ("nan", "inf", "huge", "strided", "reversed", "unaligned", "readonly", "broadcast",
                  "fortran", "masked", "tiny")  # fmt: skip
_ARRAY_KINDS = ("good", *_INPUT_ONLY_OK, "short", "long", "empty", "ndim+", "ndim0", "scalar", "dtype",
                "list", "none", "zerostride")  # fmt: skip


def array_variant(rng: np.random.Generator, good: np.ndarray, kind: str) -> object:
    """``good`` (float64, C-contiguous) made into the variant ``kind`` (same values where it keeps
    the shape)."""
    shape = good.shape
    if kind == "good" or good.size == 0:
        return good.copy()
    if kind in ("nan", "inf", "huge", "tiny"):
        a = good.copy()
        flat = a.reshape(-1)
        flat[int(rng.integers(flat.size))] = {"nan": np.nan, "inf": rng.choice((np.inf, -np.inf)),
                                              "huge": 1e308, "tiny": 5e-324}[kind]  # fmt: skip
        return a
    if kind == "strided":  # every other element of a larger buffer
        buf = np.zeros((2 * shape[0], *shape[1:]))
        buf[::2] = good
        return buf[::2]
    if kind == "reversed":
        return good[::-1].copy()[::-1]
    if kind == "unaligned":  # float64 at an odd address
        off = int(rng.integers(1, 8))
        raw = np.zeros(good.nbytes + 8, dtype=np.uint8)
        a = raw[off : off + good.nbytes].view(np.float64).reshape(shape)
        a[...] = good
        return a
    if kind == "readonly":
        a = good.copy()
        a.flags.writeable = False
        return a
    if kind == "broadcast":
        return np.broadcast_to(good.reshape(-1)[:1].reshape((1,) * good.ndim), shape)
    if kind == "zerostride":  # writable, every element the same memory
        return np.lib.stride_tricks.as_strided(good.copy(), shape=shape, strides=(0,) * good.ndim)
    if kind == "fortran":
        return np.asfortranarray(good)
    if kind == "masked":
        return np.ma.array(good.copy())
    if kind == "short":
        return good[: max(0, shape[0] - int(rng.integers(1, 3)))].copy()
    if kind == "long":
        return np.concatenate([good, np.zeros((int(rng.choice((1, 2, 1000))), *shape[1:]))])
    if kind == "empty":
        return np.zeros((0, *shape[1:]))
    if kind == "ndim+":
        return good.reshape(*shape, 1).copy() if rng.integers(2) else good.reshape(1, *shape).copy()
    if kind == "ndim0":
        return np.array(float(good.reshape(-1)[0]))
    if kind == "scalar":
        return float(good.reshape(-1)[0])
    if kind == "dtype":
        return good.astype(_DTYPES[int(rng.integers(len(_DTYPES)))])
    if kind == "list":
        return good.tolist()
    if kind == "none":
        return None
    raise AssertionError(kind)


def is_good_input(a: object, shape: tuple) -> bool:
    """What the kernels read: a float64 array of native byte order and this shape (any strides)."""
    return isinstance(a, np.ndarray) and a.dtype == np.float64 and a.dtype.isnative and a.shape == shape


def is_good_output(a: object, shape: tuple) -> bool:
    """What the kernels write into: also writable, aligned and C-contiguous."""
    if not is_good_input(a, shape):
        return False
    assert isinstance(a, np.ndarray)
    return bool(a.flags.writeable and a.flags.aligned and a.flags.c_contiguous)


_FLOATS = (np.nan, np.inf, -np.inf, 0.0, -0.0, -1.0, 5e-324, 1e-300, 1e308, -1e308, 2**1100, "1.0", None,
           True, np.float64(np.nan), 3)  # fmt: skip
_INTS = (-1, 0, 1, 2, 7, 8, 99, 2**31 - 1, 2**31, -(2**31), -(2**31) - 1, 2**63, 1.5, "3", None, np.int64(2),
         True)  # fmt: skip


def scalar_variant(rng: np.random.Generator, pred, good: float) -> tuple[object, bool | None]:
    """A float argument: ``good`` or a variant, and whether the call must raise (None: either)."""
    if rng.random() < 0.3:
        return good, False
    v = _FLOATS[int(rng.integers(len(_FLOATS)))]
    x = _as_float(v)
    return v, True if x is None else not pred(x)


def _as_float(v: object) -> float | None:
    """``v`` as pybind11 converts it to a C++ double (None: it refuses it, a TypeError)."""
    if isinstance(v, str) or v is None:
        return None
    try:
        return float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        return None


def int_variant(rng: np.random.Generator, ok, good: int) -> tuple[object, bool | None]:
    """An integer argument (a C++ int): ``good`` or a variant, and whether the call must raise."""
    if rng.random() < 0.3:
        return good, False
    v = _INTS[int(rng.integers(len(_INTS)))]
    if isinstance(v, bool):
        return v, None
    if not isinstance(v, int | np.integer) or not -(2**31) <= v < 2**31:
        return v, True
    return v, not ok(int(v))


def positive(x: float) -> bool:
    return bool(np.isfinite(x) and x > 0)


def non_negative(x: float) -> bool:
    return bool(np.isfinite(x) and x >= 0)


def finite(x: float) -> bool:
    return bool(np.isfinite(x))


_SPEC_CHANGES = (
    "parent parent_tree type type_valid frame frame_valid rows cols armature gravity frame_shape "
    "empty length none nan mass zero_axis"
).split()


def mutate_spec(rng: np.random.Generator, spec: tuple) -> tuple[tuple, bool | None, str]:
    """A copy of a model spec with one part made wrong (or odd but valid); whether the
    constructor must raise (None: either) and what was done."""
    parents, types, axes, place, inertias, arm, grav, fparent, fplace = spec
    parents, types = list(parents), list(types)
    axes, place, inertias, arm, grav, fplace = (x.copy() for x in (axes, place, inertias, arm, grav, fplace))
    nj = len(parents)
    i = int(rng.integers(nj))
    kind = str(rng.choice(_SPEC_CHANGES))
    must: bool | None = True
    if kind == "parent":
        parents[i] = [-1, -(2**31), i + 1, i + 2, nj + 7, 2**31 - 1, 2**31, 0.5][int(rng.integers(8))]
    elif kind == "parent_tree":  # a valid tree: any earlier joint
        parents[i], must = int(rng.integers(0, i + 1)), False
    elif kind == "type":
        types[i] = [-1, 8, 99, 2**31 - 1, -(2**31), 2**40][int(rng.integers(6))]
    elif kind == "type_valid":  # another type: an unaligned one may get a zero axis (valid, singular)
        types[i], must = int(rng.integers(8)), False
    elif kind == "frame":
        fparent = [-1, nj + 1, nj + 100, 2**31 - 1, -(2**31)][int(rng.integers(5))]
    elif kind == "frame_valid":
        fparent, must = int(rng.integers(0, nj + 1)), False
    elif kind == "rows":
        which = int(rng.integers(3))
        a = (axes, place, inertias)[which]
        a = a[:-1] if rng.integers(2) else np.vstack([a, a[:1]])
        axes, place, inertias = [a if k == which else x for k, x in enumerate((axes, place, inertias))]
    elif kind == "cols":
        which = int(rng.integers(3))
        a = (axes, place, inertias)[which]
        a = a[:, :-1] if rng.integers(2) else np.hstack([a, a[:, :1]])
        axes, place, inertias = [a if k == which else x for k, x in enumerate((axes, place, inertias))]
    elif kind == "armature":
        arm = arm[:-1] if rng.integers(2) else np.append(arm, 0.0)
    elif kind == "gravity":
        grav = grav[:2] if rng.integers(2) else np.append(grav, 0.0)
    elif kind == "frame_shape":
        fplace = [np.vstack([fplace, fplace]), fplace[:, :-1], np.zeros((0, 12))][int(rng.integers(3))]
    elif kind == "empty":
        parents, types, axes, place, inertias, arm = [], [], axes[:0], place[:0], inertias[:0], arm[:0]
        fparent = 0
    elif kind == "length":
        parts = [parents, types, axes, place, inertias, arm, grav, fparent, fplace]
        return (tuple(parts[:-1]) if rng.integers(2) else (*parts, 0)), True, kind
    elif kind == "none":
        parts = [parents, types, axes, place, inertias, arm, grav, fparent, fplace]
        parts[int(rng.integers(9))] = None
        return tuple(parts), True, kind
    elif kind == "nan":  # values are not checked: the kernels compute NaN, they do not crash
        a = (axes, place, inertias, arm, grav)[int(rng.integers(5))]
        a.reshape(-1)[int(rng.integers(a.size))] = rng.choice((np.nan, np.inf, 1e300))
        must = False
    elif kind == "mass":
        inertias[i, 0], must = rng.choice((0.0, -1.0)), False
    elif kind == "zero_axis":
        types[i], axes[i], must = int(rng.choice((6, 7))), 0.0, False
    return (parents, types, axes, place, inertias, arm, grav, fparent, fplace), must, kind


# ------------------------------------------------------------------------- twinned kernels


def _describe(a: object) -> str:
    """An argument, briefly (for the failure messages)."""
    if isinstance(a, np.ndarray):
        return (
            f"{type(a).__name__}(shape={a.shape}, dtype={a.dtype.str}, strides={a.strides}, "
            f"writeable={a.flags.writeable}, aligned={a.flags.aligned}, c={a.flags.c_contiguous})"
        )
    return repr(a)[:80]


def same(a: object, b: object) -> bool:
    """Equal bit for bit (float64 arrays: shape and bytes, so NaN payloads too; other dtypes,
    e.g. long double with its padding bytes, by value)."""
    if not (isinstance(a, np.ndarray) or isinstance(b, np.ndarray)):
        return a == b
    if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape):
        return False
    if a.dtype == b.dtype == np.float64:
        return np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()
    try:
        return bool(np.array_equal(a, b, equal_nan=True))
    except TypeError:  # (object arrays)
        return bool(np.array_equal(a, b))


class Side:
    """One of the two twinned sets of kernels of an example, with its own weights and subnet."""

    def __init__(self, world: World):
        ext = fastpath.ext
        self.adaptive = ext.AdaptiveKernel(*world.adaptive_args)
        self.guidance = ext.GuidanceKernel(*world.guidance_args)
        self.plant = ext.PlantKernel(*world.plant_args)
        self.plant.set_truth(*world.truth)
        self.weights = world.w0.copy()
        self.nn: tuple[np.ndarray, np.ndarray] | None = None


class World:
    """A random model, the valid arguments of its kernels and two twinned kernel sets A and B:
    A gets every call, B only those that worked on A (then their results must be equal)."""

    def __init__(self, rng: np.random.Generator, n: int, stats: Counter):
        self.rng, self.n, self.stats = rng, n, stats
        self.model = random_chain(rng, n)
        self.spec = fastpath.model_spec(self.model)
        self.tool_spec = fastpath.model_spec(self.model, self.model.getFrameId("tool"))
        gain = list(self.spec)
        gain[4] = self.spec[4] * rng.uniform(0.8, 1.2)  # a scaled body is still physically valid
        self.gain_spec = tuple(gain)
        shared = bool(rng.integers(2))
        p = 10 * n
        self.nw = (p if shared else 3 * p) + 2 * n
        lo, hi = -np.abs(rng.normal(0, 5, self.nw)) - 1, np.abs(rng.normal(0, 5, self.nw)) + 1
        self.adaptive_args = [self.spec, self.gain_spec, shared, bool(rng.integers(2)), rng.uniform(1, 20),
                              rng.uniform(1, 50), rng.uniform(1e-3, 0.1), rng.uniform(0, 0.1),
                              bool(rng.integers(2)), bool(rng.integers(2)), bool(rng.integers(2)),
                              rng.uniform(0, 1, self.nw), lo, hi, rng.uniform(1, 100, n)]  # fmt: skip
        self.w0 = rng.uniform(lo / 2, hi / 2)
        weighting = int(rng.integers(3))
        self.guidance_args = [self.tool_spec, weighting, rng.normal(0, 1, (int(rng.integers(1, 9)), 6)),
                              rng.uniform(0.1, 1, 6), rng.uniform(1e-3, 0.1), rng.uniform(0.01, 0.5),
                              int(rng.integers(3)), rng.uniform(0, 0.05), np.full(n, -2.5), np.full(n, 2.5),
                              rng.uniform(1e-4, 1e-2)]  # fmt: skip
        self.plant_args = [self.spec, rng.uniform(1e-4, 1e-2), int(rng.integers(1, 10))]
        self.truth = [self.spec[4] * rng.uniform(0.5, 2.0), rng.uniform(0, 0.1, n) * rng.integers(2),
                      rng.uniform(0, 0.5, n) * rng.integers(2), rng.uniform(0, 0.01, n)]  # fmt: skip
        self.A, self.B = Side(self), Side(self)
        # kernels of another joint count (for the mismatched cartesian_step)
        m2 = random_chain(rng, n % 12 + 1)
        self.other_guidance = fastpath.ext.GuidanceKernel(fastpath.model_spec(m2, m2.getFrameId("tool")),
                                                          *self.guidance_args[1:8], np.full(m2.nv, -2.5),
                                                          np.full(m2.nv, 2.5), 1e-3)  # fmt: skip

    # -------------------------------------------------------------- the one call of a case

    def twin(self, entry: str, build) -> None:
        """``build(side) -> (call, buffers, must, name)``: run the call on A.  Refused: only a
        ValueError / IndexError / TypeError, not when ``must`` is False, naming ``name`` (if
        given), A's buffers unchanged.  Worked: not when ``must`` is True, and the same call on B
        gives the same result and buffers, bit for bit."""
        call, bufs, must, name, *what = build(self.A)
        before = [b.copy() if isinstance(b, np.ndarray) else None for b in bufs]
        try:
            result = call()
        except ALLOWED as exc:
            assert must is not False, f"{entry}: a valid call was refused: {exc!r} {what}"
            assert name is None or name in str(exc), f"{entry}: the error does not name {name!r}: {exc}"
            for b, b0 in zip(bufs, before, strict=True):
                assert b0 is None or same(b, b0), f"{entry}: a refused call wrote into its arguments"
            self.stats[entry, type(exc).__name__] += 1
            return
        assert must is not True, f"{entry}: a wrong call was accepted: {what}"
        call_b, bufs_b, *_ = build(self.B)
        result_b = call_b()
        assert same(result, result_b), f"{entry}: the twin kernels disagree: {result} != {result_b}"
        for a, b in zip(bufs, bufs_b, strict=True):
            assert not isinstance(a, np.ndarray) or same(a, b), f"{entry}: the twin kernels' outputs disagree"
        self.stats[entry, "ok"] += 1

    def attempt(self, entry: str, call, must: bool | None) -> object:
        """A call without a twin (constructors, unconstructed objects)."""
        try:
            result = call()
        except ALLOWED as exc:
            assert must is not False, f"{entry}: a valid call was refused: {exc!r}"
            self.stats[entry, type(exc).__name__] += 1
            return None
        assert must is not True, f"{entry}: a wrong call was accepted"
        self.stats[entry, "ok"] += 1
        return result

    # -------------------------------------------------------------- argument lists

    def step_args(self, side: Side, r: np.random.Generator) -> list:
        n = self.n
        q = r.uniform(-1, 1, n)
        return [q, r.uniform(-1, 1, n), q + r.normal(0, 0.1, n), r.normal(0, 1, n), r.normal(0, 1, n),
                float(r.uniform(5e-4, 2.5e-3)), side.weights, np.zeros((side.adaptive.rows, n))]  # fmt: skip

    def sample(self, r: np.random.Generator) -> list:
        return [r.normal(0, 0.3, 3), pin.exp3(r.normal(0, 1, 3)), *r.normal(0, 0.3, (4, 3))]

    def update_args(self, side: Side, r: np.random.Generator) -> list:
        n = self.n
        return [r.uniform(-1, 1, n), r.normal(0, 0.3, n), *self.sample(r), np.zeros((n, fastpath.X_COLS)),
                np.zeros(6), np.zeros(fastpath.INFO_SIZE)]  # fmt: skip

    def advance_args(self, side: Side, r: np.random.Generator) -> list:
        n = self.n
        return [r.uniform(-1, 1, n), r.normal(0, 0.3, n), r.normal(0, 1, n), r.normal(0, 1, n),
                int(r.integers(0, 5)), float(r.uniform(1e-4, 2e-3)), np.zeros(n), np.zeros(n),
                np.zeros(n)]  # fmt: skip

    def cartesian_args(self, side: Side, r: np.random.Generator) -> list:
        n = self.n
        return [side.guidance, side.adaptive, r.uniform(-1, 1, n), r.normal(0, 0.3, n), *self.sample(r),
                float(r.uniform(5e-4, 2.5e-3)), side.weights, np.zeros((n, fastpath.X_COLS)), np.zeros(6),
                np.zeros(fastpath.INFO_SIZE), np.zeros((side.adaptive.rows, n))]  # fmt: skip

    def nn_args(self, side: Side, r: np.random.Generator) -> list:
        n, L = self.n, int(r.integers(1, 6))
        return [float(r.uniform(0, 1)), float(r.uniform(0, 1)), float(r.uniform(0, 0.1)), r.uniform(1, 10, n),
                r.normal(0, 0.1, 5 * n), r.uniform(0.1, 2, 5 * n),
                r.uniform(1, 5, n) if r.integers(2) else np.zeros(0), float(r.uniform(0, 5)),
                bool(r.integers(2)), r.normal(0, 0.1, (L + 1, n)),
                r.normal(0, 0.1, (5 * n + 1, L))]  # fmt: skip

    # -------------------------------------------------------------- the probes

    def probe_method(self, entry: str, rng: np.random.Generator, method, make_args, argspec) -> None:
        """``method(side)(*args)`` with at most one argument made wrong.  ``argspec``: per
        argument (name, kind[, predicate]), kind "in" (an array read), "out" (an array written),
        "float", "int" (a C++ int) or "kernel" (the guidance or the controller kernel)."""
        seed = int(rng.integers(2**63))
        which = int(rng.integers(len(argspec) + 1))  # len(argspec): none made wrong
        kind = str(rng.choice(_ARRAY_KINDS))

        def build(side: Side):
            r = np.random.default_rng(seed)
            args = make_args(side, r)
            must: bool | None = False
            name = None
            if which < len(argspec):
                aname, akind, *pred = argspec[which]
                good = args[which]
                if akind in ("in", "out"):
                    args[which] = array_variant(r, good, kind)
                    ok = is_good_input if akind == "in" else is_good_output
                    must, name = not ok(args[which], good.shape), aname
                elif akind == "float":
                    args[which], must = scalar_variant(r, pred[0], good)
                    name = aname if must and _as_float(args[which]) is not None else None
                elif akind == "int":
                    args[which], must = int_variant(r, pred[0], good)
                    v = args[which]
                    in_range = isinstance(v, int | np.integer) and -(2**31) <= v < 2**31
                    name = aname if must and in_range else None
                else:  # a kernel argument of cartesian_step
                    choice = int(r.integers(6))
                    args[which] = (None, side.plant, args[1 - which], self.other_guidance, "kernel",
                                   type(good).__new__(type(good)))[choice]  # fmt: skip
                    must = True
            bufs = [a for a in args if isinstance(a, np.ndarray)] + list(side.nn or ()) + [side.weights]
            what = "" if which == len(argspec) else f"{argspec[which][0]} = {_describe(args[which])}"
            return (lambda: method(side)(*args)), bufs, must, name, what

        self.twin(entry, build)

    def probe_step(self, rng):
        spec = [("q", "in"), ("dq", "in"), ("q_d", "in"), ("dq_d", "in"), ("ddq_d", "in"),
                ("dt", "float", positive), ("weights", "out"), ("out", "out")]  # fmt: skip
        self.probe_method("AdaptiveKernel.step", rng, lambda s: s.adaptive.step, self.step_args, spec)

    def probe_update(self, rng):
        spec = [("q", "in"), ("dq", "in"), ("sample.p", "in"), ("sample.R", "in"), ("sample.v", "in"),
                ("sample.w", "in"), ("sample.a", "in"), ("sample.dw", "in"), ("X", "out"), ("e_x", "out"),
                ("info", "out")]  # fmt: skip
        self.probe_method("GuidanceKernel.update", rng, lambda s: s.guidance.update, self.update_args, spec)

    def probe_advance(self, rng):
        spec = [("q", "in"), ("v", "in"), ("a", "in"), ("tau", "in"),
                ("n", "int", lambda k: 0 <= k <= fastpath.MAX_SUBSTEPS), ("h", "float", positive),
                ("q_out", "out"), ("v_out", "out"), ("a_out", "out")]  # fmt: skip
        self.probe_method("PlantKernel.advance", rng, lambda s: s.plant.advance, self.advance_args, spec)

    def probe_cartesian(self, rng):
        spec = [("GuidanceKernel", "kernel"), ("AdaptiveKernel", "kernel"), ("q", "in"), ("dq", "in"),
                ("sample.p", "in"), ("sample.R", "in"), ("sample.v", "in"), ("sample.w", "in"),
                ("sample.a", "in"), ("sample.dw", "in"), ("dt", "float", positive), ("weights", "out"),
                ("X", "out"), ("e_x", "out"), ("info", "out"), ("out", "out")]  # fmt: skip
        self.probe_method(
            "cartesian_step", rng, lambda s: fastpath.ext.cartesian_step, self.cartesian_args, spec
        )

    def probe_set_nn(self, rng):
        spec = [("gain_w", "float", finite), ("gain_v", "float", finite), ("kappa", "float", finite),
                ("out_scale", "vec"), ("center", "vec"), ("inv_scale", "vec"), ("w_bound", "vec"),
                ("v_bound", "float", finite), ("squash", "bool"), ("W", "out"), ("V", "out")]  # fmt: skip
        seed = int(rng.integers(2**63))
        which = int(rng.integers(len(spec) + 1))
        kind = str(rng.choice(_ARRAY_KINDS))

        def build(side: Side):
            r = np.random.default_rng(seed)
            args = self.nn_args(side, r)
            must: bool | None = False
            name = None
            if which < len(spec):
                aname, akind, *_ = spec[which]
                good = args[which]
                if akind == "out":
                    args[which] = array_variant(r, good, kind)
                    must, name = not is_good_output(args[which], good.shape), aname
                elif akind == "vec":  # converted by pybind11 (any numeric dtype); the length is checked
                    args[which] = array_variant(r, good, kind)
                    a = args[which]
                    converted = isinstance(a, np.ndarray) and a.ndim == 1 and a.dtype.kind == "f"
                    wrong = converted and a.shape != good.shape and not (aname == "w_bound" and a.size == 0)
                    must = True if wrong else (False if kind == "good" else None)
                elif akind == "float":  # the gains are not checked (any finite or non-finite value)
                    args[which], must = scalar_variant(r, lambda x: True, good)
                else:
                    args[which], must = [(1, None), (None, None), ("yes", True)][int(r.integers(3))]
            bufs = [a for a in args if isinstance(a, np.ndarray)] + [side.weights]

            def call():
                side.adaptive.set_nn(*args)
                side.nn = (args[9], args[10])
                return side.adaptive.rows

            what = "" if which == len(spec) else f"{spec[which][0]} = {_describe(args[which])}"
            return call, bufs, must, name, what

        self.twin("AdaptiveKernel.set_nn", build)

    def probe_damping(self, rng):
        """``set_damping_gain(kd)``: kd (n,) finite and >= 0, any layout pybind11 converts; a
        wrong length, a non-finite or a negative entry is refused naming "damping gain"."""
        seed, kind, negative = int(rng.integers(2**63)), str(rng.choice(_ARRAY_KINDS)), rng.random() < 0.2

        def build(side: Side):
            r = np.random.default_rng(seed)
            good = r.uniform(0.0, 2.0, self.n)
            if negative:
                good[int(r.integers(self.n))] = -r.uniform(1e-9, 1.0)
            a = array_variant(r, good, kind)
            converted = isinstance(a, np.ndarray) and a.ndim == 1 and a.dtype.kind == "f"
            if negative:
                must: bool | None = True if kind == "good" else None
            elif kind == "good":
                must = False
            else:
                bad = converted and (a.shape != good.shape or not np.isfinite(a).all())
                must = True if bad else None
            what = f"kd = {_describe(a)}"
            return (lambda: side.adaptive.set_damping_gain(a)), [side.weights], must, None, what

        self.twin("AdaptiveKernel.set_damping_gain", build)

    def probe_nn_arrays(self, rng):
        """The subnet's W, V (the caller's arrays, kept by the kernel) changed under it: reshaped
        in place, made read-only, or reallocated by ``resize(refcheck=False)`` (on both twins):
        the next step must refuse them."""
        if self.A.nn is None or self.B.nn is None:
            return
        k, how = int(rng.integers(2)), int(rng.integers(3))
        target, twin = self.A.nn[k], self.B.nn[k]
        old = target.shape
        if how == 0 and old[::-1] == old:  # a square array: read-only instead
            how = 1
        if how == 2 and not all(type(a) is np.ndarray and a.flags.owndata for a in (target, twin)):
            how = 1  # (only an array that owns its memory can be resized)
        if how == 0:
            target.shape = old[::-1]  # same memory, another shape
        elif how == 1:
            target.flags.writeable = False
        else:  # new memory, another shape (the kernel's pointer would dangle)
            for a in (target, twin):
                a.resize((old[0] + 1, old[1]), refcheck=False)
        args = self.step_args(self.A, np.random.default_rng(int(rng.integers(2**63))))
        try:
            with pytest.raises(ValueError, match=r"^(W|V) "):
                self.A.adaptive.step(*args)
            self.stats["AdaptiveKernel.step (W, V changed)", "ValueError"] += 1
        finally:
            if how == 2:
                for a in (target, twin):
                    a.resize(old, refcheck=False)
            target.shape = old
            target.flags.writeable = True

    def probe_truth(self, rng):
        spec = [("inertias", "mat"), ("damping", "vec"), ("friction", "vec"), ("armature", "vec")]
        seed, which, kind = int(rng.integers(2**63)), int(rng.integers(5)), str(rng.choice(_ARRAY_KINDS))

        def build(side: Side):
            r = np.random.default_rng(seed)
            args = [x.copy() for x in self.truth]
            args[0] = args[0] * r.uniform(0.5, 2.0)
            must: bool | None = False
            if which < 4:
                good = args[which]
                a = args[which] = array_variant(r, good, kind)
                converted = isinstance(a, np.ndarray) and a.dtype.kind == "f" and a.ndim == good.ndim
                # pybind11 converts these arguments (Eigen types) or refuses them: its own policy
                must = True if converted and a.shape != good.shape else (False if kind == "good" else None)
            bufs = [a for a in args if isinstance(a, np.ndarray)]
            what = "" if which == 4 else f"{spec[which][0]} = {_describe(args[which])}"
            return (lambda: side.plant.set_truth(*args)), bufs, must, None, what

        self.twin("PlantKernel.set_truth", build)

    def probe_stribeck(self, rng):
        seed, which = int(rng.integers(2**63)), int(rng.integers(3))

        def build(side: Side):
            r = np.random.default_rng(seed)
            ratio, vs, must = float(r.uniform(1, 3)), float(r.uniform(1e-3, 1)), False
            if which == 0:
                ratio, must = scalar_variant(r, finite, ratio)
            elif which == 1:
                vs, must = scalar_variant(r, positive, vs)
            return (lambda: side.plant.set_stribeck(ratio, vs)), [], must, None, f"{ratio!r}, {vs!r}"

        self.twin("PlantKernel.set_stribeck", build)

    def probe_views(self, rng):
        k = int(rng.integers(3))
        entry = ("GuidanceKernel.last_pose", "GuidanceKernel.last_jacobian", "AdaptiveKernel.rows")[k]
        get = (lambda s: s.guidance.last_pose(), lambda s: s.guidance.last_jacobian(),
               lambda s: s.adaptive.rows)[k]  # fmt: skip
        self.twin(entry, lambda side: ((lambda: get(side)), [], False, None))
        self.attempt("GuidanceKernel.last_pose (extra argument)", lambda: self.A.guidance.last_pose(1), True)

    def probe_constructor(self, rng):
        """A kernel built from valid arguments but one (a mutated model spec, a size, a scalar
        or a code); when it is built, a valid call on it must work."""
        k = int(rng.integers(3))
        cls = ("AdaptiveKernel", "GuidanceKernel", "PlantKernel")[k]
        args = list((self.adaptive_args, self.guidance_args, self.plant_args)[k])
        floats = {0: {4: finite, 5: finite, 6: positive, 7: finite},
                  1: {4: positive, 5: positive, 7: non_negative, 10: positive},
                  2: {1: positive}}[k]  # fmt: skip
        ints = {0: {}, 1: {1: lambda c: 0 <= c <= 2, 6: lambda c: 0 <= c <= 2}, 2: {2: lambda c: c >= 1}}[k]
        sizes = {0: {11: self.nw, 12: self.nw, 13: self.nw, 14: self.n}, 1: {8: self.n, 9: self.n}, 2: {}}[k]
        what = int(rng.integers(4))
        must: bool | None = False
        if what == 0:  # the model spec (or the adaptive kernel's gain model)
            j = 1 if k == 0 and rng.integers(3) == 0 else 0
            args[j], must, _ = mutate_spec(rng, args[j])
            if j == 1 and rng.integers(2):  # a gain model of another joint count
                m2 = random_chain(rng, self.n % 12 + 1)
                args[1], must = fastpath.model_spec(m2), True
        elif what == 1 and floats:
            j = int(rng.choice(list(floats)))
            args[j], must = scalar_variant(rng, floats[j], args[j])
        elif what == 2 and ints:
            j = int(rng.choice(list(ints)))
            args[j], must = int_variant(rng, ints[j], args[j])
        elif what == 3 and sizes:
            j = int(rng.choice(list(sizes)))
            args[j] = np.zeros(sizes[j] + int(rng.choice((-1, 1, 5))))
            must = True
        elif k == 1:  # the weighting's matrices: W of no rows or not 6 columns, K not 6 values
            weighting = int(rng.integers(3))
            args[1], args[2], args[3] = (weighting,
                                         np.zeros((int(rng.integers(0, 3)), int(rng.integers(5, 8)))),
                                         np.zeros(int(rng.integers(5, 8))))  # fmt: skip
            bad_w = args[2].shape[0] == 0 or args[2].shape[1] != 6
            must = (weighting == 1 and bad_w) or (weighting == 2 and args[3].size != 6)
        kernel = self.attempt(f"{cls}()", lambda: getattr(fastpath.ext, cls)(*args), must)
        if kernel is None:
            return
        r = np.random.default_rng(int(rng.integers(2**63)))
        n = len(args[0][0])  # the joints of the spec it was built from

        def call():
            if k == 0:
                q = [r.uniform(-1, 1, n) for _ in range(5)]
                return kernel.step(*q, 1e-3, np.zeros(args[11].size), np.zeros((kernel.rows, n)))
            if k == 1:
                outputs = np.zeros((n, fastpath.X_COLS)), np.zeros(6), np.zeros(fastpath.INFO_SIZE)
                return kernel.update(r.uniform(-1, 1, n), r.normal(0, 1, n), *self.sample(r), *outputs)
            return kernel.advance(*r.normal(0, 1, (4, n)), 3, 1e-3, np.zeros(n), np.zeros(n), np.zeros(n))

        self.attempt(f"{cls}() then a valid call", call, False)

    def probe_unconstructed(self, rng):
        """``Kernel.__new__(Kernel)`` (no C++ object behind it), a method called unbound on an
        object of another class, ``__init__`` called late (refused, then valid)."""
        ext = fastpath.ext
        k = int(rng.integers(3))
        cls = (ext.AdaptiveKernel, ext.GuidanceKernel, ext.PlantKernel)[k]
        obj = cls.__new__(cls)
        r = np.random.default_rng(int(rng.integers(2**63)))
        calls = {
            0: lambda o: o.step(*self.step_args(self.A, r)[:6], np.zeros(self.nw), np.zeros((6, self.n))),
            1: lambda o: o.update(*self.update_args(self.A, r)),
            2: lambda o: o.advance(*self.advance_args(self.A, r)),
        }
        how = int(rng.integers(5))
        if how == 0:
            self.attempt(f"{cls.__name__}.__new__ then a method", lambda: calls[k](obj), True)
        elif how == 1:
            other = (self.A.plant, self.A.adaptive, self.A.guidance)[k]  # of another class
            self.attempt(
                f"{cls.__name__} method on another class", lambda: calls[k](_Unbound(cls, other)), True
            )
        elif how == 2:
            cart = self.cartesian_args(self.A, r)
            cart[int(rng.integers(2))] = obj
            self.attempt("cartesian_step on an unconstructed kernel", lambda: ext.cartesian_step(*cart), True)
        elif how == 3:
            self.attempt(f"{cls.__name__}.__init__ refused", lambda: obj.__init__(None), True)
            self.attempt(f"{cls.__name__} after a refused __init__", lambda: calls[k](obj), True)
        else:
            args = (self.adaptive_args, self.guidance_args, self.plant_args)[k]
            self.attempt(f"{cls.__name__}.__new__ then __init__", lambda: obj.__init__(*args), False)
            if k == 0:
                obj = cls.__new__(cls)  # (the step's weights belong to A's kernel: rows may differ)
                self.attempt("AdaptiveKernel.rows unconstructed", lambda: obj.rows, True)
            else:
                self.attempt(f"{cls.__name__} after __init__", lambda: calls[k](obj), False)

    def probe_model_spec(self, rng):
        """The Python wrapper: frame ids out of range, joint types the kernels lack, no joint."""
        how = int(rng.integers(3))
        if how == 0:
            fid = (-1, self.model.nframes, 2**40, 1.5, True, None, np.int64(0), 0, self.model.nframes - 1)[
                int(rng.integers(9))
            ]
            good = (
                isinstance(fid, int | np.integer)
                and not isinstance(fid, bool)
                and 0 <= fid < self.model.nframes
            )
            self.attempt("model_spec(frame_id)", lambda: fastpath.model_spec(self.model, fid), not good)
        elif how == 1:
            m = random_chain(rng, 2)
            m.addJoint(
                2,
                (pin.JointModelSpherical(), pin.JointModelFreeFlyer(), pin.JointModelPlanar())[
                    int(rng.integers(3))
                ],
                pin.SE3.Identity(),
                "other",
            )
            self.attempt("model_spec(unsupported joint)", lambda: fastpath.model_spec(m), True)
        else:
            self.attempt("model_spec(no joint)", lambda: fastpath.model_spec(pin.Model()), True)

    def final_check(self):
        """One valid call of each kernel on A and on B: equal results (no refused call changed A)."""
        r = int(self.rng.integers(2**63))
        self.probe_method("final AdaptiveKernel.step", np.random.default_rng(r), lambda s: s.adaptive.step,
                          self.step_args, [])  # fmt: skip
        self.probe_method("final GuidanceKernel.update", np.random.default_rng(r),
                          lambda s: s.guidance.update, self.update_args, [])  # fmt: skip
        self.probe_method("final PlantKernel.advance", np.random.default_rng(r), lambda s: s.plant.advance,
                          self.advance_args, [])  # fmt: skip
        self.probe_method("final cartesian_step", np.random.default_rng(r),
                          lambda s: fastpath.ext.cartesian_step, self.cartesian_args, [])  # fmt: skip


class _Unbound:
    """``obj.method(...)`` as ``cls.method(other, ...)``: a method of ``cls`` called on ``other``."""

    def __init__(self, cls, other):
        self.cls, self.other = cls, other

    def __getattr__(self, name):
        f = getattr(self.cls, name)
        return lambda *args: f(self.other, *args)


#: the probes, weighted: the per-step entry points most often
PROBES = (
    ["step"] * 3
    + ["update"] * 3
    + ["advance"] * 3
    + ["cartesian"] * 3
    + ["set_nn"] * 2
    + ["damping"] * 2
    + ["nn_arrays", "truth", "stribeck", "views", "model_spec"]
    + ["constructor"] * 3
    + ["unconstructed"] * 2
)


def fuzz(examples: int = FUZZ_EXAMPLES) -> Counter:
    """Run the fuzz in this process (a crash kills it: run it in a subprocess); returns the
    number of calls per (entry point, outcome)."""
    stats: Counter = Counter()

    @settings(max_examples=examples, derandomize=True, database=None, deadline=None,
              phases=(Phase.explicit, Phase.generate), suppress_health_check=list(HealthCheck))  # fmt: skip
    @given(
        seed=st.integers(0, 2**63 - 1),
        n=st.integers(1, 12),
        probes=st.lists(st.sampled_from(PROBES), min_size=CALLS_PER_EXAMPLE, max_size=CALLS_PER_EXAMPLE),
    )
    def example(seed: int, n: int, probes: list[str]) -> None:
        world = World(np.random.default_rng(seed), n, stats)
        for k, name in enumerate(probes):
            getattr(world, "probe_" + name)(np.random.default_rng([seed, k]))
        world.final_check()

    example()
    return stats


def _summary(stats: Counter) -> dict:
    entries: dict[str, dict[str, int]] = {}
    for (entry, outcome), count in sorted(stats.items()):
        entries.setdefault(entry, {})[outcome] = count
    return {"calls": sum(stats.values()), "worked": sum(c for (_, o), c in stats.items() if o == "ok"),
            "refused": sum(c for (_, o), c in stats.items() if o != "ok"), "entries": entries}  # fmt: skip


# ------------------------------------------------------------------------- the tests


def _run(args: list[str], env: dict | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def _failure(proc: subprocess.CompletedProcess) -> str:
    how = f"signal {-proc.returncode}" if proc.returncode < 0 else f"exit status {proc.returncode}"
    return f"{how}\n--- stdout (tail)\n{proc.stdout[-4000:]}\n--- stderr (tail)\n{proc.stderr[-8000:]}"


def _check_fuzz_output(proc: subprocess.CompletedProcess) -> dict:
    assert proc.returncode == 0, _failure(proc)
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert summary["calls"] >= 10 * FUZZ_EXAMPLES, summary  # every example made its calls
    entries = summary["entries"]
    for entry in ("AdaptiveKernel.step", "GuidanceKernel.update", "PlantKernel.advance", "cartesian_step",
                  "AdaptiveKernel.set_nn", "AdaptiveKernel.set_damping_gain", "PlantKernel.set_truth",
                  "AdaptiveKernel()", "GuidanceKernel()",
                  "PlantKernel()"):  # fmt: skip
        assert (
            entries.get(entry, {}).get("ok", 0) > 0 and sum(entries[entry].values()) > entries[entry]["ok"]
        ), (entry, entries.get(entry))  # both outcomes seen
    return summary


def test_no_input_crashes_the_kernels():
    """The fuzz (module docstring, part 1) in a subprocess: exit status 0, no signal."""
    proc = _run([sys.executable, __file__, "fuzz"], env={**os.environ, "PYTHONFAULTHANDLER": "1"})
    summary = _check_fuzz_output(proc)
    print(f"kernel fuzz: {summary['calls']} calls ({summary['worked']} worked, {summary['refused']} refused)")


def _gcc_file(name: str) -> str | None:
    """The path of one of gcc's run-time libraries, or None when gcc, g++ or the library is missing."""
    gcc = shutil.which("gcc")
    if gcc is None or shutil.which("g++") is None:
        return None
    path = subprocess.run([gcc, f"-print-file-name={name}"], capture_output=True, text=True).stdout.strip()
    return path if os.path.isabs(path) and os.path.exists(path) else None


# setup.py's extension with the sanitizer's compile and link arguments, built into a directory:
# -O1 (the level the sanitizer's documentation suggests) and -g1 (line tables: enough for the
# reports' file:line, and much cheaper to compile than full debug information).
# EIGEN_MALLOC_ALREADY_ALIGNED=1: under -fsanitize=address Eigen switches to its hand-made
# aligned allocator (it stores the malloc pointer in front of each block), while the
# uninstrumented libpinocchio_default allocates with plain malloc; without the define the two
# free each other's blocks wrongly (a report about the build, not the kernels).  With it the
# sanitized module uses the same allocator as the normal build and as Pinocchio.
_ASAN_BUILD = """
import runpy, sys
import setuptools
lib, tmp = sys.argv[1], sys.argv[2]
sys.argv = ["setup.py", "build_ext", "--build-lib", lib, "--build-temp", tmp]
_setup = setuptools.setup
ASAN = ["-O1", "-g1", "-fsanitize=address", "-fno-omit-frame-pointer", "-DEIGEN_MALLOC_ALREADY_ALIGNED=1"]
def setup(**kw):
    for e in kw.get("ext_modules", []):
        e.extra_compile_args = [*e.extra_compile_args, *ASAN]
        e.extra_link_args = [*e.extra_link_args, "-fsanitize=address"]
    return _setup(**kw)
setuptools.setup = setup
runpy.run_path("setup.py", run_name="__main__")
"""
#: in every sanitizer report ("ERROR: AddressSanitizer: ...", "AddressSanitizer: CHECK failed")
_REPORT = "AddressSanitizer"


@pytest.mark.slow
def test_kernels_under_address_sanitizer(tmp_path):
    """The extension built with AddressSanitizer, then tests/test_fastpath.py and the fuzz
    against it (module docstring, part 2): exit status 0 and no sanitizer report."""
    libasan, libstdcxx = _gcc_file("libasan.so"), _gcc_file("libstdc++.so")
    if libasan is None or libstdcxx is None:
        pytest.skip("gcc, g++, gcc's libasan.so or libstdc++.so is not available: no AddressSanitizer build")
    # libstdc++ preloaded too: python does not link it, and ASan's __cxa_throw interceptor must
    # find the real one when it starts, or the first C++ exception (of any library) aborts
    # (google/sanitizers#934).  The build has the runtime preloaded as well: setup.py loads the
    # module it built to check that it links, and a sanitized module loads only so.
    preload = {"LD_PRELOAD": f"{libasan} {libstdcxx}", "ASAN_OPTIONS": "detect_leaks=0"}
    build = _run([sys.executable, "-c", _ASAN_BUILD, str(tmp_path / "lib"), str(tmp_path / "temp")],
                 env={**os.environ, **preload, "YOUBOT_BUILD_EXTENSION": "1"}, timeout=3600)  # fmt: skip
    assert build.returncode == 0, _failure(build)
    built = list((tmp_path / "lib" / "control" / "core" / "fastpath").glob("_ext*.so"))
    assert len(built) == 1, built
    assert "__asan_init" in subprocess.run(["nm", "-D", str(built[0])], capture_output=True, text=True).stdout
    # a copy of src whose extension is the sanitized build
    src = tmp_path / "src"
    shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "_ext*.so"))
    shutil.copy2(built[0], src / "control" / "core" / "fastpath" / built[0].name)
    # the reports go to files (pytest's capture would swallow them)
    logs = tmp_path / "asan"
    env = {**os.environ, **preload, "PYTHONPATH": str(src), "ASAN_OPTIONS": f"detect_leaks=0:log_path={logs}",
           "PYTHONFAULTHANDLER": "1"}  # fmt: skip
    env.pop("YOUBOT_FASTPATH", None)

    def reports() -> str:
        return "".join(p.read_text(errors="replace") for p in sorted(tmp_path.glob("asan.*")))

    # the harness finds a heap overflow (a sanitized canary reads one int past a 4-int block)
    canary, lib = tmp_path / "canary.c", tmp_path / "canary.so"
    canary.write_text("#include <stdlib.h>\nint past(int i) { int *a = malloc(16); int v = a[i]; free(a); "
                      "return v; }\n")  # fmt: skip
    built_canary = _run(["gcc", "-shared", "-fPIC", "-fsanitize=address", str(canary), "-o", str(lib)])
    assert built_canary.returncode == 0, _failure(built_canary)
    caught = _run([sys.executable, "-c", f"import ctypes; ctypes.CDLL({str(lib)!r}).past(4)"], env=env)
    found = "ERROR: AddressSanitizer: heap-buffer-overflow" in reports()
    assert caught.returncode != 0 and found, _failure(caught)
    for p in tmp_path.glob("asan.*"):
        p.unlink()

    probe = _run([sys.executable, "-c", "import control.core.fastpath as f; print(f.ext.__file__)"], env=env)
    assert probe.returncode == 0 and probe.stdout.strip() == str(src / "control" / "core" / "fastpath" /
                                                                 built[0].name), _failure(probe)  # fmt: skip
    pytest_args = ["-n", "0", "-q", "-p", "no:cacheprovider", "tests/test_fastpath.py"]
    tests = _run([sys.executable, "-m", "pytest", *pytest_args], env=env, timeout=3600)
    assert tests.returncode == 0 and _REPORT not in tests.stdout + tests.stderr + reports(), (
        _failure(tests) + reports()[:20000])  # fmt: skip
    fuzzed = _run([sys.executable, __file__, "fuzz"], env=env, timeout=3600)
    assert _REPORT not in fuzzed.stdout + fuzzed.stderr + reports(), _failure(fuzzed) + reports()[:20000]
    summary = _check_fuzz_output(fuzzed)
    print(f"under AddressSanitizer: tests/test_fastpath.py {tests.stdout.strip().splitlines()[-1]}; "
          f"fuzz: {summary['calls']} calls; no report")  # fmt: skip


if __name__ == "__main__":  # the fuzz, run by the tests above in a subprocess
    if sys.argv[1:] != ["fuzz"]:
        sys.exit("usage: test_kernel_safety.py fuzz")
    if not fastpath.available():
        sys.exit(f"the kernels are not available: {fastpath.REASON}")
    print(json.dumps(_summary(fuzz())))
