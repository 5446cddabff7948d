#!/usr/bin/env bash
# Set up (first run) and run the whole test suite: lint, then pytest with every real tool.
source "$(dirname "$0")/setup.sh"
ruff check shaderkit tests bench
pytest -q "$@"
