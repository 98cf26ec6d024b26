"""Facial-hair parts that follow the hair: a zone seeds a part, the part's look says where it ends."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline.parameters import from_mapping
from faceparts_pipeline.segment.hair_parts import (
    HairSettings,
    extend_parts,
    lab,
    reach_graph,
    seen_colour,
    tails_to_mustache,
    unlike_skin,
)
from faceparts_pipeline.segment.region_split import SplitSettings, split_parts
from faceparts_pipeline.segment.surface import face_adjacency

SKIN_RGB = (0.85, 0.68, 0.58)
HAIR_RGB = (0.12, 0.08, 0.06)
LIPS_RGB = (0.75, 0.40, 0.40)


def _face(droop: bool = True, shaved: bool = False):
    """A flat 'face' on a 1 mm grid: a nose / cheek skin patch, lips, and a mustache whose zone is a strip above the
    lips; the mustache droops on below the strip past the mouth corners (into the beard zone) when ``droop``."""
    xs, ys = np.meshgrid(np.arange(60) * 1e-3, np.arange(60) * 1e-3)
    positions = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    x, y = xs.ravel() * 1e3, ys.ravel() * 1e3
    regions = np.full(len(positions), "skin", dtype=object)
    regions[y >= 40] = "nose"
    regions[(y >= 30) & (y < 36) & (x >= 15) & (x < 45)] = "mustache_zone"
    regions[(y >= 24) & (y < 30) & (x >= 20) & (x < 40)] = "lips"
    regions[y < 24] = "beard_zone"
    colours = np.tile(SKIN_RGB, (len(positions), 1))
    colours[regions == "lips"] = LIPS_RGB
    mustache = (regions == "mustache_zone") & (y < 34)
    if droop:  # the tails run down beside the lips, out of the zone, to y = 14
        mustache |= (y >= 14) & (y < 34) & (((x >= 15) & (x < 19)) | ((x >= 41) & (x < 45)))
    if not shaved:
        colours[mustache] = HAIR_RGB
    rng = np.random.default_rng(0)
    colours = np.clip(colours + rng.normal(0, 0.01, colours.shape), 0, 1)
    return positions, colours, regions, mustache


def _zone_cut(regions, colours):
    """What the zone split makes: the mustache zone's dark Gaussians as one segment (channel 1), lips (channel 2)."""
    channels = np.zeros(len(regions), dtype=np.int32)
    clusters = np.zeros(len(regions), dtype=np.int32)
    dark = colours.mean(axis=1) < 0.4
    channels[(regions == "mustache_zone") & dark] = 1
    channels[regions == "lips"] = 2
    return channels, clusters, {"mustache": (1, 0), "lips": (2, 0)}


def test_a_mustache_that_droops_out_of_its_zone_stays_one_part_and_leaves_the_lips_alone():
    positions, colours, regions, truth = _face(droop=True)
    channels, clusters, named = _zone_cut(regions, colours)
    cut = (channels == 1) & (clusters == 0)
    assert cut.sum() < 0.7 * truth.sum()  # the zone alone cuts the tails off
    out_channels, out_clusters, unlike = extend_parts(
        channels, clusters, named, positions, colours, np.ones(len(positions)), None, regions
    )
    mustache = (out_channels == 1) & (out_clusters == 0)
    assert not unlike
    assert (mustache == truth).all(), f"{int((mustache & ~truth).sum())} too many, {int((truth & ~mustache).sum())} missing"
    assert ((out_channels == 2) == (regions == "lips")).all()  # lips stay lips


