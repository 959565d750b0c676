"""The package installs as a wheel (not editable): it finds its URDFs inside the installation,
its compiled kernels (control.core.fastpath._ext, built into the wheel) load there, and its
``youbot`` console script has every command.  It installs beside any Pinocchio release of the
supported range: one range, no exact pin; a wheel built in an environment with another ``pin``
than this one compiles its kernels against that ``pin`` and runs the README's own loop there,
and a build for another release is refused with one warning that says how to rebuild."""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pinocchio as pin
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _build_wheel(pip: list[str], src: Path, wheels: Path) -> Path:
    """Build the package's wheel from ``src`` with ``pip`` (a failed compilation fails here)."""
    subprocess.run([*pip, "wheel", "--no-deps", "--quiet", "-w", str(wheels), str(src)], check=True,
                   env={**os.environ, "YOUBOT_BUILD_EXTENSION": "1"})  # fmt: skip
    (wheel,) = wheels.glob("youbot_adaptive-*.whl")
    return wheel


def _check_installed(venv: Path, elsewhere: Path) -> None:
    """The wheel installed in ``venv`` runs from ``elsewhere``: it finds its URDFs inside the
    installation, its compiled kernels load there, and its console script has every command."""
    out = subprocess.run(
        [str(venv / "bin" / "python"), "-c",
         "import youbot_model as ym; r = ym.load(); print(ym.urdf_path()); print(r.model.nq); "
         "from control.core import fastpath; import control; print(fastpath.available()); "
         "print(control.__file__)"],
        cwd=elsewhere, check=True, capture_output=True, text=True,
    ).stdout.split()  # fmt: skip
    assert out[1] == "5"
    assert out[2] == "True"  # the compiled kernels came with the wheel and load from the installed package
    assert Path(out[3]).is_relative_to(venv), out[3]
    assert Path(out[0]).is_file()
    assert Path(out[0]).is_relative_to(venv), out[0]
    from control.apps.cli import COMMANDS

    usage = subprocess.run([str(venv / "bin" / "youbot"), "--help"], cwd=elsewhere, check=True,
                           capture_output=True, text=True).stdout  # fmt: skip
    listed = {line.split()[0] for line in usage.splitlines() if line.startswith("    ") and line.split()}
    assert {c.NAME for c in COMMANDS} <= listed, sorted({c.NAME for c in COMMANDS} - listed)


def _install_here(tmp_path: Path) -> None:
    """The wheel built by this environment, installed (no dependencies) in a fresh environment
    that sees this environment's third-party packages through a plain path entry (which does
    not run this environment's editable-install hook), so only the wheel provides the package."""
    wheel = _build_wheel([sys.executable, "-m", "pip"], ROOT, tmp_path / "wheels")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()
    deps = [p for p in sys.path if "site-packages" in p and not Path(p).is_relative_to(ROOT / "src")]
    Path(site, "deps.pth").write_text("\n".join(deps) + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)], check=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    _check_installed(venv, elsewhere)


# ------------------------------------------------------------------------- any Pinocchio

#: The other Pinocchio release the test installs beside, by this environment's major release,
#: with what that release's wheel needs besides its own requirements: pin 3.8/3.9 declare
#: cmeel-urdfdom>=4 but are linked against urdfdom 4 and tinyxml2 10 (the newest urdfdom, 6, and
#: tinyxml2 11 leave ``import pinocchio`` failing).
OTHER_PIN = {"4": ("3.9.0", ["cmeel-urdfdom<5", "cmeel-tinyxml2<11"]), "3": ("4.1.0", [])}


def test_one_pinocchio_range_and_no_exact_pin():
    """pyproject.toml's dependency and setup.py's dynamic build requirement are the same range,
    not an exact release, and the static build requirements leave pin to setup.py (which
    compiles against the environment's own)."""
    pyproject = (ROOT / "pyproject.toml").read_text()
    build_system = pyproject.split("[project]")[0]
    (dependency,) = re.findall(r'^\s*"(pin[<>=!~][^"]*)"', pyproject.split("[project]")[1], re.M)
    (dynamic,) = re.findall(r'^PIN_REQUIREMENT = "([^"]*)"', (ROOT / "setup.py").read_text(), re.M)
    assert dependency == dynamic == "pin>=3.3,<5"
    assert "==" not in dependency
    assert not re.search(r'"pin[<>=!~ ]', build_system), build_system


_NOT_BUILT = """
import sys, warnings
sys.modules["control.core.fastpath._ext"] = None  # import fails: a build without the extension
import youbot_model as ym
from control import AdaptiveController
from control.core import fastpath
from control.sim import PinocchioPlant
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    robot = ym.load()
    PinocchioPlant(robot), AdaptiveController(robot.model), AdaptiveController(robot.model)
    fastpath.available()
mine = [w for w in caught if issubclass(w.category, fastpath.KernelsUnavailableWarning)]
assert issubclass(fastpath.KernelsUnavailableWarning, UserWarning)
assert len(mine) == 1, [str(w.message) for w in caught]
print(fastpath.BUILD_PROBLEM)
print(mine[0].message)
print(mine[0].filename)
"""


