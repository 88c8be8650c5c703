"""Parametric PTMs (docs/parametric.md): parameter files, the fit over two parameters or one, the focus and
time generators, and the command line around them."""

import numpy as np
import pytest
from PIL import Image

import ptm
import rtl_model
from ptmsim.cli import main

GOOD = """# ptmsim parameters: focus aperture
3
a.png -1 -1
b.png 0.5 0.25
c.png 1 1e-1
"""


def test_a_parameter_file_reads_and_round_trips(tmp_path):
    s = ptm.parse_params(GOOD, "x.lp")
    assert s.names == ("focus", "aperture") and s.paths == ("a.png", "b.png", "c.png") and len(s) == 3
    assert s.values.tolist() == [[-1, -1], [0.5, 0.25], [1, 0.1]] and s.terms is None
    ptm.write_params(s, tmp_path / "p.lp")
    again = ptm.read_params(tmp_path / "p.lp")
    assert again.names == s.names and again.paths == s.paths and np.array_equal(again.values, s.values)
    assert isinstance(ptm.read_lights_or_params(tmp_path / "p.lp"), ptm.ParamSet)
    one = ptm.parse_params("# ptmsim parameters: time -\nf0.png -1\nf1.png 0.5 0\n")
    assert one.names == ("time", None) and one.lv.tolist() == [0, 0] and one.terms == (0, 3, 5)


@pytest.mark.parametrize("text, says, line", [
    ("a.png 0 0\n", "starts with", 1),
    ("# ptmsim parameters: focus\na.png 0 0\n", "names two parameters", 1),
    ("# ptmsim parameters: - focus\na.png 0 0\n", "names two parameters", 1),
    ("# ptmsim parameters: focus aperture\na.png 0 1.5\n", "aperture = 1.5 is outside -1..1", 2),
    ("# ptmsim parameters: focus aperture\na.png 0\n", "expected 'path u v'", 2),
    ("# ptmsim parameters: time -\na.png 0 0.5\n", "gives v = 0.5", 2),
    ("# ptmsim parameters: focus aperture\n2\na.png 0 0\n", "count line says 2", None),
    ("# ptmsim parameters: focus aperture\na.png 0,5 0\n", "decimal point", 2),
])
def test_bad_parameter_files_are_refused_by_line(text, says, line):
    with pytest.raises(ptm.PtmError, match=says) as e:
        ptm.parse_params(text, "bad.lp")
    assert e.value.file == "bad.lp" and (line is None or e.value.line == line)


def test_one_parameter_fits_u_alone_and_exactly():
    """Frames exactly quadratic in t: the fit recovers the three terms and leaves a1, a2, a4 at 0 (the
    six-term solver would be rank-deficient: v is 0 everywhere)."""
    t = np.linspace(-1, 1, 9)
    rng = np.random.default_rng(2)
    c = rng.uniform(20, 80, (3, 4, 5, 3))  # per texel and channel: I = c0 + c1 t + c2 t^2
    frames = c[0] + c[1] * t[:, None, None, None] + c[2] * t[:, None, None, None] ** 2
    params = ptm.ParamSet(np.stack([t, np.zeros_like(t)], 1), ("time", None), tuple(f"{i}" for i in range(9)))
    f = ptm.fit(frames, params, "RGB")
    assert np.all(f.coeffs[..., [1, 2, 4]] == 0)
    want = np.stack([c[2], c[1], c[0]], axis=-1)  # a0 (t^2), a3 (t), a5 (1)
    assert np.allclose(f.coeffs[..., [0, 3, 5]], want, atol=1e-9)
    with pytest.raises(ptm.PtmError, match="rank-deficient"):
        ptm.LightSolver(t, np.zeros_like(t))  # all six terms: v is never varied


def test_generators_are_deterministic_and_held_out_frames_lie_between():
    f1, v1 = ptm.synth_params("focus", 64, 48, 4, seed=3)
    f2, v2 = ptm.synth_params("focus", 64, 48, 4, seed=3)
    assert np.array_equal(f1, f2) and np.array_equal(v1, v2) and f1.shape == (16, 48, 64, 3)
    _, held = ptm.synth_params("focus", 64, 48, 4, seed=3, held_out=True)
    assert held.shape == (9, 2) and np.allclose(np.unique(held[:, 0]), [-2 / 3, 0.0, 2 / 3])  # midpoints of 4
    t, tv = ptm.synth_params("time", 64, 48, 5)
    assert t.shape == (5, 48, 64, 3) and np.all(tv[:, 1] == 0)
    # in focus: the layer at the plane of focus is not blurred (u = -1 focuses at 0.3; u at depth 0.6: 1/7)
    from ptm._synth_params import focus_radius
    assert focus_radius(0.6, -1 + 0.3 / 0.35 * 1, 0.0) < 1e-12
    assert not np.array_equal(f1[0], f1[-1])  # focus and aperture change the picture


