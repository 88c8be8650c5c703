"""`DatapathConfig`: every width, shift, rounding and overflow choice of a datapath.

One frozen value; the model, the scalar oracle, the kernels' ``-D`` options,
golden manifests and reports all derive from it, and a sweep is
``dataclasses.replace(cfg, ...)``. See docs/datapath.md for what each field
means on the wire.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import typing

from ._formats import ConfigError, Format, Overflow, Rounding

__all__ = ["DatapathConfig", "ARCHS", "PRESETS", "preset", "preset_names", "apply_settings"]

ARCHS = ("mmx", "mmx16", "vlsi", "vlsi-texel")
COLOR_NORMS = ("div255", "shift8")

# Fields each architecture lets a user change; the rest are fixed by its
# hardware (MMX lanes) or unused, and must keep the architecture's values.
_FREE = {
    "mmx": {"weight_shift", "lum_round"},
    "mmx16": {"weight_shift", "lum_round"},
    "vlsi": {"weight_bits", "weight_shift", "weight_round", "product_bits", "product_round", "acc_bits",
             "acc_overflow", "lum_int_bits", "lum_frac_bits", "lum_round", "lum_overflow", "color_norm",
             "color_round"},
    "vlsi-texel": {"light_fmt", "term_fmt", "term_round", "scale_fmt", "coef_fmt", "coef_round", "product_fmt",
                   "product_round", "acc_bits", "acc_overflow", "lum_int_bits", "lum_frac_bits", "lum_round",
                   "lum_overflow", "color_norm", "color_round"},
}


@dataclasses.dataclass(frozen=True)
class DatapathConfig:
    """A datapath. ``arch`` picks the structure; the other fields its wires.

    Frame-light weights (mmx, mmx16, vlsi): ``weight_bits`` signed,
    ``weight_shift`` fraction bits (None: chosen per frame), ``weight_round``.
    vlsi products keep ``product_bits`` of the exact ``weight_bits + 8``
    (dropping LSBs with ``product_round``). Accumulator ``acc_bits`` signed,
    ``acc_overflow``. Luminance ``u(lum_int_bits).(lum_frac_bits)`` with
    ``lum_round`` and ``lum_overflow``. Colour multiply normalised by
    ``color_norm`` (``div255`` exact, or ``shift8``) with ``color_round``,
    saturated to u8. vlsi-texel adds ``light_fmt``, ``term_fmt``,
    ``scale_fmt``, ``coef_fmt`` and ``product_fmt`` (its products' format).
    """

    name: str = "custom"
    arch: str = "vlsi"
    weight_bits: int = 16
    weight_shift: int | None = None
    weight_round: Rounding = Rounding.RND
    product_bits: int | None = None
    product_round: Rounding = Rounding.TRN
    acc_bits: int | None = None
    acc_overflow: Overflow = Overflow.SAT
    lum_int_bits: int = 9
    lum_frac_bits: int = 4
    lum_round: Rounding = Rounding.RND
    lum_overflow: Overflow = Overflow.SAT
    color_norm: str = "div255"
    color_round: Rounding = Rounding.RND
    light_fmt: Format = Format.s(3, 13)
    term_fmt: Format = Format.s(4, 12)
    term_round: Rounding = Rounding.RND
    scale_fmt: Format = Format.u(4, 12)
    coef_fmt: Format = Format.s(13, 6)
    coef_round: Rounding = Rounding.RND
    product_fmt: Format = Format.s(17, 8)

    def __post_init__(self) -> None:
        if self.arch not in ARCHS:
            raise ConfigError(f"arch {self.arch!r} is not one of {', '.join(ARCHS)}")
        base = _ARCH_BASE[self.arch]
        for f in dataclasses.fields(self):
            if f.name in ("name", "arch") or f.name in _FREE[self.arch]:
                continue
            if getattr(self, f.name) != getattr(base, f.name):
                raise ConfigError(f"{f.name} cannot be changed in the {self.arch} datapath: its wires are fixed by "
                                  f"its structure (free fields: {', '.join(sorted(_FREE[self.arch]))})")
        _validate(self)

    # -- derived ----------------------------------------------------------------
    @property
    def texel_light(self) -> bool:
        return self.arch == "vlsi-texel"

    @property
    def product_width(self) -> int:
        """vlsi: bits kept of each u8 x weight product (None: all weight_bits + 8)."""
        return self.weight_bits + 8 if self.product_bits is None else self.product_bits

    @property
    def acc_width(self) -> int:
        """The accumulator's bits (None: enough for six products and the bias constant)."""
        if self.acc_bits is not None:
            return self.acc_bits
        return self.product_fmt.bits + 3 if self.arch == "vlsi-texel" else self.product_width + 4

    @property
    def lum_fmt(self) -> Format:
        return Format.u(self.lum_int_bits, self.lum_frac_bits)

    @property
    def color_product_fmt(self) -> Format:
        return Format.u(8 + self.lum_int_bits, self.lum_frac_bits)

    def as_dict(self) -> dict:
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = _show(v)
        return out

    def config_hash(self) -> str:
        """sha256 (first 16 hex digits) of the fields that shape the arithmetic (not the name)."""
        d = self.as_dict()
        d.pop("name")
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]

    def replace(self, **changes) -> "DatapathConfig":
        return dataclasses.replace(self, **changes)


