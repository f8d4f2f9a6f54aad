"""The block's lower surface above its lowest point, ``h_s(x) >= 0`` with min 0 (m).

``[geometry.shape]`` (docs/scene.md) gives one profile along x, applied to each block of the
pad; the film is ``h = u + h_s + d``, ``u`` the smallest gap under the plate. With ``s`` the
distance from a block's x- edge and ``L`` the block length:

- ``flat``: 0;
- ``tilt``: linear, gap at the x- edge minus gap at the x+ edge = ``rise`` (signed);
- ``tilt-flat``: the tilt over ``L - flat_length``, then a flat land of ``flat_length`` at the
  smaller-gap end (x+ for a positive rise, x- for a negative one);
- ``step``: ``step_height`` for ``s < step_length`` (the inlet part raised), else 0;
- ``crown``: ``(s - L/2)^2 / (2 crown_radius)``.

The same definition is evaluated on numpy arrays (``shape_height``) and as a UFL expression of
the spatial coordinate (``shape_height_ufl``). Channels between blocks carry ``h_s = 0``.
"""

from __future__ import annotations

import numpy as np

from ..scene import block_extents

EDGE_TOLERANCE = 1e-9
"""A point within this fraction of a block's length outside it belongs to the block (mesh
coordinates carry round-off)."""


def _profile(shape, s, length: float, where, less):
    """``h_s`` at distance ``s`` from the x- edge of a block of ``length`` (m); ``where`` and
    ``less`` are numpy's or UFL's piecewise operators."""
    kind = shape.kind
    if kind == "flat":
        return 0.0 * s
    if kind == "tilt":
        rise = shape.rise
        return rise * (1.0 - s / length) if rise >= 0 else -rise * s / length
    if kind == "tilt-flat":
        rise, land = shape.rise, shape.flat_length
        tilted = length - land
        if rise >= 0:
            return where(less(s, tilted), rise * (1.0 - s / tilted), 0.0 * s)
        return where(less(s, land), 0.0 * s, -rise * (s - land) / tilted)
    if kind == "step":
        return where(less(s, shape.step_length), shape.step_height + 0.0 * s, 0.0 * s)
    if kind == "crown":
        return (s - length / 2) ** 2 / (2.0 * shape.crown_radius)
    raise ValueError(f"unknown shape kind {kind!r}")


def shape_breaks(shape, length: float) -> list[float]:
    """Distances (m) from a block's x- edge where ``h_s`` jumps or kinks inside the block (the
    step's edge, the tilt-flat's land edge): the mesh puts a line there, so the quadrature of
    the film never straddles a break."""
    if shape.kind == "step":
        return [shape.step_length]
    if shape.kind == "tilt-flat":
        return [length - shape.flat_length if shape.rise >= 0 else shape.flat_length]
    return []


def shape_height(geometry, x) -> np.ndarray:
    """``h_s`` (m) at the x coordinates ``x`` (m, array) of the pad; 0 between blocks (a
    single-block pad is shaped everywhere: the mesh is the block)."""
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    if geometry.shape.kind == "flat":
        return out
    blocks = block_extents(geometry)
    if len(blocks) == 1:
        (x0, x1), = blocks
        return _profile(geometry.shape, x - x0, x1 - x0, np.where, np.less)
    for x0, x1 in blocks:
        tol = EDGE_TOLERANCE * (x1 - x0)
        on = (x >= x0 - tol) & (x <= x1 + tol)
        out[on] = _profile(geometry.shape, x[on] - x0, x1 - x0, np.where, np.less)
    return out


def shape_height_ufl(geometry, x):
    """``h_s`` (m) as a UFL expression of the spatial coordinate ``x`` (m, a UFL scalar such
    as ``ufl.SpatialCoordinate(mesh)[0]``); 0 outside the blocks."""
    import ufl

    if geometry.shape.kind == "flat":
        return 0.0 * x
    blocks = block_extents(geometry)
    terms = [_profile(geometry.shape, x - x0, x1 - x0, ufl.conditional, ufl.lt)
             for x0, x1 in blocks]
    if len(blocks) == 1:
        return terms[0]
    tol = [EDGE_TOLERANCE * (x1 - x0) for x0, x1 in blocks]
    return sum(ufl.conditional(ufl.And(ufl.ge(x, x0 - t), ufl.le(x, x1 + t)), term, 0.0 * x)
               for (x0, x1), t, term in zip(blocks, tol, terms))
