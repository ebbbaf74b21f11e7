#!/usr/bin/env bash
# Installs the Debian 12 packages omniteam builds and tests with.
#   ./setup.sh demo   what building and running omniteam needs
#   ./setup.sh test   that, and what the tests need (GoogleTest, Benchmark, Chromium, clang)
# As root: installs whatever is missing with apt-get (non-interactive).
# Otherwise: prints the exact apt-get line for what is missing and exits 1.
set -euo pipefail
purpose=${1:-test}
case "$purpose" in
  demo|test) ;;
  *) echo "usage: ./setup.sh demo | test" >&2; exit 2 ;;
esac

packages=(
  build-essential      # g++ 12, make
  cmake                # >= 3.25, presets
  ninja-build          # fast incremental builds
  pkg-config
  libeigen3-dev        # kinematics: fixed-size matrices, SVD
  libbox2d-dev         # field: Box2D 2.4.1
  libasio-dev          # standalone Asio 1.22 (agent link)
  libprotobuf-dev      # messages (and libprotobuf.a: omniteam-agent is one static image)
  protobuf-compiler    # protoc
  libcli11-dev         # command-line parsing
  nlohmann-json3-dev   # JSON output (--json, summaries)
  zlib1g-dev           # match logs: compressed records; PNG reading in the viewer test; libz.a for the agent
  libsodium-dev        # agent link authentication (session keys, MACs); libsodium.a for the agent
)
if [ "$purpose" = test ]; then
  packages+=(
    libgtest-dev         # GoogleTest
    libgmock-dev         # GoogleMock
    libbenchmark-dev     # Google Benchmark (bench/)
    chromium             # the match viewer's test runs it headless
    clang                # the fuzz targets (libFuzzer) build with clang 14
    libclang-rt-14-dev   # libFuzzer and the sanitizer runtimes for clang
  )
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
else
  echo "setup: missing Debian packages; run as root:" >&2
  echo "  sudo apt-get install -y ${missing[*]}" >&2
  exit 1
fi
