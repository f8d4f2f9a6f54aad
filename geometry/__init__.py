"""gmsh builders of pads with hierarchical channel networks (installed as treadsim.geometry)."""
