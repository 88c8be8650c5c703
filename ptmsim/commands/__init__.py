"""One module per command group of `ptmsim`, each with ``NAME``, ``HELP``, ``DESCRIPTION``,
``add_arguments(parser)`` and ``run(args)``; a group with actions (datapath, golden, hdl) adds its own
sub-parsers, each setting the ``run`` of its action. Commands parse their options and call one room
below; no logic lives here. `COMMANDS` is their order in ``ptmsim --help``."""

from . import (bench, brdf2ptm, bump2ptm, compress, datapath, devices, fit, golden, hdl, info, mip, normals, palettise, relight,
               report, sweep, synth, verify)

__all__ = ["COMMANDS"]

COMMANDS = (info, fit, relight, compress, palettise, bump2ptm, brdf2ptm, mip, normals, datapath, synth, verify, golden, hdl,
            bench, devices, sweep, report)
