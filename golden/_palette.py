"""Golden vectors for the palette lookup datapaths (rtl_model.lookup; docs/palettes.md): both forms
(colour per texel, ``lut.``; colour in the table, ``clut.``) of one palettised PTM, over a set of
frame lights. Per form: the table (per PTM), each frame's registers, every entry's wires per frame
(the K evaluations that fill the luminance RAM or the output table), and per frame the wires of a
set of texels (every entry's index at least once, colour bytes 0 and 255 among them); a $readmemh
file per wire and lane, a manifest, and the checker (regenerate and compare byte for byte, then the
OpenCL kernel's outputs for the same texels and frames). An RGB PTM's set has the same two forms of
its palette (`ptm.Palette`: an index per channel, or an entry per texel) and no colour files."""

from __future__ import annotations

import hashlib

import numpy as np

import ptm
from rtl_model import lookup

from ._generate import TOOL, default_ptm
from ._hexfile import decode_hex, encode_hex
from ._stage_set import StageSet, register

__all__ = ["PALETTE_SET", "palette_digest"]

#: Frame lights every set has: overhead, inside the disk, its rim, and beyond (where L saturates).
FIXED_LIGHTS = [(0.0, 0.0), (0.3, 0.2), (-0.6, 0.75), (0.9, -0.4), (1.7, 0.0)]
#: Seeded random frame lights in the unit disk added to them.
RANDOM_LIGHTS = 3
_FORMS = (("lut", False), ("clut", True))


def palette_digest(p: ptm.Ptm) -> str:
    """sha256 of a palettised PTM's content: size, scale, bias, the palette (table, colour, index) and
    the per-texel colour."""
    pal = p.palette
    kind = " RGB" if pal.kind == "RGB" else ""  # (LRGB digests as before RGB palettes existed)
    h = hashlib.sha256(f"palette {p.width}x{p.height} {pal.entries} {pal.colour_in_table}{kind}\n".encode())
    for a in (pal.table, pal.colour, pal.index, p.rgb, np.asarray(p.scale, "<f8"), np.asarray(p.bias, "<i8")):
        if a is not None:
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _inputs(seed: int, p: ptm.Ptm | None) -> dict[bool, ptm.Ptm]:
    """The PTM in both forms: its own palette where it has one (the other form palettised from its
    expansion with the same entry count), else both palettised with 256 entries and ``seed``."""
    base = default_ptm(seed) if p is None else p
    k = base.palette.entries if base.palette is not None else 256
    out = {}
    for in_table in (False, True):
        if base.palette is not None and base.palette.colour_in_table == in_table:
            out[in_table] = base
        else:
            out[in_table] = ptm.palettise(base.replace(palette=None), max(2, k), in_table, seed=seed % 2**31)
    return out


def _lights(seed: int) -> list[tuple[float, float]]:
    rng = np.random.default_rng(seed)
    r, t = np.sqrt(rng.uniform(0, 1, RANDOM_LIGHTS)), rng.uniform(0, 2 * np.pi, RANDOM_LIGHTS)
    return FIXED_LIGHTS + [(float(a * np.cos(b)), float(a * np.sin(b))) for a, b in zip(r, t)]


def _texels(q: ptm.Ptm, seed: int, count: int) -> np.ndarray:
    """Flat texel numbers: the first texel of every entry the index uses (an RGB LUT's: in any channel),
    the texels with a colour byte 0 or 255 (up to 64 of them; LRGB), then seeded random ones, ``count`` in
    all at least the first group."""
    index = q.palette.index
    per_texel = index.size // (q.width * q.height)
    _, first = np.unique(index.reshape(-1), return_index=True)
    first = first // per_texel
    ends = (np.flatnonzero(np.any((q.rgb.reshape(-1, 3) == 0) | (q.rgb.reshape(-1, 3) == 255), axis=1))[:64]
            if q.rgb is not None else np.zeros(0, np.int64))
    chosen = list(dict.fromkeys(first.tolist() + ends.tolist()))
    rest = np.setdiff1d(np.arange(q.width * q.height), chosen)
    extra = max(0, min(count - len(chosen), rest.size))
    chosen += np.sort(np.random.default_rng(seed).choice(rest, extra, replace=False)).tolist() if extra else []
    return np.array(chosen, np.int64)


def _columns(cfg: lookup.LookupConfig, q: ptm.Ptm, lights, texels) -> tuple[dict, dict]:
    """{stem: (wire, lane, values)} for one form, and its wires' formats (for the frame's shift of each
    frame: a shifted wire's format is recorded per frame in the manifest, the raw integers here)."""
    pal = q.palette
    cols: dict[str, list] = {}

    def add(stem, wire, lane, v):
        cols.setdefault(stem, [wire, lane, []])[2].append(np.asarray(v, np.int64).reshape(-1))

    table = pal.table.reshape(pal.entries, -1)  # an RGB C_LUT entry: 18 lanes, R's a0..a5 first
    for k in range(table.shape[1]):
        add(f"table_{k}", "table", k, table[:, k])
    if pal.colour is not None:
        for c in range(3):
            add(f"table_colour_{c}", "table_colour", c, pal.colour[:, c])
    shifts = []
    # the base's frame registers, each as its wire table names it (mmx16's bias and round_offset too)
    frame_wires = [w for w in lookup.lookup_wires(cfg, pal.colour_in_table, pal.kind == "RGB")
                   if w.when == "frame" and w.stage not in ("lum_table", "out_table")]
    for light in lights:
        ev = lookup.run_lookup(q, light, cfg, trace=True)
        fc = ev.registers["frame"]
        shifts.append(fc.shift)
        for w in frame_wires:
            value = np.asarray(fc.register(w.stage), np.int64).reshape(-1)
            for i in range(w.lanes):
                add(f"frame_{w.stage}_{i}" if w.lanes > 1 else f"frame_{w.stage}", w.stage, i, value[i:i + 1])
        for name, v in ev.registers["entries"].items():
            v = np.asarray(v).reshape(pal.entries, -1)
            for lane in range(v.shape[1]):
                add(f"entry_{name}_{lane}" if v.shape[1] > 1 else f"entry_{name}", name, lane, v[:, lane])
        if q.rgb is not None and not pal.colour_in_table:
            for c in range(3):
                add(f"texel_in_rgb_{c}", "rgb", c, q.rgb.reshape(-1, 3)[texels, c])
        for name, v in ev.stages.items():
            v = np.asarray(v).reshape(q.width * q.height, -1)[texels]
            for lane in range(v.shape[1]):
                add(f"texel_{name}_{lane}" if v.shape[1] > 1 else f"texel_{name}", name, lane, v[:, lane])
    return {s: (w, lane, np.concatenate(vs)) for s, (w, lane, vs) in cols.items()}, {"shifts": shifts}


