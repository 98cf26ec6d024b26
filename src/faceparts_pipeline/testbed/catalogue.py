"""The seeded catalogue of facial-hair styles: each a named, frozen description placed by the face's landmarks.

A style's mask is a set of polygons on the face chart (:mod:`faceparts_pipeline.testbed.masks`), each corner a
MediaPipe landmark moved by an offset in head sizes (``du`` outward, away from the face's midline; ``dv`` up), minus
hole polygons (the lips a beard leaves bare). Lengths of the grown hair are in millimetres of a typical head
(:data:`HEAD_SIZE_MM` crown to chin) and scale with the avatar's own head size, so a style sits the same on a head
in metres and on a demo head in its own units.
"""

from __future__ import annotations

from dataclasses import dataclass

HEAD_SIZE_MM = 230.0  # crown-to-chin height of a typical adult head: what a style's millimetres are measured against

Anchor = tuple[int, float, float]  # (landmark id, du outward, dv up), offsets in head sizes
Polygon = tuple[Anchor, ...]

# hair colours as RGB in 0..1 (sRGB), with how much each strand's colour may vary
COLOURS: dict[str, tuple[float, float, float]] = {
    "black": (0.045, 0.040, 0.038),
    "brown": (0.26, 0.16, 0.09),
    "blond": (0.74, 0.60, 0.38),
    "grey": (0.80, 0.79, 0.77),  # grey/white: mostly white strands with some dark ones among them
    "red": (0.58, 0.22, 0.08),
}
# the share of dark strands mixed into a colour (grey hair is white and dark hairs side by side)
DARK_STRANDS: dict[str, float] = {"grey": 0.25}

# the face's landmark chains used by the polygons below (MediaPipe's canonical face mesh)
_OVAL_RIGHT = (127, 234, 93, 132, 58, 172, 136, 150, 149, 176, 148)  # subject's right, temple to chin
_OVAL_LEFT = (356, 454, 323, 361, 288, 397, 365, 379, 378, 400, 377)
_CHIN = 152
_UPPER_LIP = (61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291)  # outer contour, right corner to left corner
_LOWER_LIP = (291, 375, 321, 405, 314, 17, 84, 181, 91, 146, 61)


def _lips_hole(grow: float = 0.006) -> Polygon:
    """The lips' outer contour, grown outward by ``grow`` head sizes (a beard leaves the lips bare)."""
    upper = tuple((i, grow, grow) for i in _UPPER_LIP)
    lower = tuple((i, grow, -grow) for i in _LOWER_LIP[1:-1])
    return upper + lower


@dataclass(frozen=True)
class Style:
    """One facial-hair style: which parts it writes where, and how its hair looks."""

    name: str
    kind: str  # "beard", "mustache", "brows", "bald", "clean_shaven"
    parts: tuple[str, ...]  # the labels it writes, one per polygon group in ``regions``
    regions: tuple[tuple[Polygon, ...], ...] = ()  # per part: the polygons its hair covers
    holes: tuple[Polygon, ...] = ()  # polygons left bare inside every region
    clears: tuple[str, ...] = ()  # truth parts made skin first (the head's own hair of this kind)
    colour: str = "black"
    standoff_mm: float = 2.0  # how far the hair stands off the skin
    length_mm: float = 6.0  # strand length along the growth direction
    width_mm: float = 1.2  # strand width across it
    growth: str = "down"  # "down", "mustache" (down and outward), "brow" (outward and up)
    softness: float = 0.006  # edge falloff, head sizes
    edge_noise: float = 0.004  # per-Gaussian noise of the edge, head sizes
    opacity: tuple[float, float] = (0.88, 0.99)
    density: float = 1.0  # share of the Gaussians under the mask that become hair
    allowed: tuple[str, ...] = ("skin",)  # truth parts hair may grow on (besides those it clears)
    skin_mix: float = 0.0  # stubble: how much of the skin's colour shows through
    # where the head's Gaussians are sparse, a strand's length and width (standard deviations) grow to these shares of
    # the gap to its neighbours, so the hair covers the skin between them
    cover: tuple[float, float] = (0.8, 0.3)


