"""Differential fuzzing and hostile input for shaderkit (docs/fuzzing.md).

    python -m tests.fuzz --examples 100000     # the long campaign
"""
