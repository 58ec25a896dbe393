# %% [markdown]
# # Transfer path analysis: targets, contributions, blocked forces, transfer
#
# The floor-panel body carries its cabin's air, so the system's receiver has noise transfer functions to the
# driver's ear (`ntf = "model"`). `uci run` then writes the SPL there and each path's contribution;
# `uci tpa` identifies the arm's blocked forces from indicator responses in this assembly and predicts the
# SPL of another one (bushing 2 turned 30°).

# %%
import csv
import os

from coarse import OUT, suspension
from IPython.display import Image, display

from orchestrator.cli import main

system = suspension("tpa.toml", body="floor_panel", start=2.0, stop=300.0, step=4.0)
assert main(["run", system, "--out", os.path.join(OUT, "tpa_run"), "--no-progress"]) == 0
with open(os.path.join(OUT, "tpa_run", "tpa_ranking.csv")) as fh:
    ranking = list(csv.DictReader(fh))
print(f"{'target':11} {'load':5} {'path':9} {'dof':4} {'level [dB]':>10} {'share':>7}   (2-298 Hz band)")
for r in ranking[:8]:
    print(f"{r['target']:11} {r['load']:5} {r['path']:9} {r['dof']:4} {float(r['level_db']):10.1f} "
          f"{float(r['projected_share']):7.1%}")

# %%
display(Image(os.path.join(OUT, "tpa_run", "tpa_driver_ear.png")))

# %% [markdown]
# Blocked forces of the arm from 21 indicator DOFs (6 held out for validation), with 1 % noise and
# Tikhonov regularisation (λ by generalised cross-validation), transferred to the turned assembly.

# %%
turned = os.path.join(OUT, "tpa_turned.toml")
open(turned, "w").write(open(system).read().replace("angles_deg = [0.0, 90.0, 0.0]", "angles_deg = [0.0, 90.0, 30.0]"))
assert main(["tpa", system, "--source", "arm", "--transfer", turned,
             "--indicators", "car.mount1,car.mount2,arm.eye1,arm.eye2.ux,arm.eye2.uy,arm.eye2.uz",
             "--validate", "arm.eye2.rx,arm.eye2.ry,arm.eye2.rz", "--noise", "0.01", "--method", "tikhonov",
             "--reg", "gcv", "--out", os.path.join(OUT, "tpa_blocked"), "--no-progress"]) == 0
with open(os.path.join(OUT, "tpa_blocked", "tpa_transfer.csv")) as fh:
    rows = [r for r in csv.DictReader(fh) if r["quantity"] == "driver_ear_spl_db"]
for r in rows:
    print(r)
assert max(abs(float(r["difference_db"])) for r in rows) < 1.5
