"""``python -m psng.sphere OUT.fits``: a synthetic HEALPix map of a configured channel."""

import argparse
import os

from psng.config.schema import DEFAULT_CONFIG, load, merge, validate
from psng.sky.counts import power_law
from psng.sky.spectra import camb_lensed_tt
from psng.sphere.fitsio import write_map
from psng.sphere.healpix import lmax_of, pixel_side_arcmin
from psng.sphere.synthetic import synthetic_map
from psng.sphere.windows import pixel_window

#: The faintest source of ``--powerlaw`` (Jy): those below add under 1e-5 of K3 for alpha = 2.3.
S_MIN_JY = 1e-3


DESCRIPTION = (
    "Write a synthetic HEALPix map of a configured channel to try snakemake maps on, made as a Planck map "
    "sees the sky: CMB from CAMB with the configuration's cosmology through the channel's beam and the pixel "
    "window, white noise of the channel's high-zone rms, and optionally the point sources of a power law, "
    "averaged over each pixel."
)


def _powerlaw(text: str) -> tuple[float, float, float]:
    """``A,ALPHA,S_LIM`` as three positive numbers (argparse type of ``--powerlaw``)."""
    parts = text.split(",")
    try:
        values = tuple(float(v) for v in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: expected A,ALPHA,S_LIM, three positive numbers (e.g. 20,2.3,1.0)")
    return values


def main(argv=None) -> int:
    """Write the map of ``argv`` (default ``sys.argv[1:]``, see :data:`DESCRIPTION`); the exit status."""
    import numpy as np

    parser = argparse.ArgumentParser(prog="python -m psng.sphere", description=DESCRIPTION)
    parser.add_argument("out", help="FITS file to write (K_CMB, RING, Galactic)")
    parser.add_argument("--configfile", default=None, help="merged onto config/config.yaml, as the workflow does")
    parser.add_argument("--channel", default="70GHz", help="a channel of the configuration's instrument block (default 70GHz)")
    parser.add_argument("--nside", type=int, default=1024, help="HEALPix resolution, a power of 2 (default 1024)")
    parser.add_argument("--seed", type=int, default=1, help="the map's random seed (default 1)")
    parser.add_argument(
        "--powerlaw", type=_powerlaw, default=None, metavar="A,ALPHA,S_LIM", help="sources of dn/dS = A S^-alpha up to S_LIM Jy"
    )
    parser.add_argument(
        "--rms-out", default=None, metavar="RMS.fits", help="also write the noise rms per pixel (K_CMB), for the entry's rms"
    )
    args = parser.parse_args(argv)
    if args.nside < 1 or args.nside & (args.nside - 1):
        parser.error(f"--nside {args.nside}: not a power of 2")
    if args.configfile and not os.path.isfile(args.configfile):
        parser.error(f"--configfile {args.configfile}: no such file")
    config = load(DEFAULT_CONFIG)
    if args.configfile:
        config = merge(config, load(args.configfile))
    config = validate(config)
    if args.channel not in config["instrument"]:
        parser.error(f"--channel {args.channel}: not a channel of the configuration (one of {', '.join(config['instrument'])})")
    block = config["instrument"][args.channel]
    lmax = lmax_of(args.nside)
    cl = camb_lensed_tt(config["cosmology"], max(lmax, 2))
    counts, s_lim = None, None
    if args.powerlaw:
        amplitude, alpha, s_lim = args.powerlaw
        counts = power_law(amplitude, alpha, S_MIN_JY, s_lim)
    rms = block["noise_rms"]["high"] * config["patch"]["pixel_arcmin"] / pixel_side_arcmin(args.nside)
    sky, flux = synthetic_map(
        cl, pixel_window(args.nside), block["fwhm_arcmin"], block["frequency_ghz"], args.nside, rms, args.seed, counts, s_lim
    )
    write_map(args.out, sky)
    if args.rms_out:
        write_map(args.rms_out, np.full(sky.size, rms))
        print(f"{args.rms_out}: its noise rms per pixel, K_CMB")
    print(f"{args.out}: nside {args.nside}, {args.channel}, {flux.size} sources (pixel-averaged), K_CMB, RING (CMB to l = {lmax})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
