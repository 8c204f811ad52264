"""Absolute paths of the machine that made a sweep, made relative for checked-in copies.

Sweeps made before the tools wrote relative paths hold absolute ones: ``hourglass run`` wrote the
deck's path and ``initial.state`` into each run's config header, ``sweep`` the deck's path into
sweep.json, ``analyze`` each run's directory into analysis.json. A path P recorded by a sweep made in directory S becomes ``relpath(P, S)``, i.e. relative
to the folder that holds the sweep's analysis.json once copied (``results/3d`` for ``runs/3d``);
the report, one folder up, puts that folder's name in front.

    python3 -m hourglass.paths DIR [DIR ...]   # rewrites DIR/analysis.json and DIR/sweep.json in place
"""

from __future__ import annotations

import json
import os
import re
import sys
from typing import Optional, Tuple

# An absolute path of at least two components, starting a token (after a space, quote, '=', '(',
# ',', '[', or the JSON escape of a newline) and ending before a quote, space or backslash.
ABSOLUTE = re.compile(r"(?:(?<![^\s'\"=(,\[])|(?<=\\n))/[\w.+~-]+(?:/[\w.+~-]+)+")


def sweep_origin(doc: dict) -> Optional[str]:
    """The directory the sweep was made in: the common parent of its runs' absolute paths."""
    parents = [os.path.dirname(r["path"]) for r in doc.get("runs", [])
               if isinstance(r.get("path"), str) and os.path.isabs(r["path"])]
    if not parents:
        return None
    return os.path.commonpath(parents)


def relativize(text: str, origin: str, prefix: str = "") -> Tuple[str, int]:
    """``text`` with every absolute path P replaced by ``prefix/relpath(P, origin)``; and the count."""
    count = 0

    def repl(m):
        nonlocal count
        count += 1
        return os.path.normpath(os.path.join(prefix, os.path.relpath(m.group(0), origin)))

    return ABSOLUTE.sub(repl, text), count


def absolute_paths(text: str):
    return ABSOLUTE.findall(text)


def _rewrite(path: str, origin: str) -> int:
    with open(path, encoding="utf-8") as f:
        text = f.read()
    new, n = relativize(text, origin)
    if n:
        json.loads(new)  # still valid JSON before anything is replaced
        with open(path + ".tmp", "w", encoding="utf-8") as f:
            f.write(new)
        os.replace(path + ".tmp", path)
    return n


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    for d in argv:
        analysis = os.path.join(d, "analysis.json")
        try:
            with open(analysis, encoding="utf-8") as f:
                origin = sweep_origin(json.load(f))
        except (OSError, json.JSONDecodeError) as e:
            print(f"hourglass.paths: error: {analysis}: {e}", file=sys.stderr)
            return 2
        if origin is None:
            print(f"{d}: no absolute run paths in analysis.json; nothing to do")
            continue
        for name in ("analysis.json", "sweep.json"):
            p = os.path.join(d, name)
            if os.path.isfile(p):
                print(f"{p}: {_rewrite(p, origin)} paths made relative to {os.path.basename(origin)}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
