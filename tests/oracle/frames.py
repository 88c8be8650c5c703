"""The frame constants of mmx, mmx-wide and mmx16, from docs/datapath.md's rules, for the C intrinsics test.

A third reading of the rules (after rtl_model.arch and rtl_model._scalar),
so the intrinsics test checks the constants too instead of taking them from
the model: integer arithmetic on each float64's exact ratio
(``float.as_integer_ratio``), round half up as ``(2 num + den) // (2 den)``.
"""

from __future__ import annotations


def _ratio(x: float) -> tuple[int, int]:
    return float(x).as_integer_ratio()


def _rnd(num: int, den: int) -> int:
    """floor(num / den + 1/2) for den > 0, exactly."""
    return (2 * num + den) // (2 * den)


def _s(bits: int) -> tuple[int, int]:
    return -(1 << (bits - 1)), (1 << (bits - 1)) - 1


def _weights(scale, lu: float, lv: float, f: int) -> list[int]:
    (un, ud), (vn, vd) = _ratio(lu), _ratio(lv)
    terms = [(un * un, ud * ud), (vn * vn, vd * vd), (un * vn, ud * vd), (un, ud), (vn, vd), (1, 1)]
    out = []
    for s, (tn, td) in zip(scale, terms):
        sn, sd = _ratio(s)
        out.append(_rnd(sn * tn << f, sd * td))
    return out


def frame(arch: str, scale, bias, lu: float, lv: float, lum_round: str = "RND", weight_shift=None) -> dict:
    """``{"weights", "bias_constant", "shift", "round_offset"}`` for one frame of an MMX architecture."""
    bias = [int(b) for b in bias]
    lo16, hi16 = _s(16)
    lo32, hi32 = _s(32)

    def regs(f):
        raw = _weights(scale, lu, lv, f)
        w = [min(max(x, lo16), hi16) for x in raw]
        if arch == "mmx16":
            half = 1 << (f - 10) if (lum_round == "RND" and f >= 10) else 0
            return raw, w, 0, half
        k = sum(b * x for b, x in zip(bias, w)) - (1 << (f - 1) if (lum_round == "RND" and f > 0) else 0)
        return raw, w, k, 0

    def ok(f):
        raw, w, k, half = regs(f)
        if raw != w:
            return False
        if arch == "mmx16":
            ext = [sorted((((0 - b) * 128 * x) >> 16, ((255 - b) * 128 * x) >> 16)) for b, x in zip(bias, w)]
            nodes = [[0, 4], [1, 5], [0, 4, 2], [1, 5, 3], [0, 1, 2, 3, 4, 5]]
            sums = [(sum(ext[i][0] for i in n), sum(ext[i][1] for i in n)) for n in nodes]
            sums.append((sums[-1][0] + half, sums[-1][1] + half))
            return all(lo16 <= a and b <= hi16 for a, b in sums)
        lo = sum(255 * x for x in w if x < 0) - k
        hi = sum(255 * x for x in w if x > 0) - k
        return lo32 <= k <= hi32 and lo32 <= lo and hi <= hi32

    first, last = (24, 9) if arch == "mmx16" else (30, 0)
    f = weight_shift
    if f is None:
        f = next((x for x in range(first, last - 1, -1) if ok(x)), last)
    _, w, k, half = regs(f)
    return {"weights": w, "bias_constant": k, "shift": f, "round_offset": half}
