"""Building variants: manifest, dedupe, all-or-nothing writes, the cache, executors, the CLI.

Validation is real (glslangValidator and naga through wgpu); without them these tests skip,
and fail under SHADERKIT_REQUIRE_ALL=1.
"""

from __future__ import annotations

import hashlib
import io
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest
from conftest import missing

import shaderkit
from shaderkit.commands import main
from shaderkit.variants.build import EffectSource, build_variants, manifest, write_build
from shaderkit.variants.cache import VariantCache, cache_key, default_cache_dir
from shaderkit.variants.progress import Progress

EFFECTS = Path(__file__).parent / "effects" / "variants"
RELIEF = str(EFFECTS / "relief.py")
TWINS = str(EFFECTS / "twins.py")
BROKEN = str(EFFECTS / "broken.py")
MODE3 = [{"MODE": 3, "STEPS": 8, "SHADOW": False}, {"MODE": 3, "STEPS": 8, "SHADOW": True}]


@pytest.fixture(scope="session")
def validators() -> None:
    """glslangValidator and a wgpu adapter; probed in a child so this process stays wgpu-free."""
    from shaderkit.validate.glslang import ToolNotFoundError, find_tool

    try:
        find_tool("glslangValidator")
    except ToolNotFoundError as e:
        missing(str(e))
    probe = "from shaderkit.validate.naga import unavailable_reason as r; print(r() or '')"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    if out.returncode != 0 or out.stdout.strip():
        missing(f"naga validation unavailable: {out.stdout.strip() or out.stderr.strip()[-300:]}")


def build(path: str, variants=None, targets=("glsl330", "wgsl"), **kw):
    kw.setdefault("jobs", 1)
    return build_variants(EffectSource.from_file(path), variants, targets, **kw)


def run_cli(*argv: str, capsys) -> tuple[int, str, str]:
    code = main(["variants", *argv])
    out, err = capsys.readouterr()
    return code, out, err


# ---- manifest and dedupe ------------------------------------------------------------------------


@pytest.mark.usefixtures("validators")
def test_the_manifest_lists_each_variant_with_its_files_and_reflection(tmp_path):
    result = build(RELIEF, MODE3)
    assert result.ok, result.diagnostics
    path = write_build(result, tmp_path / "out")
    m = json.loads(path.read_text())
    assert m["format"] == "shaderkit-variants/1"
    assert m["targets"] == ["glsl330", "wgsl"]
    (effect,) = m["effects"]
    assert effect["effect"] == "relief" and effect["reachable"] == 2
    assert [c["expr"] for c in effect["constraints"]] == ["MODE >= 2 or STEPS == 16", "SHADOW, MODE == 3"]
    base = shaderkit.load(RELIEF)
    for v, opts in zip(effect["variants"], MODE3, strict=True):
        assert v["options"] == opts
        assert v["id"] == f"MODE=3,STEPS=8,SHADOW={'true' if opts['SHADOW'] else 'false'}"
        glsl = v["files"]["glsl330"]
        assert [(f["entry"], f["stage"]) for f in glsl] == [("mesh", "vertex"), ("shade", "fragment")]
        (wgsl,) = v["files"]["wgsl"]
        assert (wgsl["entry"], wgsl["stage"]) == (None, None)
        for f in [*glsl, wgsl]:
            text = (tmp_path / "out" / f["path"]).read_text()
            assert hashlib.sha256(text.encode()).hexdigest() == f["sha256"]
            assert f["path"].startswith("files/") and f["sha256"][:16] in f["path"]
        assert v["reflection"] == base.variant(**opts).reflection
        expected = base.variant(**opts).compile("glsl330", "shade")
        assert (tmp_path / "out" / glsl[1]["path"]).read_text() == expected


