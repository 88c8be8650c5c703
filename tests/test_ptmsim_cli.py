import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import ptm
import reports
import rtl_model
from ptmsim.cli import main
from reports._report import area_text
from tests.helpers import random_ptm


@pytest.mark.parametrize("command, says", [
    (["info"], ["FILE.ptm", "--json", "payload"]),
    (["fit"], ["CAPTURE.lp", "--format", "1..100", "--pow2-scale", "SVD"]),
    (["relight"], ["--light", "+-1000", "--engine", "--datapath", "--profile"]),
    (["synth"], ["--seed", "0..2^63-1", "6..1000", "8..8192", "--force"]),
    (["report"], ["--quick", "--area", "--no-area", "--force", "synthesise"]),
    (["golden", "generate"], ["--count", "1..10^7", "--ptm", "byte-identical"]),
    (["golden", "check"], ["--ptm", "regenerate", "--json"]),
    (["hdl", "generate"], ["--datapath", "--set", "port map"]),
    (["hdl", "cost"], ["Yosys", "--fpga", "gate equivalent"]),
    (["bench"], ["--seconds", "0.001..60", "roofline"]),
    (["normals"], ["--method", "photometric stereo", "--capture", "--npy", "--bits", "--truth", "rim"]),
    (["mip"], ["--method", "--rounding", "box filter", "1x1", "atomically"]),
    (["compress"], ["--max-error", "JPEG-LS", "25 lights", "not every light"]),
    (["palettise"], ["--entries", "2..256", "--colour-in-table", "K-means", "PTM_FORMAT_PTM_C_LUT", "--seed"]),
    (["bump2ptm"], ["--specular", "--height-scale", "normal map", "height map", "fit error"]),
])
def test_help_explains_each_command(command, says, capsys):
    with pytest.raises(SystemExit) as e:
        main(command + ["--help"])
    assert e.value.code == 0
    out = " ".join(capsys.readouterr().out.split())  # argparse wraps lines
    assert "usage: ptmsim " + " ".join(command) in out
    for text in says:
        assert text in out, (command, text)


def test_top_level_help_lists_commands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for cmd in ("info", "fit", "relight", "synth", "report", "examples:"):
        assert cmd in out


def test_synth_fit_info_relight_pipeline(tmp_path, capsys):
    cap = tmp_path / "cap"
    assert main(["synth", "-o", str(cap), "--size", "40", "30", "--lights", "24", "--seed", "2"]) == 0
    out = tmp_path / "t.ptm"
    assert main(["fit", str(cap / "capture.lp"), "-o", str(out)]) == 0
    assert ptm.read_ptm(out).kind == "LRGB"
    assert main(["fit", str(cap / "capture.lp"), "-o", str(tmp_path / "j.ptm"), "--format", "JPEG_RGB"]) == 0
    assert ptm.read_ptm(tmp_path / "j.ptm").kind == "RGB"
    capsys.readouterr()
    assert main(["info", str(tmp_path / "j.ptm")]) == 0
    info = capsys.readouterr().out
    assert "PTM_FORMAT_JPEG_RGB" in info and "40 x 30" in info and "plane 17" in info
    for profile in ptm.PROFILES:
        png = tmp_path / f"{profile}.png"
        assert main(["relight", str(out), "--light", "1.5", "-0.5", "-o", str(png), "--profile", profile]) == 0
        img = np.asarray(Image.open(png))
        assert img.shape == (30, 40, 3)
        assert np.array_equal(img, ptm.relight(ptm.read_ptm(out), (1.5, -0.5), profile).image)


def test_bad_input_is_one_line_no_traceback(tmp_path):
    bad = tmp_path / "bad.ptm"
    bad.write_bytes(b"PTM_1.2\nPTM_FORMAT_LRGB\n4\n4\n1 1 1 1 1 1\n0 0 0 0 0 0\n" + bytes(10))
    r = subprocess.run([sys.executable, "-m", "ptmsim", "info", str(bad)], capture_output=True, text=True)
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptmsim: error:")
    assert "bad.ptm" in lines[0] and "truncated" in lines[0] and "byte" in lines[0]


def test_missing_files_and_bad_values_exit_1(tmp_path, capsys):
    assert main(["fit", str(tmp_path / "none.lp"), "-o", str(tmp_path / "x.ptm")]) == 1
    assert main(["relight", str(tmp_path / "none.ptm"), "--light", "0", "0", "-o", str(tmp_path / "x.png")]) == 1
    (tmp_path / "text.ptm").write_text("not a ptm\n")
    assert main(["info", str(tmp_path / "text.ptm")]) == 1
    err = capsys.readouterr().err
    assert err.count("ptmsim: error:") == 3 and err.count("\n") == 3
    assert not (tmp_path / "x.ptm").exists() and not (tmp_path / "x.png").exists()


