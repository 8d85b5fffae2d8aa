#!/usr/bin/env bash
# Installs the Debian 12 packages diaphragm needs to build, test and run.
# Idempotent: prints nothing and touches nothing when every package is already installed.
#   --fuzz: also clang and its sanitizer/fuzzer runtimes (scripts/fuzz.sh)
#   --peer: also CalculiX (calculix-ccx), the peer solver of bench/peer_calculix.sh and its test
set -euo pipefail
PACKAGES=(
  cmake g++ make pkg-config
  libeigen3-dev            # dense/sparse linear algebra
  libsuitesparse-dev       # UMFPACK, CHOLMOD
  libcgal-dev              # constrained Delaunay meshing
  coinor-libipopt-dev      # nonlinear programming (calibration)
  libgtest-dev             # tests
  libtomlplusplus-dev      # TOML config files
  libcli11-dev             # command-line parsing
  nlohmann-json3-dev       # JSON output (parameter files)
  libsundials-dev          # CVODE stiff ODE integration (dynamic model)
  libcairo2-dev            # PNG/SVG plots and pictures
  zlib1g-dev               # compressed binary VTU fields
  libplplot-dev            # plotting library (common/plot.hpp): axes, log scales, legends, no code of our own
  plplot-driver-cairo      # PLplot's headless pngcairo/svgcairo output devices (loaded at run time)
  libopenmpi-dev openmpi-bin  # study run --mpi (built only when present); its test runs under mpirun
  universal-ctags          # scripts/long-functions.sh (the longest-functions check of the tests)
)
if [ "${1:-}" = "--fuzz" ]; then
  PACKAGES+=(clang libclang-rt-dev)  # libFuzzer and the sanitizer runtimes for clang
fi
if [ "${1:-}" = "--peer" ]; then
  PACKAGES+=(calculix-ccx)  # CalculiX 2.20: the same exported mesh solved by a peer (export-inp)
fi
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "install-deps: installing ${missing[*]}" >&2
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
