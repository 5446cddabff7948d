# Imported by tests/in/imports.py (not an input itself: only tests/in/*.py are).
from shaderkit.lang import *

GAMMA = 2.2

class Swatch(Struct):
    base: vec3
    weight: float

def tone(s: Swatch, x: float) -> vec3:
    return pow(s.base * x, vec3(1.0 / GAMMA)) * s.weight
