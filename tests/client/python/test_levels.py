"""Client.upload_level / upload_meshes / raycast against a real server, checked against
analytic geometry: a floor, a 30 degree ramp and a raised step, each on its own layer."""

from __future__ import annotations

import math

import numpy as np
import pytest

import footfall
from geometry import height_grid, quad, ramp


def test_upload_level_reports_the_mesh_and_raycasts_hit_it_where_geometry_says(server):
    client = footfall.Client(server.address)
    floor_p, floor_t = quad(-5, 5, -5, 5, y=0.25)
    info = client.upload_level("floor", floor_p, floor_t, layer=7)
    assert info.level_id == "floor"
    assert info.version == 1
    assert info.triangle_count == 2
    assert info.vertex_count == 4
    np.testing.assert_allclose(info.bounds_min, [-5, 0.25, -5])
    np.testing.assert_allclose(info.bounds_max, [5, 0.25, 5])
    assert info.layer_triangle_counts[7] == 2

    #   origin o (y = 2)          o (y = 1), direction twice as long     o (x = 9: off the floor)
    #   |                         |                                      |
    # ==v==== y = 0.25 ===========v=======================|              v  (miss)
    origins = np.array([[0, 2, 0], [1.5, 1, -2], [9, 1, 0]], np.float32)
    directions = np.array([[0, -1, 0], [0, -2, 0], [0, -1, 0]], np.float32)
    hits = client.raycast("floor", origins, directions, max_distance_m=10.0)
    assert hits.hit.tolist() == [True, True, False]
    np.testing.assert_allclose(hits.distance_m[:2], [1.75, 0.75], atol=1e-5)
    np.testing.assert_allclose(hits.point[:2], [[0, 0.25, 0], [1.5, 0.25, -2]], atol=1e-5)
    np.testing.assert_allclose(hits.normal[:2], [[0, 1, 0], [0, 1, 0]], atol=1e-6)
    assert hits.layer[:2].tolist() == [7, 7]
    assert hits.level_version == 1
    assert hits.point.shape == (3, 3) and hits.normal.shape == (3, 3) and len(hits) == 3

    # Too short a ray misses; replacing the level bumps its version.
    assert not client.raycast("floor", [[0, 2, 0]], [[0, -1, 0]], max_distance_m=1.0).hit[0]
    assert client.upload_level("floor", floor_p, floor_t).version == 2


def test_meshes_keep_their_layers_and_the_layer_mask_hides_them(server):
    client = footfall.Client(server.address)
    angle = 30.0
    floor = footfall.Mesh(*quad(-4, 0, -2, 2), layer=0, name="floor")
    slope = footfall.Mesh(*ramp(0, 4, -2, 2, angle), layer=1, name="slope")
    step = footfall.Mesh(*quad(-4, -2, -2, 2, y=0.3), layer=2, name="step")
    info = client.upload_meshes("mixed", [floor, slope, step])
    assert info.triangle_count == 6
    assert info.layer_triangle_counts[:3].tolist() == [2, 2, 2]

    # Down onto the slope at x = 2: height 2 tan(30), normal tilted back against +X.
    origins = np.array([[2, 5, 0], [-1, 5, 0], [-3, 5, 0]], np.float32)
    down = np.tile(np.array([0, -1, 0], np.float32), (3, 1))
    hits = client.raycast("mixed", origins, down)
    rise = 2 * math.tan(math.radians(angle))
    np.testing.assert_allclose(hits.point[:, 1], [rise, 0.0, 0.3], atol=1e-5)
    np.testing.assert_allclose(hits.distance_m, [5 - rise, 5.0, 4.7], atol=1e-5)
    s, c = math.sin(math.radians(angle)), math.cos(math.radians(angle))
    np.testing.assert_allclose(hits.normal[0], [-s, c, 0], atol=1e-5)
    assert hits.layer.tolist() == [1, 0, 2]

    # Without layer 2 (the step), the ray at x = -3 falls through to the floor below it.
    hidden = client.raycast("mixed", origins, down, layer_mask=0b011)
    np.testing.assert_allclose(hidden.point[:, 1], [rise, 0.0, 0.0], atol=1e-5)
    assert hidden.layer.tolist() == [1, 0, 0]


def test_a_large_mesh_in_many_small_chunks_arrives_whole(server):
    # 2 * 120^2 = 28,800 triangles in 1 KiB chunks (about 21 triangles each, reindexed per chunk):
    # every vertex of the height field is where the rays find it.
    client = footfall.Client(server.address, upload_chunk_bytes=1024)
    wave = lambda x, z: 0.2 * np.sin(x) * np.cos(0.5 * z)
    positions, indices = height_grid(120, 12.0, wave)
    info = client.upload_level("wave", positions, indices)
    assert info.triangle_count == indices.shape[0]
    assert info.vertex_count >= positions.shape[0]
    rng = np.random.default_rng(7)
    sample = positions[rng.choice(positions.shape[0], 400, replace=False)]
    sample = sample[
        (sample[:, 0] > 0.05)
        & (sample[:, 0] < 11.95)
        & (sample[:, 2] > 0.05)
        & (sample[:, 2] < 11.95)
    ]
    origins = sample + np.array([0, 3, 0], np.float32)
    hits = client.raycast("wave", origins, np.tile([0, -1, 0], (len(sample), 1)))
    assert hits.hit.all()
    np.testing.assert_allclose(hits.point, sample, atol=1e-4)


def test_list_and_unload(server):
    client = footfall.Client(server.address)
    client.upload_level("gone", *quad(0, 1, 0, 1))
    assert "gone" in [level.level_id for level in client.list_levels()]
    client.unload_level("gone")
    assert "gone" not in [level.level_id for level in client.list_levels()]
    with pytest.raises(footfall.FootfallError) as e:
        client.raycast("gone", [[0.5, 1, 0.5]], [[0, -1, 0]])
    assert e.value.code.name == "NOT_FOUND"
