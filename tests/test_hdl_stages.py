"""The stages' RTL (hdl.stage): lint-clean, its ports named and sized as the stage's golden files, and every
vector of the stage's set passing in Icarus Verilog through the plain testbench (every wire, the valid chain,
bubbles); the bench fails on mutants, and drawn configs pass theirs too."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import golden
import hdl
import rtl_model
from rtl_model import Rounding
from tests.helpers import examples
from tests.strategies import ROUNDINGS, gain_configs, normals_configs

pytestmark = pytest.mark.rtl

#: Presets of a built stage whose form has no RTL yet (the builder refuses them, naming why).
NOT_BUILT: dict[str, str] = {}

#: Every stage preset with an RTL builder, the palette lookups aside: their two-phase designs (entries, then
#: texels) have a bench of their own (tests/test_hdl_lookup.py).
TWO_PHASE = {"lookup"}
BUILT = [(s.name, p) for s in rtl_model.STAGES.values() if s.name in hdl.BUILDERS and s.name not in TWO_PHASE
         for p in s.presets if p not in NOT_BUILT]


@pytest.fixture(scope="module")
def stage_sets(tmp_path_factory):
    """One set per built preset (seed 5; the gain's corners and a PTM case beside its random vectors)."""
    out = {}
    for stage, preset in BUILT:
        d = tmp_path_factory.mktemp(preset.replace("-", "_")) / "set"
        golden.generate_stage_set(stage, rtl_model.STAGES[stage].preset(preset), d, seed=5, count=400)
        out[preset] = d
    return out


def _simulate(design, set_dir, tmp_path, sv=None) -> str:
    return hdl.run_plain_bench(design, set_dir, tmp_path, sv_text=sv)


def _passes(design, set_dir, tmp_path) -> str:
    out = _simulate(design, set_dir, tmp_path)
    n = json.loads((set_dir / "manifest.json").read_text())["vectors"]
    assert f"PASS {n} vectors" in out and "MISMATCH" not in out, out[-2000:]
    return out


def test_the_stages_with_rtl():
    assert {s for s, _ in BUILT} | TWO_PHASE == {"mip", "gain", "specular", "normals", "lookup"}
    for preset, form in NOT_BUILT.items():
        with pytest.raises(rtl_model.ConfigError, match=form):
            hdl.generate(rtl_model.stage_of(preset).preset(preset))


@pytest.mark.parametrize("stage,preset", BUILT)
def test_every_built_preset_is_lint_clean_and_named_as_its_golden_files(stage_sets, stage, preset):
    cfg = rtl_model.STAGES[stage].preset(preset)
    design = hdl.generate(cfg)
    assert design.top == "ptm_" + preset.replace("-", "_")
    assert hdl.lint(design) == []
    files = {f[:-4]: m for f, m in json.loads((stage_sets[preset] / "manifest.json").read_text())["files"].items()
             if f.endswith(".hex")}
    # every file of the set is a port's, and every port reads or checks one, at the file's width and signedness;
    # a table's files (each case's entries, each vector's case) fill the RAM through its write port instead
    for t in design.tables:
        tabled = {f for f in files if f == t.case_file or re.fullmatch(re.sub(r"%0(\d)d", r"\\d{\1}", t.file_pattern[:-4]), f)}
        assert t.case_file in tabled and len(tabled) > 1
        files = {f: m for f, m in files.items() if f not in tabled}
    assert sorted(p.file for p in design.ports if p.role != "table") == sorted(files)
    for p in (p for p in design.ports if p.role != "table"):
        assert (p.bits, p.signed) == (files[p.file]["bits"], files[p.file]["signed"]), p.name
    # the wire table's registers are frame (ptm_/frame_) ports, its inputs in_ ports, the rest observed:
    # every wire of the table is a port, and every other port is an input the table leaves out (the
    # normals' coefficient bytes); a chain's steps are no ports
    when = {w.stage: w.when for w in rtl_model.STAGES[stage].wires(cfg)}
    assert set(when) <= {p.stage for p in design.ports}
    assert all(p.role == "input" for p in design.ports if p.stage not in when)
    for p in design.ports:
        if p.stage not in when or p.role == "table":
            continue
        role = {"ptm": "ptm", "frame": "frame"}.get(when[p.stage], "input" if p.direction == "input" else "expected")
        if p.stage in ("one_minus_g", "bias3"):  # a frame or PTM wire computed from a register: observed at stage 1
            role = "expected"
        assert p.role == role, p


@pytest.mark.parametrize("stage,preset", BUILT)
def test_every_vector_of_every_built_preset_passes_in_the_simulator(stage_sets, tmp_path, stage, preset):
    _passes(hdl.generate(rtl_model.STAGES[stage].preset(preset)), stage_sets[preset], tmp_path)


def test_the_gain_sets_reach_saturation_and_the_rtl_saturates_as_the_model(tmp_path):
    """A narrow output word: the set holds saturated words (the test could fail), and the RTL agrees."""
    cfg = rtl_model.gain.GainConfig(name="narrow", out_bits=12, out_frac=4, term_frac=7, term_round=Rounding.TRN_ZERO,
                                    out_round=Rounding.RND_CONV, gain_frac=5)
    d = tmp_path / "set"
    m = golden.generate_stage_set("gain", cfg, d, seed=3, count=300)
    assert m["saturated_words"] > 0
    _passes(hdl.generate(cfg), d, tmp_path / "sim")


@pytest.mark.parametrize("rounding", [Rounding.RND_CONV, Rounding.RND_MIN_INF, Rounding.TRN_ZERO])
def test_the_mip_in_other_roundings(tmp_path, rounding):
    cfg = rtl_model.mip.MipConfig(name="m", rounding=rounding)
    d = tmp_path / "set"
    golden.generate_stage_set("mip", cfg, d, seed=1, count=200)
    design = hdl.generate(cfg)
    assert design.top == f"ptm_mip_{cfg.config_hash()[:8]}" and hdl.lint(design) == []
    _passes(design, d, tmp_path / "sim")


#: One operator or constant changed in each stage's text: plausible RTL bugs the bench must catch.
MUTANTS = {"mip": ("10'(in_byte_3)", "10'(in_byte_2)"),
           "mip-trn": ("10'(in_byte_0) + ", "10'(in_byte_0) - "),
           "gain": ("<<< 12) - ", "<<< 11) - "),
           "specular-squaring": ("r_frame_n[3]", "r_frame_n[4]"),
           "specular": ("11'(s_ndoth >> 2)", "11'(s_ndoth >> 3)"),
           "normals-rgb": ("10'd3 * ", "10'd2 * "),
           "normals": ("rf2 = 54'(rm) << 1;", "rf2 = 54'(rm);"),
           "normals-table": ("qf = -(16'($signed({1'b0, q}))) - 16'sd1;", "qf = -(16'($signed({1'b0, q})));")}


@pytest.mark.parametrize("preset", list(MUTANTS))
def test_the_bench_catches_a_mutant(stage_sets, tmp_path, preset):
    stage = rtl_model.stage_of(preset)
    design = hdl.generate(stage.preset(preset))
    old, new = MUTANTS[preset]
    assert old in design.sv, (preset, old)
    out = _simulate(design, stage_sets[preset], tmp_path, sv=design.sv.replace(old, new, 1))
    assert "PASS" not in out and "MISMATCH vector" in out, out[-1500:]


def test_the_gain_bench_catches_the_valid_mux_reversed(stage_sets, tmp_path):
    """An invalid texel passes its own coefficients: the corner cases hold both kinds of texel."""
    design = hdl.generate(rtl_model.gain.GAIN.preset())
    old = "= in_normal_valid_d6 ? "
    assert design.sv.count(old) == 6
    out = _simulate(design, stage_sets["gain"], tmp_path, sv=design.sv.replace(old, "= !in_normal_valid_d6 ? "))
    assert "PASS" not in out and "MISMATCH vector" in out and "stage out lane" in out, out[-1500:]


@pytest.mark.parametrize("bit", range(rtl_model.specular.N_BITS))
def test_the_squaring_set_catches_each_step_reading_the_wrong_bit(stage_sets, tmp_path, bit):
    """Every bit of the exponent register is set in some frame of the set and clear in another (the
    corners' n = 1023 and 1024, random n over 1..1024): a step that reads its neighbour's bit fails."""
    design = hdl.generate(rtl_model.specular.SPECULAR.preset("specular-squaring"))
    other = bit - 1 if bit else 1
    old = f"r_frame_n[{bit}]"
    assert design.sv.count(old) == 1
    out = _simulate(design, stage_sets["specular-squaring"], tmp_path, sv=design.sv.replace(old, f"r_frame_n[{other}]"))
    assert "PASS" not in out and "stage pow" in out, out[-1500:]


def test_a_table_write_blocks_texels_with_flow_control(stage_sets, tmp_path):
    """With flow control a table write drains the pipeline as a frame load does (in_ready low while it is
    requested): the bench's handshake model catches an in_ready that ignores it."""
    design = hdl.generate(rtl_model.specular.SPECULAR.preset(), flow_control=True)
    old = " && !table_pow_we;"
    assert old in design.sv
    out = _simulate(design, stage_sets["specular"], tmp_path, sv=design.sv.replace(old, ";"))
    assert "PASS" not in out and "HANDSHAKE MISMATCH" in out, out[-1500:]


@pytest.mark.parametrize("preset", ["specular", "specular-squaring"])
def test_the_specular_sets_catch_n_dot_h_rounding_its_ties_down(stage_sets, tmp_path, preset):
    """N.H's RND taken up only past the half (a tie rounded down): the sets' directed vectors hold N.H exactly
    at the tie (random normals reach one about once in 4096 draws), so the bench fails at ndoth."""
    design = hdl.generate(rtl_model.specular.SPECULAR.preset(preset))
    old = "y = q + ((xw[11]) ? 44'sd1 : 44'sd0);"
    assert design.sv.count(old) == 1
    out = _simulate(design, stage_sets[preset], tmp_path,
                    sv=design.sv.replace(old, "y = q + ((xw[11] && |xw[10:0]) ? 44'sd1 : 44'sd0);"))
    assert "PASS" not in out and "stage ndoth" in out, out[-1500:]


def test_the_specular_sets_reach_both_saturations(stage_sets):
    """N.H rounded above 1 and a sum above 255 both happen in the squaring set (the RTL passes it above)."""
    m = json.loads((stage_sets["specular-squaring"] / "manifest.json").read_text())
    assert m["events"]["ndoth"] > 0 and m["events"]["out"] > 0


@pytest.mark.parametrize("n", [1, 2, 3, 1023, 1024])
def test_the_squaring_chain_for_every_bit_of_n(tmp_path, n):
    """n's lowest and highest bits, and every bit set: the chain's steps each take their bit of the register."""
    from rtl_model import specular as S

    cfg = S.SPECULAR.preset("specular-squaring")
    d = tmp_path / "set"
    rng = np.random.default_rng(n)
    k = 64
    f = cfg.normals.quot_frac
    th, ph = rng.uniform(0, 2 * np.pi, k), rng.uniform(0, 0.3, k)  # near H: powers that are not 0
    quot = np.rint(np.stack([np.sin(ph) * np.cos(th), np.sin(ph) * np.sin(th)], axis=1) * (1 << f)).astype(np.int64)
    z = np.rint(np.cos(ph) * (1 << f)).astype(np.int64)
    group = {"kind": "random", "quot": quot, "z": z, "valid": np.ones(k, bool), "diffuse": rng.integers(0, 256, (k, 3)),
             "light": (0.05, -0.02), "kd": 0.5, "ks": 0.9, "n": float(n)}
    sset = golden.stage_set("specular")
    sset_groups = sset.groups
    try:
        sset.groups = lambda cfg, seed, count, p: [group]
        golden.generate_stage_set("specular", cfg, d, seed=0, count=k)
    finally:
        sset.groups = sset_groups
    pow_values = golden.decode_hex((d / "pow.hex").read_bytes(), cfg.pow_frac + 1, False)
    assert len(set(pow_values.tolist())) > 8  # the powers differ texel to texel: every step's rounding shows
    _passes(hdl.generate(cfg), d, tmp_path / "sim")


def test_the_benches_load_each_cases_table(stage_sets, tmp_path):
    """The table form's RAM is filled from the case's own table file: an entry changed in one case's file
    fails that case's vectors (and only a table the vectors read shows), and a missing file fails."""
    import shutil

    design = hdl.generate(rtl_model.specular.SPECULAR.preset())
    d = tmp_path / "set"
    shutil.copytree(stage_sets["specular"], d)
    m = json.loads((d / "manifest.json").read_text())
    case = next(c for c in m["cases"] if c["kind"] == "random")
    index = golden.decode_hex((d / "index.hex").read_bytes(), 11, False)[case["first"]]
    lines = (d / case["table"]).read_text().splitlines(keepends=True)
    at = next(k for k, ln in enumerate(lines) if not ln.startswith("//")) + int(index)
    lines[at] = f"{(int(lines[at], 16) + 1) % 2**13:04x}\n"
    (d / case["table"]).write_text("".join(lines))
    out = _simulate(design, d, tmp_path / "sim")
    assert "PASS" not in out and f"MISMATCH vector {case['first']} stage pow" in out, out[-1500:]
    (d / case["table"]).unlink()
    out = _simulate(design, d, tmp_path / "sim2")
    assert "PASS" not in out and f"FAIL {case['table']} holds -1 entries" in out, out[-1500:]


def test_outputs_only_and_flow_control_on_a_stage(stage_sets, tmp_path):
    cfg = rtl_model.gain.GAIN.preset()
    design = hdl.generate(cfg, observe=False, flow_control=True)
    assert design.top == "ptm_gain_fc" and hdl.lint(design) == []
    assert {p.stage for p in design.ports if p.role == "expected"} == {"out"}
    _passes(design, stage_sets["gain"], tmp_path)


def _small_rom(c) -> bool:
    """A drawn normals config whose root ROM, if any, has at most 2^10 + 1 entries: a 2^16-entry case
    statement is valid RTL but takes the linters minutes (the presets' ROM has 2^8 + 1)."""
    return c.sqrt != "table" or c.sqrt_table_bits <= 10


DRAWN_NORMALS = (normals_configs() | normals_configs(channels=3)).filter(_small_rom)


def _drawn_specular(data) -> rtl_model.specular.SpecularConfig:
    ints = lambda lo, hi: data.draw(st.integers(lo, hi))  # noqa: E731
    return rtl_model.specular.SpecularConfig(
        name="drawn", power=data.draw(st.sampled_from(rtl_model.specular.POWERS)), half_frac=ints(4, 20),
        dot_frac=ints(2, 20), dot_round=data.draw(ROUNDINGS), table_bits=ints(1, 10),  # a RAM the bench fills
        pow_frac=ints(1, 20), pow_round=data.draw(ROUNDINGS), coef_frac=ints(1, 16))


@settings(max_examples=examples(10), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=gain_configs(), ncfg=DRAWN_NORMALS, mip_rounding=ROUNDINGS, data=st.data())
def test_drawn_stage_configs_generate_lint_clean_rtl(cfg, ncfg, mip_rounding, data):
    """Any valid config of a built stage gives RTL clean under both linters (widths at their ends: a
    cast that changes nothing, a bit never read, are warnings there)."""
    for c in (cfg, ncfg, _drawn_specular(data), rtl_model.mip.MipConfig(name="m", rounding=mip_rounding)):
        assert hdl.lint(hdl.generate(c)) == [], c


@pytest.mark.slow
@settings(max_examples=examples(5), deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                         HealthCheck.function_scoped_fixture])
@given(cfg=gain_configs(), mip_rounding=ROUNDINGS, seed=st.integers(0, 2**31), data=st.data())
def test_drawn_configs_pass_their_stage_sets(cfg, mip_rounding, seed, data, tmp_path_factory):
    spec = _drawn_specular(data)
    for c, stage in ((cfg, "gain"), (rtl_model.mip.MipConfig(name="m", rounding=mip_rounding), "mip"),
                     (spec, "specular"), (data.draw(DRAWN_NORMALS), "normals")):
        d = tmp_path_factory.mktemp("drawn") / "set"
        try:
            golden.generate_stage_set(stage, c, d, seed=seed, count=150)
        except rtl_model.ConfigError as e:  # the set's PTM case needs scales the drawn scale_fmt cannot hold
            assert stage in ("gain", "normals") and e.field == "scale", e
            continue
        design = hdl.generate(c)
        assert hdl.lint(design) == []
        _passes(design, d, tmp_path_factory.mktemp("sim"))


