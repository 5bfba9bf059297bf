"""A small sample of the fuzz tier (tests/fuzz) in the core tier: 300 seeded mutations of the
real files through the readers and writers; only OrigamiError may escape, and every file read
round-trips through FOLD and OBJ unchanged."""
import importlib.util
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "fuzzlib", Path(__file__).resolve().parents[1] / "fuzz" / "fuzzlib.py")
fuzzlib = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzzlib)


def test_fuzz_sample():
    if not fuzzlib.EXTERNAL.is_dir():
        pytest.skip(f"shared data missing: {fuzzlib.EXTERNAL}")
    report = fuzzlib.run(300, seed=5)
    assert report["cases"] == 300 and report["valid"] > 15 and report["error"] > 15
    assert not report["failures"], report["failures"][:10]


def test_mutators_are_deterministic():
    import random
    data = b'{"vertices_coords": [[0, 0], [1, 0], [1, 1]], "faces_vertices": [[0, 1, 2]]}'
    a = [fuzzlib.mutate("x.fold", data, random.Random(3)) for _ in range(5)]
    b = [fuzzlib.mutate("x.fold", data, random.Random(3)) for _ in range(5)]
    assert a == b and any(x != data for x in a)
