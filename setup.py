"""Build of the compiled hot path control.core.fastpath._ext (issue 7); everything else is in pyproject.toml.

The extension is compiled against the headers of the ``pin`` wheel in the build environment
(``pinocchio`` C++, with its ``libpinocchio_default`` template instantiations, so that only the
kernels themselves are compiled: about a minute) and Eigen from ``cmeel-eigen``.  At run time
``import pinocchio`` has already loaded ``libpinocchio_default.so`` (found by its soname); the
run-time path ``$ORIGIN/../../../cmeel.prefix/lib`` covers an installed wheel.  The build and run-time
``pin`` must be the same release (pinned in both lists); :mod:`control.core.fastpath` checks it.

``YOUBOT_BUILD_EXTENSION=0`` builds the pure-Python package (the controllers then run their
Python code, same results, slower).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from setuptools import Extension, setup


def _include(sub: str) -> Path:
    """The first ``cmeel.prefix/include/<sub>`` on ``sys.path``: in pip's isolated build the build
    requirements (``pin``, ``cmeel-eigen``) come first, ahead of the target environment."""
    for entry in sys.path:
        d = Path(entry or ".") / "cmeel.prefix" / "include" / sub
        if d.is_dir():
            return d
    raise RuntimeError(f"cmeel.prefix/include/{sub} not found on sys.path: install the build requirements "
                       "(pin, cmeel-eigen) or set YOUBOT_BUILD_EXTENSION=0")


def _extensions() -> list[Extension]:
    if os.environ.get("YOUBOT_BUILD_EXTENSION", "1") == "0":
        return []
    import pybind11

    pinocchio_prefix = _include("pinocchio").parents[1]
    eigen = _include("eigen3")
    return [
        Extension(
            "control.core.fastpath._ext",
            ["src/control/core/fastpath/_kernels.cpp"],
            include_dirs=[str(pinocchio_prefix / "include"), str(eigen), pybind11.get_include()],
            define_macros=[
                ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None),
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                ("NDEBUG", None),
            ],
            extra_compile_args=["-std=c++17", "-O2", "-g0", "-w"],
            library_dirs=[str(pinocchio_prefix / "lib")],
            libraries=["pinocchio_default"],
            runtime_library_dirs=["$ORIGIN/../../../cmeel.prefix/lib"],
            language="c++",
        )
    ]


setup(ext_modules=_extensions())