def test_a_stage_without_rtl_says_why():
    shader = rtl_model.STAGES["shader"]
    with pytest.raises(rtl_model.ConfigError, match="shader datapath has no RTL builder: no RTL yet: a float unit"):
        hdl.generate(shader.preset())


@pytest.mark.parametrize("mode", [Rounding.TRN, Rounding.TRN_ZERO])
def test_a_strict_compare_in_the_divider_fails_a_floored_config(tmp_path, mode):
    """R > D 2^k for R >= D 2^k in every step gives (Q - 1, R = D) wherever a step meets R = D 2^k exactly:
    the nearest modes round that back to the same quotient (the mutant is equivalent there), the floored
    ones do not, and the set's quotients exactly +-2^e make such steps happen at every bit."""
    cfg = rtl_model.normals.NormalsConfig(name="d", div_round=mode)
    d = tmp_path / "set"
    golden.generate_stage_set("normals", cfg, d, seed=4, count=100)
    design = hdl.generate(cfg)
    old = "fits = r >= dk;"
    assert design.sv.count(old) == cfg.quot_frac + 3  # the step function, in each step's module
    out = _simulate(design, d, tmp_path / "sim", sv=design.sv.replace(old, "fits = r > dk;"))
    assert "PASS" not in out and "stage quot" in out, out[-1500:]


