"""Build of the compiled hot path control.core.fastpath._ext; everything else is in pyproject.toml.

The extension is compiled against the headers of a ``pin`` wheel (``pinocchio`` C++, with its
``libpinocchio_default`` template instantiations, so that only the kernels themselves are
compiled) and Eigen from ``cmeel-eigen``.  It must run with the Pinocchio release it was compiled
against (:mod:`control.core.fastpath` compares the release it records with the running one), so
the build uses the ``pin`` of the environment the package is installed into:

1. the first ``cmeel.prefix/include/pinocchio`` on ``sys.path``, then in the site directories of
   the interpreter that runs the build (``site.getsitepackages()``, the user site outside a
   virtual environment).  pip's default isolated build runs this interpreter with the target
   environment's site directories removed from ``sys.path``: they are still its site
   directories, and the ``pin`` found there is the one the package will run with;
2. where there is none (a fresh environment, where pip installs ``pin`` only after building,
   or an isolated build in a separate virtual environment such as ``python -m build``), the
   build asks for :data:`PIN_REQUIREMENT` as a dynamic build requirement (``setup_requires``,
   which setuptools' PEP 517 backend reports to the frontend): the newest release in the range,
   the one pip's resolver picks too unless something pins another.

The run-time path ``$ORIGIN/../../../cmeel.prefix/lib`` covers an installed wheel; otherwise
``import pinocchio`` has already loaded ``libpinocchio_default`` (found by its soname).  Every
build recompiles (``build_ext --force``): an object left in ``build/`` by a build against
another Pinocchio must not be reused.  After linking, the build loads the extension beside that
``libpinocchio_default``; where the library lacks a template instance its headers declare
(Pinocchio 3.3's ``aba``), it compiles again without ``PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION``.

``YOUBOT_BUILD_EXTENSION``: ``0`` builds the pure-Python package (the controllers then run their
Python code, same results, slower); ``1`` requires the extension (a failed compilation fails
the build); unset (``auto``) tries, and under a PEP 517 frontend (``pip install``) a failed
compilation or missing headers leave the pure-Python package, which says at its first use how to
build the kernels (a direct ``python setup.py build_ext`` always fails on a failed compilation).
"""

from __future__ import annotations

import os
import re
import site
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.errors import CompileError

#: The supported Pinocchio releases; the same range as ``[project] dependencies`` in
#: pyproject.toml (tests/test_install.py checks that they agree).
PIN_REQUIREMENT = "pin>=3.3,<5"

MODE = os.environ.get("YOUBOT_BUILD_EXTENSION", "auto")
#: Link against the template instances of ``libpinocchio_default`` instead of compiling them.
INSTANTIATION = ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None)


def _search_dirs() -> list[Path]:
    """The directories a ``cmeel.prefix`` is looked for in, in order: ``sys.path``, then the site
    directories of this interpreter's environment (see the module docstring)."""
    dirs = [Path(entry or ".") for entry in sys.path]
    if sys.prefix == sys.base_prefix:  # not a virtual environment: the user site precedes at run time
        dirs.append(Path(site.getusersitepackages()))
    dirs += [Path(d) for d in site.getsitepackages()]
    return dirs


def _prefix_with(sub: str) -> Path | None:
    """The first ``cmeel.prefix`` with ``include/<sub>`` among :func:`_search_dirs`."""
    for d in _search_dirs():
        prefix = d / "cmeel.prefix"
        if (prefix / "include" / sub).is_dir():
            return prefix
    return None


def _release(prefix: Path) -> str:
    """The Pinocchio release of the headers under ``prefix`` (``PINOCCHIO_VERSION``)."""
    text = (prefix / "include" / "pinocchio" / "config.hpp").read_text(errors="replace")
    found = re.search(r'#\s*define\s+PINOCCHIO_VERSION\s+"([^"]+)"', text)
    return found.group(1) if found else "unknown"


