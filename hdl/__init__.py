"""hdl: SystemVerilog for every datapath, generated from its config's wire table; testbenches and tools.

`generate(cfg)` builds the RTL of any valid config (one builder per architecture in `hdl.arch` and per
stage in `hdl.stage`, each registered in the one registry `BUILDERS` by the architecture or stage it builds);
`write_design` writes it with its port map and a plain SystemVerilog testbench for golden sets.
Imports rtl_model and golden.
"""

from .arch import BUILDERS, builder
from ._registry import cut_points
from . import stage  # noqa: F401  (the stages' builders register in the same registry)
from ._axis import axis_testbench, axis_top, axis_wrapper, run_axis_bench
from ._cocotb import run_cocotb
from ._design import Design, generate, write_design
from ._lint import lint
from ._plain import run_plain_bench
from ._sim import SIMULATORS, default_simulator, simulate
from ._synth import FLOWS, BackgroundSynthesis, synthesise, synthesise_many, yosys_version
from ._timing import PARTS, Timing, constraints, fpga_timing, port_bits, sdc, timing_search
from ._tools import verilator_for_cocotb, yosys_available

__all__ = ["cut_points", "axis_testbench", "axis_top", "axis_wrapper", "run_axis_bench", "BUILDERS", "builder", "Design", "FLOWS", "PARTS", "Timing", "constraints", "fpga_timing", "generate", "lint", "port_bits", "timing_search",
           "run_cocotb", "run_plain_bench", "sdc", "SIMULATORS", "default_simulator", "simulate", "BackgroundSynthesis", "synthesise", "synthesise_many",
           "verilator_for_cocotb", "write_design", "yosys_available", "yosys_version"]
