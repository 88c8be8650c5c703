"""The sweep spec: every bad key refused by name, expansion order, random samples, skipped points."""

from __future__ import annotations

import itertools

import pytest

import ptm
import rtl_model
import sweep
from ptmsim.cli import main

GOOD = '''
base = "vlsi"
[fields]
weight_bits = [8, 10]
lum_round = ["TRN", "RND", "AC_RND_CONV"]
'''


def _spec(text: str, tmp_path=None):
    return sweep.parse_spec(text, base_dir=tmp_path or ".")


@pytest.mark.parametrize("text, field, says", [
    ("base = 'vlsi'\ncolour = 1", "colour", "unknown key"),
    ("base = 'vlsi9'", "base", "unknown preset"),
    ("mode = 'grid'", "base", "missing"),
    ("base = 'vlsi'\nmode = 'spiral'", "mode", "neither"),
    ("base = 'vlsi'\nsamples = 4", "samples", "random"),
    ("base = 'vlsi'\nmode = 'random'", "samples", "missing"),
    ("base = 'vlsi'\n[fields]\nwidth = [1]", "fields.width", "not a datapath field"),
    ("base = 'vlsi'\n[fields]\nweight_bits = []", "fields.weight_bits", "non-empty"),
    ("base = 'vlsi'\n[fields]\nweight_bits = [8, 'ten']", "fields.weight_bits[1]", "not an integer"),
    ("base = 'vlsi'\n[fields]\nlum_round = ['RND', 'JAM']", "fields.lum_round[1]", "jamming"),
    ("base = 'vlsi'\n[fields]\nweight_bits = [8, 8]", "fields.weight_bits", "repeats"),
    ("base = 'vlsi'\n[fields]\nweight_bits = {from = 8}", "fields.weight_bits.to", "missing"),
    ("base = 'vlsi'\n[fields]\nweight_bits = {from = 8, to = 9, by = 1}", "fields.weight_bits.by", "unknown key"),
    ("base = 'vlsi'\nmetrics = ['max_abs', 'speed']", "metrics", "drawn from"),
    ("base = 'vlsi'\n[[inputs]]\nptm = 'nowhere.ptm'", "inputs[0].ptm", "no such file"),
    ("base = 'vlsi'\n[[inputs]]\nname = 'x'", "inputs[0]", "exactly one"),
    ("base = 'vlsi'\n[[inputs]]\nsynthetic = {width = 1}", "inputs[0].synthetic.width", "8..8192"),
    ("base = 'vlsi'\n[[inputs]]\nsynthetic = {}\nkind = 'LUM'", "inputs[0].kind", "LRGB"),
    ("base = 'vlsi'\n[[inputs]]\nsynthetic = {}\n[[inputs]]\nsynthetic = {}", "inputs[1].name", "unique"),
    ("base = 'vlsi'\n[lights]\nkind = 'cone'", "lights.kind", "none of"),
    ("base = 'vlsi'\n[lights]\nkind = 'random'\ncount = 0", "lights.count", "1..100000"),
    ("base = 'vlsi'\n[lights]\nkind = 'study'\nradius = 1e9", "lights.radius", "(0, 1000]"),
    ("base = 'vlsi'\nconfigs_per_task = 0", "configs_per_task", "1..10000"),
])
def test_bad_specs_name_the_key(text, field, says):
    with pytest.raises(sweep.SpecError) as e:
        _spec(text)
    assert e.value.field == field and says in e.value.detail, (e.value.field, e.value.detail)


def test_not_toml():
    with pytest.raises(sweep.SpecError, match="not valid TOML"):
        _spec("base = \n")


def test_a_huge_grid_is_refused_before_it_is_built():
    fields = "\n".join(f"{k} = {{from = 0, to = 20}}" for k in ("weight_bits", "lum_frac_bits", "lum_int_bits",
                                                               "product_bits", "acc_bits"))
    with pytest.raises(sweep.SpecError, match="the grid has 4,084,101 points, more than 100,000") as e:
        _spec("base = 'vlsi'\n[fields]\n" + fields)
    assert e.value.field == "fields"
    # random mode draws from it without building it, in well under a second
    spec = _spec("base = 'vlsi'\nmode = 'random'\nsamples = 5\n[fields]\n" + fields)
    configs, skipped = sweep.expand_configs(spec)
    assert len(configs) + len(skipped) == 5


@pytest.mark.parametrize("field", [
    "product_bits = {from = -2147483648, to = 2147483648, step = 1}",  # once a MemoryError
    "weight_bits = {from = 0, to = 1000001}",  # once minutes of validation before a word
])
def test_a_huge_range_is_counted_and_refused_before_it_is_built(field):
    with pytest.raises(sweep.SpecError, match="values, more than 10,000") as e:
        _spec("base = 'vlsi'\n[fields]\n" + field)
    assert e.value.field == "fields." + field.split()[0] and "holds" in e.value.detail


