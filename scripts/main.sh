#!/usr/bin/env bash
# Set up (first run), compile every library effect to every target (validated), and render the lab.
source "$(dirname "$0")/setup.sh"
shaderkit check library/*.py
shaderkit compile library/*.py --target all -o out/
if shaderkit render --help >/dev/null 2>&1; then
  shaderkit render library/lab.toml -o out/lab.png
fi
