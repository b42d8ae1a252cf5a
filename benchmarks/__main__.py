"""`python -m benchmarks [--only kernel|startup|study ...]` (`make bench`): figures for docs/performance.md."""
import argparse
import sys

from .bench import PARTS, run


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m benchmarks",
                                     description="speed and accuracy of the batched evaluator; the paper-scale study")
    parser.add_argument("--designs", type=int, default=50, help="random designs compared with the accurate simulator")
    parser.add_argument("--pop-size", type=int, default=250, help="population of the timed study (default 250)")
    parser.add_argument("--generations", type=int, default=400, help="generations of the timed study (default 400)")
    parser.add_argument("--only", action="append", choices=PARTS, help="run only this part, repeatable (default "
                        "all): kernel (throughput, accuracy, compile, bookkeeping), startup (the command line's "
                        "start), study (paper-scale studies from the command line, both kernels, and the "
                        "engineering preset)")
    args = parser.parse_args(argv)
    for name in ("designs", "pop_size", "generations"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')}: must be >= 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    run(args.designs, args.pop_size, args.generations, args.only or PARTS)
    return 0


if __name__ == "__main__":
    sys.exit(main())
