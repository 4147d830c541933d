"""`make demo`: the most complete job available on the embedded default model."""
from __future__ import annotations

import sys


def main() -> int:
    print("ocp demo: nothing to run yet")
    return 0


if __name__ == "__main__":
    sys.exit(main())
