#!/usr/bin/env bash
# Set up (first run), compile every library effect to every target (validated), and render the lab.
source "$(dirname "$0")/setup.sh"
echo "main: shaderkit check library/*.py (every variant, every target, validated)" >&2
shaderkit check library/*.py
echo "main: shaderkit compile library/*.py --target all -o out/" >&2
shaderkit compile library/*.py --target all -o out/
if shaderkit render --help >/dev/null 2>&1; then
  echo "main: shaderkit render library/lab.toml -o out/lab.png" >&2
  shaderkit render library/lab.toml -o out/lab.png
fi
