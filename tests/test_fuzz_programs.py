"""Differential fuzzing: random well-typed effects compile, validate and agree on every target.

The programs come from tests/fuzz/generator.py: every type (scalars, vectors, matrices of
float/int/uint/bool), every built-in, swizzles read and written, constructors, `@`, helpers
(defaults, keyword calls, texture and uniform-block parameters), `if/elif/else`, `for`/`while`
with data-dependent `break`/`continue`, early returns, `discard`, options, uniforms and
textures, in vertex, fragment and compute entry points; always inside the domains where every
target defines the result (docs/fuzzing.md). So for every program:

1. it is Python (the language is a subset) and compiles, every variant, for every target;
2. glslangValidator (glsl330, gles300), glslangValidator + spirv-val (glsl450) and naga (WGSL)
   accept every output;
3. NumPy, GL (llvmpipe) and WebGPU (lavapipe) give the same results within the tolerance
   `shaderkit.crossval.family_of` picks.

A failure is shrunk by hypothesis; a real bug becomes a test in tests/regressions/ (xfail,
strict) and its feature goes into `generator.KNOWN_BUGS` until it is fixed. Sizes are for CI
(docs/fuzzing.md gives the counts and times; SHADERKIT_FUZZ_SCALE scales them);
`python -m tests.fuzz` is the long campaign.
"""

from __future__ import annotations

import ast
import os

import pytest
from conftest import REQUIRE_ALL, missing
from fuzz.differential import Runtimes, check_source, compile_all, validate_all
from fuzz.generator import Generated, programs
from hypothesis import HealthCheck, given, settings

from shaderkit.api import load_source

FUZZ = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
                print_blob=True)
# SHADERKIT_FUZZ_SCALE=2 doubles every count below (=0.25 for a quick look); 1 is the CI size
SCALE = float(os.environ.get("SHADERKIT_FUZZ_SCALE", "1"))


def n(count: int) -> int:
    return max(1, round(count * SCALE))


def explain(g: Generated, findings: list) -> str:
    return "\n".join(str(f) for f in findings) + f"\n--- program (options {g.options}) ---\n{g.source}"


@pytest.fixture(scope="module")
def validators() -> None:
    from shaderkit.validate import naga
    from shaderkit.validate.glslang import ToolNotFoundError, find_tool

    Runtimes.start()  # restricts wgpu to Vulkan before naga makes its instance
    for tool in ("glslangValidator", "spirv-val"):
        try:
            find_tool(tool)
        except ToolNotFoundError as exc:
            missing(str(exc))
    reason = naga.unavailable_reason()
    if reason is not None:
        missing(f"naga: {reason}")


@pytest.fixture(scope="module")
def runtimes() -> Runtimes:
    rt = Runtimes.start()
    down = {name: why for name, why in rt.reason.items() if why is not None}
    if REQUIRE_ALL and down:
        pytest.fail(f"runtimes unavailable under SHADERKIT_REQUIRE_ALL=1: {down}")
    if len(rt.available()) < 2:
        missing(f"no runtime to compare NumPy with: {down}")
    return rt


@settings(FUZZ, max_examples=n(1000))
@given(programs())
def test_every_generated_program_is_python_and_compiles_for_every_target(g: Generated) -> None:
    ast.parse(g.source)  # the generator writes the language, which is a subset of Python
    effect, findings = compile_all(g.source, g.options)
    assert not findings, explain(g, findings)


@settings(FUZZ, max_examples=n(40))
@given(programs())
def test_every_variant_of_a_generated_program_compiles(g: Generated) -> None:
    """The program is valid whatever its options are: each combination compiles and emits."""
    base = load_source(g.source, "fuzz.py")
    for values in base.option_space():
        e = base.variant(**values)
        for target in ("glsl330", "glsl450", "gles300", "wgsl", "numpy"):
            e.outputs(target)


@settings(FUZZ, max_examples=n(150))
@given(g=programs())
def test_every_output_of_a_generated_program_passes_its_validator(g: Generated, validators: None) -> None:
    effect, findings = compile_all(g.source, g.options)
    assert effect is not None and not findings, explain(g, findings)
    findings = validate_all(effect)
    assert not findings, explain(g, findings)


@settings(FUZZ, max_examples=n(350))
@given(g=programs())
def test_numpy_gl_and_webgpu_agree_on_generated_programs(g: Generated, runtimes: Runtimes) -> None:
    outcome = check_source(g.source, g.options, validate=False, runtimes=runtimes, timeout=120)
    assert outcome.ok, explain(g, outcome.findings)
    assert outcome.compared


