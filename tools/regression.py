#!/usr/bin/env python3
"""Run the regression cases into OUTDIR with this checkout's treadsim:
``python tools/regression.py OUTDIR [CASE ...]``; then ``tools/compare_outputs.py OLD NEW``
compares two such trees number by number (a change that keeps the arithmetic must leave them
equal to 1e-9).

The cases: every scene of studies/scenes/ as it is, and the sliding protocol of Block1 with
each structure and film part (the Winkler layer, a free tilt, mass-conserving cavitation, a
Herschel-Bulkley mud, the 3D elastic block) at coarse meshes and a short slide, so that the
whole set runs in minutes on two cores.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "studies" / "scenes"
PROTOCOL = [f"{SCENES / 'protocol_block1.toml'}", "--set", "numerics.mesh_size=4",
            "--set", 'time.end="20 s"']
MUD = 'fluid={model="herschel-bulkley", yield_stress="300 Pa", consistency=10.0, flow_index=0.4}'

CASES = {scene.stem: [str(scene)] for scene in sorted(SCENES.glob("*.toml"))} | {
    "protocol_compliant": PROTOCOL + ["--set", 'effects.block="compliant"'],
    "protocol_free_tilt": PROTOCOL + ["--set", 'block.tilt="free"'],
    "protocol_cavitation": PROTOCOL + ["--set", 'effects.block="compliant"', "--set",
                                       'effects.cavitation="mass-conserving"'],
    "protocol_mud": PROTOCOL + ["--set", 'effects.block="compliant"', "--set", MUD],
    "protocol_elastic": PROTOCOL + ["--set", 'effects.block="elastic"', "--set",
                                    'time.end="12 s"'],
}
"""Case name -> the arguments of ``treadsim run`` (scene and overrides)."""


def main() -> int:
    out = Path(sys.argv[1])
    names = sys.argv[2:] or list(CASES)
    failed = 0
    for name in names:
        cmd = [sys.executable, "-m", "treadsim", "-q", "run", *CASES[name], "-o",
               str(out / name), "--overwrite"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        print(f"{name}: exit {done.returncode} {done.stderr.strip()[-300:]}", flush=True)
        failed += done.returncode != 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
