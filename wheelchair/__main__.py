"""`python -m wheelchair ...`: `cli` parses the flags, then `commands` runs the sub-command."""
import sys

from .cli import build_parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # The requests (pydantic, numpy) and what runs them only now, after --help and a parse error: start-up time.
    from .commands import RUNS

    return RUNS[args.command](args.parser, args)  # the sub-command's parser, so errors show its usage


if __name__ == "__main__":
    sys.exit(main())