COVERAGE = {
    "loops and jumps": ["for ", "while ", "break", "continue", "return"],
    "branches": ["if ", "elif ", "else:", " if "],
    "entry points": ["@fragment", "@vertex", "@compute", "discard()"],
    "module level": ["option(", "Uniforms", "Texture2D", "def h", "K0"],
    "types": ["mat2(", "mat3(", "mat4(", "ivec", "uvec", "bvec", "uint(", "bool("],
    "operators": [" @ ", " // ", " % ", " ** ", " << ", " >> ", " ^ ", " & ", " | ", "~", " and ", " or ", "not "],
    "assignments": ["+=", "-=", "*=", "//=", "] = ", ": float", ": vec"],
    "transcendental": ["sin(", "cos(", "tan(", "asin(", "acos(", "atan(", "exp", "log", "pow(", "inversesqrt("],
    "smooth": ["sqrt(", "smoothstep(", "mix(", "radians(", "degrees(", "clamp(", "saturate("],
    "exact": ["floor(", "ceil(", "trunc(", "round(", "fract(", "sign(", "step(", "mod(", "min(", "max(", "abs("],
    "geometric": ["normalize(", "reflect(", "refract(", "faceforward(", "cross(", "length(", "distance(", "dot("],
    "matrix": ["determinant(", "transpose(", "[0][", " @ "],
    "textures": ["sample_lod(", "texel_fetch(", "texture_size("],
    "derivatives": ["dpdx(", "dpdy(", "fwidth("],
    "conversions": ["float(", "int(", "vec2(", "ivec2(", "any(", "all("],
}


def test_the_generator_covers_the_language() -> None:
    """A fixed sample of 400 programs uses every category of the language above (a generator
    that silently stopped writing loops or built-ins would make the tests above pass for
    nothing). Single constructs can be rare in 400 programs; `python -m tests.fuzz` prints how
    often each built-in was generated in a long run, and which never were."""
    from hypothesis import seed

    seen: list[str] = []

    @seed(20240601)
    @settings(max_examples=400, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(programs())
    def collect(g: Generated) -> None:
        seen.append(g.source)

    collect()
    text = "\n".join(seen)
    absent = [cat for cat, constructs in COVERAGE.items() if not any(c in text for c in constructs)]
    assert not absent, f"no construct of {absent} in 400 programs"
    found = sum(c in text for cs in COVERAGE.values() for c in cs)
    total = sum(len(cs) for cs in COVERAGE.values())
    assert found >= 0.9 * total, [c for cs in COVERAGE.values() for c in cs if c not in text]


# A hostile path (issue 19, security 1): any text as the effect's path and so its name (`/`
# anywhere, `*/`, quotes, backslashes, separators, surrogates), on random programs. The outputs
# must differ from those for `fuzz.py` only inside comments and string literals, and the NumPy
# module must still be Python (compiled here, never executed).

import re  # noqa: E402

from hypothesis import strategies as st  # noqa: E402

HOSTILE_PATHS = st.text(st.characters(blacklist_categories=(), blacklist_characters="\0"), min_size=1,
                        max_size=30).map(lambda s: f"/tmp/{s}/x{s}.py")


def _outside_comments(text: str) -> str:
    return re.sub(r"//.*", "//", text)


def _python_outside_strings(text: str) -> str:
    tree = ast.parse(text)
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            node.value = ""
    return ast.dump(tree)


@settings(FUZZ, max_examples=n(60))
@given(g=programs(), path=HOSTILE_PATHS)
def test_a_hostile_path_changes_only_comments_and_strings(g: Generated, path: str) -> None:
    plain = load_source(g.source, "fuzz.py", g.options)
    hostile = load_source(g.source, path, g.options)
    for target in ("glsl330", "glsl450", "gles300", "wgsl", "numpy"):
        for a, b in zip(hostile.outputs(target), plain.outputs(target), strict=True):
            assert a.emitted.text.count("\n") == b.emitted.text.count("\n"), (target, path)
            if target == "numpy":
                compile(a.emitted.text, "<hostile>", "exec")
                assert _python_outside_strings(a.emitted.text) == _python_outside_strings(b.emitted.text)
            else:
                assert _outside_comments(a.emitted.text) == _outside_comments(b.emitted.text), (target, path)
