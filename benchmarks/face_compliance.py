"""What it costs to condense the 3D elastic body onto its lower face (issue 24: "a coupling at
film cost"; docs/elastic.md, "Condensing the body onto its face (measured)"). A prototype's
measurement, not product code.

The body (``solvers/elastic.py``, Taylor-Hood P2-P1, MUMPS) is linear on a fixed mesh, so the
film-node compliance under the plate held,

    w = C_n sigma + C_t tau     (w: the face's upward displacement at the film's nodes, m;
                                 sigma, tau: nodal normal / tangential stress on the film, Pa)

is a fixed pair of dense n_f x n_f matrices, the same map as ``ElasticFilm.face_deflection``:
film P1 stress -> (non-matching interpolation) body P1 traction -> load vector B -> K^-1 ->
u_z on the face's P2 nodes -> (non-matching interpolation) film nodes, T. So C = T K^-1 B.
For each scene and mesh size, in one run:

1. the film's vertices n_f, the body's dofs, the lower face's P2 nodes m;
2. the maps B (film stress -> load vector: the non-matching interpolation of unit film
   stresses, times the face's traction matrix) and T (face u_z -> film nodes: unit P2 face
   values interpolated onto the film), then C two ways:
   a. many right-hand sides: the body's own MUMPS factor, ``Mat.matSolve`` on dense blocks
      of B (``BLOCK`` columns), C = T X;
   b. MUMPS's Schur complement onto the face's (z) or (z, x) displacement dofs: petsc4py
      3.25 wraps neither ``MatFactorSetSchurIS`` nor ``MatFactorCreateSchurComplement`` (nor
      ``MatGetFactor``), so they are called through ctypes on the factor that
      ``PC.setFactorSetUpSolverType`` creates, before the factorization; then the dense
      Schur complement S (m x m, or 2m x 2m) is LU-factored (LAPACK) and C = T S^-1 B_face;
3. checks: C_n sigma + C_t tau against ``face_deflection(sigma, tau)`` for random nodal
   stresses; reciprocity ``|M C - (M C)^T| / |M C|`` (M the film's lumped mass); (a) against
   (b); the adjoint transfer back ``T' = M^-1 B^T`` (``adjoint_*``: symmetric ``M C'``) against
   ``C``;
4. one table; the SVD spectrum of C_n (modes above 1e-3, 1e-6 of the largest).

Run (from the checkout; serial; BLAS on one thread):

    nice -n 5 .venv/bin/python benchmarks/face_compliance.py [--cases block1:4,block4:4,...]
        [--schur z|zx] [-o results/benchmarks/face_compliance.json]

``--case SCENE:MESH_SIZE`` runs one case and prints its JSON line (what the driver calls in a
subprocess per case, so that each case's memory is returned).
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import ctypes  # noqa: E402
import json  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from treadsim.fem import MPI, PETSc, dolfinx  # noqa: E402

import scipy.linalg  # noqa: E402
import scipy.sparse  # noqa: E402
import ufl  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = {"block1": ROOT / "studies" / "scenes" / "protocol_block1.toml",
          "block4": ROOT / "studies" / "scenes" / "protocol_block4.toml"}
DEFAULT_CASES = ["block1:4", "block1:2", "block1:1", "block1:0.5", "block4:4", "block4:2"]
BLOCK = 256
"""Right-hand sides per dense MUMPS multi-RHS solve."""
MEMORY_GB = 24.0
TIME_LIMIT_S = 600.0


# --- PETSc calls petsc4py does not wrap ------------------------------------------------------
def _libpetsc():
    import dolfinx_solver

    lib = Path(dolfinx_solver.__file__).parent / "lib"
    path = next(lib.glob("libpetsc.so*"))
    return ctypes.CDLL(str(path))  # the process's own copy (same soname: already loaded)


def _check(code: int, what: str) -> None:
    if code != 0:
        raise RuntimeError(f"{what} returned PETSc error {code}")


def schur_complement(A, indices: np.ndarray) -> tuple[np.ndarray, float, float]:
    """MUMPS LU of ``A`` with the Schur complement onto ``indices`` (sorted): returns the dense
    S (in the order of ``indices``), the factorization's seconds and the copy's seconds."""
    lib = _libpetsc()
    ksp = PETSc.KSP().create(A.comm)
    ksp.setOperators(A)
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType("lu")
    pc.setFactorSolverType("mumps")
    pc.setFactorSetUpSolverType()
    F = pc.getFactorMatrix()
    iset = PETSc.IS().createGeneral(indices.astype(PETSc.IntType), comm=A.comm)
    _check(lib.MatFactorSetSchurIS(ctypes.c_void_p(F.handle), ctypes.c_void_p(iset.handle)),
           "MatFactorSetSchurIS")
    start = time.perf_counter()
    ksp.setUp()
    factor_s = time.perf_counter() - start
    start = time.perf_counter()
    S = ctypes.c_void_p()
    status = ctypes.c_int()
    _check(lib.MatFactorCreateSchurComplement(ctypes.c_void_p(F.handle), ctypes.byref(S),
                                              ctypes.byref(status)),
           "MatFactorCreateSchurComplement")
    r, c = ctypes.c_int32(), ctypes.c_int32()
    _check(lib.MatGetSize(S, ctypes.byref(r), ctypes.byref(c)), "MatGetSize")
    rows, cols = r.value, c.value
    ptr = ctypes.POINTER(ctypes.c_double)()
    _check(lib.MatDenseGetArrayRead(S, ctypes.byref(ptr)), "MatDenseGetArrayRead")
    dense = np.ctypeslib.as_array(ptr, shape=(cols, rows)).T.copy()  # column-major
    _check(lib.MatDenseRestoreArrayRead(S, ctypes.byref(ptr)), "MatDenseRestoreArrayRead")
    _check(lib.MatDestroy(ctypes.byref(S)), "MatDestroy")
    copy_s = time.perf_counter() - start
    ksp.destroy()
    iset.destroy()
    return dense, factor_s, copy_s


# --- the case ---------------------------------------------------------------------------------
def build(name: str, mesh_size: float):
    """The scene's film pad and 3D body as ``effects.block = "elastic"`` builds them
    (``solvers/structures.py``), standing, a full film."""
    from treadsim.geometry import build_pad
    from treadsim.geometry.extrude import pad_body
    from treadsim.problem import resolve
    from treadsim.scene import load_scene
    from treadsim.solvers.elastic_film import ELASTIC_LAYERS, ElasticFilm

    scene = load_scene(SCENES[name], ["sliding.velocity=0", "effects.block=elastic",
                                      "effects.cavitation=none",
                                      f"numerics.mesh_size={mesh_size}"])
    problem = resolve(scene)
    s = problem.scene
    comm = MPI.COMM_WORLD
    pad = build_pad(s.geometry, s.numerics, comm)
    body = pad_body(s.geometry, s.numerics, s.rubber.thickness, ELASTIC_LAYERS, comm)
    film = ElasticFilm(pad, body, problem.closures, s.fluid.viscosity, s.load.nominal_pressure,
                       s.rubber.youngs_modulus, s.rubber.poisson_ratio, s.rubber.thickness)
    return film


def maps(film):
    """B_z, B_x (monolithic load vectors per unit film nodal normal / tangential stress,
    sparse, n_K x n_f), T (film nodes per unit u_z at the face's P2 nodes, sparse n_f x m) and
    the face's monolithic z and x dof indices (m each), from the same non-matching
    interpolations as ``face_deflection``."""
    body = film.body
    V, Vs = body.V, body.Vs
    n_f = len(film._sigma.x.array)
    nV = V.dofmap.index_map.size_local  # serial: no ghosts
    # film P1 -> body P1 (on the cells at the lower face): I_b, n_Vs x n_f
    rows, cols, vals = [], [], []
    unit = film._sigma
    for j in range(n_f):
        unit.x.array[:] = 0.0
        unit.x.array[j] = 1.0
        body.sigma_n.x.array[:] = 0.0
        body.sigma_n.interpolate_nonmatching(unit, film._body_cells, film._to_body)
        nz = np.flatnonzero(body.sigma_n.x.array)
        rows.append(nz)
        cols.append(np.full(len(nz), j))
        vals.append(body.sigma_n.x.array[nz].copy())
    body.sigma_n.x.array[:] = 0.0
    I_b = scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                          np.concatenate(cols))),
                                  shape=(len(body.sigma_n.x.array), n_f))
    # traction matrices: int s v_z ds, int s v_x ds (test V, trial Vs), on the lower face
    s, v = ufl.TrialFunction(Vs), ufl.TestFunction(V)
    B = []
    for comp in (2, 0):
        Mp = dolfinx.fem.petsc.assemble_matrix(dolfinx.fem.form(s * v[comp] * body._ds_lower))
        Mp.assemble()
        M = scipy.sparse.csr_matrix(Mp.getValuesCSR()[::-1], shape=Mp.getSize())
        Mp.destroy()  # rows: V's blocked dofs (3 per node), cols: Vs dofs
        B.append(scipy.sparse.csr_matrix(M @ I_b))
    n_K = body.dofs
    B = [scipy.sparse.vstack([b, scipy.sparse.csr_matrix((n_K - b.shape[0], n_f))]).tocsr()
         for b in B]  # monolithic: V's 3 nV dofs first, then Q's (serial)
    # the face's P2 nodes of V, and V's node of each dof of the scalar P2 space _uz
    fdim = 2
    lower = np.unique(np.concatenate([body.body.facet_tags.find(t) for n, (d, t)
                                      in body.body.groups.items()
                                      if d == 2 and (n == "blocks"
                                                     or n.startswith("channels_"))]))
    face_nodes = np.sort(dolfinx.fem.locate_dofs_topological(V, fdim, lower))
    probe = dolfinx.fem.Function(V)
    probe.x.array[2::3] = np.arange(nV, dtype=float)
    film._uz.interpolate(probe.sub(2))
    node_of = np.rint(film._uz.x.array).astype(np.int64)
    scalar_of = np.empty(nV, dtype=np.int64)
    scalar_of[node_of] = np.arange(len(node_of))
    # T: unit u_z at each face node -> film nodes
    rows, cols, vals = [], [], []
    for k, node in enumerate(face_nodes):
        film._uz.x.array[:] = 0.0
        film._uz.x.array[scalar_of[node]] = 1.0
        film._face.x.array[:] = 0.0
        film._face.interpolate_nonmatching(film._uz, film._film_cells, film._to_film)
        nz = np.flatnonzero(np.abs(film._face.x.array) > 1e-14)
        rows.append(nz)
        cols.append(np.full(len(nz), k))
        vals.append(film._face.x.array[nz].copy())
    T = scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                        np.concatenate(cols))),
                                shape=(n_f, len(face_nodes)))
    # the parts of B off the face (none expected) are reported
    z_dofs, x_dofs = 3 * face_nodes + 2, 3 * face_nodes
    return B, T, z_dofs, x_dofs


def case(name: str, mesh_size: float, schur: str = "zx") -> dict:
    comm = MPI.COMM_WORLD
    assert comm.size == 1, "serial only"
    out = {"case": f"{name}:{mesh_size:g}", "scene": name, "mesh_size": mesh_size}
    start = time.perf_counter()
    film = build(name, mesh_size)
    out["build_s"] = time.perf_counter() - start
    body = film.body
    n_f = len(film._sigma.x.array)
    rng = np.random.default_rng(24)
    sigma, tau = rng.uniform(0.0, 2e5, n_f), rng.uniform(-5e4, 5e4, n_f)
    # one body solve: the first (assembly + factorization) and a repeat (back-substitution)
    start = time.perf_counter()
    film.face_deflection(sigma, tau)
    out["first_solve_s"] = time.perf_counter() - start
    start = time.perf_counter()
    w_ref = film.face_deflection(sigma, tau)
    out["solve_s"] = time.perf_counter() - start
    w_n = film.face_deflection(sigma)
    start = time.perf_counter()
    B, T, z_dofs, x_dofs = maps(film)
    out["maps_s"] = time.perf_counter() - start
    m = len(z_dofs)
    out.update(n_f=n_f, body_dofs=body.dofs, face_p2_nodes=m,
               b_off_face=float(abs(B[0][np.setdiff1d(np.arange(B[0].shape[0]), z_dofs)]).sum()
                                / abs(B[0]).sum()))
    # (a) many right-hand sides on the body's own factor
    A = body._problem.A
    F = body._problem.solver.getPC().getFactorMatrix()
    n_K = body.dofs
    loads = scipy.sparse.hstack(B).tocsc()  # n_K x 2 n_f: normal, then tangential
    start = time.perf_counter()
    Xz = np.empty((m, loads.shape[1]))
    for j0 in range(0, loads.shape[1], BLOCK):
        cols = loads[:, j0:j0 + BLOCK].toarray()
        nb = cols.shape[1]
        Bd = PETSc.Mat().createDense((n_K, nb), array=np.asfortranarray(cols), comm=comm)
        Xd = PETSc.Mat().createDense((n_K, nb), comm=comm)
        Xd.setUp()
        F.matSolve(Bd, Xd)
        X = Xd.getDenseArray(readonly=True)
        Xz[:, j0:j0 + nb] = X[z_dofs, :]
        Bd.destroy()
        Xd.destroy()
    out["rhs_solves_s"] = time.perf_counter() - start
    start = time.perf_counter()
    Ca = T @ Xz
    out["rhs_map_s"] = time.perf_counter() - start
    Cn, Ct = Ca[:, :n_f], Ca[:, n_f:]
    out["a_total_s"] = out["maps_s"] + out["rhs_solves_s"] + out["rhs_map_s"]
    # checks against face_deflection
    out["a_vs_face_deflection"] = float(np.linalg.norm(Cn @ sigma + Ct @ tau - w_ref)
                                        / np.linalg.norm(w_ref))
    out["a_normal_vs_face_deflection"] = float(np.linalg.norm(Cn @ sigma - w_n)
                                               / np.linalg.norm(w_n))
    Mn = film.lumped_mass[:, None] * Cn
    out["reciprocity_MC"] = float(np.linalg.norm(Mn - Mn.T) / np.linalg.norm(Mn))
    start = time.perf_counter()
    for _ in range(10):
        Cn @ sigma
    out["matvec_s"] = (time.perf_counter() - start) / 10
    out["C_n_MB"] = Cn.nbytes / 2**20
    # what a monolithic Newton with C as a dense block would factor per iteration: a dense
    # n_f x n_f LU (LAPACK, one thread)
    start = time.perf_counter()
    scipy.linalg.lu_factor(np.eye(n_f) + Cn / np.abs(Cn).max(), check_finite=False)
    out["dense_lu_s"] = time.perf_counter() - start
    # (b) MUMPS Schur complement onto the face's z (or z and x) dofs
    idx = z_dofs if schur == "z" else np.concatenate([z_dofs, x_dofs])
    order = np.argsort(idx)
    sorted_idx = idx[order]
    try:
        start = time.perf_counter()
        S_sorted, out["schur_factor_s"], out["schur_copy_s"] = schur_complement(A, sorted_idx)
        inv = np.empty_like(order)
        inv[order] = np.arange(len(order))
        S = S_sorted[np.ix_(inv, inv)]  # back to idx's order
        del S_sorted
        out["schur_symmetry"] = float(np.linalg.norm(S - S.T) / np.linalg.norm(S))
        t1 = time.perf_counter()
        lu = scipy.linalg.lu_factor(S, overwrite_a=True, check_finite=False)
        out["schur_lu_s"] = time.perf_counter() - t1
        t1 = time.perf_counter()
        rhs = loads[idx, :].toarray() if schur == "zx" else B[0][idx, :].toarray()
        Y = scipy.linalg.lu_solve(lu, rhs, check_finite=False)[:m]
        Cb = T @ Y  # Y: the face's u_z (m rows)
        out["schur_solve_map_s"] = time.perf_counter() - t1
        out["b_total_s"] = out["maps_s"] + time.perf_counter() - start
        out["schur_size"] = len(idx)
        out["schur_MB"] = len(idx) ** 2 * 8 / 2**20
        out["b_vs_a"] = float(np.linalg.norm(Cb[:, :n_f] - Cn) / np.linalg.norm(Cn))
        if schur == "zx":
            out["b_vs_a_tangential"] = float(np.linalg.norm(Cb[:, n_f:] - Ct)
                                             / np.linalg.norm(Ct))
        out["b_normal_vs_face_deflection"] = float(np.linalg.norm(Cb[:, :n_f] @ sigma - w_n)
                                                   / np.linalg.norm(w_n))
        # the adjoint transfer back, T' = M^-1 B^T (w_i: the face's u_z tested with the
        # body's image of film hat function i, over its lumped mass), in place of T (point
        # values): M C' = B^T K^-1 B is symmetric
        rhs_b = rhs[:, :n_f]
        Yn = Y[:, :n_f] if Y.shape[1] > n_f else Y
        Cc = (rhs_b[:m].T @ Yn) / film.lumped_mass[:, None]
        Mc = film.lumped_mass[:, None] * Cc
        out["adjoint_reciprocity_MC"] = float(np.linalg.norm(Mc - Mc.T) / np.linalg.norm(Mc))
        out["adjoint_vs_C_n"] = float(np.linalg.norm(Cc - Cn) / np.linalg.norm(Cn))
        out["adjoint_vs_face_deflection"] = float(np.linalg.norm(Cc @ sigma - w_n)
                                                  / np.linalg.norm(w_n))
        del Cc, Mc
        del S, lu, Y, Cb
    except Exception as e:  # noqa: BLE001 - reported
        out["schur_error"] = f"{type(e).__name__}: {e}"
    # the spectrum of C_n (symmetrised in the lumped-mass inner product)
    start = time.perf_counter()
    r = np.sqrt(film.lumped_mass)
    sym = (r[:, None] * Cn) / r[None, :]
    sv = np.linalg.svd(0.5 * (sym + sym.T), compute_uv=False)
    out["svd_s"] = time.perf_counter() - start
    out["modes_1e-1"] = int(np.sum(sv > 1e-1 * sv[0]))
    out["modes_1e-2"] = int(np.sum(sv > 1e-2 * sv[0]))
    out["modes_1e-3"] = int(np.sum(sv > 1e-3 * sv[0]))
    out["modes_1e-6"] = int(np.sum(sv > 1e-6 * sv[0]))
    out["modes_1e-9"] = int(np.sum(sv > 1e-9 * sv[0]))
    out["sv_ratio_last"] = float(sv[-1] / sv[0])
    # the non-local remainder that the coupling iterates on: C_n - diag(h0 / E_eff), the
    # Winkler layer's local compliance taken out
    rem = sym - np.diag(film._layer_compliance)
    sr = np.linalg.svd(0.5 * (rem + rem.T), compute_uv=False)
    out["remainder_norm"] = float(sr[0] / sv[0])
    out["remainder_modes_1e-2"] = int(np.sum(sr > 1e-2 * sv[0]))
    out["remainder_modes_1e-3"] = int(np.sum(sr > 1e-3 * sv[0]))
    out["remainder_modes_1e-6"] = int(np.sum(sr > 1e-6 * sv[0]))
    out["max_rss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    film.close()
    return out


HEADER = ("| case | n_f | body dofs | face P2 nodes m | first solve s (factor) | one solve s "
          "| C by (a) s: maps + multi-RHS | C by (b) s: Schur factor + dense LU + solve "
          "| (a) / (b) in one solves | C_n MB (S MB) | C_n sigma ms | dense LU of C_n s "
          "| C sigma vs face_deflection | reciprocity | SVD modes > 1e-1 / 1e-6 |")


def _row(r: dict) -> str:
    b = r.get("b_total_s")
    bs = (f"{b:.3g}: {r['schur_factor_s'] + r['schur_copy_s']:.3g} + {r['schur_lu_s']:.3g} + "
          f"{r['schur_solve_map_s']:.3g}" if b is not None else "failed")
    return (f"| {r['case']} | {r['n_f']:,} | {r['body_dofs']:,} | {r['face_p2_nodes']:,} | "
            f"{r['first_solve_s']:.3g} | {r['solve_s']:.3g} | "
            f"{r['a_total_s']:.3g}: {r['maps_s']:.3g} + {r['rhs_solves_s']:.3g} | {bs} | "
            f"{r['a_total_s'] / r['solve_s']:.0f} / "
            + (f"{b / r['solve_s']:.0f}" if b is not None else "-") + " | "
            f"{r['C_n_MB']:.3g} ({r.get('schur_MB', 0):.3g}) | {r['matvec_s'] * 1e3:.3g} | "
            f"{r['dense_lu_s']:.3g} | "
            f"{max(r['a_vs_face_deflection'], r.get('b_normal_vs_face_deflection', 0)):.0e} | "
            f"{r['reciprocity_MC']:.3f} | {r['modes_1e-1']} / {r['modes_1e-6']} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=",".join(DEFAULT_CASES))
    parser.add_argument("--case")
    parser.add_argument("--schur", choices=("z", "zx"), default="zx")
    parser.add_argument("-o", "--output", default="results/benchmarks/face_compliance.json")
    parser.add_argument("--table", help="print the table of a JSON file written before")
    args = parser.parse_args()
    if args.table:
        rows = json.loads(Path(args.table).read_text())
        print(HEADER)
        print("|" + "---|" * (HEADER.count(" | ") + 1))
        for r in rows:
            print(_row(r))
        return
    if args.case:
        name, size = args.case.split(":")
        print(json.dumps(case(name, float(size), args.schur)))
        return
    rows = []
    for c in args.cases.split(","):
        done = subprocess.run([sys.executable, __file__, "--case", c, "--schur", args.schur],
                              capture_output=True, text=True)
        if done.returncode != 0:
            print(f"{c}: failed\n{done.stderr[-2000:]}", file=sys.stderr)
            continue
        rows.append(json.loads(next(line for line in reversed(done.stdout.splitlines())
                                    if line.startswith("{"))))
        print(json.dumps(rows[-1]), flush=True)
    print("\n" + HEADER)
    print("|" + "---|" * (HEADER.count(" | ") + 1))
    for r in rows:
        print(_row(r))
    path = Path(args.output)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
