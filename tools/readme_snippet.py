#!/usr/bin/env python3
"""Extracts a Rust code block of README.md as a standalone `main.rs`.

    readme_snippet.py README.md "## Drop into your Rapier project" > main.rs

The block is the first ```rust fence after the heading. Doc-test hidden lines (`# ...`) are
un-hidden, so the file compiles as it runs in the doc test. `.ci/run` builds it in a fresh
Cargo project that depends on the crate as a Rapier user's would.
"""
import sys


def snippet(text, heading):
    lines = text.split("\n")
    try:
        start = next(k for k, l in enumerate(lines) if l.strip() == heading)
    except StopIteration:
        sys.exit(f"readme_snippet.py: heading {heading!r} not found")
    k = next(k for k in range(start, len(lines)) if lines[k].strip() == "```rust")
    out = []
    for line in lines[k + 1:]:
        if line.strip() == "```":
            break
        if line.startswith("# ") or line == "#":
            line = line[2:]
        out.append(line)
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    sys.stdout.write(snippet(open(sys.argv[1]).read(), sys.argv[2]))
