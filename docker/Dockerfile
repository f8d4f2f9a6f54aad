# treadsim on Debian's FEniCSx: dolfinx 0.11, PETSc, MPI, gmsh all from Debian sid, no wheels.
#   docker build -f docker/Dockerfile -t treadsim .     (from the repository root)
#   docker run --rm treadsim                             (runs the test suite)
# docker/check-with-chroot.sh builds the same package set with mmdebstrap and runs the same
# steps in a chroot, for machines without a container engine. Keep the two in step: it reads
# the package list below (the lines between the PACKAGES markers).
FROM debian:sid

ARG DEBIAN_FRONTEND=noninteractive
# Debian's Open MPI refuses to run as root (the container's user) without the two
# OMPI_ALLOW_RUN_AS_ROOT*; mpi_yield_when_idle makes waiting ranks yield the CPU (under
# --cpus or on a shared host there are fewer free cores than Open MPI counts, and spinning
# ranks then starve each other).
ENV LANG=C.UTF-8 \
    MPLBACKEND=Agg \
    PIP_ROOT_USER_ACTION=ignore \
    OMPI_ALLOW_RUN_AS_ROOT=1 \
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    OMPI_MCA_rmaps_base_oversubscribe=1 \
    OMPI_MCA_mpi_yield_when_idle=1

# Open MPI is Debian's default MPI (mpi-default-bin): the one python3-mpi4py, PETSc and dolfinx
# are built against. Do not add mpich: it would compete for /usr/bin/mpiexec.
# python3-setuptools is the build backend (pip runs with --no-index --no-build-isolation: no
# PyPI); python3-venv lets tools/bootstrap work inside the image too.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
# PACKAGES-BEGIN
      python3-dolfinx-real \
      python3-gmsh \
      python3-meshio \
      python3-numpy \
      python3-scipy \
      python3-matplotlib \
      python3-pint \
      python3-rich \
      python3-pytest \
      python3-pip \
      python3-setuptools \
      python3-venv \
      openmpi-bin \
# PACKAGES-END
 && rm -rf /var/lib/apt/lists/*

WORKDIR /work
COPY . /work
# Editable on purpose: tests and `python3 -m treadsim` run from /work, where the source folder
# treadsim/ shadows an installed copy; the editable finder still maps treadsim.geometry ->
# geometry/ and treadsim.solvers -> solvers/ (a non-editable install fails there with "No module
# named treadsim.geometry"). --no-deps: every dependency is Debian's, above.
RUN python3 -m pip install --no-index --no-deps --no-build-isolation --break-system-packages -e . \
 && python3 -c "import treadsim.fem, treadsim.geometry, treadsim.solvers, dolfinx; print('dolfinx', dolfinx.__version__)"

CMD ["python3", "-m", "pytest", "-q"]