def _show(v):
    if isinstance(v, (Rounding, Overflow)):
        return v.name
    if isinstance(v, Format):
        return str(v)
    return v


def _need(cond: bool, msg: str) -> None:
    if not cond:
        raise ConfigError(msg)


def _validate(c: DatapathConfig) -> None:
    for f in ("weight_round", "product_round", "lum_round", "color_round", "term_round", "coef_round"):
        _need(isinstance(getattr(c, f), Rounding), f"{f} must be a Rounding, got {getattr(c, f)!r}")
    for f in ("acc_overflow", "lum_overflow"):
        _need(isinstance(getattr(c, f), Overflow), f"{f} must be an Overflow, got {getattr(c, f)!r}")
    for f in ("light_fmt", "term_fmt", "scale_fmt", "coef_fmt", "product_fmt"):
        _need(isinstance(getattr(c, f), Format), f"{f} must be a Format, got {getattr(c, f)!r}")
    _need(c.color_norm in COLOR_NORMS, f"color_norm {c.color_norm!r} is not one of {', '.join(COLOR_NORMS)}")
    if c.arch in ("mmx", "mmx16"):
        lo, hi = (0, 30) if c.arch == "mmx" else (9, 24)
        _need(c.weight_shift is None or (isinstance(c.weight_shift, int) and lo <= c.weight_shift <= hi),
              f"weight_shift {c.weight_shift!r} must be None (per frame) or {lo}..{hi}: the {c.arch} shift "
              f"count must stay below its lane width")
        _need(c.lum_round in (Rounding.TRN, Rounding.RND),
              f"lum_round {c.lum_round.name}: {c.arch} floors (TRN) or folds a rounding offset (RND), nothing else")
        return
    _need(1 <= c.lum_int_bits <= 24, f"lum_int_bits {c.lum_int_bits} is outside 1..24")
    _need(0 <= c.lum_frac_bits <= 24, f"lum_frac_bits {c.lum_frac_bits} is outside 0..24")
    _need(c.color_product_fmt.bits <= 52, f"colour product u{8 + c.lum_int_bits}.{c.lum_frac_bits} is wider than 52 bits")
    if c.arch == "vlsi":
        _need(isinstance(c.weight_bits, int) and 2 <= c.weight_bits <= 32, f"weight_bits {c.weight_bits!r} is outside 2..32")
        _need(c.weight_shift is None or (isinstance(c.weight_shift, int) and 0 <= c.weight_shift <= 40),
              f"weight_shift {c.weight_shift!r} must be None (per frame) or 0..40")
        full = c.weight_bits + 8
        # At 9 bits or more the largest product, 255 x 2^(product_bits - 9), is an integer
        # below 2^(product_bits - 1), so dropping LSBs cannot round it out of range.
        _need(c.product_bits is None or (isinstance(c.product_bits, int) and 9 <= c.product_bits <= full),
              f"product_bits {c.product_bits} is outside 9..{full} (weight_bits + 8 is the exact u8 x weight "
              "product; below 9 bits rounding could overflow it)")
        _need(c.product_width <= c.acc_width <= 60, f"acc_bits {c.acc_width} must be at least the product width "
                                                    f"({c.product_width}) and at most 60")
        drop = full - c.product_width
        # With F = 0 the accumulator's LSB weighs 2^drop; moving it to the luminance
        # wire then shifts left by drop + lum_frac_bits, which the host must hold.
        _need(c.acc_width + drop + c.lum_frac_bits <= 62,
              f"acc_bits {c.acc_width} + dropped product bits {drop} + lum_frac_bits {c.lum_frac_bits} exceed the "
              "host's 62 bits at weight shift 0")
        return
    # vlsi-texel
    _need(c.light_fmt.signed and c.light_fmt.int_bits >= 2,
          f"light_fmt {c.light_fmt} must be signed and cover +-1 (int bits >= 2)")
    _need(c.light_fmt.bits <= 30, f"light_fmt {c.light_fmt} is wider than 30 bits (its square must fit the host)")
    _need(c.term_fmt.signed and c.term_fmt.int_bits >= 2, f"term_fmt {c.term_fmt} must be signed and hold 1.0")
    _need(c.coef_fmt.signed, f"coef_fmt {c.coef_fmt} must be signed: (c - bias) * scale can be negative")
    _need(c.product_fmt.signed, f"product_fmt {c.product_fmt} must be signed")
    _need(c.coef_fmt.bits + c.term_fmt.bits <= 60, f"coef_fmt {c.coef_fmt} x term_fmt {c.term_fmt} exceeds 60 bits")
    _need(10 + c.scale_fmt.bits <= 60, f"scale_fmt {c.scale_fmt} is too wide")
    _need(c.product_fmt.bits <= c.acc_width <= 60,
          f"acc_bits {c.acc_width} must be at least the product width ({c.product_fmt.bits}) and at most 60")
    shift = c.product_fmt.frac_bits - c.lum_frac_bits
    _need(-40 <= shift <= 62, f"moving the accumulator (frac {c.product_fmt.frac_bits}) to the luminance "
                              f"(frac {c.lum_frac_bits}) shifts {shift} bits")


