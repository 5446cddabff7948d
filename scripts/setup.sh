# Sourced by main.sh and test.sh: a virtual environment with shaderkit and everything its
# tests use (validators come from the cmeel wheels, drivers from Mesa; no GPU needed).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SHADERKIT_VENV:-$ROOT/.venv}"
PYTHON="${PYTHON:-python3}"
# WebGPU runs on Vulkan's lavapipe when Debian's mesa-vulkan-drivers is there (root + apt),
# and on wgpu's OpenGL adapter over Mesa EGL otherwise.
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && ! dpkg -s mesa-vulkan-drivers >/dev/null 2>&1; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers) >/dev/null 2>&1 \
    || echo "note: could not install mesa-vulkan-drivers; WebGPU will use its OpenGL adapter" >&2
fi
if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -e "$ROOT[test]"
export PATH="$VENV/bin:$PATH"
cd "$ROOT"
