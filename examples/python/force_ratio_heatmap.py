"""The force-ratio heatmap (paper figure 11) from Python: FR = N_backward / N_forward
over the reference angle and the friction coefficient, with the line
theta_ref = atan(mu_k) where sliding starts without bending.

    pip install ./crates/foxtail-py matplotlib
    python examples/python/force_ratio_heatmap.py [--steps 36] [--out fr_map.png]

Run it from the repository root. 36 x 36 points take a few seconds on two cores.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import foxtail


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=36, help="points per axis")
    ap.add_argument("--out", default="fr_map.png", help="image to write")
    args = ap.parse_args()

    m = foxtail.fr_map(
        x=("theta_ref_deg", 5.0, 40.0, args.steps),
        y=("mu_k", 0.1, 0.8, args.steps),
    )
    fr = np.ma.masked_invalid(m["force_ratio"])  # NaN where a point did not converge
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    mesh = ax.pcolormesh(m["xs"], m["ys"], fr, shading="nearest", cmap="viridis",
                         norm=matplotlib.colors.LogNorm())
    fig.colorbar(mesh, ax=ax, label="force ratio N_backward / N_forward")
    mu = np.linspace(m["ys"][0], m["ys"][-1], 100)
    ax.plot(np.degrees(np.arctan(mu)), mu, "w--", label="theta_ref = atan(mu_k)")
    ax.set_xlim(m["xs"][0], m["xs"][-1])
    ax.set_xlabel("reference angle theta_ref (deg)")
    ax.set_ylabel("friction coefficient mu_k")
    cfg = foxtail.table1()
    ax.set_title(f"Force ratio, {cfg['bristle']['n_links']} links "
                 f"({int((~m['converged']).sum())} unconverged points)")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}: FR from {np.nanmin(m['force_ratio']):.3g} "
          f"to {np.nanmax(m['force_ratio']):.3g}")


if __name__ == "__main__":
    main()