@pytest.mark.usefixtures("validators")
def test_variants_with_identical_code_share_one_file(tmp_path):
    result = build(TWINS)  # FLAVOR changes no code; BRIGHT changes the fragment stage
    assert result.ok, result.diagnostics
    write_build(result, tmp_path / "out")
    by_id = {vb.id: vb for vb in result.variants}
    a, b = by_id["FLAVOR=0,BRIGHT=false"], by_id["FLAVOR=1,BRIGHT=false"]
    assert [r.path for r in a.files["glsl330"]] == [r.path for r in b.files["glsl330"]]
    # whatever the target: equal texts, one file; and every variant has its files
    texts = {(r.filename, r.text) for vb in result.variants for rs in vb.files.values() for r in rs}
    paths = {r.path for vb in result.variants for rs in vb.files.values() for r in rs}
    assert len(paths) == len(texts) == result.stats.distinct_files
    assert result.stats.outputs == 12
    assert len({r.path for vb in result.variants for r in vb.files["glsl330"] if r.stage == "vertex"}) == 1
    assert {p.name for p in (tmp_path / "out" / "files").iterdir()} == {Path(p).name for p in paths}
    assert result.stats.validated == result.stats.distinct_files  # each distinct text is validated once


# ---- all or nothing -----------------------------------------------------------------------------


@pytest.mark.parametrize(("argv", "expect"), [
    (["--option", "STEP=8"], "did you mean `STEPS`"),
    (["--option", "STEPS=12"], "8, 16, 32, 64"),
    (["--option", "MODE=3", "--option", "SHADOW"], "NAME=v1,v2"),
    (["-t", "glsl999"], "unknown target `glsl999`"),
    (["--where", "MODE > 3"], "E705"),
    (["--where", "MOD > 1"], "unknown option `MOD` in --where"),
    (["--where", "MODE >"], "syntax error"),
    (["--package", "unity"], "unknown package `unity`"),
])
def test_a_bad_command_line_is_an_error_and_writes_nothing(tmp_path, capsys, argv, expect):
    out = tmp_path / "out"
    code, _, err = run_cli(RELIEF, "-o", str(out), "-t", "glsl330", "--no-cache", *argv, capsys=capsys)
    assert code == 1
    assert expect in err
    assert not out.exists()
    assert not list(tmp_path.iterdir())  # no staging folder left behind either


@pytest.mark.usefixtures("validators")
def test_one_variant_failing_to_compile_fails_the_build_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = run_cli(BROKEN, "-o", str(out), "-t", "glsl330", "--no-cache", "-j", "1", capsys=capsys)
    assert code == 1
    assert "E045" in err and "in variant broken[LANE=5]" in err
    assert not out.exists()


