"""The specular unit's C model (hdl/cmodel/stage_specular.c, written from docs/reflectance.md, "Fixed
point: the specular unit") equals every output file of its golden sets: both presets (a ROM table,
a squaring chain), every rounding mode of dot_round and pow_round, other widths and the nested
normals config's quot_frac; and mutants do not, so the check can fail."""

from __future__ import annotations

import pytest

import golden
import rtl_model
from hdl._cmodel_stage import StageCModel, stage_c_source, stage_io
from rtl_model.stage import stage_of

R = rtl_model.Rounding
PRESETS = ("specular", "specular-squaring")


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    return StageCModel("specular", tmp_path_factory.mktemp("cmodel_specular"))


def _set(cfg, directory, seed=1, count=300):
    manifest = golden.generate_stage_set("specular", cfg, directory, seed=seed, count=count, force=True)
    assert manifest["vectors"] > 0
    return manifest


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_equals_its_set(model, tmp_path, preset):
    manifest = _set(stage_of(preset).preset(preset), tmp_path / "set")
    print(f"{preset}: {manifest['vectors']} vectors")
    outputs = stage_io(tmp_path / "set")[1]
    assert ("index" in outputs) == (preset == "specular")
    assert model.check_set(tmp_path / "set") == {}


# (preset, the specular fields, the normals fields). The table variants put dot's dropped bits at 2
# (F 8 + FH 4 - D 10) so dot_round's ties occur; squaring's products tie often at any P.
_MODES = list(R)
VARIANTS = (
    [("specular", dict(dot_round=m, half_frac=4, dot_frac=10, table_bits=(12, 6, 10)[i % 3]), dict(quot_frac=8))
     for i, m in enumerate(_MODES)]
    + [("specular-squaring", dict(pow_round=m, dot_round=_MODES[(i + 3) % 7], pow_frac=(7, 12, 16)[i % 3],
                                  dot_frac=(10, 14, 9)[i % 3]), {})
       for i, m in enumerate(_MODES)]
    + [
        ("specular", dict(coef_frac=1, pow_frac=5, table_bits=3), {}),
        ("specular", dict(coef_frac=16, pow_frac=20, dot_frac=20, half_frac=4, table_bits=14), dict(quot_frac=8)),
        ("specular-squaring", dict(pow_frac=20, dot_frac=4, coef_frac=16, half_frac=20),
         dict(quot_frac=20, scale_fmt=rtl_model.Format.u(4, 8))),
        ("specular-squaring", dict(pow_frac=1, dot_frac=2, coef_frac=3), dict(quot_frac=10, sqrt="table")),
        ("specular", dict(dot_round=R.RND_CONV), dict(div_round=R.TRN, sqrt_round=R.TRN)),
    ]
)


def test_variants_equal_their_sets(model, tmp_path):
    ran, refused = 0, []
    for k, (preset, fields, normals) in enumerate(VARIANTS):
        base = stage_of(preset).preset(preset)
        try:
            cfg = base.replace(normals=base.normals.replace(**normals), **fields)
            manifest = _set(cfg, tmp_path / f"v{k}", seed=10 + k)
        except rtl_model.ConfigError as e:
            refused.append((k, str(e)))
            continue
        assert model.check_set(tmp_path / f"v{k}") == {}, (preset, fields, normals)
        print(f"variant {k} {preset} {fields} {normals}: {manifest['vectors']} vectors")
        ran += 1
    print(f"{ran} variants ran, refused: {refused}")
    assert ran >= len(VARIANTS) - 2, refused


@pytest.mark.parametrize("preset, fragment, replacement, wires", [
    # RND's tie going down (RND_MIN_INF): out's RND (half up) meets ties in the preset's set
    ("specular-squaring", "case RND: up = r >= h; break;", "case RND: up = r > h; break;", {"out_0"}),
    # the constant 255 of the specular term
    ("specular", "spec = 255 * KS * powv;", "spec = 254 * KS * powv;", {"spec", "mix_0", "out_0"}),
])
def test_a_mutant_fails(tmp_path, preset, fragment, replacement, wires):
    text = stage_c_source("specular").read_text()
    assert fragment in text
    mutant = StageCModel("specular", tmp_path / "lib", source=text.replace(fragment, replacement))
    _set(stage_of(preset).preset(preset), tmp_path / "set")
    bad = mutant.check_set(tmp_path / "set")
    print(f"{preset} mutant: {bad}")
    assert bad and wires <= set(bad), bad
