#!/usr/bin/env bash
# Install what cgscale needs on a Debian machine, and nothing that is already there.
#   - the Debian package liggghts (apt-get, as root or through sudo)
#   - the virtual environment .venv with cgscale and its test tools
# Idempotent: a second call installs nothing and says so.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
VENV=.venv
STAMP=$VENV/.cgscale-installed
installed=()

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

apt_packages=(liggghts slurm-wlm munge)
missing=()
for pkg in "${apt_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing Debian packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    as_root apt-get update -qq
    as_root apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    installed+=("${missing[@]}")
fi

# The venv is (re)installed when pyproject.toml changed since the last install.
want=$(sha256sum pyproject.toml | cut -c1-16)
if [ ! -x "$VENV/bin/python" ]; then
    echo "setup: creating $VENV"
    "$PYTHON" -m venv "$VENV"
    installed+=("$VENV")
fi
if [ "$(cat "$STAMP" 2>/dev/null || true)" != "$want" ]; then
    echo "setup: installing cgscale and its test tools into $VENV"
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check -e ".[dev]"
    echo "$want" > "$STAMP"
    installed+=("cgscale")
fi

if [ ${#installed[@]} -eq 0 ]; then
    echo "setup: nothing to install (liggghts $(dpkg-query -W -f='${Version}' liggghts), $VENV up to date)"
else
    echo "setup: installed ${installed[*]}"
fi
