"""The sdist carries the suite and what it reads, and a fast subset passes from an unpacked sdist
(importing the unpacked sources, not this checkout); the licence is in the metadata."""

from __future__ import annotations

import subprocess
import sys
import tarfile

import pytest

from tests.helpers import REPO

pytestmark = pytest.mark.slow
SUBSET = ["tests/test_ptm_container.py", "tests/test_ptm_lp.py", "tests/test_rtl_model_config.py",
          "tests/test_rtl_model_formats.py", "tests/test_golden_generate.py", "tests/test_hdl_rtl.py::"
          "test_drawn_configs_generate_lint_clean_rtl", "tests/test_docs_examples.py",
          # the scalar oracles on two architectures, not all five (the suite runs them all; here they only show
          # the oracles and the golden sets work from the sdist): 7 s less
          "-k", "not scalar_oracles or [mmx] or [vlsi-texel]"]


def test_the_sdist_runs_its_tests(tmp_path):
    r = subprocess.run([sys.executable, "-m", "build", "--sdist", "--outdir", str(tmp_path / "dist"), str(REPO)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    (sdist,) = (tmp_path / "dist").glob("ptmsim-*.tar.gz")
    with tarfile.open(sdist) as tar:
        names = tar.getnames()
        tar.extractall(tmp_path / "x", filter="data")
    root = tmp_path / "x" / sdist.name[: -len(".tar.gz")]
    for needed in ("LICENSE", "Makefile", ".ci/run", "tests/conftest.py", "tests/helpers.py", "tests/strategies.py",
                   "tests/oracle/mmx_datapath.c", "docs/datapath.md", "docs/examples/own_rtl/my_colour.sv",
                   "kernels/arch_mmx_wide.h", "rtl_model/arch/mmx_wide.py", "hdl/arch/vlsi.py", "hdl/stage/lookup.py",
                   "hdl/cmodel/ptm_model.c", "hdl/cmodel/ptm_dpi.c", "hdl/cmodel/stage_dpi.c.in"):
        assert f"{root.name}/{needed}" in names, needed
    pkg_info = (root / "PKG-INFO").read_text()
    assert "License: MIT" in pkg_info or "License-Expression: MIT" in pkg_info
    env = {"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    probe = subprocess.run([sys.executable, "-c", "import ptm, rtl_model.arch, hdl; print(ptm.__file__)"],
                           cwd=root, env=env, capture_output=True, text=True)
    assert probe.stdout.strip().startswith(str(root)), probe.stdout + probe.stderr
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *SUBSET], cwd=root,
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
