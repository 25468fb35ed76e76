"""``python -m psng.config [FILE ...]``: check config files as the workflow would."""

import argparse
import os
import sys

from psng.config.schema import DEFAULT_CONFIG, load, merge, validate
from psng.labels import ConfigError

DESCRIPTION = (
    "Check config files as the workflow would: each FILE merged onto config/config.yaml in order "
    "(as snakemake --configfile FILE ... merges them), then validated against the schema and the rules "
    "across keys. Prints 'valid: ...' and exits 0, or prints each error (the file and line of a YAML "
    "error, or config key 'a.b': value: what is wrong) on stderr and exits 1."
)


def main(argv=None) -> int:
    """Run the check on ``argv`` (default ``sys.argv[1:]``); the exit status (0 valid, 1 invalid, 2 usage)."""
    parser = argparse.ArgumentParser(prog="python -m psng.config", description=DESCRIPTION)
    parser.add_argument("files", nargs="*", metavar="FILE", help="a YAML config file (e.g. config/test.yaml)")
    args = parser.parse_args(argv)
    missing = [path for path in args.files if not os.path.isfile(path)]
    if missing:
        parser.error(f"no such config file: {', '.join(missing)}")
    names = " + ".join(map(str, [DEFAULT_CONFIG, *args.files]))
    try:
        config = load(DEFAULT_CONFIG)
        for path in args.files:
            merge(config, load(path))
        validate(config)
    except ConfigError as err:
        print(f"{names}:\n{err}", file=sys.stderr)
        return 1
    print(f"valid: {names}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
