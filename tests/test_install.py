"""The package installs as a wheel (not editable): it finds its URDFs inside the installation,
its compiled kernels (control.core.fastpath._ext, built into the wheel) load there, and its
``youbot`` console script has every command."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_installs_and_loads_from_another_directory(tmp_path):
    wheels = tmp_path / "wheels"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(wheels), str(ROOT)],
        check=True,
    )
    (wheel,) = wheels.glob("youbot_adaptive-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    # The fresh environment sees this environment's third-party packages through a plain path
    # entry (which does not run this environment's editable-install hook), so only the wheel
    # provides youbot_model.
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()
    deps = [p for p in sys.path if "site-packages" in p and not Path(p).is_relative_to(ROOT / "src")]
    Path(site, "deps.pth").write_text("\n".join(deps) + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--quiet", str(wheel)], check=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = subprocess.run(
        [str(py), "-c",
         "import youbot_model as ym; r = ym.load(); print(ym.urdf_path()); print(r.model.nq); "
         "from control.core import fastpath; import control; print(fastpath.available()); "
         "print(control.__file__)"],
        cwd=elsewhere, check=True, capture_output=True, text=True,
    ).stdout.split()
    assert out[1] == "5"
    # the compiled kernels came with the wheel and load from the installed package
    assert out[2] == "True"
    assert Path(out[3]).is_relative_to(venv), out[3]
    assert Path(out[0]).is_file()
    assert Path(out[0]).is_relative_to(venv), out[0]
    # the wheel ships the console script with every command of the table
    from control.apps.cli import COMMANDS

    usage = subprocess.run([str(venv / "bin" / "youbot"), "--help"], cwd=elsewhere, check=True,
                           capture_output=True, text=True).stdout  # fmt: skip
    listed = {line.split()[0] for line in usage.splitlines() if line.startswith("    ") and line.split()}
    assert {c.NAME for c in COMMANDS} <= listed, sorted({c.NAME for c in COMMANDS} - listed)
