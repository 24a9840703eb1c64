"""Which rules rerun when one module changes: the rerun set of a one-module edit.

A rule reruns when its code digest changes (``smpvisco.core.provenance.code_digest``: its
script and every package module the script imports, transitively). For each function
named, this finds the module that defines it and prints the rules whose digest covers that
module. Run it on two checkouts to compare their sets (the package of ``--tree`` must be
the one imported: ``PYTHONPATH=TREE/src``)::

    PYTHONPATH=src .venv/bin/python benchmarks/rerun_sets.py fit_wlf_shift read_segment_csv
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from smpvisco.core.provenance import code_files

INGEST_SCRIPT = "ingest_segments"  # the segments format's ingest script (common.smk)


def rule_scripts(tree: Path) -> dict[str, Path]:
    """Rule name -> the script whose digest the rule carries (``script_code(...)``)."""
    rules = {}
    for smk in [tree / "Snakefile", *sorted((tree / "workflow" / "rules").glob("*.smk"))]:
        name = None
        for line in smk.read_text().splitlines():
            if m := re.match(r"\s*(?:rule|checkpoint)\s+(\w+)\s*:", line):
                name = m.group(1)
            if (m := re.search(r'script_code\("?(\w+)"?\)', line)) and name:
                script = INGEST_SCRIPT if m.group(1) == "INGEST_SCRIPT" else m.group(1)
                rules[name] = tree / "scripts" / f"{script}.py"
    return rules


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("functions", nargs="+")
    parser.add_argument("--tree", type=Path, default=Path(__file__).resolve().parents[1])
    args = parser.parse_args()
    root = args.tree / "src" / "smpvisco"
    rules = rule_scripts(args.tree)
    files = {rule: {p.resolve() for p in code_files(s, root)} for rule, s in rules.items()}
    print(f"{args.tree}: {len(rules)} rules carry a code digest")
    for func in args.functions:
        pattern = re.compile(rf"^def {func}\b", re.M)
        for module in sorted(p for p in root.rglob("*.py") if pattern.search(p.read_text())):
            hit = sorted(r for r, fs in files.items() if module.resolve() in fs)
            print(f"  {func} ({module.relative_to(root)}): {len(hit)} rules: {' '.join(hit)}")


if __name__ == "__main__":
    main()
