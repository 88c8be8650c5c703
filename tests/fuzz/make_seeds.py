"""Write the fuzz targets' seed corpus (tests/fuzz/corpus/): one small valid input of each shape a parser
meets. Committed; run again only to change the seeds: .venv/bin/python -m tests.fuzz.make_seeds"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np

import ptm
from tests.fuzz.targets import CORPUS
from tests.helpers import random_ptm


def main() -> None:
    rng = np.random.default_rng(5)
    lrgb = random_ptm(rng, 3, 4)
    small = random_ptm(rng, 8, 8)
    seeds = {
        "ptm": {"lrgb.ptm": ptm.encode_ptm(lrgb), "lrgb_1.1.ptm": ptm.encode_ptm(lrgb, "LRGB", "PTM_1.1"),
                "rgb.ptm": ptm.encode_ptm(random_ptm(rng, 3, 4, "RGB")),
                "lum.ptm": ptm.encode_ptm(lrgb.replace(rgb=np.full((3, 4, 3), 255, np.uint8)), "LUM"),
                "lut.ptm": ptm.encode_ptm(ptm.palettise(lrgb, 5), "PTM_LUT"),
                "c_lut.ptm": ptm.encode_ptm(ptm.palettise(lrgb, 5, colour_in_table=True), "PTM_C_LUT"),
                "jpeg_lrgb.ptm": ptm.encode_ptm(small, "JPEG_LRGB", max_error=4),
                "jpeg_rgb.ptm": ptm.encode_ptm(random_ptm(rng, 8, 8, "RGB"), "JPEG_RGB", max_error=4),
                "jpegls_lrgb.ptm": ptm.encode_ptm(small, "JPEGLS_LRGB", near=1, max_error=0),
                "jpegls_rgb.ptm": ptm.encode_ptm(random_ptm(rng, 8, 8, "RGB"), "JPEGLS_RGB", near=0)},
        "lp": {"paths.lp": b"3\na.png 0 0 1\nb.png 0.5 0 0.8\nc.png 0 -0.5 0.8\n",
               "bare.lp": b"0 0 1\n0.5 0.1 0.8\n-0.3 0.4 0.9\n", "crlf.lp": b"2\r\nx.jpg 1e-3 0 1\r\ny.jpg 0 1 1\r\n"},
        "sweep": {"grid.toml": (Path(__file__).resolve().parents[2] / "examples" / "sweep-small.toml").read_bytes(),
                  "random.toml": b"base = 'vlsi'\nmode = 'random'\nsamples = 3\nseed = 2\n[fields]\n"
                                 b"weight_bits = {from = 8, to = 16, step = 2}\nlum_round = ['TRN', 'RND']\n"
                                 b"[[inputs]]\nsynthetic = { width = 16, height = 12, lights = 8 }\n"
                                 b"[lights]\nkind = 'random'\ncount = 4\n"},
        "manifest": {},
    }
    import golden
    import rtl_model

    with tempfile.TemporaryDirectory() as d:
        golden.generate(rtl_model.preset("mmx16"), Path(d) / "e", seed=1, count=4)
        seeds["manifest"]["evaluation.json"] = (Path(d) / "e" / "manifest.json").read_bytes()
        for name, preset in (("normals", "normals-table"), ("gain", "gain"), ("specular", "specular-squaring"),
                             ("mip", "mip"), ("lookup", "vlsi-lut")):
            cfg = rtl_model.STAGES[name].preset(preset)
            golden.generate_stage_set(name, cfg, Path(d) / name, seed=1, count=4)
            m = json.loads((Path(d) / name / "manifest.json").read_text())
            if name == "lookup":  # the texel list is long: a few of them keep the seed small
                for form in m["forms"].values():
                    form["texels"] = form["texels"][:8]
            m["files"] = dict(sorted(m["files"].items())[:6])
            seeds["manifest"][f"{name}.json"] = json.dumps(m, indent=1).encode()
    for target, files in seeds.items():
        (CORPUS / target).mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (CORPUS / target / name).write_bytes(data)
    print(f"wrote {sum(len(f) for f in seeds.values())} seeds to {CORPUS}")


if __name__ == "__main__":
    main()