def test_usage_errors_exit_2(capsys):
    for argv in (["relight", "x.ptm", "--light", "0"], ["synth", "-o", "s", "--lights", "3"],
                 ["report", "--timing", "ecp5-25f"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
    err = capsys.readouterr().err  # argparse quotes the choices differently across Python versions
    assert "--timing: invalid choice: 'ecp5-25f'" in err and "ecp5-85k" in err and "ice40" not in err


@pytest.mark.slow
def test_report_quick(tmp_path):
    """The main job in quick mode: every section, every figure rendered from results.json."""
    out = tmp_path / "rep"
    assert main(["report", "--quick", "--out", str(out)]) == 0
    results = json.loads((out / "results.json").read_text())
    index = (out / "index.md").read_text()
    for heading in ("## Error budget", "## Precision sweep", "## Error against light direction", "## Throughput",
                    "## Viewer compatibility", "## The seed's claims, measured", "## Fit error per light",
                    "## Reflectance operations (float64)", "## Mip-maps: the seed's claim, measured",
                    "## Compression: rate against distortion", "## Palettes", "## Bump maps as PTMs",
                    "## Float wires: the shader datapath", "## Parametric PTMs: focus, aperture, time"):
        assert heading in index
    fw = results["float_wires"]  # docs/shader.md: the bound holds on every frame, the answers are in the text
    assert fw["bound_exceeded"] == 0 and f"`{fw['cheapest_within_1_lsb']}`" in index
    for row in results["parametric"]["kinds"].values():  # the bound over the parameter square holds too
        assert all(d["bound_exceeded"] == 0 and 0 < d["bound_covered"] <= 1 for d in row["datapaths"].values())
    (inp,) = results["inputs"]
    refl = inp["reflectance"]
    assert sum(refl["counts"].values()) == inp["width"] * inp["height"]
    assert (out / refl["plot"]).stat().st_size > 0 and f"]({refl['plot']})" in index
    for key in ("ptm_against_truth", "ps_against_truth", "ptm_against_ps"):
        e = refl[key]
        assert 0 <= e["median"] <= e["p95"] and f"{e['mean']:.2f} / {e['median']:.2f} / {e['p95']:.2f}" in index
    assert refl["ps_against_truth"]["median"] < refl["ptm_against_truth"]["median"]
    comp = {r["encoding"]: r for r in inp["compression"]["rows"]}
    for r in comp.values():
        assert f"| {r['encoding']} | {r['bits_per_texel']:.2f} | {r['max_coefficient_error']} |" in index
    assert comp["raw LRGB"]["relit_max"] == 0 and comp["JPEG-LS NEAR 0"]["relit_max"] == 0
    assert comp["JPEG-LS NEAR 2"]["max_coefficient_error"] <= 2 < comp["JPEG q50"]["max_coefficient_error"]
    assert comp["JPEG-LS NEAR 0"]["bits_per_texel"] < comp["raw LRGB"]["bits_per_texel"] / 2
    jxl = [r for r in comp.values() if r.get("baseline")]  # JPEG XL lossless, verified by round trip
    assert len(jxl) == 2 and all(r["encoding"].startswith("JPEG XL lossless") for r in jxl)
    assert all(0 < r["bits_per_texel"] < comp["raw LRGB"]["bits_per_texel"] / 2 for r in jxl)
    best = min(r["bits_per_texel"] for r in jxl)
    verdict = "beats" if comp["JPEG-LS NEAR 0"]["bits_per_texel"] < best else "does not beat"
    assert f"{verdict} JPEG XL's best here ({best:.2f}," in index
    pal = inp["palette"]
    assert pal["lookup_bit_exact"] and (out / pal["plot"]).is_file() and f"]({pal['plot']})" in index
    for r in pal["rows"]:
        assert f"| {r['bits_per_texel']:.2f} | {r['max_coefficient_error']} | {r['max_colour_error']} |" in index
        assert r["used_entries"] <= r["entries"]
    by = {(r["entries"], r["format"]): r for r in pal["rows"]}
    assert by[(256, "PTM_FORMAT_PTM_LUT")]["relit_mean"] < by[(4, "PTM_FORMAT_PTM_LUT")]["relit_mean"]
    assert by[(256, "PTM_FORMAT_PTM_C_LUT")]["bits_per_texel"] + 20 < by[(256, "PTM_FORMAT_PTM_LUT")]["bits_per_texel"]
    assert {"palette 64, colour in the table (PTM_C_LUT)", "palette 16, colour per texel (PTM_LUT)"} <= set(comp)
    bump = inp["bump"]
    assert bump["source"] == "ground truth" and (out / bump["plot"]).is_file()
    for key in ("diffuse", "specular"):
        e = bump[key]
        assert 0 < e["mean_high"] <= e["max_high"] <= e["max"] and f"| {e['mean']:.2f} | {e['max']:.1f} |" in index
    for row in inp["mip"]["rows"]:
        assert row["unquantised_lum"]["max"] < 1e-9
        assert f"| {row['level']} | {row['width']}x{row['height']} |" in index
    study = refl["normals_study"]
    assert study["rows"] and f"**{study['cheapest_within_a_byte']}**" in index
    for row in study["rows"]:
        assert f"| {row['name']} | {row['bits']} | {row['rom_bits']} | {row['valid']} |" in index
    gs = refl["gain_study"]
    assert gs["rows"] and f"**{gs['cheapest_within_half_a_level']}**" in index
    for row in gs["rows"]:
        assert f"| {row['name']} | {row['bits']} | {row['valid']} | {row['saturated']} |" in index
    cheap = next(r for r in gs["rows"] if r["name"] == gs["cheapest_within_half_a_level"])
    assert cheap["relit_max"] <= 0.5 and all(r["bits"] >= cheap["bits"] for r in gs["rows"] if r["relit_max"] <= 0.5)
    ss = refl["specular_study"]
    assert ss["rows"] and f"**{ss['cheapest_within_six_levels'] or 'none'}**" in index
    for row in ss["rows"]:
        assert f"| {row['name']} | {row['bits']} | {row['rom_bits']} | {row['valid']} | {row['max']:.3f} |" in index
    best = next(r for r in study["rows"] if r["name"] == study["cheapest_within_a_byte"])
    assert max(best["max_byte_diff"]) <= 1
    assert all(r["bits"] + r["rom_bits"] >= best["bits"] + best["rom_bits"] for r in study["rows"]
               if max(r["max_byte_diff"]) <= 1)
    fit = inp["fit"]
    assert inp["name"] == "synthetic" and len(fit["fit"]["per_light"]) == 50
    # Every figure in index.md is rendered from results.json.
    assert f"RMSE {fit['fit']['overall']['rmse']:.2f}" in index
    for row in fit["fit"]["per_light"]:
        assert f"| {row['index']} | {row['lu']:+.3f} | {row['lv']:+.3f} |" in index
    for name, st in inp["budget"].items():
        assert f"| {name} | {st['max_abs']} | {st['mean']:+.3f} | {st['rms']:.3f} |" in index
        assert sum(st["hist"]) == st["count"]
    for name, h in results["environment"]["config_hashes"].items():
        if name in ("mmx", "vlsi"):
            assert f"{name} `{h}`" in index
    for row in results["sweep"]:
        h = row["hemisphere"]
        ge = area_text(row)
        assert f"| {row['name']} | {row['arch']} | {row['bits']} | {ge} | {h['max_abs']} | {h['rms']:.3f} |" in index
    for c in results["cheapest"].values():
        if c:
            assert f"**{c['name']}** ({c['bits']} bits" in index
    for f in results["throughput"]["figures"]:
        assert f"| {f['engine']} | {f['size']}^2 | {f['mpixels_per_s']:.1f} |" in index
    assert {"fit", "precision sweep", "throughput"} <= set(results["seconds"])  # each section's time, rendered
    for section, sec in results["seconds"].items():
        assert f"| {section} | {sec:.1f} |" in index
    images = [fit["files"]["comparison"], fit["files"]["psnr_plot"], inp["heat_plot"], results["pareto_plot"],
              inp["mip"]["plot"], inp["compression"]["plot"], inp["palette"]["plot"], inp["bump"]["plot"],
              *results["throughput_plots"].values()] + [r["file"] for r in fit["files"]["relit"]]
    for f in images:
        assert (out / f).is_file() and f in index
    assert any(r["outside_unit_disk"] for r in fit["files"]["relit"])
    # Hard shadows soften: the fit errs more inside cast shadows than on lit texels.
    shadowed = [r for r in fit["fit"]["per_light"] if r["rmse_in_cast_shadow"] is not None and r["shadow_fraction"] > 0.02]
    assert shadowed and all(r["rmse_in_cast_shadow"] > r["rmse_lit"] for r in shadowed)
    # Highlights spread: where a highlight is local (1..20% of texels; near the
    # zenith the flat tablet shines almost everywhere, which is sheen, not a
    # highlight), the fit errs more on it than on lit texels overall.
    glossy = [r for r in fit["fit"]["per_light"]
              if r["rmse_in_highlight"] is not None and 0.01 < r["highlight_fraction"] < 0.2]
    assert glossy and all(r["rmse_in_highlight"] > r["rmse_lit"] for r in glossy)
    claims = {c["claim"] for c in results["claims"]}
    assert {"8-bit coefficients suffice", "hard shadows soften",
            "smoothing is in light space; high spatial frequencies are kept"} <= claims
    # The datapath rows of the budget agree with the presets' own error bounds where they apply.
    assert inp["budget"]["datapath vlsi (vs canonical, same 8-bit PTM)"]["max_abs"] <= 1


def test_datapath_list_and_show(capsys):
    assert main(["datapath", "list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in rtl_model.PRESETS)
    assert main(["datapath", "show", "vlsi", "--set", "acc_bits=30", "--set", "lum_frac_bits=2"]) == 0
    out = capsys.readouterr().out
    assert "s(30-F).F" in out and "u9.2" in out and "error bound" in out and "LSB" in out


def test_datapath_show_bad_setting_exits_1(capsys):
    assert main(["datapath", "show", "mmx", "--set", "acc_bits=24"]) == 1
    assert "cannot be changed in the mmx datapath" in capsys.readouterr().err


def test_relight_with_the_model_engine(tmp_path, rng):

    p = random_ptm(rng, 5, 6)
    ptm.write_ptm(p, tmp_path / "p.ptm")
    for preset in rtl_model.PRESETS:
        png = tmp_path / f"{preset}.png"
        args = ["relight", str(tmp_path / "p.ptm"), "--light", "0.3", "-0.2", "-o", str(png), "--engine", "model",
                "--datapath", preset]
        assert main(args) == 0
        want = rtl_model.evaluate(ptm.read_ptm(tmp_path / "p.ptm"), (0.3, -0.2), rtl_model.preset(preset))
        assert np.array_equal(np.asarray(Image.open(png)), want)
    assert main(["relight", str(tmp_path / "p.ptm"), "--light", "0", "0", "-o", str(tmp_path / "x.png"),
                 "--set", "acc_bits=20"]) == 1


def test_bench_json_has_every_engine_and_size(capsys):
    assert main(["bench", "--sizes", "8", "16", "--seconds", "0.001", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    engines = {f["engine"] for f in doc["figures"]}
    presets = tuple(rtl_model.PRESETS)
    frame_presets = [n for n in presets if not rtl_model.preset(n).texel_light]
    assert engines == ({"numpy float64 reference", "opencl roofline probe", "opencl roofline probe (light maps)",
                        "opencl roofline probe (RGB PTM)", "opencl mmx with event counters", "opencl float32",
                        "opencl float32 RGB PTM"}
                       | {f"numpy model {n}" for n in presets} | {f"opencl {n}" for n in presets}
                       | {f"numpy model {n} (light maps)" for n in presets if n not in frame_presets}
                       | {f"opencl {n} RGB PTM" for n in frame_presets}
                       | {"numpy float64 normals", "numpy model normals", "opencl normals"}
                       | {"numpy mip level (float)", "numpy mip level (bytes)"}
                       | {"numpy float64 diffuse gain", "numpy float64 specular", "numpy model gain stage",
                          "numpy model specular unit", "opencl gain stage", "opencl vlsi + specular unit"}
                       | {"ptm palettise (256 entries)", "ptm JPEG-LS encode (lossless)", "ptm JPEG-LS decode"}
                       | {f"{e} {n}-lut {form}" for e in ("numpy model", "opencl") for n in ("mmx", "vlsi")
                          for form in ("LUT", "C_LUT")}
                       | {"opencl roofline probe (LUT)", "opencl roofline probe (C_LUT)"}
                       | {f"opencl roofline probe ({k})" for k in ("normals", "gain", "vlsi + specular", "shader")}
                       | {"opencl shader-fp32 (float wires)"})
    lut = [f for f in doc["figures"] if f["engine"].startswith("opencl") and f["engine"].endswith("LUT")
           and "probe" not in f["engine"]]
    assert lut and all(f["roofline_probe"] == f"opencl roofline probe ({f['engine'].split()[-1]})" for f in lut)
    rgb = [f for f in doc["figures"] if f["engine"].endswith("RGB PTM")]
    assert rgb and all(f["roofline_probe"] == "opencl roofline probe (RGB PTM)" for f in rgb)
    assert all(f["gb_per_s"] == pytest.approx(21 * f["texels"] / f["seconds_per_frame"] / 1e9) for f in rgb)
    for f in doc["figures"]:  # the fraction is the median of the rounds' fractions, each probe / engine time
        if f["roofline_fraction"] is not None:
            probe = next(g for g in doc["figures"] if g["engine"] == f["roofline_probe"] and g["size"] == f["size"])
            want = [p / t for p, t in zip(probe["round_seconds"], f["round_seconds"])]
            assert f["round_fractions"] == pytest.approx(want, rel=1e-12) and len(want) == doc["rounds"]
            assert min(want) <= f["roofline_fraction"] <= max(want)
        else:
            assert f["round_fractions"] == []
    for f in doc["figures"]:  # every OpenCL engine against its probe
        assert (f["roofline_fraction"] is None) == (not f["engine"].startswith("opencl") or "probe" in f["engine"])
    reflectance = {f["engine"]: f["roofline_probe"] for f in doc["figures"] if f["size"] == 8}
    assert reflectance["opencl normals"] == "opencl roofline probe (normals)"
    assert reflectance["opencl gain stage"] == "opencl roofline probe (gain)"
    assert reflectance["opencl vlsi + specular unit"] == "opencl roofline probe (vlsi + specular)"
    assert {f["size"] for f in doc["figures"]} == {8, 16}
    probes = {(f["engine"], f["size"]): f for f in doc["figures"] if "probe" in f["engine"]}
    for f in doc["figures"]:  # every figure consistent with the time it was measured in
        assert f["texels"] == f["size"] ** 2 and f["repeats"] >= 1 and f["seconds_per_frame"] > 0
        assert f["mpixels_per_s"] == pytest.approx(f["texels"] / f["seconds_per_frame"] / 1e6, rel=1e-12)
        assert f["seconds_per_frame"] == sorted(f["round_seconds"])[len(f["round_seconds"]) // 2]
        if f["roofline_probe"] is not None:
            probe = probes[(f["roofline_probe"], f["size"])]
            # per round the probe's time over the engine's, the median over the rounds
            ratios = sorted(p / t for p, t in zip(probe["round_seconds"], f["round_seconds"]))
            assert len(ratios) == doc["rounds"] and f["roofline_fraction"] == pytest.approx(ratios[len(ratios) // 2])
    assert doc["seed_mpixels_per_s"] == 6.5 and "cores" in doc["machine"]
    # the device named, and the loop each OpenCL engine got read from what PoCL compiled for it
    assert "Portable Computing Language" in doc["device"] and doc["target_cpu"]
    for f in doc["figures"]:
        if f["engine"].startswith("opencl"):  # a small grid's specialisation may have no loop (its work-items replicated)
            assert f["loop"] in ("zmm", "ymm", "xmm", "gpr") or (f["loop"] is None and f["size"] < 64), f
        else:
            assert f["loop"] is None, f


def test_bench_table(capsys):
    assert main(["bench", "--sizes", "8", "--seconds", "0.001"]) == 0
    out = capsys.readouterr().out
    assert "machine:" in out and "roofline" in out and "opencl mmx" in out and "upload" in out
    assert "OpenCL device: " in out and "compiling for " in out and " loop " in out


def test_the_loop_width_is_the_one_explain_reads():
    """`kernels.loop_width` (PoCL's cache folder found from the program binary) agrees with the widest
    registers of the loop `bench --explain` disassembles from a fresh cache; a device that is not PoCL
    has none."""
    import kernels

    p = reports.bench_ptm(64)
    s = kernels.Session(p)
    with kernels.recording() as used:
        s.launch((0.3, 0.2), rtl_model.preset("mmx"), count_events=False)
        s.finish()
    prog, name, _, size = used[-1]
    assert size == 64 * 64
    loop = kernels._explain.compiled_loop(prog, name, size)
    assert loop is not None and kernels.loop_width(prog, name, size) == loop.widest
    with kernels.recording() as used:  # bare enqueues of recorded kernels are recorded too
        s.study(rtl_model.preset("vlsi"), [(0.3, 0.2), (0.1, 0.5)])
    assert [entry[1] for entry in used] == ["eval_ptm", "study_stats"] * 2
    e = kernels.explain("mmx", 64, seconds=0.01)
    assert e.engine_code.work_item_loop.widest == loop.widest
    assert loop.instructions == e.engine_code.work_item_loop.instructions
    grind = kernels.Session(p, kernels._session.cl().Context([kernels.find_device("oclgrind")]),
                            extra_options=("-cl-opt-disable",))
    with kernels.recording() as used:
        grind.launch((0.3, 0.2), rtl_model.preset("vlsi"), count_events=False)
        grind.finish()
    prog, name, _, size = used[-1]
    assert kernels.loop_width(prog, name, size) is None


def test_verify_reports_bit_exact_and_errors(tmp_path, capsys, fitted):
    p = fitted["LRGB"]
    ptm.write_ptm(p, tmp_path / "s.ptm")
    assert main(["verify", "--ptm", str(tmp_path / "s.ptm"), "--lights", "4", "--datapath", "mmx", "vlsi"]) == 0
    out = capsys.readouterr().out
    assert out.count("bit-exact") == 2 and "in domain" in out and "bound" in out


def test_verify_fails_on_a_mismatch(monkeypatch, capsys):
    import kernels

    monkeypatch.setattr(kernels, "compare", lambda s, light, cfg: f"{cfg.name}: first mismatch at texel (row 0)")
    assert main(["verify", "--lights", "2", "--datapath", "vlsi"]) == 1
    assert "2 of 2 differ" in capsys.readouterr().out


def test_relight_with_the_opencl_engine(tmp_path, rng):
    from tests.helpers import random_ptm
    import rtl_model

    p = random_ptm(rng, 5, 6)
    ptm.write_ptm(p, tmp_path / "p.ptm")
    png = tmp_path / "cl.png"
    assert main(["relight", str(tmp_path / "p.ptm"), "--light", "0.3", "-0.2", "-o", str(png), "--engine", "opencl",
                 "--datapath", "vlsi", "--set", "acc_bits=26"]) == 0
    cfg = rtl_model.apply_settings(rtl_model.preset("vlsi"), ["acc_bits=26"])
    assert np.array_equal(np.asarray(Image.open(png)), rtl_model.evaluate(ptm.read_ptm(tmp_path / "p.ptm"),
                                                                          (0.3, -0.2), cfg))


def test_hdl_generate_lint_and_test(tmp_path, capsys):
    assert main(["hdl", "generate", "--datapath", "vlsi", "--set", "lum_frac_bits=2", "-o", str(tmp_path / "rtl")]) == 0
    out = capsys.readouterr().out
    top = "ptm_vlsi_" + rtl_model.preset("vlsi").replace(lum_frac_bits=2).config_hash()[:8]  # not the preset
    assert f"{top}, 5 pipeline stages" in out
    assert {p.name for p in (tmp_path / "rtl").iterdir()} == {f"{top}.sv", f"{top}.json", f"tb_{top}.sv",
                                                          ptm.OUTPUT_MARKER}
    assert "lum_frac_bits=2" in (tmp_path / "rtl" / f"{top}.sv").read_text()
    assert main(["hdl", "generate", "--datapath", "vlsi", "--outputs-only", "-o", str(tmp_path / "int")]) == 0
    capsys.readouterr()
    port_map = json.loads((tmp_path / "int" / "ptm_vlsi.json").read_text())
    assert {p["name"] for p in port_map["ports"] if p["role"] == "expected"} == {"exp_out_0", "exp_out_1", "exp_out_2"}
    assert main(["hdl", "generate", "--datapath", "vlsi", "--flow-control", "-o", str(tmp_path / "fc")]) == 0
    assert "ptm_vlsi_fc, 5 pipeline stages" in capsys.readouterr().out
    assert "input  logic out_ready" in (tmp_path / "fc" / "ptm_vlsi_fc.sv").read_text()
    assert main(["hdl", "generate", "--datapath", "vlsi", "--axis", "-o", str(tmp_path / "axis")]) == 0
    assert "ptm_vlsi_fc, 5 pipeline stages, the result ports only" in capsys.readouterr().out
    assert {"ptm_vlsi_axis.sv", "tb_ptm_vlsi_axis.sv", "ptm_vlsi_fc.sv"} <= {p.name for p in (tmp_path / "axis").iterdir()}
    assert main(["hdl", "generate", "--datapath", "vlsi", "--axis", "--register-slices", "-o", str(tmp_path / "sl")]) == 0
    assert "module ptm_vlsi_axis_slice" in (tmp_path / "sl" / "ptm_vlsi_axis.sv").read_text()
    assert main(["hdl", "generate", "--datapath", "vlsi", "--register-slices", "-o", str(tmp_path / "x")]) == 1
    assert "give --axis too" in capsys.readouterr().err
    assert main(["hdl", "lint", "--datapath", "mmx16"]) == 0
    assert "lint-only -Wall and slang -Weverything are clean" in capsys.readouterr().out
    assert main(["golden", "generate", "--datapath", "mmx", "--count", "200", "--out", str(tmp_path / "g")]) == 0
    capsys.readouterr()
    assert main(["hdl", "test", "--datapath", "mmx", "--random", "200", "--golden", str(tmp_path / "g"), "--axis",
                 "--register-slices"]) == 0
    out = capsys.readouterr().out
    assert "AXI4-Stream wrapper with register slices: PASS" in out
    assert "golden_files:" in out and "0 mismatches" in out and out.strip().endswith("PASS")
    # each board's functional coverage of ties and saturations, and the YAML cocotb-coverage wrote
    assert out.count("tie and saturation bins hit") == 2 and "lum8 clamp at 255, L > 255 (PACKUSWB)" in out
    assert "coverage (cocotb-coverage YAML): " in out
    for extra, says in ((["--sva"], "give --golden DIR"), (["--golden", str(tmp_path / "g"), "--register-slices"],
                                                            "give --axis too")):
        assert main(["hdl", "test", "--datapath", "mmx", *extra]) == 1
        assert says in capsys.readouterr().err
    assert main(["hdl", "test", "--datapath", "mmx", "--random", "30", "--waves"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("waveform: "))
    assert Path(line.split(": ", 1)[1]).suffix == ".fst" and Path(line.split(": ", 1)[1]).stat().st_size > 0
    # a set made for another config is refused, naming both
    assert main(["hdl", "test", "--datapath", "mmx-wide", "--golden", str(tmp_path / "g")]) == 1
    assert "holds vectors for config mmx" in capsys.readouterr().err


def test_hdl_test_verdict_lines():
    from ptmsim.commands.hdl import _verdict

    assert _verdict("- V e r i l a t i o n\nPASS 3 vectors, 9 stage comparisons\n- Verilator: $finish") == \
        "PASS 3 vectors, 9 stage comparisons"
    assert _verdict("MISMATCH vector 2 stage out lane 0\nFAIL 1 of 9 comparisons") == "FAIL 1 of 9 comparisons"
    assert _verdict("MISMATCH vector 2 stage out lane 0") == "FAIL MISMATCH vector 2 stage out lane 0"
    assert _verdict("%Error: Assertion failed") == "FAIL (no verdict printed)"


@pytest.mark.slow
def test_hdl_cost_json(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PTMSIM_CACHE", str(tmp_path / "cache"))
    assert main(["hdl", "cost", "--datapath", "vlsi", "--set", "weight_bits=8", "--set", "color_norm=shift8",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["gate_equivalents"] > 0 and set(doc["stages"]) == {"products", "acc", "lum", "color_product", "out"}
    assert main(["hdl", "cost", "--datapath", "vlsi", "--set", "weight_bits=99"]) == 1
    assert "weight_bits 99 is outside 2..32" in capsys.readouterr().err


# -- normals, diffuse gain, specular (docs/reflectance.md) ---------------------------------


@pytest.fixture(scope="module")
def synth_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("refl")
    assert main(["synth", "-o", str(d / "cap"), "--size", "64", "48", "--lights", "30"]) == 0
    assert main(["fit", str(d / "cap" / "capture.lp"), "-o", str(d / "p.ptm")]) == 0
    return d


def test_synth_writes_its_ground_truth_normals(synth_dir):
    truth = np.load(synth_dir / "cap" / "normals.npy")
    assert truth.shape == (48, 64, 3) and truth.dtype == np.float32
    assert np.allclose(np.linalg.norm(truth, axis=-1), 1, atol=1e-6)
    png = np.asarray(Image.open(synth_dir / "cap" / "normals.png"))
    assert np.array_equal(png, ptm.normal_map_bytes(truth.astype(np.float64)))


@pytest.mark.parametrize("method", [None, "lstsq", "seed", "ptm", "ps"])
def test_normals_command(synth_dir, method, capsys):
    """Each method through the command line; unset is robust; ptm is seed's older name."""
    d = synth_dir
    extra = [] if method is None else ["--method", method]
    if method == "ps":
        extra += ["--capture", str(d / "cap" / "capture.lp")]
    out_png, out_npy = d / f"n_{method}.png", d / f"n_{method}.npy"
    assert main(["normals", str(d / "p.ptm"), "-o", str(out_png), "--npy", str(out_npy),
                 "--truth", str(d / "cap" / "normals.npy")] + extra) == 0
    said = capsys.readouterr().out
    seed = method in ("seed", "ptm")
    assert "angular error" in said and ("interior" in said) == seed
    assert ("robust Lambertian fit" in said) == (method is None)
    n = np.load(out_npy)
    p = ptm.read_ptm(d / "p.ptm")
    want = {None: lambda: ptm.normals_robust(p), "lstsq": lambda: ptm.normals_lstsq(p),
            "seed": lambda: ptm.normals(p).normals, "ptm": lambda: ptm.normals(p).normals,
            "ps": lambda: ptm.photometric_stereo(ptm.load_capture(d / "cap" / "capture.lp"))}[method]()
    assert np.array_equal(n, want.astype(np.float32))
    assert np.array_equal(np.asarray(Image.open(out_png)), ptm.normal_map_bytes(want))
    assert main(["normals", str(d / "p.ptm"), "-o", str(d / "n16.png"), "--bits", "16"] + extra) == 0
    import imagecodecs
    assert np.array_equal(imagecodecs.png_decode((d / "n16.png").read_bytes()), ptm.normal_map_bytes(want, 16))


def test_normals_command_refusals(synth_dir, tmp_path, capsys):
    d = synth_dir
    small = tmp_path / "small.ptm"
    ptm.write_ptm(ptm.Ptm(np.zeros((4, 4, 6), np.uint8), np.zeros((4, 4, 3), np.uint8), np.ones(6),
                          np.zeros(6, int)), small)
    cases = [
        (["normals", str(d / "p.ptm"), "-o", str(tmp_path / "x.png"), "--method", "ps"], "needs the capture"),
        (["normals", str(small), "-o", str(tmp_path / "x.png"), "--method", "ps", "--capture",
          str(d / "cap" / "capture.lp")], "64x48, the PTM 4x4"),
        (["normals", str(d / "p.ptm"), "-o", str(tmp_path / "x.png"), "--capture", str(d / "cap" / "capture.lp")],
         "--capture is for --method ps"),
        (["normals", str(small), "-o", str(tmp_path / "x.png"), "--truth", str(d / "cap" / "normals.npy")],
         "holds (48, 64, 3)"),
    ]
    for argv, says in cases:
        assert main(argv) == 1
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()  # nothing written on a refusal


def test_relight_with_diffuse_gain_and_specular(synth_dir, tmp_path, capsys):
    d = synth_dir
    p = ptm.read_ptm(d / "p.ptm")
    run = lambda *extra: main(["relight", str(d / "p.ptm"), "--light", "0.4", "-0.2", "-o", str(tmp_path / "o.png"),
                               *extra])
    assert run("--diffuse-gain", "1") == 0  # g = 1: the plain reference, byte for byte
    assert np.array_equal(np.asarray(Image.open(tmp_path / "o.png")), ptm.relight(p, (0.4, -0.2)).image)
    assert run("--diffuse-gain", "2.5") == 0
    f = ptm.diffuse_gain(p, 2.5)
    lum = ptm.evaluate_polynomial(f.coeffs, 0.4, -0.2)
    want = np.clip(np.floor(p.rgb * lum[..., None] / 255 + 0.5), 0, 255).astype(np.uint8)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "o.png")), want)
    assert run("--diffuse-gain", "2.5", "--engine", "model", "--datapath", "vlsi") == 0
    q = ptm.diffuse_gain_ptm(p, 2.5)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "o.png")),
                          rtl_model.evaluate(q, (0.4, -0.2), rtl_model.preset("vlsi")))
    assert run("--specular", "0.7", "0.5", "20") == 0
    assert np.array_equal(np.asarray(Image.open(tmp_path / "o.png")), ptm.specular(p, (0.4, -0.2), 0.7, 0.5, 20))
    capsys.readouterr()
    for extra, says in [(["--diffuse-gain", "0"], "0 < g <= 100"), (["--diffuse-gain", "1e9"], "0 < g <= 100"),
                        (["--specular", "1", "1", "0"], "0 < n <= 10000"),
                        (["--specular", "1", "1", "5.5", "--engine", "model", "--specular-datapath",
                          "specular-squaring"], "integer 1..1024"),
                        (["--diffuse-gain", "2", "--specular", "1", "1", "5"], "choose one"),
                        (["--diffuse-gain", "2.3", "--profile", "jpview"], "steps of 0.125"),
                        (["--diffuse-gain", "0.5", "--profile", "jpview"], "1..12.5"),
                        (["--specular", "0.4", "0.7", "101", "--profile", "jpview"], "exponent lies in 0..100"),
                        (["--specular", "0.405", "0.7", "20", "--profile", "jpview"], "steps of 0.01"),
                        (["--specular", "40", "70", "75"], "KD 40 is above 1"),
                        (["--specular", "0.4", "70", "75"], "KS 70 is above 1"),
                        (["--specular", "0.4", "x", "75"], "fraction 0..1 or a percentage"),
                        (["--specular", "150%", "0.5", "75"], "0..1 (0%..100%)"),
                        (["--specular", "0.4", "0.7", "20", "--specular-model", "modulated", "--profile",
                          "rtiviewer"], "--specular-model"),
                        (["--specular", "0.4", "0.7", "20", "--rtiviewer-pow", "powi"], "--rtiviewer-pow"),
                        (["--specular", "0.405", "0.7", "20", "--profile", "rtiviewer"], "steps of 1%"),
                        (["--specular", "0.4", "0.7", "7.5", "--profile", "rtiviewer"], "integer 1..150"),
                        (["--specular", "0.4", "0.7", "nan", "--profile", "rtiviewer"], "integer 1..150"),
                        (["--specular", "0.4", "0.7", "inf", "--profile", "rtiviewer"], "integer 1..150"),
                        (["--diffuse-gain", "0.5", "--profile", "rtiviewer"], "1..10")]:
        assert run(*extra) == 1, extra
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, (extra, err)


def test_relight_specular_units_and_rtiviewer_operations(synth_dir, tmp_path):
    d = synth_dir
    p = ptm.read_ptm(d / "p.ptm")
    out = tmp_path / "o.png"
    run = lambda *extra: main(["relight", str(d / "p.ptm"), "--light", "0.4", "-0.2", "-o", str(out), "--force",
                               *extra])
    image = lambda: np.asarray(Image.open(out))
    assert run("--specular", "40%", "70%", "20") == 0  # a percentage is the fraction
    assert np.array_equal(image(), ptm.specular(p, (0.4, -0.2), 0.4, 0.7, 20))
    assert run("--specular", "0.4", "0.7", "20", "--specular-model", "modulated") == 0
    assert np.array_equal(image(), ptm.specular(p, (0.4, -0.2), 0.4, 0.7, 20, model="modulated"))
    assert not np.array_equal(image(), ptm.specular(p, (0.4, -0.2), 0.4, 0.7, 20))
    assert run("--profile", "rtiviewer", "--specular", "40%", "0.7", "75") == 0  # RTIViewer's defaults
    assert np.array_equal(image(), ptm.rtiviewer_specular(p, 0.4, -0.2))
    assert run("--profile", "rtiviewer", "--specular", "40%", "0.7", "75", "--rtiviewer-pow", "powi") == 0
    assert np.array_equal(image(), ptm.rtiviewer_specular(p, 0.4, -0.2, pow_mode="powi"))
    assert run("--profile", "rtiviewer", "--diffuse-gain", "2") == 0
    assert np.array_equal(image(), ptm.rtiviewer_diffuse_gain(p, 0.4, -0.2, 2.0))
    assert main(["normals", str(d / "p.ptm"), "-o", str(out), "--force", "--profile", "rtiviewer",
                 "--npy", str(tmp_path / "n.npy")]) == 0
    n, _ = ptm.rtiviewer_normals(p)
    assert np.array_equal(image(), ptm.rtiviewer_normal_map(n))
    assert np.array_equal(np.load(tmp_path / "n.npy"), n)
    # jpview's own, at its defaults
    assert run("--profile", "jpview", "--specular", "40%", "78%", "75") == 0
    assert np.array_equal(image(), ptm.jpview_specular(p, 0.4, -0.2))
    assert run("--profile", "jpview", "--diffuse-gain", "3.5") == 0
    assert np.array_equal(image(), ptm.jpview_diffuse_gain(p, 0.4, -0.2))
    assert main(["normals", str(d / "p.ptm"), "-o", str(out), "--force", "--profile", "jpview",
                 "--npy", str(tmp_path / "n.npy")]) == 0
    n, _ = ptm.jpview_normals(p)
    assert np.array_equal(image(), ptm.jpview_normal_map(n))
    assert np.array_equal(np.load(tmp_path / "n.npy"), n)
    rgb = tmp_path / "rgb.ptm"
    ptm.write_ptm(random_ptm(np.random.default_rng(3), 5, 4, "RGB"), rgb)
    assert main(["normals", str(rgb), "-o", str(out), "--force", "--profile", "jpview"]) == 1


def test_normals_command_on_the_fixed_point_datapath(synth_dir, capsys):
    d = synth_dir
    p = ptm.read_ptm(d / "p.ptm")
    out = d / "nm.png"
    assert main(["normals", str(d / "p.ptm"), "-o", str(out), "--engine", "model", "--datapath", "normals-table",
                 "--set", "quot_frac=8", "--npy", str(d / "nm.npy")]) == 0
    said = capsys.readouterr().out
    cfg = rtl_model.normals.NormalsConfig(name="x", quot_frac=8, sqrt="table", sqrt_table_bits=8)
    r = rtl_model.normals.run_normals(cfg, p.coeffs, p.scale, p.bias)
    img = np.asarray(Image.open(out))
    assert np.array_equal(img[r.valid], r.out[r.valid])  # bit for bit where the datapath answers
    fl = ptm.normal_map_bytes(ptm.normals(p).normals)
    assert np.array_equal(img[~r.valid], fl[~r.valid])  # the float rim maximum elsewhere
    assert f"{int(r.valid.sum())} texels in fixed point" in said
    n = np.load(d / "nm.npy")
    assert np.allclose(np.linalg.norm(n, axis=-1), 1, atol=1e-6)
    assert main(["normals", str(d / "p.ptm"), "-o", str(d / "nk.png"), "--engine", "opencl", "--datapath",
                 "normals-table", "--set", "quot_frac=8"]) == 0
    assert np.array_equal(np.asarray(Image.open(d / "nk.png")), img)  # the kernel: the same bytes
    capsys.readouterr()
    for argv, says in [(["--set", "quot_frac=8"], "add --engine model"),
                       (["--engine", "model", "--set", "sqrt=newton"], "sqrt 'newton'"),
                       (["--engine", "model", "--datapath", "vlsi"], "unknown normals datapath"),
                       (["--engine", "model", "--bits", "16"], "8-bit"),
                       (["--engine", "model", "--method", "ps", "--capture", str(d / "cap" / "capture.lp")],
                        "--method ps has no datapath"),
                       (["--engine", "opencl", "--method", "robust"], "--method robust has no datapath"),
                       (["--profile", "rtiviewer", "--method", "lstsq"], "--method seed with the reference")]:
        assert main(["normals", str(d / "p.ptm"), "-o", str(d / "bad.png")] + argv) == 1
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, (argv, err)
    assert not (d / "bad.png").exists()


def test_fit_and_info_of_a_lum_ptm(synth_dir, capsys):
    d = synth_dir
    assert main(["fit", str(d / "cap" / "capture.lp"), "-o", str(d / "lum.ptm"), "--format", "LUM"]) == 0
    p = ptm.read_ptm(d / "lum.ptm")
    assert p.format == "PTM_FORMAT_LUM" and np.all(p.rgb == 255)
    assert p.equal(ptm.fit_ptm(ptm.load_capture(d / "cap" / "capture.lp"), "LUM").replace(format="PTM_FORMAT_LUM",
                                                                                            version="PTM_1.2"))
    capsys.readouterr()
    assert main(["info", str(d / "lum.ptm")]) == 0
    assert "PTM_FORMAT_LUM (one polynomial, no colour" in capsys.readouterr().out


@pytest.mark.parametrize("method", ["float", "bytes"])
def test_mip_command(synth_dir, method, capsys, tmp_path):
    d = synth_dir
    out = tmp_path / f"mip_{method}"
    assert main(["mip", str(d / "p.ptm"), "-o", str(out), "--method", method]) == 0
    p = ptm.read_ptm(d / "p.ptm")
    want = ptm.mip_levels(p, method)
    files = sorted(out.glob("level_*.ptm"))
    assert [f.name for f in files] == [f"level_{k:02d}.ptm" for k in range(len(want))]
    for f, q in zip(files, want):
        assert ptm.read_ptm(f).equal(q.replace(format="PTM_FORMAT_LRGB", version="PTM_1.2"))
    assert "64x48, 32x24" in capsys.readouterr().out
    assert main(["mip", str(d / "p.ptm"), "-o", str(out), "--method", "float", "--rounding", "TRN"]) == 1
    assert "--rounding is for --method bytes" in capsys.readouterr().err


@pytest.mark.parametrize("near", [0, 2])
def test_fit_writes_jpegls(synth_dir, near, capsys):
    d = synth_dir
    out = d / f"jls{near}.ptm"
    assert main(["fit", str(d / "cap" / "capture.lp"), "-o", str(out), "--format", "JPEGLS_LRGB", "--near",
                 str(near), "--max-error", "255"]) == 0
    q, p = ptm.read_ptm(out), ptm.read_ptm(d / "p.ptm")
    err = max(np.abs(q.coeffs.astype(int) - p.coeffs).max(), np.abs(q.rgb.astype(int) - p.rgb).max())
    assert err <= near and q.format == "PTM_FORMAT_JPEGLS_LRGB"
    capsys.readouterr()
    assert main(["info", str(out)]) == 0
    assert "a0 JPEG-LS" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:  # argparse's refusal of a value outside 0..32
        main(["fit", str(d / "cap" / "capture.lp"), "-o", str(out), "--format", "JPEGLS_LRGB", "--near", "40"])
    assert e.value.code == 2 and "0..32" in capsys.readouterr().err


@pytest.mark.parametrize("in_table", [False, True])
def test_palettise_info_and_relight_through_a_lookup(synth_dir, in_table, capsys, tmp_path):
    d = synth_dir
    out = tmp_path / "pal.ptm"
    argv = ["palettise", str(d / "p.ptm"), "-o", str(out), "--entries", "32", "--seed", "4"]
    assert main(argv + (["--colour-in-table"] if in_table else [])) == 0
    said = capsys.readouterr().out
    fmt = "PTM_FORMAT_PTM_C_LUT" if in_table else "PTM_FORMAT_PTM_LUT"
    p, q = ptm.read_ptm(d / "p.ptm"), ptm.read_ptm(out)
    assert q.format == fmt and q.palette.entries <= 32 and f"wrote {out}: {fmt}" in said and "relit error max" in said
    assert q.equal(ptm.palettise(p, 32, in_table, seed=4).replace(format=fmt, version="PTM_1.2"))
    assert main(["info", str(out)]) == 0
    assert "colour " + ("in the table" if in_table else "per texel") in capsys.readouterr().out
    for engine in ("model", "opencl"):
        png = tmp_path / f"{engine}.png"
        assert main(["relight", str(out), "--light", "0.4", "0.2", "--engine", engine, "--datapath", "vlsi-lut",
                     "-o", str(png)]) == 0
        assert "lookup datapath vlsi-lut" in capsys.readouterr().out
        img = np.asarray(Image.open(png))
        assert np.array_equal(img, rtl_model.evaluate(q, (0.4, 0.2), rtl_model.preset("vlsi")))
    # an unpalettised PTM through a lookup: one line naming the problem
    assert main(["relight", str(d / "p.ptm"), "--light", "0", "0", "--engine", "model", "--datapath", "mmx-lut",
                 "-o", str(tmp_path / "x.png")]) == 1
    assert "palettise it first" in capsys.readouterr().err
    # the chain's operations that a lookup cannot take: refused naming the base datapath
    for extra, says in ((["--diffuse-gain", "2"], "leaves no palette to look up: use the base datapath mmx"),
                        (["--specular", "1", "1", "20"], "palette lookup, which the chain does not take: use its "
                                                         "base datapath mmx")):
        assert main(["relight", str(out), "--light", "0", "0", "--engine", "model", "--datapath", "mmx-lut",
                     "-o", str(tmp_path / "x.png"), *extra]) == 1
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, err
    assert main(["datapath", "show", "mmx-lut"]) == 0
    shown = capsys.readouterr().out
    assert "lum_table" in shown and "an RGB PTM: a table of polynomials, an index per channel" in shown


@pytest.mark.parametrize("in_table", [False, True])
def test_palettise_info_and_relight_an_rgb_ptm(synth_dir, in_table, capsys, tmp_path):
    d = synth_dir
    rgb = tmp_path / "rgb.ptm"
    assert main(["fit", str(d / "cap" / "capture.lp"), "-o", str(rgb), "--format", "RGB"]) == 0
    out = tmp_path / "pal.ptm"
    assert main(["palettise", str(rgb), "-o", str(out), "--entries", "32", "--seed", "4"]
                + (["--colour-in-table"] if in_table else [])) == 0
    said = capsys.readouterr().out
    q = ptm.read_ptm(out)
    assert q.kind == "RGB" and q.palette.colour_in_table == in_table and "colour byte error" not in said
    assert q.equal(ptm.palettise(ptm.read_ptm(rgb), 32, in_table, seed=4).replace(format=q.format, version="PTM_1.2"))
    assert main(["info", str(out)]) == 0
    assert ("each a texel's R, G, B polynomials" if in_table else "an index per channel") in capsys.readouterr().out
    for engine in ("model", "opencl"):
        png = tmp_path / f"{engine}.png"
        assert main(["relight", str(out), "--light", "0.4", "0.2", "--engine", engine, "--datapath", "mmx16-lut",
                     "-o", str(png)]) == 0
        assert np.array_equal(np.asarray(Image.open(png)), rtl_model.evaluate(q, (0.4, 0.2), rtl_model.preset("mmx16")))


# -- the shader datapath: float wires (docs/shader.md) -----------------------------------


@pytest.mark.parametrize("engine", ["model", "opencl"])
def test_relight_on_the_shader_datapath(synth_dir, engine, capsys, tmp_path):
    """Each shader preset by both engines gives the model's image, and says its formats and its bound."""
    p = ptm.read_ptm(synth_dir / "p.ptm")
    for name, cfg in rtl_model.shader.SHADER_PRESETS.items():
        out = tmp_path / f"{name}.png"
        assert main(["relight", str(synth_dir / "p.ptm"), "--light", "0.3", "-0.2", "--engine", engine,
                     "--datapath", name, "-o", str(out)]) == 0
        said = capsys.readouterr().out
        assert f"shader datapath {name}" in said and "LSB of float64 (bound)" in said
        want = rtl_model.shader.SHADER.run_ptm(cfg, p, (0.3, -0.2)).out
        assert np.array_equal(np.asarray(Image.open(out)), want)


@pytest.mark.parametrize("args, says", [
    (["--set", "fragment_fmt=e9m30"], "fragment_fmt e9m30"),
    (["--set", "rounding=sideways"], "RNE, RNA, RTZ, RUP, RDN"),
    (["--set", "fragment_fmt=fp16,wide"], "unknown modifier 'wide'"),
    (["--specular", "1", "0.5", "20"], "evaluates the PTM alone"),
    (["--diffuse-gain", "2"], "evaluates the PTM alone")])
def test_the_shader_datapath_refuses_by_name(synth_dir, args, says, capsys, tmp_path):
    assert main(["relight", str(synth_dir / "p.ptm"), "--light", "0.3", "0", "--engine", "model", "--datapath",
                 "shader-mediump", "-o", str(tmp_path / "x.png"), *args]) == 1
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err and not (tmp_path / "x.png").exists()


def test_an_overflowing_light_leaves_the_bound_and_says_so(synth_dir, capsys, tmp_path):
    assert main(["relight", str(synth_dir / "p.ptm"), "--light", "300", "0", "--engine", "model", "--datapath",
                 "shader-mediump", "-o", str(tmp_path / "x.png")]) == 0
    said = capsys.readouterr().out
    assert "overflow events out " in said and "terms 1" in said and "outside the error bound's domain" in said


def test_datapath_list_and_show_the_shader(capsys):
    assert main(["datapath", "list"]) == 0
    assert "shader-mediump shader datapath, float wires: vertex fp16, fragment fp16" in capsys.readouterr().out
    assert main(["datapath", "show", "shader-mediump", "--set", "fragment_fmt=e4m9,ftz"]) == 0
    out = capsys.readouterr().out
    assert "lum             texel    14  float    e4m9,ftz (14-bit pattern)" in out and "error bound on" in out
    assert main(["datapath", "show", "shader-bf16", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["config"]["fragment_fmt"] == "bf16" and doc["bound"]["lsb"] >= 1
    assert {w["stage"]: w["float_format"] for w in doc["wires"] if "float_format" in w}["lum"] == "bf16"


def test_datapath_show_over_the_parameter_square(synth_dir, capsys):
    assert main(["datapath", "show", "vlsi", "--ptm", str(synth_dir / "p.ptm"), "--domain", "square", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["bound"]["domain"] == "square" and doc["bound"]["lights"] == 13 * 13 + 16
    assert main(["datapath", "show", "shader-mediump", "--domain", "square"]) == 0
    assert "parameter points (the square)" in capsys.readouterr().out
