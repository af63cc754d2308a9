"""The validation rows' ratios and bands (docs/validation.rst), from the committed summaries."""
import sys
from pathlib import Path

import matplotlib.pyplot as plt

sys.path.insert(0, str(Path(globals().get("__file__", "validation_figure.py")).resolve().parent))   # the plot directive runs it in docs/
from validation import rows  # noqa: E402

tables = rows()
labels = [f"{name}: {r['quantity']}" for name, rs in tables.items() for r in rs]
found = [r for rs in tables.values() for r in rs]
fig, ax = plt.subplots(figsize=(8, 0.35 * len(found) + 1.2))
for k, r in enumerate(found):
    ax.plot(r["band"], [k, k], color="0.75", lw=6, solid_capstyle="butt")
    ax.plot([r["ratio"]], [k], "o", color="tab:blue" if r["in_band"] else "tab:red")
ax.axvline(1.0, color="0.4", lw=0.8)
ax.set_yticks(range(len(found)))
ax.set_yticklabels(labels, fontsize=7)
ax.invert_yaxis()
ax.set_xlabel("phocp / reference")
fig.tight_layout()
