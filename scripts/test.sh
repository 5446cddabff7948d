#!/usr/bin/env bash
# Set up (first run) and run the whole test suite: lint, pytest with every real tool, and
# crossval of every library effect on every backend at a small size.
source "$(dirname "$0")/setup.sh"
ruff check shaderkit tests bench examples
lint-imports  # the import layers and no cycles (.importlinter)
pytest -q "$@"
shaderkit crossval library/*.py --size 16
