"""``python -m psng.config [FILE ...]``: check config files as the workflow would."""

from psng.config.schema import DEFAULT_CONFIG, load, merge, validate
from psng.labels import ConfigError


def main(argv=None) -> int:
    """``python -m psng.config [FILE ...]``: check config files as the workflow would, each
    merged onto ``config/config.yaml`` (as ``snakemake --configfile FILE`` merges it); errors
    (YAML syntax with file and line, or ``config key ...``) on stderr, exit status 1."""
    import sys

    files = list(sys.argv[1:] if argv is None else argv)
    default = DEFAULT_CONFIG
    try:
        config = load(default)
        for path in files:
            merge(config, load(path))
        validate(config)
    except ConfigError as err:
        print(f"{' + '.join(map(str, [default, *files]))}:\n{err}", file=sys.stderr)
        return 1
    print(f"valid: {' + '.join(map(str, [default, *files]))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
