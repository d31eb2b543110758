"""Time Machine's aging surfaces: materials whose layers are chosen per
texel by one declared input, ``age`` in years (driven by a timeline or the
command line), through reveal maps (when a texel changes) and velocity maps
(how fast), then lit once. Their shading code is in
``shaders/surfaces/aging_*.glsl`` on ``shaders/aging/``."""

from __future__ import annotations

from ..lookup import lacquer
from ..lookup.faux_brdf import SHADER_LOBES
from ..params import Param, TextureSlot
from .registry import register_surface
from .surface import Surface

#: The one animated input every aging surface shares.
AGE = Param("age", "float", 0.0, unit="years", range=(0.0, 200.0), doc="how old the surface is")
#: The highlight's table every aging surface may read in place of pow() (lookup.specular_table).
SPECULAR_TABLE = TextureSlot("specular_table", "2d", "linear", table=True,
                             doc="r: (N.H)^b over (b (1 - N.H), log2 b) (lookup.specular_table); without it, pow()")


def _lafortune_params() -> tuple[Param, ...]:
    """The paint's Lafortune model (lookup.LafortuneModel.params), computed when it has no faux-BRDF table;
    the defaults are lookup.lacquer()'s."""
    defaults = lacquer().params()
    declared = [Param("brdf_diffuse", "color3", defaults["brdf_diffuse"], range=(0.0, 1.0),
                      doc="the model's diffuse albedo")]
    for k in range(1, SHADER_LOBES + 1):
        declared += [
            Param(f"lobe_{k}_rho", "color3", defaults[f"lobe_{k}_rho"], range=(0.0, 1e3),
                  doc=f"lobe {k}'s reflectance rho"),
            Param(f"lobe_{k}_cxy", "color3", defaults[f"lobe_{k}_cxy"], range=(-1e3, 1e3),
                  doc=f"lobe {k}'s weight of the directions' tangential product (-1 or so: forward)"),
            Param(f"lobe_{k}_cz", "color3", defaults[f"lobe_{k}_cz"], range=(-1e3, 1e3),
                  doc=f"lobe {k}'s weight of their normal product"),
            Param(f"lobe_{k}_exponent", "color3", defaults[f"lobe_{k}_exponent"], range=(0.0, 4096.0),
                  doc=f"lobe {k}'s exponent n")]
    return tuple(declared)


AGING_WOOD = register_surface(Surface(
    "aging_wood", "surfaces/aging_wood.glsl",
    doc="Time Machine's wood: a grain-coloured layer fading with the years (a velocity map) and cracks "
        "revealed over time (a reveal map) as a darkening and a bump; the layer chosen first, lit once.",
    params=(
        AGE,
        Param("color", "color3", (0.55, 0.36, 0.2), range=(0.0, 1.0), per_instance=True,
              doc="the new wood's albedo, linear RGB; multiplies the grain map"),
        Param("faded_color", "color3", (0.45, 0.43, 0.4), range=(0.0, 1.0),
              doc="the sun-bleached wood's albedo, over the grain's greyed pattern"),
        Param("fade_rate", "float", 0.03, unit="1/years", range=(0.0, 10.0),
              doc="how fast the wood fades, per year; multiplies the fade map"),
        Param("specular", "color3", (0.06, 0.05, 0.04), range=(0.0, 1.0), doc="the new wood's Ks"),
        Param("shininess", "float", 24.0, range=(1.0, 4096.0), doc="the new wood's Blinn-Phong exponent b"),
        Param("crack_darkening", "float", 0.7, range=(0.0, 1.0), doc="how much a crack darkens at its deepest"),
        Param("crack_bump", "float", 0.002, range=(0.0, 1.0),
              doc="a crack's depth in texture-coordinate units (its profile's 1), bending the normal"),
    ),
    textures=(TextureSlot("grain_map", "2d", "srgb", doc="rgb: the grain's colour"),
              TextureSlot("fade_map", "2d", "linear", doc="r: the fading's velocity (a share of fade_rate)"),
              TextureSlot("crack_map", "2d", "linear",
                          doc="r: a texel's crack reveal time over 60 years; g: the crack's depth profile"),
              SPECULAR_TABLE),
    base_color="color", base_color_map="grain_map",
))

