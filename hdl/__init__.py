"""hdl: SystemVerilog for every datapath, generated from its config's wire table; testbenches and tools.

`generate(cfg)` builds the RTL of any valid config (one builder per architecture in `hdl.arch`);
`write_design` writes it with its port map and a plain SystemVerilog testbench for golden sets.
Imports rtl_model and golden.
"""

from ._design import Design, generate, write_design

__all__ = ["Design", "generate", "write_design"]
