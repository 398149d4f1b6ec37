"""sbrl as a library: a wheel holds the ``sbrl`` package only, imports and fits anywhere,
and its harness commands say in one line that they run from a checkout (see :mod:`sbrl`).

Slow (``-m slow``; about a minute): it builds a wheel from a copy of the checkout and
installs it into a fresh virtual environment. Offline: the build uses the test venv's own
setuptools (``--no-build-isolation``; the ``dev`` extra has it), and the fresh venv sees the
test venv's packages as its dependencies through a ``.pth`` file, never the checkout.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

import sbrl
from conftest import REPO

pytestmark = pytest.mark.slow

#: What a wheel is built from: the project's metadata and every tree a careless package
#: list would pick up (the harness's conf/ and experiments/ among them).
SOURCES = ("pyproject.toml", "README.md", "sbrl", "experiments", "conf")

LIBRARY_FIT = """
import numpy as np, sbrl
from sbrl.fa import RVM
import sbrl.envs, sbrl.kernels
X = np.linspace(-5, 5, 60)[:, None]
y = np.sinc(X[:, 0] / np.pi)
mean, std = RVM(gamma=0.5).fit(X, y).predict(X, return_std=True)
assert mean.shape == std.shape == (60,) and np.all(std > 0)
assert float(np.sqrt(np.mean((mean - y) ** 2))) < 0.1
print(sbrl.__file__, sbrl.FROM_CHECKOUT)
"""


def _run(args, cwd, **kwargs):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=600, env=env, **kwargs)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(python of a fresh venv with the sbrl wheel installed, the wheel, a folder outside
    any checkout)."""
    pytest.importorskip("setuptools", minversion="77", reason="the dev extra installs setuptools>=77 (make setup)")
    tmp = tmp_path_factory.mktemp("packaging")
    source = tmp / "source"
    for name in SOURCES:
        path = REPO / name
        if path.is_dir():
            shutil.copytree(path, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            source.mkdir(exist_ok=True)
            shutil.copy(path, source / name)
    built = _run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "--no-build-isolation",
                  "--no-index", "-w", str(tmp / "wheels")], cwd=tmp)
    assert built.returncode == 0, built.stderr[-3000:]
    (wheel,) = (tmp / "wheels").glob("sbrl-*.whl")

    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     cwd=tmp).stdout.strip())
    # the dependencies: this venv's packages (its editable sbrl is a finder that a .pth line
    # does not install, and the checkout itself is not on the path)
    (site / "test-venv-packages.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index",
                    str(wheel)], cwd=tmp)
    assert install.returncode == 0, install.stderr[-3000:]
    elsewhere = tmp / "elsewhere"
    elsewhere.mkdir()
    return python, wheel, elsewhere


def test_the_wheel_holds_the_sbrl_package_only(installed):
    _, wheel, _ = installed
    with zipfile.ZipFile(wheel) as archive:
        top = {name.split("/", 1)[0] for name in archive.namelist()}
    assert top == {"sbrl", f"sbrl-{sbrl.__version__}.dist-info"}, top


def test_the_installed_library_imports_and_fits(installed):
    python, _, elsewhere = installed
    result = _run([str(python), "-c", LIBRARY_FIT], cwd=elsewhere)
    assert result.returncode == 0, result.stderr[-3000:]
    location, from_checkout = result.stdout.split()
    assert str(python.parent.parent) in location and from_checkout == "False"
    no_harness = _run([str(python), "-c", "import importlib.util as u; print(u.find_spec('experiments'))"],
                      cwd=elsewhere)
    assert no_harness.stdout.strip() == "None", no_harness.stdout


@pytest.mark.parametrize("command", [["sbrl", "--help"], ["sbrl", "experiment=fig_3_1"],
                                     ["sbrl.report", "fig-3.1"]])
def test_the_installed_harness_says_in_one_line_that_it_runs_from_a_checkout(installed, command):
    python, _, elsewhere = installed
    result = _run([str(python), "-m", *command], cwd=elsewhere)
    assert result.returncode == 2
    assert result.stdout == ""
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"{command[0]}: error: ") and "checkout" in line and "make setup" in line
    assert not (elsewhere / "mlflow.db").exists() and not any(elsewhere.iterdir())
