#!/usr/bin/env bash
# Installs everything flotilla needs on Debian 12, idempotently: a second run
# finds every package present, skips apt entirely, and takes seconds.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

packages=(
  build-essential cmake ninja-build pkg-config git
  cyclonedds-dev cyclonedds-tools
  libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev
  libbullet-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libfastrtps-dev fastddsgen   # the interoperability test: Fast DDS reads flotilla's bus
  libcivetweb-dev civetweb     # the dashboard's web server (the binary package makes find_package work)
  libzstd-dev                  # compressed recordings (MCAP chunks)
  libssl-dev openssl           # run controls signed with the run's key (HMAC); DDS Security certificates
  chromium                     # the browser tests (driven by playwright-core from tests/e2e)
  clang-14 libclang-rt-14-dev  # the asan preset: clang, its sanitizers and libFuzzer (tests/fuzz)
  python3-dev pybind11-dev python3-numpy python3-pytest  # the Python module (python/) and its tests
  python3-matplotlib python3-pandas  # the Python examples (examples/) and data frames
  openssh-client openssh-server iproute2  # swarms over several hosts (flotilla run --hosts) and their namespace test
  slurm-wlm munge              # studies as Slurm job arrays (flotilla run --slurm) and their test's own cluster
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q '^install ok installed$'; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#packages[@]} Debian packages present"
fi

# Node packages for the browser tests live inside the repository (no global installs).
# nodejs and npm come with the base image; Debian's npm package conflicts with it.
if command -v npm >/dev/null 2>&1; then
  cd "$here/tests/e2e"
  if [ ! -d node_modules/playwright-core ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
    npm ci --no-audit --no-fund --loglevel=error
  else
    echo "setup: node packages present"
  fi
else
  echo "setup: npm not found; browser tests will be skipped" >&2
fi
