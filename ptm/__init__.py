"""ptm: the domain. The `Ptm` container, `.ptm` / `.lp` I/O, fitting, the
float64 reference relighting, the seed's reflectance operations (normals, and
normals fitted to the PTM sampled over the hemisphere, diffuse gain, specular
enhancement; RTIViewer's own in float32), mip-maps, palettes (K-means by scikit-learn), bump maps as PTMs, synthetic captures.

Knows nothing of fixed point; imports numpy and Pillow, and the codec and clustering libraries
(imagecodecs for JPEG-LS, scikit-learn for K-means) where a format or palette needs them.
"""

from ._atomic import (OUTPUT_KINDS, OUTPUT_MARKER, atomic_directory, atomic_path, atomic_write_bytes, check_output,
                      claim_directory, refuse_inputs_inside, write_png)
from ._container import N_COEFFS, TERM_NAMES, Ptm
from ._errors import PtmError
from ._files import open_regular, read_regular
from ._fit import MAX_CONDITION, Capture, FloatPtm, LightSolver, fit, fit_error, fit_ptm, light_terms, load_capture, quantise
from ._params import ParamSet, parse_params, read_lights_or_params, read_params, write_params
from ._synth_params import PARAM_KINDS, synth_params, write_param_capture
from ._lp import LightSet, parse_lp, read_lp, write_lp
from ._ptmfile import (
    DEFAULT_MAX_TEXELS,
    READABLE_FORMATS,
    VERSIONS,
    WRITABLE_FORMATS,
    JpegHeader,
    PtmHeader,
    canonical_format,
    encode_ptm,
    parse_ptm,
    read_ptm,
    max_texels,
    read_ptm_header,
    write_ptm,
)
from ._compress import candidate_encodings, compression_lights, smallest_encoding
from ._brdf import BRDF_MODELS, Brdf, brdf_compare, brdf_fit_error, brdf_ptm, brdf_shade, brdf_table, conductor_fresnel
from ._bump import (bump_fit_error, bump_lights, bump_ptm, bump_table, normals_from_bytes, normals_from_height,
                    read_bump_map, shade)
from ._palette import MAX_ENTRIES, PALETTE_SAMPLE, Palette, palettise
from ._mip import MIP_METHODS, box_mean, box_sum, mip_level, mip_levels
from ._reflectance import (MAX_DIFFUSE_GAIN, NORMAL_PATHS, SPECULAR_MODELS, Normals, angular_error, diffuse_gain,
                           diffuse_gain_ptm, half_vector, light_vector, luminance_coefficients, normal_map_bytes, normals,
                           photometric_stereo, specular, specular_power)
from ._normals_fit import NORMAL_METHODS, hemisphere_lights, normals_by, normals_lstsq, normals_robust
from ._jpview import (NORMAL_PATHS as JPVIEW_NORMAL_PATHS, JPVIEW_GAIN, JPVIEW_SPECULAR, jpview_coefficients, jpview_diffuse_gain, jpview_normal_map,
                      jpview_normals, jpview_specular, jpview_specular_parameters)
from ._rtiviewer_ops import (NORMAL_PATHS as RTIVIEWER_NORMAL_PATHS, POW_MODES, RTIVIEWER_GAIN, RTIVIEWER_SPECULAR, rtiviewer_diffuse_gain, rtiviewer_gain_slider,
                             rtiviewer_normal_map, rtiviewer_normals, rtiviewer_slider_fraction, rtiviewer_specular,
                             rtiviewer_specular_parameters)
from ._relight import MAX_LIGHT, PROFILES, Relighting, evaluate_polynomial, parse_light, relight, relight_float
from ._synth import SYNTH_SIZES, SYNTH_EXPOSURE, Surface, dome_lights, render_capture, shadow_mask, specular_term, synth_capture, synth_surface, write_capture

__all__ = [
    "SYNTH_SIZES",
    "OUTPUT_KINDS", "check_output", "refuse_inputs_inside",
    "open_regular", "read_regular",
    "N_COEFFS", "TERM_NAMES", "Ptm", "PtmError",
    "OUTPUT_MARKER", "atomic_directory", "atomic_path", "claim_directory", "atomic_write_bytes", "write_png",
    "Capture", "FloatPtm", "LightSolver", "MAX_CONDITION", "fit", "fit_error", "fit_ptm", "light_terms", "load_capture", "quantise",
    "ParamSet", "parse_params", "read_lights_or_params", "read_params", "write_params",
    "PARAM_KINDS", "synth_params", "write_param_capture",
    "LightSet", "parse_lp", "read_lp", "write_lp",
    "DEFAULT_MAX_TEXELS", "max_texels", "READABLE_FORMATS", "VERSIONS", "WRITABLE_FORMATS", "JpegHeader", "PtmHeader", "canonical_format",
    "encode_ptm", "parse_ptm", "read_ptm", "read_ptm_header", "write_ptm",
    "MAX_LIGHT", "PROFILES", "Relighting", "evaluate_polynomial", "parse_light", "relight", "relight_float",
    "candidate_encodings", "compression_lights", "smallest_encoding",
    "BRDF_MODELS", "Brdf", "brdf_compare", "brdf_fit_error", "brdf_ptm", "brdf_shade", "brdf_table", "conductor_fresnel",
    "bump_fit_error", "bump_lights", "bump_ptm", "bump_table", "normals_from_bytes", "normals_from_height", "shade",
    "read_bump_map",
    "MAX_ENTRIES", "PALETTE_SAMPLE", "Palette", "palettise",
    "MIP_METHODS", "box_mean", "box_sum", "mip_level", "mip_levels",
    "MAX_DIFFUSE_GAIN", "NORMAL_PATHS", "Normals", "angular_error", "diffuse_gain", "diffuse_gain_ptm", "half_vector", "light_vector",
    "luminance_coefficients", "normal_map_bytes", "normals", "photometric_stereo", "specular", "specular_power", "SPECULAR_MODELS",
    "NORMAL_METHODS", "hemisphere_lights", "normals_by", "normals_lstsq", "normals_robust",
    "POW_MODES", "RTIVIEWER_NORMAL_PATHS", "RTIVIEWER_GAIN", "RTIVIEWER_SPECULAR", "rtiviewer_diffuse_gain", "rtiviewer_gain_slider",
    "rtiviewer_normal_map", "rtiviewer_normals", "rtiviewer_slider_fraction", "rtiviewer_specular",
    "rtiviewer_specular_parameters", "JPVIEW_NORMAL_PATHS", "JPVIEW_GAIN", "JPVIEW_SPECULAR", "jpview_coefficients", "jpview_diffuse_gain",
    "jpview_normal_map", "jpview_normals", "jpview_specular", "jpview_specular_parameters",
    "SYNTH_EXPOSURE", "Surface", "dome_lights", "render_capture", "shadow_mask", "specular_term", "synth_capture", "synth_surface", "write_capture",
]
