#!/usr/bin/env bash
# Installs hourglass's build and run dependencies from Debian 12 packages (see README.md for what
# each one is for). Runs apt-get as root, or through sudo when invoked as a normal user.
# With --fuzz, also what scripts/fuzz.sh needs (clang, libFuzzer, clang's OpenMP runtime), which
# the normal build and CI do not.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libhdf5-dev libtomlplusplus-dev libcli11-dev libfmt-dev zlib1g-dev
  libgtest-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-h5py python3-matplotlib python3-pytest python3-scipy
  python3-setuptools python3-wheel python3-pip python3-venv python3-nbclient python3-nbformat python3-ipykernel
  ccache
  # MPI domain decomposition (HOURGLASS_MPI, src/hourglass/domain/) and its mpirun tests.
  libopenmpi-dev openmpi-bin
)
# ParaView (pvpython) for the test that opens every output with ParaView's default readers
# (python/tests/test_paraview.py): 150 MB download, ~830 MB installed, about 2 min. Set
# HOURGLASS_NO_PARAVIEW=1 to leave it out; that test is then skipped.
if [ "${HOURGLASS_NO_PARAVIEW:-0}" != "1" ]; then packages+=(paraview python3-paraview); fi
if [ "${1:-}" = "--fuzz" ]; then packages+=(clang libclang-rt-14-dev libomp-dev); fi
as_root=()
if [ "$(id -u)" -ne 0 ]; then as_root=(sudo); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  "${as_root[@]}" apt-get update
  DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
else
  echo "all dependencies already installed"
fi