def _oval_band(top: float, bottom: float, chain_right: tuple[int, ...], chain_left: tuple[int, ...]) -> Polygon:
    """A band along the face oval from the right chain through the chin to the left chain: ``top`` head sizes
    inward (up / towards the face) and ``bottom`` outward (down the neck)."""
    outer_r = tuple((i, bottom, -bottom) for i in chain_right)
    outer_l = tuple((i, bottom, -bottom) for i in reversed(chain_left))
    inner_l = tuple((i, -top, top) for i in chain_left)
    inner_r = tuple((i, -top, top) for i in reversed(chain_right))
    return outer_r + ((_CHIN, 0.0, -bottom),) + outer_l + inner_l + ((_CHIN, 0.0, top),) + inner_r


# --- beards ---------------------------------------------------------------------------------------------------
_FULL_BEARD: Polygon = (
    (127, -0.004, -0.02),  # right sideburn
    (234, 0.010, 0.0),
    (93, 0.014, 0.0),
    (132, 0.018, -0.01),
    (58, 0.020, -0.03),
    (172, 0.020, -0.05),
    (136, 0.010, -0.07),
    (_CHIN, 0.0, -0.10),  # under the chin, down the throat
    (365, 0.010, -0.07),
    (397, 0.020, -0.05),
    (288, 0.020, -0.03),
    (361, 0.018, -0.01),
    (323, 0.014, 0.0),
    (454, 0.010, 0.0),
    (356, -0.004, -0.02),  # left sideburn
    (352, -0.01, -0.03),  # cheek line down towards the mouth corner
    (425, 0.0, -0.02),
    (410, 0.0, 0.0),
    (164, 0.0, -0.005),  # under the nose
    (186, 0.0, 0.0),
    (205, 0.0, -0.02),
    (123, 0.01, -0.03),
)
_MUSTACHE_ZONE: Polygon = (
    (61, 0.004, 0.004),
    (92, 0.0, 0.0),
    (165, 0.0, 0.0),
    (164, 0.0, -0.003),
    (391, 0.0, 0.0),
    (322, 0.0, 0.0),
    (291, 0.004, 0.004),
    (270, 0.0, 0.006),
    (0, 0.0, 0.006),
    (40, 0.0, 0.006),
)
_GOATEE_SHORT: Polygon = (
    (61, 0.006, -0.004),
    (57, 0.006, -0.01),
    (194, 0.0, -0.02),
    (176, 0.0, -0.005),
    (_CHIN, 0.0, -0.03),
    (400, 0.0, -0.005),
    (418, 0.0, -0.02),
    (287, 0.006, -0.01),
    (291, 0.006, -0.004),
    (17, 0.0, -0.006),
)
_GOATEE_LONG: Polygon = (
    (61, 0.006, -0.004),
    (57, 0.006, -0.01),
    (194, 0.0, -0.02),
    (176, 0.0, -0.02),
    (148, 0.0, -0.10),
    (_CHIN, 0.0, -0.22),  # hangs down over the throat to the collar
    (377, 0.0, -0.10),
    (400, 0.0, -0.02),
    (418, 0.0, -0.02),
    (287, 0.006, -0.01),
    (291, 0.006, -0.004),
    (17, 0.0, -0.006),
)
_SOUL_PATCH: Polygon = (
    (84, 0.0, -0.004),
    (17, 0.0, -0.004),
    (314, 0.0, -0.004),
    (421, 0.0, -0.012),
    (200, 0.0, -0.016),
    (201, 0.0, -0.012),
)

# --- mustaches ------------------------------------------------------------------------------------------------
_PENCIL: Polygon = (
    (61, -0.004, 0.006),
    (40, 0.0, 0.006),
    (0, 0.0, 0.006),
    (270, 0.0, 0.006),
    (291, -0.004, 0.006),
    (270, 0.0, 0.016),
    (0, 0.0, 0.016),
    (40, 0.0, 0.016),
)
_CHEVRON: Polygon = (
    (61, 0.006, 0.0),
    (92, 0.0, 0.0),
    (165, 0.0, 0.0),
    (164, 0.0, -0.002),
    (391, 0.0, 0.0),
    (322, 0.0, 0.0),
    (291, 0.006, 0.0),
    (270, 0.0, 0.004),
    (0, 0.0, 0.004),
    (40, 0.0, 0.004),
)


def _bar(corner: int, out: float, inner: float, top: float, bottom: float) -> Polygon:
    """A vertical bar at a mouth corner: ``out`` head sizes outward and ``inner`` inward of it, from ``top`` above
    the corner down to ``bottom`` below it."""
    return ((corner, out, top), (corner, -inner, top), (corner, -inner, -bottom), (corner, out, -bottom))