# The architectures' fixed values are their base configs' values.
_ARCH_BASE = {}
_MMX_FIXED = dict(weight_bits=16, lum_int_bits=8, lum_frac_bits=0, color_norm="shift8", color_round=Rounding.TRN)


def _base(arch, **fields):
    cfg = object.__new__(DatapathConfig)
    defaults = {f.name: f.default for f in dataclasses.fields(DatapathConfig)}
    defaults.update(arch=arch, name=arch, **fields)
    for k, v in defaults.items():
        object.__setattr__(cfg, k, v)
    return cfg


_ARCH_BASE["mmx"] = _base("mmx", **_MMX_FIXED)
_ARCH_BASE["mmx16"] = _base("mmx16", **_MMX_FIXED)
_ARCH_BASE["vlsi"] = _base("vlsi")
_ARCH_BASE["vlsi-texel"] = _base("vlsi-texel")

PRESETS: dict[str, DatapathConfig] = {
    "mmx": DatapathConfig(name="mmx", arch="mmx", **_MMX_FIXED),
    "mmx16": DatapathConfig(name="mmx16", arch="mmx16", **_MMX_FIXED),
    "vlsi": DatapathConfig(name="vlsi", arch="vlsi"),
    "vlsi-texel": DatapathConfig(name="vlsi-texel", arch="vlsi-texel"),
}
_DESCRIPTIONS = {
    "mmx": "the seed's MMX datapath: PMADDWD into s32, bias folded per frame, L clamped to u8, PMULLW + PSRLW 8",
    "mmx16": "16-bit-only MMX variant: PMULHW products, PADDSW accumulation",
    "vlsi": "frame-light hardware datapath, every wire a field (default L up to 511, exact /255)",
    "vlsi-texel": "per-texel light hardware datapath: term generation, coefficient decode, adder tree",
}


def preset_names() -> list[tuple[str, str]]:
    return [(n, _DESCRIPTIONS[n]) for n in PRESETS]


def preset(name: str) -> DatapathConfig:
    try:
        return PRESETS[name]
    except KeyError:
        raise ConfigError(f"unknown datapath preset {name!r}; choose one of {', '.join(PRESETS)}") from None


def _convert(field: dataclasses.Field, text: str):
    hint = typing.get_type_hints(DatapathConfig)[field.name]
    t = text.strip()
    if hint is Rounding or field.name.endswith("_round"):
        return Rounding.parse(t)
    if hint is Overflow or field.name.endswith("_overflow"):
        return Overflow.parse(t)
    if hint is Format or field.name.endswith("_fmt"):
        return Format.parse(t)
    if field.name in ("weight_shift", "product_bits", "acc_bits"):
        return None if t.lower() in ("none", "frame", "auto", "exact") else _int(field.name, t)
    if field.name in ("name", "arch", "color_norm"):
        return t
    return _int(field.name, t)


def _int(name: str, t: str) -> int:
    try:
        return int(t)
    except ValueError:
        raise ConfigError(f"{name}={t!r} is not an integer") from None


def apply_settings(cfg: DatapathConfig, settings: list[str]) -> DatapathConfig:
    """``--set field=value`` strings applied to ``cfg`` (validated as a whole)."""
    fields = {f.name: f for f in dataclasses.fields(DatapathConfig)}
    changes = {}
    for s in settings:
        key, sep, value = s.partition("=")
        key = key.strip()
        if not sep:
            raise ConfigError(f"--set {s!r}: write it as field=value")
        if key not in fields or key == "arch":
            raise ConfigError(f"--set {key!r}: no such field; fields: {', '.join(n for n in fields if n != 'arch')}")
        changes[key] = _convert(fields[key], value)
    if changes and "name" not in changes:
        changes["name"] = cfg.name + "+" + ",".join(settings)
    return dataclasses.replace(cfg, **changes)