@pytest.mark.parametrize("mode", list(Rounding))
def test_the_divider_in_every_rounding_and_both_roots(tmp_path, mode):
    """div_round in every mode (ties happen: the corner and concave cases hold exact halves), with the exact
    root floored or rounded alternately, and a narrower quotient."""
    sqrt_round = Rounding.TRN if list(Rounding).index(mode) % 2 else Rounding.RND
    cfg = rtl_model.normals.NormalsConfig(name="d", quot_frac=9, div_round=mode, sqrt_round=sqrt_round)
    d = tmp_path / "set"
    golden.generate_stage_set("normals", cfg, d, seed=2, count=200)
    design = hdl.generate(cfg)
    assert hdl.lint(design) == []
    _passes(design, d, tmp_path / "sim")


@pytest.mark.parametrize("stage,preset", BUILT)
def test_yosys_reads_every_built_preset(tmp_path, stage, preset):
    """Yosys's own front end elaborates the design (it parses some SystemVerilog differently from the two
    linters: `-18'(x)` is a cast of size -18 to Yosys 0.23) and its checks find no driver conflict or
    undriven wire; `ptmsim hdl cost` then synthesises it (docs/hdl.md has the figures)."""
    import subprocess

    from hdl._tools import yosys

    design = hdl.generate(rtl_model.STAGES[stage].preset(preset))
    src = tmp_path / f"{design.top}.sv"
    src.write_text(design.sv)
    r = subprocess.run([yosys(), "-q", "-p", f"read_verilog -sv {src.name}; hierarchy -check -top {design.top}; proc; "
                        "check -assert"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.stdout + r.stderr)[-2000:]


def test_a_header_line_longer_than_the_benchs_buffer_is_one_line(tmp_path):
    """A set's `// command:` line past 256 characters (nested --set options make one) comes to $fgets in
    chunks; only the chunk that starts a line counts, so the file still holds N vectors."""
    cfg = rtl_model.mip.MIP.preset()
    d = tmp_path / "set"
    golden.generate_stage_set("mip", cfg, d, seed=1, count=40, command="ptmsim golden generate " + "--set x=y " * 60)
    assert max(len(ln) for ln in (d / "out.hex").read_text().splitlines()) > 600
    _passes(hdl.generate(cfg), d, tmp_path / "sim")
