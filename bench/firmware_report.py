"""Firmware footprint and estimated cycles on Cortex-M (the `rmc report` table) for the default robot (every CPU x
law x variant) and every other preset (the M0+ rows): python -m bench.firmware_report"""
import json
import re
import sys

from bench.results import RESULTS, git_revision, machine, write_section
from rmc.firmware import report
from rmc.model import robot as robots
from rmc.model import trajectories as T


def _earlier():
    """The firmware section as results/ holds it now (the figures this run is shown beside), or None; its revision
    from the data, or from the Markdown's machine line."""
    path = RESULTS / "results.json"
    section = json.loads(path.read_text()).get("firmware") if path.exists() else None
    if not section:
        return None
    md = (RESULTS / "RESULTS.md").read_text() if (RESULTS / "RESULTS.md").exists() else ""
    found = re.search(r"<!-- begin firmware -->.*?revision (\w+)", md, re.S)
    return {"rows": section["rows"], "revision": section.get("revision", found.group(1) if found else "unknown")}


def main():
    presets = [robots.default()] + [robots.preset(n) for n in robots.preset_names() if n != robots.DEFAULT_NAME]
    md, data = report.run(presets, T.SHAPES["circle"], samples=50, full_robots=1,
                          progress=lambda m: print(m, file=sys.stderr, flush=True), before=_earlier())
    data["revision"] = git_revision()
    md += f"\nMachine: {machine()}; revision {git_revision()}.\n"
    write_section("firmware", md, data)
    print(md)


if __name__ == "__main__":
    main()
