#!/usr/bin/env python3
"""Run a short scenario, save it, reload the log, plot it and write the meshcat playback.

Run: ``python examples/replay_and_plot.py [OUT]`` (default ``out/example``).  Then open
``OUT/playback.html`` in a browser (from disk, no server) and look at ``OUT/plots/*.png``.
"""

import sys
from pathlib import Path

from control.experiments import scenarios
from control.sim.logs import load_log
from control.viz import playback as viz
from control.viz import plots

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/example")

# 1. a short run of the thesis' 20 mm circle (6 joints), written to OUT/log.npz, OUT/result.json
result = scenarios.run_scenario("circle20", duration=3.0, out=out, progress=False)
print(f"final joint error {result.metrics['final_joint_error_rad']:.2e} rad, "
      f"real-time factor {result.metrics['realtime_factor']:.2f}")

# 2. reload it: load_log checks every field and knows the model variant (base, params)
log = load_log(out / "log.npz")
print(f"{log.title}: {log.n} samples of {log.nv} joints ({', '.join(log.joint_names)}), "
      f"t = {log.t[0]:g} … {log.t[-1]:g} s, {log.base} base")
print(f"tool travelled {1e3 * abs(log['tool_pos'][:, 0].max() - log['tool_pos'][:, 0].min()):.1f} mm in x")

# 3. figures (PNG; add "svg" for vector files); leave out `figures=` for all of plots.FIGURES
for path in plots.plot_log(log, out / "plots", formats=("png",), figures=("summary", "joint_error")):
    print(f"wrote {path}")

# 4. the playback: the last 2 s at half speed, one self-contained HTML file
info = viz.write_html(log, out / "playback.html", speed=0.5, start=1.0)
print(f"wrote {out / 'playback.html'}: {info.describe()}")
