"""Known answers through the whole spherical map chain (psng.sphere.known_answer): maps made with the
project at nside 1024 or 2048 from an exact power law, analysed by psng.sphere.maps (not Snakemake).

    OMP_NUM_THREADS=1 python benchmarks/sphere_map_known_answer.py [--nside 1024 2048] [--skies 10]
        [--sub-level 1] [--iterations 3] [--offsets -1 0 1] [--seed 25] [--threads 1] [--cache DIR]

With ``--cache DIR`` each sky's statistics rows are written to DIR as it finishes (one Parquet
file and one JSON file per sky, named by every argument that changes them) and read back on a
rerun, so a run at nside 2048 (long: each sky is several full-sky syntheses) can be stopped and resumed;
with ``--reverse`` a second process on the same cache makes the skies from the last one down, and
the two share the work.  The cache does not know the code: empty it after changing psng.

For each sky k = 0 ... skies - 1 (streams of psng.seeds, purpose ``known_answer``):

- a Gaussian sky G_k as the null draws one (psng.sphere.healpix.null_sky: the CMB a_lm of
  C_l b_l^2 w_l^2 at the pixel centres, CAMB's lensed C_l of config/config.yaml; white noise of
  the 70 GHz high-zone rms per HEALPix pixel, 3.51e-5 x 3' / pixel side);
- per power law dn/dS = A S^-alpha (A = 20 Jy^1.3 sr^-1, alpha = 2.3 from 1 mJy, and A = 30,
  alpha = 2.5 from 10 mJy; to S_lim = 1 Jy): Poisson sources at uniform random directions,
  exact positions, each pixel the mean over its area of the beam-convolved sky
  (psng.sphere.sources, ``pixel_averaged``, Richardson of the 4^k and 4^(k-1) sub-pixel means,
  k = ``--sub-level``), added to G_k: the map.

Every sky is processed as a user's map is (psng.sphere.maps.MapAnalysis: the kept sky
|b| >= 30 deg, the masked pixels filled with the kept mean, analysis with ``--iterations``
Jacobi steps, MHW1-3 at the sphere's optimal scales R_opt + ``--offsets``, statistics per
nside-4 region and over the kept sky).  The null of map k is the Gaussian skies other than G_k
(leave one out: skies - 1 null skies for each map), its fit psng.sphere.tables.CumulantFit with
the design of the map's own window b_l w_l.  Printed:

1. per law, K3, K4 (the paper's pixel K_ps, A_p = (3')^2), alpha and A: the mean over skies,
   the truth (eqs 30-31 of the power law; alpha and A its own), the error of the mean (rms over
   skies / sqrt(skies)) and the bias in those errors (the check: within 2), and the mean GLS
   error of one sky;
2. the design check: each map's K3, K4 less its own Gaussian sky's (the same fit) against its
   realised truth (the CMB, the noise and the sources' Poisson noise cancel: it tests the eq. 14
   design and the filtering to a few per mil);
3. the same checks with a design factor 20 % high (K3, K4 must fail, the design check too; A,
   1/1.2 low, fails where its error allows) and with the flux limit taken as 2 Jy for 1 Jy
   (alpha and A must fail);
4. the combined statistic (Table 1's discriminant, trained on half the null's regions against
   the first law's other maps, its threshold from the other half): the share of the Gaussian
   skies G_k (each against the others) that it does not detect (>= 90 % required), and the
   share of the first law's maps it detects;
5. the seconds spent making maps and processing them.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # one thread unless --threads
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from psng.config.schema import DEFAULT_CONFIG, load, validate  # noqa: E402
from psng.sphere.known_answer import LAWS, run, summary  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nside", type=int, nargs="+", default=[1024])
    parser.add_argument("--skies", type=int, default=10)
    parser.add_argument("--sub-level", type=int, default=1)
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--offsets", type=float, nargs="+", default=[-1.0, 0.0, 1.0])
    parser.add_argument("--seed", type=int, default=25)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--cache", default=None, help="a folder for each sky's rows: a stopped run resumes (module docstring)")
    parser.add_argument("--reverse", action="store_true", help="make the skies last first (a second process on the same --cache)")
    args = parser.parse_args(argv)
    config = validate(load(DEFAULT_CONFIG))
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 30)
    for nside in args.nside:
        t0 = time.perf_counter()
        result = run(
            config,
            nside,
            args.skies,
            sub_level=args.sub_level,
            iterations=args.iterations,
            offsets=args.offsets,
            seed=args.seed,
            nthreads=args.threads,
            log=lambda line: print(line, flush=True),
            cache=args.cache,
            reverse=args.reverse,
        )
        table = summary(result)
        print(
            f"\n== nside {nside}: {args.skies} skies per law, sub_level {args.sub_level}, {args.iterations} iterations, "
            f"offsets {args.offsets}"
        )
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        right = table[table["input"] == "right"]
        print(f"the check (each of K3, K4, alpha, A within 2 errors of the mean): {'passes' if right['within'].all() else 'FAILS'}")
        design = right[right["quantity"].isin(["k3", "k4"])]
        verdict = "passes" if design["design_within"].all() else "FAILS"
        print(f"the design check (K3, K4 less the own Gaussian sky, against the realised truth): {verdict}")
        for name, must in (("design_20pc", ("k3", "k4")), ("flux_limit_2jy", ("alpha", "a"))):
            cell = table[(table["input"] == name) & table["quantity"].isin(must)]
            print(f"wrong input {name}: {', '.join(must)} {'all fail' if not cell['within'].any() else 'NOT ALL FAIL'} the check")
        cell = table[(table["input"] == "design_20pc") & table["quantity"].isin(["k3", "k4"])]
        print(f"wrong input design_20pc: the design check {'fails' if not cell['design_within'].any() else 'DOES NOT FAIL'}")
        comb = result["combined"]
        first = next(iter(LAWS))
        print(
            f"combined statistic: Gaussian skies not detected {np.mean(~comb['gaussian_detected']):.0%} (>= 90 % required); "
            f"{first} maps detected {np.mean(comb[f'{first}_detected']):.0%}"
        )
        s = result["seconds"]
        print(f"seconds: making maps {s['make']:.0f}, processing {s['process']:.0f}, total {time.perf_counter() - t0:.0f} (one thread)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
