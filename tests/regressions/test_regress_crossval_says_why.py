"""A FAIL row in crossval's table said only FAIL and the max error: why it failed (how many lanes,
where, which values, which discards) was in --json alone. Now the row is followed by one line
per failing output: the lanes outside the tolerance, the worst lane's coordinates and both
values there, and the discards that differ."""

from __future__ import annotations

import numpy as np

from shaderkit.crossval.comparison import compare
from shaderkit.crossval.report import Row, format_row
from shaderkit.crossval.run import why_failed
from shaderkit.crossval.tolerance import TOLERANCES


def test_fragment_failure_names_lanes_worst_lane_values_and_discards() -> None:
    ref = np.zeros((4, 6, 4), np.float32)
    out = ref.copy()
    out[2, 5] = [0.5, 0, 0, 0]  # the worst lane: row 2, column 5
    out[1, 1, 3] = 0.01
    dr = np.zeros((4, 6), bool)
    do = dr.copy()
    do[3, 0] = True  # the backend discards a lane the reference keeps
    tol = TOLERANCES["arithmetic"]
    verdict, stats = compare({"color": ref, "discarded": dr}, {"color": out, "discarded": do}, tol, 2)
    assert verdict == "FAIL"
    why = why_failed(stats, tol)
    assert "discarded: 1 of 24 lanes differ (first at row 3 column 0: reference keeps, backend discards)" in why
    assert "color: 2 lanes outside 1e-05; worst at row 2 column 5: got (0.5, 0, 0, 0), reference (0, 0, 0, 0)" in why
    row = Row("fx", "fs", "fragment", {}, "glsl", verdict, reason=why, family=tol.family)
    lines = format_row(row).splitlines()
    assert len(lines) == 3 and lines[1].startswith("    discarded:") and lines[2].startswith("    color:")


def test_vertex_and_integer_failures() -> None:
    ref = {"position": np.zeros((10, 4), np.float32), "id": np.arange(10, dtype=np.int32)}
    out = {"position": ref["position"].copy(), "id": ref["id"].copy()}
    out["position"][7, 1] = 2.0
    out["id"][3] = 99
    tol = TOLERANCES["arithmetic"]
    verdict, stats = compare(ref, out, tol, 1)
    why = why_failed(stats, tol)
    assert verdict == "FAIL"
    assert "position: 1 lanes outside 1e-05; worst at invocation 7: got (0, 2, 0, 0)" in why
    assert "id: 1 lanes differ; worst at invocation 3: got 99, reference 3" in why


def test_passing_row_has_one_line() -> None:
    ref = {"color": np.ones((2, 2, 4), np.float32)}
    verdict, stats = compare(ref, {"color": ref["color"].copy()}, TOLERANCES["arithmetic"], 2)
    assert verdict == "pass" and why_failed(stats, TOLERANCES["arithmetic"]) == ""
