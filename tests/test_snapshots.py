"""Golden (snapshot) tests, data-driven as naga's `tests/in` -> `tests/out/<target>`.

Every effect `tests/in/<name>.py` is compiled, as `tests/in/<name>.py` from the checkout root,
to every target, and each output compared with its stored file:

    tests/out/glsl330/<name>.<entry>.<vert|frag>      (gles300 alike; glsl450 adds .comp)
    tests/out/wgsl/<name>.wgsl
    tests/out/numpy/<name>.numpy.py
    tests/out/reflection/<name>.reflect.json

An optional `tests/in/<name>.toml` names the targets (`targets = [...]`, default: all six), the
options of the default build (`options = {...}`) and further builds, each `[variants.<v>]` with its
own `options` (and `targets`), whose outputs are named `<name>-<v>.*`. Modules an input imports
live in `tests/in/modules/` (not inputs themselves).

`SHADERKIT_UPDATE_GOLDEN=1 pytest tests/test_snapshots.py` (or `pytest --update-golden ...`)
rewrites the outputs and deletes the stale ones. Otherwise a differing output fails with a
unified diff, a missing one fails with that hint (nothing is written), and a stored file that
no input makes fails as stale. Every output also passes the real validators: glslangValidator
per stage (and spirv-val for glsl450), naga for WGSL, in one batch; `compile()` for the NumPy
modules; `json.loads` for the reflection.

Paths: the NumPy modules name the file of each function, and the files an effect imports are
found (and named) by absolute path; the checkout's root is cut from them, so the goldens read
`[tests/in/modules/palette.py:10]` wherever the checkout is.
"""

from __future__ import annotations

import contextlib
import difflib
import functools
import json
import os
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import pytest

from shaderkit.backends.common import Emitted
from shaderkit.compiler import compile_source
from shaderkit.diagnostics import ShaderkitError
from shaderkit.emit import GLSL_TARGETS, Output, emit_target
from shaderkit.ir.nodes import Program
from shaderkit.reflect import reflect
from shaderkit.validate import naga

ROOT = Path(__file__).resolve().parent.parent
IN = ROOT / "tests" / "in"
OUT = ROOT / "tests" / "out"
TARGETS = (*GLSL_TARGETS, "wgsl", "numpy", "reflection")
VALIDATED = (*GLSL_TARGETS, "wgsl", "numpy", "reflection")
HINT = "run `SHADERKIT_UPDATE_GOLDEN=1 pytest tests/test_snapshots.py` (or --update-golden) to accept"
MAX_DIFF_LINES = 200

# At import: wgpu's GL adapter would break moderngl in a process that also runs it (ARCHITECTURE.md).
if not os.environ.get("SHADERKIT_WGPU_BACKENDS"):
    naga.configure_backends(["Vulkan"])


# ---------------------------------------------------------------------------------------------
# The inputs


@dataclass(frozen=True)
class Case:
    """One build of one input: `label` names its outputs (`<name>` or `<name>-<variant>`)."""

    name: str
    variant: str | None
    options: dict[str, object] = field(hash=False)
    targets: tuple[str, ...]

    @property
    def label(self) -> str:
        return self.name if self.variant is None else f"{self.name}-{self.variant}"

    @property
    def source(self) -> Path:
        return IN / f"{self.name}.py"


def _targets(spec: object, where: str) -> tuple[str, ...]:
    if spec is None:
        return TARGETS
    if not isinstance(spec, list) or not spec or any(t not in TARGETS for t in spec):
        raise ValueError(f"{where}: `targets` must be a non-empty list of {', '.join(TARGETS)}; got {spec!r}")
    return tuple(t for t in TARGETS if t in spec)


def _options(spec: object, where: str) -> dict[str, object]:
    if spec is None:
        return {}
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: `options` must be a table; got {spec!r}")
    return dict(spec)


