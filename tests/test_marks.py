"""The ``mpi`` mark is enforced: a test that starts mpiexec without it fails."""

import pytest

import conftest
from conftest import require_mpi_mark, run_cli, run_python


class _Item:
    nodeid = "tests/test_x.py::test_x"

    def __init__(self, *marks):
        self.marks = marks

    def get_closest_marker(self, name):
        return next((m for m in self.marks if m.name == name), None)


def test_an_unmarked_item_fails_and_a_marked_one_passes():
    with pytest.raises(pytest.fail.Exception, match=r"test_x starts mpiexec but is not marked"):
        require_mpi_mark(_Item())
    with pytest.raises(pytest.fail.Exception, match="outside a running test"):
        require_mpi_mark(None)
    require_mpi_mark(_Item(pytest.mark.mpi.mark))


def test_this_unmarked_test_cannot_start_mpiexec(tmp_path):
    """The real path: the running item is this test, which has no ``mpi`` mark."""
    assert conftest._running is not None and conftest._running.name == \
        "test_this_unmarked_test_cannot_start_mpiexec"
    with pytest.raises(pytest.fail.Exception, match="test_this_unmarked_test_cannot_start"):
        run_cli("--help", ranks=2)
    script = tmp_path / "s.py"
    script.write_text("raise SystemExit(0)\n")
    with pytest.raises(pytest.fail.Exception, match="not marked @pytest.mark.mpi"):
        run_python(script, ranks=2)
    assert run_python(script).returncode == 0  # serial needs no mark


def test_no_test_file_spells_a_launcher_of_its_own():
    """A command naming ``mpiexec`` itself would skip ``conftest.mpiexec()`` and its check."""
    import ast

    found = []
    for path in sorted(conftest.ROOT.glob("tests/*.py")):
        if path.name in ("conftest.py", "test_marks.py"):  # the launcher; the names below
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and node.value.strip().split("/")[-1] in ("mpiexec", "mpirun", "srun"):
                found.append(f"{path.name}:{node.lineno}")
    assert not found, f"use conftest.mpiexec() (it checks the mpi mark): {found}"
