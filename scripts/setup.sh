# Sourced by main.sh and test.sh: a virtual environment with shaderkit and everything its
# tests use (validators come from the cmeel wheels, drivers from Mesa; no GPU needed).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${SHADERKIT_VENV:-$ROOT/.venv}"
PYTHON="${PYTHON:-python3}"
# WebGPU runs on Vulkan's lavapipe when Debian's mesa-vulkan-drivers is there (root + apt),
# and on wgpu's OpenGL adapter over Mesa EGL otherwise.
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && ! dpkg -s mesa-vulkan-drivers >/dev/null 2>&1; then
  echo "setup: installing mesa-vulkan-drivers with apt-get (lavapipe, for WebGPU; about a minute)" >&2
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq mesa-vulkan-drivers) >/dev/null 2>&1 \
    || echo "note: could not install mesa-vulkan-drivers; WebGPU will use its OpenGL adapter" >&2
fi
# The browser tests (tests/browser) drive Debian's chromium through Playwright (never
# `playwright install`: no browser download) and load three.js from the npm registry.
if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing chromium with apt-get (for tests/browser)" >&2
    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium \
      || echo "note: could not install chromium; the browser tests will skip (fail under SHADERKIT_REQUIRE_ALL=1)" >&2
  else
    echo "note: /usr/bin/chromium is missing and this is not root with apt; the browser tests will skip" >&2
  fi
fi
if [ ! -d "$ROOT/tests/browser/node_modules/three" ]; then
  if ! command -v npm >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing npm with apt-get (for tests/browser)" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q npm || true
  fi
  if command -v npm >/dev/null 2>&1; then
    echo "setup: npm ci in tests/browser (three.js, pinned by its package-lock.json)" >&2
    (cd "$ROOT/tests/browser" && npm ci --no-audit --no-fund) \
      || echo "note: npm ci failed in tests/browser; the browser tests will skip" >&2
  else
    echo "note: npm is missing: three.js for tests/browser is not installed" >&2
  fi
fi
if [ ! -x "$VENV/bin/python" ]; then
  echo "setup: creating the virtual environment $VENV" >&2
  "$PYTHON" -m venv "$VENV"
fi
echo "setup: pip install -e .[test] into $VENV (lark, numpy, moderngl, wgpu, validators; first run a few minutes)" >&2
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -e "$ROOT[test]"
export PATH="$VENV/bin:$PATH"
cd "$ROOT"
