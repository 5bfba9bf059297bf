"""Fuzz tier: ORIGAMI_FUZZ_CASES (default 10,000) seeded mutations of the real files in
../shared/data/external through the readers and writers (see fuzzlib.py). Run with
``make test-fuzz`` or ``bash scripts/test.sh fuzz``; the core tier runs a small sample
(tests/core/test_fuzz_sample.py)."""
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import fuzzlib  # noqa: E402

N_CASES = int(os.environ.get("ORIGAMI_FUZZ_CASES", "10000"))
SEED = int(os.environ.get("ORIGAMI_FUZZ_SEED", "20261221"))


def test_fuzz_readers_and_writers(tmp_path):
    if not fuzzlib.EXTERNAL.is_dir():
        pytest.skip(f"shared data missing: {fuzzlib.EXTERNAL}")
    report = fuzzlib.run(N_CASES, seed=SEED, keep_failures=tmp_path / "failures")
    print(f"\nfuzz: {report['cases']} cases (seed {SEED}): {report['valid']} valid and "
          f"round-tripped, {report['error']} refused with an OrigamiError, "
          f"{len(report['failures'])} broken promises")
    assert report["cases"] == N_CASES
    assert report["valid"] > N_CASES // 20 and report["error"] > N_CASES // 20   # both kinds
    assert not report["failures"], "\n".join(
        f"case {k} (from {name}): {what}" for k, name, what in report["failures"][:30])
