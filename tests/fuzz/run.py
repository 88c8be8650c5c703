"""Drive one fuzz target with atheris (libFuzzer, coverage-guided) from its committed seeds:

    .venv/bin/python -m tests.fuzz.run TARGET [--runs N] [--seconds S]

TARGET is one of ptm, lp, sweep, manifest (tests/fuzz/targets.py). A target that raises anything but a
PtmError stops the run, libFuzzer writing the input that did it as ./crash-*; the seeds are copied to a
temporary corpus, so the committed ones never change. `make soak` runs every target."""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("target", choices=["ptm", "lp", "sweep", "manifest"])
    ap.add_argument("--runs", type=int, default=20000, help="inputs to try (default 20000)")
    ap.add_argument("--seconds", type=int, default=0, help="stop after this long (default: no limit)")
    a = ap.parse_args(argv)
    try:
        import atheris
    except ImportError:
        raise SystemExit("atheris is not installed: `make soak` installs it") from None
    with atheris.instrument_imports(include=["ptm", "sweep", "golden", "rtl_model"]):
        import golden  # noqa: F401  (the targets import them when they first run: instrumented here)
        import ptm  # noqa: F401
        import sweep  # noqa: F401
        from tests.fuzz.targets import CORPUS, TARGETS
    target = TARGETS[a.target]
    work = Path(tempfile.mkdtemp(prefix=f"ptmsim_fuzz_{a.target}_"))
    shutil.copytree(CORPUS / a.target, work, dirs_exist_ok=True)
    flags = [f"-runs={a.runs}", "-max_len=65536"] + ([f"-max_total_time={a.seconds}"] if a.seconds else [])
    print(f"fuzzing {a.target}: {a.runs} runs from {len(list(work.iterdir()))} seeds", flush=True)
    atheris.Setup([sys.argv[0], *flags, str(work)], target)
    atheris.Fuzz()


if __name__ == "__main__":
    main(sys.argv[1:])
