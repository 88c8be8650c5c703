"""The diffuse-gain stage's C model (hdl/cmodel/stage_gain.c, written from docs/reflectance.md's section
alone) against the stage's golden sets: every preset, config variants (every mode of term_round and
out_round, the widths and fractions the config exposes, the normals config's input formats), and a
mutant that must fail."""

from __future__ import annotations

import json

import pytest

import golden
from hdl._cmodel_stage import StageCModel, stage_c_source
from rtl_model import ConfigError, Rounding
from rtl_model._formats import Format
from rtl_model.stage import stage_of
from rtl_model.stage.gain import GAIN_PRESETS

COUNT = 300


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("cmodel_gain")


@pytest.fixture(scope="module")
def model(work):
    return StageCModel("gain", work / "build")


def _base():
    return stage_of("gain").preset("gain")


def _set(cfg, directory, name="gain", seed=7):
    golden.generate_stage_set(name, cfg, directory, seed=seed, count=COUNT, force=True)
    manifest = json.loads((directory / "manifest.json").read_text())
    assert manifest["vectors"] > 0
    return manifest


@pytest.mark.parametrize("preset", sorted(GAIN_PRESETS))
def test_presets(model, work, preset):
    cfg = stage_of(preset).preset(preset)
    d = work / f"preset_{preset}"
    manifest = _set(cfg, d, name=preset)
    print(f"{preset}: {manifest['vectors']} vectors")
    assert model.check_set(d) == {}


def _variant_builders():
    """label -> a callable making the variant's config (so a refused one is skipped, not the lot)."""
    b = _base()
    n = b.normals
    # every term_round mode (FT = 16 is below sf + F = 24 and sf + 2F: p3, p4, q are all rounded), with
    # other widths; every out_round mode (FO below the curv and lin wires' fractions), with other widths
    term_extra = [dict, lambda: dict(gain_frac=1), lambda: dict(gain_frac=16), lambda: dict(term_frac=4),
                  lambda: dict(term_frac=10, gain_frac=12), lambda: dict(normals=n.replace(quot_frac=6)),
                  lambda: dict(normals=n.replace(scale_fmt=Format.u(8, 4)))]
    out_extra = [dict, lambda: dict(out_frac=2), lambda: dict(out_frac=12, out_bits=20),
                 lambda: dict(out_bits=60, out_frac=30), lambda: dict(out_frac=0, out_bits=8),
                 lambda: dict(normals=n.replace(scale_fmt=Format.u(4, 10), quot_frac=9)),
                 lambda: dict(normals=n.replace(div_round=Rounding.TRN, quot_frac=11))]
    v = {}
    for m, kw in zip(Rounding, term_extra):
        v[f"term_{m.name}"] = lambda m=m, kw=kw: b.replace(term_round=m, **kw())
    for m, kw in zip(Rounding, out_extra):
        v[f"out_{m.name}"] = lambda m=m, kw=kw: b.replace(out_round=m, **kw())
    v.update({
        # exact terms (FT >= sf + 2F), a left-shifted output (FO above every wire's fraction), saturation
        "terms_exact": lambda: b.replace(term_frac=20, normals=n.replace(scale_fmt=Format.u(4, 4), quot_frac=8)),
        # FO = 39: every wire shifted left (the model refuses a shift past 62 bits, so a narrow scale's wires)
        "out_frac_39": lambda: b.replace(out_frac=39, out_bits=48, normals=n.replace(scale_fmt=Format.u(1, 8))),
        "out_narrow": lambda: b.replace(out_bits=8, out_frac=8, out_round=Rounding.TRN_ZERO),
        "scale_integer": lambda: b.replace(normals=n.replace(scale_fmt=Format.u(6, 0)), term_frac=0, gain_frac=4),
        "sqrt_table": lambda: b.replace(normals=n.replace(sqrt="table", sqrt_table_bits=6, quot_frac=10)),
    })
    return v


def test_variants(model, work):
    ran, refused, bad, saturated = [], [], {}, 0
    builders = _variant_builders()
    for k, (label, make) in enumerate(builders.items()):
        try:
            cfg = make()
            d = work / f"variant_{label}"
            manifest = _set(cfg, d, seed=100 + k)
        except ConfigError as e:
            refused.append(f"{label}: {e}")
            continue
        saturated += manifest.get("saturated_words", 0)
        got = model.check_set(d)
        ran.append(label)
        if got:
            bad[label] = got
    print(f"ran {len(ran)} variants, refused {refused}")
    assert bad == {}
    assert len(ran) >= 0.8 * len(builders), refused
    assert saturated > 0  # the saturating variants did saturate output words


def test_mutant_fails(model, work):
    d = work / "mutant_set"
    _set(_base(), d, seed=3)
    assert model.check_set(d) == {}
    text = stage_c_source("gain").read_text()
    fragment = "case 2: up = (r >= h); break;"  # RND: ties up
    assert fragment in text
    mutant = StageCModel("gain", work / "mutant", source=text.replace(fragment, "case 2: up = (r > h); break;"))
    bad = mutant.check_set(d)
    print("RND mutant:", bad)
    assert bad  # the RND ties the set holds (its directed corners) tell the modes apart
    fragment = "int64_t p3 = 2 * a[0] * u0"
    assert fragment in text
    mutant = StageCModel("gain", work / "mutant", source=text.replace(fragment, "int64_t p3 = 1 * a[0] * u0"))
    bad = mutant.check_set(d)
    assert "p3" in bad and bad["p3"] > 0
