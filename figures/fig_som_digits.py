"""The SOM as a general tool: scikit-learn's handwritten digits on a hexagonal map, cortexsim beside MiniSom.

1,797 8 x 8 digit images (64 grey values scaled to [0, 1]) train a 20 x 20
hexagonal Kohonen map on the plane (online, Gaussian neighbourhood, eq. [7]
with the exponential schedules of eqs. [8], [10]: sigma 6 -> 0.7, epsilon
0.5 -> 0.01).  MiniSom 2.3 trains the same map with the same schedule (its
decay functions replaced by the exponential ones), the same initial weights
(cortexsim's PCA initialisation) and the same sequence of stimuli, so the
two differ only by float rounding and by cortexsim's truncation of the
Gaussian at 4 sigma.  Shown: both U-matrices with each digit marked at its
winning unit, and a table of quantization error, topographic error
(six-neighbour hexagonal lattice) and training time, each measured by the
library's own methods.

    python figures/fig_som_digits.py [--seed 0] [--quick] [--out DIR]

MiniSom is a benchmark extra (``pip install cortexsim[bench]`` or ``pip install
minisom``); without it the figure shows cortexsim alone and says so.
"""

from __future__ import annotations

import time

import numpy as np

import cortexsim
from cortexsim.features.base import ArraySource
from cortexsim.viz.figure_output import figure_name, figure_parser, save
from cortexsim.viz.som_plots import plot_hit_map, plot_u_matrix

NAME = figure_name(__file__)
SHAPE = (20, 20)
SIGMA = (6.0, 0.7)
EPSILON = (0.5, 0.01)
STEPS = 100_000
AGREE_STEPS = 300


def load_digits_scaled() -> tuple[np.ndarray, np.ndarray]:
    from sklearn.datasets import load_digits

    d = load_digits()
    return (d.data / 16.0).astype(np.float32), d.target


