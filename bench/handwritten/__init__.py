"""Hand-written vectorised NumPy versions of library kernels, the baselines of `bench/bench_numpy.py`.

They import NumPy and `shaderkit.runtime.textures.mip_chain` only (never the generated code's
runtime, `shaderkit.runtime.npshader`): `pom.py` (library/parallax.py, `parallax_fs`, METHOD=2,
LAYERS=32), `crt.py` (library/crt.py, `crt_fs`, MASK=2, CURVED=True); `scenes.py` builds the
inputs both the generated module and the baselines run on. `proposals.py` is different: it
prototypes runtime/backend changes (docs/numpy.md) by patching npshader in its own process.
"""