def load_cases(folder: Path = IN) -> list[Case]:
    """Every build the inputs in `folder` ask for, in name order. A malformed options file
    raises ValueError naming the file and key (at collection: no test runs half-configured)."""
    for spec_path in sorted(folder.glob("*.toml")):
        if not spec_path.with_suffix(".py").exists():
            raise ValueError(f"{spec_path} has no input {spec_path.with_suffix('.py').name}")
    cases: list[Case] = []
    for src in sorted(folder.glob("*.py")):
        name = src.stem
        if "-" in name or "." in name:
            raise ValueError(f"{src}: an input's name may not hold `-` or `.` (they separate variant and entry)")
        spec_path = src.with_suffix(".toml")
        spec = tomllib.loads(spec_path.read_text(encoding="utf-8")) if spec_path.exists() else {}
        unknown = set(spec) - {"targets", "options", "variants"}
        if unknown:
            raise ValueError(f"{spec_path}: unknown keys {sorted(unknown)} (targets, options, variants)")
        targets = _targets(spec.get("targets"), str(spec_path))
        cases.append(Case(name, None, _options(spec.get("options"), str(spec_path)), targets))
        for variant, vspec in sorted(spec.get("variants", {}).items()):
            where = f"{spec_path} [variants.{variant}]"
            if not isinstance(vspec, dict) or set(vspec) - {"targets", "options"}:
                raise ValueError(f"{where}: a variant is a table of `options` and `targets`")
            if "-" in variant or "." in variant:
                raise ValueError(f"{where}: a variant's name may not hold `-` or `.`")
            cases.append(Case(name, variant, _options(vspec.get("options"), where),
                              _targets(vspec.get("targets", spec.get("targets")), where)))
    return cases


CASES = load_cases()
CASE_TARGETS = [(c, t) for c in CASES for t in c.targets]


def _id(value: object) -> str:
    return value.label if isinstance(value, Case) else str(value)


# ---------------------------------------------------------------------------------------------
# Building the outputs


@dataclass
class Built:
    """A case compiled: its program, or the compiler's refusal."""

    program: Program | None
    error: str | None = None


def _portable(text: str) -> str:
    """Cut the checkout's root (and that of the shaderkit in use, for the bundled library) from
    the absolute paths the NumPy modules name, so the goldens do not depend on where they are."""
    import shaderkit

    for root in {ROOT, Path(shaderkit.__file__).resolve().parent.parent}:
        text = text.replace(f"{root}{os.sep}", "")
    return text


@functools.cache
def build(case: Case) -> Built:
    """The compiler proper (`compile_source`, what `shaderkit.load` and the CLI call before their
    interface-name check, which refuses the reserved uniform names tests/in/kernel.py holds to
    pin the backends' renaming)."""
    # The effect is named by a path relative to the checkout (what the outputs embed); the
    # loader resolves it, and the imports next to it, against the working directory.
    with contextlib.chdir(ROOT):
        try:
            return Built(compile_source(case.source.read_text(encoding="utf-8"),
                                        case.source.relative_to(ROOT).as_posix(), case.options))
        except ShaderkitError as e:
            return Built(None, "\n".join(d.render() for d in e.diagnostics))


def outputs(case: Case, target: str) -> dict[str, tuple[str, Output | None]]:
    """What `case` makes for `target`: stored path (relative to tests/out) -> (text, Output)."""
    built = build(case)
    if built.program is None:
        pytest.fail(f"{case.source.relative_to(ROOT)} {case.options or ''} does not compile:\n{built.error}")
    if target == "reflection":  # as `shaderkit compile` writes it
        return {f"reflection/{case.label}.reflect.json": (json.dumps(reflect(built.program), indent=2) + "\n", None)}
    made: dict[str, tuple[str, Output | None]] = {}
    for o in emit_target(built.program, target):
        if target in GLSL_TARGETS:
            name = f"{case.label}.{o.entry}.{o.filename.rsplit('.', 1)[1]}"
        elif target == "wgsl":
            name = f"{case.label}.wgsl"
        else:
            name = f"{case.label}.numpy.py"
        made[f"{target}/{name}"] = (_portable(o.emitted.text), o)
    return made


def owner(path: Path) -> str:
    """The label a stored output belongs to: its name up to the first dot."""
    return path.name.split(".", 1)[0]