# a chevron over the lip and, past each mouth corner, a bar drooping down to the jaw line
_HORSESHOE: tuple[Polygon, ...] = (_CHEVRON, _bar(61, 0.024, 0.008, 0.004, 0.09), _bar(291, 0.024, 0.008, 0.004, 0.09))


def _handlebar_tip(corner: int) -> Polygon:
    """A handlebar's end: out past the mouth corner, then curling up onto the cheek."""
    return (
        (corner, -0.004, 0.006),
        (corner, 0.03, 0.014),
        (corner, 0.048, 0.04),
        (corner, 0.064, 0.036),
        (corner, 0.05, 0.004),
        (corner, -0.004, -0.004),
    )


_HANDLEBAR: tuple[Polygon, ...] = (_CHEVRON, _handlebar_tip(61), _handlebar_tip(291))

# --- eyebrows -------------------------------------------------------------------------------------------------
_R_UPPER, _R_LOWER = (70, 63, 105, 66, 107), (46, 53, 52, 65, 55)  # outer to inner
_L_UPPER, _L_LOWER = (300, 293, 334, 296, 336), (276, 283, 282, 295, 285)


def _brow(upper: tuple[int, ...], lower: tuple[int, ...], up: float, down: float, out: float, inner: float) -> Polygon:
    """A brow from MediaPipe's upper and lower brow contours, grown ``up`` / ``down`` head sizes, its tail ``out``
    towards the temple and its head ``inner`` towards the midline (negative: towards it)."""
    tail = ((upper[0], out, up * 0.5), (lower[0], out, -down * 0.5))
    top = tuple((i, 0.0, up) for i in upper)
    bottom = tuple((i, 0.0, -down) for i in reversed(lower))
    head = ((upper[-1], -inner, up * 0.5), (lower[-1], -inner, -down * 0.5))
    return top + head[:1] + head[1:] + bottom + tail[1:] + tail[:1]


def _brows(up: float, down: float, out: float, inner: float) -> tuple[tuple[Polygon, ...], tuple[Polygon, ...]]:
    return ((_brow(_L_UPPER, _L_LOWER, up, down, out, inner),), (_brow(_R_UPPER, _R_LOWER, up, down, out, inner),))


_JOINED_BRIDGE: Polygon = (
    (336, 0.0, 0.008),
    (9, 0.0, 0.006),
    (107, 0.0, 0.008),
    (55, 0.0, -0.006),
    (8, 0.0, 0.0),
    (285, 0.0, -0.006),
)


def _joined() -> tuple[tuple[Polygon, ...], tuple[Polygon, ...]]:
    """Thick brows and the bridge between them over the nose (each brow takes its own side of the bridge)."""
    left, right = _brows(0.008, 0.004, 0.006, 0.010)
    return (left + (_JOINED_BRIDGE,), right + (_JOINED_BRIDGE,))


_BROW_LOOK = {
    "growth": "brow",
    "clears": ("left_eyebrow", "right_eyebrow"),
    "standoff_mm": 1.2,
    "length_mm": 5.5,
    "width_mm": 1.8,
}
_BEARD_LOOK = {"clears": ("beard", "mustache"), "growth": "down", "width_mm": 1.7}
_MUSTACHE_LOOK = {"clears": ("beard", "mustache"), "growth": "mustache", "standoff_mm": 1.8, "length_mm": 6.0, "width_mm": 1.6}

