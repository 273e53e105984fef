"""Draw the maps of docs/sweeps.md from finished sweeps of the SPECs in docs/sweeps/.

    locoman sweep docs/sweeps/delay_gain_map.toml --out out/sweeps/delay_gain --workers 2
    python scripts/sweep_map.py delay out/sweeps/delay_gain docs/sweeps
    locoman sweep docs/sweeps/friction_speed_map.toml --out out/sweeps/friction_speed
    python scripts/sweep_map.py friction out/sweeps/friction_speed docs/sweeps

``delay`` writes delay_gain_map.png (max tracking error and min w/w_max over delay x
omega_n, one column per zeta, the worst of the three paths, with the delay margin a feedback
delay would have) and delay_lag.png (the error after the transient against speed x delay);
``friction`` writes friction_speed_map.png (the MuJoCo plant's max tracking error and wheel
slip over friction x speed).  Both print the numbers the doc quotes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from locoman.control.delay_margin import delay_margin, reference_lag  # noqa: E402
from locoman.sweep.plot import grid_values, plot_heatmap  # noqa: E402
from locoman.sweep.table import read_table  # noqa: E402

PERIOD, SPEED, ZETAS, TICKS = 0.01, 0.1, (0.7, 1.2, 2.0), (0.5, 1.0, 2.0, 4.0, 8.0)
SETTLED = 4.0
"""omega_n [rad/s] from which every zeta's slowest pole has settled by t = 5 s."""
MAPS = (("max_tracking_error_m", "max", "max |P_r - hand| [m]"),
        ("min_manipulability_ratio", "min", "min w / w_max"))  # fmt: skip


def draw_map(table, out: Path) -> None:
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5), sharey=True)
    omegas = np.geomspace(0.5, 8.0, 100)
    for row, (metric, reduce, label) in zip(axes, MAPS, strict=True):
        maps = [
            grid_values(table, metric, ["delay", "omega_n"], {"zeta": z}, reduce) for z in ZETAS
        ]
        every = [v for values in maps for v in values.values()]
        for ax, zeta, values in zip(row, ZETAS, maps, strict=True):
            plot_heatmap(ax, values, "delay [samples of T = 10 ms]", "omega_n [rad/s]", label,
                         (np.nanmin(every), np.nanmax(every)))  # fmt: skip
            margin = [delay_margin(w, zeta) / PERIOD for w in omegas]
            ax.plot(margin, omegas, "r--", lw=2, label="margin if the delay were in the feedback")
            ax.set_yticks(TICKS, [f"{w:g}" for w in TICKS])
            ax.yaxis.set_minor_formatter(NullFormatter())
            ax.set_xlim(-2.5, 42.5)
            ax.set_title(f"zeta = {zeta}")
            failed = [k for k, v in values.items() if np.isnan(v)]
            if failed:
                ax.plot(*zip(*failed, strict=True), "rx", label="failed run")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    fig.suptitle("planar2, 0.1 m/s, worst of line / slant / curve: no run goes unstable")
    fig.tight_layout()
    fig.savefig(out / "delay_gain_map.png", dpi=110)
    plt.close(fig)


def draw_lag(table, out: Path) -> float:
    metric = "tracking_error_after_transient_m"
    values = grid_values(table, metric, ["delay", "omega_n"], None, "max")
    delays = sorted({k[0] for k in values})
    predicted = np.array([reference_lag(SPEED, d * PERIOD) for d in delays])
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    worst = 0.0
    for omega in (1.0, 2.0, 4.0, 8.0):
        measured = np.array([values[(d, omega)] for d in delays])
        ax.plot(delays, 1e3 * measured, "o", ms=4, label=f"omega_n = {omega:g} (worst path, zeta)")
        if omega >= SETTLED:
            worst = max(worst, float(np.max(np.abs(measured - predicted))))
    ax.plot(delays, 1e3 * predicted, "k-", label="speed x delay (delay in the reference)")
    ax.set_xlabel("delay [samples of T = 10 ms]")
    ax.set_ylabel("|P_r - hand| after the transient [mm]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "delay_lag.png", dpi=110)
    plt.close(fig)
    return worst


FRICTION_MAPS = (("max_tracking_error_m", "log10 max |P_r - hand| [m]"),
                 ("wheel_slip_longitudinal_max_mps", "log10 max wheel slip [m/s]"))  # fmt: skip


def draw_friction(table, out: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for ax, (metric, label) in zip(axes, FRICTION_MAPS, strict=True):
        values = grid_values(table, metric, ["friction", "speed"])
        logs = {k: np.log10(max(v, 1e-6)) for k, v in values.items()}
        plot_heatmap(ax, logs, "friction mu", "speed [m/s]", label)
        ax.set_xticks(sorted({k[0] for k in values}), minor=False)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xticklabels([f"{m:g}" for m in sorted({k[0] for k in values})])
    fig.suptitle("MuJoCo plant, planar2, operator pulling along the curve, |tau| <= 10 N m")
    fig.tight_layout()
    fig.savefig(out / "friction_speed_map.png", dpi=110)
    plt.close(fig)
    rows = table.to_pylist()
    for speed in sorted({r["speed"] for r in rows}):
        broken = sorted(r["friction"] for r in rows if r["speed"] == speed and (
            r["status"] != "ok" or r["max_tracking_error_m"] >= 0.1))  # fmt: skip
        print(f"speed {speed:g} m/s: max error >= 0.1 m (or failed) at mu = {broken}")


def main(kind: str, sweep_dir: str, out_dir: str) -> None:
    table = read_table(Path(sweep_dir))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    status = table.column("status").to_pylist()
    print(f"runs: {len(status)}, failed: {status.count('failed')}")
    if kind == "friction":
        draw_friction(table, out)
        return
    draw_map(table, out)
    lag = draw_lag(table, out)
    print(f"largest |measured - speed x delay| after 5 s, omega_n >= {SETTLED}: {lag:.2e} m")
    for metric, reduce, _ in MAPS:
        values = table.column(metric).to_pylist()
        print(f"{metric}: {reduce} over the map {getattr(np, reduce)(values):.4g}")
    for zeta in ZETAS:
        margins = ", ".join(f"{delay_margin(w, zeta) / PERIOD:.1f}" for w in (0.5, 2.0, 8.0))
        print(f"zeta {zeta}: feedback delay margin at omega_n 0.5, 2, 8: {margins} samples")


if __name__ == "__main__":
    main(*sys.argv[1:4])