@pytest.mark.usefixtures("validators")
def test_a_failed_build_leaves_the_previous_output_untouched(tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli(TWINS, "-o", str(out), "-t", "glsl330", "--no-cache", "-j", "1", capsys=capsys)[0] == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    code, _, _ = run_cli(TWINS, "-o", str(out), "-t", "glsl330", "--no-cache", "--where", "FLAVOR > 7",
                         capsys=capsys)
    assert code == 1
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


@pytest.mark.usefixtures("validators")
def test_rebuilding_into_a_folder_replaces_its_old_files_and_keeps_others(tmp_path):
    out = tmp_path / "out"
    write_build(build(TWINS, [{"FLAVOR": 0, "BRIGHT": True}]), out)
    (out / "notes.txt").write_text("mine")
    old = {p.name for p in (out / "files").iterdir()}
    write_build(build(TWINS, [{"FLAVOR": 0, "BRIGHT": False}]), out)
    new = {p.name for p in (out / "files").iterdir()}
    listed = {Path(f["path"]).name for v in json.loads((out / "manifest.json").read_text())["effects"][0]["variants"]
              for fs in v["files"].values() for f in fs}
    assert new == listed  # the fragment shader of BRIGHT=true is gone ...
    assert old - new and old & new  # ... the shared vertex shader stayed
    assert (out / "notes.txt").read_text() == "mine"


def test_writing_the_same_build_again_touches_no_file(tmp_path):
    result = build(TWINS, targets=("glsl330",), validate=False)
    out = tmp_path / "out"
    write_build(result, out)
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    write_build(result, out)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == stamps
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_the_manifest_has_one_line_per_variant(tmp_path):
    path = write_build(build(TWINS, targets=("glsl330",), validate=False), tmp_path / "out")
    lines = [line for line in path.read_text().splitlines() if line.lstrip().startswith('{"id": ')]
    assert len(lines) == 4 and all(json.loads(line.strip().rstrip(","))["files"] for line in lines)


# ---- the cache ----------------------------------------------------------------------------------


@pytest.mark.usefixtures("validators")
def test_a_warm_rebuild_compiles_and_validates_nothing_and_writes_the_same_manifest(tmp_path):
    cold = build(RELIEF, MODE3, cache=VariantCache(tmp_path / "cache"))
    assert cold.stats.compiled == 2 and cold.stats.cache_misses == 4 and cold.stats.cache_hits == 0
    warm = build(RELIEF, MODE3, cache=VariantCache(tmp_path / "cache"))
    assert (warm.stats.compiled, warm.stats.validated) == (0, 0)
    assert warm.stats.cache_hits == 4
    assert json.dumps(manifest(warm)) == json.dumps(manifest(cold))


def test_the_cache_key_covers_sources_options_target_and_compiler(tmp_path):
    sources = {"fx.py": "A = option(False)\n", "lib.py": "X = 1.0\n"}
    key = cache_key(sources, "fx.py", {"A": False}, "wgsl")
    assert key == cache_key(dict(sources), "fx.py", {"A": False}, "wgsl")
    assert key != cache_key({**sources, "lib.py": "X = 2.0\n"}, "fx.py", {"A": False}, "wgsl")  # an import changed
    assert key != cache_key(sources, "fx.py", {"A": True}, "wgsl")
    assert key != cache_key(sources, "fx.py", {"A": False}, "glsl330")
    assert cache_key({}, "fx.py", {"N": 1}, "wgsl") != cache_key({}, "fx.py", {"N": 1.0}, "wgsl")


@pytest.mark.usefixtures("validators")
def test_editing_an_imported_module_misses_the_cache(tmp_path):
    (tmp_path / "shades.py").write_text("def k() -> float:\n    return 2.0\n")
    fx = tmp_path / "fx.py"
    fx.write_text((EFFECTS / "twins.py").read_text().replace(
        "from shaderkit.lang import *", "from shaderkit.lang import *\nfrom .shades import k").replace(
        "2.0 if BRIGHT", "k() if BRIGHT"))
    cache = tmp_path / "cache"
    only = [{"FLAVOR": 0, "BRIGHT": True}]
    assert build(str(fx), only, cache=VariantCache(cache)).stats.cache_misses == 2
    assert build(str(fx), only, cache=VariantCache(cache)).stats.cache_hits == 2
    (tmp_path / "shades.py").write_text("def k() -> float:\n    return 3.0\n")
    again = build(str(fx), only, cache=VariantCache(cache))
    assert again.stats.cache_misses == 2 and again.stats.compiled == 1


@pytest.mark.usefixtures("validators")
@pytest.mark.parametrize("damage", ["truncate", "garbage", "tamper"])
def test_a_corrupt_cache_entry_is_reported_deleted_and_rebuilt(tmp_path, damage):
    cache_dir = tmp_path / "cache"
    only = [{"FLAVOR": 0, "BRIGHT": False}]
    build(TWINS, only, targets=("wgsl",), cache=VariantCache(cache_dir))
    (entry,) = list(cache_dir.rglob("*.json"))
    raw = entry.read_bytes()
    if damage == "truncate":
        entry.write_bytes(raw[: len(raw) // 2])
    elif damage == "garbage":
        entry.write_bytes(b"\x00\xff" * 40)
    else:  # valid JSON, but the text no longer matches its checksum
        entry.write_bytes(raw.replace(b"vec4<f32>", b"vec4<i32>", 1))
    warnings: list[str] = []
    result = build(TWINS, only, targets=("wgsl",), cache=VariantCache(cache_dir, warn=warnings.append))
    assert result.ok
    assert result.stats.cache_corrupt == 1 and result.stats.compiled == 1
    assert len(warnings) == 1 and str(entry) in warnings[0] and "corrupt" in warnings[0]
    assert entry.read_bytes() == raw  # rebuilt in place
    assert build(TWINS, only, targets=("wgsl",), cache=VariantCache(cache_dir)).stats.cache_hits == 1


def test_corruption_warnings_go_to_stderr_by_default(tmp_path, capsys):
    cache = VariantCache(tmp_path)
    cache.put("ab" * 32, {"outputs": []})
    cache.path("ab" * 32).write_text("{")
    assert cache.get("ab" * 32) is None
    assert "warning: cache entry" in capsys.readouterr().err
    assert not cache.path("ab" * 32).exists()


def _hammer(root: str, n: int) -> None:
    cache = VariantCache(root)
    for i in range(n):
        cache.put(f"{i:064x}", {"outputs": [], "n": i, "pad": "x" * 20000})


def test_concurrent_writers_leave_only_whole_entries(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_hammer, args=(str(tmp_path), 20)) for _ in range(4)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    cache = VariantCache(tmp_path, warn=pytest.fail)
    assert all(cache.get(f"{i:064x}")["n"] == i for i in range(20))
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]


def test_the_default_cache_honours_xdg_cache_home(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "shaderkit"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == Path.home() / ".cache" / "shaderkit"


# ---- executors ----------------------------------------------------------------------------------


@pytest.mark.usefixtures("validators")
def test_any_executor_can_validate_and_is_left_running(tmp_path):
    serial = build(RELIEF, MODE3)
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as pool:
        pooled = build(RELIEF, MODE3, executor=pool)
        assert pool.submit(pow, 2, 5).result() == 32  # not shut down by the build
    assert pooled.ok and pooled.stats.validated == serial.stats.validated
    assert manifest(pooled) == manifest(serial)


@pytest.mark.usefixtures("validators")
def test_a_dask_cluster_executor_works_like_a_local_pool():
    distributed = pytest.importorskip("distributed")
    serial = build(TWINS)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        clustered = build(TWINS, executor=client.get_executor())
    assert clustered.ok and clustered.stats.validated == serial.stats.validated
    assert manifest(clustered) == manifest(serial)


# ---- the command --------------------------------------------------------------------------------


@pytest.mark.usefixtures("validators")
def test_the_command_builds_caches_and_reports_json(tmp_path, capsys):
    out, cache = tmp_path / "out", tmp_path / "cache"
    argv = [RELIEF, "-t", "glsl330,wgsl", "-o", str(out), "--cache", str(cache), "--option", "MODE=2,3",
            "--where", "STEPS <= 16 and not SHADOW", "--json"]
    code, stdout, err = run_cli(*argv, capsys=capsys)
    assert code == 0, err
    report = json.loads(stdout)
    assert report["ok"] and report["effects"] == [{"effect": "relief", "variants": 4, "combinations": 16}]
    assert report["stats"]["cache_misses"] == 8
    assert "[" not in err  # no progress bar: --json, and stderr is not a terminal
    m = json.loads((out / "manifest.json").read_text())
    assert [v["id"] for v in m["effects"][0]["variants"]] == [
        "MODE=2,STEPS=8,SHADOW=false", "MODE=2,STEPS=16,SHADOW=false",
        "MODE=3,STEPS=8,SHADOW=false", "MODE=3,STEPS=16,SHADOW=false"]
    assert m["effects"][0]["constraints"][-1] == {"expr": "STEPS <= 16 and not SHADOW", "origin": "--where"}
    code, stdout, _ = run_cli(*argv, capsys=capsys)
    assert json.loads(stdout)["stats"]["cache_hits"] == 8 and json.loads(stdout)["stats"]["compiled"] == 0


@pytest.mark.usefixtures("validators")
def test_the_command_prints_a_summary(tmp_path, capsys):
    code, stdout, _ = run_cli(TWINS, "-t", "wgsl", "-o", str(tmp_path / "o"), "--no-cache", capsys=capsys)
    assert code == 0
    assert "twins: 4 variants (of 4 combinations) for wgsl" in stdout
    assert f"wrote {tmp_path / 'o' / 'manifest.json'}" in stdout


def test_float_options_are_built_and_listed_by_their_written_value(tmp_path, capsys):
    fx = tmp_path / "lod.py"
    fx.write_text("from shaderkit.lang import *\nLOD = option(0.1, choices=[0.1, 0.5])\n"
                  "@fragment\ndef f() -> vec4:\n    return vec4(LOD)\n")
    code, _, err = run_cli(str(fx), "-t", "wgsl", "-o", str(tmp_path / "o"), "--no-cache", "--no-validate",
                           "--option", "LOD=0.1,0.5", capsys=capsys)
    assert code == 0, err
    variants = json.loads((tmp_path / "o" / "manifest.json").read_text())["effects"][0]["variants"]
    assert [v["id"] for v in variants] == ["LOD=0.1", "LOD=0.5"]
    assert [v["options"] for v in variants] == [{"LOD": 0.1}, {"LOD": 0.5}]


def test_two_effects_with_one_name_are_refused(tmp_path, capsys):
    (tmp_path / "a").mkdir()
    shutil.copy(TWINS, tmp_path / "a" / "relief.py")
    code, _, err = run_cli(RELIEF, str(tmp_path / "a" / "relief.py"), "-t", "wgsl", "-o", str(tmp_path / "o"),
                           capsys=capsys)
    assert code == 1 and "E712" in err and not (tmp_path / "o").exists()


def test_the_command_is_listed_in_the_help(capsys):
    with pytest.raises(SystemExit):
        main(["variants", "--help"])
    out = capsys.readouterr().out
    for flag in ("--where", "--target", "-j", "--cache", "--no-cache", "--package", "--json", "-I"):
        assert flag in out


# ---- progress -----------------------------------------------------------------------------------


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_draws_count_rate_and_eta_on_a_terminal():
    term = Terminal()
    p = Progress(stream=term)
    p.start(4)
    p.advance(2)
    assert "2/4" in p.line() and "/s" in p.line() and "ETA" in p.line()
    p.advance(2)
    p.finish()
    assert "4/4" in term.getvalue() and term.getvalue().endswith("\n")


def test_progress_is_silent_when_stderr_is_not_a_terminal():
    quiet = io.StringIO()
    p = Progress(stream=quiet)
    p.start(3)
    p.advance(3)
    p.finish()
    assert quiet.getvalue() == ""
    assert Progress(stream=Terminal(), enabled=False).enabled is False


def test_a_cli_failure_cleans_up_even_when_the_output_folder_is_a_file(tmp_path, capsys):
    blocker = tmp_path / "out"
    blocker.write_text("not a folder")
    code, _, err = run_cli(TWINS, "-t", "wgsl", "-o", str(blocker), "--no-cache", "--no-validate", capsys=capsys)
    assert code == 1 and "is not a folder" in err
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_no_validate_builds_without_validators(tmp_path):
    result = build(TWINS, targets=("glsl330",), validate=False)
    assert result.ok and result.stats.validated == 0
    assert write_build(result, tmp_path / "o").exists()


@pytest.mark.usefixtures("validators")
def test_entries_built_without_validation_are_validated_by_a_validating_run(tmp_path):
    only = [{"FLAVOR": 0, "BRIGHT": False}]
    build(TWINS, only, targets=("wgsl",), validate=False, cache=VariantCache(tmp_path))
    checked = build(TWINS, only, targets=("wgsl",), cache=VariantCache(tmp_path))
    assert checked.stats.validated == 1
    assert build(TWINS, only, targets=("wgsl",), cache=VariantCache(tmp_path)).stats.validated == 0