def test_command_line_focus_stack(tmp_path, capsys):
    d = tmp_path / "fs"
    assert main(["synth", "--kind", "focus", "-o", str(d), "--size", "64", "48", "--frames", "5"]) == 0
    assert "25 frames of 64x48 over focus and aperture" in capsys.readouterr().out
    out = tmp_path / "f.ptm"
    assert main(["fit", str(d / "params.lp"), "-o", str(out), "--fit-error", "--holdout", str(d / "heldout.lp")]) == 0
    said = capsys.readouterr().out
    assert "from 25 parameter points, focus and aperture (u, v)" in said
    assert "fitted frames: RMS" in said and "held-out frames: RMS" in said
    p = ptm.read_ptm(out)
    held = ptm.load_capture(d / "heldout.lp", params=True)
    err = ptm.fit_error(p, held)
    assert err["rms"].mean() < 5.0, err["rms"]  # docs/parametric.md: six terms model a focus pull well
    png = tmp_path / "r.png"
    assert main(["relight", str(out), "--param", "0.2", "-0.5", "-o", str(png)]) == 0
    assert "parameters (0.2, -0.5)" in capsys.readouterr().out
    assert np.array_equal(np.asarray(Image.open(png)), ptm.relight(p, (0.2, -0.5)).image)
    assert main(["relight", str(out), "--param", "0.2", "-0.5", "-o", str(png), "--force", "--engine", "model",
                 "--datapath", "vlsi"]) == 0
    assert np.array_equal(np.asarray(Image.open(png)), rtl_model.evaluate(p, (0.2, -0.5), rtl_model.preset("vlsi")))


def test_a_time_sequence_is_fitted_over_one_parameter(tmp_path, capsys):
    d = tmp_path / "ts"
    assert main(["synth", "--kind", "time", "-o", str(d), "--size", "64", "48"]) == 0
    out = tmp_path / "t.ptm"
    assert main(["fit", str(d / "params.lp"), "-o", str(out), "--fit-error"]) == 0
    said = capsys.readouterr().out
    assert "from 15 parameter points, time (u)" in said and "frame  15" in said
    p = ptm.read_ptm(out)
    a = p.dequantised()
    assert np.all(a[..., [1, 2, 4]] == 0)  # v, uv, v^2: nothing to fit
    # a highlight crossing the frame is not a quadratic in t: the fit is far off at the ends
    err = ptm.fit_error(p, ptm.load_capture(d / "params.lp", params=True))
    assert err["rms"].max() > 5.0


@pytest.mark.parametrize("argv, says", [
    (["relight", "P", "--param", "0", "0", "--profile", "rtiviewer", "-o", "x.png"], "--param evaluates"),
    (["relight", "P", "--param", "0", "0", "--light", "0", "0", "-o", "x.png"], "not allowed with"),
    (["fit", "C", "-o", "x.ptm", "--holdout", "C"], "--holdout is measured by --fit-error"),
    (["synth", "--kind", "focus", "--lights", "20", "-o", "D"], "--lights is for --kind light"),
    (["synth", "--frames", "5", "-o", "D"], "--frames is for --kind focus or time"),
])
def test_refusals(tmp_path, capsys, argv, says):
    argv = [str(tmp_path / x) if x in ("P", "C", "D") else x for x in argv]
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse's own refusals (two exclusive options) exit 2
        rc = e.code
    assert rc != 0
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err, err


def test_the_report_section_measures_both_kinds(tmp_path):
    from reports._parametric_report import parametric_section, render_parametric

    r = parametric_section(tmp_path, quick=True)
    focus, time_ = r["kinds"]["focus"], r["kinds"]["time"]
    assert focus["frames"] == 16 and focus["held_out"] == 9 and time_["frames"] == 7
    assert focus["held_out_error"]["rms_mean"] < 6.0
    assert time_["fitted_error"]["rms_worst"] > focus["fitted_error"]["rms_worst"]  # the crossing highlight
    assert set(focus["datapaths"]) == set(rtl_model.PRESETS)
    assert time_["datapaths"]["mmx"]["events"].get("lum8", 0) > 0  # L past 255: the 8-bit wire saturates
    text = "\n".join(render_parametric(r))
    assert "## Parametric PTMs" in text and "parametric_focus.png" in text
    assert (tmp_path / "parametric_focus.png").stat().st_size > 0


def test_review_findings_stay_fixed(tmp_path, capsys):
    """A held-out file is an input (never overwritten); light-only commands refuse a parameter file by name;
    --lights given with --kind focus is refused even at its default value."""
    d = tmp_path / "fs"
    assert main(["synth", "--kind", "focus", "-o", str(d), "--size", "32", "24", "--frames", "3"]) == 0
    before = (d / "heldout.lp").read_bytes()
    for target in (d / "heldout.lp", d / "heldout" / "focus_000.png"):
        rc = main(["fit", str(d / "params.lp"), "-o", str(target), "--fit-error", "--holdout", str(d / "heldout.lp"),
                   "--force"])
        assert rc == 1 and "input" in capsys.readouterr().err
    assert (d / "heldout.lp").read_bytes() == before
    with pytest.raises(ptm.PtmError, match="parameter file"):
        ptm.load_capture(d / "params.lp")
    assert main(["normals", str(tmp_path / "x.ptm"), "-o", str(tmp_path / "n.png"), "--method", "ps", "--capture",
                 str(d / "params.lp")]) == 1
    capsys.readouterr()
    try:
        rc = main(["synth", "--kind", "focus", "--lights", "50", "-o", str(tmp_path / "y")])
    except SystemExit as e:
        rc = e.code
    assert rc == 1 and "--lights is for --kind light" in capsys.readouterr().err
