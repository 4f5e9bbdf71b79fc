"""Pick layouts: the regular generator sits on the head's surface, tables round-trip, bad input."""

import math

import numpy as np
import pytest

import roadform as rf
from roadform.config import PickLayoutSpec
from roadform.errors import ParameterError
from roadform.picks import PickLayout
from roadform.presets import EBZ200

HEAD = EBZ200.head


def test_regular_layout_lies_on_the_crown_and_cone():
    lay = PickLayout.from_config(EBZ200)
    assert lay.n_picks == 42 and lay.starts == 3
    r1 = HEAD.crown_radius
    on_crown = -lay.axial <= r1 * (1 - math.cos(HEAD.crown_half_angle)) + 1e-12
    # crown picks: on the sphere about Oj, standing along its normal
    d = np.hypot(lay.axial[on_crown] + r1, lay.radius[on_crown])
    np.testing.assert_allclose(d, r1, rtol=1e-12)
    polar = np.arctan2(lay.radius[on_crown], lay.axial[on_crown] + r1)
    np.testing.assert_allclose(lay.skew[on_crown], np.pi / 2 - polar, atol=1e-12)
    # cone picks: on the line C1-C2, skew 90 - beta = 6.5 deg
    (y1, z1), (y2, z2) = HEAD.nodes["C1"], HEAD.nodes["C2"]
    cone = ~on_crown
    cross = (lay.axial[cone] - y1) * (z2 - z1) - (lay.radius[cone] - z1) * (y2 - y1)
    np.testing.assert_allclose(cross, 0.0, atol=1e-12)
    np.testing.assert_allclose(np.degrees(lay.skew[cone]), 6.5, atol=1e-9)
    assert cone.sum() > 10 and on_crown.sum() > 10


def test_interleaving_and_helix():
    spec = PickLayoutSpec(starts=3, picks_per_line=5, track_spacing=0.09, first_track=0.03,
                          helix_lead=1.0, interleave=True)
    lay = PickLayout.regular(HEAD, spec)
    assert np.all(lay.per_track == 1) and np.allclose(lay.width, 0.03)
    assert len(np.unique(np.round(lay.axial, 9))) == 15  # every pick its own track
    phase0 = lay.phase - 2 * np.pi * (-lay.axial) / 1.0
    np.testing.assert_allclose(phase0, np.repeat(2 * np.pi * np.arange(3) / 3, 5), atol=1e-12)
    shared = PickLayout.regular(HEAD, PickLayoutSpec(starts=3, picks_per_line=5, interleave=False))
    assert np.all(shared.per_track == 3) and np.allclose(shared.width, 0.09)


def test_layout_longer_than_the_head_is_an_error():
    with pytest.raises(ParameterError, match="outline length"):
        PickLayout.regular(HEAD, PickLayoutSpec(picks_per_line=40))


def test_other_heads_of_revolution():
    lay = PickLayout.regular(rf.HeadProfile.cylinder(0.4, 1.0),
                             PickLayoutSpec(starts=2, picks_per_line=6, track_spacing=0.15))
    assert np.all(lay.radius <= 0.4 + 1e-12) and lay.n_picks == 12


@pytest.mark.parametrize("suffix", [".csv", ".toml"])
def test_table_round_trip(tmp_path, suffix):
    lay = PickLayout.from_config(EBZ200)
    path = tmp_path / f"picks{suffix}"
    if suffix == ".csv":
        lay.to_csv(path)
    else:
        rows = ["[[pick]]\naxial_mm = {!r}\nradius_mm = {!r}\nphase_deg = {!r}\nskew_deg = {!r}\n".format(
            *(float(v) for v in row)) for row in zip(lay.axial * 1e3, lay.radius * 1e3,
                                                     np.degrees(lay.phase), np.degrees(lay.skew))]
        path.write_text("\n".join(rows))
    back = PickLayout.from_table(path, starts=3)
    np.testing.assert_allclose(back.axial, lay.axial, rtol=1e-14)
    np.testing.assert_allclose(back.phase, lay.phase, rtol=1e-14)
    np.testing.assert_allclose(back.skew, lay.skew, rtol=1e-14)
    assert np.all(back.per_track == 1)
    if suffix == ".csv":
        np.testing.assert_allclose(back.width, lay.width, rtol=1e-14)


def test_track_sharing_from_positions():
    lay = PickLayout([-0.1, -0.1, -0.1, -0.2], [0.3, 0.3, 0.3, 0.35], [0, 2, 4, 0], [0, 0, 0, 0])
    assert list(lay.per_track) == [3, 3, 3, 1]
    np.testing.assert_allclose(lay.width, math.hypot(0.1, 0.05))


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(axial=[0.1]), "behind the tip"),
    (dict(radius=[0.0]), "radius"),
    (dict(skew=[2.0]), "skew"),
    (dict(phase=[math.nan]), "phase"),
    (dict(per_track=[0.5]), "per_track"),
    (dict(radius=[0.3, 0.4]), "radius must be 1-D with 1"),
])
def test_bad_layouts(kwargs, fragment):
    args = dict(axial=[-0.1], radius=[0.3], phase=[0.0], skew=[0.0])
    args.update(kwargs)
    with pytest.raises(rf.errors.InputError, match=fragment):
        PickLayout(**args)


def test_bad_tables(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("axial_mm,radius_mm,phase_deg\n-10,300,0\n")
    with pytest.raises(ParameterError, match="skew_deg"):
        PickLayout.from_table(bad)
    bad.write_text("axial_mm,radius_mm,phase_deg,skew_deg,colour\n-10,300,0,0,red\n")
    with pytest.raises(ParameterError, match="colour"):
        PickLayout.from_table(bad)
