"""The report's plots (matplotlib, Agg); each returns the file name it wrote."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

import ptm

from ._bench import SEED_MPIXELS


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    _plt().close(fig)
    ptm.atomic_write_bytes(path, buf.getvalue())
    return path.name


def heat_maps(heat: dict, axis: np.ndarray, path: Path, title: str) -> str:
    plt = _plt()
    names = list(heat)
    fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 3.2), dpi=90, squeeze=False)
    k = axis.size
    for ax, name in zip(axes[0], names):
        grid = np.array([np.nan if v is None else v for v in heat[name]["max_abs"]], float).reshape(k, k)
        im = ax.imshow(grid, origin="lower", extent=(axis[0], axis[-1], axis[0], axis[-1]), cmap="magma",
                       vmin=0, vmax=max(4, np.nanmax(grid)))
        t = np.linspace(0, 2 * np.pi, 100)
        ax.plot(np.cos(t), np.sin(t), "c-", lw=0.8)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("lu")
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    axes[0][0].set_ylabel("lv")
    fig.suptitle(f"{title}: worst |error| (LSB) per light", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def pareto(rows: list[dict], path: Path) -> str:
    """Worst error against cost, with its Pareto front: synthesised area (gate equivalents) where the
    sweep has it, beside the total bits of the per-texel wires."""
    plt = _plt()
    axes_by = [("bits", "total bits of the per-texel wires", lambda r: r["bits"])]
    if any(r.get("area") for r in rows):
        axes_by.insert(0, ("area", "synthesised area (gate equivalents, Yosys)",
                           lambda r: r["area"]["gate_equivalents"] if r.get("area") else None))
    fig, axes = plt.subplots(1, len(axes_by), figsize=(6.5 * len(axes_by), 4), dpi=100, squeeze=False)
    markers = "os^v<>Dph*"
    archs = list(dict.fromkeys(r["arch"] for r in rows))  # every architecture swept, in sweep order
    for ax, (_, label, cost) in zip(axes[0], axes_by):
        for arch, marker in zip(archs, markers):
            on_area = label.startswith("synthesised")
            for estimated in (False, True):  # on the area axis, an estimated area (reports._area_model) is faded
                pts = [(cost(r), r["hemisphere"]["max_abs"]) for r in rows
                       if r["arch"] == arch and r["hemisphere"] and cost(r) is not None
                       and (on_area and bool(r["area"].get("estimated"))) == estimated]
                if pts:
                    ax.scatter(*zip(*pts), marker=marker, s=22, alpha=0.3 if estimated else 1.0,
                               color=f"C{archs.index(arch)}", label=f"{arch} (estimated)" if estimated else arch)
        good = sorted((cost(r), r["hemisphere"]["max_abs"]) for r in rows if r["hemisphere"] and cost(r) is not None)
        front, best = [], None
        for c, e in good:
            if best is None or e < best:
                front.append((c, e))
                best = e
        if front:
            ax.step(*zip(*front), where="post", color="grey", lw=0.8, label="Pareto front")
        ax.set_yscale("symlog", linthresh=1)
        ax.set_xlabel(label)
        ax.set_ylabel("max |error| (LSB), |l| <= 1, worst input")
        ax.axhline(1, color="green", lw=0.6, ls="--")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def hardware_pareto(rows: list[dict], path: Path, part: str) -> str:
    """Each preset's RTL: throughput on an FPGA part (Fmax x texels per clock) against its synthesised area,
    the front of the designs no other beats on both; the seed's 6.5 Mpixel/s as a line."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4), dpi=100)
    pts = [(r["gate_equivalents"], r["mtexels_per_s"], r["name"]) for r in rows if r["gate_equivalents"]]
    for area, mt, name in pts:
        ax.scatter([area], [mt], s=28)
        ax.annotate(name, (area, mt), fontsize=8, xytext=(4, 4), textcoords="offset points")
    front, best = [], None
    for area, mt, _ in sorted(pts):  # by area; on the front when faster than everything smaller
        if best is None or mt > best:
            front.append((area, mt))
            best = mt
    if front:
        ax.step(*zip(*front), where="post", color="grey", lw=0.8, label="Pareto front")
    ax.axhline(SEED_MPIXELS, color="red", lw=0.6, ls="--", label=f"the seed's {SEED_MPIXELS} Mpixel/s (MMX, 1 GHz)")
    ax.set_yscale("log")
    ax.set_xlabel("synthesised area (gate equivalents, Yosys generic flow)")
    ax.set_ylabel(f"Mtexel/s on {part} (Fmax x 1 texel per clock)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def throughput(t: dict, out: Path) -> dict:
    plt = _plt()
    figs = t["figures"]
    sizes = sorted({f["size"] for f in figs})
    big = [f for f in figs if f["size"] == sizes[-1]]
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.barh([f["engine"] for f in big], [f["gb_per_s"] for f in big], color="tab:blue")
    for probe in [f for f in big if "probe" in f["engine"]]:
        ax.axvline(probe["gb_per_s"], color="red", lw=0.8, ls="--")
    ax.set_xlabel(f"GB/s at {sizes[-1]}^2 (dashed: roofline probes)")
    ax.tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    roofline = _save(fig, out / "roofline.png")
    fig, ax = plt.subplots(figsize=(6.5, 4), dpi=100)
    for engine in sorted({f["engine"] for f in figs}):
        pts = sorted((f["size"] ** 2, f["mpixels_per_s"]) for f in figs if f["engine"] == engine)
        if len(pts) > 1:
            ax.plot(*zip(*pts), marker="o", ms=3, label=engine)
    ax.axhline(t["seed_mpixels_per_s"], color="black", ls=":", label="seed: 6.5 Mpixel/s, 1 GHz MMX")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("texels")
    ax.set_ylabel("Mpixel/s")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return {"roofline": roofline, "scaling": _save(fig, out / "scaling.png")}


def picture_strip(pictures: list[tuple[str, np.ndarray]], path: Path, title: str) -> str:
    """Images side by side (two rows when there are more than three), each with its caption."""
    plt = _plt()
    cols = min(3, len(pictures))
    rows = (len(pictures) + cols - 1) // cols
    h, w = pictures[0][1].shape[:2]
    scale = 3.4 / max(w, h)
    fig, axes = plt.subplots(rows, cols, figsize=(cols * w * scale + 0.2, rows * (h * scale + 0.35)), dpi=110,
                             squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (caption, img) in zip(axes.ravel(), pictures):
        ax.imshow(img, interpolation="nearest")
        ax.set_title(caption, fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def rate_distortion(rows: list[dict], seed: dict, path: Path, title: str) -> str:
    """Bits per texel against the relit error (max and mean, grey levels) of each stored form, by family,
    with the seed's "perceptually lossless" figures as points on the max panel."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.8), dpi=100)
    families = (("JPEG-LS", "o-"), ("JPEG q", "s-"), ("JPEG XL", "x"), ("palette", "^"), ("raw", "D"))
    for ax, key, label in ((axes[0], "relit_max", "relit max (grey levels)"),
                           (axes[1], "relit_mean", "relit mean (grey levels)")):
        for fam, style in families:
            pts = sorted((r["bits_per_texel"], r[key]) for r in rows
                         if r["encoding"].startswith(fam) and "no prediction" not in r["encoding"]
                         and "side records" not in r["encoding"])
            if pts:
                x, y = zip(*pts)
                ax.plot(x, y, style, ms=4, lw=1, label=fam.strip())
        if key == "relit_max":
            sx = [seed["lossless"], seed["1 grey level"], seed["2 grey levels"], seed["4 grey levels"]]
            ax.plot(sx, [0, 1, 2, 4], "k*", ms=8, label="seed (perceptually lossless)")
        ax.set_xlabel("bits per texel")
        ax.set_ylabel(label)
        ax.set_yscale("symlog", linthresh=1)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return _save(fig, path)
