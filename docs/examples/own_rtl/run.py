"""Run the example: python run.py GOLDEN_DIR (Icarus Verilog; cocotb's Python runner)."""

import sys
from pathlib import Path

from cocotb_tools.runner import get_runner

here = Path(__file__).resolve().parent
runner = get_runner("icarus")
runner.build(sources=[here / "my_colour.sv"], hdl_toplevel="my_colour", build_dir=here / "sim_build", always=True)
runner.test(hdl_toplevel="my_colour", test_module="test_my_colour", build_dir=here / "sim_build", test_dir=here,
            extra_env={"GOLDEN_DIR": str(Path(sys.argv[1]).resolve())})
