#!/usr/bin/env bash
# Installs everything roel needs from Debian 12's packages. Idempotent: packages already
# present are skipped, and apt-get runs only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libbox2d-dev doctest-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libtomlplusplus-dev
  libopenmpi-dev openmpi-bin  # optional MpiExecutor; CI runs its mpiexec tests
  libopenblas-dev libopenblas0-pthread
  libdnnl-dev ocl-icd-opencl-dev  # oneDNN: the bf16 compute mode (include/roel/nn/gemm.hpp); its CMake config needs OpenCL
  libcairo2-dev
  gnuplot-nox
  time  # /usr/bin/time: scripts/compile-times.sh
  xz-utils  # a 2M-step SAC run's metrics.jsonl in docs/ (scripts/sac-comparison.sh)
  python3-dev pybind11-dev python3-numpy python3-pytest  # the Python module (python/) and its tests
  chromium  # the report page's test in a real browser (tests/python/test_report.py)
  clang-14 libclang-rt-14-dev  # libFuzzer targets (scripts/fuzz.sh)
  clang-format-14  # the layout of .clang-format (ctest 'format')
  ffmpeg  # GIFs (roel render --gif, roel report); the tests exercise that path
)
# Optional extra: the PyTorch reference for benchmarks.
if [[ "${ROEL_DEPS_EXTRA:-0}" == "1" ]]; then
  packages+=(python3-torch)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
