"""golden: golden-vector generation, files, manifest and checking for RTL testbenches (the evaluation
datapaths, the normals datapath in `_normals`, the byte mip in `_mip`, the palette lookups in `_palette`, the diffuse-gain stage in `_gain`, the specular unit in `_specular`).

Imports rtl_model and ptm (kernels for the checker's second engine).
"""

from ._check import check_golden, config_from_manifest, read_manifest, validate_manifest
from ._generate import TOOL, VectorSet, build_vectors, default_ptm, generate, ptm_digest, write_golden
from ._hexfile import decode_hex, encode_hex, hex_digits
from ._mip import check_mip_golden, generate_mip
from ._gain import check_gain_golden, gain_config_dict, gain_config_from_dict, generate_gain
from ._normals import check_normals_golden, generate_normals
from ._palette import check_palette_golden, generate_palette, palette_digest
from ._scoreboard import expected_stages
from ._specular import check_specular_golden, generate_specular, specular_config_dict, specular_config_from_dict

__all__ = ["TOOL", "VectorSet", "build_vectors", "check_golden", "config_from_manifest", "decode_hex", "encode_hex",
           "expected_stages", "generate", "hex_digits", "read_manifest", "write_golden", "default_ptm", "ptm_digest",
           "validate_manifest", "check_normals_golden", "generate_normals", "check_mip_golden", "generate_mip",
           "check_palette_golden", "generate_palette", "palette_digest", "check_gain_golden", "generate_gain", "gain_config_dict", "gain_config_from_dict",
           "check_specular_golden", "generate_specular", "specular_config_dict", "specular_config_from_dict"]
