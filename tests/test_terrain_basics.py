import numpy as np
import pytest

from conftest import plane
from roughnav import Terrain


def test_index_world_round_trip():
    t = Terrain(np.zeros((5, 7)), 0.25, origin=(1.0, -2.0))
    x, y = t.index_to_world(np.array([0, 4]), np.array([0, 6]))
    np.testing.assert_allclose(x, [1.0, 2.5])
    np.testing.assert_allclose(y, [-2.0, -1.0])
    r, c = t.nearest_cell(x + 0.1, y - 0.1)
    np.testing.assert_array_equal(r, [0, 4])
    np.testing.assert_array_equal(c, [0, 6])


def test_bilinear_is_exact_on_a_plane_and_nan_outside():
    t = plane(gx=0.3, gy=-0.2, z0=1.0)
    xs = np.linspace(0, 6.3, 50)
    ys = np.linspace(0, 6.3, 50)[::-1]
    np.testing.assert_allclose(t.height(xs, ys), 1.0 + 0.3 * xs - 0.2 * ys, atol=1e-12)
    assert np.isnan(t.height(-0.01, 1.0))
    assert np.isnan(t.height(1.0, 6.31))


def test_unknown_cells_make_height_unknown():
    z = np.zeros((4, 4))
    z[1, 1] = np.nan
    t = Terrain(z, 1.0)
    assert np.isnan(t.height(1.5, 0.5))
    assert t.height(2.5, 2.5) == 0.0
    assert not t.known[1, 1]


def test_terrain_is_immutable_and_validates():
    t = Terrain(np.zeros((3, 3)), 1.0)
    with pytest.raises(ValueError):
        t.elevation[0, 0] = 1.0
    with pytest.raises(ValueError, match="2-D"):
        Terrain(np.zeros(5), 1.0)
    with pytest.raises(ValueError, match="resolution"):
        Terrain(np.zeros((3, 3)), 0.0)


def test_resample_and_crop_keep_geometry():
    t = plane(shape=(41, 41), resolution=0.1, gx=0.5)
    r = t.resample(0.25)
    assert r.resolution == 0.25 and r.shape == (17, 17)
    np.testing.assert_allclose(r.elevation, 0.5 * r.x[None, :] * np.ones((17, 1)), atol=1e-12)
    c = t.crop(1.0, 2.0, 0.5, 1.5)
    assert c.shape == (11, 11)
    assert c.origin == pytest.approx((1.0, 0.5))
    np.testing.assert_allclose(c.height(1.5, 1.0), 0.75)