def train_cortexsim(X: np.ndarray, steps: int, seed: int) -> tuple[cortexsim.SOM, float, np.ndarray, np.ndarray]:
    """The trained map, its training time (s), its initial weights and the stimuli it saw in order."""
    som = cortexsim.SOM(shape=SHAPE, topology="plane", lattice="hexagonal", sigma=SIGMA, epsilon=EPSILON,
                        n_steps=steps, init="pca", random_state=seed, arch="cpu")
    som.initialize(X)
    w0 = som.weights_
    src = ArraySource(X)
    stimuli = np.concatenate([som.block_stimuli(src, b) for b in range(-(-steps // 4096))])[:steps]
    som.fit(X)  # compiles on a first fit; time a second, identical one
    t = time.perf_counter()
    som.fit(X)
    return som, time.perf_counter() - t, w0, stimuli


def train_minisom(w0: np.ndarray, stimuli: np.ndarray, steps: int, t_max: int | None = None):
    """MiniSom on the same lattice, schedule, initial weights and stimulus order; None if not installed.

    MiniSom's hexagonal rows are indexed by its second weight index and shifted
    the other way: cortexsim unit (r, c) is MiniSom's [W - 1 - c, r], the mirror
    image, which has the same lattice distances.
    """
    try:
        from minisom import MiniSom
    except ImportError:
        return None
    h, w = SHAPE

    horizon = steps if t_max is None else t_max  # the schedule's length (eqs. [8], [10])

    def exponential(initial, final):
        return lambda value, t, _: initial * (final / initial) ** (t / horizon)

    ms = MiniSom(w, h, X_DIM, sigma=SIGMA[0], learning_rate=EPSILON[0], topology="hexagonal",
                 neighborhood_function="gaussian", decay_function=exponential(*EPSILON), random_seed=0)
    ms._sigma_decay_function = exponential(*SIGMA)  # MiniSom takes only named sigma decays; same rule as cortexsim
    ms._weights = np.ascontiguousarray(w0[:, ::-1, :].transpose(1, 0, 2), np.float64)
    t = time.perf_counter()
    ms.train(stimuli, steps, random_order=False)  # presents stimuli[t] at step t
    return ms, time.perf_counter() - t


X_DIM = 64


def main(argv: list[str] | None = None) -> int:
    ap = figure_parser(__file__, __doc__, "5,000 steps")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    steps = 5_000 if args.quick else STEPS
    X, y = load_digits_scaled()
    som, t_cs, w0, stimuli = train_cortexsim(X, steps, args.seed)
    rows = {"cortexsim": {"quantization_error": som.quantization_error(X), "topographic_error": som.topographic_error(X),
                          "train_s": t_cs, "steps_per_s": steps / t_cs}}
    peer = train_minisom(w0, stimuli, steps)
    if peer is not None:
        ms, t_ms = peer
        rows["MiniSom"] = {"quantization_error": float(ms.quantization_error(X)),
                           "topographic_error": float(ms.topographic_error(X)), "train_s": t_ms,
                           "steps_per_s": steps / t_ms}
    agreement = None
    if peer is not None:  # the same rule: weights after the first AGREE_STEPS steps of both
        early = cortexsim.SOM(**{**som.get_params(), "n_steps": steps})
        early.initialize(X)
        early.train_steps(ArraySource(X), AGREE_STEPS)
        ms_early, _ = train_minisom(w0, stimuli[:AGREE_STEPS], AGREE_STEPS, t_max=steps)
        agreement = float(np.abs(ms_early._weights.transpose(1, 0, 2)[:, ::-1, :] - early.weights_).max())
    for name, r in rows.items():
        print(f"{name:10s} QE {r['quantization_error']:.4f}  TE {r['topographic_error']:.4f}  "
              f"{r['train_s']:.2f} s ({r['steps_per_s']:,.0f} steps/s)")

    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(15, 5.9))
    ax1 = fig.add_axes((0.02, 0.2, 0.3, 0.72))
    plot_u_matrix(som.distance_map(), "hexagonal", ax1, winners=som.predict(X), labels=y,
                  title="cortexsim: U-matrix, digits at their winners")
    ax2 = fig.add_axes((0.4, 0.2, 0.3, 0.72))
    if peer is not None:
        ms = peer[0]
        um = ms.distance_map().T[:, ::-1]  # back to cortexsim's (row, col) orientation
        win = np.array([ms.winner(x) for x in X])
        idx = win[:, 1] * SHAPE[1] + (SHAPE[1] - 1 - win[:, 0])
        plot_u_matrix(um, "hexagonal", ax2, winners=idx, labels=y, title="MiniSom 2.3: same data, schedule, start")
        ax2.get_legend().remove()
    else:
        plot_hit_map(som.activation_response(X), "hexagonal", ax2, title="cortexsim: hit map (MiniSom not installed)")
    ax3 = fig.add_axes((0.76, 0.2, 0.22, 0.72))
    ax3.axis("off")
    cells = [[name, f"{r['quantization_error']:.4f}", f"{r['topographic_error']:.4f}", f"{r['train_s']:.2f}"]
             for name, r in rows.items()]
    table = ax3.table(cellText=cells, colLabels=["", "quant. error", "topogr. error", "train (s)"],
                      loc="upper center", cellLoc="center")
    table.scale(1.0, 1.6)
    if "MiniSom" in rows:
        ax3.text(0.5, 0.55, f"cortexsim {rows['MiniSom']['train_s'] / t_cs:.0f}x faster", ha="center",
                 transform=ax3.transAxes, fontsize=11)
    ax3.set_title(f"load_digits, {SHAPE[0]}x{SHAPE[1]} hexagonal, {steps:,} steps", fontsize=10)
    note = ("Units are hexagons (six neighbours); dark cells: large distance between neighbouring prototypes "
            "(class borders).  Each library's own errors; MiniSom's map mirrored into cortexsim's orientation.")
    if agreement is not None:
        note += (f"\nThe two runs agree to {agreement:.1e} (largest weight difference) after {AGREE_STEPS} steps, "
                 "then drift apart through float32 vs float64 rounding and the 4-sigma truncation, "
                 "so the layouts differ while the errors agree.")
    fig.text(0.02, 0.03, note, fontsize=9)
    save(fig, NAME, {"config": {"shape": list(SHAPE), "lattice": "hexagonal", "topology": "plane",
                                "sigma": list(SIGMA), "epsilon": list(EPSILON), "n_steps": steps, "init": "pca",
                                "data": "sklearn.datasets.load_digits / 16"},
                     "seed": args.seed, "results": rows, "minisom_installed": peer is not None,
                     "max_weight_difference_after_300_steps": agreement}, args.out)
    print(f"wrote {args.out / NAME}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
