"""DIR/map.png: success-rate heatmap of a 2-D campaign (x = first cell dimension, y = second), k/n
written in each cell; a compare option gives side-by-side panels (one per value), a third cell
dimension one row of panels per value."""

MAX_PANELS = 24


def can_map(summary):
    dims = [b.partition(":")[0] for b in summary["by"]]
    if len(dims) not in (2, 3):
        return f"a map needs 2 or 3 cell dimensions (--by), this campaign has {len(dims)}"
    rows = len(summary["axes"][dims[2]]) if len(dims) == 3 else 1
    cols = len(summary["axes"][summary["compare"]]) if summary["compare"] else 1
    if rows * cols > MAX_PANELS:
        return f"{rows * cols} panels are too many for one map"
    for d in dims:
        if not summary["axes"].get(d):
            return f"'{d}' is a random option without bins: use --by {d}:BINS"
    return None


def draw(summary, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    dims = [b.partition(":")[0] for b in summary["by"]]
    xd, yd = dims[0], dims[1]
    rd = dims[2] if len(dims) == 3 else None
    cd = summary["compare"]
    axes = summary["axes"]
    xs, ys = axes[xd], axes[yd]
    rvals = axes[rd] if rd else [None]
    cvals = axes[cd] if cd else [None]
    cells = {}
    for c in summary["cells"]:
        cell = c["cell"]
        cells[(cell[xd], cell[yd], cell.get(rd), cell.get(cd))] = c

    w = max(3.2, 0.75 * len(xs) + 1.6)
    h = max(2.6, 0.55 * len(ys) + 1.4)
    fig, grid = plt.subplots(len(rvals), len(cvals), figsize=(w * len(cvals) + 1.0, h * len(rvals) + 0.6),
                             squeeze=False, constrained_layout=True)
    cmap = matplotlib.colormaps["RdYlGn"].copy()
    cmap.set_bad("#d0d0d0")
    im = None
    for ri, rv in enumerate(rvals):
        for ci, cv in enumerate(cvals):
            ax = grid[ri][ci]
            rate = np.full((len(ys), len(xs)), np.nan)
            for xi, x in enumerate(xs):
                for yi, y in enumerate(ys):
                    c = cells.get((x, y, rv, cv))
                    if c and c["n"]:
                        rate[yi, xi] = c["rate"]
                        txt = f"{c['success']}/{c['n']}"
                        if c["error"]:
                            txt += f"\n{c['error']} err"
                    else:
                        txt = "-"
                        if c and c["error"]:
                            txt = f"{c['error']} err"
                    dark = not np.isnan(rate[yi, xi]) and not 0.2 < rate[yi, xi] < 0.8
                    ax.text(xi, yi, txt, ha="center", va="center", fontsize=8,
                            color="white" if dark else "black")
            im = ax.imshow(rate, origin="lower", cmap=cmap, vmin=0.0, vmax=1.0, aspect="auto")
            ax.set_xticks(range(len(xs)), xs, rotation=45 if max(map(len, xs)) > 5 else 0, fontsize=8)
            ax.set_yticks(range(len(ys)), ys, fontsize=8)
            ax.set_xlabel(xd)
            ax.set_ylabel(yd)
            title = []
            if cd:
                title.append(f"{cd} {cv}")
            if rd:
                title.append(f"{rd} {rv}")
            if title:
                ax.set_title(", ".join(title), fontsize=10)
    fig.colorbar(im, ax=grid, shrink=0.8, label="success rate (k/n in cells)")
    if summary.get("name"):
        fig.suptitle(summary["name"], fontsize=11)
    fig.savefig(path, dpi=110)
    plt.close(fig)