AGING_PAINT = register_surface(Surface(
    "aging_paint", "surfaces/aging_paint.glsl",
    doc="Time Machine's paint: a colour-shifting lacquer from a faux-BRDF table, bleached by oxidation (a velocity "
        "map), bubbling (a dynamic bump growing with age) and rusting (revealed, deepening from light to deep "
        "rust by the rust interpolation, computed or from its table); paint or rust chosen first, lit once.",
    params=(
        AGE,
        Param("paint_color", "color3", (1.0, 1.0, 1.0), range=(0.0, 1.0), per_instance=True,
              doc="tints the lacquer's colour; multiplies the paint colour map"),
        Param("lacquer_albedo", "color3", (0.28, 0.05, 0.1), range=(0.0, 1.0),
              doc="the lacquer's diffuse albedo, for the ambient light (the table holds the direct light's)"),
        Param("brdf_range", "color3", (1.0, 1.0, 1.0), range=(0.0, 1e3),
              doc="what the faux-BRDF table's 8-bit 1 stands for (its BakedTable's value_range high)"),
        Param("brdf_shininess", "float", 60.0, range=(0.0, 4096.0),
              doc="s of the factored-out intensity floor + (1 - floor) (N.H)^s the table was divided by"),
        Param("brdf_floor", "float", 0.05, range=(0.0, 1.0), doc="the factored-out intensity's floor"),
        *_lafortune_params(),
        Param("bleach_color", "color3", (0.6, 0.52, 0.52), range=(0.0, 1.0),
              doc="the albedo oxidation bleaches the paint to"),
        Param("bleach_rate", "float", 0.015, unit="1/years", range=(0.0, 10.0),
              doc="how fast it bleaches, per year; multiplies the oxidation map"),
        Param("bubble_scale", "float", 0.0005, range=(0.0, 1.0),
              doc="the bubbles' height per unit of height x growth x year, in texture-coordinate units"),
        Param("light_rust_color", "color3", (0.5, 0.25, 0.1), range=(0.0, 1.0), doc="new rust's albedo"),
        Param("deep_rust_color", "color3", (0.22, 0.08, 0.03), range=(0.0, 1.0), doc="deep rust's albedo"),
        Param("rust_specular", "color3", (0.02, 0.015, 0.01), range=(0.0, 1.0), doc="rust's Ks"),
        Param("rust_shininess", "float", 6.0, range=(1.0, 4096.0), doc="rust's Blinn-Phong exponent b"),
        Param("rust_coordinates", "vec4", (1.0, 0.0, 1.0, 0.0), range=(-1e6, 1e6),
              doc="the rust table's texture coordinates, (scale, bias) of each variable (BakedTable.coordinates)"),
        Param("rust_range", "vec2", (0.0, 1.0), range=(-1e6, 1e6), doc="the rust table's 8-bit decode range"),
        Param("rust_grain_edge", "float", 2.5, unit="years", range=(0.0, 60.0),
              doc="how far the rust grain map's g moves a texel's reveal time, either way (ragged edges)"),
        Param("rust_grain_depth", "float", 0.6, range=(0.0, 4.0),
              doc="how far its g moves the rust towards deep rust or back (flecks)"),
        Param("rust_grain_bump", "float", 0.001, unit="m", range=(0.0, 1.0),
              doc="the height its b stands for at 1 (pits and flakes bend the rust's normal)"),
    ),
    textures=(TextureSlot("paint_brdf_map", "2d", "linear", table=True,
                          doc="rgb: the faux BRDF over (N.L, N.H) (lookup.faux_brdf); without it, the "
                                  "Lafortune model it came from, computed"),
              TextureSlot("paint_color_map", "2d", "srgb", doc="rgb: tints the lacquer"),
              TextureSlot("oxidation_map", "2d", "linear", doc="r: the bleaching's velocity (a share of bleach_rate)"),
              TextureSlot("bubble_map", "2d", "linear", doc="r: bubble height; a: its growth per year"),
              TextureSlot("bubble_surround", "2d", "linear", table=True,
                          doc="rgba: the left, right, lower and upper neighbours' height x growth "
                              "(lookup.surround_map), one fetch for the bubbles' slopes; without it, four"),
              TextureSlot("rust_map", "2d", "linear", doc="r: light rust's reveal time, g: deep rust's, over 60 years"),
              TextureSlot("rust_table", "2d", "linear", table=True,
                          doc="r: the rust interpolation baked (lookup.rust_table); without it, computed"),
              TextureSlot("rust_grain_map", "2d", "linear",
                          doc="the rust's fine grain (geometry.textures.rust_grain): r: its albedo x 2 (0.5: as "
                              "is), g: a shift of its reveal time and depth (0.5: none), b: its height (of "
                              "rust_grain_bump), which bends the rust's normal by its screen-space slope"),
              SPECULAR_TABLE),
    base_color="paint_color", base_color_map="paint_color_map",
))