def stored_for(label: str, target: str, out: Path = OUT) -> set[str]:
    folder = out / target
    if not folder.is_dir():
        return set()
    return {f"{target}/{p.name}" for p in folder.iterdir() if owner(p) == label}


# ---------------------------------------------------------------------------------------------
# Comparing (pure: tested below on their own)


def compare(rel: str, text: str, out: Path = OUT) -> str | None:
    """None when `out/rel` holds `text`, else what is wrong (a unified diff when it differs)."""
    path = out / rel
    if not path.exists():
        return f"missing golden file tests/out/{rel}; {HINT}"
    stored = path.read_text(encoding="utf-8")
    if stored == text:
        return None
    diff = list(difflib.unified_diff(stored.splitlines(keepends=True), text.splitlines(keepends=True),
                                     f"tests/out/{rel} (stored)", f"tests/out/{rel} (compiled now)"))
    if len(diff) > MAX_DIFF_LINES:
        diff = [*diff[:MAX_DIFF_LINES], f"... {len(diff) - MAX_DIFF_LINES} more diff lines\n"]
    return f"tests/out/{rel} differs from what the compiler makes now; {HINT}\n" + "".join(diff)


def stale(expected: set[str], out: Path = OUT) -> list[str]:
    """Stored outputs under `out` that no input makes: `expected` are the made paths."""
    found = {f"{d.name}/{p.name}" for d in out.iterdir() if d.is_dir() for p in d.iterdir()} if out.is_dir() else set()
    return sorted(found - expected)


@pytest.fixture(scope="session")
def update_golden(request: pytest.FixtureRequest) -> bool:
    return os.environ.get("SHADERKIT_UPDATE_GOLDEN") == "1" or bool(request.config.getoption("--update-golden"))


# ---------------------------------------------------------------------------------------------
# The snapshot driver


@pytest.mark.parametrize(("case", "target"), CASE_TARGETS, ids=_id)
def test_snapshot(case: Case, target: str, update_golden: bool) -> None:
    made = outputs(case, target)
    assert made, f"{case.label} makes no {target} output (drop the target in {case.name}.toml)"
    extra = sorted(stored_for(case.label, target) - set(made))
    if update_golden:
        for rel, (text, _) in made.items():
            (OUT / rel).parent.mkdir(parents=True, exist_ok=True)
            (OUT / rel).write_text(text, encoding="utf-8")
        for rel in extra:
            (OUT / rel).unlink()
        return
    problems = [p for rel, (text, _) in sorted(made.items()) if (p := compare(rel, text)) is not None]
    problems += [f"stale golden file tests/out/{rel}: {case.label} no longer makes it; {HINT}" for rel in extra]
    if problems:
        pytest.fail("\n\n".join(problems), pytrace=False)


def test_no_stale_outputs(update_golden: bool) -> None:
    """Every stored output is made by some input (an input deleted or renamed leaves none)."""
    expected: set[str] = set()
    for c, t in CASE_TARGETS:
        if build(c).program is not None:
            expected |= set(outputs(c, t))
        else:  # a case that fails to compile fails its own tests; its files are not stale
            expected |= stored_for(c.label, t)
    orphans = stale(expected)
    if update_golden:
        for rel in orphans:
            (OUT / rel).unlink()
        return
    if orphans:
        pytest.fail(f"stale golden files (no input makes them): {orphans}; {HINT}", pytrace=False)


# ---------------------------------------------------------------------------------------------
# Every output through the real validators


def _stored_output(rel: str, made: Output) -> Output:
    """The stored file as an `Output` to validate (the compiled one while it is missing); it
    keeps the compiled source map when it is the compiled text, so errors point at DSL lines."""
    path = OUT / rel
    if not path.exists():
        return made
    text = path.read_text(encoding="utf-8")
    source_map = made.emitted.source_map if text == made.emitted.text else []
    return replace(made, emitted=Emitted(text, source_map))