def _build(cfg: lookup.LookupConfig, seed: int, count: int, p: ptm.Ptm | None, command: str):
    forms = _inputs(seed, p)
    lights = _lights(seed)
    files, meta, form_meta = {}, {}, {}
    for prefix, in_table in _FORMS:
        q = forms[in_table]
        texels = _texels(q, seed, count)
        cols, info = _columns(cfg, q, lights, texels)
        wires = {w.stage: w for w in lookup.lookup_wires(cfg, in_table, q.kind == "RGB")}
        for stem, (wire, lane, v) in sorted(cols.items()):
            w = wires.get(wire)
            bits, signed = (8, False) if w is None else (w.bits, w.signed)  # rgb: the texel's colour bytes
            role = stem.split("_")[0]
            head = [f"ptmsim golden vectors (palette lookup {cfg.name}, {prefix}): {stem}, "
                    f"{'signed' if signed else 'unsigned'} {bits} bits, two's complement masked, one value per line",
                    f"command: {command}", f"seed {seed}, {len(lights)} frames, {q.palette.entries} entries, "
                    f"{texels.size} texels per frame"]
            data = encode_hex(v, bits, head)
            name = f"{prefix}.{stem}.hex"
            files[name] = data
            meta[name] = {"wire": wire, "lane": lane, "role": role, "bits": bits, "signed": signed,
                          "values": int(v.size), "sha256": hashlib.sha256(data).hexdigest()}
        form_meta[prefix] = {"entries": q.palette.entries, "ptm_kind": q.kind, "texels": [int(t) for t in texels],
                             "texels_per_frame": int(texels.size), "weight_shifts": info["shifts"],
                             "ptm_sha256": palette_digest(q), "width": q.width, "height": q.height}
    manifest = {"tool": TOOL, "kind": "palette", "command": command, "seed": seed, "count": count,
                "datapath": cfg.name, "config": cfg.base.as_dict(), "synthetic": p is None,
                "lights": [list(l) for l in lights], "forms": form_meta, "files": meta,
                "vectors": len(lights) * sum(f["texels_per_frame"] for f in form_meta.values()),
                "layout": "per PTM: table (K lines); per frame, frames in order: frame_* (1 line), entry_* (K lines, "
                          "entries in order), texel_* (one line per texel, the texels listed in forms.*.texels)"}
    return files, manifest


class PaletteSet(StageSet):
    """Both forms of one palettised PTM over a set of frames: its own build (per PTM, per frame, per entry
    and per texel files), the shared checker."""

    stage, kind = lookup.LOOKUP, "palette"
    fields = {"synthetic": (bool, None, ""), "lights": (list, None, ""), "forms": (dict, None, ""),
              "layout": (str, None, "")}

    def build(self, cfg, seed, count, p, command):
        return _build(cfg, seed, count, p, command)

    def config(self, manifest: dict):
        return self.stage.config_from_dict(manifest["config"], name=str(manifest["datapath"]))

    def source_synthetic(self, manifest: dict) -> bool:
        return bool(manifest["synthetic"])

    def source_matches(self, manifest: dict, p: ptm.Ptm) -> bool:
        """An unpalettised PTM is palettised alike every time (its regenerated set is the check)."""
        digests = [f.get("ptm_sha256") for f in manifest["forms"].values() if isinstance(f, dict)]
        return p.palette is None or palette_digest(p) in digests

    def summary(self, manifest: dict) -> str:
        return f"{len(manifest['lights'])} frames of both forms (" + "; ".join(
            f"{k}: {v['entries']} entries, {v['texels_per_frame']} texels" for k, v in manifest["forms"].items()) + ")"

    def kernel_problems(self, cfg, directory, manifest: dict, p) -> list[str]:
        """The lookup kernel's outputs for the set's texels and frames."""
        import engines

        forms = _inputs(int(manifest["seed"]), p)
        lights = [tuple(map(float, l)) for l in manifest["lights"]]
        problems = []
        for prefix, in_table in _FORMS:
            texels = np.array(manifest["forms"][prefix]["texels"], np.int64)
            want = {c: decode_hex((directory / f"{prefix}.texel_out_{c}.hex").read_bytes(), 8, False) for c in range(3)}
            t = texels.size
            for j, light in enumerate(lights):
                image = engines.lookup(forms[in_table], light, cfg, "opencl")[0].reshape(-1, 3)[texels]
                for c in range(3):
                    if not np.array_equal(image[:, c], want[c][j * t:(j + 1) * t]):
                        problems.append(f"kernel {prefix} out_{c} differs in frame {j} (light {light})")
        return problems


PALETTE_SET = register(PaletteSet())