AGING_CHROME = register_surface(Surface(
    "aging_chrome", "surfaces/aging_chrome.glsl",
    doc="Time Machine's chrome: reflections of a new and an old (blurred) environment blended by age, dust "
        "fading them (a velocity map), rust revealed with the bumps and scratches that bend the reflection; the "
        "layer chosen first, lit once.",
    params=(
        AGE,
        Param("chrome_color", "color3", (0.9, 0.9, 0.92), range=(0.0, 1.0), doc="the chrome's reflectance"),
        Param("chrome_shininess", "float", 400.0, range=(1.0, 4096.0), doc="the lights' highlight exponent b"),
        Param("old_reflection_age", "float", 40.0, unit="years", range=(0.01, 1e3),
              doc="the age at which the old environment has replaced the new in the reflection"),
        Param("dust_color", "color3", (0.35, 0.33, 0.3), range=(0.0, 1.0), doc="the dust's albedo"),
        Param("dust_rate", "float", 0.02, unit="1/years", range=(0.0, 10.0),
              doc="how fast dust dims the reflection, per year; multiplies the dust map"),
        Param("rust_color", "color3", (0.42, 0.2, 0.08), range=(0.0, 1.0), doc="the rust's albedo"),
        Param("rust_specular", "color3", (0.02, 0.015, 0.01), range=(0.0, 1.0), doc="the rust's Ks"),
        Param("rust_shininess", "float", 6.0, range=(1.0, 4096.0), doc="the rust's exponent b"),
        Param("bump_scale", "float", 0.002, range=(0.0, 1.0),
              doc="the damage's height in texture-coordinate units (its profile's 1)"),
    ),
    textures=(TextureSlot("new_environment", "cube", "linear", doc="the new chrome's reflection, linear radiance"),
              TextureSlot("old_environment", "cube", "linear", doc="the old chrome's, blurred"),
              TextureSlot("dust_map", "2d", "linear", doc="r: the dust's velocity (a share of dust_rate)"),
              TextureSlot("rust_map", "2d", "linear",
                          doc="r: a texel's rust reveal time over 60 years; g: the damage's height profile"),
              SPECULAR_TABLE),
    base_color="chrome_color",
))

AGING_GLASS = register_surface(Surface(
    "aging_glass", "surfaces/aging_glass.glsl",
    doc="Time Machine's headlight glass: the lamp behind it (an interior cube) scattered more and milked as the "
        "lens fogs with the years (a velocity map), its highlight lost; what is around it reflected (a "
        "surroundings cube, by Schlick's Fresnel), blurred and dimmed by the fog too; lit once.",
    params=(
        AGE,
        Param("interior_tint", "color3", (1.0, 1.0, 1.0), range=(0.0, 1e3),
              doc="multiplies the interior cube's radiance (the lamp seen through a clear lens)"),
        Param("glass_specular", "color3", (0.04, 0.04, 0.04), range=(0.0, 1.0), doc="the clear lens's Ks"),
        Param("glass_shininess", "float", 800.0, range=(1.0, 4096.0), doc="the clear lens's exponent b"),
        Param("fog_color", "color3", (0.62, 0.6, 0.55), range=(0.0, 1.0), doc="the fogged lens's albedo"),
        Param("fog_rate", "float", 0.02, unit="1/years", range=(0.0, 10.0),
              doc="how fast the lens fogs, per year; multiplies the fog map"),
        Param("fog_blur", "float", 6.0, range=(0.0, 16.0),
              doc="how many mip levels of the interior a fully fogged lens scatters it over"),
    ),
    textures=(TextureSlot("interior", "cube", "linear", doc="what is behind the lens, linear radiance"),
              TextureSlot("surroundings", "cube", "linear",
                          doc="what the glass reflects, linear radiance (weighted by Schlick's Fresnel of "
                              "glass_specular; what comes through gives way to it)"),
              TextureSlot("fog_map", "2d", "linear", doc="r: the fogging's velocity (a share of fog_rate)"),
              SPECULAR_TABLE),
    base_color="fog_color",
))
