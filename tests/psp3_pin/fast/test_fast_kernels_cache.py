"""The kernels' numba cache is dropped when any kernel source changes, and kept otherwise."""

import pytest

from psp3_pin.fast import kernels


@pytest.fixture
def package(tmp_path):
    for name in (*kernels.KERNEL_MODULES, "layout"):
        (tmp_path / f"{name}.py").write_text(f"# {name}\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    return tmp_path


def entries(package):
    return sorted(p.name for p in (package / "__pycache__").iterdir() if p.suffix != ".sha256")


def fill(package):
    for name in ("_pose.pose-53.py311.nbi", "_dynamics.inverse_one-80.py311.1.nbc",
                 "other.f-1.py311.nbi", "layout.cpython-311.pyc"):
        (package / "__pycache__" / name).write_bytes(b"x")


def test_an_edit_of_another_kernel_file_drops_every_kernel_cache(package):
    fill(package)
    assert kernels.refresh_cache(package)  # no stamp yet: start clean
    assert entries(package) == ["layout.cpython-311.pyc", "other.f-1.py311.nbi"]
    fill(package)
    assert not kernels.refresh_cache(package)  # nothing changed: the cache is kept
    assert len(entries(package)) == 4
    (package / "_linalg.py").write_text("# _linalg, edited\n")  # a callee in another file
    assert kernels.refresh_cache(package)
    assert entries(package) == ["layout.cpython-311.pyc", "other.f-1.py311.nbi"]


def test_a_read_only_cache_is_left_alone(package, monkeypatch):
    fill(package)

    def refuse(*args, **kwargs):
        raise PermissionError("read-only")

    monkeypatch.setattr(type(package), "unlink", refuse)
    assert not kernels.refresh_cache(package)
    assert len(entries(package)) == 4


def test_load_refuses_an_unknown_module():
    with pytest.raises(ValueError, match="unknown kernel module"):
        kernels.load("os")