@functools.cache
def _validation() -> dict[str, list[str]]:
    """Stored path -> validator errors, for every stored GLSL and WGSL output of every case, from
    one `validate_outputs` batch (glslang processes in parallel with naga)."""
    from shaderkit.validate.run import validate_outputs

    items, paths = [], []
    for c, t in CASE_TARGETS:
        if t in (*GLSL_TARGETS, "wgsl") and build(c).program is not None:
            for rel, (_, o) in outputs(c, t).items():
                assert o is not None
                items.append((build(c).program, _stored_output(rel, o)))
                paths.append(rel)
    found = validate_outputs(items)
    return {rel: [f"{d.code} {d.span}: {d.message} {d.notes}" for d in ds if d.severity == "error"]
            for rel, ds in zip(paths, found, strict=True)}


@pytest.mark.parametrize(("case", "target"), [(c, t) for c, t in CASE_TARGETS if t in VALIDATED], ids=_id)
def test_output_is_valid(case: Case, target: str, require_tool) -> None:
    made = outputs(case, target)
    stored = {rel: (OUT / rel).read_text(encoding="utf-8") if (OUT / rel).exists() else text
              for rel, (text, _) in made.items()}
    if target == "numpy":
        for rel, text in stored.items():
            compile(text, rel, "exec")
        return
    if target == "reflection":
        for text in stored.values():
            assert isinstance(json.loads(text), dict)
        return
    if target == "wgsl":
        reason = naga.unavailable_reason()
        if reason is not None:  # as conftest's `missing`: a skip locally, a failure in CI
            if os.environ.get("SHADERKIT_REQUIRE_ALL") == "1":
                pytest.fail(f"required tool unavailable under SHADERKIT_REQUIRE_ALL=1: naga ({reason})")
            pytest.skip(f"naga unavailable: {reason}")
    else:
        require_tool("glslangValidator")
        require_tool("spirv-val")
    results = _validation()
    bad = {rel: results[rel] for rel in made if results[rel]}
    if bad:
        pytest.fail("\n".join(f"tests/out/{rel}: {m}" for rel, ms in bad.items() for m in ms), pytrace=False)


# ---------------------------------------------------------------------------------------------
# The driver's own machinery


def test_compare_reports_missing_differing_and_equal(tmp_path: Path) -> None:
    assert "missing golden file tests/out/wgsl/x.wgsl" in compare("wgsl/x.wgsl", "a\n", tmp_path)
    (tmp_path / "wgsl").mkdir()
    (tmp_path / "wgsl" / "x.wgsl").write_text("a\nb\n")
    assert compare("wgsl/x.wgsl", "a\nb\n", tmp_path) is None
    problem = compare("wgsl/x.wgsl", "a\nc\n", tmp_path)
    assert problem is not None and "-b\n+c\n" in problem and "SHADERKIT_UPDATE_GOLDEN=1" in problem


def test_stale_lists_files_no_input_makes(tmp_path: Path) -> None:
    (tmp_path / "glsl330").mkdir()
    for n in ("a.main.frag", "gone.main.frag"):
        (tmp_path / "glsl330" / n).write_text("")
    assert stale({"glsl330/a.main.frag"}, tmp_path) == ["glsl330/gone.main.frag"]
    assert owner(Path("crt-flat.crt.frag")) == "crt-flat"


def test_options_files_are_read_and_checked(tmp_path: Path) -> None:
    (tmp_path / "fx.py").write_text("")
    (tmp_path / "fx.toml").write_text('targets = ["wgsl"]\n[variants.big]\noptions = { N = 4 }\n')
    a, b = load_cases(tmp_path)
    assert (a.label, a.targets, a.options) == ("fx", ("wgsl",), {})
    assert (b.label, b.targets, b.options) == ("fx-big", ("wgsl",), {"N": 4})
    (tmp_path / "fx.toml").write_text('target = ["wgsl"]\n')
    with pytest.raises(ValueError, match="unknown keys"):
        load_cases(tmp_path)


def test_outputs_name_no_checkout_path() -> None:
    """The NumPy module of an effect with imports names them relative to the checkout."""
    text, _ = outputs(Case("imports", None, {}, TARGETS), "numpy")["numpy/imports.numpy.py"]
    assert str(ROOT) not in text and "[tests/in/modules/palette.py:" in text and "[library/noise.py:" in text
