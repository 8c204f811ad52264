"""Builds the `hourglass` Python package: the pure-Python files of python/hourglass and the
compiled module hourglass._core, which CMake builds (the same python/CMakeLists.txt as the
project's own build) for the interpreter that runs pip.

    python3 -m pip install --no-build-isolation .

--no-build-isolation uses the setuptools already installed (Debian's python3-setuptools): pip's
default isolated build would fetch setuptools from the network. CMake, a C++20 compiler and the
libraries of scripts/install_deps.sh must be installed (pybind11-dev gives pybind11's CMake files).
Environment: HOURGLASS_CMAKE_ARGS (extra CMake arguments, e.g. -DHOURGLASS_NATIVE=OFF for a
module that runs on other CPUs), HOURGLASS_BUILD_DIR (the CMake build folder, kept between
installs so that a reinstall builds only what changed; default build-pip-<python tag> here, a
sibling of the project's build/, so that ccache, where installed, reuses its objects).
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))
TAG = sysconfig.get_config_var("SOABI") or f"py{sys.version_info[0]}{sys.version_info[1]}"
BUILD_DIR = os.environ.get("HOURGLASS_BUILD_DIR") or os.path.join(ROOT, f"build-pip-{TAG}")


def project_version():
    """The version of `project(hourglass VERSION x.y.z ...)` in CMakeLists.txt."""
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        match = re.search(r"project\(\s*hourglass\s+VERSION\s+([0-9][0-9.]*)", f.read())
    if not match:
        raise RuntimeError("CMakeLists.txt: no 'project(hourglass VERSION x.y.z ...)' line")
    return match.group(1)


class CMakeBuild(build_ext):
    """Configures the project with CMake (no tests, no benchmarks) and builds the _core target."""

    def build_extension(self, ext):
        if shutil.which("cmake") is None:
            raise RuntimeError("cmake not found: install the build dependencies (scripts/install_deps.sh)")
        build_dir = BUILD_DIR
        args = [
            "-S", ROOT, "-B", build_dir,
            "-DCMAKE_BUILD_TYPE=Release",
            f"-DPython3_EXECUTABLE={sys.executable}",
            "-DHOURGLASS_BUILD_TESTS=OFF",
            "-DHOURGLASS_BUILD_BENCH=OFF",
            "-DHOURGLASS_BUILD_PYTHON=ON",
        ]
        if shutil.which("ccache"):  # as scripts/build.sh: cheap rebuilds, same result
            args.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        args += shlex.split(os.environ.get("HOURGLASS_CMAKE_ARGS", ""))
        subprocess.run(["cmake", *args], check=True)
        jobs = str(os.cpu_count() or 1)
        subprocess.run(["cmake", "--build", build_dir, "--target", "_core", "-j", jobs], check=True)

        built = os.path.join(build_dir, "python", "hourglass")
        suffix = sysconfig.get_config_var("EXT_SUFFIX")
        module = os.path.join(built, "_core" + suffix)
        if not os.path.isfile(module):
            raise RuntimeError(f"CMake did not produce {module}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(module, target)
        # The version file CMake wrote from the project version.
        shutil.copyfile(os.path.join(built, "_version.py"), os.path.join(os.path.dirname(target), "_version.py"))


setup(
    version=project_version(),
    ext_modules=[Extension("hourglass._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    # setuptools' own staging goes beside CMake's, not into the project's build/.
    options={"build": {"build_base": os.path.join(BUILD_DIR, "setuptools")}},
)
