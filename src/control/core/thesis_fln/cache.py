"""The expansion of an arm's dynamics, generated once and kept on disk.

:func:`load_expansion` returns the :class:`~control.core.thesis_fln.expansion.Expansion` of a
:class:`~youbot_model.poe.PoEModel`: from the cache file ``fln-<key>.npz`` when there is a valid
one, else generated (:func:`~control.core.thesis_fln.expansion.expand`) and written atomically
(:func:`youbot_model.files.atomic_path`: a reader sees the old file or the new one, never a part).

The key (:func:`model_key`) is a SHA-256 of the format version and of the model's *kinematics*
only — joint types, twists ``ξᵢ``, body frames ``g_sl(0)``, ``q_ref`` and gravity, rounded to
12 decimal places (to 1e-12 in their units, m, rad, m/s², whatever their size): the inertial
parameters stay symbolic in the expansion, so every belief of the same arm (a ±50 % perturbation,
an identified set) shares one file.

Cache folder, first that is set: the ``cache_dir`` argument, ``$YOUBOT_FLN_CACHE``,
``$YOUBOT_CACHE/thesis_fln``, ``$XDG_CACHE_HOME/youbot_adaptive/thesis_fln``,
``~/.cache/youbot_adaptive/thesis_fln``.  A file that cannot be read or does not match its key is
regenerated (and replaced).
"""

from __future__ import annotations

import hashlib
import os
import zipfile
from pathlib import Path

import numpy as np

from control.core.thesis_fln.expansion import Expansion, expand
from youbot_model.files import atomic_path
from youbot_model.poe import PoEModel

__all__ = ["CACHE_ENV", "FORMAT_VERSION", "cache_directory", "cache_path", "load_expansion", "model_key"]

#: Environment variable naming the cache folder.
CACHE_ENV = "YOUBOT_FLN_CACHE"
#: Version of the expansion and of its file layout (part of the key).
FORMAT_VERSION = "thesis-fln-1"


def _rounded(a: object) -> bytes:
    x = np.asarray(a, dtype=np.float64)
    text = np.array2string(x.reshape(-1), precision=12, floatmode="maxprec", separator=",",
                           threshold=10**9, suppress_small=True)  # fmt: skip
    return text.replace("-0.,", "0.,").encode()


def model_key(pm: PoEModel) -> str:
    """Hex SHA-256 (24 characters) of the kinematics of ``pm`` (module docstring)."""
    h = hashlib.sha256(FORMAT_VERSION.encode())
    h.update(",".join(pm.joint_types or ()).encode())
    for a in (pm.twists, pm.link_frames0, pm.q_ref, pm.gravity):
        h.update(b"|")
        h.update(_rounded(np.round(np.asarray(a, dtype=np.float64), 12) + 0.0))
    return h.hexdigest()[:24]


def cache_directory(cache_dir: str | Path | None = None) -> Path:
    """The cache folder (module docstring; not created here)."""
    if cache_dir is not None:
        return Path(cache_dir).expanduser()
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env).expanduser()
    if os.environ.get("YOUBOT_CACHE"):
        return Path(os.environ["YOUBOT_CACHE"]).expanduser() / "thesis_fln"
    xdg = os.environ.get("XDG_CACHE_HOME")
    root = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return root / "youbot_adaptive" / "thesis_fln"


def cache_path(pm: PoEModel, cache_dir: str | Path | None = None) -> Path:
    """The cache file of ``pm``: ``<folder>/fln-<key>.npz``."""
    return cache_directory(cache_dir) / f"fln-{model_key(pm)}.npz"


def _read(path: Path, key: str) -> Expansion | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != key or str(z["version"]) != FORMAT_VERSION:
                return None
            fields = {name: z[name] for name in Expansion._fields if name != "n"}
            return Expansion(n=int(z["n"]), **fields)
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, EOFError):
        return None


def load_expansion(pm: PoEModel, cache_dir: str | Path | None = None) -> tuple[Expansion, bool]:
    """``(expansion, from_cache)`` of ``pm``: read from the cache or generated and written.

    Args:
        pm: the arm (with body frames; its inertias do not matter).
        cache_dir: the cache folder (default: module docstring).

    Returns:
        The :class:`Expansion` and whether it came from the cache file.
    """
    key = model_key(pm)
    path = cache_directory(cache_dir) / f"fln-{key}.npz"
    if path.is_file():
        ex = _read(path, key)
        if ex is not None:
            return ex, True
    ex = expand(pm)
    arrays = {name: getattr(ex, name) for name in Expansion._fields if name != "n"}
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, key=np.array(key), version=np.array(FORMAT_VERSION), n=np.array(ex.n),
                                **arrays)  # fmt: skip
            f.flush()
            os.fsync(f.fileno())
    return ex, False
