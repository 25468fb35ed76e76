"""``python -m psng.sphere OUT.fits``: a synthetic HEALPix map of a configured channel."""

import numpy as np

from psng.config.schema import DEFAULT_CONFIG, load, merge, validate
from psng.sky.spectra import camb_lensed_tt
from psng.sphere.healpix import pixel_side_arcmin, pixel_window, synthetic_sky, write_map


def main(argv=None) -> int:
    """``python -m psng.sphere OUT.fits``: a synthetic map of a configured channel to try
    ``snakemake maps`` on (CMB from CAMB with the configuration's cosmology, the channel's beam,
    the pixel window, white noise of the channel's high-zone rms, optionally a power law)."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m psng.sphere", description=main.__doc__)
    parser.add_argument("out", help="FITS file to write (K_CMB, RING, Galactic)")
    parser.add_argument("--configfile", default=None, help="merged onto config/config.yaml, as the workflow does")
    parser.add_argument("--channel", default="70GHz")
    parser.add_argument("--nside", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--powerlaw", default=None, metavar="A,ALPHA,S_LIM", help="sources of dn/dS = A S^-alpha up to S_LIM Jy")
    parser.add_argument(
        "--rms-out", default=None, metavar="RMS.fits", help="also write the noise rms per pixel (K_CMB), for the entry's rms"
    )
    args = parser.parse_args(argv)
    config = load(DEFAULT_CONFIG)
    if args.configfile:
        config = merge(config, load(args.configfile))
    config = validate(config)
    block = config["instrument"][args.channel]
    lmax = 3 * args.nside - 1
    cl = camb_lensed_tt(config["cosmology"], max(lmax, 2))
    law = None
    if args.powerlaw:
        amplitude, alpha, s_lim = (float(v) for v in args.powerlaw.split(","))
        law = (amplitude, alpha, 1e-3, s_lim)
    window = pixel_window(args.nside)
    sky, n = synthetic_sky(
        cl,
        window,
        block["fwhm_arcmin"],
        block["frequency_ghz"],
        args.nside,
        args.seed,
        rms_per_3arcmin=block["noise_rms"]["high"],
        powerlaw=law,
    )
    write_map(args.out, sky)
    if args.rms_out:
        rms = np.full(sky.size, block["noise_rms"]["high"] * 3.0 / pixel_side_arcmin(args.nside))
        write_map(args.rms_out, rms)
        print(f"{args.rms_out}: its noise rms per pixel, K_CMB")
    print(f"{args.out}: nside {args.nside}, {args.channel}, {n} sources, K_CMB, RING (CMB to l = {lmax})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
