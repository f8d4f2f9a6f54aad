"""dolfinx/PETSc solvers of the squeeze-out equation (installed as treadsim.solvers)."""
