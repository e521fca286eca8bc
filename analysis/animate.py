"""``python -m analysis.animate RUN_DIR [--out FILE.mp4|FILE.gif] [--periods A:B] [--every K]
[--fps N] [--dpi N]``: a run's animation from its frames (frames.nc, ``output.frames_per_period``):
the slab |y| < h/2 through the axis, particles coloured by v_z, the tube where it stood;
beneath, the column height H_c(t) and the bed height with a cursor at the frame's time.

MP4 is written with the ffmpeg that the ``imageio-ffmpeg`` package ships (or one on the PATH),
GIF with Pillow. Exit codes: 0 written, 2 bad input (not a run directory, no frames.nc, an
empty selection, MP4 without ffmpeg).
"""

import argparse
import shutil
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

from taichi_dem.apps.cli import make_parser  # noqa: E402

from .arithmetic import in_periods  # noqa: E402
from .figures import draw_walls  # noqa: E402
from .load import load_run  # noqa: E402


def read_frames(run_dir: Path) -> xr.Dataset:
    path = Path(run_dir) / "frames.nc"
    if not path.exists():
        raise FileNotFoundError(f"{run_dir}: no frames.nc (the run needs output.frames_per_period > 0)")
    return xr.load_dataset(path)


def frame_slices(frames: xr.Dataset) -> list:
    """The slab dimension's run of each frame (CF contiguous ragged array)."""
    ends = np.concatenate([[0], np.cumsum(frames.slab_particles.values)])
    return [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:])]


def ffmpeg_path() -> str | None:
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def animate(run_dir: Path, out: Path, periods=None, every: int = 1, fps: int = 10, dpi: int = 80) -> dict:
    """Write the animation; returns {"frames", "bytes", "path"}."""
    out = Path(out)
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"--out {out}: the name must end in .mp4 or .gif")
    exe = ffmpeg_path() if out.suffix.lower() == ".mp4" else None
    if out.suffix.lower() == ".mp4" and exe is None:
        raise ValueError("MP4 needs ffmpeg: pip install imageio-ffmpeg, or write a .gif")
    run = load_run(run_dir)
    frames = read_frames(run_dir)
    T, d = run.period, run.diameter
    chosen = np.arange(frames.sizes["frame"])
    t = frames.time.values
    if periods is not None:
        chosen = chosen[in_periods(t, T, periods[0], periods[1], closed=True)]
    chosen = chosen[::every]
    if chosen.size == 0:
        raise ValueError("no frames in the selection")
    runs = frame_slices(frames)
    x, z, vz = (frames[f"slab_{k}"].values for k in ("x", "z", "vz"))
    lim = (float(np.percentile(np.abs(vz), 98)) if vz.size else 0.0) or 0.05  # every slab empty: any scale
    series = run.series
    top = float(np.nanmax(series.column_height.values)) + 6 * d
    bottom = run.spec["silo"]["bottom"]
    half = series.attrs["lateral_reach_m"]

    fig, (ax, axh) = plt.subplots(2, 1, figsize=(4.6, 7.6), gridspec_kw={"height_ratios": [3.2, 1]},
                                  layout="constrained")
    discs = EllipseCollection([d * 1e3], [d * 1e3], [0.0], units="xy", offsets=np.zeros((1, 2)),
                              offset_transform=ax.transData, cmap="coolwarm", edgecolors="0.35", linewidths=0.2)
    discs.set_clim(-lim, lim)
    ax.add_collection(discs)
    fig.colorbar(discs, ax=ax, label="$v_z$ [m/s]", shrink=0.8)
    walls = draw_walls(ax, run, bottom, top)
    ax.set_xlim(-half * 1e3 - 1, half * 1e3 + 1)
    ax.set_ylim(bottom * 1e3 - 1, top * 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    title = ax.set_title("", fontsize=10)
    ts = series.time.values / T
    axh.plot(ts, series.column_height.values * 1e3, lw=0.8, label="$H_c$ (column)")
    axh.plot(ts, series.bed_height.values * 1e3, lw=0.8, color="0.5", label="bed")
    cursor = axh.axvline(0.0, color="k", lw=1)
    axh.set_xlabel("t / T")
    axh.set_ylabel("height [mm]")
    axh.legend(loc="lower right", fontsize=8)
    rest = run.spec["tube"]["bottom"]

    def draw(k):
        sl = runs[k]
        discs.set_offsets(np.column_stack([x[sl] * 1e3, z[sl] * 1e3]))
        n = sl.stop - sl.start
        discs.set_widths(np.full(n, d * 1e3))
        discs.set_heights(np.full(n, d * 1e3))
        discs.set_angles(np.zeros(n))
        discs.set_array(vz[sl])
        shift = float(frames.tube_z.values[k]) - rest
        for patch, zs in walls:
            xy = patch.get_xy()
            xy[:, 1] = np.resize((zs + shift) * 1e3, len(xy))
            patch.set_xy(xy)
        cursor.set_xdata([t[k] / T])
        title.set_text(f"{run.name}\nslab |y| < {frames.attrs['slab_half_width_m'] * 1e3:.2g} mm, t/T = {t[k] / T:.2f}")
        return [discs, cursor, title]

    anim = FuncAnimation(fig, draw, frames=list(chosen), blit=False)
    if exe is None:
        writer = PillowWriter(fps=fps)
    else:
        plt.rcParams["animation.ffmpeg_path"] = exe
        # yuv420p (what players expect) needs an even width and height: pad by a pixel if odd
        writer = FFMpegWriter(fps=fps, codec="libx264", extra_args=[
            "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", "-crf", "28"])
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=writer, dpi=dpi)
    plt.close(fig)
    return {"frames": int(chosen.size), "bytes": out.stat().st_size, "path": str(out)}


def _periods(text: str):
    a, _, b = text.partition(":")
    try:
        return float(a), float(b)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected A:B, two numbers of periods") from None


def main(argv=None) -> int:
    p = make_parser("analysis.animate", "animate",
                    "A run's animation from its frames (frames.nc): the slab through the axis coloured by v_z\n"
                    "with the moving tube, and the column height beneath with a moving cursor.",
                    examples=[("runs/deep_baseline --out deep.mp4", "every frame, MP4"),
                              ("runs/deep_baseline --out deep.gif --periods 20:24 --every 2",
                               "periods 20 to 24, every other frame, GIF")],
                    exit_codes=[(0, "written"), (2, "bad input: not a run directory, no frames.nc, an empty "
                                                   "selection, MP4 without ffmpeg")])
    p.add_argument("run_dir", type=Path, help="a run directory with frames.nc")
    p.add_argument("--out", type=Path, help="FILE.mp4 or FILE.gif (default RUN_DIR/animation.mp4)")
    p.add_argument("--periods", type=_periods, help="A:B, the frames from period A to period B")
    p.add_argument("--every", type=int, default=1, help="every K-th frame (default 1)")
    p.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    p.add_argument("--dpi", type=int, default=80, help="resolution (default 80)")
    args = p.parse_args(argv)
    if args.every < 1 or args.fps < 1:
        print("error: --every and --fps must be at least 1", file=sys.stderr)
        return 2
    try:
        info = animate(args.run_dir, args.out or args.run_dir / "animation.mp4", args.periods, args.every,
                       args.fps, args.dpi)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"{info['path']}: {info['frames']} frames, {info['bytes'] / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
