"""Issue 23: the Python package installs with pip, offline, into a fresh virtual environment that
sees Debian's numpy (--system-site-packages), and its example and notebook run there.

    python3 tests/package/check_install.py SOURCE_DIR CMAKE_BUILD_DIR

Steps: venv; `pip install --no-build-isolation --no-index SOURCE_DIR` (CMake builds _core in
CMAKE_BUILD_DIR, kept between runs); from a folder outside the source tree, without PYTHONPATH:
import hourglass and check where it came from, its version against the installed metadata, the
stubs; run the ```python blocks of docs/python.md; execute examples/*.ipynb with nbclient on a
kernel of the venv's interpreter. Ends with '4 passed, 0 failed' or stops at the first failure.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


def run(cmd, env, cwd, what):
    start = time.monotonic()
    p = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(f"-- {what}: {time.monotonic() - start:.1f} s", flush=True)
    if p.returncode != 0:
        print(p.stdout[-6000:])
        print(f"FAILED: {what} (exit {p.returncode})")
        print("0 passed, 1 failed")
        sys.exit(1)
    return p.stdout


def main():
    source, cmake_build = (os.path.abspath(a) for a in sys.argv[1:3])
    work = tempfile.mkdtemp(prefix="hourglass_package_")
    try:
        venv = os.path.join(work, "venv")
        python = os.path.join(venv, "bin", "python")
        env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "JUPYTER", "VIRTUAL_ENV"))}
        env.update(HOURGLASS_BUILD_DIR=cmake_build, MPLBACKEND="Agg", IPYTHONDIR=os.path.join(work, "ipython"),
                   JUPYTER_RUNTIME_DIR=os.path.join(work, "runtime"), PIP_DISABLE_PIP_VERSION_CHECK="1")
        run([sys.executable, "-m", "venv", "--system-site-packages", venv], env, work, "venv")
        run([python, "-m", "pip", "install", "--no-build-isolation", "--no-index", source], env, work, "pip install")
        passed = 1

        check = r"""
import importlib.metadata, os, sys
import hourglass
here = os.path.dirname(hourglass.__file__)
assert here.startswith(sys.prefix), (here, sys.prefix)
assert hourglass.__version__ == importlib.metadata.version("hourglass") == hourglass.core.__version__, hourglass.__version__
for f in ("_core.pyi", "py.typed"):
    assert os.path.isfile(os.path.join(here, f)), f
print("hourglass", hourglass.__version__, "from", here)
"""
        print(run([python, "-c", check], env, work, "import from the venv").strip())
        passed += 1

        with open(os.path.join(source, "docs", "python.md"), encoding="utf-8") as f:
            blocks = re.findall(r"```python\n(.*?)```", f.read(), re.S)
        if not blocks:
            print("FAILED: docs/python.md has no python block\n" f"{passed} passed, 1 failed")
            sys.exit(1)
        with open(os.path.join(work, "docs_example.py"), "w", encoding="utf-8") as f:
            f.write("\n".join(blocks))
        print(run([python, "docs_example.py"], env, work, "docs/python.md example").strip())
        passed += 1

        # A kernel of the venv's interpreter (Debian's python3 kernelspec names /usr/bin/python3).
        jupyter = os.path.join(work, "jupyter")
        run([python, "-m", "ipykernel", "install", "--prefix", jupyter, "--name", "python3"], env, work, "kernelspec")
        env["JUPYTER_PATH"] = os.path.join(jupyter, "share", "jupyter")
        notebooks = sorted(n for n in os.listdir(os.path.join(source, "examples")) if n.endswith(".ipynb"))
        runner = r"""
import sys, nbformat
from nbclient import NotebookClient
nb = nbformat.read(sys.argv[1], as_version=4)
NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": "."}}).execute()
code = [c for c in nb.cells if c.cell_type == "code"]
assert all(c.get("execution_count") for c in code), "a cell did not run"
errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
assert not errors, errors
print(sys.argv[1].rsplit("/", 1)[-1], ":", len(code), "code cells ran")
"""
        for name in notebooks:
            print(run([python, "-c", runner, os.path.join(source, "examples", name)], env, work, name).strip())
        if not notebooks:
            print("FAILED: no notebook in examples/\n" f"{passed} passed, 1 failed")
            sys.exit(1)
        passed += 1
        print(f"{passed} passed, 0 failed")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