STYLES: dict[str, Style] = {
    s.name: s
    for s in (
        Style(
            "full_beard",
            "beard",
            ("mustache", "beard"),
            ((_MUSTACHE_ZONE,), (_FULL_BEARD,)),
            (_lips_hole(),),
            **_BEARD_LOOK,
            standoff_mm=3.0,
            length_mm=7.0,
        ),
        Style(
            "goatee_short",
            "beard",
            ("beard",),
            ((_GOATEE_SHORT,),),
            (_lips_hole(),),
            **_BEARD_LOOK,
            standoff_mm=2.5,
            length_mm=5.0,
        ),
        Style(
            "goatee_long",
            "beard",
            ("beard",),
            ((_GOATEE_LONG,),),
            (_lips_hole(),),
            **_BEARD_LOOK,
            standoff_mm=3.5,
            length_mm=9.0,
            allowed=("skin", "clothing"),
        ),
        Style(
            "chin_strap",
            "beard",
            ("beard",),
            ((_oval_band(0.03, 0.03, _OVAL_RIGHT[1:], _OVAL_LEFT[1:]),),),
            **_BEARD_LOOK,
            standoff_mm=2.0,
            length_mm=4.0,
        ),
        Style(
            "soul_patch",
            "beard",
            ("beard",),
            ((_SOUL_PATCH,),),
            (_lips_hole(0.003),),
            **_BEARD_LOOK,
            standoff_mm=2.0,
            length_mm=4.0,
        ),
        Style(
            "stubble",
            "beard",
            ("mustache", "beard"),
            ((_MUSTACHE_ZONE,), (_FULL_BEARD,)),
            (_lips_hole(),),
            **{**_BEARD_LOOK, "width_mm": 0.8},
            standoff_mm=0.3,
            length_mm=1.2,
            opacity=(0.3, 0.55),
            skin_mix=0.45,
            softness=0.004,
            cover=(0.4, 0.4),  # a shadow of short hairs, not strands
        ),
        Style("pencil_mustache", "mustache", ("mustache",), ((_PENCIL,),), **_MUSTACHE_LOOK, softness=0.003, edge_noise=0.002),
        Style("chevron_mustache", "mustache", ("mustache",), ((_CHEVRON,),), **_MUSTACHE_LOOK),
        Style("horseshoe_mustache", "mustache", ("mustache",), (_HORSESHOE,), (_lips_hole(0.004),), **_MUSTACHE_LOOK),
        Style("handlebar_mustache", "mustache", ("mustache",), (_HANDLEBAR,), **_MUSTACHE_LOOK),
        Style(
            "thin_brows",
            "brows",
            ("left_eyebrow", "right_eyebrow"),
            _brows(-0.004, -0.006, -0.01, -0.004),
            **{**_BROW_LOOK, "width_mm": 1.0},
            cover=(0.8, 0.15),
            softness=0.003,
            edge_noise=0.002,
        ),
        Style("thick_brows", "brows", ("left_eyebrow", "right_eyebrow"), _brows(0.010, 0.006, 0.008, 0.004), **_BROW_LOOK),
        Style(
            "bushy_brows",
            "brows",
            ("left_eyebrow", "right_eyebrow"),
            _brows(0.016, 0.010, 0.012, 0.006),
            **{**_BROW_LOOK, "standoff_mm": 2.5, "length_mm": 7.0, "width_mm": 2.0},
            edge_noise=0.007,
        ),
        Style("joined_brows", "brows", ("left_eyebrow", "right_eyebrow"), _joined(), **_BROW_LOOK),
        Style("bald", "bald", ("skin",), clears=("hair",)),
        Style("clean_shaven", "clean_shaven", ("skin",), clears=("beard", "mustache")),
    )
}


def variant_name(head: str, style: str | tuple[Style, ...], colour: str | None) -> str:
    """The avatar id of a variant: ``<head>__<style>`` or ``<head>__<style>_<colour>``; several styles are joined by
    ``-`` (Kedro's names allow no ``+``)."""
    if not isinstance(style, str):
        style = "-".join(s.name for s in style)
    return f"{head}__{style}" + (f"_{colour}" if colour else "")


def parse_variant(spec: str) -> tuple[tuple[Style, ...], str | None]:
    """A ``style``, ``style/colour`` or ``style+style+.../colour`` entry of the ``testbed.variants`` parameter ->
    (its styles, the colour or None). Styles joined by ``+`` grow on one head, e.g. the issue's third head,
    ``goatee_long+horseshoe_mustache+thick_brows``."""
    names, _, colour = str(spec).partition("/")
    styles = []
    for name in names.split("+"):
        if name not in STYLES:
            raise ValueError(
                f"parameters 'testbed.variants': unknown style {name!r} in {spec!r}; expected one of {sorted(STYLES)}"
            )
        styles.append(STYLES[name])
    if colour and colour not in COLOURS:
        raise ValueError(
            f"parameters 'testbed.variants': unknown colour {colour!r} in {spec!r}; expected one of {sorted(COLOURS)}"
        )
    if colour and all(style.kind in ("bald", "clean_shaven") for style in styles):
        raise ValueError(f"parameters 'testbed.variants': {names!r} grows no hair, so it takes no colour ({spec!r})")
    return tuple(styles), colour or None
