"""Cell problems of homogenized channel levels against closed forms and symmetry."""

import math

import pytest

from treadsim.solvers.homogenize import CellProblem, grooves_closed_form


@pytest.mark.parametrize("contrast", [1.0, 10.0, 1e4, 1e7])
def test_parallel_grooves_reproduce_the_layered_closed_form(contrast):
    cell = CellProblem("grooves", pitch=4e-3, width=0.6e-3)
    assert cell.channel_fraction == pytest.approx(0.6 / 4, rel=1e-12)
    across, along = cell.solve(contrast)
    f = 0.15
    # exact for P1 on a mesh that follows the grooves: only round-off, which grows with the
    # contrast (Debian's MUMPS/BLAS: 1.1e-9 at 1e7)
    rel = 1e-8
    assert across == pytest.approx(1 / ((1 - f) + f / contrast), rel=rel)
    assert along == pytest.approx((1 - f) + f * contrast, rel=rel)
    assert (across, along) == pytest.approx(grooves_closed_form(f, contrast), rel=rel)


@pytest.mark.parametrize("kind", ["grid", "hexagons"])
def test_square_grid_and_hexagons_are_isotropic_within_wiener_bounds(kind):
    cell = CellProblem(kind, pitch=11e-6, width=1e-6)
    f = 1 - (10 / 11) ** 2  # channel area fraction of both lattices
    assert cell.channel_fraction == pytest.approx(f, rel=1e-9)
    kxx, kyy = cell.solve(100.0)
    assert kxx == pytest.approx(kyy, rel=1e-3)  # 4-fold / 6-fold symmetry: K isotropic
    harmonic, arithmetic = grooves_closed_form(f, 100.0)
    assert harmonic < kxx < arithmetic
    # uniform conductance: K = k_b exactly
    assert cell.solve(1.0) == pytest.approx((1.0, 1.0), rel=1e-9)


def test_high_contrast_grid_tends_to_its_channel_network_conductance():
    # with k_b -> 0 the flow runs in the channels only: along x, the channels along x carry
    # k_c * w / pitch (the cross channels add nothing): K -> contrast * w / pitch
    pitch, width, contrast = 4e-3, 0.2e-3, 1e8
    kxx, _ = CellProblem("grid", pitch, width).solve(contrast)
    assert kxx / contrast == pytest.approx(width / pitch, rel=2e-2)
    assert math.isfinite(kxx)


def test_sub_micron_cells_give_the_same_tensor_as_their_enlargement():
    # the frog pad's nano-channels: 0.5 um period, 0.1 um channels; K / k_b is scale-free
    nano = CellProblem("hexagons", pitch=0.5e-6, width=0.1e-6)
    big = CellProblem("hexagons", pitch=0.5e-3, width=0.1e-3)
    assert nano.channel_fraction == pytest.approx(1 - 0.8**2, rel=1e-9)
    assert nano.solve(100.0) == pytest.approx(big.solve(100.0), rel=1e-9)
    harmonic, arithmetic = grooves_closed_form(0.36, 100.0)  # Wiener bounds
    assert all(harmonic < k < arithmetic for k in nano.solve(100.0))