def test_a_full_beards_cheeks_stay_beard_beside_the_mustache_ends():
    positions, colours, regions, _ = _face(droop=False, shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    cheeks = (y >= 24) & (y < 36) & ((x < 15) | (x >= 45))  # the beard runs up the cheeks, touching the mustache's ends
    regions[cheeks] = np.where(x[cheeks] < 15, "right_cheek", "left_cheek")
    beard = (regions == "beard_zone") | cheeks
    mustache = (regions == "mustache_zone") & (y < 34)
    colours[beard | mustache] = HAIR_RGB
    channels, clusters, named = _zone_cut(regions, colours)
    channels[(regions == "beard_zone") & beard] = 3
    named["beard"] = (3, 0)
    out_channels, _, _ = extend_parts(channels, clusters, named, positions, colours, np.ones(len(regions)), None, regions)
    # all beard: the cheeks are a beard's where one reaches them (by the parts' sizes alone 0.87, what touched the
    # mustache's ends went with it; by plain distance 0.64)
    assert (out_channels[cheeks] == 3).all()
    assert (out_channels[mustache] == 1).all()


def test_a_clean_shaven_lip_and_faint_shading_name_no_mustache():
    positions, colours, regions, _ = _face(shaved=True)
    shade = (regions == "mustache_zone") & (np.arange(len(regions)) % 3 == 0)
    colours[shade] = HAIR_RGB  # dark but faint (seen at 0.1): shading, not hair
    seen = np.where(shade, 0.1, 1.0)
    channels, clusters, named = _zone_cut(regions, colours)
    out_channels, _, unlike = extend_parts(channels, clusters, named, positions, colours, seen, None, regions)
    assert unlike == {"mustache"}
    assert (out_channels == channels).all()  # nothing grew


def test_a_bald_clean_shaven_head_grows_nothing_and_its_skin_coloured_hair_is_no_hair():
    positions, colours, regions, _ = _face(shaved=True)
    regions[regions == "skin"] = "scalp"  # a bald scalp, skin-coloured, made the hair segment (channel 3)
    channels, clusters = np.where(regions == "scalp", 3, 0).astype(np.int32), np.zeros(len(regions), dtype=np.int32)
    named = {"hair": (3, 0), "lips": (0, 0)}  # no beard or mustache was seeded
    out_channels, _, unlike = extend_parts(channels, clusters, named, positions, colours, np.ones(len(regions)), None, regions)
    assert unlike == {"hair"} and (out_channels == channels).all()


def test_lips_that_no_view_mostly_shows_still_look_like_lips_and_are_no_hair():
    # demo_04: no view shows 47% of its lips' Gaussians; shown over the skin at their seen opacity they look like skin,
    # and a median over all of them took the lips' look for the skin's, so that the lips a view shows looked unlike it
    regions = np.array(["nose"] * 100 + ["lips"] * 100, dtype=object)
    colours = np.array([SKIN_RGB] * 100 + [LIPS_RGB] * 100)
    hidden = np.arange(200) >= 140  # 60 of the lips' 100, behind the 40 a view shows
    seen = np.where(hidden, 0.02, 1.0)
    shown_lips = ~hidden & (regions == "lips")
    contrast = HairSettings().contrast
    assert unlike_skin(colours, seen, regions, contrast)[shown_lips].all()  # judged by the hidden ones, "hair"
    assert not unlike_skin(colours, seen, regions, contrast, visible=~hidden)[shown_lips].any()


def test_a_seed_of_one_gaussian_joins_nothing():
    # a tiny test-bed head's horseshoe seeded its beard with a single Gaussian: the reach graph must still be built
    positions = np.random.default_rng(0).normal(size=(20, 3))
    graph = reach_graph(positions, np.array([7]), neighbours=6, cap=10.0)
    assert graph.shape == (1, 1) and graph.nnz == 0
    assert reach_graph(positions, np.arange(20), neighbours=6, cap=10.0).nnz >= 20 * 6


def test_looks_are_compared_as_shown_over_the_skin():
    skin = lab(np.array([SKIN_RGB]))[0]
    shown = seen_colour(np.array([HAIR_RGB, HAIR_RGB]), np.array([1.0, 0.0]), skin)
    assert np.linalg.norm(shown[0] - skin) > 40 and np.allclose(shown[1], skin)


def test_grow_settings_name_the_parameter_and_what_was_expected():
    def grow(block: dict) -> HairSettings:
        return from_mapping(HairSettings, block, "parameters_segment.yml", "segment.split.grow")

    assert grow({}) == HairSettings() and not grow({"enabled": False}).enabled
    assert grow({"enabled": True, "contrast": 12}) == HairSettings(contrast=12.0)
    with pytest.raises(ValueError, match=r"parameters_segment.yml: segment.split.grow.contrast: expected a number > 0, got -1"):
        grow({"enabled": True, "contrast": -1})
    with pytest.raises(ValueError, match=r"segment.split.grow: expected keys among enabled, contrast, .*got \['radius'\]"):
        grow({"enabled": True, "radius": 3})


def test_a_blond_beard_lighter_than_the_skin_seeds_the_beard_where_the_darker_rule_took_none():
    # a chin: nose and forehead skin, a blond beard (lighter and yellower than the skin), a pale chin, and lips
    regions = np.array(["nose"] * 30 + ["forehead"] * 30 + ["beard_zone"] * 40 + ["lips"] * 20, dtype=object)
    skin, blond, lips = (0.80, 0.62, 0.52), (0.92, 0.80, 0.45), (0.75, 0.35, 0.35)
    colours = np.array([skin] * 60 + [blond] * 25 + [skin] * 15 + [lips] * 20)
    seen = np.full(len(regions), 0.9)
    looks = unlike_skin(colours, seen, regions, contrast=10.0)
    assert looks[60:85].all() and not looks[85:].any() and not looks[:60].any()  # the beard only: not the skin, not lips
    parts = np.where(regions == "beard_zone", "beard", np.where(regions == "lips", "lips", "skin")).astype(object)
    channels, clusters = np.array([0] * 60 + [1] * 40 + [0] * 20), np.zeros(len(regions), dtype=int)
    settings = SplitSettings(min_size=5, strand_darker=0.3, strand_min_opacity=0.0)
    _, _, by_darkness = split_parts(channels, clusters, parts, {"beard"}, settings, colours)
    assert "beard" not in by_darkness  # blond is not darker than the skin: the darker rule makes no beard
    out_channels, out, named = split_parts(channels, clusters, parts, {"beard"}, settings, colours, looks_like_hair=looks)
    beard = (out_channels == named["beard"][0]) & (out == named["beard"][1])
    assert np.array_equal(np.flatnonzero(beard), np.arange(60, 85))  # the blond strands, and the pale chin stays skin


def _split_then_grow(positions, colours, regions, min_size: int = 10, scalp=None, seen=None, surface=None):
    """The real order on a flat face (as ``grouping``): the zones' split (beard and mustache by look), a drooping
    mustache's tails that seeded a beard join it, then the parts grow on (and tails join again). Given
    ``scalp`` (a mask), its Gaussians are the hair segment (channel 3), named ``hair`` as the hair stage names it;
    ``seen``: how much of each Gaussian shows (all of each where None); ``surface``: (binding, face adjacency)."""
    named_as = {"mustache_zone": "mustache", "beard_zone": "beard", "nose": "skin"}  # as conf's segment.semantic
    parts = np.array([named_as.get(r, r) for r in regions], dtype=object)
    channels = np.where(colours.mean(axis=1) < 0.4, 1, 0).astype(np.int32)  # clustering put the dark strands apart
    if scalp is not None:
        channels[scalp] = 3
    clusters = np.zeros(len(regions), dtype=np.int32)
    seen = np.ones(len(regions)) if seen is None else seen
    settings = SplitSettings(min_size=min_size, strand_min_opacity=0.0)
    looks = unlike_skin(colours, seen, regions, settings.grow.seed_contrast)
    channels, clusters, named = split_parts(
        channels, clusters, parts, {"beard", "mustache"}, settings, colours, seen, looks_like_hair=looks
    )
    if scalp is not None:
        named["hair"] = (3, 0)
    channels, clusters = tails_to_mustache(channels, clusters, named, positions, settings.grow)
    channels, clusters, unlike = extend_parts(
        channels, clusters, named, positions, colours, seen, None, regions, settings.grow, min_size, surface=surface
    )
    named = {p: k for p, k in named.items() if p not in unlike}
    channels, clusters = tails_to_mustache(channels, clusters, named, positions, settings.grow)
    return channels, clusters, named


BLOND_RGB = (0.90, 0.77, 0.50)  # 22.6 CIELAB units from SKIN_RGB; seen at 0.6 over it, 13.6


def test_shading_between_the_growth_and_the_seed_bars_seeds_no_beard_yet_a_beards_edge_as_faint_joins_it():
    # hysteresis: a seed must stand clearly off the skin (seed_contrast), what it grows into only off it (contrast).
    # A blond goatee's thin edge strands, seen at 0.6, show as far from the skin as shading does (13.6, between the
    # bars): joined to the goatee they are beard; alone in the zone they are shading (with one bar, 12.5, a beard)
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    core = (x >= 26) & (x < 34) & (y >= 8) & (y < 16)  # 64 opaque blond strands in the beard zone
    edge = (x >= 23) & (x < 37) & (y >= 5) & (y < 19) & ~core  # 132 round them, seen at 0.6
    skin = lab(np.array([SKIN_RGB]))[0]
    faint = np.linalg.norm(seen_colour(np.array([BLOND_RGB]), np.array([0.6]), skin)[0] - skin)
    settings = HairSettings()
    assert settings.contrast < faint < settings.seed_contrast
    colours[core | edge] = BLOND_RGB
    seen = np.where(edge, 0.6, 1.0)
    channels, clusters, named = _split_then_grow(positions, colours, regions, seen=seen)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert (beard == (core | edge)).all(), f"{int((beard & ~(core | edge)).sum())} too many, {int((edge & ~beard).sum())} missing"
    shading = core | edge  # the same faint Gaussians, no goatee among them
    seen = np.where(shading, 0.6, 1.0)
    _, _, named = _split_then_grow(positions, colours, regions, seen=seen)
    assert "beard" not in named


def test_a_strap_over_a_sparse_jaw_grows_along_the_mesh_where_its_strands_lie_farther_apart_than_the_reach():
    # LAM's jaw holds one Gaussian per vertex, 2-6 mm apart, so a chin strap's strands lie farther apart than the
    # reach (8 of the head's median spacings): they join along the mesh, Gaussians bound to faces that share a vertex
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    goatee = (x >= 50) & (y >= 4) & (y < 20)  # at the face's right edge, x = 59 mm
    colours[goatee] = HAIR_RGB
    strap = np.stack([np.arange(69, 130, 10) * 1e-3, np.full(7, 12e-3), np.zeros(7)], axis=1)  # 10 mm apart
    positions = np.vstack([positions, strap])
    colours = np.vstack([colours, np.tile(HAIR_RGB, (len(strap), 1))])
    regions = np.concatenate([regions, np.full(len(strap), "skin", dtype=object)])
    n = len(positions) - len(strap)
    faces = np.arange(3 * n).reshape(n, 3)  # the face's Gaussians share no vertex: they join by the reach alone
    start = int(np.flatnonzero(goatee & np.isclose(x, 59) & np.isclose(y, 12))[0])
    chain = [faces[start, 0]] + list(3 * n + np.arange(len(strap)))  # each strand's face shares a vertex with the last
    tips = 3 * n + len(strap) + np.arange(len(strap))
    faces = np.vstack([faces, np.stack([chain[:-1], chain[1:], tips], axis=1)])
    binding = np.arange(len(positions))
    on_strap = np.arange(len(positions)) >= n
    channels, clusters, named = _split_then_grow(positions, colours, regions, surface=(binding, face_adjacency(faces)))
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert (beard == (goatee.tolist() + [True] * len(strap))).all(), f"{int((on_strap & ~beard).sum())} of the strap missing"
    channels, clusters, named = _split_then_grow(positions, colours, regions)  # by the reach alone, the strap is cut off
    assert not ((channels == named["beard"][0]) & (clusters == named["beard"][1]) & on_strap).any()


def test_a_pencil_mustache_lying_mostly_in_the_lips_region_is_one_mustache():
    # MediaPipe's upper-lip contour runs along a thin dark mustache, so most of it lies in the lips region: its zone
    # holds only a few of its strands, fewer than a segment's smallest size, yet they seed it and it grows over the lip
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    pencil = ((y >= 28) & (y < 30) & (x >= 22) & (x < 38)) | ((y >= 30) & (y < 31) & (x >= 27) & (x < 33))
    colours[pencil] = HAIR_RGB
    assert ((regions == "mustache_zone") & pencil).sum() < 10 and (regions[pencil] == "lips").mean() > 0.7
    channels, clusters, named = _split_then_grow(positions, colours, regions)
    mustache = (channels == named["mustache"][0]) & (clusters == named["mustache"][1])
    assert (mustache == pencil).all(), f"{int((mustache & ~pencil).sum())} too many, {int((pencil & ~mustache).sum())} missing"
    assert ((channels == named["lips"][0]) & (clusters == named["lips"][1]) & pencil).sum() == 0  # none left in the lips


def test_a_few_stray_dark_gaussians_in_the_mustache_zone_name_no_mustache():
    positions, colours, regions, _ = _face(shaved=True)
    stray = np.flatnonzero(regions == "mustache_zone")[::60][:4]  # four lone dark specks, apart from one another
    colours[stray] = HAIR_RGB
    _, _, named = _split_then_grow(positions, colours, regions)
    assert "mustache" not in named


def _face_over_a_collar():
    """The clean-shaven flat face with a blue shirt's collar below the chin (y < 8 mm); also its x, y in mm."""
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    regions[y < 8] = "clothing"
    colours[regions == "clothing"] = (0.20, 0.30, 0.65)
    return positions, colours, regions, x, y


def test_a_goatee_down_over_the_collar_is_all_beard_and_the_collar_stays_clothing():
    positions, colours, regions, x, y = _face_over_a_collar()
    goatee = (x >= 25) & (x < 35) & (y >= 2) & (y < 22)  # from the chin down onto the collar
    colours[goatee] = HAIR_RGB
    assert ((regions == "clothing") & goatee).sum() >= 40
    channels, clusters, named = _split_then_grow(positions, colours, regions)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    clothing = (channels == named["clothing"][0]) & (clusters == named["clothing"][1])
    assert (beard == goatee).all(), f"{int((beard & ~goatee).sum())} too many, {int((goatee & ~beard).sum())} missing"
    assert (clothing == ((regions == "clothing") & ~goatee)).all()


def test_a_jaw_outline_apart_from_the_goatee_in_its_zone_is_not_beard():
    # p2-1's ink jaw line lies in the beard zone as dark as his goatee, but apart from it: the zone seeds only its
    # main piece, and the outline, which does not join the goatee, is left out
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    goatee = (x >= 26) & (x < 34) & (y >= 4) & (y < 22)  # 8 x 18 mm down the chin
    outline = (x >= 2) & (x < 4) & (y >= 6) & (y < 22)  # a 2 x 16 mm stroke at the side, 22 mm from it
    colours[goatee | outline] = HAIR_RGB
    channels, clusters, named = _split_then_grow(positions, colours, regions)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert (beard == goatee).all(), f"{int((beard & outline).sum())} of the outline named beard"
    assert not (beard & outline).any()


def test_a_faint_stroke_of_shading_beside_a_small_soul_patch_is_not_its_beard_however_many_gaussians_it_holds():
    # p2-1's ink beside his soul patch: as the contrast bar falls, the stroke in the beard zone holds as many
    # Gaussians as the patch, or more, at half their opacity; by count it seeded the beard and the patch fell out
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    patch = (x >= 27) & (x < 33) & (y >= 14) & (y < 18)  # 24 opaque Gaussians below the lower lip
    stroke = (x >= 2) & (x < 5) & (y >= 4) & (y < 20)  # 48, a quarter seen, 22 mm from it
    colours[patch | stroke] = HAIR_RGB
    seen = np.where(stroke, 0.25, 1.0)
    shown = seen_colour(colours[stroke], seen[stroke], lab(np.array([SKIN_RGB]))[0])
    assert np.linalg.norm(shown - lab(np.array([SKIN_RGB]))[0], axis=1).min() > HairSettings().seed_contrast  # it seeds
    assert stroke.sum() == 2 * patch.sum()
    channels, clusters, named = _split_then_grow(positions, colours, regions, seen=seen)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert (beard == patch).all(), (
        f"{int((beard & stroke).sum())} of the stroke named beard, {int((patch & ~beard).sum())} of the patch not"
    )


def _with_hair_at_the_side(positions, colours, regions, strand):
    """The flat face with a scalp down its left side (x < 6 mm, above the beard zone), its hair dark, and a ``strand``
    of it hanging on into the beard zone; the scalp's hair is its own segment (channel 3), as the hair stage makes it."""
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    scalp = (x < 6) & (y >= 24)
    regions[scalp] = "scalp"
    colours[scalp | strand] = HAIR_RGB
    return scalp


def test_a_strand_of_hair_hanging_into_the_beard_zone_is_not_a_soul_patchs_beard():
    # p2-1's soul-patch variant: a strand of his hair hangs from the scalp into the beard zone (27 Gaussians) beside
    # the soul patch (26); by size alone both seeded the beard, and the beard named was half hair
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    strand = (x >= 6) & (x < 9) & (y >= 14) & (y < 24)  # 30 Gaussians, joined to the scalp's hair
    patch = (x >= 27) & (x < 33) & (y >= 14) & (y < 18)  # 24 Gaussians below the lower lip
    scalp = _with_hair_at_the_side(positions, colours, regions, strand)
    colours[patch] = HAIR_RGB
    channels, clusters, named = _split_then_grow(positions, colours, regions, scalp=scalp)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert (beard == patch).all(), f"{int((beard & strand).sum())} of the strand named beard"


def test_a_full_beard_joined_to_the_hair_at_its_sideburn_is_all_beard():
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    speck = (x >= 50) & (x < 52) & (y >= 2) & (y < 4)  # a dark speck apart from it, in the zone too
    beard_truth = (x >= 6) & (x < 40) & (y >= 6) & (y < 24) & ~((x >= 20) & (x < 40) & (y >= 18))  # up to the scalp
    scalp = _with_hair_at_the_side(positions, colours, regions, beard_truth)
    colours[speck] = HAIR_RGB
    channels, clusters, named = _split_then_grow(positions, colours, regions, scalp=scalp)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert beard[beard_truth].all(), f"{int((beard_truth & ~beard).sum())} of the beard not named beard"
    assert not beard[scalp].any()


def test_a_beard_never_grows_onto_the_nose():
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    # a beard on the jaw, and a dark line from it up the cheek onto the nose (a crease, an ink stroke)
    line = ((x >= 5) & (x < 20) & (y < 20)) | ((x >= 9) & (x < 13) & (y < 48))
    colours[line] = HAIR_RGB
    channels, clusters, named = _split_then_grow(positions, colours, regions)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert beard[line & (regions == "beard_zone")].all()
    assert not beard[regions == "nose"].any()


WHITE_RGB = (0.96, 0.95, 0.93)


def test_a_grey_beard_of_dark_and_white_strands_is_all_beard_down_over_the_collar():
    # a grey beard mixes dark strands and white ones, on either side of the skin's lightness: one median of its seed
    # lies with one kind (or between them), and the beard grew on through that kind alone
    positions, colours, regions, x, y = _face_over_a_collar()
    beard_truth = (x >= 20) & (x < 40) & (y >= 2) & (y < 22)  # from the chin down onto the collar
    white = beard_truth & ((np.round(x) + np.round(y)) % 2 == 1)
    colours[beard_truth] = HAIR_RGB
    colours[white] = WHITE_RGB
    channels, clusters, named = _split_then_grow(positions, colours, regions)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    on_collar = beard_truth & (regions == "clothing")
    assert beard[on_collar & white].all(), f"{int((on_collar & white & ~beard).sum())} white strands on the collar missed"
    too_many, missing = int((beard & ~beard_truth).sum()), int((beard_truth & ~beard).sum())
    assert (beard == beard_truth).all(), f"{too_many} too many, {missing} missing"


def test_a_dark_goatees_few_highlights_do_not_grow_it_over_the_lips_highlights():
    # a dark goatee's seed holds a few Gaussians lighter than the skin (highlights): they are no look of the beard's
    # own, or it would grow on over every bright Gaussian near it (here the lower lip's sheen)
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    goatee = (x >= 24) & (x < 36) & (y >= 6) & (y < 24)
    highlights = goatee & (y >= 10) & (y < 11) & (x >= 28) & (x < 31)  # 3 of the goatee's 216
    sheen = (regions == "lips") & (y >= 24) & (y < 26) & (x >= 24) & (x < 36)  # where the goatee meets the lip
    colours[goatee] = HAIR_RGB
    colours[highlights | sheen] = WHITE_RGB
    channels, clusters, named = _split_then_grow(positions, colours, regions)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    assert beard[goatee & ~highlights].all()
    assert not beard[sheen].any(), f"{int((beard & sheen).sum())} of the lip's sheen named beard"


GREY_HAIR_RGB = (0.45, 0.43, 0.42)


def test_a_black_chin_strap_up_to_grey_hair_is_all_beard_and_the_hair_stays_hair():
    # p2-1's chin strap: clustering files its sideburns with his (greyer) hair, which reaches them from the scalp
    # first; where the beard and the hair differ in look, what both reach goes by look
    positions, colours, regions, _ = _face(shaved=True)
    x, y = positions[:, 0] * 1e3, positions[:, 1] * 1e3
    strap = ((x >= 6) & (x < 12) & (y >= 6) & (y < 36)) | ((x >= 6) & (x < 54) & (y >= 6) & (y < 10))
    scalp = _with_hair_at_the_side(positions, colours, regions, strap)
    colours[scalp] = GREY_HAIR_RGB
    sideburn = strap & (y >= 20)
    assert ((regions != "beard_zone") & strap).sum() >= 60
    channels, clusters, named = _split_then_grow(positions, colours, regions, scalp=scalp | sideburn)
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    hair = (channels == named["hair"][0]) & (clusters == named["hair"][1])
    assert (beard == strap).all(), f"{int((beard & ~strap).sum())} too many, {int((strap & ~beard).sum())} missing"
    assert hair[scalp].all()


def test_a_horseshoes_tails_that_were_the_whole_beard_seed_make_one_mustache_and_no_beard():
    # the tails run down into the beard zone and seed a "beard" there, which hangs off the mustache and joins it whole:
    # no beard is left to grow (it raised KeyError: 'beard' on lam_nyx's horseshoe at a reach of 11.25)
    positions, colours, regions, truth = _face(droop=True)
    assert (truth & (regions == "beard_zone")).sum() >= 10  # the tails do seed a beard of the segments' smallest size
    channels, clusters, named = _split_then_grow(positions, colours, regions)
    assert "beard" not in named
    mustache = (channels == named["mustache"][0]) & (clusters == named["mustache"][1])
    assert (mustache == truth).all(), f"{int((mustache & ~truth).sum())} too many, {int((truth & ~mustache).sum())} missing"


def _brow_face():
    """A flat forehead on a 1 mm grid: MediaPipe's left-brow outline a strip (y 30-36 mm, x 10-40), the eye below it,
    the forehead above, a scalp along the top (y >= 54) whose hair is its own segment (channel 3); also x, y in mm."""
    xs, ys = np.meshgrid(np.arange(60) * 1e-3, np.arange(60) * 1e-3)
    positions = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    x, y = xs.ravel() * 1e3, ys.ravel() * 1e3
    regions = np.full(len(positions), "skin", dtype=object)
    regions[y >= 40] = "forehead"
    regions[y >= 54] = "scalp"
    regions[(y >= 30) & (y < 36) & (x >= 10) & (x < 40)] = "left_brow"
    regions[(y >= 16) & (y < 24) & (x >= 14) & (x < 36)] = "left_eye"
    colours = np.tile(SKIN_RGB, (len(positions), 1))
    colours[regions == "scalp"] = HAIR_RGB
    return positions, colours, regions, x, y


def _brow_split_then_grow(positions, colours, regions, settings: SplitSettings, fringe=None, seen=None):
    """``grouping``'s order on the brow face: the brow zone's dark Gaussians (the strand rules: darker than the skin)
    make the brow, the scalp's (and a ``fringe`` mask's) are the hair, the eye is its own part, then the parts grow on."""
    named_as = {"left_brow": "left_eyebrow", "left_eye": "left_eye", "scalp": "hair"}
    parts = np.array([named_as.get(r, "skin") for r in regions], dtype=object)
    channels = np.where(colours.mean(axis=1) < 0.4, 1, 0).astype(np.int32)
    channels[regions == "scalp"] = 3
    clusters = np.zeros(len(regions), dtype=np.int32)
    seen = np.ones(len(regions)) if seen is None else seen
    channels, clusters, named = split_parts(channels, clusters, parts, {"left_eyebrow"}, settings, colours, seen)
    hair = (regions == "scalp") | (False if fringe is None else fringe)
    channels[hair], clusters[hair] = 3, 0
    named["hair"] = (3, 0)
    channels, clusters, unlike = extend_parts(
        channels, clusters, named, positions, colours, seen, None, regions, settings.grow, settings.min_size
    )
    return channels, clusters, {p: k for p, k in named.items() if p not in unlike}


def test_a_thick_brow_past_its_outline_is_all_brow_and_leaves_the_fringe_and_the_eye_alone():
    # a brow thicker than MediaPipe's contour lies above and below the outline; the zone alone cut it in half (the
    # unseen head's thick brows: half of each in another segment). A fringe strand hangs from the scalp to touch it,
    # dark as the brow, and the eye's dark iris lies just below: those stay the hair's and the eye's
    positions, colours, regions, x, y = _brow_face()
    brow = (x >= 8) & (x < 42) & (y >= 26) & (y < 42)
    fringe = (x >= 48) & (x < 52) & (y >= 38) & (y < 54)  # joined to the scalp, its lower end beside the brow's tail
    brow_tail = (x >= 42) & (x < 48) & (y >= 36) & (y < 40)
    iris = regions == "left_eye"
    colours[brow | brow_tail | fringe | iris] = HAIR_RGB
    brow |= brow_tail
    settings = SplitSettings(min_size=10, strand_min_opacity=0.0)
    channels, clusters, named = _brow_split_then_grow(positions, colours, regions, settings, fringe)
    named_brow = (channels == named["left_eyebrow"][0]) & (clusters == named["left_eyebrow"][1])
    too_many, missing = int((named_brow & ~brow).sum()), int((brow & ~named_brow).sum())
    assert (named_brow == brow).all(), f"{too_many} too many, {missing} missing"
    assert ((channels == 3) & (clusters == 0))[fringe].all()  # the fringe is still the hair's
    zone_only = SplitSettings(min_size=10, strand_min_opacity=0.0, grow=HairSettings(parts=("mustache", "beard")))
    channels, clusters, named = _brow_split_then_grow(positions, colours, regions, zone_only, fringe)
    cut = (channels == named["left_eyebrow"][0]) & (clusters == named["left_eyebrow"][1])
    assert cut.sum() < 0.5 * brow.sum()  # without the growth the outline cuts the brow


def test_a_faint_natural_brow_keeps_what_its_strand_rules_took_and_takes_no_shading():
    # nyx's faint brows show, over the skin, nearer to it than the seed's bar: judged by their look as the beard is,
    # they fell out. The brows are not judged, and the shading beside them does not join them
    positions, colours, regions, x, y = _brow_face()
    brow = (regions == "left_brow") & ((np.round(x) + np.round(y)) % 2 == 0)
    shading = (x >= 10) & (x < 40) & (y >= 36) & (y < 39)
    colours[brow] = HAIR_RGB
    colours[shading] = (0.78, 0.62, 0.53)
    seen = np.where(brow, 0.2, 1.0)  # sparse, translucent strands
    skin = lab(np.array([SKIN_RGB]))[0]
    shown = np.linalg.norm(seen_colour(colours[brow], seen[brow], skin) - skin, axis=1)
    assert (shown < HairSettings().seed_contrast).all()  # judged by its look, no brow
    settings = SplitSettings(min_size=10, strand_min_opacity=0.0)
    channels, clusters, named = _brow_split_then_grow(positions, colours, regions, settings, seen=seen)
    named_brow = (channels == named["left_eyebrow"][0]) & (clusters == named["left_eyebrow"][1])
    assert (named_brow == brow).all()