def test_kernels_that_cannot_run_are_reported_once():
    """Without usable kernels the package runs its Python code and says so once, at the first
    use, with its own warning category and the command that builds the kernels; YOUBOT_FASTPATH=0
    on a working build is no problem to report."""
    out = subprocess.run([sys.executable, "-c", _NOT_BUILT], check=True, capture_output=True,
                         text=True).stdout.splitlines()  # fmt: skip
    assert out[0] == "the compiled extension control.core.fastpath._ext is not built"
    assert out[1].startswith(out[0] + "; the controllers and plants run their Python code"), out[1]
    assert f"for Pinocchio {pin.__version__}" in out[1] and f"{sys.executable} -m pip install " \
        "--force-reinstall --no-deps ." in out[1], out[1]  # fmt: skip
    assert out[2].endswith("pinocchio.py"), out[2]  # points at the caller: the plant's constructor
    from control.core import fastpath

    if fastpath.BUILD_PROBLEM:
        return  # this environment's own kernels cannot run: the part below needs a working build
    code = "from control.core import fastpath; print(fastpath.available(), repr(fastpath.BUILD_PROBLEM))"
    run = subprocess.run([sys.executable, "-W", "error::UserWarning", "-c", code], capture_output=True,
                         text=True, env={**os.environ, "YOUBOT_FASTPATH": "0"})  # fmt: skip
    assert run.returncode == 0 and run.stdout.split() == ["False", "''"], run.stderr


def _own_loop() -> str:
    """The README's "Use it from your own loop" example, verbatim."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Use it from your own loop"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def _final_error(stdout: str) -> float:
    (value,) = re.findall(r"final joint error (\S+) rad", stdout)
    return float(value)


def _offline(tmp_path: Path, why: str) -> None:
    """Without the package registry: the wheel of this environment, installed and checked
    (:func:`_install_here`), then the other release's part skipped with ``why``."""
    here = tmp_path / "here"
    here.mkdir()
    _install_here(here)
    pytest.skip(f"{why}; the wheel built here installed and ran (no other Pinocchio release)")


@pytest.mark.slow
def test_installs_as_a_wheel_beside_another_pinocchio_release(tmp_path, record_property):
    """Build the wheel in a fresh environment whose Pinocchio is another release than this
    environment's (3.9.0 beside 4.x, 4.1.0 beside 3.x, from the package registry), install it
    with its dependencies, check the installed package (:func:`_check_installed`: its URDFs,
    kernels and console script come from the installation) and run the README's own loop there.
    Without the registry, the wheel built in this environment is installed and checked instead.

    The wheel is built by that environment's pip with pip's default isolated build, the way a
    user installs the package: the kernels must come out compiled against that environment's
    pin, not against one the build environment would bring (a wheel built here would carry
    kernels for this release, which the other environment must refuse: checked too, cheaply,
    by running this checkout's sources there)."""
    here = pin.__version__
    other, extras = OTHER_PIN[here.split(".")[0]]
    record_property("pinocchio_releases", f"test environment {here}, other environment {other}")
    print(f"Pinocchio releases: this environment {here}, the other environment {other}")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = str(venv / "bin" / "python")
    pip = [py, "-m", "pip", "--disable-pip-version-check"]
    try:
        probe = subprocess.run([*pip, "index", "versions", "pin"], capture_output=True, text=True,
                               timeout=120)  # fmt: skip
    except subprocess.TimeoutExpired:
        _offline(tmp_path, "the package registry did not answer `pip index versions pin` within 120 s")
    if probe.returncode != 0 or other not in probe.stdout:
        _offline(tmp_path, f"the package registry cannot be reached or has no pin {other}: "
                           f"{(probe.stderr or probe.stdout).strip()[-300:]}")  # fmt: skip
    subprocess.run([*pip, "install", "--quiet", f"pin=={other}", *extras], check=True)
    # a copy of the sources (the build writes build/ and *.egg-info into its tree)
    src = tmp_path / "src"
    ignore = shutil.ignore_patterns("*.so", "*.egg-info", "__pycache__")
    shutil.copytree(ROOT / "src", src / "src", ignore=ignore)
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    wheel = _build_wheel(pip, src, tmp_path / "wheels")
    subprocess.run([*pip, "install", "--quiet", str(wheel)], check=True)  # with its dependencies
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    _check_installed(venv, elsewhere)
    script = elsewhere / "own_loop.py"
    script.write_text(_own_loop())
    info = subprocess.run(
        [py, "-c", "import pinocchio as pin; from control.core import fastpath; import control; "
         "print(pin.__version__, fastpath.available(), fastpath.ext.PINOCCHIO_VERSION, control.__file__)"],
        cwd=elsewhere, check=True, capture_output=True, text=True,
    ).stdout.split()  # fmt: skip
    # the resolver kept the other release (no exact pin), the kernels were compiled against it
    assert info[:3] == [other, "True", other], info
    assert Path(info[3]).is_relative_to(venv), info[3]
    run = subprocess.run([py, str(script)], cwd=elsewhere, check=True, capture_output=True, text=True)
    err = _final_error(run.stdout)
    assert math.isfinite(err) and err < 1e-3, run.stdout
    assert "KernelsUnavailableWarning" not in run.stderr, run.stderr

    # this checkout's sources, whose extension (if built in place) is for this release: refused,
    # one warning that says how to rebuild, the Python code runs and gives the same result
    mixed = subprocess.run([py, str(script)], cwd=elsewhere, check=True, capture_output=True, text=True,
                           env={**os.environ, "PYTHONPATH": str(ROOT / "src")})  # fmt: skip
    assert mixed.stderr.count("KernelsUnavailableWarning") == 1, mixed.stderr
    assert "pip install --force-reinstall --no-deps" in mixed.stderr, mixed.stderr
    assert f"Pinocchio {other}" in mixed.stderr, mixed.stderr
    assert abs(_final_error(mixed.stdout) - err) <= 0.01 * err, (mixed.stdout, run.stdout)  # 3 digits
