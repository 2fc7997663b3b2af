#!/usr/bin/env bash
# Install the Debian packages needed to build and test ale_ancf.  Idempotent:
# does nothing (and needs no network/root) when everything is already present.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libsimbody-dev libeigen3-dev libsuitesparse-dev
  libosmesa6-dev libpng-dev
  libgtest-dev libbenchmark-dev nlohmann-json3-dev
  gnuplot-nox ffmpeg
  libstb-dev python3-vtk9
  slurm-wlm munge   # a one-node Slurm cluster for the tests of `ale_scene sweep --executor slurm`
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  status="$(dpkg-query -W -f='${db:Status-Status}' "$pkg" 2>/dev/null || true)"
  if [[ "$status" != "installed" ]]; then
    missing+=("$pkg")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup.sh: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "setup.sh: installing missing packages: ${missing[*]}"
SUDO=()
if [[ "$(id -u)" -ne 0 ]]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO=(sudo -n)   # non-interactive: fail rather than prompt (CI has no stdin)
  else
    echo "setup.sh: not root and sudo not available; please install: ${missing[*]}" >&2
    exit 1
  fi
fi

export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive \
  apt-get install -y --no-install-recommends "${missing[@]}" </dev/null
echo "setup.sh: done"