def test_a_random_point_is_the_grids_point_at_its_index():
    from sweep._spec import _point

    fields = {"a": [1, 2, 3], "b": ["x", "y"], "c": [7, 8, 9, 10]}
    grid = list(itertools.product(*fields.values()))
    assert [_point(fields, list(fields), [3, 2, 4], i) for i in range(len(grid))] == grid


def test_the_grid_in_written_order_last_field_fastest():
    configs, skipped = sweep.expand_configs(_spec(GOOD))
    assert [c.name for c in configs] == [f"weight_bits={w},lum_round={r}" for w in (8, 10)
                                         for r in ("TRN", "RND", "AC_RND_CONV")]
    assert configs[2].lum_round is rtl_model.Rounding.RND_CONV and configs[3].weight_bits == 10
    assert not skipped


def test_points_that_make_no_datapath_are_skipped_with_the_reason():
    spec = _spec("base = 'vlsi'\n[fields]\nweight_bits = [8, 12]\nproduct_bits = [15, 20]")
    configs, skipped = sweep.expand_configs(spec)
    assert [c.name for c in configs] == ["weight_bits=8,product_bits=15", "weight_bits=12,product_bits=15",
                                         "weight_bits=12,product_bits=20"]
    assert skipped == [{"config": "weight_bits=8,product_bits=20", "reason": skipped[0]["reason"]}]
    assert "product_bits 20 is outside 9..16" in skipped[0]["reason"]


def test_a_random_sample_is_seeded_a_subset_and_in_grid_order():
    text = "base = 'vlsi'\nmode = 'random'\nsamples = 7\nseed = {}\n[fields]\nweight_bits = {{from = 8, to = 16}}\n" \
           "lum_frac_bits = {{from = 0, to = 4}}"
    a = [c.name for c in sweep.expand_configs(_spec(text.format(3)))[0]]
    b = [c.name for c in sweep.expand_configs(_spec(text.format(3)))[0]]
    c = [c.name for c in sweep.expand_configs(_spec(text.format(4)))[0]]
    grid = [c.name for c in sweep.expand_configs(_spec(text.replace("mode = 'random'\nsamples = 7\n", "")
                                                            .format(3)))[0]]
    assert a == b and a != c and len(a) == 7
    assert a == [g for g in grid if g in a]  # grid order, not draw order


def test_the_digest_follows_what_decides_the_rows():
    d = _spec(GOOD).digest()
    assert _spec(GOOD + "\n# a comment\n").digest() == d
    assert _spec(GOOD.replace("[8, 10]", "[8, 12]")).digest() != d
    assert _spec("lights_per_task = 8\n" + GOOD).digest() != d


def test_lights():
    study = sweep.light_list(sweep.LightSpec("study", radius=1.5))
    assert len(study) == 61 and max(abs(complex(*l)) for l in study) == pytest.approx(1.5)
    r = sweep.light_list(sweep.LightSpec("random", radius=0.5, count=40, seed=2))
    assert len(r) == 40 and max(abs(complex(*l)) for l in r) <= 0.5
    assert r == sweep.light_list(sweep.LightSpec("random", radius=0.5, count=40, seed=2))


def test_lp_lights_and_relative_paths(tmp_path, synthetic):
    lp = ptm.write_capture(synthetic[0], tmp_path / "cap")
    spec = sweep.parse_spec(f"base = 'mmx'\n[[inputs]]\ncapture = 'cap/{lp.name}'\n[lights]\nkind = 'lp'\n"
                            f"file = 'cap/{lp.name}'", base_dir=tmp_path)
    assert spec.inputs[0].path == lp.resolve() and spec.inputs[0].name == "cap"
    assert len(sweep.light_list(spec.lights)) == len(synthetic[0].lights.lu)


def test_the_command_line_names_file_and_key(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("base = 'vlsi'\n[fields]\nlum_round = ['RND', 'XYZ']\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "fields.lum_round[1]" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("text, field", [
    ("[[inputs]]\nptm = \"a\\u0000b.ptm\"", "inputs[0].ptm"),  # once ValueError: embedded null byte
    ("[[inputs]]\ncapture = \"x\\u0000.lp\"", "inputs[0].capture"),
    ("[lights]\nkind = \"lp\"\nfile = \"\\u0000\"", "lights.file"),
])
def test_a_path_with_a_nul_byte_is_refused_by_name(text, field):
    with pytest.raises(sweep.SpecError, match="no NUL byte") as e:
        _spec("base = 'vlsi'\n" + text)
    assert e.value.field == field
