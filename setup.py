"""Build of the compiled hot path control._fastpath (issue 7); everything else is in pyproject.toml.

The extension is compiled against the headers of the ``pin`` wheel in the build environment
(``pinocchio`` C++, with its ``libpinocchio_default`` template instantiations, so that only the
kernels themselves are compiled: about a minute) and Eigen from ``cmeel-eigen``.  At run time
``import pinocchio`` has already loaded ``libpinocchio_default.so`` (found by its soname); the
run-time path ``$ORIGIN/../cmeel.prefix/lib`` covers an installed wheel.  The build and run-time
``pin`` must be the same release (pinned in both lists); :mod:`control.fastpath` checks it.

``YOUBOT_BUILD_EXTENSION=0`` builds the pure-Python package (the controllers then run their
Python code, same results, slower).
"""

from __future__ import annotations

import os
import sysconfig
from pathlib import Path

from setuptools import Extension, setup


def _prefix() -> Path:
    for p in map(Path, {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}):
        if (p / "cmeel.prefix" / "include" / "pinocchio").is_dir():
            return p / "cmeel.prefix"
    import cmeel

    return Path(cmeel.__file__).resolve().parents[1] / "cmeel.prefix"


def _extensions() -> list[Extension]:
    if os.environ.get("YOUBOT_BUILD_EXTENSION", "1") == "0":
        return []
    import pybind11

    prefix = _prefix()
    return [
        Extension(
            "control._fastpath",
            ["src/control/_fastpath.cpp"],
            include_dirs=[str(prefix / "include"), str(prefix / "include" / "eigen3"),
                          pybind11.get_include()],
            define_macros=[
                ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None),
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                ("NDEBUG", None),
            ],
            extra_compile_args=["-std=c++17", "-O2", "-g0", "-w"],
            library_dirs=[str(prefix / "lib")],
            libraries=["pinocchio_default"],
            runtime_library_dirs=["$ORIGIN/../cmeel.prefix/lib"],
            language="c++",
        )
    ]


setup(ext_modules=_extensions())
