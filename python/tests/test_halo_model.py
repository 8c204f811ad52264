"""bench/halo_model.py: the ghost counts against direct counts on a lattice, the message-cost
table, and the efficiency's limits."""
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[2] / "bench" / "halo_model.py"
_spec = importlib.util.spec_from_file_location("halo_model", _PATH)
hm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(hm)


def lattice_column(a, radius, height):
    """Simple cubic lattice points (spacing a) inside a cylinder of `radius`, 0 <= z < height."""
    k = int(radius / a) + 1
    g = np.arange(-k, k + 1) * a
    x, y = np.meshgrid(g, g, indexing="ij")
    inside = x ** 2 + y ** 2 <= radius ** 2
    xy = np.stack([x[inside], y[inside]], axis=1)
    z = np.arange(0.5 * a, height, a)
    return np.column_stack([np.repeat(xy, len(z), axis=0), np.tile(z, len(xy))])


def test_ghosts_per_face_equals_a_direct_count_on_a_lattice():
    a, radius, h = 0.01, 0.4, 0.0345  # h not a multiple of a: the layer count depends on the offset
    points = lattice_column(a, radius, 0.2)
    z = points[:, 2]
    counts = []
    for z0 in np.linspace(0.08, 0.08 + a, 400, endpoint=False):  # the face anywhere within a cell
        counts.append(np.count_nonzero((z >= z0 - h) & (z < z0)))
    # the lattice's own density in the cylinder (its disk holds ~pi R^2 / a^2 columns, 0.4 % off here)
    density = len(points) / (math.pi * radius ** 2 * 0.2)
    model = hm.ghosts_per_face(density, radius, h)
    # a face's own count steps between 3 and 4 layers; over the offsets its mean is h / a layers
    assert min(counts) < model < max(counts)
    assert np.mean(counts) == pytest.approx(model, rel=2e-3)


def test_slab_ghosts_equal_a_direct_count_per_rank():
    # A silo whose packed column is a lattice of grains of radius r, spacing a (not touching).
    a, r, skin, radius, height = 0.02, 0.008, 0.0035, 0.3, 0.8
    points = lattice_column(a, radius, height)
    packing = len(points) / (math.pi * radius ** 2 * height) * hm.grain_volume(r)
    silo = hm.Silo("lattice", len(points), radius, r, skin, packing)
    assert hm.column_height(silo) == pytest.approx(height)
    ranks = 5
    model = hm.slab_ghosts(silo, ranks)
    h, t, z = hm.ghost_thickness(silo), height / ranks, points[:, 2]
    for rank in range(ranks):
        lo, hi = rank * t, (rank + 1) * t
        direct = np.count_nonzero(((z >= lo - h) & (z < lo)) | ((z >= hi) & (z < hi + h)))
        faces = (rank > 0) + (rank < ranks - 1)
        assert model[rank] == pytest.approx(faces * len(points) / height * h, rel=3e-3)
        # the lattice puts a whole layer in or out: within one layer per face
        assert abs(direct - model[rank]) <= faces * len(points) * a / height + 1e-9
    assert sum(model) == pytest.approx(2 * (ranks - 1) * model[1] / 2)


def test_too_many_ranks_is_refused():
    silo = hm.PAPER
    assert hm.max_ranks(silo) == int(hm.column_height(silo) / (2 * silo.grain_radius + silo.skin))
    hm.slab_ghosts(silo, hm.max_ranks(silo))
    with pytest.raises(ValueError, match="thinner than the ghost layer"):
        hm.slab_ghosts(silo, hm.max_ranks(silo) + 1)


def test_paper_column_stands_285_diameters():
    # examples/paper_full.toml: 262,144 grains stand ~285 d in the paper's cylinder at packing 0.6
    assert hm.column_height(hm.PAPER) / (2 * hm.PAPER.grain_radius) == pytest.approx(285, abs=1)
    assert hm.BYTES_PER_GHOST == 96


def test_message_cost_interpolates_the_table_and_extends_it_by_its_bandwidth():
    cost = hm.MessageCost((8, 1000, 2000), (1e-6, 2e-6, 4e-6))
    assert cost.time(8) == 1e-6 and cost.time(1) == 1e-6
    assert cost.time(1500) == pytest.approx(3e-6)
    assert cost.time(3000) == pytest.approx(6e-6)


def test_efficiency_limits():
    free = hm.MessageCost((8, 16), (0.0, 0.0))
    tgs = 5e-8
    silo = hm.PAPER
    assert hm.efficiency(silo, 1, tgs, free) == pytest.approx(1.0)
    # with free messages only the duplicated cross-boundary pairs remain: half a grain per ghost
    for p in (2, 8, 64):
        c = hm.step_cost(silo, p, tgs, free)
        assert hm.efficiency(silo, p, tgs, free) == pytest.approx(c.owned / (c.owned + c.duplicated))
    costly = hm.MessageCost((8, 16), (1e-5, 1e-5))
    e = [hm.efficiency(silo, p, tgs, costly) for p in hm.RANKS]
    assert all(x > y for x, y in zip(e, e[1:])) and 0 < e[-1] < e[0] < 1
    c = hm.step_cost(silo, 64, tgs, costly)
    assert c.halo_messages == 2 and c.reduce_s == pytest.approx(6 * 1e-5)
    assert c.halo_bytes == pytest.approx(2 * hm.ghosts_per_face(hm.number_density(silo), 0.5, 0.034250) * 96)
    assert math.isclose(hm.step_cost(silo, 2, tgs, costly).halo_messages, 1)
