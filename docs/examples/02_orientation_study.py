# %% [markdown]
# # The bushing-orientation study (thesis §5.2, Figs 5.3–5.6)
#
# Each bushing is turned about two global axes, 1…178° in 3° steps, and the power into the car body is
# computed at every line for both load cases: 240 coupled solves per line. The max/min ratio over the angles
# of one rotation says how much the orientation matters at each frequency.

# %%
import csv
import os

from coarse import OUT, suspension
from IPython.display import Image, display

from orchestrator.studies.orientation import run_study

system = suspension("orientation.toml", step=5.0)
out = os.path.join(OUT, "orientation")
for line in run_study(system, out, progress=False):
    print(line)

# %%
with open(os.path.join(out, "orientation_summary.csv")) as fh:
    rows = list(csv.DictReader(fh))
print(f"{'excitation, rotation':22} {'median < 200 Hz':>16} {'median > 200 Hz':>16} {'max':>8}")
for r in rows:
    print(f"{r['excitation'] + ', ' + r['angle_name']:22} {float(r['median_ratio_below_200hz']):16.2f} "
          f"{float(r['median_ratio_above_200hz']):16.2f} {float(r['max_ratio']):8.1f}")

# %%
display(Image(os.path.join(out, "fig5_4_max_min.png")))
