import reports


def test_weight_shift_study_per_frame_is_never_worse(fitted):
    rows = reports.weight_shift_study(fitted["LRGB"], lights=reports.study_lights()[::4])
    by = {(r["arch"], r["shift"].split()[0]): r for r in rows}
    for arch in ("mmx", "vlsi"):
        frame, fixed = by[(arch, "per")], by[(arch, "fixed")]
        assert frame["weight_error_max"] <= fixed["weight_error_max"]
        assert frame["max_lsb"] <= fixed["max_lsb"]
    assert by[("vlsi", "per")]["exact_fraction"] >= by[("vlsi", "fixed")]["exact_fraction"]
