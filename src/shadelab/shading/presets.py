"""Material presets from published tables.

Colours (ambient, diffuse, specular, shininess) are the classic OpenGL material
table (McReynolds & Blythe, *Advanced Graphics Programming Using OpenGL*, 2005,
table 19.1, reproduced from SGI's sample code); they suit the Lambert, Phong and
Blinn-Phong models and are what a student sees in fixed-function OpenGL.

``f0`` (reflectance at normal incidence, linear) is from measured spectral data:
metals are the mean of the RGB values in Hoffman, *Physics and Math of Shading*
(SIGGRAPH 2015 course; also Real-Time Rendering 4th ed., table 9.2): gold
(1.000, 0.782, 0.344), copper (0.955, 0.638, 0.538), silver (0.972, 0.960,
0.915), brass (0.910, 0.778, 0.423), chromium (0.549, 0.556, 0.554); plastics
are a dielectric of refractive index 1.5: ((n - 1) / (n + 1))^2 = 0.04.

``roughness`` is not a measured value: it is chosen so that each preset looks
like its name under the default light (polished metals 0.2-0.3, plastic 0.35).
"""
from __future__ import annotations

__all__ = ["PRESETS", "PRESET_KEYS", "METAL_PRESETS"]

# The material keys a preset provides; any of them given explicitly wins.
PRESET_KEYS = ("ambient", "diffuse", "specular", "shininess", "roughness", "f0")

PRESETS: dict[str, dict[str, object]] = {
    "gold": dict(ambient=(0.24725, 0.1995, 0.0745), diffuse=(0.75164, 0.60648, 0.22648),
                 specular=(0.628281, 0.555802, 0.366065), shininess=51.2,
                 roughness=0.25, f0=0.709),
    "copper": dict(ambient=(0.19125, 0.0735, 0.0225), diffuse=(0.7038, 0.27048, 0.0828),
                   specular=(0.256777, 0.137622, 0.086014), shininess=12.8,
                   roughness=0.3, f0=0.710),
    "silver": dict(ambient=(0.19225, 0.19225, 0.19225), diffuse=(0.50754, 0.50754, 0.50754),
                   specular=(0.508273, 0.508273, 0.508273), shininess=51.2,
                   roughness=0.2, f0=0.949),
    "brass": dict(ambient=(0.329412, 0.223529, 0.027451), diffuse=(0.780392, 0.568627, 0.113725),
                  specular=(0.992157, 0.941176, 0.807843), shininess=27.897443,
                  roughness=0.3, f0=0.704),
    "chrome": dict(ambient=(0.25, 0.25, 0.25), diffuse=(0.4, 0.4, 0.4),
                   specular=(0.774597, 0.774597, 0.774597), shininess=76.8,
                   roughness=0.15, f0=0.553),
    "plastic_red": dict(ambient=(0.0, 0.0, 0.0), diffuse=(0.5, 0.0, 0.0),
                        specular=(0.7, 0.6, 0.6), shininess=32.0,
                        roughness=0.35, f0=0.04),
    "plastic_white": dict(ambient=(0.0, 0.0, 0.0), diffuse=(0.55, 0.55, 0.55),
                          specular=(0.7, 0.7, 0.7), shininess=32.0,
                          roughness=0.35, f0=0.04),
    "plastic_cyan": dict(ambient=(0.0, 0.1, 0.06), diffuse=(0.0, 0.50980392, 0.50980392),
                         specular=(0.50196078, 0.50196078, 0.50196078), shininess=32.0,
                         roughness=0.35, f0=0.04),
}

# The presets that are conductors: a glTF export gives them metallicFactor 1, the rest 0.
METAL_PRESETS = frozenset({"gold", "copper", "silver", "brass", "chrome"})