class BuildExt(build_ext):
    """``build_ext`` that finds the headers when it runs (see the module docstring), always
    recompiles and logs which Pinocchio it compiles against."""

    def finalize_options(self) -> None:
        super().finalize_options()
        self.force = True  # never reuse an object built against another Pinocchio

    def build_extension(self, ext: Extension) -> None:
        # a failed build must not leave the wheel an extension built earlier in build/
        Path(self.get_ext_fullpath(ext.name)).unlink(missing_ok=True)
        prefix = _prefix_with("pinocchio")
        if prefix is None:
            why = f"no Pinocchio headers found (cmeel.prefix/include/pinocchio of {PIN_REQUIREMENT})"
            raise CompileError(why)
        eigen = prefix / "include" / "eigen3"
        if not eigen.is_dir():
            eigen_prefix = _prefix_with("eigen3")
            if eigen_prefix is None:
                raise CompileError("no Eigen headers found (cmeel.prefix/include/eigen3, cmeel-eigen)")
            eigen = eigen_prefix / "include" / "eigen3"
        try:
            import pybind11
        except ImportError as exc:
            raise CompileError("pybind11 is not installed") from exc
        ext.include_dirs = [str(prefix / "include"), str(eigen), pybind11.get_include()]
        ext.library_dirs = [str(prefix / "lib")]
        print(f"building {ext.name} against Pinocchio {_release(prefix)} in {prefix}", file=sys.stderr)
        super().build_extension(ext)
        problem = _link_problem(Path(self.get_ext_fullpath(ext.name)), prefix)
        if problem and INSTANTIATION in ext.define_macros:
            # a release whose library lacks an instance its headers declare extern (Pinocchio 3.3's
            # aba): compile every template here instead (about twice the compile time)
            print(f"{ext.name} does not link against this libpinocchio_default ({problem}): rebuilding "
                  "without PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", file=sys.stderr)  # fmt: skip
            ext.define_macros = [m for m in ext.define_macros if m != INSTANTIATION]
            super().build_extension(ext)
            problem = _link_problem(Path(self.get_ext_fullpath(ext.name)), prefix)
        if problem:
            raise CompileError(f"{ext.name} does not link against {prefix / 'lib'}: {problem}")


def _link_problem(so: Path, prefix: Path) -> str:
    """Why the built extension ``so`` cannot be loaded beside the ``libpinocchio_default`` of
    ``prefix`` ("" when it can): the dynamic loader's message, e.g. an undefined symbol."""
    code = "import ctypes, sys; ctypes.CDLL(sys.argv[1], mode=ctypes.RTLD_GLOBAL); ctypes.CDLL(sys.argv[2])"
    lib = prefix / "lib" / "libpinocchio_default.so"
    run = subprocess.run([sys.executable, "-c", code, str(lib), str(so)], capture_output=True, text=True)
    return "" if run.returncode == 0 else (run.stderr.strip().splitlines() or ["exit status"])[-1]


def _extensions() -> list[Extension]:
    if MODE == "0":
        return []
    return [
        Extension(
            "control.core.fastpath._ext",
            ["src/control/core/fastpath/_kernels.cpp"],
            define_macros=[
                INSTANTIATION,
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                ("NDEBUG", None),
            ],
            extra_compile_args=["-std=c++17", "-O2", "-g0", "-w"],
            libraries=["pinocchio_default"],
            runtime_library_dirs=["$ORIGIN/../../../cmeel.prefix/lib"],
            language="c++",
            # auto, under a PEP 517 frontend (pip, build): a failed build (no compiler, no headers)
            # leaves the pure-Python package; a direct ``setup.py build_ext`` fails
            optional=MODE != "1" and "setuptools.build_meta" in sys.modules,
        )
    ]


# The dynamic build requirement, only where no pin is found: setuptools' PEP 517 backend reports
# ``setup_requires`` to the frontend (pip, build), which installs it into the build environment;
# a direct ``python setup.py`` run never fetches it.
_DYNAMIC = [PIN_REQUIREMENT] if (MODE != "0" and _prefix_with("pinocchio") is None
                                 and "setuptools.build_meta" in sys.modules) else []  # fmt: skip

setup(ext_modules=_extensions(), setup_requires=_DYNAMIC, cmdclass={"build_ext": BuildExt})
